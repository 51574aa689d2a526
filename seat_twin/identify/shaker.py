"""Synthetic shaker tests of the lab condition of §3.1 (Fleury & Mistrot 2006).

Random fore-and-aft vibration, flat spectrum 0.5–8 Hz, 1.2 m/s² rms, applied to the seat frame
with the fore-and-aft suspension *locked* (rigid seat). Two channels, sampled on one clock:

- ``/rig/seat_accel`` (geometry_msgs/AccelStamped, accel.linear.x) — seat accelerometer between
  cushion and buttocks [m/s²]; on a locked seat it equals the frame (floor) acceleration;
- ``/rig/seat_frame_force`` (geometry_msgs/WrenchStamped, wrench.force.x) — force sensor on the seat
  frame [N]: force on the seat mass above the sensor (M0 = ``seat.mass``) plus the force the seat
  exerts on the body, ``F = M0 a + F_body``; the seat-alone run has ``F = M0 a``.

Time response routes (both independent of :func:`seat_twin.model.linear.apparent_mass`, which
works in the frequency domain), chosen by ``route``:

- ``'stepper'`` (the bundled bags): the twin's own nonlinear stepper
  :func:`seat_twin.model.stepper.simulate` with ``suspension.locked = True`` (RK4 sub-steps,
  first-order-hold input);
- ``'lsim'`` (the tests' repeated seeds, no numba needed): the state-space form of the locked
  linear model of :func:`seat_twin.model.structure.linear_system` (states [u, u̇], input the
  frame acceleration), discretised exactly for a first-order-hold input by
  ``scipy.signal.cont2discrete`` and run by ``scipy.signal.lfilter``.

Either way the excitation is generated band-limited at ``oversample × fs`` (800 Hz), the model
runs at that rate and both channels are sampled every ``oversample``-th point (no aliasing:
everything is band-limited to 8 Hz; the hold's own error is (π f/fs_hi)²/3 ≈ 0.03 % at 8 Hz).
A 20 s lead-in from rest is discarded. The locked-seat lab test is linear (friction and end
stops do not act on a locked slide; the body connector is linear with ``body.softening = 0``).

Sensor noise: independent white Gaussian noise on each channel, up to fs/2, with rms
``signal rms × 10^(−snr_db/20)`` (default SNR 30 dB: accelerometer 0.038 m/s² rms on
1.2 m/s²; force sensor 2.1 N rms on 67 N backrest off, 3.5 N on 111 N lumbar contact, 0.57 N
on 18 N seat alone — somewhat noisier than a good seat-pad accelerometer and force plate).
Inside the 0.5–8 Hz band the noise power is the fraction 7.5/(fs/2) of it, so the in-band SNR
is 10·log10((fs/2)/7.5 Hz) higher (41.3 dB at 200 Hz). Because the apparent mass falls above
the resonance, the force SNR per bin falls with frequency and the coherence is lowest near
8 Hz (0.995 on the bundled bags).
"""
from __future__ import annotations

import argparse
import logging
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from seat_twin.errors import ParameterError
from seat_twin.model.params import TwinParams
from seat_twin.model.structure import linear_system

log = logging.getLogger(__name__)

ACCEL_TOPIC = '/rig/seat_accel'
FORCE_TOPIC = '/rig/seat_frame_force'
LAB_RMS = 1.2            # m/s², §3.1
LAB_BAND_HZ = (0.5, 8.0)  # Hz, §3.1
#: Start stamp of the bundled bags (2026-01-01T00:00:00Z), ns.
T0_NS = 1_767_225_600_000_000_000

#: The bundled bags: name -> (posture or None for the seat alone, seed offset).
BUNDLED = {
    'shaker_industrial_off': ('off', 0),
    'shaker_industrial_lumbar': ('lumbar', 1),
    'shaker_seat_alone': (None, 2),
}


def random_excitation(n_samples: int, fs_hz: float, band_hz=LAB_BAND_HZ, rms: float = LAB_RMS,
                      rng: np.random.Generator | None = None) -> np.ndarray:
    """Return a Gaussian random acceleration [m/s²] band-limited to ``band_hz`` [Hz].

    Flat spectrum inside ``band_hz`` and none outside (FFT shaping of white noise), scaled to
    ``rms`` [m/s²] exactly.
    """
    rng = np.random.default_rng() if rng is None else rng
    lo, hi = band_hz
    if not 0 < lo < hi < fs_hz / 2:
        raise ParameterError(f'excitation band {lo}:{hi} Hz must lie in (0, {fs_hz / 2}) Hz')
    spec = np.fft.rfft(rng.standard_normal(n_samples))
    f = np.fft.rfftfreq(n_samples, 1.0 / fs_hz)
    spec[(f < lo) | (f > hi)] = 0.0
    x = np.fft.irfft(spec, n_samples)
    return x * (rms / np.sqrt(np.mean(x * x)))


def locked_state_space(params: TwinParams):
    """Return the state-space matrices (A, B, C, D) of the body on a rigid seat.

    Input: frame acceleration [m/s²]; outputs: [seat-pan force, backrest force] of the seat on
    the body [N], + forward.
    """
    sys_ = linear_system(params, locked=True)
    b = sys_.body
    m = sys_.M.shape[0]
    minv = np.linalg.inv(sys_.M)
    a = np.block([[np.zeros((m, m)), np.eye(m)],
                  [-minv @ sys_.K_fixed, -minv @ sys_.C_fixed]])
    bb = np.concatenate([np.zeros(m), -minv @ sys_.m_r])[:, None]
    e1 = b.Tb[0]  # z1 = e1 · y (z0 = 0 when locked)
    c = np.vstack([-np.concatenate([b.k1 * e1, b.c1 * e1]),
                   -np.concatenate([b.k3 * e1, b.c3 * e1])])
    return a, bb, c, np.zeros((2, 1))


def simulate_stepper(params: TwinParams, accel: np.ndarray, fs_hz: float
                     ) -> dict[str, np.ndarray]:
    """Compute the outputs of :func:`simulate_locked` with the twin's nonlinear stepper.

    The stepper is :func:`seat_twin.model.stepper.simulate` (RK4 with event location), run with
    ``suspension.locked = True``.
    """
    from seat_twin.model.stepper import simulate

    out = simulate(params.replace(**{'suspension.locked': True}), accel, fs_hz)
    pan = np.asarray(out.seat_pan_force, dtype=float)
    back = np.asarray(out.backrest_force, dtype=float)
    return {'seat_pan_force': pan, 'backrest_force': back, 'body_force': pan + back}


ROUTES = ('lsim', 'stepper')


def simulate_locked(params: TwinParams, accel: np.ndarray, fs_hz: float) -> dict[str, np.ndarray]:
    """Compute the forces [N] of a rigid (locked) seat on the body for a frame acceleration.

    ``accel`` [m/s²] is sampled at ``fs_hz`` [Hz]; the body starts from rest. The model is the
    first-order-hold discretisation of :func:`locked_state_space` (exact for piecewise-linear
    input).

    Returns
    -------
    dict of str to numpy.ndarray
        ``seat_pan_force``, ``backrest_force``, ``body_force`` (their sum) [N], each shaped
        like ``accel``; + forward.
    """
    from scipy.signal import cont2discrete, lfilter, ss2tf

    a, b, c, d = locked_state_space(params)
    ad, bd, cd, dd, _ = cont2discrete((a, b, c, d), 1.0 / fs_hz, method='foh')
    out = {}
    for i, name in enumerate(('seat_pan_force', 'backrest_force')):
        if not np.any(cd[i]) and not np.any(dd[i]):
            out[name] = np.zeros_like(accel)
            continue
        num, den = ss2tf(ad, bd, cd[i:i + 1], dd[i:i + 1])
        out[name] = lfilter(num[0], den, accel)
    out['body_force'] = out['seat_pan_force'] + out['backrest_force']
    return out


@dataclass
class ShakerRecord:
    """One synthetic shaker run (arrays sampled at ``fs_hz`` on one clock).

    Attributes
    ----------
    accel : measured seat acceleration [m/s²] (true + noise)
    force : measured seat-frame force [N] (true + noise)
    accel_true, force_true : noise-free channels
    fs_hz : Hz; seed; snr_db (broadband, per channel); params (None = seat alone)
    noise_rms : {'accel': m/s², 'force': N}
    """

    accel: np.ndarray
    force: np.ndarray
    accel_true: np.ndarray
    force_true: np.ndarray
    fs_hz: float
    seed: int
    snr_db: float
    params: TwinParams | None
    seat_mass: float
    noise_rms: dict[str, float]
    route: str = 'lsim'

    def t_ns(self, t0_ns: int = T0_NS) -> np.ndarray:
        """Header stamps [ns] of the samples."""
        return t0_ns + np.round(np.arange(self.accel.size) * 1e9 / self.fs_hz).astype(np.int64)


def shaker_record(params: TwinParams | None, *, seed: int, duration_s: float = 150.0,
                  fs_hz: float = 200.0, snr_db: float | None = 30.0, band_hz=LAB_BAND_HZ,
                  rms: float = LAB_RMS, seat_mass: float | None = None, oversample: int = 4,
                  lead_in_s: float = 20.0, route: str = 'lsim') -> ShakerRecord:
    """Simulate a locked-seat shaker run (§3.1) with subject ``params`` (None = seat alone).

    Parameters
    ----------
    params : body/posture parameters (suspension ignored: the seat is rigid).
    seed : seed of ``numpy.random.default_rng`` (excitation and noise).
    duration_s : kept record [s]; fs_hz : output rate [Hz].
    snr_db : broadband signal-to-noise power ratio of each channel [dB] (None = none).
    band_hz, rms : excitation band [Hz] and rms [m/s²] of the kept record.
    seat_mass : mass above the force sensor [kg] (default ``params.seat_mass`` or 15 kg).
    oversample : internal simulation rate factor; lead_in_s : discarded start [s].
    route : ``'lsim'`` (:func:`simulate_locked`, state space + first-order hold) or
        ``'stepper'`` (:func:`simulate_stepper`, the twin's stepper, locked); they agree to
        ~1e-8 N after the start transient (``test/test_identify_shaker.py``).
    """
    if route not in ROUTES:
        raise ParameterError(f'route must be one of {ROUTES}, got {route!r}')
    rng = np.random.default_rng(seed)
    if oversample < 1 or int(oversample) != oversample:
        raise ParameterError(f'oversample must be a positive integer, got {oversample}')
    m0 = float(seat_mass if seat_mass is not None else
               (params.seat_mass if params is not None else TwinParams().seat_mass))
    n = int(round(duration_s * fs_hz))
    n_lead = int(round(lead_in_s * fs_hz))
    fs_hi = fs_hz * oversample
    a_hi = random_excitation((n + n_lead) * oversample, fs_hi, band_hz, 1.0, rng)
    if params is not None:
        sim = simulate_locked if route == 'lsim' else simulate_stepper
        body = sim(params, a_hi, fs_hi)['body_force']
    else:
        body = np.zeros_like(a_hi)
    keep = slice(n_lead * oversample, None, oversample)
    a = a_hi[keep]
    scale = rms / np.sqrt(np.mean(a * a))   # linear system: scale input and output together
    a = a * scale
    f = (m0 * a_hi[keep] + body[keep]) * scale
    noise = {'accel': 0.0, 'force': 0.0}
    am, fm = a.copy(), f.copy()
    if snr_db is not None:
        for key, x in (('accel', am), ('force', fm)):
            sigma = math.sqrt(np.mean(x * x) / 10.0 ** (snr_db / 10.0))
            x += sigma * rng.standard_normal(x.size)
            noise[key] = sigma
    return ShakerRecord(accel=am, force=fm, accel_true=a, force_true=f, fs_hz=fs_hz, seed=seed,
                        snr_db=math.nan if snr_db is None else float(snr_db), params=params,
                        seat_mass=m0, noise_rms=noise, route=route)


def write_shaker_bag(path, rec: ShakerRecord, extra_metadata: dict[str, Any] | None = None):
    """Write a :class:`ShakerRecord` as a rosbag2 (MCAP, zstd) with the two rig topics."""
    from seat_twin.bags.io import ACCEL_STAMPED, WRENCH_STAMPED, write_bag

    t = rec.t_ns()
    meta: dict[str, Any] = {
        'generator': 'seat_twin.identify.shaker.shaker_record',
        'time_response_route': rec.route,
        'condition': 'Fleury & Mistrot 2006 §3.1: random 0.5-8 Hz, 1.2 m/s2 rms, locked seat',
        'seed': rec.seed, 'fs_hz': rec.fs_hz, 'duration_s': rec.accel.size / rec.fs_hz,
        'snr_db_broadband': rec.snr_db, 'noise_rms': rec.noise_rms,
        'seat_mass_above_sensor_kg': rec.seat_mass,
        'accel_topic': ACCEL_TOPIC, 'force_topic': FORCE_TOPIC,
        'subject': None if rec.params is None else {
            k: v for k, v in rec.params.to_flat().items()
            if k.startswith(('body.', 'backrest.', 'posture.'))},
    }
    meta.update(extra_metadata or {})
    # quantised like an acquisition system (2^-16 m/s², 2^-10 N steps, far below the noise):
    # the low mantissa bits become zero and the bag compresses
    acc = np.round(rec.accel * 2.0 ** 16) / 2.0 ** 16
    frc = np.round(rec.force * 2.0 ** 10) / 2.0 ** 10
    return write_bag(path, {ACCEL_TOPIC: (ACCEL_STAMPED, t, acc),
                            FORCE_TOPIC: (WRENCH_STAMPED, t, frc)},
                     metadata=meta, frame_id='seat')


def make_shaker_bags(out_dir, seed: int = 2006, *, duration_s: float = 150.0,
                     fs_hz: float = 200.0, snr_db: float = 30.0,
                     overwrite: bool = False) -> dict[str, Path]:
    """Build the bundled shaker bags of :data:`BUNDLED` in ``out_dir``.

    Subject: Table 2 industrial-seat parameters (``human_preset('industrial_seat')``), backrest
    off and lumbar contact; plus the seat alone (M0 = 15 kg above the force sensor). Seeds are
    ``seed + offset``. Returns name -> path.
    """
    import shutil

    from seat_twin.model.params import human_preset

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    base = human_preset('industrial_seat')
    made = {}
    for name, (posture, off) in BUNDLED.items():
        path = out_dir / name
        if path.exists():
            if not overwrite:
                raise ParameterError(f'{path} exists; pass overwrite=True to replace it')
            shutil.rmtree(path)
        params = None if posture is None else base.replace(**{'posture.backrest': posture})
        rec = shaker_record(params, seed=seed + off, duration_s=duration_s, fs_hz=fs_hz,
                            snr_db=snr_db, route='stepper')
        cmd = (f'python -m seat_twin.identify.shaker {out_dir} --seed {seed} '
               f'--duration {duration_s:g} --fs {fs_hz:g} --snr {snr_db:g}')
        write_shaker_bag(path, rec, {'bag_name': name, 'command': cmd, 'base_seed': seed,
                                     'posture': posture or 'seat alone'})
        made[name] = path
        log.info('wrote %s', path)
    return made


def main(argv: list[str] | None = None) -> int:
    """``python -m seat_twin.identify.shaker OUT_DIR [--seed N]``: rebuild the bundled bags."""
    ap = argparse.ArgumentParser(prog='python -m seat_twin.identify.shaker',
                                 description='Rebuild the bundled shaker-test bags (§3.1).')
    ap.add_argument('out_dir')
    ap.add_argument('--seed', type=int, default=2006)
    ap.add_argument('--duration', type=float, default=150.0, help='record length [s]')
    ap.add_argument('--fs', type=float, default=200.0, help='sample rate [Hz]')
    ap.add_argument('--snr', type=float, default=30.0, help='broadband SNR per channel [dB]')
    ap.add_argument('--overwrite', action='store_true')
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, stream=sys.stderr)
    for name, path in make_shaker_bags(args.out_dir, args.seed, duration_s=args.duration,
                                       fs_hz=args.fs, snr_db=args.snr,
                                       overwrite=args.overwrite).items():
        size = sum(p.stat().st_size for p in path.rglob('*') if p.is_file())
        print(f'{name}: {path} ({size / 1e6:.2f} MB)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
