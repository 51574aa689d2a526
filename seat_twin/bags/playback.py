"""Replay scheduling for the excitation node (ROS-free, wall clock passed in).

A :class:`Source` yields samples by *virtual index* ``i`` (0, 1, 2, ...; with looping ``i``
runs past the end of the data and wraps), each with a playback time ``t_rel_ns(i)`` relative to
the first sample, a header stamp ``stamps_ns(i)`` and values (x, z) in m/s^2.
:class:`BagSource` replays a recorded :class:`~seat_twin.bags.io.Series` exactly as recorded:
:func:`replay_plan` says which samples (the one count the excitation node and the launcher
share), NaN values and stamps going backwards included, at their recording times, so the
twin's input guard (:mod:`seat_twin.graph.guard`) is the only place that decides about them;
:class:`GeneratorSource` computes samples of a synthetic generator on demand, so its amplitude
can change live.

:class:`Playback` maps wall time (monotonic ns) to playback time like ``ros2 bag play``:
``play_ns(now) = origin_play + (now - origin_wall) * rate``; sample ``i`` is *due* when
``t_rel_ns(i) <= play_ns(now)``. Pause freezes the playback time, resume and rate changes
re-anchor it, so no sample is skipped or repeated by either.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seat_twin.bags import synth
from seat_twin.errors import ParameterError, SignalError


class Source:
    """Samples by virtual index. ``n_total`` is None for an endless source."""

    fs_hz: float
    n_total: int | None
    first_stamp_ns: int
    frame_id: str

    def t_rel_ns(self, i: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        """Playback time [ns] of virtual samples ``i`` since the first (non-decreasing)."""
        raise NotImplementedError

    def stamps_ns(self, i: np.ndarray) -> np.ndarray:
        """Header stamps [ns] of virtual samples ``i`` (``stamp_mode='bag'``)."""
        return self.first_stamp_ns + self.t_rel_ns(i)

    def values(self, i: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:  # pragma: no cover
        """Values (x, z or None) [m/s^2] of virtual samples ``i``."""
        raise NotImplementedError


@dataclass(frozen=True)
class ReplayPlan:
    """The exact samples a replay publishes, in order: the one sample count of a replay.

    The replay is ``ros2 bag play``'s: every message of the selection, as recorded (NaN values
    and stamps that go backwards included: the twin's input guard decides about them), at its
    recording (log) time.

    Attributes
    ----------
    index : numpy.ndarray, shape (N,), int64
        Indices into the series of the samples published in one pass.
    stamp_ns : numpy.ndarray, shape (N,), int64
        Their header stamps as recorded [ns].
    play_ns : numpy.ndarray, shape (N,), int64
        Their playback time since the first one [ns], non-decreasing (recording time).
    values : numpy.ndarray, shape (N,)
        Their values as recorded [m/s^2].
    loop : bool
        The selection repeats; pass ``k`` is shifted by ``k * loop_period_ns`` in playback
        time and in stamps.
    loop_period_ns : int
        Playback time of one pass: the span of the selection plus one sample period.
    """

    index: np.ndarray
    stamp_ns: np.ndarray
    play_ns: np.ndarray
    values: np.ndarray
    loop: bool
    loop_period_ns: int

    @property
    def n(self) -> int:
        """Samples published per pass (all of them without ``loop``)."""
        return int(self.index.size)

    @property
    def n_total(self) -> int | None:
        """Samples the replay publishes in all (None: endless, ``loop``)."""
        return None if self.loop else self.n

    def samples(self, i) -> tuple[np.ndarray, np.ndarray]:
        """Stamps [ns] and values of virtual samples ``i`` (0, 1, ...; past ``n`` with loop)."""
        i = np.asarray(i, dtype=np.int64)
        k = i % self.n
        return self.stamp_ns[k] + (i // self.n) * self.loop_period_ns, self.values[k]


def _median_step_ns(play: np.ndarray) -> int:
    d = np.diff(play)
    d = d[d > 0]
    return int(np.median(d)) if d.size else 1_000_000


def replay_plan(series, start_offset_s: float = 0.0, duration_s: float = 0.0,
                loop: bool = False, period_ns: float | None = None,
                name: str | None = None) -> ReplayPlan:
    """Plan the samples a replay of ``series`` publishes (excitation node and launcher).

    Parameters
    ----------
    series : seat_twin.bags.io.Series
        The recorded channel (``t_ns`` header stamps, ``log_ns`` recording times,
        ``values``), as read: not cleaned.
    start_offset_s : float
        Skip this much recording time from the first message [s] (``ros2 bag play
        --start-offset``).
    duration_s : float
        Replay this much recording time from there [s]; 0 = to the end.
    loop : bool
        Repeat the selection.
    period_ns : float, optional
        Sample period [ns] at the loop seam; default the median positive step of the
        recording times (pass the rate estimate of :mod:`seat_twin.bags.rate` when known).
    name : str, optional
        What the series is, for messages (default its path and topic).

    Returns
    -------
    ReplayPlan

    Raises
    ------
    SignalError
        An empty series.
    ParameterError
        Negative offset or duration, or a selection with no sample.
    """
    what = name or f'{getattr(series, "path", "")} {getattr(series, "topic", "")}'.strip()
    t = np.asarray(series.t_ns, dtype=np.int64)
    if t.size < 1:
        raise SignalError(f'{what}: no samples to replay')
    if start_offset_s < 0 or duration_s < 0:
        raise ParameterError(f'{what}: start_offset_s and duration_s must be >= 0, got '
                             f'{start_offset_s}, {duration_s}', quantity='start_offset_s')
    log = getattr(series, 'log_ns', None)
    log = t if log is None else np.asarray(log, dtype=np.int64)
    play_all = np.maximum.accumulate(log - log[0])      # recording order, never backwards
    lo = int(round(start_offset_s * 1e9))
    sel = play_all >= lo
    if duration_s > 0:
        sel &= play_all < lo + int(round(duration_s * 1e9))
    if not np.any(sel):
        span = float(play_all[-1]) * 1e-9
        raise ParameterError(f'{what}: start_offset_s={start_offset_s} duration_s='
                             f'{duration_s} selects no sample of a {span:.3f} s recording',
                             quantity='start_offset_s')
    index = np.flatnonzero(sel).astype(np.int64)
    play = play_all[index] - play_all[index[0]]
    step = int(round(period_ns)) if period_ns else _median_step_ns(play)
    return ReplayPlan(index=index, stamp_ns=t[index], play_ns=play,
                      values=np.asarray(series.values, dtype=np.float64)[index],
                      loop=bool(loop), loop_period_ns=int(play[-1]) + step)


class _Arrays:
    """The fields :func:`replay_plan` reads, from plain arrays."""

    def __init__(self, t_ns, values, log_ns=None) -> None:
        self.t_ns = np.asarray(t_ns, dtype=np.int64)
        self.values = np.asarray(values, dtype=np.float64)
        self.log_ns = None if log_ns is None else np.asarray(log_ns, dtype=np.int64)


class BagSource(Source):
    """A recorded series replayed as recorded (:func:`replay_plan`), optionally looped.

    Parameters
    ----------
    t_ns : array_like of int, shape (N,)
        Header stamps as recorded [ns] (may go backwards: published as they are).
    x : array_like, shape (N,)
        Values for ``accel.linear.x`` of the output [m/s^2] (NaN published as NaN).
    z : array_like, shape (N,), optional
        Values for ``accel.linear.z``.
    log_ns : array_like of int, shape (N,), optional
        Recording times [ns] (default the stamps' running maximum, as :func:`~seat_twin.bags.
        io.write_bag` records them).
    start_offset_s, duration_s, loop, period_ns
        As :func:`replay_plan`.
    frame_id : str
        Header frame of the output.
    name : str
        What the series is, for messages.
    """

    def __init__(self, t_ns, x, z=None, *, log_ns=None, start_offset_s: float = 0.0,
                 duration_s: float = 0.0, loop: bool = False, period_ns: float | None = None,
                 frame_id: str = '', name: str = 'bag') -> None:
        t = np.asarray(t_ns, dtype=np.int64)
        if log_ns is None and t.size:
            log_ns = np.maximum.accumulate(t)
        plan = replay_plan(_Arrays(t, x, log_ns), start_offset_s, duration_s, loop,
                           period_ns, name)
        self.plan = plan
        self.t = plan.stamp_ns
        self.x = plan.values
        self.z = None if z is None else np.asarray(z, dtype=np.float64)[plan.index]
        self.first_stamp_ns = int(self.t[0])
        self.rel = plan.play_ns
        self.n = plan.n
        self.loop = plan.loop
        self.period_ns = plan.loop_period_ns
        self.dt_ns = self.period_ns - int(self.rel[-1])
        self.fs_hz = 1e9 / self.dt_ns
        self.n_total = plan.n_total
        self.frame_id = frame_id

    def t_rel_ns(self, i):
        """Playback time [ns] of virtual samples ``i`` (recording time, loops appended)."""
        i = np.asarray(i, dtype=np.int64)
        return self.rel[i % self.n] + (i // self.n) * self.period_ns

    def stamps_ns(self, i):
        """Header stamps [ns] of virtual samples ``i``, as recorded (shifted per loop pass)."""
        return self.plan.samples(i)[0]

    def values(self, i):
        """Values (x, z or None) [m/s^2] of virtual samples ``i``, as recorded."""
        k = np.asarray(i, dtype=np.int64) % self.n
        return self.x[k], (None if self.z is None else self.z[k])


@dataclass
class GeneratorSettings:
    """Synthetic excitation settings.

    ``amplitude``: peak (sine, sweep), rms (random) or peak deceleration magnitude (shock; the
    output is negative x), m/s^2.
    """

    kind: str = 'sine'             # sine | sweep | random | shock
    amplitude: float = 1.0
    freq_hz: float = 1.6           # sine
    f0_hz: float = 0.5             # sweep start / random band low edge
    f1_hz: float = 8.0             # sweep end / random band high edge
    sweep_s: float = 60.0          # sweep period
    shock_start_s: float = 1.0
    shock_rise_s: float = synth.SHOCK_RISE_S
    shock_duration_s: float = synth.SHOCK_DURATION_S
    fs_hz: float = 500.0
    duration_s: float = 0.0        # 0: endless (shock: start + duration + 2.1 s)
    seed: int = 0
    random_period_s: float = 64.0

    KINDS = ('sine', 'sweep', 'random', 'shock')


class GeneratorSource(Source):
    """Samples of a generator at ``fs_hz``.

    ``settings.amplitude`` / ``freq_hz`` may change between calls (live parameters) and apply
    to the samples computed after the change.
    """

    def __init__(self, settings: GeneratorSettings, *, loop: bool = False,
                 frame_id: str = 'floor', first_stamp_ns: int = 0) -> None:
        s = settings
        if s.kind not in GeneratorSettings.KINDS:
            raise ParameterError(f'generator kind {s.kind!r} unknown; expected one of '
                                 f'{list(GeneratorSettings.KINDS)}')
        if not (math.isfinite(s.fs_hz) and s.fs_hz > 0):
            raise ParameterError(f'generator fs_hz: expected > 0, got {s.fs_hz}')
        self.settings = s
        self.fs_hz = float(s.fs_hz)
        self.dt_ns = 1e9 / self.fs_hz
        duration = s.duration_s
        if s.kind == 'shock' and duration <= 0:
            duration = s.shock_start_s + s.shock_duration_s + 2.1
        self.n = int(round(duration * self.fs_hz)) if duration > 0 else None
        self.loop = bool(loop) and self.n is not None
        self.n_total = None if (self.n is None or self.loop) else self.n
        self.frame_id = frame_id
        self.first_stamp_ns = int(first_stamp_ns)
        self._random = None
        if s.kind == 'random':
            self._random = synth.BandLimitedRandom(1.0, s.f0_hz, s.f1_hz, s.fs_hz,
                                                   s.random_period_s, s.seed)
        self.check()

    def check(self) -> None:
        """Validate the current settings (raises ParameterError naming the parameter)."""
        s = self.settings
        t = np.zeros(1)
        if s.kind == 'sine':
            synth.sine(t, s.freq_hz, s.amplitude)
        elif s.kind == 'sweep':
            synth.swept_sine(t, s.f0_hz, s.f1_hz, s.sweep_s, s.amplitude)
        elif s.kind == 'shock':
            synth.triangular_shock(t, -abs(s.amplitude), s.shock_rise_s, s.shock_duration_s)

    def _k(self, i):
        i = np.asarray(i, dtype=np.int64)
        return i % self.n if self.loop else i

    def t_rel_ns(self, i):
        """Time [ns] of virtual samples ``i`` since the first, ``i / fs`` rounded."""
        i = np.asarray(i, dtype=np.int64)
        return np.round(i * self.dt_ns).astype(np.int64)

    def values(self, i):
        """Compute the generator values (x, None) [m/s^2] of virtual samples ``i``."""
        s = self.settings
        k = self._k(i)
        t = k / self.fs_hz
        if s.kind == 'sine':
            x = synth.sine(t, s.freq_hz, s.amplitude)
        elif s.kind == 'sweep':
            x = synth.swept_sine(t, s.f0_hz, s.f1_hz, s.sweep_s, s.amplitude)
        elif s.kind == 'random':
            x = s.amplitude * self._random(k)
        else:
            x = synth.triangular_shock(t, -abs(s.amplitude), s.shock_rise_s,
                                       s.shock_duration_s, s.shock_start_s)
        return x, None


@dataclass
class Playback:
    """Wall-clock to playback-time mapping with rate, pause and resume.

    All times are integer ns; ``now_ns`` comes from a monotonic clock supplied by the caller.
    """

    source: Source
    rate: float = 1.0
    paused: bool = False
    next_i: int = 0
    origin_wall_ns: int = 0
    origin_play_ns: float = 0.0
    started: bool = False

    def start(self, now_ns: int) -> None:
        """Anchor playback time at wall time ``now_ns`` (monotonic ns)."""
        self._check_rate(self.rate)
        self.origin_wall_ns = int(now_ns)
        self.origin_play_ns = float(self.source.t_rel_ns(np.array([self.next_i]))[0])
        self.started = True

    @staticmethod
    def _check_rate(rate: float) -> None:
        if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
            raise ParameterError(f'rate: expected a finite value > 0, got {rate!r}')

    def play_ns(self, now_ns: int) -> float:
        """Playback time (ns since the first sample) at wall time ``now_ns``."""
        if self.paused or not self.started:
            return self.origin_play_ns
        return self.origin_play_ns + (now_ns - self.origin_wall_ns) * self.rate

    def set_rate(self, rate: float, now_ns: int) -> None:
        """Change the speed factor at wall time ``now_ns`` (re-anchored: nothing skipped)."""
        self._check_rate(rate)
        self.origin_play_ns = self.play_ns(now_ns)
        self.origin_wall_ns = int(now_ns)
        self.rate = float(rate)

    def pause(self, now_ns: int) -> None:
        """Freeze playback time at wall time ``now_ns``."""
        if not self.paused:
            self.origin_play_ns = self.play_ns(now_ns)
            self.paused = True

    def resume(self, now_ns: int) -> None:
        """Resume at wall time ``now_ns`` from the frozen playback time."""
        if self.paused:
            self.origin_wall_ns = int(now_ns)
            self.paused = False

    @property
    def finished(self) -> bool:
        """True once every sample of a finite source was taken."""
        n = self.source.n_total
        return n is not None and self.next_i >= n

    def due(self, now_ns: int, max_n: int = 100_000) -> np.ndarray:
        """Virtual indices of the samples due at ``now_ns`` and not yet taken (then taken)."""
        if self.paused or self.finished:
            return np.zeros(0, dtype=np.int64)
        play = self.play_ns(now_ns)
        i0 = self.next_i
        n_total = self.source.n_total
        hi = i0 + max_n if n_total is None else min(i0 + max_n, n_total)
        # first index in [i0, hi) whose playback time exceeds ``play``: galloping from i0 (a
        # real-time tick finds one or two due samples in 2-3 evaluations), then binary search
        lo, top = i0, hi
        t_of = self.source.t_rel_ns
        step = 1
        while lo + step <= top and t_of(np.array([lo + step - 1]))[0] <= play:
            lo += step
            step *= 2
        top = min(top, lo + step - 1)
        while lo < top:
            mid = (lo + top) // 2
            if t_of(np.array([mid]))[0] <= play:
                lo = mid + 1
            else:
                top = mid
        cand = np.arange(i0, lo, dtype=np.int64)
        self.next_i = i0 + int(cand.size)
        return cand

    def take_all(self, max_n: int) -> np.ndarray:
        """As-fast-as-possible mode: the next ``max_n`` samples regardless of wall time."""
        n_total = self.source.n_total
        hi = self.next_i + max_n if n_total is None else min(self.next_i + max_n, n_total)
        idx = np.arange(self.next_i, hi, dtype=np.int64)
        self.next_i = hi
        if idx.size:
            self.origin_play_ns = float(self.source.t_rel_ns(idx[-1:])[0])
        return idx

    def due_wall_ns(self, i: int) -> float | None:
        """Wall time (ns) at which virtual sample ``i`` is due (None when paused)."""
        if self.paused or not self.started:
            return None
        t = float(self.source.t_rel_ns(np.array([i]))[0])
        return self.origin_wall_ns + (t - self.origin_play_ns) / self.rate
