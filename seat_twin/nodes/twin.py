"""``twin`` node: the nonlinear man/seat model integrated sample by sample in real time.

A thin shell: the physics is :class:`seat_twin.model.stepper.TwinStepper`, the input policy
(NaN samples, gaps, stamps going backwards, restarts) is :class:`seat_twin.graph.guard.InputGuard`
(the same two objects ``seat-twin simulate`` uses offline).

Subscribes
    ``excitation`` (geometry_msgs/AccelStamped): floor acceleration, ``accel.linear.x`` m/s^2.
    ``excitation/block`` (std_msgs/Float64MultiArray, :mod:`seat_twin.graph.blocks` format):
    the same samples N at a time; channel ``input_channel``; a ``seq`` channel (the replay's
    sample numbers) makes every lost sample counted exactly.
    ``excitation/done`` (std_msgs/Bool, latched): the end of a replay (``ended`` state).
    Parameter ``input`` chooses: ``sample``, ``block`` or ``auto`` (both subscribed, the first
    transport to deliver data is used and the other ignored and counted).

Publishes (every output sample carries the stamp of its excitation sample)
    ``twin/seat_frame_accel``, ``twin/lower_body_accel``, ``twin/upper_body_accel``
    (geometry_msgs/AccelStamped, ``accel.linear.x`` absolute acceleration, m/s^2);
    ``twin/suspension_travel`` (geometry_msgs/Vector3Stamped, ``vector.x`` = z0 in m, ``vector.y``
    = travel velocity in m/s); ``twin/seat_pan_force``, ``twin/backrest_force``
    (geometry_msgs/WrenchStamped, ``force.x`` N of the seat pan / backrest on the body).
    Per-sample topics exist for outside consumers and are switched off with
    ``publish_samples: false`` (6 messages per sample).
    ``twin/block`` (Float64MultiArray, block format, reliable + transient_local depth 250 so
    a subscriber matched late at start-up still gets the first blocks) with channels
    :data:`BLOCK_CHANNELS`
    for the graph's own nodes (``seat``, ``constraints``, recorder): one message per input block,
    or per ``block_size`` samples (flushed after ``block_timeout_s``) with per-sample input.
    ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), every ``diagnostics_period_s``:
    status ``twin: input`` (the input interface of the graph, :data:`INPUT_KEYS` and the
    counters of :class:`~seat_twin.graph.guard.GuardCounters`, see ``docs/GRAPH.md``) and
    ``twin: model`` (parameter version, the suspension parameters, model resets).

Input states (``input_state``)
    ``waiting`` (no message yet), ``ok``, ``stale`` (no message for ``stale_after_s``:
    level STALE with ``data_age_s``), ``dead`` (no message within ``input_timeout_s`` of the
    start: level ERROR naming the topic), ``ended`` (the replay said ``excitation/done`` and
    its last samples were integrated, the samples still waiting for the sample rate
    included; a record too short for the SEAT evaluation is an ERROR naming the minimum).

Numerical safety
    An output that is not finite or beyond :data:`seat_twin.graph.chain.DIVERGENCE_LIMIT`
    (a diverged state) is never published: the stepper is reset to rest at that sample, the
    sample is dropped, and ``model_resets`` / ``last_model_reset_stamp_ns`` say so (level
    WARN); integration goes on from the next sample.

ROS parameters
    Every name of :data:`seat_twin.model.params.PARAMETERS` (``suspension.stiffness``,
    ``body.k1``, ``posture.backrest`` …) with its type, unit, range and description; an
    integer given for one of them (``stiffness: 3400``) is taken as its double. A change is
    checked in the on-set callback (the whole set must build a valid
    :class:`~seat_twin.model.params.TwinParams` that the stepper integrates stably at the
    sample rate in use, :func:`~seat_twin.model.stepper.check_integrable`; a rejection names
    the parameter and the reason, the node keeps running with the old values) and applied in
    the post-set callback: it takes effect from the next sample received. Each accepted change
    increments ``param_version`` (a channel of ``twin/block``).
    Node settings (read-only): ``input`` (auto|sample|block), ``input_channel`` (block channel,
    '' = auto), ``sample_rate_hz`` (0 = estimate from the stamps, :mod:`seat_twin.bags.rate`),
    ``block_size``, ``block_timeout_s``, ``nan_policy`` (hold|skip), ``gap_factor``,
    ``restart_s``, ``reset_on_restart``, ``loss_from_stamps`` (the input comes from a rig DAQ
    with a regular sample clock: every missing stamp is a lost sample; ``seat-twin launch
    --rig`` sets it), ``input_timeout_s`` (5 s), ``stale_after_s`` (1 s), ``frame_id``,
    ``diagnostics_period_s``. Dynamic: ``publish_samples``.

Services
    ``twin/reset`` (std_srvs/Trigger): stepper back to rest, input counters kept.
"""
from __future__ import annotations

import sys
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node

from seat_twin.bags.cdr import ACCEL_STAMPED, VECTOR3_STAMPED, WRENCH_STAMPED
from seat_twin.errors import ParameterError, SignalError
from seat_twin.graph.blocks import Block, unpack
from seat_twin.graph.chain import DIVERGENCE_LIMIT, check_record_length, first_diverged
from seat_twin.graph.guard import NAN_POLICIES, InputGuard
from seat_twin.model.params import PARAMETERS, TwinParams
from seat_twin.model.stepper import TwinStepper, check_integrable
from seat_twin.nodes import _common as C

#: channels of ``twin/block`` (after the two stamp channels), SI units
BLOCK_CHANNELS = (
    'floor_accel',        # m/s^2, the excitation sample integrated (held value for NaN input)
    'seat_frame_accel',   # m/s^2, absolute, suspension mobile part (seat pan and backrest)
    'lower_body_accel',   # m/s^2, absolute
    'upper_body_accel',   # m/s^2, absolute
    'travel',             # m, z0
    'travel_velocity',    # m/s
    'seat_pan_force',     # N, seat pan on the body
    'backrest_force',     # N, backrest on the body
    'spring_force', 'damper_force', 'friction_force', 'end_stop_force',  # N, on the mobile part
    'end_stop_contact',   # -1 / 0 / +1
    'stuck',              # 1 while the slide sticks
    'held',               # 1 where a non-finite input was replaced (nan_policy hold)
    'param_version',      # 0 at start, +1 per accepted parameter change
)

#: names a block channel of the excitation may have, tried in order when input_channel = ''
INPUT_CHANNEL_GUESSES = ('floor_accel', 'accel_x', 'accel.linear.x', 'x', 'excitation')
#: block channel carrying the source's sample numbers (lost samples counted exactly)
SEQ_CHANNEL = 'seq'

INPUT_MODES = ('auto', 'sample', 'block')
#: values of ``input_state`` in the ``twin: input`` status
INPUT_STATES = ('waiting', 'ok', 'stale', 'dead', 'ended')
#: keys of the ``twin: input`` status that the launcher and the monitor read (docs/GRAPH.md)
INPUT_KEYS = ('input_topic', 'input_state', 'data_age_s', 'samples_in', 'samples_integrated',
              'samples_lost', 'fs_hz', 'fs_source')
#: diagnostic_msgs/DiagnosticStatus levels
OK, WARN, ERROR, STALE = 0, 1, 2, 3
#: the end of a replay is taken once no sample came for this long after excitation/done [s]
END_SETTLE_S = 0.3


class TwinNode(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('twin', **kwargs)
        # model parameters, from the flat table; start-up values through the one loader
        # (integers accepted for doubles), later sets too (pre-set callback)
        try:
            self.params = C.declare_model_parameters(self)
        except ParameterError as exc:
            raise ParameterError(f'twin: start-up parameters rejected: {exc}') from None
        C.accept_integers_for_doubles(self)
        # node settings
        p = lambda *a, **k: C.node_param(self, *a, **k)  # noqa: E731
        self.input_mode = p('input', 'auto', 'excitation transport: auto | sample | block',
                            choices=INPUT_MODES)
        self.input_channel = p('input_channel', '', "channel of excitation/block ('' = auto: "
                               + ', '.join(INPUT_CHANNEL_GUESSES) + ' or the only channel)')
        fs = p('sample_rate_hz', 0.0, 'sample rate [Hz] of the excitation (0 = estimated from '
               'the stamps, seat_twin.bags.rate)', low=0.0, high=1e6)
        self.block_size = p('block_size', 50, 'samples per twin/block message with per-sample '
                            'input', low=1, high=100000)
        self.block_timeout_s = p('block_timeout_s', 0.1, 'a partial twin/block is sent after '
                                 'this wall time [s] without new input', low=0.001, high=10.0)
        nan_policy = p('nan_policy', 'hold', 'non-finite input samples: hold (last finite value) '
                       '| skip (dropped)', choices=NAN_POLICIES)
        gap_factor = p('gap_factor', 1.5, 'a stamp step above gap_factor sample periods is a '
                       'time gap', low=1.0001, high=1e9)
        restart_s = p('restart_s', 1.0, 'a stamp going back by more than this [s] is a restart '
                      'of the source', low=1e-6, high=1e9)
        self.reset_on_restart = p('reset_on_restart', True, 'reset the stepper to rest when the '
                                  'source restarts')
        loss_from_stamps = p('loss_from_stamps', False, 'the input comes from a regular sample '
                             'clock (rig DAQ): every missing stamp is a lost sample')
        self.input_timeout_s = p('input_timeout_s', 5.0, 'no message on the input topic within '
                                 'this time [s] of the start: input dead (ERROR)', low=0.01,
                                 high=1e6)
        self.stale_after_s = p('stale_after_s', 1.0, 'no message for this long [s] after data '
                               'came: input stale', low=0.01, high=1e6)
        self.frame_id = p('frame_id', 'seat', 'frame_id of the per-sample outputs')
        diag_period = p('diagnostics_period_s', 0.5, 'diagnostics period [s] (wall time)',
                        low=0.01, high=3600.0)
        self.publish_samples = p('publish_samples', True, 'publish the per-sample topics '
                                 '(outside consumers); the graph itself uses twin/block',
                                 read_only=False)

        try:  # at the configured rate, or with the largest sub-step if not known yet
            check_integrable(self.params, fs or None)
        except ParameterError as exc:
            raise ParameterError(f'twin: start-up parameters rejected: {exc}') from None
        self.guard = InputGuard(fs_hz=fs or None, nan_policy=nan_policy, gap_factor=gap_factor,
                                restart_s=restart_s, loss_from_stamps=loss_from_stamps)
        self.stepper = None          # built when the sample rate is known
        self.param_version = 0
        self.param_changes: list[dict] = []
        self.count = C.MessageCounter()
        self.ignored_msgs = 0
        self.bad_blocks = 0
        self.unusable = 0            # samples that could not be integrated (see last_error)
        self.last_error = ''
        self.samples_integrated = 0  # samples stepped and published
        self.fs_updates = 0          # times the rate in use changed (refined estimate)
        self.model_resets = 0        # diverged states reset to rest
        self.last_model_reset_stamp_ns = -1
        self._active: str | None = None if self.input_mode == 'auto' else self.input_mode
        self._pending: list[tuple] = []   # (segment, StepOutput, param_version)
        self._pending_n = 0
        self._t_start = time.monotonic()
        self._last_input_wall: float | None = None
        self._last_flush_wall = 0.0
        self._done_wall: float | None = None    # excitation/done = true received at
        self._ended = False

        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)

        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import AccelStamped, Vector3Stamped, WrenchStamped
        from std_msgs.msg import Bool, Float64MultiArray
        from std_srvs.srv import Trigger

        # per-sample outputs are serialised here (little-endian CDR, Header + doubles) and
        # published as bytes: no per-message Python -> C conversion (message budget)

        types = {'seat_frame_accel': AccelStamped, 'lower_body_accel': AccelStamped,
                 'upper_body_accel': AccelStamped, 'suspension_travel': Vector3Stamped,
                 'seat_pan_force': WrenchStamped, 'backrest_force': WrenchStamped}
        self._pubs = {k: self.create_publisher(t, f'twin/{k}', C.DATA_QOS)
                      for k, t in types.items()}
        self.block_pub = self.create_publisher(Float64MultiArray, 'twin/block',
                                                C.TWIN_BLOCK_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, 'diagnostics', C.RESULT_QOS)
        self._topics: dict[str, str] = {}
        self._decoder = C.SampleDecoder(ACCEL_STAMPED, 0)
        if self.input_mode in ('auto', 'sample'):
            self._sample_sub = self.create_subscription(
                AccelStamped, 'excitation', self._on_sample_raw, C.DATA_QOS, raw=True)
            self._topics['sample'] = self._sample_sub.topic_name
        if self.input_mode in ('auto', 'block'):
            self._block_sub = self.create_subscription(Float64MultiArray, 'excitation/block',
                                                       self._on_block, C.BLOCK_QOS)
            self._topics['block'] = self._block_sub.topic_name
        self._done_sub = self.create_subscription(Bool, 'excitation/done', self._on_done,
                                                  C.LATCHED_QOS)
        self.create_service(Trigger, 'twin/reset', self._on_reset)
        steady = C.steady_clock()
        self.create_timer(diag_period, self._publish_diagnostics, clock=steady)
        self.create_timer(min(self.block_timeout_s, 0.05), self._flush_timer, clock=steady)
        from seat_twin.model.stepper import warm_up
        warm_up()   # compile / load the numba kernel now, not on the first sample
        self.get_logger().info(
            f'twin ready: input={self.input_mode} ({self.input_topic}), fs={fs or "estimated"} '
            f'Hz, suspension.stiffness={self.params.suspension_stiffness} N/m, '
            f'publish_samples={self.publish_samples}')

    # ------------------------------------------------------------------ parameters
    def _on_set(self, parameters):
        """Validate a change (the whole set, with the parameters not changed).

        It must build a valid TwinParams that the stepper integrates stably at the sample
        rate in use (with the largest sub-step while no stepper exists yet).
        """
        model = {p.name: p.value for p in parameters if p.name in PARAMETERS}
        if not model:
            return SetParametersResult(successful=True)
        merged = self.params.to_flat()
        merged.update(model)
        fs = self.stepper.fs_hz if self.stepper is not None else None
        try:
            check_integrable(TwinParams.from_flat(merged, source='twin'), fs)
        except ParameterError as exc:
            self.get_logger().warning(f'parameter change {model} rejected: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _post_set(self, parameters):
        """Apply an accepted change from the next sample on (state kept)."""
        for prm in parameters:
            if prm.name == 'publish_samples':
                self.publish_samples = bool(prm.value)
        model = {p.name: p.value for p in parameters if p.name in PARAMETERS}
        if not model:
            return
        self._flush_block()  # samples integrated with the old parameters go out first
        self.params = self.params.replace(**model)
        if self.stepper is not None:
            self.stepper.set_params(self.params)
        self.param_version += 1
        n = self.stepper.n_samples if self.stepper is not None else 0
        change = {'version': self.param_version, 'from_sample': n, 'values': model}
        self.param_changes.append(change)
        self.get_logger().info(f'parameters {model} applied from sample {n} '
                               f'(param_version {self.param_version})')

    # ------------------------------------------------------------------ input
    @property
    def input_topic(self) -> str:
        """Resolved name of the input topic (both, comma-separated, until auto chooses)."""
        if self._active in self._topics:
            return self._topics[self._active]
        return ', '.join(self._topics.values())

    def input_publishers(self) -> int:
        """Return the publishers matched on the input topic(s) (a replay may start at >= 1)."""
        subs = [getattr(self, '_sample_sub', None), getattr(self, '_block_sub', None)]
        return sum(sub.get_publisher_count() for sub in subs if sub is not None)

    def _choose(self, transport: str) -> bool:
        if self._active is None:
            self._active = transport
            self.get_logger().info(f'input: using the {transport} transport '
                                   f'({self._topics[transport]})')
        if self._active != transport:
            self.ignored_msgs += 1
            return False
        return True

    def _on_sample_raw(self, raw: bytes) -> None:
        """Take AccelStamped samples, decoded from their CDR bytes (stamp, accel.linear.x).

        The samples already queued behind this one are taken in the same callback (one
        stepper call, one twin/block check for the burst).
        """
        raws = [raw] + C.take_queued(self._sample_sub, self.block_size * 4)
        self.count.msgs_in += len(raws)
        if not self._choose('sample'):
            self.ignored_msgs += len(raws) - 1
            return
        t, x, n_bad = self._decoder.decode(raws)    # stamp, accel.linear.x
        if n_bad:
            self.bad_blocks += n_bad
            self.get_logger().error(f'excitation: {n_bad} message(s) not decodable as '
                                    'AccelStamped CDR', throttle_duration_sec=5.0)
        if t.size:
            self._integrate(t, x, per_block=False)

    def _on_block(self, msg) -> None:
        self.count.msgs_in += 1
        if not self._choose('block'):
            return
        try:
            blk = unpack(msg)
            x = self._input_values(blk)
        except ValueError as exc:
            self.bad_blocks += 1
            self.get_logger().error(f'excitation/block: {exc}', throttle_duration_sec=5.0)
            return
        self._integrate(blk.stamp_ns, x, per_block=True, seq=blk.channels.get(SEQ_CHANNEL))

    def _on_done(self, msg) -> None:
        """``excitation/done``: true at the end of a replay, false when one starts."""
        if msg.data:
            self._done_wall = time.monotonic()
        else:
            self._done_wall = None
            self._ended = False

    def _input_values(self, blk: Block) -> np.ndarray:
        if self.input_channel:
            if self.input_channel not in blk.channels:
                raise ValueError(f'no channel {self.input_channel!r} (parameter input_channel); '
                                 f'channels: {list(blk.channels)}')
            return blk.channels[self.input_channel]
        for name in INPUT_CHANNEL_GUESSES:
            if name in blk.channels:
                return blk.channels[name]
        data = [k for k in blk.channels if k != SEQ_CHANNEL]
        if len(data) == 1:
            return blk.channels[data[0]]
        raise ValueError(f'cannot tell the floor acceleration among channels '
                         f'{list(blk.channels)}; set parameter input_channel')

    def _integrate(self, t_ns: np.ndarray, x: np.ndarray, per_block: bool, seq=None) -> None:
        self.count.samples_in += t_ns.size
        self._last_input_wall = time.monotonic()
        if self._ended:              # data after the end: a new stream (e.g. a rig goes on)
            self._ended = False
            self._done_wall = None
        self._step(self.guard.push(t_ns, x, seq=seq))
        if per_block or self._pending_n >= self.block_size:
            self._flush_block()

    def _step(self, segments) -> None:
        """Integrate clean segments (restart, rate changes, diverged states)."""
        for seg in segments:
            try:
                if self.stepper is None:
                    self.stepper = TwinStepper(self.params, seg.fs_hz)
                    self.get_logger().info(f'stepper at {seg.fs_hz:.9g} Hz '
                                           f'({self.guard.fs_source})')
                elif seg.fs_hz != self.stepper.fs_hz:
                    self.stepper.set_rate(seg.fs_hz)
                    self.fs_updates += 1
                    self.get_logger().info(f'sample rate refined: {seg.fs_hz:.9g} Hz from '
                                           f'sample {self.stepper.n_samples}')
            except ParameterError as exc:   # e.g. a sample rate the stepper cannot take
                self.unusable += len(seg)
                self.last_error = (f'excitation at {seg.fs_hz:.6g} Hz cannot be integrated: '
                                   f'{exc}')
                self.get_logger().error(self.last_error, throttle_duration_sec=5.0)
                continue
            if seg.restart:
                self._flush_block()
                self.get_logger().warning(
                    f'excitation restarted (stamp went back by more than {self.guard.restart_s}'
                    f' s); {"stepper reset to rest" if self.reset_on_restart else "state kept"}')
                if self.reset_on_restart:
                    self.stepper.reset()
            if len(seg):
                self._step_segment(seg)

    def _step_segment(self, seg) -> None:
        """Step one segment; a diverged state is reset to rest and its sample dropped."""
        start = 0
        while start < len(seg):
            out = self.stepper.step(seg.values[start:])
            bad = _first_diverged(out)
            n_ok = len(out) if bad < 0 else bad
            if n_ok:
                part = seg if (start == 0 and bad < 0) else _slice(seg, start, start + n_ok)
                keep = _head(out, n_ok) if bad >= 0 else out
                if self.publish_samples:
                    self._publish_samples(part.stamp_ns, keep)
                self._queue(part, keep)
                self.samples_integrated += n_ok
            if bad < 0:
                return
            k = start + bad
            self.model_resets += 1
            self.last_model_reset_stamp_ns = int(seg.stamp_ns[k])
            self.get_logger().error(
                f'the twin state diverged at stamp {int(seg.stamp_ns[k])} ns (input '
                f'{seg.values[k]:.6g} m/s^2): stepper reset to rest, that sample dropped '
                f'(model resets: {self.model_resets})', throttle_duration_sec=5.0)
            self.stepper.reset()
            start = k + 1

    def _finish_input(self) -> None:
        """End of a replay: integrate what waited for the sample rate, send every block."""
        self._step(self.guard.flush())
        self._flush_block()
        self._ended = True
        self.get_logger().info(f'end of the replay: {self.samples_integrated} samples '
                               f'integrated of {self.guard.counters.samples_in} received')

    # ------------------------------------------------------------------ output
    def _publish_samples(self, t_ns: np.ndarray, out) -> None:
        if getattr(self, '_encoders', None) is None:   # one per topic (seat_twin.nodes._common)
            fid = self.frame_id
            self._encoders = {
                'seat_frame_accel': C.SampleEncoder(ACCEL_STAMPED, fid),
                'lower_body_accel': C.SampleEncoder(ACCEL_STAMPED, fid),
                'upper_body_accel': C.SampleEncoder(ACCEL_STAMPED, fid),
                'suspension_travel': C.SampleEncoder(VECTOR3_STAMPED, fid, width=2),
                'seat_pan_force': C.SampleEncoder(WRENCH_STAMPED, fid),
                'backrest_force': C.SampleEncoder(WRENCH_STAMPED, fid)}
            # the small-burst path: each topic's raw publish (the handle's publish_raw is what
            # Publisher.publish(bytes) calls) and its one-message encoder, in topic order
            self._fast_rows = [(self._pubs[k].handle.publish_raw, self._encoders[k].one)
                               for k in self._encoders]
        e = self._encoders
        if t_ns.size < C.SampleEncoder.numpy_from:   # the usual one or two samples
            (p_sf, e_sf), (p_lb, e_lb), (p_ub, e_ub), (p_tr, e_tr), (p_pf, e_pf), \
                (p_bf, e_bf) = self._fast_rows
            sf, lb, ub = (out.seat_frame_accel.tolist(), out.lower_body_accel.tolist(),
                          out.upper_body_accel.tolist())
            tr, tv = out.travel.tolist(), out.travel_velocity.tolist()
            pf, bf = out.seat_pan_force.tolist(), out.backrest_force.tolist()
            for k, tk in enumerate(t_ns.tolist()):  # all six topics of a sample together
                sec, nsec = divmod(tk, 1_000_000_000)
                p_sf(e_sf(sec, nsec, sf[k]))
                p_lb(e_lb(sec, nsec, lb[k]))
                p_ub(e_ub(sec, nsec, ub[k]))
                p_tr(e_tr(sec, nsec, tr[k], tv[k]))
                p_pf(e_pf(sec, nsec, pf[k]))
                p_bf(e_bf(sec, nsec, bf[k]))
            self.count.msgs_out += 6 * t_ns.size
            return
        rows = [  # the messages of each topic, then published sample by sample
            (self._pubs['seat_frame_accel'],
             e['seat_frame_accel'].encode(t_ns, out.seat_frame_accel)),
            (self._pubs['lower_body_accel'],
             e['lower_body_accel'].encode(t_ns, out.lower_body_accel)),
            (self._pubs['upper_body_accel'],
             e['upper_body_accel'].encode(t_ns, out.upper_body_accel)),
            (self._pubs['suspension_travel'],
             e['suspension_travel'].encode(t_ns, out.travel, out.travel_velocity)),
            (self._pubs['seat_pan_force'], e['seat_pan_force'].encode(t_ns, out.seat_pan_force)),
            (self._pubs['backrest_force'], e['backrest_force'].encode(t_ns, out.backrest_force)),
        ]
        for k in range(t_ns.size):      # sample by sample, all six topics of a sample together
            for pub, msgs in rows:
                pub.publish(msgs[k])
        self.count.msgs_out += 6 * t_ns.size

    def _queue(self, seg, out) -> None:
        self._pending.append((seg, out, self.param_version))
        self._pending_n += len(seg)

    def _flush_block(self) -> None:
        if not self._pending_n:
            return
        parts, self._pending, self._pending_n = self._pending, [], 0
        segs = [p[0] for p in parts]
        outs = [p[1] for p in parts]
        cat = lambda f: np.concatenate([np.asarray(getattr(o, f), dtype=np.float64)  # noqa: E731
                                        for o in outs])
        chans = {
            'floor_accel': np.concatenate([sg.values for sg in segs]),
            'seat_frame_accel': cat('seat_frame_accel'),
            'lower_body_accel': cat('lower_body_accel'),
            'upper_body_accel': cat('upper_body_accel'), 'travel': cat('travel'),
            'travel_velocity': cat('travel_velocity'), 'seat_pan_force': cat('seat_pan_force'),
            'backrest_force': cat('backrest_force'), 'spring_force': cat('spring_force'),
            'damper_force': cat('damper_force'), 'friction_force': cat('friction_force'),
            'end_stop_force': cat('end_stop_force'), 'end_stop_contact': cat('end_stop_contact'),
            'stuck': cat('stuck'),
            'held': np.concatenate([sg.held for sg in segs]).astype(np.float64),
            'param_version': np.concatenate([np.full(len(sg), float(v))
                                             for sg, (_s, _o, v) in zip(segs, parts,
                                                                        strict=True)]),
        }
        stamps = np.concatenate([sg.stamp_ns for sg in segs])
        self.block_pub.publish(C.block_message(Block(stamp_ns=stamps, channels=chans)))
        self.count.msgs_out += 1
        self._last_flush_wall = time.monotonic()

    def _flush_timer(self) -> None:
        now = time.monotonic()
        last = self._last_input_wall
        if self._pending_n and last is not None and now - last >= self.block_timeout_s:
            self._flush_block()
        if (self._done_wall is not None and not self._ended
                and now - self._done_wall >= END_SETTLE_S
                and (last is None or now - last >= END_SETTLE_S)):
            self._finish_input()

    # ------------------------------------------------------------------ services, diagnostics
    def _on_reset(self, request, response):
        self._flush_block()
        if self.stepper is not None:
            self.stepper.reset()
        response.success = True
        response.message = 'twin stepper reset to rest'
        return response

    def input_state(self, now: float | None = None) -> tuple[str, float]:
        """Return the state of the input (one of :data:`INPUT_STATES`) and the data age [s].

        The data age is the wall time since the last input message, or since the node
        started while none came.
        """
        now = time.monotonic() if now is None else now
        last = self._last_input_wall
        age = now - (self._t_start if last is None else last)
        if self._ended:
            return 'ended', age
        if last is None:
            return ('dead' if age > self.input_timeout_s else 'waiting'), age
        return ('stale' if age > self.stale_after_s else 'ok'), age

    def diagnostics_statuses(self) -> list:
        """Return the ``twin: input`` and ``twin: model`` statuses (see the module docstring)."""
        self.count.update_rates()
        g = self.guard.counters
        state, age = self.input_state()
        fs = self.guard.fs_hz
        vals = {
            'input_topic': self.input_topic, 'input_state': state, 'data_age_s': round(age, 3),
            'samples_in': g.samples_in, 'samples_integrated': self.samples_integrated,
            'samples_lost': g.lost, 'fs_hz': float(fs) if fs else 'unknown',
            'fs_source': self.guard.fs_source, 'fs_updates': self.fs_updates,
            'samples_waiting': self.guard.pending,
            **{k: v for k, v in g.as_dict().items() if k not in ('samples_in',)},
            'model_resets': self.model_resets,
            'last_model_reset_stamp_ns': self.last_model_reset_stamp_ns,
            'samples_since_reset': self.stepper.n_samples if self.stepper is not None else 0,
            **self.count.as_dict(), 'ignored_msgs': self.ignored_msgs,
            'bad_blocks': self.bad_blocks, 'unusable': self.unusable,
            'transport': self._active or 'none',
            'input_publishers': self.input_publishers(),
            'block_subscribers': self.block_pub.get_subscription_count(),
            'last_stamp_ns': self.guard.last_stamp_ns if self.guard.last_stamp_ns is not None
            else -1, 'publish_samples': self.publish_samples}
        level, msg = self._input_verdict(state, age)
        name = self.get_fully_qualified_name()
        st_in = C.status('twin: input', name, vals, level, msg)
        p = self.params
        model = {'param_version': self.param_version,
                 'suspension.stiffness': p.suspension_stiffness,
                 'suspension.damping': p.suspension_damping,
                 'suspension.friction_coefficient': p.suspension_friction_coefficient,
                 'suspension.stroke': p.suspension_stroke,
                 'suspension.locked': p.suspension_locked,
                 'posture.backrest': p.posture_backrest,
                 'model_resets': self.model_resets,
                 'last_model_reset_stamp_ns': self.last_model_reset_stamp_ns}
        if self.param_changes:
            last = self.param_changes[-1]
            model['last_change_from_sample'] = last['from_sample']
        m_level, m_msg = OK, f'param_version {self.param_version}'
        if self.model_resets:
            m_level = WARN
            m_msg += (f'; state diverged and reset to rest {self.model_resets} time(s), last at '
                      f'stamp {self.last_model_reset_stamp_ns} ns')
        st_model = C.status('twin: model', name, model, m_level, m_msg)
        return [st_in, st_model]

    def _input_verdict(self, state: str, age: float) -> tuple[int, str]:
        """Level and message of the ``twin: input`` status."""
        g = self.guard.counters
        topic = self.input_topic
        if self.unusable:
            return ERROR, self.last_error
        if state == 'dead':
            return ERROR, (f'no message on {topic} within input_timeout_s = '
                           f'{self.input_timeout_s:g} s: is anything publishing (remapped to '
                           'the right topic)?')
        if state == 'waiting':
            return OK, f'waiting for data on {topic} ({age:.1f} s)'
        if state == 'ended' and self.guard.fs_hz:
            try:
                check_record_length(self.samples_integrated, self.guard.fs_hz, topic)
            except SignalError as exc:
                return ERROR, f'ended: {exc}'
        if state == 'ended' and not self.samples_integrated:
            return ERROR, (f'ended: no sample of {topic} could be integrated '
                           f'({g.samples_in} received)')
        if state == 'stale':
            return STALE, (f'no data on {topic} for {age:.1f} s (stale_after_s '
                           f'{self.stale_after_s:g})')
        anomalies = [f'{n} {what}' for n, what in (
            (g.lost, 'lost'), (g.nonfinite, 'non-finite'), (g.gaps, 'gaps'),
            (g.backwards, 'backwards'), (g.restarts, 'restarts'),
            (self.model_resets, 'model resets'), (self.bad_blocks, 'bad messages')) if n]
        head = 'ended' if state == 'ended' else 'OK'
        if anomalies:
            return WARN, f'{head}: ' + ', '.join(anomalies)
        return OK, head

    def _publish_diagnostics(self) -> None:
        self.diag_pub.publish(C.diagnostic_array(self, self.diagnostics_statuses()))

    def close(self) -> None:
        """Send what is pending and a last diagnostics message (on shutdown)."""
        self._flush_block()
        self._publish_diagnostics()


def _first_diverged(out) -> int:
    """:func:`seat_twin.graph.chain.first_diverged` in one numpy pass.

    The stepper's outputs are rows of one (11, N) block (``StepOutput``: views into one
    block); when they are, the block is checked at once (the per-sample path calls this 1000
    times a second), else the function of the chain does it field by field.
    """
    base = out.seat_frame_accel.base
    if (base is not None and base.ndim == 2 and base.shape[0] == 11
            and out.backrest_force.base is base and base.shape[1] == len(out)):
        mag = np.abs(base)
        if mag.max() <= DIVERGENCE_LIMIT:              # a NaN makes the max NaN: not <=
            return -1
        return int(np.argmax((~(mag <= DIVERGENCE_LIMIT)).any(axis=0)))
    return first_diverged(out)


def _slice(seg, a: int, b: int):
    """Return samples ``a:b`` of a guard segment (no restart flag)."""
    from seat_twin.graph.guard import Segment

    return Segment(seg.stamp_ns[a:b], seg.values[a:b], seg.held[a:b], False, seg.fs_hz)


def _head(out, n: int):
    """Return the first ``n`` samples of a :class:`~seat_twin.model.stepper.StepOutput`."""
    from dataclasses import fields

    return type(out)(**{f.name: getattr(out, f.name)[:n] for f in fields(out)})


def main(args=None) -> int:
    """Run the node (executable ``twin``) with :func:`seat_twin.nodes._common.run_node`."""
    return C.run_node(TwinNode, args)


if __name__ == '__main__':
    sys.exit(main())
