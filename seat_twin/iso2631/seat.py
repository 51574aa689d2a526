"""SEAT factors of the paper (Fleury & Mistrot, section 5.2, Fig. 13), whole-record and rolling.

Definitions (fore-and-aft, x; weighted rms in m/s^2, ISO 2631-1:1997 weightings)::

    SEAT1    = a_wd(seat) / a_wd(base)
    SEAT2    = sqrt((1.4 a_wd(seat))^2 + (0.8 a_wc(back))^2)
             / sqrt((1.4 a_wd(base))^2 + (0.8 a_wc(base))^2)
    SEAT_vdv = VDV_wd(seat) / VDV_wd(base)

``seat`` is the lower body / seat-surface channel (the paper's x_wd1), ``back`` the upper body /
backrest channel (x_wc2, weighted with Wc), ``base`` the seat base / floor (x_wds, x_wcs). 1.4 is
ISO 2631-1's multiplying factor for x on the seat surface (clause 7, health) and 0.8 its factor
for x on the backrest (clause 8, comfort, with Wc); the paper combines them as written above.
All channels share one sample rate and one time base.

Rolling values (:class:`RollingSeat`) are updated at every sample from chunks of samples:

- ``window_s=None`` (default): cumulative since the start (or the last ``reset``); at the last
  sample this equals the whole-record value of :func:`seat_factors` on the same samples;
- ``window_s=W``: over the trailing ``W`` seconds (rectangular window; fewer samples until W s
  have been seen). The weighting filters still run continuously from the start; only the
  mean-square and fourth-power sums are windowed.

Ratios are nan while the base channel has zero weighted energy (e.g. at the first sample).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from seat_twin.checks import check_signal
from seat_twin.errors import ParameterError, SignalError

#: Multiplying factor of the Wd (seat surface / lower body) term of SEAT2.
SEAT2_SEAT_FACTOR = 1.4
#: Multiplying factor of the Wc (backrest / upper body) term of SEAT2.
SEAT2_BACK_FACTOR = 0.8


def _ratio(num, den):
    with np.errstate(divide='ignore', invalid='ignore'):
        out = np.where(np.asarray(den) > 0, np.asarray(num) / np.where(den > 0, den, 1.0),
                       np.nan)
    return out


def seat1_from_rms(seat_aw_wd: float, base_aw_wd: float) -> float:
    """SEAT1 from the Wd-weighted rms of seat and base (m/s^2); nan if the base is 0."""
    return float(_ratio(np.float64(seat_aw_wd), np.float64(base_aw_wd)))


def seat2_from_rms(seat_aw_wd: float, back_aw_wc: float, base_aw_wd: float,
                   base_aw_wc: float) -> float:
    """SEAT2 from the four weighted rms values (m/s^2); nan if the denominator is 0."""
    ks, kb = SEAT2_SEAT_FACTOR, SEAT2_BACK_FACTOR
    num = math.hypot(ks * seat_aw_wd, kb * back_aw_wc)
    den = math.hypot(ks * base_aw_wd, kb * base_aw_wc)
    return num / den if den > 0 else math.nan


@dataclass(frozen=True)
class SeatFactors:
    """Whole-record SEAT values and the weighted levels they come from.

    Attributes
    ----------
    SEAT1, SEAT2, SEAT_vdv
        dimensionless (SEAT2 nan without a back channel).
    base_aw_wd, base_aw_wc, seat_aw_wd, back_aw_wc
        weighted rms, m/s^2 (back nan if none).
    base_vdv_wd, seat_vdv_wd
        VDV, m/s^1.75.
    duration_s
        N / fs, s. fs_hz: Hz.
    """

    SEAT1: float
    SEAT2: float
    SEAT_vdv: float
    base_aw_wd: float
    base_aw_wc: float
    seat_aw_wd: float
    back_aw_wc: float
    base_vdv_wd: float
    seat_vdv_wd: float
    duration_s: float
    fs_hz: float

    def as_dict(self) -> dict:
        """Plain dict (for JSON)."""
        return asdict(self)


def _check_channels(base, seat, back, fs_hz, *, allow_empty=False):
    b = check_signal(base, 'base acceleration', allow_empty=allow_empty, fs_hz=fs_hz)
    s = check_signal(seat, 'seat acceleration', allow_empty=allow_empty, fs_hz=fs_hz)
    k = None if back is None else check_signal(back, 'back acceleration',
                                               allow_empty=allow_empty, fs_hz=fs_hz)
    lengths = {'base': b.size, 'seat': s.size}
    if k is not None:
        lengths['back'] = k.size
    if len(set(lengths.values())) != 1:
        raise SignalError(f'SEAT channels must have equal lengths (same samples, same time '
                          f'base); got {lengths}')
    if not allow_empty:
        # a channel of exact zeros was not recorded (e.g. z on a fore-and-aft rig): its SEAT
        # would print as 0 or infinity, a number that looks like a result
        for name, x in (('base', b), ('seat', s), ('back', k)):
            if x is not None and x.size and not np.any(x):
                raise SignalError(f'{name} acceleration is exactly 0 in all {x.size} samples: '
                                  'the channel was not recorded (choose the recorded axis or '
                                  'topic); SEAT is undefined', quantity=name)
    return b, s, k


def seat_factors(base, seat, fs_hz: float, back=None) -> SeatFactors:
    """Whole-record SEAT1, SEAT2 and SEAT_vdv (module docstring).

    Parameters
    ----------
    base
        (N,) seat-base (floor) fore-and-aft acceleration, m/s^2, unweighted.
    seat
        (N,) seat-surface / lower-body acceleration, m/s^2, unweighted.
    fs_hz
        common sample rate, Hz (>= 200 Hz for Wd and Wc).
    back
        optional (N,) backrest / upper-body acceleration, m/s^2, unweighted.

    Raises
    ------
    SignalError
        empty or unequal records, non-finite samples, fs too low.
    """
    from seat_twin.iso2631.metrics import vdv, weighted_rms
    from seat_twin.iso2631.weighting import WeightingFilter, check_sample_rate

    fs = check_sample_rate('Wd', fs_hz)
    b, s, k = _check_channels(base, seat, back, fs)
    base_wd = WeightingFilter('Wd', fs).process(b)
    base_wc = WeightingFilter('Wc', fs).process(b)
    seat_wd = WeightingFilter('Wd', fs).process(s)
    aw = {'base_wd': weighted_rms(base_wd), 'base_wc': weighted_rms(base_wc),
          'seat_wd': weighted_rms(seat_wd)}
    back_wc = math.nan if k is None else weighted_rms(WeightingFilter('Wc', fs).process(k))
    v_base, v_seat = vdv(base_wd, fs), vdv(seat_wd, fs)
    return SeatFactors(
        SEAT1=seat1_from_rms(aw['seat_wd'], aw['base_wd']),
        SEAT2=(math.nan if k is None else
               seat2_from_rms(aw['seat_wd'], back_wc, aw['base_wd'], aw['base_wc'])),
        SEAT_vdv=float(_ratio(np.float64(v_seat), np.float64(v_base))),
        base_aw_wd=aw['base_wd'], base_aw_wc=aw['base_wc'], seat_aw_wd=aw['seat_wd'],
        back_aw_wc=back_wc, base_vdv_wd=v_base, seat_vdv_wd=v_seat,
        duration_s=b.size / fs, fs_hz=fs)


class _PowerSums:
    """Per-sample sums of a^2 and a^4 of one weighted stream, cumulative or over a window."""

    def __init__(self, window_samples: int | None) -> None:
        self.window = window_samples
        self.sum2 = 0.0
        self.sum4 = 0.0
        self.count = 0
        self._hist2 = np.zeros(0)
        self._hist4 = np.zeros(0)

    def update(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (sum a^2, sum a^4, n samples) at each sample of ``y``."""
        y2 = y * y
        y4 = y2 * y2
        n_new = np.arange(1, y.size + 1)
        if self.window is None:
            s2 = self.sum2 + np.cumsum(y2)
            s4 = self.sum4 + np.cumsum(y4)
            counts = self.count + n_new
        else:
            w = self.window
            h = self._hist2.size
            x2 = np.concatenate([self._hist2, y2])
            x4 = np.concatenate([self._hist4, y4])
            c2 = np.concatenate([[0.0], np.cumsum(x2)])
            c4 = np.concatenate([[0.0], np.cumsum(x4)])
            end = h + n_new                       # exclusive end index in x of each window
            start = np.maximum(end - w, 0)
            s2 = c2[end] - c2[start]
            s4 = c4[end] - c4[start]
            counts = np.minimum(self.count + n_new, w)
            keep = max(w - 1, 0)
            self._hist2 = x2[-keep:] if keep else np.zeros(0)
            self._hist4 = x4[-keep:] if keep else np.zeros(0)
        if y.size:
            self.sum2, self.sum4, self.count = float(s2[-1]), float(s4[-1]), int(counts[-1])
        return s2, s4, counts


@dataclass(frozen=True)
class RollingSeatValues:
    """Rolling SEAT at each sample of one chunk ((n,) float64 arrays; SEAT2 nan without back).

    ``base_aw_wd``, ``seat_aw_wd`` (m/s^2) are the rolling weighted rms the ratios come from.
    """

    SEAT1: np.ndarray
    SEAT2: np.ndarray
    SEAT_vdv: np.ndarray
    base_aw_wd: np.ndarray
    seat_aw_wd: np.ndarray


class RollingSeat:
    """Streaming SEAT1 / SEAT2 / SEAT_vdv, updated sample by sample from chunks.

    Parameters
    ----------
    fs_hz
        common sample rate of all channels, Hz.
    window_s
        None for cumulative values since the start; a duration in s for values over
        the trailing window (module docstring).
    with_back
        expect a back (upper body / backrest) channel in every :meth:`update` and
        compute SEAT2.

    Use: ``r = RollingSeat(1000.0, with_back=True); r.update(base, seat, back)`` for each chunk
    (arrays of equal length, m/s^2, unweighted), then read ``r.seat1``, ``r.seat2``,
    ``r.seat_vdv`` or ``r.current()``.
    """

    def __init__(self, fs_hz: float, window_s: float | None = None,
                 with_back: bool = False) -> None:
        from seat_twin.iso2631.weighting import WeightingFilter, check_sample_rate

        self.fs_hz = check_sample_rate('Wd', fs_hz)
        if window_s is not None:
            w = float(window_s)
            if not math.isfinite(w) or w * self.fs_hz < 1:
                raise ParameterError(f'rolling SEAT window_s={window_s!r}: expected None '
                                     f'(cumulative) or a duration >= one sample '
                                     f'({1 / self.fs_hz:g} s) in s')
            self.window_s = w
            window_samples = int(round(w * self.fs_hz))
        else:
            self.window_s = None
            window_samples = None
        self.with_back = bool(with_back)
        self._filters = {'base_wd': WeightingFilter('Wd', self.fs_hz),
                         'base_wc': WeightingFilter('Wc', self.fs_hz),
                         'seat_wd': WeightingFilter('Wd', self.fs_hz)}
        if self.with_back:
            self._filters['back_wc'] = WeightingFilter('Wc', self.fs_hz)
        self._sums = {key: _PowerSums(window_samples) for key in self._filters}
        self.n_samples = 0

    def reset(self) -> None:
        """Start again from rest (filters and sums cleared)."""
        for f in self._filters.values():
            f.reset()
        window = next(iter(self._sums.values())).window
        self._sums = {key: _PowerSums(window) for key in self._filters}
        self.n_samples = 0

    def update(self, base, seat, back=None) -> RollingSeatValues:
        """Feed one chunk of each channel (equal lengths, m/s^2) and return per-sample values.

        Raises
        ------
        SignalError
            unequal lengths, non-finite samples (state untouched), or a back chunk
            missing / unexpected with respect to ``with_back``.
        """
        if self.with_back and back is None:
            raise SignalError('RollingSeat(with_back=True).update: expected a back chunk, '
                              'got None')
        if not self.with_back and back is not None:
            raise SignalError('RollingSeat(with_back=False).update: got a back chunk; '
                              'construct with with_back=True to compute SEAT2')
        b, s, k = _check_channels(base, seat, back, self.fs_hz, allow_empty=True)
        inputs = {'base_wd': b, 'base_wc': b, 'seat_wd': s}
        if k is not None:
            inputs['back_wc'] = k
        sums = {key: self._sums[key].update(self._filters[key].process(x))
                for key, x in inputs.items()}
        self.n_samples += b.size
        ms = {key: s2 / np.maximum(n, 1) for key, (s2, _s4, n) in sums.items()}
        seat1 = np.sqrt(_ratio(ms['seat_wd'], ms['base_wd']))
        seat_vdv = _ratio(sums['seat_wd'][1], sums['base_wd'][1]) ** 0.25
        if k is not None:
            ks2, kb2 = SEAT2_SEAT_FACTOR ** 2, SEAT2_BACK_FACTOR ** 2
            seat2 = np.sqrt(_ratio(ks2 * ms['seat_wd'] + kb2 * ms['back_wc'],
                                   ks2 * ms['base_wd'] + kb2 * ms['base_wc']))
        else:
            seat2 = np.full(b.size, np.nan)
        return RollingSeatValues(SEAT1=seat1, SEAT2=seat2, SEAT_vdv=seat_vdv,
                                 base_aw_wd=np.sqrt(ms['base_wd']),
                                 seat_aw_wd=np.sqrt(ms['seat_wd']))

    def _aw(self, key: str) -> float:
        acc = self._sums[key]
        return math.sqrt(acc.sum2 / acc.count) if acc.count else math.nan

    def _vdv(self, key: str) -> float:
        return (self._sums[key].sum4 / self.fs_hz) ** 0.25

    @property
    def seat1(self) -> float:
        """Current SEAT1 (nan before the base has energy)."""
        return seat1_from_rms(self._aw('seat_wd'), self._aw('base_wd'))

    @property
    def seat2(self) -> float:
        """Current SEAT2 (nan without a back channel)."""
        if not self.with_back:
            return math.nan
        return seat2_from_rms(self._aw('seat_wd'), self._aw('back_wc'), self._aw('base_wd'),
                              self._aw('base_wc'))

    @property
    def seat_vdv(self) -> float:
        """Current SEAT_vdv = VDV_wd(seat) / VDV_wd(base) over the same span."""
        return float(_ratio(np.float64(self._vdv('seat_wd')), np.float64(self._vdv('base_wd'))))

    def current(self) -> dict[str, float]:
        """Return SEAT1, SEAT2, SEAT_vdv and the weighted rms (m/s^2) behind them, now."""
        return {'SEAT1': self.seat1, 'SEAT2': self.seat2, 'SEAT_vdv': self.seat_vdv,
                'base_aw_wd': self._aw('base_wd'), 'base_aw_wc': self._aw('base_wc'),
                'seat_aw_wd': self._aw('seat_wd'),
                'back_aw_wc': self._aw('back_wc') if self.with_back else math.nan,
                'n_samples': self.n_samples}


# ------------------------------------------------------------------ any axis
@dataclass(frozen=True)
class AxisSeatFactors:
    """SEAT values of one axis with the weightings and factors that axis gets.

    Attributes
    ----------
    axis : str
        ``'x'``, ``'y'`` or ``'z'``.
    seat_weighting, back_weighting : str
        Weighting of the seat (and base) term and of the back term (``''`` without back).
    seat_k, back_k : float
        Multiplying factors of the SEAT2 terms (nan without back).
    SEAT1, SEAT2, SEAT_vdv : float
        As the module docstring, with those weightings (SEAT2 nan without back).
    base_aw_seat_w, base_aw_back_w, seat_aw, back_aw : float
        Weighted rms, m/s^2: base with the seat weighting and with the back weighting, seat,
        back (nan where absent).
    base_vdv, seat_vdv : float
        VDV with the seat weighting, m/s^1.75.
    duration_s, fs_hz : float
    band_hi_hz : float
        Top of the band evaluated, Hz (below 80 Hz for a low-rate record).
    """

    axis: str
    seat_weighting: str
    back_weighting: str
    seat_k: float
    back_k: float
    SEAT1: float
    SEAT2: float
    SEAT_vdv: float
    base_aw_seat_w: float
    base_aw_back_w: float
    seat_aw: float
    back_aw: float
    base_vdv: float
    seat_vdv: float
    duration_s: float
    fs_hz: float
    band_hi_hz: float


def seat_factors_for_axis(base, seat, fs_hz: float, back=None, *, axis: str = 'x',
                          seat_weighting: str | None = None, low_rate: bool = False
                          ) -> AxisSeatFactors:
    """Compute SEAT1, SEAT2 and SEAT_vdv of any axis, the weighting following the axis.

    Generalises :func:`seat_factors` (which is the x case): the seat and base terms get the
    seat-surface weighting and factor of the axis (ISO 2631-1 7.2.3: Wd with k = 1.4 for x and
    y, Wk with k = 1 for z), the back term the backrest weighting and factor (8.2.2.2: Wc with
    k = 0.8 for x, Wd with 0.5 for y, Wd with 0.4 for z)::

        SEAT2 = sqrt((k_s a_s(seat))^2 + (k_b a_b(back))^2)
              / sqrt((k_s a_s(base))^2 + (k_b a_b(base))^2)

    For x this is the paper's SEAT2 (1.4 Wd, 0.8 Wc).

    Parameters
    ----------
    base, seat, back : array_like, shape (N,)
        Unweighted accelerations of the axis, m/s^2 (back optional).
    fs_hz : float
        Common sample rate, Hz.
    axis : {'x', 'y', 'z'}
        The axis the records are.
    seat_weighting : str, optional
        Weighting of the seat and base terms instead of the axis's (its factor is kept).
    low_rate : bool
        Accept a rate below 200 Hz (band reduced, ``band_hi_hz``).

    Returns
    -------
    AxisSeatFactors

    Raises
    ------
    SignalError
        Empty or unequal records, non-finite samples, fs too low.
    ParameterError
        Unknown axis or weighting.
    """
    from seat_twin.iso2631.axes import axis_rule, weighting_for_axis
    from seat_twin.iso2631.evaluator import WeightedChannel
    from seat_twin.iso2631.weighting import weighting_parameters

    seat_rule = weighting_for_axis(axis, 'seat')
    back_rule = axis_rule('comfort', 'back', axis)
    sw = weighting_parameters(seat_weighting).name if seat_weighting else seat_rule.weighting
    b, s, k = _check_channels(base, seat, back, fs_hz)

    def run(x, w):
        ch = WeightedChannel(w, fs_hz, low_rate=low_rate)
        ch.process(x)
        return ch

    base_s, seat_s = run(b, sw), run(s, sw)
    base_aw_back = back_aw = math.nan
    bw, bk = '', math.nan
    seat2 = math.nan
    if k is not None:
        bw, bk = back_rule.weighting, back_rule.k
        base_b = base_s if bw == sw else run(b, bw)
        back_b = run(k, bw)
        base_aw_back, back_aw = base_b.aw, back_b.aw
        num = math.hypot(seat_rule.k * seat_s.aw, bk * back_aw)
        den = math.hypot(seat_rule.k * base_s.aw, bk * base_aw_back)
        seat2 = num / den if den > 0 else math.nan
    return AxisSeatFactors(
        axis=seat_rule.axis, seat_weighting=sw, back_weighting=bw, seat_k=seat_rule.k,
        back_k=bk, SEAT1=seat1_from_rms(seat_s.aw, base_s.aw), SEAT2=seat2,
        SEAT_vdv=float(_ratio(np.float64(seat_s.vdv), np.float64(base_s.vdv))),
        base_aw_seat_w=base_s.aw, base_aw_back_w=base_aw_back, seat_aw=seat_s.aw,
        back_aw=back_aw, base_vdv=base_s.vdv, seat_vdv=seat_s.vdv,
        duration_s=b.size / base_s.fs_hz, fs_hz=base_s.fs_hz,
        band_hi_hz=base_s.filter.band_hi_hz)
