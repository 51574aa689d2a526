"""H1 apparent-mass estimation from a shaker test (Fleury & Mistrot 2006, §3.1).

The lab measures the force transmitted by the seat frame to the seat + subject (force sensor
on the seat frame, N) and the acceleration acting on the subject (seat accelerometer between
cushion and buttocks, m/s²) under random fore-and-aft vibration (0.5–8 Hz, 1.2 m/s² rms). The
complex transfer function force/acceleration is the apparent mass [kg]; the seat-alone apparent
mass, measured in a second run without the subject, is subtracted in real and imaginary parts.

Estimator
---------
H1 = Ŝ_aF / Ŝ_aa (cross-spectrum acceleration→force over the acceleration auto-spectrum,
``scipy.signal.csd`` / ``welch``), unbiased by noise on the force channel (noise on the
acceleration biases it low by Ŝ_aa/(Ŝ_aa + Ŝ_nn)). Welch settings, fixed and reported:

- segment length ``nperseg = round(fs / resolution_hz)`` (default resolution 0.05 Hz, i.e.
  20 s segments: 14 averages from a 150 s record), periodic Hann window, 50 % overlap,
  constant (mean) detrend per segment, one-sided density scaling (which cancels in H1 and
  coherence); at least ``min_averages`` (8) segments are required;
- ``n_segments`` averages; the *effective* number of independent averages is
  ``n_eff = K / (1 + 2 Σ_j (1 − j/K) c_j²)`` with c_j the window overlap correlation
  (Welch 1967; Hann at 50 %: c_1 = 1/6, n_eff ≈ 0.95 K).

Coherence γ² = |Ŝ_aF|² / (Ŝ_aa Ŝ_FF). The random error of the complex estimate is
E|Ĥ − H|² ≈ (1 − γ²) |H|² / (γ² (n_eff − 1)) (Bendat & Piersol, *Random Data*, §9.2, with the
residual-spectrum bias correction n → n − 1); it is returned per bin as ``variance`` [kg²]
and drives the coherence weighting of the fit (:mod:`seat_twin.identify.fit`).

Known biases (measured in ``test/test_identify_spectra.py``): noise on the acceleration
biases H1 low by its in-band noise-to-signal ratio (30 dB broadband: 0.01 %); leakage of the
response to excitation outside each segment is an extra random error that lowers the
coherence (included in ``variance``); the first and last bins of a band that ends where the
excitation ends see the Hann main lobe reach past the excitation edge, a bias of about
H′(f)·Δf/3 (measured): 1.5 % at 0.5 Hz with the backrest off at 0.05 Hz resolution, 3 % at
0.1 Hz (hence the 0.05 Hz default).

Adjacent frequency bins are *not* independent: with a Hann window the DFT coefficients of
neighbouring bins correlate by 2/3 (bins two apart: 1/6), so the errors of H1 (a product of two
such coefficients) correlate by (2/3)² = 4/9 and 1/36 when measurement noise dominates
(leakage errors are nearly uncorrelated). :func:`bin_error_correlation` returns these
coefficients for the window in use; the fit uses them as the upper bound of the correlation it
estimates from its residuals.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np

from seat_twin.checks import check_signal, check_uniform_stamps
from seat_twin.errors import ParameterError, SignalError

log = logging.getLogger(__name__)

#: Default Welch settings (see module docstring).
DEFAULT_RESOLUTION_HZ = 0.05
DEFAULT_OVERLAP = 0.5
DEFAULT_WINDOW = 'hann'
DEFAULT_MIN_AVERAGES = 8
#: The excitation band is where the acceleration PSD is within this many dB of its peak.
EXCITATION_THRESHOLD_DB = 20.0
#: The paper's lab band (§3.1), Hz.
LAB_BAND_HZ = (0.5, 8.0)


@dataclass(frozen=True)
class WelchSettings:
    """Welch averaging used for H1 (all derived from fs and the requested resolution).

    Attributes
    ----------
    fs_hz : sample rate [Hz]
    nperseg : segment length [samples]
    noverlap : overlap [samples]
    window : scipy window name
    n_segments : number of averaged segments K
    n_eff : effective number of independent averages (overlap-corrected)
    resolution_hz : bin spacing fs / nperseg [Hz]
    """

    fs_hz: float
    nperseg: int
    noverlap: int
    window: str
    n_segments: int
    n_eff: float
    resolution_hz: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict (with the derived segment length, overlap, detrend, scaling)."""
        return {'fs_hz': self.fs_hz, 'nperseg': self.nperseg, 'noverlap': self.noverlap,
                'window': self.window, 'n_segments': self.n_segments, 'n_eff': self.n_eff,
                'resolution_hz': self.resolution_hz,
                'segment_s': self.nperseg / self.fs_hz, 'overlap': self.noverlap / self.nperseg,
                'detrend': 'constant', 'scaling': 'density'}


@dataclass(frozen=True)
class ApparentMassEstimate:
    """Measured complex apparent mass over the analysis band.

    Attributes
    ----------
    freq_hz : (n,) bin frequencies inside the band [Hz]
    apparent_mass : (n,) complex F/a [kg] (seat-alone subtracted when ``seat`` is set)
    coherence : (n,) γ² of the subject run [1]
    variance : (n,) E|Ĥ − H|² [kg²] (sum of both runs' variances after subtraction)
    welch : the Welch settings of the subject run
    band_hz : (low, high) requested band [Hz]
    excitation_hz : (low, high) where the acceleration PSD is within 20 dB of its peak [Hz]
    accel_rms : rms of the acceleration record [m/s²]
    seat : the seat-alone estimate that was subtracted (None if none)
    source : free-form description (bag, topics)
    seat_correction : how the seat above the force sensor was removed: ``method``
        (``'seat-alone run'``, ``'seat mass'`` or ``'none'``), ``seat_mass_kg`` (the mass
        M0 subtracted as M0·a, or None), ``source`` (where M0 came from: the bag's metadata,
        the caller, the seat-alone bag) and ``declared_seat_mass_kg`` (the bag metadata's
        ``seat_mass_above_sensor_kg``, None if absent)
    """

    freq_hz: np.ndarray
    apparent_mass: np.ndarray
    coherence: np.ndarray
    variance: np.ndarray
    welch: WelchSettings
    band_hz: tuple[float, float]
    excitation_hz: tuple[float, float]
    accel_rms: float
    seat: 'ApparentMassEstimate | None' = None
    source: dict[str, Any] = field(default_factory=dict)
    seat_correction: dict[str, Any] = field(default_factory=dict)

    @property
    def magnitude(self) -> np.ndarray:
        """|F/a| [kg]."""
        return np.abs(self.apparent_mass)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase of F/a [deg], positive = force leads the acceleration."""
        return np.degrees(np.angle(self.apparent_mass))

    @property
    def std(self) -> np.ndarray:
        """Standard deviation of the complex estimate sqrt(E|Ĥ − H|²) [kg]."""
        return np.sqrt(self.variance)

    @property
    def bin_correlation(self) -> np.ndarray:
        """Correlation of the errors of bins k and k + j, j = 0, 1, 2, … (see module doc)."""
        return bin_error_correlation(self.welch.window, self.welch.nperseg)

    def summary(self) -> dict[str, Any]:
        """Headline numbers: peak magnitude and its frequency, the low-band mass, coherence."""
        i = int(np.argmax(self.magnitude))
        return {
            'peak_kg': float(self.magnitude[i]), 'peak_hz': float(self.freq_hz[i]),
            'phase_at_peak_deg': float(self.phase_deg[i]),
            'first_bin_kg': float(self.magnitude[0]), 'first_bin_hz': float(self.freq_hz[0]),
            'min_coherence': float(np.min(self.coherence)),
            'median_coherence': float(np.median(self.coherence)),
        }

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict (arrays as lists)."""
        out = {
            'band_hz': list(self.band_hz), 'excitation_hz': list(self.excitation_hz),
            'accel_rms': self.accel_rms, 'welch': self.welch.as_dict(),
            'seat_subtracted': self.seat is not None,
            'seat_correction': self.seat_correction,
            'summary': self.summary(), 'source': self.source,
            'freq_hz': self.freq_hz, 'magnitude_kg': self.magnitude,
            'phase_deg': self.phase_deg, 'real_kg': self.apparent_mass.real,
            'imag_kg': self.apparent_mass.imag, 'coherence': self.coherence,
            'std_kg': self.std,
        }
        if self.seat is not None:
            out['seat'] = {'summary': self.seat.summary(), 'source': self.seat.source,
                           'welch': self.seat.welch.as_dict(),
                           'mean_mass_kg': float(np.mean(self.seat.apparent_mass.real))}
        return out


# ----------------------------------------------------------------------------- helpers
def effective_averages(window: str, nperseg: int, noverlap: int, n_segments: int) -> float:
    """Effective number of independent averages of a Welch estimate.

    Welch (1967), overlapped segments: K / (1 + 2 Σ_{j≥1} (1 − j/K) c_j²),
    c_j = Σ w[n] w[n + jD] / Σ w².
    """
    from scipy.signal import get_window

    w = get_window(window, nperseg)
    step = nperseg - noverlap
    norm = float(np.sum(w * w))
    k = n_segments
    acc = 0.0
    j = 1
    while j < k and j * step < nperseg:
        c = float(np.sum(w[:nperseg - j * step] * w[j * step:])) / norm
        acc += (1.0 - j / k) * c * c
        j += 1
    return k / (1.0 + 2.0 * acc)


def bin_error_correlation(window: str, nperseg: int, max_lag: int = 8) -> np.ndarray:
    """Correlation coefficients ρ_j of the H1 errors of bins k and k + j (j = 0 … max_lag).

    For white noise, the DFT coefficients of one windowed segment at bins k and k + j
    correlate by c_j = |Σ w² e^{−2πi j n/N}| / Σ w²; the H1 error is a cross-spectrum of two
    independent such signals (excitation and noise), whose bin-to-bin correlation is c_j².
    Hann: ρ = [1, 4/9, 1/36, 0, …]. Assumes excitation and noise spectra flat over a few bins.
    """
    from scipy.signal import get_window

    w2 = get_window(window, nperseg) ** 2
    n = np.arange(nperseg)
    rho = np.array([abs(np.sum(w2 * np.exp(-2j * np.pi * j * n / nperseg))) / np.sum(w2)
                    for j in range(max_lag + 1)]) ** 2
    rho[rho < 1e-12] = 0.0
    return rho


def parse_band(text: str | Sequence[float] | None) -> tuple[float, float]:
    """``"0.5:8"`` (or a pair) -> (0.5, 8.0) Hz; ParameterError (quantity ``band``) if bad."""
    if text is None:
        return LAB_BAND_HZ
    if isinstance(text, str):
        parts = text.replace(',', ':').split(':')
        if len(parts) != 2:
            raise ParameterError(f'analysis band: expected LOW:HIGH in Hz (e.g. 0.5:8), got '
                                 f'{text!r}', quantity='band')
        try:
            lo, hi = float(parts[0]), float(parts[1])
        except ValueError:
            raise ParameterError(f'analysis band: expected LOW:HIGH in Hz (e.g. 0.5:8), '
                                 f'got {text!r}', quantity='band') from None
    else:
        lo, hi = (float(v) for v in text)
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0 or hi <= lo:
        raise ParameterError(f'analysis band: need 0 < LOW < HIGH Hz, got {lo}:{hi}',
                             quantity='band')
    return lo, hi


def welch_settings(n_samples: int, fs_hz: float, resolution_hz: float = DEFAULT_RESOLUTION_HZ,
                   *, overlap: float = DEFAULT_OVERLAP, window: str = DEFAULT_WINDOW,
                   min_averages: int = DEFAULT_MIN_AVERAGES, what: str = 'record'
                   ) -> WelchSettings:
    """Segment the record for a bin spacing ``resolution_hz``; SignalError if too short.

    Raises
    ------
    ParameterError : resolution/overlap/min_averages out of range.
    SignalError : fewer than ``min_averages`` segments fit in the record (message names
        ``what``, the duration found and the duration needed).
    """
    if not (math.isfinite(resolution_hz) and resolution_hz > 0):
        raise ParameterError(f'resolution must be > 0 Hz, got {resolution_hz}')
    if not 0.0 <= overlap < 1.0:
        raise ParameterError(f'overlap must be in [0, 1), got {overlap}')
    if min_averages < 1:
        raise ParameterError(f'min_averages must be >= 1, got {min_averages}')
    nperseg = int(round(fs_hz / resolution_hz))
    if nperseg < 8:
        raise ParameterError(f'resolution {resolution_hz} Hz at {fs_hz:g} Hz gives segments of '
                             f'{nperseg} samples; use a finer resolution')
    noverlap = int(round(overlap * nperseg))
    step = nperseg - noverlap
    k = 0 if n_samples < nperseg else 1 + (n_samples - nperseg) // step
    if k < min_averages:
        need_s = (nperseg + (min_averages - 1) * step) / fs_hz
        raise SignalError(
            f'{what}: {n_samples / fs_hz:.1f} s at {fs_hz:g} Hz is too short for a '
            f'{fs_hz / nperseg:g} Hz resolution ({nperseg / fs_hz:g} s segments): {k} Welch '
            f'average(s), at least {min_averages} needed, i.e. a record of {need_s:.1f} s or '
            f'more (or a coarser resolution)')
    return WelchSettings(fs_hz=float(fs_hz), nperseg=nperseg, noverlap=noverlap, window=window,
                         n_segments=int(k),
                         n_eff=effective_averages(window, nperseg, noverlap, int(k)),
                         resolution_hz=float(fs_hz) / nperseg)


def excitation_band(freq_hz: np.ndarray, psd: np.ndarray,
                    threshold_db: float = EXCITATION_THRESHOLD_DB) -> tuple[float, float]:
    """Return (low, high) [Hz] of the excitation.

    The lowest and highest bins whose PSD is within ``threshold_db`` of the peak (DC bin
    ignored).
    """
    p = np.asarray(psd, dtype=float).copy()
    p[freq_hz <= 0] = 0.0
    top = float(np.max(p))
    if not top > 0:
        return (math.nan, math.nan)
    on = np.flatnonzero(p >= top * 10.0 ** (-threshold_db / 10.0))
    return float(freq_hz[on[0]]), float(freq_hz[on[-1]])


# ----------------------------------------------------------------------------- estimation
def h1_apparent_mass(force, accel, fs_hz: float, band_hz=LAB_BAND_HZ, *,
                     resolution_hz: float = DEFAULT_RESOLUTION_HZ,
                     overlap: float = DEFAULT_OVERLAP, window: str = DEFAULT_WINDOW,
                     min_averages: int = DEFAULT_MIN_AVERAGES,
                     force_name: str = 'force', accel_name: str = 'acceleration',
                     check_excitation: bool = True) -> ApparentMassEstimate:
    """H1 estimate of the apparent mass F/a [kg] over ``band_hz``.

    Parameters
    ----------
    force : (N,) force measured by the sensor under the seat frame [N], + forward.
    accel : (N,) acceleration acting on the subject (seat accelerometer) [m/s²], sampled on
        the same clock as ``force``.
    fs_hz : sample rate [Hz].
    band_hz : (low, high) analysis band [Hz]; must lie inside the excitation and above two
        frequency bins.
    resolution_hz : bin spacing [Hz] (sets the Welch segment length).
    overlap, window, min_averages : Welch settings (module docstring).
    force_name, accel_name : how error messages name the two channels (topic names).
    check_excitation : refuse a band reaching outside the excitation (acceleration PSD more
        than 20 dB under its peak).

    Returns
    -------
    ApparentMassEstimate (no seat subtraction; see :func:`subtract_seat`).

    Raises
    ------
    SignalError : mismatched lengths, non-finite samples, record too short, band outside the
        excitation; ParameterError : bad band or Welch settings.
    """
    from scipy.signal import csd, welch

    f_ = check_signal(force, force_name)
    a_ = check_signal(accel, accel_name)
    if f_.shape != a_.shape:
        raise SignalError(f'{force_name} ({f_.size} samples) and {accel_name} ({a_.size} '
                          'samples) must have the same length on one clock')
    if not (math.isfinite(fs_hz) and fs_hz > 0):
        raise ParameterError(f'sample rate must be > 0 Hz, got {fs_hz}')
    lo, hi = parse_band(band_hz)
    ws = welch_settings(a_.size, fs_hz, resolution_hz, overlap=overlap, window=window,
                        min_averages=min_averages, what=f'{accel_name} / {force_name}')
    df = ws.resolution_hz
    if hi > fs_hz / 2.0 - df:
        raise ParameterError(f'analysis band: high edge {hi:g} Hz is at or above the Nyquist '
                             f'frequency {fs_hz / 2:g} Hz of {accel_name}', quantity='band')
    if lo < 2.0 * df - 1e-12:
        raise SignalError(f'analysis band: low edge {lo:g} Hz is below two frequency bins '
                          f'(resolution {df:g} Hz); a longer record with a finer resolution is '
                          f'needed to resolve it', quantity='band')
    kw = dict(fs=fs_hz, window=window, nperseg=ws.nperseg, noverlap=ws.noverlap,
              detrend='constant', scaling='density')
    freq, p_aa = welch(a_, **kw)
    _, p_ff = welch(f_, **kw)
    _, p_af = csd(a_, f_, **kw)       # conj(A)·F: H1 = P_aF / P_aa
    exc = excitation_band(freq, p_aa)
    if not math.isfinite(exc[0]):
        raise SignalError(f'{accel_name}: no excitation (zero acceleration)')
    if check_excitation and (lo < exc[0] - 1e-9 or hi > exc[1] + 1e-9):
        raise SignalError(
            f'analysis band {lo:g}:{hi:g} Hz reaches outside the excitation of {accel_name}, '
            f'which spans {exc[0]:g}-{exc[1]:g} Hz (acceleration PSD within '
            f'{EXCITATION_THRESHOLD_DB:g} dB of its peak); choose a band inside it',
            quantity='band')
    sel = (freq >= lo - 1e-9) & (freq <= hi + 1e-9)
    if np.count_nonzero(sel) < 2:
        raise SignalError(f'analysis band {lo:g}:{hi:g} Hz holds fewer than 2 bins at '
                          f'{df:g} Hz', quantity='band')
    h = p_af[sel] / p_aa[sel]
    denom = p_aa[sel] * p_ff[sel]
    coh = np.where(denom > 0, np.abs(p_af[sel]) ** 2 / np.where(denom > 0, denom, 1.0), 0.0)
    coh = np.clip(coh, 0.0, 1.0)
    var = _h1_variance(h, coh, ws.n_eff)
    return ApparentMassEstimate(
        freq_hz=freq[sel], apparent_mass=h, coherence=coh, variance=var, welch=ws,
        band_hz=(lo, hi), excitation_hz=exc, accel_rms=float(np.std(a_)),
        source={'force': force_name, 'accel': accel_name, 'n_samples': int(a_.size)})


def _h1_variance(h: np.ndarray, coh: np.ndarray, n_eff: float) -> np.ndarray:
    """E|Ĥ − H|² ≈ (1 − γ²)/γ² |H|² / (n_eff − 1), floored so weights stay finite."""
    g = np.clip(coh, 1e-6, 1.0 - 1e-12)
    var = (1.0 - g) / g * np.abs(h) ** 2 / max(n_eff - 1.0, 1.0)
    floor = (1e-9 * np.max(np.abs(h))) ** 2
    return np.maximum(var, floor)


def subtract_seat(subject: ApparentMassEstimate, seat: ApparentMassEstimate
                  ) -> ApparentMassEstimate:
    """Subject apparent mass = (seat + subject) − seat alone, in real and imaginary parts (§3.1).

    The seat-alone estimate is interpolated (linearly, real and imaginary parts) onto the
    subject's bins when the grids differ; its band must cover the subject's. Variances add.

    Raises
    ------
    SignalError : the seat-alone run does not cover the subject's band.
    """
    f = subject.freq_hz
    fs = seat.freq_hz
    tol = 1e-9 + 0.5 * seat.welch.resolution_hz
    if fs[0] > f[0] + tol or fs[-1] < f[-1] - tol:
        raise SignalError(f'seat-alone run ({seat.source.get("bag", "?")}) covers '
                          f'{fs[0]:g}-{fs[-1]:g} Hz, not the subject band {f[0]:g}-{f[-1]:g} Hz')
    if fs.shape == f.shape and np.allclose(fs, f, rtol=0, atol=1e-9):
        hs, vs = seat.apparent_mass, seat.variance
    else:
        hs = np.interp(f, fs, seat.apparent_mass.real) + 1j * np.interp(
            f, fs, seat.apparent_mass.imag)
        vs = np.interp(f, fs, seat.variance)
        log.info('seat-alone apparent mass interpolated from %d to %d bins', fs.size, f.size)
    return replace(subject, apparent_mass=subject.apparent_mass - hs,
                   variance=subject.variance + vs, seat=seat)


# ----------------------------------------------------------------------------- bag series
def align_channels(accel, force) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Check that two bag series were sampled on one clock; return their common span.

    The series are :class:`seat_twin.bags.io.Series`; the result is
    ``(accel_values, force_values, fs_hz, t0_ns)`` over their common span.

    Both must be uniformly sampled at the same rate (within 0.1 %) with stamps that coincide
    (to 1 % of a period) once whole-sample start offsets are trimmed.

    Raises
    ------
    SignalError : bad samples (non-finite, repeated or backward stamps), different rates,
        non-uniform sampling, stamps that do not coincide; each names the topics.
    """
    for s in (accel, force):
        s.validate(min_samples=16)
    fa, ff = accel.fs_hz, force.fs_hz
    if abs(fa - ff) > 1e-3 * max(fa, ff):
        raise SignalError(f'{accel.topic} is sampled at {fa:g} Hz and {force.topic} at {ff:g} '
                          'Hz: the apparent mass needs force and acceleration on one '
                          'acquisition clock (same rate and stamps)')
    period = 1e9 / fa
    for s in (accel, force):
        check_uniform_stamps(s.t_ns, period, f'{s.path}: topic {s.topic!r}', 'Welch spectra')
    ta, tf = accel.t_ns, force.t_ns
    offset = float(tf[0] - ta[0]) / period
    shift = int(round(offset))
    if abs(offset - shift) > 0.01:
        raise SignalError(f'stamps of {force.topic} and {accel.topic} differ by '
                          f'{(tf[0] - ta[0]) * 1e-6:.3f} ms ({offset:.2f} samples), not a whole '
                          'number of samples: the channels were not sampled simultaneously')
    ia, if_ = (shift, 0) if shift >= 0 else (0, -shift)
    n = min(ta.size - ia, tf.size - if_)
    if n < 16:
        raise SignalError(f'{force.topic} and {accel.topic} overlap by {max(n, 0)} samples only')
    dt = np.abs(ta[ia:ia + n] - tf[if_:if_ + n]).astype(float)
    if np.max(dt) > 0.01 * period:
        i = int(np.argmax(dt > 0.01 * period))
        raise SignalError(f'stamps of {force.topic} and {accel.topic} drift apart: '
                          f'{dt[i] * 1e-6:.3f} ms at common sample {i}; record both on one clock')
    if ia or if_ or n != ta.size or n != tf.size:
        log.info('aligned %s and %s on %d common samples (trimmed %d / %d at the start)',
                 accel.topic, force.topic, n, ia, if_)
    return (accel.values[ia:ia + n], force.values[if_:if_ + n], fa, int(ta[ia]))


#: Key of a shaker bag's metadata giving the seat mass above the force sensor [kg].
SEAT_MASS_KEY = 'seat_mass_above_sensor_kg'


def declared_seat_mass(path) -> float | None:
    """Seat mass above the force sensor [kg] that a bag's metadata declares (None if none).

    Parameters
    ----------
    path : str or Path
        Shaker-test bag; its rosbag2 custom data key :data:`SEAT_MASS_KEY`.

    Returns
    -------
    float or None
        The mass, or None when the bag does not declare it.

    Raises
    ------
    ParameterError
        The declared value is not a finite number >= 0 (names the bag and the key).
    """
    from seat_twin.bags.io import read_metadata

    meta = read_metadata(path)
    if SEAT_MASS_KEY not in meta:
        return None
    try:
        m0 = float(meta[SEAT_MASS_KEY])
    except (TypeError, ValueError):
        m0 = math.nan
    if not (math.isfinite(m0) and m0 >= 0):
        raise ParameterError(f'{path}: metadata {SEAT_MASS_KEY} = {meta[SEAT_MASS_KEY]!r} is not '
                             'a mass >= 0 kg', quantity='seat_mass')
    return m0


def apparent_mass_from_bag(path, accel_topic: str, force_topic: str, band_hz=LAB_BAND_HZ, *,
                           accel_field: str = 'accel.linear.x',
                           force_field: str = 'wrench.force.x',
                           resolution_hz: float = DEFAULT_RESOLUTION_HZ,
                           seat_bag=None, seat_bag_accel_topic: str | None = None,
                           seat_bag_force_topic: str | None = None,
                           min_averages: int = DEFAULT_MIN_AVERAGES,
                           seat_mass_kg: float | None = None) -> ApparentMassEstimate:
    """Apparent mass [kg] of the subject of a shaker-test bag (§3.1).

    The force sensor under the seat frame also carries the seat above it (M0): its apparent
    mass is removed, from the first of

    1. ``seat_bag``: the seat-alone run, subtracted in real and imaginary parts (the paper);
    2. ``seat_mass_kg``: the force minus M0·a (a rigid seat: its apparent mass is M0 at every
       frequency); 0 = the sensor carries the subject only;
    3. the bag's metadata ``seat_mass_above_sensor_kg``, subtracted as in 2.

    Without any of them the estimate would be that of seat + subject, silently wrong as the
    subject's: a :class:`~seat_twin.errors.ParameterError` (quantity ``seat_mass``) asks for
    one.

    Parameters
    ----------
    path : str or Path
        Bag with the subject run.
    accel_topic, force_topic : str
        AccelStamped / Imu topic of the seat accelerometer [m/s²] and WrenchStamped topic of
        the seat-frame force sensor [N].
    band_hz : (float, float) or str
        Analysis band [Hz].
    accel_field, force_field : str
        Fields read (``accel.linear.x`` is also accepted for Imu).
    resolution_hz : float
        Bin spacing [Hz].
    seat_bag : str or Path, optional
        Bag of the seat-alone run (same topics unless ``seat_*_topic`` given).
    seat_bag_accel_topic, seat_bag_force_topic : str, optional
        Topics of the seat-alone bag.
    min_averages : int
        Least number of Welch segments accepted.
    seat_mass_kg : float, optional
        Seat mass above the force sensor [kg], instead of a seat-alone run.

    Returns
    -------
    ApparentMassEstimate
        With ``seat_correction`` saying how the seat was removed.

    Raises
    ------
    BagError
        Missing bag/topic/field.
    ParameterError
        Both ``seat_bag`` and ``seat_mass_kg``, a negative mass, or no way to remove the seat
        (quantity ``seat_mass``).
    SignalError
        See :func:`align_channels`, :func:`h1_apparent_mass`.
    """
    from seat_twin.bags.io import read_many

    declared = declared_seat_mass(path)
    if seat_bag is not None and seat_mass_kg is not None:
        raise ParameterError('seat correction: both a seat-alone run and a seat mass given; '
                             'give one', quantity='seat_mass')
    if seat_mass_kg is not None and not (math.isfinite(seat_mass_kg) and seat_mass_kg >= 0):
        raise ParameterError(f'seat mass above the force sensor must be >= 0 kg, got '
                             f'{seat_mass_kg}', quantity='seat_mass')
    if seat_bag is not None:
        corr = {'method': 'seat-alone run', 'seat_mass_kg': None, 'source': str(seat_bag)}
        m0 = 0.0
    elif seat_mass_kg is not None:
        m0 = float(seat_mass_kg)
        corr = {'method': 'seat mass' if m0 > 0 else 'none', 'seat_mass_kg': m0,
                'source': 'given'}
    elif declared is not None:
        m0 = declared
        corr = {'method': 'seat mass', 'seat_mass_kg': m0,
                'source': f'metadata {SEAT_MASS_KEY} of {path}'}
        log.info('%s: subtracting the declared seat mass %g kg x acceleration from the force',
                 path, m0)
    else:
        raise ParameterError(
            f'{path}: the force sensor carries the seat above it too, and the bag does not say '
            f'how heavy it is (no {SEAT_MASS_KEY} in its metadata): without it the result is '
            'the apparent mass of seat + subject; give the seat-alone run, or the seat mass '
            '(0 if the sensor carries the subject only)', quantity='seat_mass')
    corr['declared_seat_mass_kg'] = declared
    est = _one_bag(read_many, path, accel_topic, force_topic, accel_field, force_field,
                   band_hz, resolution_hz, min_averages, m0)
    est = replace(est, seat_correction=corr)
    if seat_bag is None:
        return est
    seat = _one_bag(read_many, seat_bag, seat_bag_accel_topic or accel_topic,
                    seat_bag_force_topic or force_topic, accel_field, force_field,
                    est.band_hz, resolution_hz, min_averages, 0.0)
    out = subtract_seat(est, seat)
    mean_seat = float(np.mean(seat.apparent_mass.real))
    corr['seat_alone_mean_kg'] = mean_seat
    if declared is not None and abs(mean_seat - declared) > 0.1 * max(declared, 1.0):
        log.warning('%s declares %g kg of seat above the force sensor, but the seat-alone run '
                    '%s measures %.3g kg (mean real part): check that the two runs are of the '
                    'same seat', path, declared, seat_bag, mean_seat)
    return out


def _one_bag(read_many, path, accel_topic, force_topic, accel_field, force_field, band_hz,
             resolution_hz, min_averages, seat_mass_kg: float = 0.0) -> ApparentMassEstimate:
    acc, frc = read_many(path, [(accel_topic, accel_field), (force_topic, force_field)])
    a, f, fs, t0 = align_channels(acc, frc)
    if seat_mass_kg:
        f = f - seat_mass_kg * a      # the rigid seat above the sensor: its force is M0·a
    est = h1_apparent_mass(f, a, fs, band_hz, resolution_hz=resolution_hz,
                           min_averages=min_averages, force_name=f'{force_topic} ({path})',
                           accel_name=f'{accel_topic} ({path})')
    return replace(est, source={**est.source, 'bag': str(path), 'accel_topic': accel_topic,
                                'force_topic': force_topic, 'start_ns': t0,
                                'notes': list(acc.notes)})


__all__ = ['ApparentMassEstimate', 'WelchSettings', 'h1_apparent_mass', 'subtract_seat',
           'apparent_mass_from_bag', 'align_channels', 'welch_settings', 'effective_averages',
           'bin_error_correlation', 'excitation_band', 'parse_band', 'LAB_BAND_HZ',
           'DEFAULT_RESOLUTION_HZ', 'declared_seat_mass', 'SEAT_MASS_KEY']
