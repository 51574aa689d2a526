"""The one sample-rate estimator: a declared rate wins, else a robust fit of stamp on index.

Every tool that needs the sample rate of a stamped record or stream calls this module: the
twin node and ``seat-twin simulate`` (through :class:`seat_twin.graph.guard.InputGuard`,
streaming form :class:`RateTracker`), and the whole-record commands (``seat``, ``iso``,
``gap``: :func:`sample_rate`).

Method
------
Header stamps ``t_k`` [ns] of a sampled signal are modelled as a regular grid plus noise,
``t_k = a + T n_k + e_k``, where ``n_k`` is the grid index of sample k (samples lost or not
recorded leave holes in ``n``) and ``e_k`` the stamping noise (quantisation of float64 epoch
seconds, ±128 ns today; host jitter). The period T is the least-squares slope of ``t`` on ``n``
(the errors are in the stamps, the indices are exact):

1. keep the strictly increasing stamps (a stamp not after the latest kept one says nothing
   about the rate);
2. start from the median positive stamp step ``T0``;
3. on a prefix of ``m`` stamps (16, then ×4 until the whole record), set
   ``n_k = round((t_k - t_0 - a) / T)``: a missing sample is a skipped index, not a long
   period; fit a, T by least squares; reject stamps whose residual is more than
   :data:`OUTLIER_SIGMAS` robust standard deviations (1.4826 × median absolute deviation,
   at least :data:`MIN_SCALE_NS`) from the median residual (late stamps, a stamp that jumped),
   and fit again, until the inliers do not change (at most :data:`MAX_ITERATIONS`);
4. ``fs = 1e9 / T``.

Growing the prefix keeps the index rounding right: the period error after m samples is far
below ``T / (4 m)``, so the next, four times longer, prefix is indexed without a slip even
across gaps. The least-squares sums are formed in exact integer arithmetic (stamps relative
to the first one, indices as integers) and the slope is one correctly rounded division, so
stamps on an exact grid give exactly ``1e9 / T`` (500.0 Hz for 2 000 000 ns steps) and the
result does not depend on the order of the additions.

Precision: with white stamp noise of standard deviation σ, the slope of N samples has the
standard deviation ``σ √12 / N^1.5``; for σ = 50 µs at 500 Hz that is 0.26 ppm of the period
at N = 16 384 and 0.03 ppm at N = 65 536.

Streaming (live and offline alike)
----------------------------------
A live twin cannot wait for the whole record, and offline and live must integrate every sample
at the same rate. :class:`RateTracker` therefore makes the rate a deterministic function of
the stream prefix only: the first estimate is fitted on the first
:data:`FIRST_ESTIMATE_SAMPLES` stamps (those samples wait until then) and is used from sample
0; at each count ``R`` of :data:`REFINE_AT` the fit of the first ``R`` stamps is used from
sample ``R`` on. After the last refinement the rate is fixed and the stamps are no longer kept
(bounded memory). How the stream is cut into messages changes nothing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seat_twin.errors import SignalError

#: stamps of the first estimate (the samples before it wait for it)
FIRST_ESTIMATE_SAMPLES = 64
#: stamp counts at which the streaming estimate is refitted on the prefix (used from there on)
REFINE_AT = (256, 1024, 4096, 16384, 65536)
#: residuals beyond this many robust standard deviations are outliers
OUTLIER_SIGMAS = 4.0
#: floor of the robust residual scale [ns] (exact stamps have a zero deviation)
MIN_SCALE_NS = 1.0
#: fit / reject rounds per prefix
MAX_ITERATIONS = 6
#: first prefix length and growth factor of the prefix
_FIRST_PREFIX, _PREFIX_GROWTH = 16, 4
#: ways a rate is obtained
SOURCES = ('declared', 'estimated')


@dataclass(frozen=True)
class RateEstimate:
    """A sample rate and how it was obtained.

    Attributes
    ----------
    fs_hz : float
        Sample rate [Hz].
    source : {'declared', 'estimated'}
        Declared by the user / the record's metadata, or estimated from the stamps.
    n_stamps : int
        Stamps the estimate is based on (0 when declared).
    n_outliers : int
        Stamps rejected as outliers by the fit.
    n_missing : int
        Grid indices between the first and the last fitted stamp that hold no stamp
        (samples missing from the record); 0 when declared.
    residual_rms_ns : float
        Rms residual of the inliers about the fitted grid [ns] (nan when declared).
    """

    fs_hz: float
    source: str
    n_stamps: int = 0
    n_outliers: int = 0
    n_missing: int = 0
    residual_rms_ns: float = math.nan

    @property
    def period_ns(self) -> float:
        """Sample period [ns]."""
        return 1e9 / self.fs_hz

    def as_dict(self) -> dict:
        """Return the estimate as a JSON-able dict (``fs_hz``, ``fs_source``, counts, residual)."""
        return {'fs_hz': self.fs_hz, 'fs_source': self.source, 'fs_stamps': self.n_stamps,
                'fs_outliers': self.n_outliers, 'fs_missing': self.n_missing,
                'fs_residual_rms_ns': self.residual_rms_ns}


# ----------------------------------------------------------------------------- exact sums
def _isum(x: np.ndarray) -> int:
    """Exact sum of an int64 array (partial sums that cannot overflow, Python int total)."""
    if x.size == 0:
        return 0
    big = int(np.max(np.abs(x)))
    if big == 0:
        return 0
    chunk = max(1, (1 << 62) // big)
    if chunk >= x.size:
        return int(np.sum(x))
    return sum(int(np.sum(x[i:i + chunk])) for i in range(0, x.size, chunk))


def _idot(k: np.ndarray, t: np.ndarray) -> int:
    """Exact ``sum(k * t)`` of int64 arrays (|k| < 2^30, |t| < 2^62)."""
    if k.size == 0:
        return 0
    kmax = int(np.max(np.abs(k)))
    tmax = int(np.max(np.abs(t)))
    if kmax * tmax < (1 << 62):
        return _isum(k * t)
    hi, lo = t >> 32, t & 0xFFFFFFFF
    return (_isum(k * hi) << 32) + _isum(k * lo)


def _exact_line(k: np.ndarray, t: np.ndarray) -> tuple[float, float] | None:
    """Least-squares ``t = a + T k`` from exact integer sums; None if k does not vary."""
    n = int(k.size)
    sk, skk = _isum(k), _idot(k, k)
    st, skt = _isum(t), _idot(k, t)
    den = n * skk - sk * sk
    if den <= 0:
        return None
    slope = (n * skt - sk * st) / den          # one correctly rounded division
    intercept = (st * skk - sk * skt) / den
    return intercept, slope


def _increasing(t: np.ndarray) -> np.ndarray:
    """Mask of the stamps above every earlier stamp (the strictly increasing subsequence)."""
    if t.size == 0:
        return np.zeros(0, bool)
    prev = np.empty_like(t)
    prev[0] = np.iinfo(np.int64).min
    prev[1:] = np.maximum.accumulate(t[:-1])
    return t > prev


def fit_rate(t_ns, what: str = 'stamps') -> RateEstimate:
    """Estimate the sample rate of header stamps by the robust grid fit (module docstring).

    Parameters
    ----------
    t_ns : array_like of int, shape (N,)
        Header stamps [ns] in arrival / record order; stamps that do not exceed an earlier one
        are ignored.
    what : str
        What the stamps belong to (topic, file), for the error message.

    Returns
    -------
    RateEstimate
        ``source='estimated'``.

    Raises
    ------
    SignalError
        Fewer than two increasing stamps.
    """
    t_all = np.asarray(t_ns, dtype=np.int64).reshape(-1)
    t = t_all[_increasing(t_all)]
    if t.size < 2:
        raise SignalError(f'{what}: {t_all.size} stamp(s), {t.size} of them increasing: at '
                          'least 2 increasing stamps are needed to tell the sample rate',
                          quantity='record')
    tau = t - t[0]
    period = float(np.median(np.diff(tau)))
    offset = 0.0
    inl = np.ones(t.size, bool)
    m = min(t.size, _FIRST_PREFIX)
    while True:
        tt = tau[:m]
        inl_m = np.ones(m, bool)
        for _ in range(MAX_ITERATIONS):
            k = np.rint((tt - offset) / period).astype(np.int64)
            line = _exact_line(k[inl_m], tt[inl_m])
            if line is None:
                break
            offset, period = line
            r = tt - (offset + period * k)
            med = float(np.median(r[inl_m]))
            scale = max(1.4826 * float(np.median(np.abs(r[inl_m] - med))), MIN_SCALE_NS)
            new = np.abs(r - med) <= OUTLIER_SIGMAS * scale
            if new.sum() < 2 or np.array_equal(new, inl_m):
                break
            inl_m = new
        inl = inl_m
        if m == t.size:
            break
        m = min(t.size, m * _PREFIX_GROWTH)
    k = np.rint((tau - offset) / period).astype(np.int64)
    r = tau[inl] - (offset + period * k[inl])
    n_missing = max(0, int(k[-1] - k[0]) + 1 - int(np.unique(k).size))
    return RateEstimate(fs_hz=1e9 / period, source='estimated', n_stamps=int(t.size),
                        n_outliers=int(t.size - np.count_nonzero(inl)), n_missing=n_missing,
                        residual_rms_ns=float(np.sqrt(np.mean(r * r))) if r.size else math.nan)


def declared(fs_hz: float, what: str = 'sample_rate_hz') -> RateEstimate:
    """Return a declared rate as a :class:`RateEstimate` (``source='declared'``).

    Raises
    ------
    SignalError
        ``fs_hz`` not a finite positive number.
    """
    try:
        fs = float(fs_hz)
    except (TypeError, ValueError):
        raise SignalError(f'{what} = {fs_hz!r}: expected a sample rate in Hz',
                          quantity='fs_hz') from None
    if not (math.isfinite(fs) and fs > 0):
        raise SignalError(f'{what} = {fs_hz!r}: expected a finite sample rate > 0 Hz',
                          quantity='fs_hz')
    return RateEstimate(fs_hz=fs, source='declared')


def sample_rate(t_ns, declared_hz: float | None = None, what: str = 'stamps') -> RateEstimate:
    """Return the rate of a whole record: ``declared_hz`` if given (> 0), else :func:`fit_rate`.

    Parameters
    ----------
    t_ns : array_like of int, shape (N,)
        Header stamps [ns].
    declared_hz : float, optional
        Declared rate [Hz] (a ``sample_rate_hz`` setting, a bag's metadata); None or 0 = none.
    what : str
        What the stamps belong to, for error messages.

    Returns
    -------
    RateEstimate
    """
    if declared_hz:
        return declared(declared_hz)
    return fit_rate(t_ns, what)


def missing_samples(t_ns, fs_hz: float) -> np.ndarray:
    """Count the samples missing before each stamp on a grid of period ``1/fs_hz``.

    Parameters
    ----------
    t_ns : array_like of int, shape (N,)
        Increasing stamps [ns].
    fs_hz : float
        Sample rate [Hz].

    Returns
    -------
    numpy.ndarray, shape (N,), int64
        ``round(step / T) - 1`` clipped at 0 for each stamp step (0 for the first stamp).
    """
    t = np.asarray(t_ns, dtype=np.int64).reshape(-1)
    out = np.zeros(t.size, np.int64)
    if t.size > 1:
        out[1:] = np.maximum(np.rint(np.diff(t) * (fs_hz * 1e-9)).astype(np.int64) - 1, 0)
    return out


class RateTracker:
    """Streaming sample rate of one source, a function of the stream prefix only.

    Parameters
    ----------
    declared_hz : float, optional
        Declared rate [Hz]; when given (> 0) it is used from the first sample and never
        changed.
    first : int
        Stamps of the first estimate (:data:`FIRST_ESTIMATE_SAMPLES`).
    refine_at : tuple of int
        Stamp counts at which the rate is refitted on the prefix (:data:`REFINE_AT`).
    what : str
        What the stamps belong to, for error messages.

    Notes
    -----
    Feed the stamps of the samples in order with :meth:`add`; once :attr:`ready`,
    :meth:`take` gives the rate of each sample added and not yet taken. The rate of sample
    ``i`` is the first estimate for ``i < refine_at[0]`` and the fit of the first ``R`` stamps
    for ``R <= i`` below the next refinement count.
    """

    def __init__(self, declared_hz: float | None = None, first: int = FIRST_ESTIMATE_SAMPLES,
                 refine_at: tuple[int, ...] = REFINE_AT, what: str = 'stamps') -> None:
        self.declared_hz = float(declared_hz) if declared_hz else None
        if self.declared_hz is not None:
            declared(self.declared_hz)
        self.first = max(2, int(first))
        self.refine_at = tuple(int(r) for r in refine_at if int(r) > self.first)
        self.what = what
        self.restart()

    def restart(self) -> None:
        """Forget the stream (a restarted source): an estimated rate is estimated again."""
        self.n_added = 0
        self.n_taken = 0
        self._stamps: list[np.ndarray] = []
        self._loose: list[int] = []     # stamps of add_one not yet gathered into _stamps
        self._kept = 0
        if self.declared_hz is not None:
            self.estimate: RateEstimate | None = declared(self.declared_hz)
            self._schedule = [(0, self.estimate)]
        else:
            self.estimate = None
            self._schedule = []
        self._next_refine = 0

    # ------------------------------------------------------------------ state
    @property
    def ready(self) -> bool:
        """True once the rate of the samples added is known."""
        return self.estimate is not None

    @property
    def fs_hz(self) -> float | None:
        """Latest rate [Hz] (None before the first estimate)."""
        return self.estimate.fs_hz if self.estimate is not None else None

    @property
    def source(self) -> str:
        """``'declared'`` or ``'estimated'``."""
        return 'declared' if self.declared_hz is not None else 'estimated'

    @property
    def updates(self) -> int:
        """Rates fitted since the start (or restart) of the stream."""
        return 0 if self.declared_hz is not None else len(self._schedule)

    @property
    def final(self) -> bool:
        """True when the rate will not change any more (declared, or last refinement done)."""
        return self.declared_hz is not None or (
            self.estimate is not None and self._next_refine >= len(self.refine_at))

    def _prefix(self, n: int) -> np.ndarray:
        self._gather()
        return np.concatenate(self._stamps)[:n] if self._stamps else np.zeros(0, np.int64)

    def _gather(self) -> None:
        if self._loose:
            self._stamps.append(np.array(self._loose, dtype=np.int64))
            self._loose = []

    # ------------------------------------------------------------------ feeding
    def add(self, stamps_ns) -> None:
        """Add the stamps of the next samples (in stream order)."""
        t = np.asarray(stamps_ns, dtype=np.int64).reshape(-1)
        if not t.size:
            return
        self.n_added += int(t.size)
        if self.final:
            return
        self._gather()
        self._stamps.append(t)
        self._kept += int(t.size)
        self._refit()

    def add_one(self, stamp_ns: int) -> None:
        """Add the stamp of one sample: :meth:`add` of a single stamp, without array overhead.

        The per-sample path of a live node (one message, one sample) calls this 1000 times a
        second; the stamps are gathered into an array only when a fit needs them.
        """
        self.n_added += 1
        if self.final:
            return
        self._loose.append(int(stamp_ns))
        self._kept += 1
        k = self._kept
        if ((self.estimate is None and k >= self.first)
                or (self.estimate is not None and self._next_refine < len(self.refine_at)
                    and k >= self.refine_at[self._next_refine])
                or len(self._loose) >= 4096):
            self._gather()
            self._refit()

    def _refit(self) -> None:
        """Fit what the stamps kept so far call for; drop the stamps once the rate is final."""
        if self.estimate is None and self._kept >= self.first:
            self._fit(self.first, 0)
        while (self.estimate is not None and self._next_refine < len(self.refine_at)
               and self._kept >= self.refine_at[self._next_refine]):
            r = self.refine_at[self._next_refine]
            self._fit(r, r)
        if self.final:
            self._stamps, self._loose, self._kept = [], [], 0
        elif len(self._stamps) > 64:
            self._stamps = [np.concatenate(self._stamps)]

    def _fit(self, n: int, from_sample: int) -> None:
        est = fit_rate(self._prefix(n), self.what)
        self.estimate = est
        self._schedule.append((from_sample, est))
        if from_sample:
            self._next_refine += 1

    def finish(self) -> bool:
        """End of the stream (or of a source before its restart): estimate on what there is.

        Returns
        -------
        bool
            True if the rate is known afterwards (at least two increasing stamps).
        """
        if self.estimate is None and self._kept >= 2:
            try:
                self._fit(self._kept, 0)
            except SignalError:
                return False
        return self.estimate is not None

    def take(self, n: int) -> np.ndarray:
        """Rates [Hz] of the next ``n`` samples added and not yet taken (requires :attr:`ready`).

        Returns
        -------
        numpy.ndarray, shape (n,)
        """
        if self.estimate is None:
            raise RuntimeError('RateTracker.take before the rate is known')
        if n > self.n_added - self.n_taken:
            raise RuntimeError(f'RateTracker.take({n}): only {self.n_added - self.n_taken} '
                               'samples added and not taken')
        last_start, last = self._schedule[-1]
        if last_start <= self.n_taken:      # one rate for all of them (the usual case)
            self.n_taken += n
            return np.full(n, last.fs_hz)
        idx = np.arange(self.n_taken, self.n_taken + n)
        starts = np.array([s for s, _ in self._schedule])
        rates = np.array([e.fs_hz for _, e in self._schedule])
        self.n_taken += n
        return rates[np.searchsorted(starts, idx, side='right') - 1]

    def take_one(self) -> float:
        """Rate [Hz] of the next sample added and not yet taken (:meth:`take` of one)."""
        if self.estimate is None:
            raise RuntimeError('RateTracker.take before the rate is known')
        if self.n_added <= self.n_taken:
            raise RuntimeError('RateTracker.take(1): no sample added and not taken')
        i = self.n_taken
        self.n_taken += 1
        last_start, last = self._schedule[-1]
        if last_start <= i:
            return last.fs_hz
        return self.rate_at(i)

    def rate_at(self, i: int) -> float:
        """Rate [Hz] in use at sample ``i`` of the stream (requires :attr:`ready`)."""
        starts = [s for s, _ in self._schedule]
        return self._schedule[int(np.searchsorted(starts, i, side='right')) - 1][1].fs_hz

    @property
    def schedule(self) -> list[tuple[int, float]]:
        """``[(first sample, rate [Hz])]`` of the rates used so far, in order."""
        return [(s, e.fs_hz) for s, e in self._schedule]


__all__ = ['FIRST_ESTIMATE_SAMPLES', 'REFINE_AT', 'OUTLIER_SIGMAS', 'MIN_SCALE_NS', 'SOURCES',
           'RateEstimate', 'RateTracker', 'fit_rate', 'declared', 'sample_rate',
           'missing_samples']
