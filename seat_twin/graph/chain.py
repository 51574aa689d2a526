"""The offline twin: input guard → nonlinear stepper → ISO 2631 evaluation, in one call.

This is the one place where a recorded (or generated) floor acceleration becomes twin outputs
and SEAT values. The ``twin`` and ``seat`` nodes run the same three pieces on a live stream
(:class:`~seat_twin.graph.guard.InputGuard`, :class:`~seat_twin.model.stepper.TwinStepper`,
:class:`~seat_twin.graph.evaluation.SourceEvaluator`), and ``seat-twin simulate``, the gap
diagnoser and the design tools call :func:`simulate_series` / :func:`simulate_record`, so
offline and live give the same numbers from the same code.

Conventions: accelerations in m/s², x positive forward, stamps in integer nanoseconds. The
evaluated source is the paper's SEAT (§6, eqs. (9)–(10)): base = floor acceleration, seat =
lower-body acceleration (Wd), back = upper-body acceleration (Wc).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from seat_twin.errors import ParameterError, SignalError
from seat_twin.graph.evaluation import SourceEvaluator
from seat_twin.graph.guard import GuardCounters, InputGuard
from seat_twin.model.params import TwinParams
from seat_twin.model.stepper import StepOutput, TwinStepper

#: samples per stepper call when progress is reported (10 s at 1 kHz)
PROGRESS_CHUNK = 10_000


@dataclass
class TwinRun:
    """Result of one offline twin run.

    Attributes
    ----------
    t_ns : numpy.ndarray, shape (N,), int64
        Header stamps of the samples integrated [ns].
    floor_accel : numpy.ndarray, shape (N,)
        Floor acceleration integrated [m/s²] (non-finite inputs replaced as the guard says).
    output : StepOutput
        The stepper's outputs, one per sample integrated.
    fs_hz : float
        Sample rate in use at the end of the run [Hz] (the evaluation's rate).
    counters : GuardCounters
        What the input guard saw (non-finite samples, gaps, stamps going backwards, restarts,
        lost samples).
    evaluator : SourceEvaluator or None
        ISO 2631 evaluation of the run (None when ``evaluate=False``).
    params : TwinParams
        Parameters of the run.
    restarts_at : list of int
        Samples of the run at which the source restarted (stepper reset to rest).
    fs_source : {'declared', 'estimated'}
        How the sample rate was obtained.
    rate_schedule : list of (int, float)
        ``(first sample of the run, rate [Hz])`` of every rate used (:mod:`seat_twin.bags.rate`).
    """

    t_ns: np.ndarray
    floor_accel: np.ndarray
    output: StepOutput
    fs_hz: float
    counters: GuardCounters
    evaluator: SourceEvaluator | None
    params: TwinParams
    restarts_at: list[int] = field(default_factory=list)
    fs_source: str = 'declared'
    rate_schedule: list[tuple[int, float]] = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.t_ns.shape[0])

    def input_summary(self) -> dict[str, Any]:
        """Return the samples, rate and input counters of the run (twin diagnostics keys).

        Returns
        -------
        dict
            ``samples_in``, ``samples_integrated``, ``samples_lost`` (numbers, never None),
            ``fs_hz`` [Hz], ``fs_source``, ``fs_updates``, ``duration_s`` and ``input`` (every
            :class:`~seat_twin.graph.guard.GuardCounters` counter).
        """
        c = self.counters
        return {'samples_in': c.samples_in, 'samples_integrated': len(self),
                'samples_lost': c.lost, 'fs_hz': self.fs_hz, 'fs_source': self.fs_source,
                'fs_updates': len(self.rate_schedule) - 1,
                'duration_s': len(self) / self.fs_hz, 'input': c.as_dict()}

    def seat_summary(self) -> dict[str, Any]:
        """SEAT values with the keys of ``seat-twin seat --json``.

        Returns
        -------
        dict
            ``SEAT1``, ``SEAT2``, ``SEAT_vdv`` [1], ``base: {aw_wd, aw_wc}``,
            ``seat: {aw_wd}``, ``back: {aw_wc}`` [m/s²].

        Raises
        ------
        ValueError
            If the run was made with ``evaluate=False``.
        """
        if self.evaluator is None:
            raise ValueError('this twin run was made without evaluation (evaluate=False)')
        s = self.evaluator.summary()
        return {'SEAT1': s['SEAT1'], 'SEAT2': s['SEAT2'], 'SEAT_vdv': s['SEAT_vdv'],
                'base': {'aw_wd': s['base']['aw_wd'], 'aw_wc': s['base']['aw_wc']},
                'seat': {'aw_wd': s['seat']['aw_wd']}, 'back': {'aw_wc': s['back']['aw_wc']}}

    def write_bag(self, path: str | Path, metadata: dict[str, Any] | None = None) -> None:
        """Write the run as a bag (rosbag2, MCAP) with the graph's topic names.

        Topics: ``/excitation`` (AccelStamped, the samples integrated), ``/twin/seat_frame_accel``,
        ``/twin/lower_body_accel``, ``/twin/upper_body_accel`` (AccelStamped, x in m/s²),
        ``/twin/suspension_travel`` (Vector3Stamped, x = travel [m], y = its velocity [m/s]),
        ``/twin/seat_pan_force``, ``/twin/backrest_force`` (WrenchStamped, force.x [N], force
        of the seat on the body, + forward).

        Parameters
        ----------
        path : str or Path
            Bag directory to create (must not exist).
        metadata : dict, optional
            Extra entries for the bag's metadata (``producer`` and ``params`` are always set).
        """
        from seat_twin.bags.io import ACCEL_STAMPED, VECTOR3_STAMPED, WRENCH_STAMPED, write_bag

        t, o = self.t_ns, self.output
        zeros = np.zeros_like(o.travel)
        meta = {'producer': 'seat_twin.graph.chain', 'params': self.params.to_flat(),
                'fs_hz': self.fs_hz, **(metadata or {})}
        write_bag(path, {
            '/excitation': (ACCEL_STAMPED, t, self.floor_accel),
            '/twin/seat_frame_accel': (ACCEL_STAMPED, t, o.seat_frame_accel),
            '/twin/lower_body_accel': (ACCEL_STAMPED, t, o.lower_body_accel),
            '/twin/upper_body_accel': (ACCEL_STAMPED, t, o.upper_body_accel),
            '/twin/suspension_travel': (VECTOR3_STAMPED, t,
                                        np.column_stack([o.travel, o.travel_velocity, zeros])),
            '/twin/seat_pan_force': (WRENCH_STAMPED, t, o.seat_pan_force),
            '/twin/backrest_force': (WRENCH_STAMPED, t, o.backrest_force),
        }, metadata=meta, frame_id='seat')


#: a twin output beyond this magnitude (SI units: m, m/s, m/s^2, N) means the integration
#: diverged: nine orders of magnitude above anything a seat produces, and small enough that the
#: ISO 2631 evaluation (squares, fourth powers) stays finite
DIVERGENCE_LIMIT = 1e9

#: weightings of the SEAT evaluation (ISO 2631-1 Wd seat surface and floor, Wc backrest)
SEAT_WEIGHTINGS = ('Wd', 'Wc')


def min_record_s() -> float:
    """Shortest record the SEAT evaluation accepts [s].

    Returns
    -------
    float
        One period of the lowest band frequency of the SEAT weightings (ISO 2631-1 Wd and Wc,
        band 0.5-80 Hz): 2 s. A shorter record's weighted rms is dominated by the filters'
        start-up and says nothing about the band.
    """
    from seat_twin.iso2631.weighting import weighting_parameters

    return max(1.0 / weighting_parameters(w).band_lo_hz for w in SEAT_WEIGHTINGS)


def check_record_length(n_samples: int, fs_hz: float, what: str = 'floor acceleration') -> None:
    """Raise :class:`SignalError` when a record is too short for the SEAT evaluation.

    Parameters
    ----------
    n_samples : int
        Samples integrated.
    fs_hz : float
        Sample rate [Hz].
    what : str
        What the record is (file and topic), for the message.

    Raises
    ------
    SignalError
        Fewer samples than :func:`min_record_s` at ``fs_hz``; the message names the minimum.
    """
    need_s = min_record_s()
    need = int(math.ceil(need_s * fs_hz - 1e-9))
    if n_samples < need:
        raise SignalError(
            f'{what}: the record is too short for the SEAT evaluation: {n_samples} samples '
            f'({n_samples / fs_hz:.3g} s at {fs_hz:.6g} Hz); it needs at least {need_s:g} s '
            f'({need} samples), one period of the lowest frequency of the ISO 2631-1 Wd/Wc '
            'band (0.5 Hz)', quantity='record')


def first_diverged(out: StepOutput) -> int:
    """Index of the first output sample whose state diverged, or -1.

    Parameters
    ----------
    out : StepOutput
        Outputs of one stepper call.

    Returns
    -------
    int
        First index where an output is not finite or beyond :data:`DIVERGENCE_LIMIT`
        (-1 if none).
    """
    bad = None
    for name, arr in out.as_dict().items():
        if name in ('stuck', 'end_stop_contact'):
            continue
        b = ~(np.abs(arr) <= DIVERGENCE_LIMIT)        # NaN compares False: bad too
        bad = b if bad is None else (bad | b)
    if bad is None or not bad.any():
        return -1
    return int(np.argmax(bad))


def simulate_series(params: TwinParams, t_ns, values, *, nan_policy: str = 'hold',
                    fs_hz: float | None = None, evaluate: bool = True,
                    progress: Callable[[int], None] | None = None, gap_factor: float = 1.5,
                    restart_s: float = 1.0, reset_on_restart: bool = True,
                    loss_from_stamps: bool = False,
                    what: str = 'floor acceleration') -> TwinRun:
    """Run stamped floor-acceleration samples through the twin, as the live graph does.

    Parameters
    ----------
    params : TwinParams
        Twin parameters.
    t_ns : array_like of int, shape (N,)
        Header stamps [ns], as recorded (the input guard decides what is integrated).
    values : array_like of float, shape (N,)
        Floor acceleration, fore-and-aft [m/s²], + forward, as recorded (NaN allowed).
    nan_policy : {'hold', 'skip'}
        What the input guard does with non-finite samples (see :mod:`seat_twin.graph.guard`).
    fs_hz : float, optional
        Declared sample rate [Hz]; else estimated from the stamps (:mod:`seat_twin.bags.rate`,
        the same schedule as the live twin).
    evaluate : bool
        Run the ISO 2631 evaluation (SEAT) on the outputs; the record must then be at least
        :func:`min_record_s` long.
    progress : callable, optional
        Called with the number of samples just integrated, after every chunk.
    gap_factor, restart_s, reset_on_restart, loss_from_stamps
        Input guard and restart settings (the twin node's parameters of the same names).
    what : str
        What the record is (file and topic), for error messages.

    Returns
    -------
    TwinRun

    Raises
    ------
    SignalError
        No sample the rate of which can be told, or (``evaluate``) a record too short for
        the SEAT evaluation.
    ParameterError
        Parameters the stepper cannot integrate at the sample rate, or a state that
        diverged although they passed the stability check (the message names the parameters
        and the sample).
    """
    guard = InputGuard(fs_hz=fs_hz, nan_policy=nan_policy, gap_factor=gap_factor,
                       restart_s=restart_s, loss_from_stamps=loss_from_stamps)
    segments = guard.push(t_ns, values) + guard.flush()
    c = guard.counters
    if not segments:
        raise SignalError(
            f'{what}: no sample to integrate: {c.samples_in} received, {c.nonfinite} not '
            f'finite, {c.backwards} with stamps going backwards, {c.no_rate} whose sample rate '
            'cannot be told (at least 2 samples with increasing stamps are needed)',
            quantity='record')
    n_total = sum(len(s) for s in segments)
    if evaluate:
        check_record_length(n_total, segments[-1].fs_hz, what)
    stepper = TwinStepper(params, segments[0].fs_hz)
    outs, stamps, floor, restarts_at, schedule = [], [], [], [], []
    n_done = 0
    for seg in segments:
        if seg.restart:
            if reset_on_restart:
                stepper.reset()
            restarts_at.append(n_done)
        if seg.fs_hz != stepper.fs_hz or not schedule:
            stepper.set_rate(seg.fs_hz)
            schedule.append((n_done, seg.fs_hz))
        chunk = PROGRESS_CHUNK if progress is not None else max(len(seg), 1)
        for i in range(0, len(seg), chunk):
            out = stepper.step(seg.values[i:i + chunk])
            bad = first_diverged(out)
            if bad >= 0:
                k = n_done + i + bad
                raise ParameterError(
                    f'the twin diverged at sample {k} (stamp {int(seg.stamp_ns[i + bad])} ns, '
                    f'{k / seg.fs_hz:.6g} s into the run): an output is not finite or beyond '
                    f'{DIVERGENCE_LIMIT:g} (SI units). The parameter set passed the RK4 '
                    f'stability check at {seg.fs_hz:.6g} Hz, so the model itself runs away '
                    'with these parameters (suspension.stiffness '
                    f'{params.suspension_stiffness:g} N/m, seat.mass {params.seat_mass:g} kg, '
                    f'...); the input there is {seg.values[i + bad]:.6g} m/s^2 (peak '
                    f'{float(np.max(np.abs(seg.values))):.6g} m/s^2 in this segment)',
                    quantity='params')
            outs.append(out)
            if progress is not None:
                progress(min(chunk, len(seg) - i))
        stamps.append(seg.stamp_ns)
        floor.append(seg.values)
        n_done += len(seg)
    out = outs[0] if len(outs) == 1 else StepOutput.concatenate(outs)
    floor_accel = _join(floor, np.float64)
    evaluator = None
    fs_final = float(stepper.fs_hz)
    if evaluate:
        evaluator = SourceEvaluator(fs_final, with_back=True)
        evaluator.update(floor_accel, out.lower_body_accel, out.upper_body_accel)
    return TwinRun(t_ns=_join(stamps, np.int64),
                   floor_accel=floor_accel, output=out, fs_hz=fs_final,
                   counters=c, evaluator=evaluator, params=params,
                   restarts_at=restarts_at, fs_source=guard.fs_source,
                   rate_schedule=schedule)


def _join(parts: list[np.ndarray], dtype) -> np.ndarray:
    if len(parts) == 1:
        return parts[0]
    return np.concatenate(parts) if parts else np.empty(0, dtype)


def uniform_stamps(n: int, fs_hz: float, start_ns: int = 0) -> np.ndarray:
    """Stamps [ns] of ``n`` samples taken every ``1/fs_hz`` s from ``start_ns`` (rounded)."""
    return start_ns + np.rint(np.arange(n) * (1e9 / float(fs_hz))).astype(np.int64)


def simulate_record(params: TwinParams, floor_accel, fs_hz: float, *, evaluate: bool = True,
                    nan_policy: str = 'hold',
                    progress: Callable[[int], None] | None = None) -> TwinRun:
    """Run a uniformly sampled floor acceleration (no stamps) through :func:`simulate_series`.

    Parameters
    ----------
    params : TwinParams
        Twin parameters.
    floor_accel : array_like of float, shape (N,)
        Floor acceleration, fore-and-aft [m/s²], + forward, sampled every ``1/fs_hz`` s.
    fs_hz : float
        Sample rate [Hz].
    evaluate, nan_policy, progress
        As :func:`simulate_series`.

    Returns
    -------
    TwinRun
    """
    a = np.asarray(floor_accel, dtype=np.float64).reshape(-1)
    return simulate_series(params, uniform_stamps(a.size, fs_hz), a, nan_policy=nan_policy,
                           fs_hz=fs_hz, evaluate=evaluate, progress=progress)


__all__ = ['TwinRun', 'simulate_series', 'simulate_record', 'uniform_stamps', 'PROGRESS_CHUNK',
           'DIVERGENCE_LIMIT', 'min_record_s', 'check_record_length', 'first_diverged']
