"""The twin's one input policy: what reaches the stepper when the excitation stream misbehaves.

The stepper (:class:`seat_twin.model.stepper.TwinStepper`) integrates at a sample rate and
must never see a NaN. A stream (a bag replay, a rig driver) can deliver non-finite samples,
time gaps, stamps going backwards, restarts and lost samples. :class:`InputGuard` turns it
into clean segments, tells the sample rate of every sample (:class:`seat_twin.bags.rate.
RateTracker`) and counts every anomaly. The ``twin`` node and ``seat-twin simulate``
(:func:`seat_twin.graph.chain.simulate_series`) both feed the stream *as recorded* to this
class and nothing else decides: the replay (excitation node) publishes the record unchanged,
NaN and stamps included, as ``ros2 bag play`` does. How the stream is cut into messages
changes no output sample, no rate and no counter.

Policy (every case is counted in :class:`GuardCounters`):

- **non-finite sample** (NaN, ±inf): never fed to the stepper. ``nan_policy='hold'`` (default)
  replaces it by the last finite input (zero before any), so the sample clock stays regular
  for the ISO 2631 filters downstream, and flags it ``held``; ``'skip'`` drops the sample (its
  stamp still advances the gap reference, so no gap is reported for it).
- **stamp not after the latest accepted one** by at most ``restart_s``: the sample is dropped
  (duplicate or out of order) and counted ``backwards``.
- **stamp earlier than the latest accepted one by more than ``restart_s``**: the source
  restarted (a restarted replay or rig). A new segment starts with ``restart=True``; the
  consumer resets the stepper to rest (the node: if its ``reset_on_restart`` parameter is set);
  an estimated sample rate is estimated again for the new stream. Counted ``restarts``.
- **time gap** (stamp step > ``gap_factor`` periods at the rate in use): counted with its
  length (``gap_s``); the samples are integrated as if contiguous (the stepper has no notion
  of missing time). ``missing`` sums the grid samples the gaps leave out
  (``round(step / T) - 1`` each).
- **lost samples** (``lost``): samples the source sent that never arrived. Known exactly when
  the stream carries a sequence number (the replay's ``seq`` block channel: every skipped
  number is lost); else, with ``loss_from_stamps`` (a rig DAQ: a regular sample clock), every
  missing grid stamp (``missing``) is a lost sample; else 0 (a record's own gaps are not
  losses).
- **sample rate**: declared (``fs_hz``) or estimated (:mod:`seat_twin.bags.rate`); samples
  received before the first estimate wait for it (``pending``); each segment carries the rate
  its samples are integrated at (:attr:`Segment.fs_hz`; it changes only at the fixed sample
  counts of :data:`seat_twin.bags.rate.REFINE_AT`).

Stamps are integer ns (header stamps), values SI units (m/s^2).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from seat_twin.bags.rate import FIRST_ESTIMATE_SAMPLES, REFINE_AT, RateTracker
from seat_twin.errors import ParameterError

NAN_POLICIES = ('hold', 'skip')
#: pushes of at most this many samples go sample by sample (:meth:`InputGuard._push_small`)
SMALL_PUSH = 16


@dataclass
class GuardCounters:
    """Counts of what the guard saw (all since construction or :meth:`InputGuard.reset`).

    Attributes
    ----------
    samples_in : int
        Samples received.
    samples_out : int
        Samples passed on (to the stepper).
    nonfinite : int
        NaN / inf samples received.
    held : int
        Non-finite samples replaced by the last finite value (``nan_policy='hold'``).
    skipped : int
        Non-finite samples dropped (``nan_policy='skip'``).
    gaps : int
        Stamp steps longer than ``gap_factor`` sample periods.
    gap_s : float
        Total missing time in the gaps [s] (each gap's step minus one period).
    max_gap_s : float
        Longest stamp step seen in a gap [s].
    missing : int
        Grid samples missing in the gaps (``round(step / T) - 1`` summed).
    lost : int
        Samples sent by the source that did not arrive (see the module docstring).
    backwards : int
        Samples dropped because their stamp did not advance.
    restarts : int
        Source restarts (stamp jumped back by more than ``restart_s``).
    no_rate : int
        Samples dropped because their sample rate could not be told (a stream of one sample).
    """

    samples_in: int = 0
    samples_out: int = 0
    nonfinite: int = 0
    held: int = 0
    skipped: int = 0
    gaps: int = 0
    gap_s: float = 0.0
    max_gap_s: float = 0.0
    missing: int = 0
    lost: int = 0
    backwards: int = 0
    restarts: int = 0
    no_rate: int = 0

    def as_dict(self) -> dict:
        """Return the counters as a dict (JSON keys = attribute names)."""
        return asdict(self)


@dataclass
class Segment:
    """Contiguous clean samples, all integrated at one sample rate.

    Attributes
    ----------
    stamp_ns : numpy.ndarray, shape (N,), int64
        Header stamps [ns].
    values : numpy.ndarray, shape (N,), float64
        Samples, all finite [SI units].
    held : numpy.ndarray, shape (N,), bool
        True where a non-finite input was replaced.
    restart : bool
        The source restarted just before this segment (reset the stepper).
    fs_hz : float
        Sample rate the samples are integrated at [Hz].
    """

    stamp_ns: np.ndarray
    values: np.ndarray
    held: np.ndarray
    restart: bool = False
    fs_hz: float = math.nan

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])


@dataclass
class _Piece:
    """Samples accepted by the rate-free part of the policy, waiting for their rate."""

    t: np.ndarray          # (K,) int64 stamps of the kept samples (not backwards)
    v: np.ndarray          # (K,) float64 values, non-finite ones replaced (hold) or as is
    held: np.ndarray       # (K,) bool, non-finite input
    out: np.ndarray        # (K,) bool, passed on (False: skipped non-finite)
    prev: np.ndarray       # (K,) int64 stamp of the kept sample before (valid where ref)
    ref: np.ndarray        # (K,) bool, has a previous stamp in its stream
    restart: bool          # first piece of a restarted source
    added: bool = False    # stamps given to the rate tracker


@dataclass
class InputGuard:
    """Stateful sanitiser of a stamped scalar stream (see the module docstring for the policy).

    Parameters
    ----------
    fs_hz : float, optional
        Declared sample rate [Hz]; ``None`` or 0: estimated from the stamps
        (:class:`~seat_twin.bags.rate.RateTracker`).
    nan_policy : {'hold', 'skip'}
        What happens to non-finite samples.
    gap_factor : float
        A stamp step longer than ``gap_factor`` periods is a gap (> 1).
    restart_s : float
        A stamp going back by more than this [s] is a restart of the source.
    loss_from_stamps : bool
        The source samples on a regular clock (a rig DAQ): every missing grid stamp is a lost
        sample (when the stream carries no sequence number).
    first_estimate : int
        Stamps of the first rate estimate.
    refine_at : tuple of int
        Stamp counts of the rate refinements.

    Raises
    ------
    ParameterError
        A setting out of range (names it).
    """

    fs_hz: float | None = None
    nan_policy: str = 'hold'
    gap_factor: float = 1.5
    restart_s: float = 1.0
    loss_from_stamps: bool = False
    first_estimate: int = FIRST_ESTIMATE_SAMPLES
    refine_at: tuple = REFINE_AT
    counters: GuardCounters = field(default_factory=GuardCounters)

    def __post_init__(self) -> None:
        if self.nan_policy not in NAN_POLICIES:
            raise ParameterError(f'nan_policy must be one of {list(NAN_POLICIES)}, '
                                 f'got {self.nan_policy!r}', quantity='nan_policy')
        if not (self.gap_factor > 1.0):
            raise ParameterError(f'gap_factor must be > 1, got {self.gap_factor!r}',
                                 quantity='gap_factor')
        if not (self.restart_s > 0.0):
            raise ParameterError(f'restart_s must be > 0 s, got {self.restart_s!r}',
                                 quantity='restart_s')
        if self.fs_hz is not None and not math.isfinite(self.fs_hz):
            raise ParameterError(f'sample_rate_hz must be finite, got {self.fs_hz!r}',
                                 quantity='sample_rate_hz')
        if self.fs_hz is not None and self.fs_hz <= 0:
            self.fs_hz = None
        self.declared_hz = self.fs_hz
        self.reset()

    def reset(self) -> None:
        """Forget the stream (last stamp, held value, waiting samples), zero the counters.

        A declared rate is kept; an estimated one is estimated again.
        """
        self.counters = GuardCounters()
        self.rate = RateTracker(self.declared_hz, first=self.first_estimate,
                                refine_at=tuple(self.refine_at))
        self.fs_hz = self.declared_hz
        self._last_t: int | None = None
        self._last_finite = 0.0
        self._last_seq: int | None = None
        self._queue: list[_Piece] = []
        self._restart_next = False      # the next piece starts a restarted source
        self._pending_restart = False   # a restart whose first sample is not out yet

    # ------------------------------------------------------------------ state
    @property
    def period_ns(self) -> float | None:
        """Sample period in use [ns] (None before the rate is known)."""
        return 1e9 / self.fs_hz if self.fs_hz else None

    @property
    def fs_source(self) -> str:
        """``'declared'`` or ``'estimated'``."""
        return self.rate.source

    @property
    def last_stamp_ns(self) -> int | None:
        """Stamp of the last sample accepted (None before any)."""
        return self._last_t

    @property
    def pending(self) -> int:
        """Samples accepted and waiting for the sample rate."""
        return sum(int(p.t.size) for p in self._queue)

    # ------------------------------------------------------------------ feeding
    def push(self, stamp_ns, values, seq=None) -> list[Segment]:
        """Feed samples; return the clean segments that are ready.

        Parameters
        ----------
        stamp_ns : array_like of int, shape (N,)
            Header stamps [ns].
        values : array_like of float, shape (N,)
            Samples [SI units].
        seq : array_like of int, shape (N,), optional
            Sequence numbers of the samples at the source, from 0 (each skipped number is a
            lost sample; a number not above the previous one starts a new sequence).

        Returns
        -------
        list of Segment
            Empty while the rate is being estimated.
        """
        t = np.asarray(stamp_ns, dtype=np.int64).reshape(-1)
        v = np.asarray(values, dtype=np.float64).reshape(-1)
        if t.shape != v.shape:
            raise ValueError(f'InputGuard.push: {t.size} stamps for {v.size} values')
        if seq is not None:
            self._count_seq(np.asarray(seq, dtype=np.float64).reshape(-1), t.size)
        elif t.size <= SMALL_PUSH and self._steady():
            return self._push_small(t, v)
        self._accept(t, v)
        return self._release(final=False)

    # ------------------------------------------------------------------ few samples
    def _steady(self) -> bool:
        """Tell whether samples can go through :meth:`_push_one`.

        They can once the rate is known, nothing waits for it and no restart is pending.
        """
        return not self._queue and not self._restart_next and self.rate.ready

    def _push_small(self, t: np.ndarray, v: np.ndarray) -> list[Segment]:
        """:meth:`push` of a few samples in steady state, sample by sample in plain Python.

        The same policy as :meth:`_accept` + :meth:`_release` (and the same counters, rates
        and outputs: the per-message cost of the vectorised form, ~70 us, dominates the live
        per-sample path, where a message carries one sample). A restart hands the samples
        from there on to the vectorised form.
        """
        restart = self._pending_restart
        tl, vl = t.tolist(), v.tolist()
        if len(tl) == 1:                 # one message, one sample
            got = self._push_one(tl[0], vl[0])
            if got:
                self._pending_restart = False
                self.fs_hz = got[2]
                self.counters.samples_out += 1
                return [Segment(t.copy(), np.array([got[0]]), np.array([got[1]]), restart,
                                got[2])]
            if got is not None:
                return []
        ts, vs, hs, fs = [], [], [], []
        rest = None
        for i, (ti, vi) in enumerate(zip(tl, vl, strict=True)):
            got = self._push_one(ti, vi)
            if got is None:             # the source restarted: the general form
                rest = i
                break
            if got:
                ts.append(ti)
                vs.append(got[0])
                hs.append(got[1])
                fs.append(got[2])
        out: list[Segment] = []
        if ts:
            self._pending_restart = False
            a = 0
            for b in range(1, len(fs) + 1):    # one segment per rate (a refinement)
                if b == len(fs) or fs[b] != fs[a]:
                    out.append(Segment(np.array(ts[a:b], dtype=np.int64),
                                       np.array(vs[a:b], dtype=np.float64),
                                       np.array(hs[a:b], dtype=bool), restart and a == 0,
                                       float(fs[a])))
                    a = b
            self.fs_hz = out[-1].fs_hz
            self.counters.samples_out += len(ts)
        if rest is not None:
            self._accept(t[rest:], v[rest:])
            out += self._release(final=False)
        return out

    def _push_one(self, t: int, v: float):
        """One sample in steady state (see :meth:`_steady`).

        Returns
        -------
        tuple or None
            ``(value, held, fs_hz)`` of a sample passed on; ``()`` for a sample dropped
            (backwards, or skipped non-finite); None, with nothing changed, if the sample is a
            restart of the source (the caller hands it to the vectorised form).
        """
        last = self._last_t
        if last is not None and float(last - t) > self.restart_s * 1e9:
            return None
        c = self.counters
        c.samples_in += 1
        finite = math.isfinite(v)
        if not finite:
            c.nonfinite += 1
        if last is not None and t <= last:
            c.backwards += 1
            return ()
        self._last_t = t
        if finite:
            self._last_finite = v
            passed = True
        elif self.nan_policy == 'hold':
            v = self._last_finite
            c.held += 1
            passed = True
        else:
            c.skipped += 1
            passed = False
        rate = self.rate
        rate.add_one(t)
        fs = rate.take_one()
        if last is not None:
            period = 1e9 / fs
            step = float(t - last)
            if step > self.gap_factor * period:
                c.gaps += 1
                c.gap_s += (step - period) * 1e-9
                c.max_gap_s = max(c.max_gap_s, step * 1e-9)
                miss = max(round(step / period) - 1, 0)
                c.missing += miss
                if self.loss_from_stamps and self._last_seq is None:
                    c.lost += miss
        if not passed:
            return ()
        return v, not finite, fs

    def flush(self) -> list[Segment]:
        """End of the stream: estimate the rate on what there is and return what waited.

        Samples whose rate cannot be told (a stream of a single sample) are dropped and
        counted ``no_rate``.
        """
        return self._release(final=True)

    # ------------------------------------------------------------------ rate-free part
    def _count_seq(self, s: np.ndarray, n: int) -> None:
        if s.size != n:
            raise ValueError(f'InputGuard.push: {s.size} sequence numbers for {n} samples')
        if not s.size:
            return
        s = np.rint(s).astype(np.int64)
        prev = np.empty_like(s)
        prev[0] = -1 if self._last_seq is None else self._last_seq
        prev[1:] = s[:-1]
        # a sequence starts at 0: numbers skipped after the previous one, or before the first
        # one of a new sequence (a number not above the previous one), were lost
        lost = np.where(s > prev, s - prev - 1, s)
        self.counters.lost += int(np.sum(lost))
        self._last_seq = int(s[-1])

    def _accept(self, t: np.ndarray, v: np.ndarray) -> None:
        """Backwards stamps, restarts and non-finite values (they need no sample rate)."""
        c = self.counters
        c.samples_in += int(t.size)
        restart_ns = self.restart_s * 1e9
        start = 0
        while start < t.size:
            # reference of each sample = latest stamp accepted before it in its stream; a
            # sample that does not advance it is dropped, so including dropped samples in the
            # running maximum changes nothing
            tt = t[start:]
            prev = np.empty(tt.size, dtype=np.int64)
            first_ref = self._last_t if self._last_t is not None else np.iinfo(np.int64).min
            prev[0] = first_ref
            if tt.size > 1:
                prev[1:] = np.maximum(np.maximum.accumulate(tt[:-1]), first_ref)
            has_ref = np.ones(tt.size, dtype=bool)
            if self._last_t is None:
                has_ref[0] = False
            jump_back = has_ref & (prev - tt > restart_ns)
            stop = int(np.argmax(jump_back)) if jump_back.any() else tt.size
            seg_t, seg_v = tt[:stop], v[start:start + stop]
            seg_prev, seg_ref = prev[:stop], has_ref[:stop]
            finite = np.isfinite(seg_v)
            backwards = seg_ref & (seg_t <= seg_prev)
            keep = ~backwards
            c.backwards += int(np.count_nonzero(backwards))
            c.nonfinite += int(np.count_nonzero(~finite))
            if keep.any():
                self._last_t = int(seg_t[keep][-1])
            kt, kv, kf = seg_t[keep], seg_v[keep], finite[keep]
            if self.nan_policy == 'hold':
                # each non-finite sample takes the last finite value before it (zero before any)
                idx = np.where(kf, np.arange(kv.size), -1)
                np.maximum.accumulate(idx, out=idx)
                kv = np.where(idx >= 0, kv[np.maximum(idx, 0)], self._last_finite)
                c.held += int(np.count_nonzero(~kf))
                out = np.ones(kt.size, bool)
            else:
                c.skipped += int(np.count_nonzero(~kf))
                out = kf
            if kf.any():
                self._last_finite = float(seg_v[keep][kf][-1])
            if kt.size or self._restart_next:
                self._queue.append(_Piece(kt, kv, ~kf, out, seg_prev[keep], seg_ref[keep],
                                          self._restart_next))
                self._restart_next = False
            if stop < tt.size:          # the source restarted at sample start + stop
                c.restarts += 1
                self._restart_next = True
                self._last_t = None
            start += stop

    # ------------------------------------------------------------------ rate-dependent part
    def _release(self, final: bool) -> list[Segment]:
        """Give every waiting piece whose rate is known its rate, gaps and segments."""
        segments: list[Segment] = []
        while self._queue:
            head = self._queue[0]
            if head.restart and not head.added:
                self.rate.restart()         # an estimated rate is estimated again
                self._pending_restart = True
            epoch = [head]
            for p in self._queue[1:]:       # the pieces of the same stream (up to a restart)
                if p.restart:
                    break
                epoch.append(p)
            for p in epoch:
                if not p.added:
                    self.rate.add(p.t)
                    p.added = True
            if not self.rate.ready:
                ended = final or len(epoch) < len(self._queue)   # ended, or restarted
                if not ended:
                    break
                if not self.rate.finish():  # fewer than two increasing stamps: no rate
                    self.counters.no_rate += sum(int(p.t.size) for p in epoch)
                    del self._queue[:len(epoch)]
                    self._pending_restart = False
                    continue
            self._queue.pop(0)
            segments += self._segments(head, self.rate.take(int(head.t.size)))
        if final and self._restart_next:
            self._restart_next = False
        self.counters.samples_out += sum(len(s) for s in segments)
        return segments

    def _segments(self, p: _Piece, fs: np.ndarray) -> list[Segment]:
        c = self.counters
        if p.t.size:
            period = 1e9 / fs
            step = (p.t - p.prev).astype(np.float64)
            gap = p.ref & (step > self.gap_factor * period)
            if gap.any():
                big, per = step[gap], period[gap]
                c.gaps += int(big.size)
                c.gap_s += float(np.sum(big - per)) * 1e-9
                c.max_gap_s = max(c.max_gap_s, float(big.max()) * 1e-9)
                miss = int(np.sum(np.maximum(np.rint(big / per).astype(np.int64) - 1, 0)))
                c.missing += miss
                if self.loss_from_stamps and self._last_seq is None:
                    c.lost += miss
        t, v, h, f = p.t[p.out], p.v[p.out], p.held[p.out], fs[p.out]
        if not t.size:
            return []
        cuts = np.flatnonzero(np.diff(f) != 0) + 1
        out = []
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, t.size], strict=True):
            out.append(Segment(np.ascontiguousarray(t[a:b]), np.ascontiguousarray(v[a:b]),
                               np.ascontiguousarray(h[a:b]), self._pending_restart,
                               float(f[a])))
            self._pending_restart = False
        self.fs_hz = out[-1].fs_hz
        return out


def clean_series(stamp_ns, values, fs_hz: float | None = None, **policy) -> tuple[list[Segment],
                                                                                  InputGuard]:
    """Whole-record form: run ``values`` through a fresh :class:`InputGuard`.

    Parameters
    ----------
    stamp_ns, values : array_like, shape (N,)
        Header stamps [ns] and samples.
    fs_hz : float, optional
        Declared sample rate [Hz].
    **policy
        Other :class:`InputGuard` settings.

    Returns
    -------
    segments : list of Segment
    guard : InputGuard
        Its ``counters`` and rate (``fs_hz``, ``rate.schedule``).
    """
    guard = InputGuard(fs_hz=fs_hz, **policy)
    segs = guard.push(stamp_ns, values)
    segs += guard.flush()
    return segs, guard


__all__ = ['NAN_POLICIES', 'GuardCounters', 'Segment', 'InputGuard', 'clean_series']
