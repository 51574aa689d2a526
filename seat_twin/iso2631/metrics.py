"""Evaluation of a frequency-weighted acceleration: ISO 2631-1:1997 clause 6.

All functions take the **weighted** acceleration ``a_w(t)`` (m/s^2, uniformly sampled at
``fs_hz``) except :func:`evaluate`, which weights first.

- overall weighted rms ``a_w`` (6.2.1, eq. (1)): ``sqrt(mean(a_w^2))``, m/s^2;
- crest factor (6.2.1): ``max|a_w| / a_w``;
- running rms (6.3.1, exponential form of eq. (2), integration time ``tau = 1 s``)::

      a_w(t0) = [ (1/tau) * integral_{-inf}^{t0} a_w(t)^2 exp((t - t0)/tau) dt ]^(1/2)

  discretised as the one-pole recursion ``m[n] = e m[n-1] + (1 - e) a_w[n]^2`` with
  ``e = exp(-1 / (fs tau))`` (exact for a^2 held constant over each sample interval, unit gain
  at 0 Hz, so a stationary signal settles at its rms), starting from ``m = 0`` at the first
  sample; :class:`RunningRms` carries ``m`` across chunks;
- MTVV (6.3.1): the maximum of the running rms over the record, m/s^2;
- VDV (6.3.2): ``(integral a_w^4 dt)^(1/4)`` = ``(sum a_w^4 / fs)^(1/4)``, m/s^1.75;
- ratios (6.3.3): ``MTVV / a_w`` and ``VDV / (a_w T^(1/4))``; above 1.5 and
  1.75 respectively the basic method may underestimate the effect of shocks and the additional
  method shall be reported as well.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import signal

from seat_twin.checks import check_sample_rate_hz, check_signal
from seat_twin.errors import ParameterError
from seat_twin.iso2631.weighting import WeightingFilter, weighting_parameters

#: ISO 2631-1:1997 6.3.3: MTVV / a_w above this => additional method required.
MTVV_RATIO_THRESHOLD = 1.5
#: ISO 2631-1:1997 6.3.3: VDV / (a_w T^(1/4)) above this => additional method required.
VDV_RATIO_THRESHOLD = 1.75
#: ISO 2631-1:1997 6.3.1: integration time of the running rms recommended for MTVV, s.
RUNNING_RMS_TAU_S = 1.0


def _check_tau(tau_s: float) -> float:
    tau = float(tau_s)
    if not math.isfinite(tau) or tau <= 0:
        raise ParameterError(f'running-rms integration time tau_s={tau_s!r}: expected a finite '
                             'positive number of seconds (ISO 2631-1 6.3.1 recommends 1 s)')
    return tau


def weighted_rms(weighted) -> float:
    """Overall weighted rms a_w, m/s^2 (ISO 2631-1:1997 6.2.1, eq. (1)).

    Raises
    ------
    SignalError
        Empty record or non-finite samples.
    """
    x = check_signal(weighted, 'weighted acceleration')
    return float(np.sqrt(np.mean(x * x)))


def crest_factor(weighted) -> float:
    """Crest factor: peak |a_w| over the weighted rms (ISO 2631-1:1997 6.2.1); nan if a_w = 0."""
    x = check_signal(weighted, 'weighted acceleration')
    rms = float(np.sqrt(np.mean(x * x)))
    return float(np.max(np.abs(x)) / rms) if rms > 0 else math.nan


def vdv(weighted, fs_hz: float) -> float:
    """Fourth-power vibration dose value, m/s^1.75 (ISO 2631-1:1997 6.3.2).

    ``(sum a_w^4 / fs)^(1/4)`` over the whole record.
    """
    fs = check_sample_rate_hz(fs_hz)
    x = check_signal(weighted, 'weighted acceleration', fs_hz=fs)
    return float((np.sum(x ** 4) / fs) ** 0.25)


class RunningRms:
    """Streaming running rms, exponential averaging (ISO 2631-1:1997 6.3.1, eq. (2)).

    Parameters
    ----------
    fs_hz : float
        Sample rate, Hz.
    tau_s : float
        Integration time, s (1 s for MTVV).

    Attributes
    ----------
    mtvv : float
        Maximum of the running rms so far, m/s^2 (0 before any sample).
    n_samples : int
        Samples processed.
    """

    def __init__(self, fs_hz: float, tau_s: float = RUNNING_RMS_TAU_S) -> None:
        self.fs_hz = check_sample_rate_hz(fs_hz)
        self.tau_s = _check_tau(tau_s)
        self._decay = math.exp(-1.0 / (self.fs_hz * self.tau_s))
        self._zi = np.zeros(1)
        self._current = 0.0
        self.mtvv = 0.0
        self.n_samples = 0

    def reset(self) -> None:
        """Forget the history (mean square 0), as at construction."""
        self._zi[:] = 0.0
        self._current = 0.0
        self.mtvv = 0.0
        self.n_samples = 0

    @property
    def current(self) -> float:
        """Running rms after the last processed sample, m/s^2."""
        return self._current

    def process(self, weighted_chunk) -> np.ndarray:
        """Return the running rms (m/s^2) at each sample of ``weighted_chunk``."""
        x = check_signal(weighted_chunk, 'weighted acceleration chunk', allow_empty=True)
        if x.size == 0:
            return x.copy()
        e = self._decay
        mean_square, self._zi = signal.lfilter([1.0 - e], [1.0, -e], x * x, zi=self._zi)
        out = np.sqrt(np.maximum(mean_square, 0.0))
        self.mtvv = max(self.mtvv, float(np.max(out)))
        self._current = float(out[-1])
        self.n_samples += x.size
        return out


def running_rms(weighted, fs_hz: float, tau_s: float = RUNNING_RMS_TAU_S) -> np.ndarray:
    """Return the running rms of a whole record (m/s^2 per sample), see :class:`RunningRms`."""
    x = check_signal(weighted, 'weighted acceleration', fs_hz=fs_hz)
    return RunningRms(fs_hz, tau_s).process(x)


def mtvv(weighted, fs_hz: float, tau_s: float = RUNNING_RMS_TAU_S) -> float:
    """Maximum transient vibration value, m/s^2 (ISO 2631-1:1997 6.3.1)."""
    return float(np.max(running_rms(weighted, fs_hz, tau_s)))


@dataclass(frozen=True)
class VibrationMetrics:
    """ISO 2631-1 evaluation of one weighted record.

    Attributes
    ----------
    aw : float
        Overall weighted rms, m/s^2.
    mtvv : float
        Maximum transient vibration value, m/s^2.
    vdv : float
        Vibration dose value, m/s^1.75.
    crest_factor : float
        Crest factor, dimensionless.
    duration_s : float
        Record length N / fs, s.
    fs_hz : float
        Sample rate, Hz.
    weighting : str
        Weighting name, or '' if unknown.
    mtvv_ratio : float
        MTVV / aw.
    vdv_ratio : float
        VDV / (aw T^(1/4)).
    mtvv_ratio_exceeded, vdv_ratio_exceeded : bool
        Ratio above 1.5 / 1.75 respectively (6.3.3).
    additional_method_required : bool
        Either ratio exceeded.
    """

    aw: float
    mtvv: float
    vdv: float
    crest_factor: float
    duration_s: float
    fs_hz: float
    weighting: str
    mtvv_ratio: float
    vdv_ratio: float
    mtvv_ratio_exceeded: bool
    vdv_ratio_exceeded: bool
    additional_method_required: bool

    def as_dict(self) -> dict:
        """Plain dict (for JSON)."""
        return asdict(self)


def metrics_of_weighted(weighted, fs_hz: float, weighting: str = '',
                        tau_s: float = RUNNING_RMS_TAU_S) -> VibrationMetrics:
    """All clause-6 metrics of an already weighted record (see module docstring)."""
    fs = check_sample_rate_hz(fs_hz)
    x = check_signal(weighted, 'weighted acceleration', fs_hz=fs)
    aw = float(np.sqrt(np.mean(x * x)))
    duration = x.size / fs
    peak_rms = mtvv(x, fs, tau_s)
    dose = vdv(x, fs)
    crest = float(np.max(np.abs(x)) / aw) if aw > 0 else math.nan
    with np.errstate(divide='ignore', invalid='ignore'):
        mtvv_ratio = peak_rms / aw if aw > 0 else math.nan
        vdv_ratio = dose / (aw * duration ** 0.25) if aw > 0 else math.nan
    mtvv_high = bool(mtvv_ratio > MTVV_RATIO_THRESHOLD)
    vdv_high = bool(vdv_ratio > VDV_RATIO_THRESHOLD)
    return VibrationMetrics(aw=aw, mtvv=peak_rms, vdv=dose, crest_factor=crest,
                            duration_s=duration, fs_hz=fs, weighting=weighting,
                            mtvv_ratio=mtvv_ratio, vdv_ratio=vdv_ratio,
                            mtvv_ratio_exceeded=mtvv_high, vdv_ratio_exceeded=vdv_high,
                            additional_method_required=mtvv_high or vdv_high)


def evaluate(acceleration, fs_hz: float, weighting: str,
             tau_s: float = RUNNING_RMS_TAU_S) -> VibrationMetrics:
    """Weight an unweighted acceleration record (m/s^2) and compute all clause-6 metrics.

    Parameters
    ----------
    acceleration : array_like, shape (N,)
        Unweighted acceleration, m/s^2.
    fs_hz : float
        Sample rate, Hz.
    weighting : str
        Weighting name, e.g. ``'Wd'`` (fore-and-aft on the seat, ISO 2631-1 Table 1).
    tau_s : float
        Running-rms integration time, s.

    Returns
    -------
    VibrationMetrics
        The clause-6 metrics of the weighted record.

    Raises
    ------
    SignalError
        Empty record, non-finite samples, fs too low for the weighting.
    ParameterError
        Unknown weighting, bad tau.
    """
    name = weighting_parameters(weighting).name
    filt = WeightingFilter(name, fs_hz)
    x = check_signal(acceleration, 'acceleration', fs_hz=filt.fs_hz)
    return metrics_of_weighted(filt.process(x), filt.fs_hz, name, tau_s)
