"""The twin's input policy: what reaches the stepper when the excitation stream misbehaves.

The stepper (:class:`seat_twin.model.stepper.TwinStepper`) integrates at a fixed sample rate and
must never see a NaN. A live stream (a bag replay, a rig driver) can deliver non-finite samples,
time gaps, stamps going backwards and restarts. :class:`InputGuard` turns the stream into clean
segments and counts every anomaly; the ``twin`` node and ``seat-twin simulate`` both use it, so
the offline and live twins feed the stepper the same samples.

Policy (every case is counted in :class:`GuardCounters`):

- **non-finite sample** (NaN, ±inf): never fed to the stepper. ``nan_policy='hold'`` (default)
  replaces it by the last finite input (zero before any), so the sample clock stays regular
  for the ISO 2631 filters downstream, and flags it ``held``; ``'skip'`` drops the sample (its
  stamp still advances the gap reference, so no gap is reported for it).
- **time gap** (stamp step > ``gap_factor`` / fs): counted with its length; the samples are
  integrated as if contiguous (the stepper has no notion of missing time). The missing time is
  reported (``gap_s``), not invented.
- **stamp not after the previous one** by less than ``restart_s``: the sample is dropped
  (duplicate or out of order) and counted ``backwards``.
- **stamp earlier than the previous one by more than ``restart_s``**: the source restarted (a
  restarted bag replay). A new segment starts with ``restart=True``; the node resets the
  stepper to rest if its ``reset_on_restart`` parameter is set. Counted ``restarts``.

Stamps are integer ns (header stamps). The sample rate is given, or estimated from the median
positive stamp step of the first ``fs_probe`` samples (``1e9 / median``, the formula of
:attr:`seat_twin.bags.io.Series.fs_hz`).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from seat_twin.errors import ParameterError

NAN_POLICIES = ('hold', 'skip')


@dataclass
class GuardCounters:
    """Counts of what the guard saw (all since construction or :meth:`InputGuard.reset`)."""

    samples_in: int = 0       #: samples received
    samples_out: int = 0      #: samples passed on (to the stepper)
    nonfinite: int = 0        #: NaN / inf samples received
    held: int = 0             #: non-finite samples replaced by the last finite value
    skipped: int = 0          #: non-finite samples dropped (nan_policy 'skip')
    gaps: int = 0             #: stamp steps longer than gap_factor sample periods
    gap_s: float = 0.0        #: total missing time in the gaps [s]
    max_gap_s: float = 0.0    #: longest stamp step seen in a gap [s]
    backwards: int = 0        #: samples dropped because their stamp did not advance
    restarts: int = 0         #: source restarts (stamp jumped back by more than restart_s)

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class Segment:
    """Contiguous clean samples. ``restart``: the source restarted just before this segment."""

    stamp_ns: np.ndarray            # (N,) int64
    values: np.ndarray              # (N,) float64, all finite
    held: np.ndarray                # (N,) bool, True where a non-finite input was replaced
    restart: bool = False

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])


@dataclass
class InputGuard:
    """Stateful sanitiser of a stamped scalar stream (see the module docstring for the policy).

    Args:
        fs_hz: sample rate [Hz]; ``None`` or 0 = estimate from the first ``fs_probe`` samples
            (those are buffered until then).
        nan_policy: ``'hold'`` or ``'skip'``.
        gap_factor: a stamp step longer than ``gap_factor / fs`` is a gap (> 1).
        restart_s: a stamp going back by more than this [s] is a restart of the source.
        fs_probe: samples used to estimate the rate (>= 2).
    """

    fs_hz: float | None = None
    nan_policy: str = 'hold'
    gap_factor: float = 1.5
    restart_s: float = 1.0
    fs_probe: int = 16
    counters: GuardCounters = field(default_factory=GuardCounters)

    def __post_init__(self) -> None:
        if self.nan_policy not in NAN_POLICIES:
            raise ParameterError(f'nan_policy must be one of {list(NAN_POLICIES)}, '
                                 f'got {self.nan_policy!r}')
        if not (self.gap_factor > 1.0):
            raise ParameterError(f'gap_factor must be > 1, got {self.gap_factor!r}')
        if not (self.restart_s > 0.0):
            raise ParameterError(f'restart_s must be > 0 s, got {self.restart_s!r}')
        if self.fs_hz is not None and self.fs_hz <= 0:
            self.fs_hz = None
        if self.fs_hz is not None and not math.isfinite(self.fs_hz):
            raise ParameterError(f'fs_hz must be finite, got {self.fs_hz!r}')
        self.fs_probe = max(2, int(self.fs_probe))
        self.reset()

    def reset(self) -> None:
        """Forget the stream (last stamp, held value, probe buffer) and zero the counters.
        A rate that was given is kept; an estimated one is estimated again."""
        self.counters = GuardCounters()
        self._last_t: int | None = None
        self._last_finite = 0.0
        self._probe_t: list[int] = []
        self._probe_v: list[float] = []
        self._pending_restart = False
        if getattr(self, '_estimated', False):
            self.fs_hz = None
        self._estimated = False

    @property
    def period_ns(self) -> float | None:
        return 1e9 / self.fs_hz if self.fs_hz else None

    @property
    def last_stamp_ns(self) -> int | None:
        """Stamp of the last sample accepted (None before any)."""
        return self._last_t

    # ------------------------------------------------------------------------------------
    def push(self, stamp_ns, values) -> list[Segment]:
        """Feed samples (stamps in ns, values in SI units); return the clean segments that are
        ready (empty while the rate is being estimated)."""
        t = np.asarray(stamp_ns, dtype=np.int64).reshape(-1)
        v = np.asarray(values, dtype=np.float64).reshape(-1)
        if t.shape != v.shape:
            raise ValueError(f'InputGuard.push: {t.size} stamps for {v.size} values')
        if self.fs_hz is None:
            self._probe_t.extend(t.tolist())
            self._probe_v.extend(v.tolist())
            if len(self._probe_t) < self.fs_probe:
                return []
            pt = np.asarray(self._probe_t, dtype=np.int64)
            d = np.diff(pt)
            d = d[d > 0]
            if not d.size:
                return []  # no usable step yet: keep probing
            self.fs_hz = 1e9 / float(np.median(d))
            self._estimated = True
            t = pt
            v = np.asarray(self._probe_v, dtype=np.float64)
            self._probe_t, self._probe_v = [], []
        return self._process(t, v)

    def flush(self) -> list[Segment]:
        """Return samples still held for rate estimation (end of stream), estimating the rate
        from what there is; a single sample gets no rate (returned with fs unknown if needed)."""
        if self.fs_hz is not None or not self._probe_t:
            return []
        pt = np.asarray(self._probe_t, dtype=np.int64)
        d = np.diff(pt)
        d = d[d > 0]
        if not d.size:
            return []
        self.fs_hz = 1e9 / float(np.median(d))
        self._estimated = True
        v = np.asarray(self._probe_v, dtype=np.float64)
        self._probe_t, self._probe_v = [], []
        return self._process(pt, v)

    def _process(self, t: np.ndarray, v: np.ndarray) -> list[Segment]:
        c = self.counters
        period = 1e9 / self.fs_hz
        gap_ns = self.gap_factor * period
        restart_ns = self.restart_s * 1e9
        hold = self.nan_policy == 'hold'
        segments: list[Segment] = []
        out_t: list[int] = []
        out_v: list[float] = []
        out_h: list[bool] = []
        restart = self._pending_restart
        self._pending_restart = False
        last = self._last_t
        last_finite = self._last_finite
        for ti, vi in zip(t.tolist(), v.tolist()):
            c.samples_in += 1
            if last is not None:
                step = ti - last
                if step <= 0:
                    if -step > restart_ns:
                        c.restarts += 1
                        if out_t or restart:
                            segments.append(_segment(out_t, out_v, out_h, restart))
                            out_t, out_v, out_h = [], [], []
                        restart = True
                        last = None
                    else:
                        c.backwards += 1
                        if not math.isfinite(vi):
                            c.nonfinite += 1
                        continue
                elif step > gap_ns:
                    c.gaps += 1
                    c.gap_s += (step - period) * 1e-9
                    c.max_gap_s = max(c.max_gap_s, step * 1e-9)
            last = ti
            if math.isfinite(vi):
                last_finite = vi
                held = False
            else:
                c.nonfinite += 1
                if not hold:
                    c.skipped += 1
                    continue
                c.held += 1
                vi = last_finite
                held = True
            out_t.append(ti)
            out_v.append(vi)
            out_h.append(held)
        self._last_t = last
        self._last_finite = last_finite
        if out_t or restart:
            segments.append(_segment(out_t, out_v, out_h, restart))
        segments = [s for s in segments if len(s) or s.restart]
        # a restart with no sample yet is carried to the next call
        if segments and not len(segments[-1]):
            self._pending_restart = True
            segments.pop()
        c.samples_out += sum(len(s) for s in segments)
        return segments


def _segment(t, v, h, restart) -> Segment:
    return Segment(np.asarray(t, dtype=np.int64), np.asarray(v, dtype=np.float64),
                   np.asarray(h, dtype=bool), restart)


def clean_series(stamp_ns, values, fs_hz: float | None = None, **policy) -> tuple[list[Segment],
                                                                                  InputGuard]:
    """Whole-record form: run ``values`` through a fresh :class:`InputGuard` (offline twin).

    Returns the segments and the guard (its ``counters`` and estimated ``fs_hz``)."""
    guard = InputGuard(fs_hz=fs_hz, **policy)
    segs = guard.push(stamp_ns, values)
    segs += guard.flush()
    return segs, guard


__all__ = ['NAN_POLICIES', 'GuardCounters', 'Segment', 'InputGuard', 'clean_series']
