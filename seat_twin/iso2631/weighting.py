"""Frequency weightings of ISO 2631-1:1997 Annex A: analogue definition and digital realisation.

Analogue definition (ISO 2631-1:1997 Annex A, eqs. (A.1)-(A.5)), with ``s = j 2 pi f`` and
``w_i = 2 pi f_i``::

    band-limiting high-pass   H_h(s) = s^2 / (s^2 + sqrt(2) w1 s + w1^2)
    band-limiting low-pass    H_l(s) = w2^2 / (s^2 + sqrt(2) w2 s + w2^2)
    a-v transition            H_t(s) = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)
    upward step               H_s(s) = (w5/w6)^2 (1 + s/(Q5 w5) + s^2/w5^2)
                                                 / (1 + s/(Q6 w6) + s^2/w6^2)
    weighting                 W(s)   = K H_h H_l H_t H_s

A frequency given as ``inf`` removes its term (``f3 = inf``: numerator of H_t is 1;
``f4 = inf``: no H_t; ``f5 = f6 = inf``: no H_s). The parameters (Table A.2 of ISO 2631-1, and
ISO 2631-4 for Wb) are data: ``seat_twin/iso2631/data/weighting_parameters.csv``.

Digital realisation (:func:`digital_sos`), second-order sections for ``scipy.signal.sosfilt``:

1. each analogue section is mapped by the bilinear transform with its corner pre-warped
   (``scipy.signal.bilinear`` at ``fs' = pi f0 / tan(pi f0 / fs)``, so the section's natural
   frequency ``f0`` -- f1, f2, f4 or f6 -- maps exactly; ``f0`` is clipped at 0.4 fs);
2. the frequency warping that remains above ~20 Hz (the 1/f slope of the a-v transition is
   compressed towards Nyquist: -5.8 % at 80 Hz for Wd at fs = 500 Hz, -1.4 % at 1 kHz) is
   removed by a linear-phase FIR equaliser appended as extra section(s): magnitude
   ``E(f) = 1 + sum_k 2 c_k (1 - cos(2 pi k f / fs))``, k = 1..m, so ``E(0) = 1`` exactly; the
   ``c_k`` are the linear least-squares fit of |analogue| / |bilinear| (relative error) over
   0 < f <= min(90 Hz, 0.35 fs). m = 1 (3 taps ``[-c, 1 + 2c, -c]``, one section) when that
   leaves <= 0.5 % on the fit grid, else m = 2 (5 taps, two sections); in practice m = 2 below
   fs = 1 kHz and m = 1 from 1 kHz up.
3. *wide design*, below fs = 4 f2 (400 Hz): the fit grid reaches min(90 Hz, 0.45 fs) and m
   goes up to 8 (the fewest taps that leave <= 0.5 %); below 2.5 f2 (250 Hz) the band-limiting
   low-pass is not mapped at all (its bilinear double zero at Nyquist would pull 80 Hz down by
   30 % at fs = 200 Hz) and the equaliser fits the analogue magnitude with it. The phase of
   that low-pass is then missing (up to 72 deg at 80 Hz at 200-249 Hz; no effect on rms, VDV
   of stationary random vibration or MSDV, a small one on peaks of shocks).
4. *low rate*, below fs = 2 f2 (200 Hz; e.g. a 50 Hz IMU), only with ``low_rate=True``: as
   the wide design, and the weighting is evaluated up to :func:`supported_band_hi_hz` only
   (the highest one-third-octave band with its upper edge <= 0.4 fs: 15.8 Hz at 50 Hz).
   Below 200 Hz, Wf's fit grid stops at 4 Hz.

The equaliser delays the output by exactly m samples (:func:`digital_delay_samples`), a pure
delay that leaves rms, running rms, MTVV, VDV, crest factor and SEAT unchanged. Filtering is
``scipy.signal.sosfilt``; nothing is hand-rolled.

Measured error, max over 0.5-80 Hz (400 log-spaced points; low rates up to the supported top)
of ``| |H_d| / |H_a| - 1 |``, and of the phase difference after removing the delay;
``python -m seat_twin.iso2631``::

    fs [Hz]   band [Hz]   Wd       Wk       Wc       (phase)     Wf 0.02-4 Hz
    50        0.5-15.8    0.83 %   1.13 %   0.87 %   (11 deg)    0.27 %
    100       0.5-31.6    0.81 %   0.85 %   0.83 %   (25 deg)    0.03 %
    200       0.5-80      1.24 %   1.23 %   1.23 %   (72 deg)    0.67 %
    250       0.5-80      0.12 %   0.17 %   0.19 %   (29 deg)    0.43 %
    300       0.5-80      0.16 %   0.31 %   0.18 %   (17 deg)    0.15 %
    400       0.5-80      0.77 %   0.71 %   0.75 %   (8.7 deg)   0.02 %
    500       0.5-80      0.45 %   0.41 %   0.44 %   (5.3 deg)   0.004 %
    1000      0.5-80      0.14 %   0.14 %   0.14 %   (1.2 deg)   0.002 %

Plain pre-warped bilinear (``equalise=False``): Wd 5.8 % at 500 Hz, 1.4 % at 1 kHz. Wf above
4 Hz is below 1e-4 of its peak (1e-9 at 80 Hz), so its relative error there has no practical
weight. On records (3-axis random, 60 s, 200-2000 Hz) the weighted rms, VDV, MTVV and MSDV are
within 0.4 % of the analogue weighting (``test/test_iso2631_evaluator.py``).

References: ISO 2631-1:1997 clause 6.4 and Annex A; ISO 2631-4:2001 Annex A (Wb).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy import signal

from seat_twin.checks import check_signal
from seat_twin.errors import ParameterError, SignalError

DATA_FILE = Path(__file__).resolve().parent / 'data' / 'weighting_parameters.csv'

_PREWARP_MAX_FRACTION_OF_FS = 0.4
_EQUALISER_MAX_FRACTION_OF_FS = 0.35
_EQUALISER_BAND_HI_HZ = 90.0
_EQUALISER_TARGET_ERROR = 0.005
_WIDE_DESIGN_BELOW_F2_MULTIPLE = 4.0
_EQUALISER_BAND_MULTIPLE = 8.0
_NARROW_FIT_BELOW_FS_HZ = 200.0
_LOW_PASS_LEFT_OUT_BELOW_F2_MULTIPLE = 2.5
_WIDE_EQUALISER_MAX_FRACTION_OF_FS = 0.45
_WIDE_EQUALISER_MAX_HALF_LENGTH = 8


@dataclass(frozen=True)
class WeightingParameters:
    """Parameters of one frequency weighting (ISO 2631-1:1997 Table A.2).

    Frequencies in Hz (``math.inf`` = term absent), Q factors and ``gain`` K dimensionless;
    ``band_lo_hz``-``band_hi_hz`` is the range the weighting is applied over (clause 6.4.1).
    """

    name: str
    f1_hz: float
    f2_hz: float
    f3_hz: float
    f4_hz: float
    q4: float
    f5_hz: float
    q5: float
    f6_hz: float
    q6: float
    gain: float
    band_lo_hz: float
    band_hi_hz: float

    @property
    def min_fs_hz(self) -> float:
        """Lowest sample rate, Hz, the digital filter accepts: twice the low-pass corner f2."""
        return 2.0 * self.f2_hz


def _float(text: str) -> float:
    text = text.strip()
    return math.nan if text == '' else float(text)


@lru_cache(maxsize=1)
def _load_table() -> dict[str, WeightingParameters]:
    rows = [line for line in DATA_FILE.read_text().splitlines()
            if line.strip() and not line.lstrip().startswith('#')]
    table = {}
    for row in csv.DictReader(rows):
        params = WeightingParameters(
            name=row['weighting'], f1_hz=_float(row['f1']), f2_hz=_float(row['f2']),
            f3_hz=_float(row['f3']), f4_hz=_float(row['f4']), q4=_float(row['Q4']),
            f5_hz=_float(row['f5']), q5=_float(row['Q5']), f6_hz=_float(row['f6']),
            q6=_float(row['Q6']), gain=_float(row['K']),
            band_lo_hz=_float(row['band_lo_hz']), band_hi_hz=_float(row['band_hi_hz']))
        table[params.name] = params
    return table


def weighting_names() -> tuple[str, ...]:
    """Names of the available weightings, in the order of the data file."""
    return tuple(_load_table())


def weighting_parameters(name: str) -> WeightingParameters:
    """Parameters of weighting ``name`` (case-insensitive, e.g. ``'Wd'`` or ``'wd'``).

    Raises
    ------
    ParameterError
        unknown name (the message lists the known ones).
    """
    table = _load_table()
    for key, params in table.items():
        if isinstance(name, str) and key.lower() == name.strip().lower():
            return params
    raise ParameterError(f'frequency weighting {name!r} is unknown; expected one of '
                         f'{", ".join(table)} (ISO 2631-1 Annex A, ISO 2631-4 for Wb)')


def analog_sections(name: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """Return the analogue weighting as a cascade of second-order sections in s (rad/s).

    Returns
    -------
    list of tuple of numpy.ndarray
        ``(b, a)`` per section, polynomial coefficients in s, highest power first, each of
        length 3; the gain K is folded into the first section. Product of all sections = W(s).
    """
    p = weighting_parameters(name)
    w = lambda f_hz: 2.0 * math.pi * f_hz  # noqa: E731 - rad/s
    sections = [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, math.sqrt(2.0) * w(p.f1_hz), w(p.f1_hz) ** 2])),
        (np.array([0.0, 0.0, w(p.f2_hz) ** 2]),
         np.array([1.0, math.sqrt(2.0) * w(p.f2_hz), w(p.f2_hz) ** 2])),
    ]
    if math.isfinite(p.f4_hz):
        zero = 1.0 / w(p.f3_hz) if math.isfinite(p.f3_hz) else 0.0
        sections.append((np.array([0.0, zero, 1.0]),
                         np.array([1.0 / w(p.f4_hz) ** 2, 1.0 / (p.q4 * w(p.f4_hz)), 1.0])))
    if math.isfinite(p.f5_hz) and math.isfinite(p.f6_hz):
        step = (p.f5_hz / p.f6_hz) ** 2
        sections.append((step * np.array([1.0 / w(p.f5_hz) ** 2, 1.0 / (p.q5 * w(p.f5_hz)), 1.0]),
                         np.array([1.0 / w(p.f6_hz) ** 2, 1.0 / (p.q6 * w(p.f6_hz)), 1.0])))
    b0, a0 = sections[0]
    sections[0] = (b0 * p.gain, a0)
    return sections


def _section_natural_frequency_hz(a: np.ndarray) -> float:
    """Undamped natural frequency, Hz, of a denominator ``a2 s^2 + a1 s + a0``."""
    return math.sqrt(a[2] / a[0]) / (2.0 * math.pi)


def analog_response(name: str, freq_hz) -> np.ndarray:
    """Complex analogue weighting W(j 2 pi f) of ISO 2631-1 Annex A (dimensionless).

    Parameters
    ----------
    name
        weighting name (see :func:`weighting_names`).
    freq_hz
        frequency or array of frequencies, Hz (any shape, >= 0).

    Returns
    -------
    numpy.ndarray of complex
        Of the shape of ``freq_hz``; ``abs()`` gives the weighting factor of ISO 2631-1
        Tables 3 and 4.
    """
    f = np.asarray(freq_hz, dtype=np.float64)
    s = 2j * np.pi * f
    out = np.ones(f.shape, dtype=np.complex128)
    for b, a in analog_sections(name):
        out *= np.polyval(b, s) / np.polyval(a, s)
    return out


#: A low-rate evaluation keeps the one-third-octave bands whose upper edge is at or below this
#: fraction of the sample rate (the bilinear design is within ~1 % there, module docstring).
LOW_RATE_EDGE_FRACTION_OF_FS = 0.4
#: A low-rate evaluation needs at least the bands up to this centre frequency, Hz.
LOW_RATE_MIN_TOP_HZ = 2.0


def _third_octave_centres_hz() -> np.ndarray:
    """Exact base-10 one-third-octave mid-band frequencies 0.1-100 Hz (IEC 61260-1)."""
    return 1000.0 * 10.0 ** (np.arange(-40, -9) / 10.0)


def supported_band_hi_hz(name: str, fs_hz: float) -> float:
    """Top of the band, Hz, over which weighting ``name`` is evaluated at sample rate ``fs_hz``.

    Parameters
    ----------
    name : str
        Weighting name (see :func:`weighting_names`).
    fs_hz : float
        Sample rate, Hz (finite, > 0).

    Returns
    -------
    float
        ``band_hi_hz`` of the weighting (80 Hz; 0.5 Hz for Wf) when ``fs_hz`` reaches
        :attr:`WeightingParameters.min_fs_hz`. Below it (a *low-rate* record, e.g. a 50 Hz IMU),
        the exact mid-band frequency of the highest one-third-octave band (IEC 61260-1, base
        10) whose upper edge ``f_m 10^(1/20)`` is at or below 0.4 fs: 15.85 Hz (nominal 16 Hz)
        at 50 Hz, 31.6 Hz (31.5) at 100 Hz. A low-rate record holds nothing above fs / 2, so
        ISO 2631-1's 0.5-80 Hz band is not covered: the values are those of the lower band.
    """
    p = weighting_parameters(name)
    fs = float(fs_hz)
    if fs >= p.min_fs_hz:
        return p.band_hi_hz
    centres = _third_octave_centres_hz()
    ok = centres[centres * 10 ** 0.05 <= LOW_RATE_EDGE_FRACTION_OF_FS * fs]
    ok = ok[ok <= p.band_hi_hz * 1.001]
    return float(ok[-1]) if ok.size else math.nan


def check_sample_rate(name: str, fs_hz: float, *, low_rate: bool = False) -> float:
    """Return ``fs_hz`` as float if the digital weighting ``name`` can run at it.

    Parameters
    ----------
    name : str
        Weighting name.
    fs_hz : float
        Sample rate, Hz.
    low_rate : bool
        Accept a rate below :attr:`WeightingParameters.min_fs_hz` (the weighting is then
        evaluated up to :func:`supported_band_hi_hz` only), down to the rate whose band reaches
        ``LOW_RATE_MIN_TOP_HZ``.

    Returns
    -------
    float
        The sample rate, Hz.

    Raises
    ------
    SignalError
        fs not finite and positive; below ``min_fs_hz`` without ``low_rate``; too low even for
        a low-rate evaluation.
    """
    p = weighting_parameters(name)
    try:
        fs = float(fs_hz)
    except (TypeError, ValueError) as exc:
        raise SignalError(f'sample rate fs_hz={fs_hz!r} for weighting {p.name}: expected a '
                          'number in Hz', quantity='fs_hz') from exc
    if not math.isfinite(fs) or fs <= 0:
        raise SignalError(f'sample rate fs_hz={fs!r} for weighting {p.name}: expected a finite '
                          'positive number in Hz', quantity='fs_hz')
    if fs < p.min_fs_hz:
        if not low_rate:
            raise SignalError(
                f'sample rate {fs:g} Hz is too low for weighting {p.name} over its full band '
                f'({p.band_lo_hz:g}-{p.band_hi_hz:g} Hz): it needs fs >= {p.min_fs_hz:g} Hz '
                f'(Nyquist at or above its band-limiting corner f2 = {p.f2_hz:g} Hz). Evaluate '
                'the lower band the rate supports (low-rate evaluation), or resample the record '
                f'to >= {p.min_fs_hz:g} Hz (it adds no content above {fs / 2:g} Hz)',
                quantity='fs_hz')
        top = supported_band_hi_hz(p.name, fs)
        if not (top >= LOW_RATE_MIN_TOP_HZ * 0.99):
            need = LOW_RATE_MIN_TOP_HZ * 10 ** 0.05 / LOW_RATE_EDGE_FRACTION_OF_FS
            raise SignalError(f'sample rate {fs:g} Hz is too low even for a low-rate '
                              f'evaluation of weighting {p.name}: it needs fs >= {need:.3g} Hz '
                              f'(bands up to {LOW_RATE_MIN_TOP_HZ:g} Hz)', quantity='fs_hz')
    return fs


def _equaliser_taps(sos: np.ndarray, p: WeightingParameters, fs_hz: float,
                    half_length: int, f_top: float) -> tuple[np.ndarray, float]:
    """Fit the symmetric FIR equaliser with ``half_length`` free coefficients.

    Magnitude ``E(f) = 1 + sum_k 2 c_k (1 - cos(2 pi k f / fs))`` (so E(0) = 1 exactly), fitted
    by linear least squares to the ratio |analogue| / |bilinear| on the relative error over
    0 < f <= min(90 Hz, 0.35 fs). Returns (taps, max relative error left on the fit grid).
    """
    f = np.linspace(0.0, f_top, 801)[1:]
    _, h_bilinear = signal.sosfreqz(sos, worN=f, fs=fs_hz)
    ratio = np.abs(analog_response(p.name, f)) / np.abs(h_bilinear)
    k = np.arange(1, half_length + 1)
    basis = 2.0 * (1.0 - np.cos(2.0 * np.pi * np.outer(f, k) / fs_hz))
    # minimise sum(((1 + basis c) / ratio - 1)^2): linear in c
    c, *_ = np.linalg.lstsq(basis / ratio[:, None], 1.0 - 1.0 / ratio, rcond=None)
    residual = float(np.max(np.abs((1.0 + basis @ c) / ratio - 1.0)))
    taps = np.concatenate([-c[::-1], [1.0 + 2.0 * np.sum(c)], -c])
    return taps, residual


def _wide_design(p: WeightingParameters, fs_hz: float) -> bool:
    """Tell whether fs is below 4 f2 (400 Hz), where the equaliser fits up to 0.45 fs."""
    return fs_hz < _WIDE_DESIGN_BELOW_F2_MULTIPLE * p.f2_hz


def _equaliser_sections(sos: np.ndarray, p: WeightingParameters,
                        fs_hz: float) -> tuple[np.ndarray, int]:
    """Equaliser as second-order sections, and its delay in samples.

    From fs = 4 f2 (400 Hz) up: 3 taps (one section, delay 1), or 5 taps (two sections, delay
    2) when 3 taps leave more than 0.5 % on the fit grid (0 < f <= min(90 Hz, 0.35 fs)): in
    practice 5 taps below 1 kHz, 3 taps from 1 kHz up. Below 4 f2 (the *wide* design, module
    docstring) the fit grid reaches min(90 Hz, 0.45 fs) and up to 17 taps (delay <= 8 samples)
    are allowed, the fewest that leave <= 0.5 %.
    """
    # below 200 Hz, Wf (band 0.1-0.5 Hz) is fitted up to 4 Hz only (above, it is < 1e-4 of
    # its peak): a fit grid reaching 0.35 fs would leave 7 % at 4 Hz for fs = 50 Hz
    band_top = _EQUALISER_BAND_HI_HZ
    if fs_hz < _NARROW_FIT_BELOW_FS_HZ:
        band_top = min(band_top, _EQUALISER_BAND_MULTIPLE * p.band_hi_hz)
    if _wide_design(p, fs_hz):
        f_top = min(band_top, _WIDE_EQUALISER_MAX_FRACTION_OF_FS * fs_hz)
        halves = range(1, _WIDE_EQUALISER_MAX_HALF_LENGTH + 1)
    else:
        f_top = min(band_top, _EQUALISER_MAX_FRACTION_OF_FS * fs_hz)
        halves = range(1, 3)
    for half in halves:
        taps, residual = _equaliser_taps(sos, p, fs_hz, half, f_top)
        if residual <= _EQUALISER_TARGET_ERROR:
            break
    if half == 1:
        return np.array([[taps[0], taps[1], taps[2], 1.0, 0.0, 0.0]]), 1
    return signal.tf2sos(taps, np.r_[1.0, np.zeros(taps.size - 1)]), half


def digital_delay_samples(name: str, fs_hz: float, *, equalise: bool = True,
                          low_rate: bool = False) -> int:
    """Pure delay, in samples, of :func:`digital_sos` relative to the analogue weighting.

    The linear-phase equaliser of (2 m + 1) taps delays by m samples: 2 below fs = 1 kHz, 1 from
    1 kHz up (all weightings); 0 without the equaliser. The delay changes no metric (rms,
    MTVV, VDV, crest factor, SEAT).
    """
    p = weighting_parameters(name)
    fs = check_sample_rate(p.name, fs_hz, low_rate=low_rate)
    return _digital_sos_cached(p.name, fs, bool(equalise))[1]


@lru_cache(maxsize=64)
def _digital_sos_cached(name: str, fs_hz: float, equalise: bool) -> tuple[np.ndarray, int]:
    p = weighting_parameters(name)
    sections = analog_sections(name)
    if fs_hz < _LOW_PASS_LEFT_OUT_BELOW_F2_MULTIPLE * p.f2_hz:
        # the band-limiting low-pass at f2 is not mapped by the bilinear transform (its double
        # zero at Nyquist would pull the response down towards fs / 2); the equaliser fits the
        # analogue magnitude, low-pass included, up to 0.45 fs instead (module docstring)
        sections = [sections[0]] + sections[2:]
    sos = []
    for b, a in sections:
        f0 = min(_section_natural_frequency_hz(a), _PREWARP_MAX_FRACTION_OF_FS * fs_hz)
        fs_prewarped = math.pi * f0 / math.tan(math.pi * f0 / fs_hz)
        bz, az = signal.bilinear(b, a, fs=fs_prewarped)
        sos.append(np.concatenate([bz, az]) / az[0])
    sos = np.array(sos)
    delay = 0
    if equalise:
        eq_sections, delay = _equaliser_sections(sos, p, fs_hz)
        sos = np.vstack([sos, eq_sections])
    sos.setflags(write=False)
    return sos, delay


def digital_sos(name: str, fs_hz: float, *, equalise: bool = True,
                low_rate: bool = False) -> np.ndarray:
    """Second-order sections of the digital weighting at sample rate ``fs_hz``.

    Parameters
    ----------
    name
        weighting name (see :func:`weighting_names`).
    fs_hz
        sample rate, Hz, >= twice the weighting's f2 (200 Hz for all but Wf).
    equalise
        append the 3-tap equaliser section (module docstring); False gives the plain
        pre-warped bilinear design (for comparison).
    low_rate
        accept fs below the weighting's ``min_fs_hz`` (see
        :func:`supported_band_hi_hz`); the band-limiting low-pass above Nyquist is left out.

    Returns
    -------
    numpy.ndarray, shape (n_sections, 6), float64
        Second-order sections for ``scipy.signal.sosfilt`` (a fresh writable copy).

    Raises
    ------
    ParameterError
        unknown weighting. SignalError: sample rate too low or not finite.
    """
    p = weighting_parameters(name)
    fs = check_sample_rate(p.name, fs_hz, low_rate=low_rate)
    return np.array(_digital_sos_cached(p.name, fs, bool(equalise))[0])


def digital_response(name: str, freq_hz, fs_hz: float, *, equalise: bool = True,
                     low_rate: bool = False) -> np.ndarray:
    """Complex response of :func:`digital_sos` at ``freq_hz`` (Hz), including its delay."""
    f = np.asarray(freq_hz, dtype=np.float64)
    sos = digital_sos(name, fs_hz, equalise=equalise, low_rate=low_rate)
    _, h = signal.sosfreqz(sos, worN=f.ravel(), fs=fs_hz)
    return h.reshape(f.shape)


def digital_error(name: str, fs_hz: float, f_lo_hz: float = 0.5, f_hi_hz: float = 80.0,
                  n_points: int = 400, *, equalise: bool = True,
                  low_rate: bool = False) -> dict[str, float]:
    """Largest deviation of the digital weighting from the analogue one over a band.

    Returns
    -------
    dict of str to float
        ``{'max_rel_magnitude_error': ..., 'max_phase_error_deg': ...}``: max over
        ``n_points`` log-spaced frequencies of ``| |H_d| / |H_a| - 1 |`` and of the phase
        difference after removing the :func:`digital_delay_samples` delay (degrees).
    """
    f = np.geomspace(f_lo_hz, min(f_hi_hz, 0.5 * fs_hz), n_points)
    h_a = analog_response(name, f)
    h_d = digital_response(name, f, fs_hz, equalise=equalise, low_rate=low_rate)
    delay = digital_delay_samples(name, fs_hz, equalise=equalise, low_rate=low_rate)
    phase = np.angle(h_d / h_a * np.exp(2j * np.pi * f / fs_hz * delay))
    return {'max_rel_magnitude_error': float(np.max(np.abs(np.abs(h_d) / np.abs(h_a) - 1.0))),
            'max_phase_error_deg': float(np.degrees(np.max(np.abs(phase))))}


class WeightingFilter:
    """Streaming digital weighting: ``process`` chunks of any size, state carried across.

    Feeding a record in chunks gives the same output as one call on the whole record (both
    start from rest). Input and output in the same unit (m/s^2 for acceleration).

    Parameters
    ----------
    name
        weighting name (see :func:`weighting_names`).
    fs_hz
        sample rate, Hz.
    low_rate
        accept a rate below the weighting's ``min_fs_hz``; the weighting then covers
        ``band_lo_hz``-``band_hi_hz`` with ``band_hi_hz`` = :func:`supported_band_hi_hz`.

    Attributes
    ----------
    band_hi_hz
        top of the band evaluated, Hz (80 Hz at full rate; Wf 0.5 Hz).
    low_rate
        True when the rate is below ``min_fs_hz`` (band reduced).

    Raises
    ------
    ParameterError
        unknown weighting. SignalError: sample rate too low.
    """

    def __init__(self, name: str, fs_hz: float, *, low_rate: bool = False) -> None:
        self.params = weighting_parameters(name)
        self.name = self.params.name
        self.fs_hz = check_sample_rate(self.name, fs_hz, low_rate=low_rate)
        self.low_rate = self.fs_hz < self.params.min_fs_hz
        self.band_hi_hz = supported_band_hi_hz(self.name, self.fs_hz)
        self.sos = digital_sos(self.name, self.fs_hz, low_rate=low_rate)
        self._zi = np.zeros((self.sos.shape[0], 2))
        self.n_samples = 0

    def reset(self) -> None:
        """Return to rest (zero state), as at construction."""
        self._zi[:] = 0.0
        self.n_samples = 0

    def process(self, chunk) -> np.ndarray:
        """Weight one chunk (1-D, any length incl. 0) and return the weighted samples.

        Raises
        ------
        SignalError
            non-finite samples (the state is left untouched).
        """
        x = check_signal(chunk, f'{self.name} filter input', allow_empty=True)
        if x.size == 0:
            return x.copy()
        y, self._zi = signal.sosfilt(self.sos, x, zi=self._zi)
        self.n_samples += x.size
        return y


def apply_weighting(signal_values, fs_hz: float, name: str) -> np.ndarray:
    """Frequency-weight a whole record (filter starting from rest).

    Parameters
    ----------
    signal_values
        (N,) samples, e.g. acceleration in m/s^2.
    fs_hz
        sample rate, Hz.
    name
        weighting name (see :func:`weighting_names`).

    Returns
    -------
    numpy.ndarray, shape (N,)
        Weighted samples, same unit.

    Raises
    ------
    SignalError
        empty record, non-finite samples, sample rate too low.
    ParameterError
        unknown weighting.
    """
    x = check_signal(signal_values, 'signal')
    return WeightingFilter(name, fs_hz).process(x)
