"""Excitation node: floor acceleration into the twin graph, from a bag, a generator or a rig.

Executable ``excitation`` (also ``python -m seat_twin.nodes.excitation --ros-args ...``).
A thin shell: reading is :mod:`seat_twin.bags.io`, generators :mod:`seat_twin.bags.synth`,
scheduling :mod:`seat_twin.bags.playback`.

Topics (relative names, so ``__ns`` and remapping apply)
---------------------------------------------------------
``excitation``        geometry_msgs/AccelStamped, one message per sample; ``accel.linear.x``
                      fore-and-aft floor acceleration (m/s^2, + forward, a deceleration is
                      negative), ``accel.linear.z`` vertical if ``bag_field_z`` is set, other
                      fields 0. QoS reliable, volatile, keep-last ``qos_depth`` (10000: a
                      burst at rate 10 must survive a subscriber that lags; 0 = keep-all).
``excitation/block``  std_msgs/Float64MultiArray in the block format of
                      :mod:`seat_twin.graph.blocks`, channels ``stamp_sec, stamp_nanosec,
                      accel_x[, accel_z], seq``, ``block_size`` samples per message (only when
                      ``block_size`` > 0; the last block of a finite replay may be shorter).
                      ``seq`` is the sample's number in the replay (0, 1, ...; it keeps
                      counting over loops), so a reader counts every lost sample exactly.
                      Reliable, keep-last 100.
``excitation/done``   std_msgs/Bool, reliable + transient_local (latched), depth 1: ``False``
                      when a replay starts, ``True`` after its last sample (finite sources
                      only) so downstream nodes can finalise.
``/clock``            rosgraph_msgs/Clock (only when ``clock`` is true): playback time in the
                      stamp time base at ``clock_hz``, best effort depth 1, like
                      ``ros2 bag play --clock`` (frozen while paused).

Service: ``~/pause`` std_srvs/SetBool — ``data: true`` pauses, ``false`` resumes (same as
setting the ``paused`` parameter).

Parameters (``*`` = may change while running)
---------------------------------------------
``source``               ``bag`` | ``generator`` | ``none`` (rig mode: publish nothing; remap the
                         twin's input to the rig topic). Default ``bag``.
``bag_path``             rosbag2 dir / .mcap / ROS 1 .bag; default the bundled
                         ``bags/niae_ride_10kmh``.
``bag_topic``            default ``/floor/accel``; AccelStamped, Imu or Vector3Stamped.
``bag_field``            default ``accel.linear.x`` (alias of ``linear_acceleration.x`` on Imu).
``bag_field_z``          optional second field published as ``accel.linear.z`` ('' = none).
``bad_samples``          ``replay`` (default: the record is published as recorded, NaN/inf
                         values and stamps that go backwards included, like ``ros2 bag play``;
                         the twin's input guard, the one input policy, decides about them;
                         the problems are counted and logged here) or ``error`` (refuse the
                         bag, naming the topic and the first bad sample).
``rate`` *               playback speed factor (> 0, default 1.0).
``paused`` *             default false (true = start paused).
``loop``                 repeat the selection; stamps keep increasing by one loop period.
``start_offset_s``       skip this much bag time from the first sample (s).
``duration_s``           replay this much bag time (s); 0 = to the end.
``delay_s``              wait before the first sample (s, after ``wait_for_subscribers``).
``wait_for_subscribers`` start only when this many subscriptions match ``excitation`` (or
                         ``excitation/block``), at most ``wait_timeout_s`` (default 10 s).
``realtime``             true: paced in (scaled) real time, every tick publishes the samples
                         that are due; false: as fast as subscribers keep up: bursts of
                         ``asap_burst`` (200) samples, and after every ``asap_window`` (2000)
                         samples a ``wait_for_all_acked`` (reliable delivery to every matched
                         reader; readers need a history of at least ``asap_window``).
``stamp_mode``           ``bag`` (default: original header stamps; generator: node clock at
                         start + k/fs) or ``now`` (node clock at each sample's due time).
``publish_samples``      per-sample ``excitation`` messages (default true).
``block_size``           samples per ``excitation/block`` message, 0 = off (default 0).
``clock``, ``clock_hz``  publish /clock (default false, 100 Hz).
``qos_depth``            history depth of ``excitation`` (default 10000, 0 = keep-all). Fast
                         subscribers to the per-sample topic need a deep history too (rate 10
                         x 500 Hz = 5000 msg/s, above what one Python subscriber takes).
``frame_id``             header frame ('' = the bag's, ``floor`` for generators).
``exit_on_done``         shut the node down after the end of data (default false).
``rt_priority``          SCHED_FIFO priority (1-99) for the publishing thread, 0 = off
                         (default); the executor thread gets one less. On a loaded machine
                         this keeps the publish lateness sub-millisecond; needs CAP_SYS_NICE,
                         else a warning and normal scheduling.
Generator: ``gen_kind`` (``sine`` | ``sweep`` | ``random`` | ``shock``), ``gen_amplitude`` *
(m/s^2: peak for sine/sweep, rms for random, peak deceleration magnitude for shock, which is
published negative), ``gen_freq_hz`` * (sine), ``gen_f0_hz``, ``gen_f1_hz`` (sweep ends /
random band), ``gen_sweep_s``, ``gen_fs_hz`` (default 500), ``gen_duration_s`` (0 = endless;
shock: 4 s), ``gen_seed``, ``gen_shock_start_s``, ``gen_shock_rise_s`` (0.1),
``gen_shock_duration_s`` (0.9).

What is published: a bag replay publishes exactly the samples of
:func:`seat_twin.bags.playback.replay_plan` (the count the launcher expects), at their
recording times, with their header stamps and values as recorded.

Timing: a dedicated thread sleeps until the next sample is due (at most 20 ms at a time) and
publishes every due sample (pre-serialised CDR, ``Publisher.publish(bytes)``); lateness
statistics (of the last :data:`LATENESS_KEPT` samples) are logged at the end. Bad input
(missing bag, missing topic, unsupported type, truncated file, bad parameters) is reported
with the name of the thing and the node exits with status 2; it never waits forever.
``main()`` is :func:`seat_twin.nodes._common.run_node` (the publishing thread ends the spin
when the node is done with ``exit_on_done``, or failed).
"""
from __future__ import annotations

import math
import sys
import threading
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from seat_twin.errors import ParameterError
from seat_twin.nodes import _common as C

NODE_NAME = 'excitation'
SOURCES = ('bag', 'generator', 'none')
BAD_SAMPLES = ('replay', 'error')
STAMP_MODES = ('bag', 'now')
GENERATOR_KINDS = ('sine', 'sweep', 'random', 'shock')
#: publish-lateness samples kept for the statistics (a ring: bounded memory on long runs)
LATENESS_KEPT = 1 << 16
BAG_SOURCE_TYPES = ('geometry_msgs/msg/AccelStamped', 'sensor_msgs/msg/Imu',
                    'geometry_msgs/msg/Vector3Stamped')


def _default_bag() -> str:
    from seat_twin.bags.synth import DEFAULT_BAG
    from seat_twin.resources import bags_dir
    return str(bags_dir() / DEFAULT_BAG)


class ExcitationNode(Node):
    """See the module docstring. Call :meth:`start` after construction."""

    def __init__(self, node_name: str = NODE_NAME, **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        p = lambda *a, **k: C.node_param(self, *a, **k)  # noqa: E731
        p('source', 'bag', 'bag | generator | none (rig mode: publish nothing)',
          choices=SOURCES)
        p('bag_path', _default_bag(), 'rosbag2 directory, .mcap or ROS 1 .bag to replay')
        p('bag_topic', '/floor/accel', 'topic of the bag (AccelStamped, Imu, Vector3Stamped)')
        p('bag_field', 'accel.linear.x', 'field published as accel.linear.x')
        p('bag_field_z', '', "field published as accel.linear.z ('' = none)")
        p('bad_samples', 'replay', 'NaN values / stamps going backwards: replay (as recorded, '
          "the twin's input guard decides) | error (refuse the bag)", choices=BAD_SAMPLES)
        p('rate', 1.0, 'playback speed factor', read_only=False, low=0.001, high=1000.0)
        p('paused', False, 'paused (true) or playing', read_only=False)
        p('loop', False, 'repeat the selection (stamps keep increasing by one loop period)')
        p('start_offset_s', 0.0, 'skip this much recording time from the first sample [s]',
          low=0.0, high=1e9)
        p('duration_s', 0.0, 'replay this much recording time [s] (0 = to the end)',
          low=0.0, high=1e9)
        p('delay_s', 0.0, 'wait before the first sample [s]', low=0.0, high=3600.0)
        p('wait_for_subscribers', 0, 'start when this many subscriptions match', low=0,
          high=1000)
        p('wait_timeout_s', 10.0, 'wait at most this long for the subscribers [s]', low=0.0,
          high=3600.0)
        p('realtime', True, 'paced in (scaled) real time (false: as fast as readers keep up)')
        p('asap_burst', 200, 'samples per burst when realtime is false', low=1, high=100000)
        p('asap_window', 2000, 'samples between acknowledgement waits when realtime is false',
          low=1, high=1000000)
        p('stamp_mode', 'bag', 'bag (stamps as recorded) | now (node clock at the due time)',
          choices=STAMP_MODES)
        p('publish_samples', True, 'publish the per-sample excitation topic')
        p('block_size', 0, 'samples per excitation/block message (0 = off)', low=0,
          high=100000)
        p('clock', False, 'publish /clock (playback time)')
        p('clock_hz', 100.0, '/clock rate [Hz]', low=0.1, high=10000.0)
        p('qos_depth', 10000, 'history depth of excitation (0 = keep all)', low=0,
          high=1000000)
        p('frame_id', '', "header frame ('' = the bag's, floor for generators)")
        p('exit_on_done', False, 'shut the node down after the end of data')
        p('rt_priority', 0, 'SCHED_FIFO priority of the publishing thread, 0 = normal '
          'scheduling', low=0, high=99)
        p('gen_kind', 'sine', 'sine | sweep | random | shock', choices=GENERATOR_KINDS)
        p('gen_amplitude', 1.0, 'm/s^2: peak (sine, sweep, shock deceleration) or rms (random)',
          read_only=False, low=0.0, high=1000.0)
        p('gen_freq_hz', 1.6, 'sine frequency [Hz]', read_only=False, low=0.001, high=10000.0)
        p('gen_f0_hz', 0.5, 'sweep start / random band low edge [Hz]')
        p('gen_f1_hz', 8.0, 'sweep end / random band high edge [Hz]')
        p('gen_sweep_s', 60.0, 'sweep period [s]')
        p('gen_fs_hz', 500.0, 'generator sample rate [Hz]', low=1.0, high=100000.0)
        p('gen_duration_s', 0.0, 'generator duration [s] (0 = endless; shock: 4 s)')
        p('gen_seed', 0, 'seed of the random generator')
        p('gen_shock_start_s', 1.0, 'shock start [s]')
        p('gen_shock_rise_s', 0.1, 'shock rise time [s]')
        p('gen_shock_duration_s', 0.9, 'shock duration [s]')

        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.exit_requested = threading.Event()
        self._started = False
        self.exit_code = 0
        self.error: BaseException | None = None
        self._thread: threading.Thread | None = None
        self.playback = None
        self.source = None
        self.anomalies = {'nonfinite': 0, 'backwards': 0}   # replayed as recorded
        self.published = 0
        self.blocks_published = 0
        self._lateness = np.zeros(LATENESS_KEPT, np.int64)    # ring of the last samples
        self._lateness_n = 0
        self.done = False
        self._block_buf: list[tuple[np.ndarray, np.ndarray, np.ndarray | None]] = []
        self._encoder = None          # per-sample messages of a tick (nodes._common)
        self._last_clock_ns = 0
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)

    # ----------------------------------------------------------------------- set-up
    def _p(self, name):
        return self.get_parameter(name).value

    def setup(self) -> None:
        """Build the source and the ROS interfaces; raises SeatTwinError on bad input."""
        from seat_twin.bags import playback as pb

        src = self._p('source')
        stamp_mode = self._p('stamp_mode')
        self.mode = src
        self.stamp_mode = stamp_mode
        if src == 'none':
            self.get_logger().info('source none (rig mode): publishing nothing; remap the '
                                   "twin's input to the rig topic")
            return
        if src == 'bag':
            self.source = self._bag_source(pb)
        else:
            self.source = self._generator_source(pb)
        self.frame_id = self._p('frame_id') or self.source.frame_id or 'floor'
        depth = int(self._p('qos_depth'))
        if depth > 0:
            qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                             history=HistoryPolicy.KEEP_LAST,
                             durability=DurabilityPolicy.VOLATILE)
        else:
            qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             history=HistoryPolicy.KEEP_ALL,
                             durability=DurabilityPolicy.VOLATILE)
        from geometry_msgs.msg import AccelStamped
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Bool, Float64MultiArray
        from std_srvs.srv import SetBool

        self.pub = self.create_publisher(AccelStamped, 'excitation', qos) \
            if self._p('publish_samples') else None
        self.block_size = int(self._p('block_size'))
        self.block_pub = self.create_publisher(Float64MultiArray, 'excitation/block',
                                               QoSProfile(depth=100)) \
            if self.block_size > 0 else None
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.done_pub = self.create_publisher(Bool, 'excitation/done', latched)
        self.clock_pub = None
        if self._p('clock'):
            self.clock_pub = self.create_publisher(
                Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.create_service(SetBool, '~/pause', self._pause_srv)
        self.playback = pb.Playback(self.source, rate=float(self._p('rate')),
                                    paused=bool(self._p('paused')))
        self._Bool = Bool
        self._Clock = Clock

    def _bag_source(self, pb):
        from seat_twin.bags.io import read_many

        path = self._p('bag_path')
        topic = self._p('bag_topic')
        fields = [self._p('bag_field')]
        if self._p('bag_field_z'):
            fields.append(self._p('bag_field_z'))
        series = read_many(path, [(topic, f) for f in fields])
        s = series[0]
        if s.msgtype not in BAG_SOURCE_TYPES:
            raise ParameterError(f'{path}: topic {topic!r} is {s.msgtype}; the excitation '
                                 f'node replays {list(BAG_SOURCE_TYPES)}')
        from seat_twin.bags.rate import fit_rate
        from seat_twin.errors import SignalError

        z = series[1] if len(series) > 1 else None
        if any(not ser.ok for ser in series):
            if self._p('bad_samples') == 'error':
                for ser in series:
                    ser.validate()
            probs = [f'{ser.field}: {q}' for ser in series for q in ser.problems()]
            self.anomalies = {'nonfinite': sum(ser.n_nonfinite for ser in series),
                              'backwards': s.n_backwards + s.n_repeated}
            self.get_logger().warning(
                f'{path} {topic}: replayed as recorded, the twin\'s input guard decides about '
                f'{"; ".join(probs)}')
        try:     # the seam of a loop keeps the record's own period
            period_ns = fit_rate(s.log_ns, f'{path} {topic}').period_ns
        except SignalError:
            period_ns = None
        src = pb.BagSource(s.t_ns, s.values, None if z is None else z.values, log_ns=s.log_ns,
                           start_offset_s=float(self._p('start_offset_s')),
                           duration_s=float(self._p('duration_s')), loop=bool(self._p('loop')),
                           period_ns=period_ns, frame_id=s.frame_id, name=f'{path} {topic}')
        self.get_logger().info(
            f'bag {path} topic {topic} ({s.msgtype}) field {s.field}: {src.n} samples '
            f'(loop period {src.period_ns * 1e-9:.6f} s), rate {self._p("rate")}, '
            f'loop {src.loop}')
        return src

    def _generator_source(self, pb):
        st = pb.GeneratorSettings(
            kind=self._p('gen_kind'), amplitude=float(self._p('gen_amplitude')),
            freq_hz=float(self._p('gen_freq_hz')), f0_hz=float(self._p('gen_f0_hz')),
            f1_hz=float(self._p('gen_f1_hz')), sweep_s=float(self._p('gen_sweep_s')),
            shock_start_s=float(self._p('gen_shock_start_s')),
            shock_rise_s=float(self._p('gen_shock_rise_s')),
            shock_duration_s=float(self._p('gen_shock_duration_s')),
            fs_hz=float(self._p('gen_fs_hz')), duration_s=float(self._p('gen_duration_s')),
            seed=int(self._p('gen_seed')))
        first = self.get_clock().now().nanoseconds
        src = pb.GeneratorSource(st, loop=bool(self._p('loop')), frame_id='floor',
                                 first_stamp_ns=first)
        self.get_logger().info(f'generator {st.kind}: amplitude {st.amplitude} m/s^2 at '
                               f'{st.fs_hz} Hz, '
                               f'{"endless" if src.n is None else f"{src.n} samples"}')
        return src

    # ----------------------------------------------------------------------- parameters
    def _on_set(self, params):
        for p in params:
            if p.name == 'gen_amplitude' and not math.isfinite(float(p.value)):
                return SetParametersResult(successful=False,
                                           reason='gen_amplitude must be finite (m/s^2)')
        return SetParametersResult(successful=True)

    def _post_set(self, params):
        if self.playback is None:
            return
        now = time.monotonic_ns()
        with self._lock:
            for p in params:
                if p.name == 'rate':
                    self.playback.set_rate(float(p.value), now)
                    self.get_logger().info(f'rate -> {p.value}')
                elif p.name == 'paused':
                    (self.playback.pause if p.value else self.playback.resume)(now)
                    self.get_logger().info('paused' if p.value else 'resumed')
                elif p.name == 'gen_amplitude' and hasattr(self.source, 'settings'):
                    self.source.settings.amplitude = float(p.value)
                elif p.name == 'gen_freq_hz' and hasattr(self.source, 'settings'):
                    self.source.settings.freq_hz = float(p.value)

    def _pause_srv(self, request, response):
        res = self.set_parameters([Parameter('paused', value=bool(request.data))])[0]
        response.success = bool(res.successful)
        with self._lock:
            play_s = self.playback.play_ns(time.monotonic_ns()) * 1e-9
        response.message = (('paused' if request.data else 'playing')
                            + f' at {play_s:.3f} s of playback') if res.successful else res.reason
        return response

    # ----------------------------------------------------------------------- running
    def start(self) -> None:
        """Set up (raising on bad input) and start the publishing thread (once)."""
        if self._started:
            return
        self._started = True
        self.setup()
        if self.mode == 'none':
            return
        self._thread = threading.Thread(target=self._run_guarded, name='excitation_pub',
                                        daemon=True)
        self._thread.start()

    def stop(self, timeout_s: float = 2.0) -> None:
        """Stop the publishing thread (waits at most ``timeout_s``)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)

    def destroy_node(self):
        """Stop the publishing thread, then destroy the node."""
        self.stop()
        return super().destroy_node()

    def _set_rt_priority(self) -> None:
        prio = int(self._p('rt_priority'))
        if prio <= 0:
            return
        try:
            import os
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(prio))
            self.get_logger().info(f'publishing thread: SCHED_FIFO priority {prio}')
        except (AttributeError, OSError) as exc:
            self.get_logger().warning(f'rt_priority {prio}: cannot set SCHED_FIFO ({exc}); '
                                      'running with normal scheduling (needs CAP_SYS_NICE)')

    def _run_guarded(self) -> None:
        try:
            self._set_rt_priority()
            self._run()
        except Exception as exc:  # noqa: BLE001 - reported, node exits with status 2
            if self._stop.is_set() or not self.context.ok():
                return            # shutting down (Ctrl-C): a publish on a closed context
            self.error = exc
            self.exit_code = 2
            self.get_logger().error(f'excitation stopped: {type(exc).__name__}: {exc}')
            self._request_exit()

    def _wait_for_subscribers(self) -> None:
        want = int(self._p('wait_for_subscribers'))
        if want <= 0:
            return
        deadline = time.monotonic() + float(self._p('wait_timeout_s'))
        while not self._stop.is_set():
            have = max(self.pub.get_subscription_count() if self.pub else 0,
                       self.block_pub.get_subscription_count() if self.block_pub else 0)
            if have >= want:
                return
            if time.monotonic() > deadline:
                self.get_logger().warning(f'only {have} of {want} subscriber(s) after '
                                          f'{self._p("wait_timeout_s")} s; starting anyway')
                return
            time.sleep(0.01)

    def _run(self) -> None:
        self._wait_for_subscribers()
        delay = float(self._p('delay_s'))
        if delay > 0 and self._stop.wait(delay):
            return
        self.done_pub.publish(self._Bool(data=False))
        realtime = bool(self._p('realtime'))
        burst = int(self._p('asap_burst'))
        window = max(burst, int(self._p('asap_window')))
        unacked = 0
        clock_period_ns = int(1e9 / float(self._p('clock_hz')))
        self._ros_anchor = (self.get_clock().now().nanoseconds, time.monotonic_ns())
        with self._lock:
            self.playback.start(time.monotonic_ns())
        while not self._stop.is_set():
            now = time.monotonic_ns()
            with self._lock:
                pbk = self.playback
                idx = pbk.due(now) if realtime else (
                    pbk.take_all(burst) if not pbk.paused else np.zeros(0, np.int64))
                if idx.size:
                    t_rel = self.source.t_rel_ns(idx)
                    x, z = self.source.values(idx)
                    due_wall = pbk.origin_wall_ns + (t_rel - pbk.origin_play_ns) / pbk.rate
                    play_now = pbk.play_ns(now)
                    rate = pbk.rate
                finished = pbk.finished
                paused = pbk.paused
                play_ns = pbk.play_ns(now)
            if idx.size:
                if self.stamp_mode == 'bag':
                    stamps = self.source.stamps_ns(idx)
                else:
                    ros_now = self._ros_anchor[0] + (now - self._ros_anchor[1])
                    stamps = ros_now - np.round((play_now - t_rel) / rate).astype(np.int64)
                self._emit(stamps, x, z, idx)
                if realtime:
                    self._keep_lateness(now - due_wall)
            if self.clock_pub is not None and now - self._last_clock_ns >= clock_period_ns:
                self._publish_clock(play_ns)
                self._last_clock_ns = now
            if finished:
                self._finish()
                return
            if not realtime and not paused:
                # flow control: at most `asap_window` samples unacknowledged (DDS acks arrive
                # with the writer's heartbeats, so waiting after every burst would be slow)
                unacked += int(idx.size)
                if unacked >= window:
                    for pub in (self.pub, self.block_pub):
                        if pub is not None and pub.get_subscription_count():
                            if not self._wait_acked(pub, 5.0):
                                self.get_logger().warning(
                                    f'{pub.topic_name}: subscribers did not acknowledge '
                                    f'{unacked} samples within 5 s; continuing')
                    unacked = 0
                continue
            if paused:
                self._stop.wait(0.02)
                continue
            with self._lock:
                nxt = self.playback.due_wall_ns(self.playback.next_i)
            sleep_ns = 20_000_000 if nxt is None else min(nxt - time.monotonic_ns(), 20_000_000)
            if self.clock_pub is not None:
                sleep_ns = min(sleep_ns, self._last_clock_ns + clock_period_ns
                               - time.monotonic_ns())
            if sleep_ns > 0:
                time.sleep(sleep_ns * 1e-9)

    def _wait_acked(self, pub, timeout_s: float) -> bool:
        """wait_for_all_acked in 0.25 s slices, giving up early when the node stops."""
        deadline = time.monotonic() + timeout_s
        while not self._stop.is_set() and time.monotonic() < deadline:
            if pub.wait_for_all_acked(Duration(seconds=0.25)):
                return True
        return False

    def _publish_clock(self, play_ns: float) -> None:
        msg = self._Clock()
        t = int(self.source.first_stamp_ns + play_ns) if self.stamp_mode == 'bag' else \
            int(self._ros_anchor[0] + play_ns)
        msg.clock.sec, msg.clock.nanosec = t // 1_000_000_000, t % 1_000_000_000
        self.clock_pub.publish(msg)

    def _emit(self, stamps: np.ndarray, x: np.ndarray, z: np.ndarray | None,
              idx: np.ndarray) -> None:
        """Publish samples (virtual indices ``idx``: the ``seq`` block channel)."""
        from seat_twin.bags.cdr import ACCEL_STAMPED, encode_vectors

        if self.pub is not None and stamps.size < C.SampleEncoder.numpy_from:
            # a real-time tick: one or two samples, one template copy each (same bytes)
            if self._encoder is None:
                self._encoder = C.SampleEncoder(ACCEL_STAMPED, self.frame_id,
                                                width=1 if z is None else 3)
            one = self._encoder.one
            xs = np.asarray(x, dtype=np.float64).tolist()
            zs = None if z is None else np.asarray(z, dtype=np.float64).tolist()
            for k, tk in enumerate(stamps.tolist()):
                sec, nsec = divmod(tk, 1_000_000_000)
                self.pub.publish(one(sec, nsec, xs[k]) if zs is None else
                                 one(sec, nsec, xs[k], 0.0, zs[k]))
        elif self.pub is not None:
            buf = encode_vectors(ACCEL_STAMPED, stamps, x, None, z, frame_id=self.frame_id)
            raw = buf.tobytes()
            L = buf.shape[1]
            for k in range(stamps.size):
                self.pub.publish(raw[k * L:(k + 1) * L])
        self.published += int(stamps.size)
        if self.block_pub is not None:
            self._block_buf.append((stamps, np.asarray(x, float),
                                    None if z is None else np.asarray(z, float),
                                    np.asarray(idx, float)))
            self._flush_blocks(final=False)

    def _flush_blocks(self, final: bool) -> None:
        from seat_twin.graph.blocks import Block

        n = sum(b[0].size for b in self._block_buf)
        if n == 0 or (n < self.block_size and not final):
            return
        st = np.concatenate([b[0] for b in self._block_buf])
        xs = np.concatenate([b[1] for b in self._block_buf])
        seq = np.concatenate([b[3] for b in self._block_buf])
        zs = None if self._block_buf[0][2] is None else \
            np.concatenate([b[2] for b in self._block_buf])
        k = 0
        while n - k >= self.block_size or (final and k < n):
            e = min(k + self.block_size, n)
            ch = {'accel_x': xs[k:e]}
            if zs is not None:
                ch['accel_z'] = zs[k:e]
            ch['seq'] = seq[k:e]
            self.block_pub.publish(C.block_message(Block(stamp_ns=st[k:e], channels=ch)))
            self.blocks_published += 1
            k = e
        self._block_buf = [] if k >= n else [
            (st[k:], xs[k:], None if zs is None else zs[k:], seq[k:])]

    def _keep_lateness(self, late_ns: np.ndarray) -> None:
        """Keep the publish lateness of the last :data:`LATENESS_KEPT` samples (a ring)."""
        late = np.asarray(late_ns, dtype=np.int64)[-LATENESS_KEPT:]
        if late.size == 1:                 # a real-time tick: one sample
            self._lateness[self._lateness_n % LATENESS_KEPT] = late[0]
            self._lateness_n += 1
            return
        pos = np.arange(self._lateness_n, self._lateness_n + late.size) % LATENESS_KEPT
        self._lateness[pos] = late
        self._lateness_n += int(late.size)

    def lateness_stats(self) -> dict[str, float]:
        """Publish lateness vs the due time (ms): p50, p99, max, count (real-time mode).

        Over the last :data:`LATENESS_KEPT` samples; ``count`` is every sample published.
        """
        if not self._lateness_n:
            return {'count': 0}
        lat = self._lateness[:min(self._lateness_n, LATENESS_KEPT)] * 1e-6
        return {'count': int(self._lateness_n), 'p50_ms': float(np.median(lat)),
                'p99_ms': float(np.percentile(lat, 99)), 'max_ms': float(lat.max())}

    def _finish(self) -> None:
        if self.block_pub is not None:
            self._flush_blocks(final=True)
        self.done_pub.publish(self._Bool(data=True))
        self.done = True
        self.get_logger().info(
            f'end of data: {self.published} samples, {self.blocks_published} blocks, replayed '
            f'as recorded {self.anomalies}, lateness {self.lateness_stats()}')
        if self._p('exit_on_done'):
            for pub in (self.pub, self.block_pub, self.done_pub):
                if pub is not None and pub.get_subscription_count():
                    if not self._wait_acked(pub, 3.0):
                        self.get_logger().warning(f'{pub.topic_name}: not every subscriber '
                                                  'acknowledged the last samples within 3 s')
            self._request_exit()

    def _request_exit(self) -> None:
        """End the node: :func:`seat_twin.nodes._common.run_node` ends its spin on the flag."""
        self.exit_requested.set()

    def close(self) -> None:
        """Stop the publishing thread (on shutdown, :func:`seat_twin.nodes._common.run_node`)."""
        self.stop()


def _make_node() -> ExcitationNode:
    """Build and start the node of :func:`main` (errors of the set-up name the thing)."""
    from seat_twin.errors import SeatTwinError

    node = ExcitationNode()
    try:
        node.start()
    except BaseException as exc:
        node.destroy_node()
        if isinstance(exc, (OSError, ValueError)) and not isinstance(exc, SeatTwinError):
            raise SeatTwinError(f'{type(exc).__name__}: {exc}') from exc
        raise
    prio = int(node.get_parameter('rt_priority').value)
    if prio > 1:
        # the executor thread too (one below the publisher), so it cannot be preempted
        # while holding the GIL the publishing thread needs
        try:
            import os
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(prio - 1))
        except (AttributeError, OSError):
            pass
    return node


_make_node.__name__ = NODE_NAME


def main(args=None) -> int:
    """Run the node (executable ``excitation``) with :func:`seat_twin.nodes._common.run_node`."""
    # the publishing thread must get the GIL promptly when a sample is due (default 5 ms)
    sys.setswitchinterval(0.0005)
    return C.run_node(_make_node, args)


if __name__ == '__main__':
    sys.exit(main())
