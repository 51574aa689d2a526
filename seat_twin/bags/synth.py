"""Excitation generators and the synthesised recordings bundled in ``bags/`` (ROS-free).

The field recordings of Fleury & Mistrot (2006), section 2, are not public. The bags in
``bags/`` are *synthesised* from the numbers the paper gives, so the twin can be run on
representative wheel-loader floor accelerations; they are not measurements.

Sign convention: x fore-and-aft, positive forward (a deceleration, e.g. the bucket driving into
the heap, is negative x); z vertical, positive up, gravity removed. Units m/s^2, s, Hz.

Generators (used by the excitation node, sample-exact functions of time)
-------------------------------------------------------------------------
:func:`sine`, :func:`swept_sine`, :func:`triangular_shock`, :class:`BandLimitedRandom`.

Bundled recordings (:data:`RECIPES`, built by :func:`make_bag` / ``seat-twin bag make``)
----------------------------------------------------------------------------------------
``niae_ride_{5,4,10,14,15}kmh``
    Rides over the 100 m ISO 5008 (NIAE) track, §2.2, named by the *mean* velocity of
    Table 1 (tachometer 7, 9, 12, 17, 15 km/h). Duration = 100 m / mean velocity. Fore-and-aft
    unweighted rms = Table 1 (0.4, 0.5, 1.1, 0.8, 0.9 m/s^2, exact to the quantum); spectrum
    peaked at the pitching frequency 1.6 Hz (Fig. 5), on a broadband floor that grows with
    speed. Built as random-phase multisines (each FFT bin gets the target amplitude and a
    seeded uniform random phase), so the spectrum is the target one for any seed, the
    amplitude distribution Gaussian-like. ``niae_ride_10kmh`` (1.1 m/s^2, the speed the paper
    retains) is the default excitation. z: *assumption, not in the paper*: vertical floor
    acceleration with the same rms, peaked at 2.5 Hz.
``bucket_loading_10cycles``
    Ten loading cycles at a heap, §2.3 / Fig. 6 (250 Hz; content below 12 Hz): forward
    approach, the bucket driving into the heap (deceleration peak of about 6 m/s^2, i.e.
    x = -6, lasting over 1 s), secondary peaks of lower magnitude (crowding, backing out,
    braking), forward, emptying. Kinematically
    consistent: the velocity change of each event is compensated by the driving accelerations
    so that the velocity returns to zero at the end of each cycle.
``triangular_shock``
    The idealised shock of §2.3 / Fig. 7: 0 to -4.5 m/s^2 in 0.1 s, back to 0 at 0.9 s; 1 s of
    rest before, 2.1 s after.
``quarry_work_cycle_15min``
    15 min of the gravel-pit work of §2.1: 10 cycles of about 90 s (durations drawn within
    +-6 %, summing to 900 s), each split as 20 s loading, 30 s carrying loaded, 10 s emptying,
    30 s returning empty (the paper's 30 s carrying / 10 s emptying / 20 s loading; carrying
    is taken both ways so that the phases fill the stated 1.5 min cycle). Energy below
    0.01 Hz comes from the route: the accelerometer reads g*sin(grade) on the ramp up to the
    crusher (climbed loaded, slowly) and down (empty, faster), and from the cycle-to-cycle
    variation; energy at 1.5-2 Hz from the pitching while carrying (peak 1.7 Hz). 200 Hz, to
    keep the bag small (the ISO 2631-1 weightings are band-limited to 100 Hz = Nyquist).

All bags: topic ``/floor/accel`` (geometry_msgs/AccelStamped), frame ``floor``, first stamp
2006-01-01T00:00:00Z, values quantised to multiples of ``QUANTUM_M_S2`` = 2**-16 m/s^2
(1.5e-5 m/s^2, far below any sensor's noise; binary quanta compress well), MCAP storage with
zstd chunk compression.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
from scipy import signal

from seat_twin.errors import ParameterError

G = 9.80665                      # m/s^2, standard gravity
QUANTUM_M_S2 = 2.0 ** -16        # m/s^2, quantum of the bundled bags
START_NS = 1_136_073_600 * 1_000_000_000   # 2006-01-01T00:00:00Z, first stamp of each bag
TOPIC = '/floor/accel'
MSGTYPE = 'geometry_msgs/msg/AccelStamped'
BASE_SEED = 2006
NIAE_TRACK_LENGTH_M = 100.0      # §2.2.1
PAPER = ('Fleury G., Mistrot P. (2006), Numerical assessment of fore-and-aft suspension '
         'performance to reduce whole-body vibration of wheel loader drivers, J. Sound Vib.')

# Table 1: (tachometer km/h, mean velocity km/h, fore-and-aft unweighted rms m/s^2)
TABLE1 = ((7, 5, 0.4), (9, 4, 0.5), (12, 10, 1.1), (17, 14, 0.8), (15, 15, 0.9))
PITCH_PEAK_HZ = 1.6              # Fig. 5 / §2.2.2
BUCKET_PEAK_M_S2 = -6.0          # §2.3.2 ("deceleration peak of about 6 m/s^2")
SHOCK_PEAK_M_S2 = -4.5           # §2.3.2 idealised triangle
SHOCK_RISE_S = 0.1
SHOCK_DURATION_S = 0.9
QUARRY_CYCLE_S = 90.0            # §2.1.1 "about one and a half-minute"
QUARRY_PHASES_S = (('loading', 20.0), ('carrying', 30.0), ('emptying', 10.0),
                   ('returning', 30.0))
QUARRY_TOTAL_S = 900.0           # "The entire recording lasts about 15 min"


# ------------------------------------------------------------------------------ generators
def _check_pos(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ParameterError(f'{name}: expected a finite value > 0, got {value!r}')
    return float(value)


def sine(t_s: np.ndarray, freq_hz: float, amplitude: float, phase_rad: float = 0.0) -> np.ndarray:
    """``amplitude * sin(2 pi f t + phase)``; amplitude is the peak value, m/s^2."""
    _check_pos('freq_hz', freq_hz)
    return amplitude * np.sin(2 * np.pi * freq_hz * np.asarray(t_s, float) + phase_rad)


def swept_sine(t_s: np.ndarray, f0_hz: float, f1_hz: float, duration_s: float,
               amplitude: float, method: str = 'logarithmic') -> np.ndarray:
    """Sweep a sine from ``f0_hz`` at t=0 to ``f1_hz`` at ``duration_s``, periodically.

    The sweep is :func:`scipy.signal.chirp` and repeats with period ``duration_s``; peak
    ``amplitude`` m/s^2.
    """
    _check_pos('f0_hz', f0_hz)
    _check_pos('f1_hz', f1_hz)
    _check_pos('duration_s', duration_s)
    if method not in ('logarithmic', 'linear'):
        raise ParameterError(f"sweep method: expected 'logarithmic' or 'linear', got {method!r}")
    t = np.mod(np.asarray(t_s, float), duration_s)
    return amplitude * signal.chirp(t, f0=f0_hz, t1=duration_s, f1=f1_hz, method=method, phi=-90)


def triangular_shock(t_s: np.ndarray, peak: float = SHOCK_PEAK_M_S2,
                     t_peak_s: float = SHOCK_RISE_S,
                     duration_s: float = SHOCK_DURATION_S, t0_s: float = 0.0) -> np.ndarray:
    """Return the triangular shock of §2.3.2 / Fig. 7 at times ``t_s``.

    The triangle rises from 0 at ``t0_s`` to ``peak`` (signed, m/s^2; default -4.5 =
    deceleration) at ``t0_s + t_peak_s`` and falls back to 0 at ``t0_s + duration_s``; 0
    elsewhere.
    """
    _check_pos('t_peak_s', t_peak_s)
    _check_pos('duration_s', duration_s)
    if t_peak_s >= duration_s:
        raise ParameterError(f'triangular shock: t_peak_s ({t_peak_s}) must be < duration_s '
                             f'({duration_s})')
    return np.interp(np.asarray(t_s, float) - t0_s,
                     [0.0, t_peak_s, duration_s], [0.0, peak, 0.0], left=0.0, right=0.0)


def multisine(n: int, fs_hz: float, psd_shape: Callable[[np.ndarray], np.ndarray],
              rms: float, rng: np.random.Generator) -> np.ndarray:
    """Return a random-phase multisine of ``n`` samples scaled to ``rms`` (m/s^2).

    Bin amplitudes sqrt(psd_shape(f)), uniform random phases. Periodic with period n/fs; zero
    mean.
    """
    f = np.fft.rfftfreq(n, 1.0 / fs_hz)
    amp = np.sqrt(np.maximum(psd_shape(f), 0.0))
    amp[0] = 0.0
    if n % 2 == 0:
        amp[-1] = 0.0
    spec = amp * np.exp(2j * np.pi * rng.random(f.size))
    x = np.fft.irfft(spec, n)
    s = float(np.sqrt(np.mean(x ** 2)))
    if s == 0.0:
        raise ParameterError('multisine: the PSD shape is zero everywhere below Nyquist')
    return x * (rms / s)


def _band(f: np.ndarray, f_lo: float, f_hi: float, order: int = 4) -> np.ndarray:
    """|H|^2 of a Butterworth band-pass (high-pass f_lo, low-pass f_hi), analogue form."""
    with np.errstate(divide='ignore'):
        hp = 1.0 / (1.0 + (f_lo / np.maximum(f, 1e-12)) ** (2 * order))
    lp = 1.0 / (1.0 + (f / f_hi) ** (2 * order))
    return hp * lp


def _resonance(f: np.ndarray, f0: float, q: float) -> np.ndarray:
    """|H|^2 of a second-order band-pass, 1 at f0, half power at f0 (1 +- 1/(2q))."""
    r = f / f0
    return (r / q) ** 2 / ((1 - r ** 2) ** 2 + (r / q) ** 2)


class BandLimitedRandom:
    """Band-limited random excitation with a given rms (flat PSD between f_lo and f_hi).

    A random-phase multisine of period ``period_s`` (so it repeats seamlessly), evaluated by
    sample index: ``gen(k)`` returns the values of samples ``k`` (int array) at ``fs_hz``.
    """

    def __init__(self, rms: float, f_lo_hz: float, f_hi_hz: float, fs_hz: float,
                 period_s: float = 64.0, seed: int = 0) -> None:
        _check_pos('rms', rms)
        _check_pos('f_lo_hz', f_lo_hz)
        _check_pos('fs_hz', fs_hz)
        if not (f_lo_hz < f_hi_hz <= fs_hz / 2):
            raise ParameterError(f'band-limited random: need f_lo_hz < f_hi_hz <= fs/2, got '
                                 f'{f_lo_hz}, {f_hi_hz}, fs {fs_hz}')
        n = int(round(_check_pos('period_s', period_s) * fs_hz))
        self.rms, self.fs_hz, self.n = float(rms), float(fs_hz), n
        self.f_lo_hz, self.f_hi_hz = float(f_lo_hz), float(f_hi_hz)
        rng = np.random.default_rng(seed)
        self.record = multisine(n, fs_hz, lambda f: ((f >= f_lo_hz) & (f <= f_hi_hz)) * 1.0,
                                1.0, rng)

    def __call__(self, k: np.ndarray) -> np.ndarray:
        """Values (m/s^2) of samples ``k`` (ints, t = k/fs), rms = ``self.rms``."""
        return self.rms * self.record[np.mod(np.asarray(k, dtype=np.int64), self.n)]


def quantize(x: np.ndarray, quantum: float = QUANTUM_M_S2) -> np.ndarray:
    """Round to multiples of ``quantum`` (m/s^2)."""
    return np.round(np.asarray(x, float) / quantum) * quantum


def _taper(n: int, fs_hz: float, ramp_s: float) -> np.ndarray:
    m = min(int(ramp_s * fs_hz), n // 2)
    w = np.ones(n)
    if m > 0:
        r = 0.5 - 0.5 * np.cos(np.pi * np.arange(m) / m)
        w[:m] = r
        w[n - m:] = r[::-1]
    return w


# ------------------------------------------------------------------------------ recordings
@dataclass
class Recording:
    """A synthesised recording: stamps, x/z floor accelerations and its metadata."""

    t_ns: np.ndarray       # (N,) int64
    x: np.ndarray          # (N,) m/s^2, fore-and-aft, + forward
    z: np.ndarray          # (N,) m/s^2, vertical, + up, gravity removed
    fs_hz: float
    metadata: dict[str, Any]


def _stamps(n: int, fs_hz: float) -> np.ndarray:
    return START_NS + np.round(np.arange(n) * (1e9 / fs_hz)).astype(np.int64)


def ride_psd_x(speed_kmh: float) -> Callable[[np.ndarray], np.ndarray]:
    """Return the target PSD shape of the fore-and-aft ride at ``speed_kmh``.

    A lightly damped pitch mode at 1.6 Hz (Q 8, damping ratio 0.06), a broader 1.5-2 Hz hump
    (Q 2 at 1.75 Hz) and a 0.5-20 Hz floor whose level grows with speed (slat impacts).
    """
    floor = 0.004 + 0.0008 * speed_kmh
    return lambda f: (_resonance(f, PITCH_PEAK_HZ, 8.0) + 0.08 * _resonance(f, 1.75, 2.0)
                      + floor * _band(f, 0.5, 20.0, 2))


def ride_psd_z(speed_kmh: float) -> Callable[[np.ndarray], np.ndarray]:
    """Target PSD shape of the vertical ride (assumed): bounce at 2.5 Hz (Q 5) + floor."""
    floor = 0.006 + 0.001 * speed_kmh
    return lambda f: _resonance(f, 2.5, 5.0) + floor * _band(f, 0.5, 25.0, 2)


RIDE_PEAK_ACCEPT_HZ = 0.06


def welch_peak_hz(x: np.ndarray, fs_hz: float, nperseg: int, f_min_hz: float = 0.5) -> float:
    """Frequency (Hz) of the maximum of the Welch PSD (Hann) above ``f_min_hz``."""
    f, p = signal.welch(x, fs=fs_hz, nperseg=min(nperseg, len(x)))
    sel = f > f_min_hz
    return float(f[sel][np.argmax(p[sel])])


def make_ride(tacho_kmh: float, mean_kmh: float, rms_x: float, seed: int,
              fs_hz: float = 500.0) -> Recording:
    """NIAE track ride (§2.2): one pass of the 100 m track at ``mean_kmh``, x rms ``rms_x``."""
    duration = NIAE_TRACK_LENGTH_M / (mean_kmh / 3.6)
    n = int(round(duration * fs_hz))
    rng = np.random.default_rng(seed)
    w = _taper(n, fs_hz, 0.5)
    # Phases are redrawn (from the same seeded stream) until the realisation shows its peak
    # within RIDE_PEAK_ACCEPT_HZ of 1.6 Hz under Welch estimates with 8, 16 and 33 s Hann
    # segments: a 24-90 s record of a random process can otherwise put the periodogram
    # maximum 0.2 Hz off the mode, and the bag must carry the paper's number.
    for attempt in range(1, 201):
        x = multisine(n, fs_hz, ride_psd_x(mean_kmh), 1.0, rng) * w
        if all(abs(welch_peak_hz(x, fs_hz, nps) - PITCH_PEAK_HZ) <= RIDE_PEAK_ACCEPT_HZ
               for nps in (4096, 8192, 16384)):
            accepted_draw = attempt
            break
    else:  # pragma: no cover - acceptance is ~30-90 % per draw
        raise ParameterError(f'ride {mean_kmh} km/h seed {seed}: no realisation with its '
                             f'spectral peak within {RIDE_PEAK_ACCEPT_HZ} Hz of 1.6 Hz')
    z = multisine(n, fs_hz, ride_psd_z(mean_kmh), 1.0, rng) * w
    x = quantize(x * (rms_x / np.sqrt(np.mean(x ** 2))))
    z = quantize(z * (rms_x / np.sqrt(np.mean(z ** 2))))
    meta = {
        'description': f'NIAE (ISO 5008) track ride at {mean_kmh} km/h mean velocity '
                       f'(tachometer {tacho_kmh} km/h), 100 m, empty bucket',
        'paper_section': '2.2, Table 1, Fig. 5',
        'targets': {'x_rms_unweighted_m_s2': rms_x, 'x_spectral_peak_hz': PITCH_PEAK_HZ,
                    'duration_s': duration, 'speed_mean_kmh': mean_kmh,
                    'speed_tachometer_kmh': tacho_kmh},
        'method': 'random-phase multisine: pitch mode 1.6 Hz (Q 8) + 1.75 Hz hump (Q 2) '
                  '+ 0.5-20 Hz floor; 0.5 s cosine fades; scaled to the Table 1 rms',
        'z_channel': 'assumption, not from the paper: same rms as x, peaked at 2.5 Hz (Q 5)',
        'acceptance': f'phase draw {accepted_draw}: Welch (Hann, nperseg 4096, 8192, 16384) '
                      f'peak within {RIDE_PEAK_ACCEPT_HZ} Hz of 1.6 Hz',
    }
    return Recording(_stamps(n, fs_hz), x, z, fs_hz, meta)


def _pulse(t: np.ndarray, t0: float, peak: float, rise: float, fall: float) -> np.ndarray:
    """Smooth-cornered asymmetric triangle: 0 at t0, ``peak`` at t0+rise, 0 at t0+rise+fall."""
    return np.interp(t - t0, [0.0, rise, rise + fall], [0.0, peak, 0.0], left=0.0, right=0.0)


def _smooth(x: np.ndarray, fs_hz: float, fc_hz: float) -> np.ndarray:
    sos = signal.butter(2, fc_hz, fs=fs_hz, output='sos')
    return signal.sosfiltfilt(sos, x)


def _loading_event(t: np.ndarray, t0: float, rng: np.random.Generator, fs_hz: float,
                   peak: float) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """One bucket-loading event starting at ``t0`` (approach speed reached before t0).

    Returns (x, z, [t of main peak]) where x integrates to zero velocity change over the
    event plus its approach: approach acceleration, main deceleration into the heap,
    secondary decelerations (crowding), backing out, braking. Units m/s^2, s.
    """
    x = np.zeros_like(t)
    rise = rng.uniform(0.12, 0.2)
    fall = rng.uniform(1.1, 1.4)
    main = _pulse(t, t0, peak, rise, fall)
    x += main
    dv_main = 0.5 * peak * (rise + fall)                       # m/s (negative)
    # approach: accelerate forward over 6 s before the impact to the speed the heap takes
    x += _pulse(t, t0 - 6.2, -dv_main / 3.0, 3.0, 3.0)        # area = -dv_main
    # secondary peaks (bucket crowding into the heap), each compensated by a push forward
    tp = t0 + rise + fall + rng.uniform(0.6, 1.0)
    for _ in range(2):
        a2 = rng.uniform(0.3, 0.5) * peak
        d2 = rng.uniform(0.35, 0.6)
        x += _pulse(t, tp, a2, d2 / 2, d2 / 2)
        x += _pulse(t, tp + d2 + 0.1, -a2 * d2 / 1.6, 0.8, 0.8)
        tp += d2 + rng.uniform(1.9, 2.4)
    # backing out: accelerate rearward (negative), then brake (positive)
    ab = rng.uniform(1.8, 2.6)
    x += _pulse(t, tp, -ab, 0.4, 0.9)
    x += _pulse(t, tp + 2.8, ab * 1.3 / 2.0, 1.0, 1.0)
    # pitch rebound of the machine after the impact (1.6 Hz, decaying)
    tt = t - (t0 + rise)
    ring = np.where(tt > 0, np.exp(-np.maximum(tt, 0) / 0.7) * np.sin(2 * np.pi * 1.6 * tt), 0)
    x += 0.8 * ring
    z = np.where(tt > 0, 2.0 * np.exp(-np.maximum(tt, 0) / 0.4)
                 * np.sin(2 * np.pi * 3.2 * tt), 0.0)
    return _smooth(x, fs_hz, 12.0), z, [t0 + rise]


def _ride_noise(n: int, fs_hz: float, rms: float, f0: float, rng: np.random.Generator,
                floor: float = 0.05, q: float = 2.5) -> np.ndarray:
    return multisine(n, fs_hz, lambda f: _resonance(f, f0, q) + floor * _band(f, 0.5, 20, 2),
                     rms, rng)


def make_bucket_loading(seed: int, fs_hz: float = 250.0, cycles: int = 10) -> Recording:
    """Ten bucket-loading cycles at a heap (§2.3, Fig. 6)."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(19.0, 22.0, cycles)
    total = float(np.sum(lengths)) + 2.0
    n = int(round(total * fs_hz))
    t = np.arange(n) / fs_hz
    x = np.zeros(n)
    z = np.zeros(n)
    peaks = rng.uniform(-6.4, -5.6, cycles)
    starts = 1.0 + np.concatenate(([0.0], np.cumsum(lengths)[:-1]))
    t_main = []
    for c in range(cycles):
        dx, dz, tm = _loading_event(t, starts[c] + 6.5, rng, fs_hz, float(peaks[c]))
        x += dx
        z += dz
        t_main += tm
    x += _ride_noise(n, fs_hz, 0.12, PITCH_PEAK_HZ, rng) * _taper(n, fs_hz, 0.5)
    z += _ride_noise(n, fs_hz, 0.15, 2.5, rng) * _taper(n, fs_hz, 0.5)
    meta = {
        'description': '10 bucket-loading cycles at a heap: approach, bucket into the heap '
                       '(main deceleration), secondary peaks, backing out, braking',
        'paper_section': '2.3, Fig. 6',
        'targets': {'x_main_peak_m_s2': BUCKET_PEAK_M_S2, 'x_main_peak_min_duration_s': 1.0,
                    'cycles': cycles},
        'cycle_start_s': [float(s) for s in starts],
        'cycle_length_s': [float(v) for v in lengths],
        'main_peak_time_s': [float(v) for v in t_main],
        'main_peak_design_m_s2': [float(v) for v in peaks],
        'z_channel': 'assumption, not from the paper: 3.2 Hz vertical jolt at each impact',
    }
    return Recording(_stamps(n, fs_hz), quantize(x), quantize(z), fs_hz, meta)


def make_triangular_shock(seed: int, fs_hz: float = 500.0) -> Recording:
    """Build the idealised shock recording of §2.3.2.

    Deterministic: ``seed`` is unused, kept for uniformity with the other recipes.
    """
    pre, post = 1.0, 2.1
    total = pre + SHOCK_DURATION_S + post
    n = int(round(total * fs_hz))
    t = np.arange(n) / fs_hz
    x = quantize(triangular_shock(t, SHOCK_PEAK_M_S2, SHOCK_RISE_S, SHOCK_DURATION_S, pre))
    meta = {
        'description': 'idealised bucket-loading shock: triangle 0 -> -4.5 m/s^2 in 0.1 s, '
                       'back to 0 at 0.9 s',
        'paper_section': '2.3.2, Fig. 7',
        'targets': {'x_peak_m_s2': SHOCK_PEAK_M_S2, 'rise_s': SHOCK_RISE_S,
                    'duration_s': SHOCK_DURATION_S, 'shock_start_s': pre},
        'z_channel': 'zero',
    }
    return Recording(_stamps(n, fs_hz), x, np.zeros(n), fs_hz, meta)


def make_quarry_cycle(seed: int, fs_hz: float = 200.0) -> Recording:
    """Build 15 minutes of gravel-pit work (§2.1).

    10 cycles of loading / carrying / emptying / returning, proportions 20:30:10:30 s of a
    ~90 s cycle.
    """
    rng = np.random.default_rng(seed)
    ncyc = int(round(QUARRY_TOTAL_S / QUARRY_CYCLE_S))
    lengths = QUARRY_CYCLE_S * rng.uniform(0.94, 1.06, ncyc)
    lengths *= QUARRY_TOTAL_S / lengths.sum()
    n = int(round(QUARRY_TOTAL_S * fs_hz))
    t = np.arange(n) / fs_hz
    x = np.zeros(n)
    z = np.zeros(n)
    phases = []
    grade = np.zeros(n)       # road grade (rad), positive nose-up
    vib_x = np.zeros(n)       # envelope of ride vibration rms (m/s^2)
    vib_z = np.zeros(n)
    t_main = []
    start = 0.0
    for c in range(ncyc):
        scale = lengths[c] / QUARRY_CYCLE_S
        cursor = start
        for name, dur in QUARRY_PHASES_S:
            d = dur * scale
            phases.append({'cycle': c, 'phase': name, 'start_s': float(cursor),
                           'end_s': float(cursor + d)})
            sel = (t >= cursor) & (t < cursor + d)
            if name == 'loading':
                dx, dz, tm = _loading_event(t, cursor + 6.5 * scale, rng, fs_hz,
                                            float(rng.uniform(-6.4, -5.6)))
                x += dx
                z += dz
                t_main += tm
                vib_x[sel], vib_z[sel] = 0.15, 0.2
            elif name in ('carrying', 'returning'):
                # drive off (+), cruise, brake (-): velocity change compensated
                acc = rng.uniform(0.8, 1.2)
                x += _pulse(t, cursor + 0.5, acc, 1.5, 1.5)
                x += _pulse(t, cursor + d - 3.5, -acc, 1.5, 1.5)
                # ramp to / from the crusher platform: loaded climbs slowly, empty descends fast
                ramp = 0.09 if name == 'carrying' else -0.09
                r0, r1 = (cursor + 0.15 * d, cursor + 0.85 * d) if name == 'carrying' else \
                    (cursor + 0.3 * d, cursor + 0.55 * d)
                grade += ramp * np.clip(np.minimum(t - r0, r1 - t) / 2.0, 0.0, 1.0)
                vib_x[sel] = 0.9 if name == 'carrying' else 1.05
                vib_z[sel] = 0.9 if name == 'carrying' else 1.1
            else:  # emptying: near standstill, bucket tipping jolts
                x += _pulse(t, cursor + 0.5 * d, rng.uniform(0.8, 1.2), 0.3, 0.3)
                x += _pulse(t, cursor + 0.5 * d + 0.7, -rng.uniform(0.8, 1.2), 0.3, 0.3)
                vib_x[sel], vib_z[sel] = 0.15, 0.2
            cursor += d
        start += lengths[c]
    env_x = _smooth(vib_x, fs_hz, 0.5)
    env_z = _smooth(vib_z, fs_hz, 0.5)
    ride_x = _ride_noise(n, fs_hz, 1.0, 1.7, rng, floor=0.01, q=6.0)
    ride_z = _ride_noise(n, fs_hz, 1.0, 2.6, rng, floor=0.02, q=4.0)
    x = _smooth(x, fs_hz, 12.0) + G * np.sin(grade) + env_x * ride_x
    z = z + env_z * ride_z
    w = _taper(n, fs_hz, 0.5)
    meta = {
        'description': '15-min gravel-pit work: 10 cycles (loading, carrying loaded up to the '
                       'crusher, emptying, returning empty)',
        'paper_section': '2.1.1, 2.1.2, Fig. 4',
        'targets': {'cycle_s': QUARRY_CYCLE_S, 'total_s': QUARRY_TOTAL_S,
                    'phases_s': dict(QUARRY_PHASES_S), 'low_band_hz': [0.0, 0.01],
                    'pitch_band_hz': [1.5, 2.0], 'x_main_peak_m_s2': BUCKET_PEAK_M_S2},
        'interpretation': 'carrying (30 s) taken both ways so 20+30+10+30 s = the 90 s cycle',
        'cycle_length_s': [float(v) for v in lengths],
        'phases': phases,
        'main_peak_time_s': [float(v) for v in t_main],
        'low_frequency_source': 'g*sin(grade): 9 % ramp to the crusher, climbed loaded in 70 % '
                                'of the carrying phase, descended empty in 25 % of the return',
    }
    return Recording(_stamps(n, fs_hz), quantize(x * w), quantize(z * w), fs_hz, meta)


@dataclass(frozen=True)
class Recipe:
    name: str
    build: Callable[[int], Recording]
    seed_offset: int
    summary: str


def _ride_recipe(i: int) -> Recipe:
    tacho, mean, rms = TABLE1[i]
    return Recipe(f'niae_ride_{mean}kmh',
                  lambda seed, _t=tacho, _m=mean, _r=rms: make_ride(_t, _m, _r, seed),
                  i, f'Table 1 row {i + 1}: {mean} km/h mean ({tacho} km/h tachometer), '
                     f'x rms {rms} m/s^2, peak 1.6 Hz')


RECIPES: dict[str, Recipe] = {r.name: r for r in [_ride_recipe(i) for i in range(5)] + [
    Recipe('bucket_loading_10cycles', make_bucket_loading, 10,
           '10 loading cycles, main deceleration about -6 m/s^2 + secondary peaks'),
    Recipe('triangular_shock', make_triangular_shock, 11,
           'idealised shock: -4.5 m/s^2 reached after 0.1 s, 0.9 s long'),
    Recipe('quarry_work_cycle_15min', make_quarry_cycle, 12,
           '15-min work: 10 x 90 s cycles, loading 20 / carrying 30 / emptying 10 / return 30 s'),
]}
DEFAULT_BAG = 'niae_ride_10kmh'


def default_seed(name: str) -> int:
    """Seed a bundled bag is built with: BASE_SEED + its recipe offset."""
    return BASE_SEED + RECIPES[name].seed_offset


def build(name: str, seed: int | None = None) -> Recording:
    """Build recording ``name`` (see :data:`RECIPES`) with ``seed`` (default: its own)."""
    if name not in RECIPES:
        raise ParameterError(f'bag recipe {name!r} unknown; expected one of {list(RECIPES)}')
    s = default_seed(name) if seed is None else int(seed)
    rec = RECIPES[name].build(s)
    cmd = f'seat-twin bag make {name}' + ('' if seed is None else f' --seed {s}')
    rec.metadata = {
        'synthesised': True,
        'not_measured': 'synthesised from the paper\'s published statistics; not field data',
        'recipe': name,
        'seed': s,
        'command': cmd,
        'generator': 'seat_twin.bags.synth',
        'source_paper': PAPER,
        **rec.metadata,
        'topic': TOPIC, 'msgtype': MSGTYPE, 'frame_id': 'floor',
        'fs_hz': rec.fs_hz,
        'units': 'm/s^2; x fore-and-aft positive forward (deceleration negative), '
                 'z vertical positive up, gravity removed',
        'quantum_m_s2': QUANTUM_M_S2,
    }
    return rec


def make_bag(name: str, out_dir: str | Path, seed: int | None = None,
             overwrite: bool = False) -> Path:
    """Build recording ``name`` and write it as the rosbag2 directory ``out_dir/name``."""
    import shutil

    from seat_twin.bags.io import write_bag

    rec = build(name, seed)
    path = Path(out_dir) / name
    if path.exists() and overwrite:
        shutil.rmtree(path)
    values = np.column_stack([rec.x, np.zeros_like(rec.x), rec.z])
    return write_bag(path, {TOPIC: (MSGTYPE, rec.t_ns, values)}, rec.metadata, frame_id='floor')


__all__ = ['sine', 'swept_sine', 'triangular_shock', 'BandLimitedRandom', 'multisine',
           'quantize', 'Recording', 'RECIPES', 'DEFAULT_BAG', 'build', 'make_bag',
           'default_seed', 'TABLE1', 'QUANTUM_M_S2', 'TOPIC', 'MSGTYPE']
