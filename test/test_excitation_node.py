"""The excitation node: replay, timing, generator, pause, /clock, blocks and bad input.

Replay of a real rosbag2, timing at rate 1 and 10, bad input as a clear error, bad samples
replayed as recorded (the twin's input guard decides), never a hang.

Nodes run either as subprocesses (``python -m seat_twin.nodes.excitation --ros-args ...``,
timeout + SIGKILL fallback) or in-process with their own Context on this run's domain.
"""
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from geometry_msgs.msg import AccelStamped  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import Bool, Float64MultiArray  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402

from seat_twin.bags import io  # noqa: E402
from seat_twin.errors import BagError, ParameterError, SignalError  # noqa: E402
from seat_twin.graph.blocks import unpack  # noqa: E402
from seat_twin.resources import bags_dir  # noqa: E402

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / 'data' / 'jackal_imu_rosbag2'
ROS1_BAG = HERE / 'data' / 'jackal_ros1_12s.bag'   # real ROS 1 bag, first 12 s of test2.bag
DEFAULT_BAG = bags_dir() / 'niae_ride_10kmh'
SHOCK_BAG = bags_dir() / 'triangular_shock'


def _stamp(m):
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


class Collector:
    """In-process subscriber node on this run's domain (own Context)."""

    def __init__(self, ns=''):
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=int(os.environ['ROS_DOMAIN_ID']))
        self.node = rclpy.create_node('collector', context=self.ctx)
        self.samples, self.done, self.blocks, self.clock = [], [], [], []
        n = self.node
        n.create_subscription(AccelStamped, f'{ns}excitation', self._on_sample,
                              QoSProfile(depth=20000))
        n.create_subscription(Bool, f'{ns}excitation/done', lambda m: self.done.append(m.data),
                              QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        n.create_subscription(Float64MultiArray, f'{ns}excitation/block',
                              lambda m: self.blocks.append(unpack(m)), QoSProfile(depth=1000))
        n.create_subscription(Clock, '/clock', lambda m: self.clock.append(
            m.clock.sec * 1_000_000_000 + m.clock.nanosec),
            QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(n)

    def _on_sample(self, m):
        self.samples.append((time.monotonic_ns(), _stamp(m), m.accel.linear.x,
                             m.accel.linear.z, m.header.frame_id))

    def spin_until(self, cond, timeout_s):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if cond():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return cond()

    def spin_until_done(self, timeout_s=30.0, idle_s=0.5):
        """Spin until done=True arrived and no sample came for ``idle_s``."""
        assert self.spin_until(lambda: self.done and self.done[-1], timeout_s), 'no done=True'
        last = [time.monotonic(), len(self.samples)]
        deadline = time.monotonic() + timeout_s
        while time.monotonic() - last[0] < idle_s and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)
            if len(self.samples) != last[1]:
                last[:] = [time.monotonic(), len(self.samples)]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


class NodeProcess:
    """The excitation node as a subprocess; stopped with SIGINT, then SIGKILL."""

    def __init__(self, **params):
        args = [sys.executable, '-m', 'seat_twin.nodes.excitation', '--ros-args']
        for k, v in params.items():
            args += ['-p', f'{k}:={str(v).lower() if isinstance(v, bool) else v}']
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True)
        self.output = ''

    def wait(self, timeout_s=30.0):
        try:
            self.output, _ = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.stop()
            raise AssertionError(
                f'node did not exit within {timeout_s} s:\n{self.output}') from None
        return self.proc.returncode

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.output, _ = self.proc.communicate(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.output, _ = self.proc.communicate(timeout=5)


@pytest.fixture
def collector():
    c = Collector()
    yield c
    c.close()


def _run_replay(collector, timeout_s=40.0, **params):
    """Start the node and collect until done; its exit status must be 0.

    It exits by itself (``exit_on_done``) or is stopped with SIGINT like a launch system would.
    """
    params.setdefault('wait_for_subscribers', 1)
    proc = NodeProcess(**params)
    try:
        collector.spin_until_done(timeout_s)
        if params.get('exit_on_done'):
            rc = proc.wait(20.0)
        else:
            proc.stop()
            rc = proc.proc.returncode
    finally:
        proc.stop()
    assert rc == 0, proc.output
    return proc.output


def test_real_rosbag2_imu_replays_with_the_right_samples(collector):
    out = _run_replay(collector, bag_path=FIXTURE, bag_topic='/imu/data',
                      bag_field='accel.linear.x', rate=4.0, exit_on_done=True)
    # reference: the ROS 1 slice of the same recording decoded by rosbags (600 Imu messages)
    from rosbags.highlevel import AnyReader
    ref = []
    with AnyReader([ROS1_BAG]) as r:
        for c, _t, raw in r.messages([c for c in r.connections if c.topic == '/imu/data']):
            m = r.deserialize(raw, c.msgtype)
            ref.append((_stamp(m), m.linear_acceleration.x))
            if len(ref) == 600:
                break
    got = collector.samples
    assert len(got) == 600, out
    assert [g[1] for g in got] == [r[0] for r in ref]
    assert [g[2] for g in got] == [r[1] for r in ref]
    assert {g[4] for g in got} == {'base_link'}
    assert collector.done[-1] is True
    # paced at 4x the 50 Hz recording: 11.98 s of bag in about 3 s
    span_s = (got[-1][0] - got[0][0]) * 1e-9
    assert span_s == pytest.approx(11.98 / 4, rel=0.1)


class _Fifo:
    """Run the calling thread SCHED_FIFO while measuring.

    The machine is shared; both the node's publishing thread and this subscriber then preempt
    the other engineers' jobs.
    """

    def __enter__(self):
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
        except (AttributeError, OSError):
            pass
        return self

    def __exit__(self, *exc):
        try:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        except (AttributeError, OSError):
            pass


def test_rate_1_is_paced_like_the_recording():
    # node: its publishing thread SCHED_FIFO (rt_priority); subscriber: this thread and the
    # DDS threads of its context (created inside _Fifo, so they inherit the policy)
    proc = NodeProcess(bag_path=DEFAULT_BAG, start_offset_s=10.0, duration_s=2.0,
                       rt_priority=20, wait_for_subscribers=1)
    try:
        with _Fifo():
            collector = Collector()
            try:
                collector.spin_until_done(40.0)
            finally:
                collector.close()
    finally:
        proc.stop()
    out = proc.output
    assert proc.proc.returncode == 0, out
    got = np.array([g[:2] for g in collector.samples], dtype=np.int64)
    ref = io.read_series(DEFAULT_BAG, '/floor/accel')
    sel = (ref.t_ns >= ref.t_ns[0] + 10 * 10**9) & (ref.t_ns < ref.t_ns[0] + 12 * 10**9)
    np.testing.assert_array_equal(got[:, 1], ref.t_ns[sel])
    # arrival time vs bag time, both from the first sample; a constant latency removed
    err = (got[:, 0] - got[0, 0]) - (got[:, 1] - got[0, 1])
    err = np.abs(err - np.median(err)) * 1e-6
    lat = re.search(r"'p50_ms': ([0-9.e-]+), 'p99_ms': ([0-9.e-]+), 'max_ms': ([0-9.e-]+)", out)
    print(f'rate 1, 1000 samples at 500 Hz: subscriber timing error p50 {np.median(err):.3f} '
          f'p99 {np.percentile(err, 99):.3f} max {err.max():.3f} ms; node publish lateness '
          f'p50/p99/max {lat.groups() if lat else None} ms; worst samples '
          f'{np.argsort(err)[-5:].tolist()}')
    # Paced, not as fast as possible: arrivals span the bag's 2 s (a late first sample can
    # shorten it a little; load only lengthens it). The timing error printed above is a figure
    # of the machine, measured as a benchmark (bench/bench_graph.py), not asserted here.
    span_s = (got[-1, 0] - got[0, 0]) * 1e-9
    bag_span_s = (got[-1, 1] - got[0, 1]) * 1e-9
    assert span_s >= 0.9 * bag_span_s, (span_s, bag_span_s)


def test_rate_10_delivers_every_sample_in_order(collector):
    # `rate:=10` (an integer on the command line) is accepted for the double parameter
    out = _run_replay(collector, bag_path=DEFAULT_BAG, start_offset_s=5.0, duration_s=6.0,
                      rate=10, block_size=100, bag_field_z='accel.linear.z')
    assert 'rate 10.0' in out
    ref_x, ref_z = io.read_many(DEFAULT_BAG, [('/floor/accel', 'accel.linear.x'),
                                              ('/floor/accel', 'accel.linear.z')])
    t0 = ref_x.t_ns[0] + 5 * 10**9
    sel = (ref_x.t_ns >= t0) & (ref_x.t_ns < t0 + 6 * 10**9)
    got = collector.samples
    assert len(got) == int(sel.sum()) == 3000
    stamps = np.array([g[1] for g in got])
    assert np.all(np.diff(stamps) > 0)
    np.testing.assert_array_equal(stamps, ref_x.t_ns[sel])
    np.testing.assert_array_equal([g[2] for g in got], ref_x.values[sel])
    np.testing.assert_array_equal([g[3] for g in got], ref_z.values[sel])
    # (the pacing at rate 10 is checked on the due times, test_bags_playback.py: no wall-clock
    # assertion here, timings on a shared machine are noise)
    # the block topic carries the same samples, 100 per message
    assert [len(b) for b in collector.blocks] == [100] * 30
    bst = np.concatenate([b.stamp_ns for b in collector.blocks])
    np.testing.assert_array_equal(bst, ref_x.t_ns[sel])
    np.testing.assert_array_equal(np.concatenate([b.channels['accel_x'] for b in
                                                  collector.blocks]), ref_x.values[sel])


def _inprocess(ctx, node_name='excitation', **params):
    from seat_twin.nodes.excitation import ExcitationNode
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    return ExcitationNode(node_name, context=ctx, parameter_overrides=overrides)


def test_generator_live_amplitude_pause_service_and_clock():
    col = Collector()
    node = None
    try:
        node = _inprocess(col.ctx, source='generator', gen_kind='sine', gen_amplitude=1.0,
                          gen_freq_hz=2.0, gen_fs_hz=200.0, clock=True, clock_hz=50.0,
                          wait_for_subscribers=1)
        col.executor.add_node(node)
        node.start()
        assert col.spin_until(lambda: len(col.samples) >= 100, 10)
        x1 = np.array([s[2] for s in col.samples])
        assert np.max(np.abs(x1)) == pytest.approx(1.0, abs=0.01)
        node.set_parameters([Parameter('gen_amplitude', value=3.0)])
        n0 = len(col.samples)
        assert col.spin_until(lambda: len(col.samples) >= n0 + 120, 10)
        x2 = np.array([s[2] for s in col.samples[n0 + 20:]])
        assert np.max(np.abs(x2)) == pytest.approx(3.0, abs=0.03)
        # pause through the service: nothing arrives, then resuming skips nothing
        cli = col.node.create_client(SetBool, 'excitation/pause')
        assert cli.wait_for_service(timeout_sec=5)
        fut = cli.call_async(SetBool.Request(data=True))
        assert col.spin_until(fut.done, 5) and fut.result().success
        col.spin_until(lambda: False, 0.1)
        n_paused = len(col.samples)
        col.spin_until(lambda: False, 0.4)
        assert len(col.samples) == n_paused
        assert node.get_parameter('paused').value is True
        fut = cli.call_async(SetBool.Request(data=False))
        assert col.spin_until(fut.done, 5) and fut.result().success
        assert col.spin_until(lambda: len(col.samples) >= n_paused + 40, 10)
        st = np.array([s[1] for s in col.samples])
        np.testing.assert_array_equal(np.diff(st), 5_000_000)   # 200 Hz, no gap, no repeat
        # /clock: non-decreasing, in the stamp time base, frozen while paused
        clk = np.array(col.clock)
        assert clk.size > 10 and np.all(np.diff(clk) >= 0)
        assert st[0] - 10_000_000 <= clk[0] and clk[-1] <= st[-1] + 50_000_000
        # a live rate change is accepted; an out-of-range one is refused with a reason
        assert node.set_parameters([Parameter('rate', value=2.0)])[0].successful
        res = node.set_parameters([Parameter('rate', value=0.0)])[0]
        assert not res.successful and node.get_parameter('rate').value == 2.0
        res = node.set_parameters([Parameter('bag_path', value='/x')])[0]
        assert not res.successful                                  # read-only after start
    finally:
        if node is not None:
            node.destroy_node()
        col.close()


def test_shock_generator_blocks_and_done(collector):
    node = _inprocess(collector.ctx, source='generator', gen_kind='shock', gen_amplitude=4.5,
                      rate=8.0, block_size=250, publish_samples=False, wait_for_subscribers=1)
    asap = _inprocess(collector.ctx, 'excitation_asap', source='bag', bag_path=str(SHOCK_BAG),
                      realtime=False, wait_for_subscribers=1)
    try:
        collector.executor.add_node(node)
        node.start()
        assert collector.spin_until(lambda: collector.done and collector.done[-1], 10)
        collector.spin_until(lambda: len(collector.blocks) >= 8, 2)
        assert [len(b) for b in collector.blocks] == [250] * 8       # 4 s at 500 Hz
        x = np.concatenate([b.channels['accel_x'] for b in collector.blocks])
        assert x.min() == pytest.approx(-4.5) and np.argmin(x) == 550   # 1.0 + 0.1 s
        assert np.count_nonzero(x) == 449                                # 0.9 s long
        assert not collector.samples
        # as fast as possible: 4 s of bag in well under 4 s, every sample, in order
        collector.executor.add_node(asap)
        collector.done.clear()
        asap.start()
        collector.spin_until_done(20.0)
        ref = io.read_series(SHOCK_BAG, '/floor/accel')
        np.testing.assert_array_equal([s[1] for s in collector.samples], ref.t_ns)
        np.testing.assert_array_equal([s[2] for s in collector.samples], ref.values)
    finally:
        node.destroy_node()
        asap.destroy_node()


def _bad_bag(tmp_path, n=200):
    t = 10**9 + np.arange(n, dtype=np.int64) * 2_000_000
    v = np.sin(np.arange(n) * 0.1)
    v[7] = np.nan
    t[50] = t[48]            # backwards
    io.write_bag(tmp_path / 'bad', {'/floor/accel': ('AccelStamped', t, v)})
    return tmp_path / 'bad'


def test_bad_input_is_a_clear_error_or_replayed_as_recorded(tmp_path):
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ['ROS_DOMAIN_ID']))
    made = []

    def start(**params):
        node = _inprocess(ctx, node_name=f'excitation_{len(made)}', **params)
        made.append(node)
        node.start()
        return node
    try:
        with pytest.raises(BagError, match='does not exist'):
            start(bag_path=str(tmp_path / 'missing'))
        with pytest.raises(BagError) as exc:
            start(bag_path=str(FIXTURE), bag_topic='/floor/accel')
        assert '/imu/data [sensor_msgs/msg/Imu]' in str(exc.value)
        t = np.arange(10, dtype=np.int64) * 10**6
        io.write_bag(tmp_path / 'w', {'/f': ('WrenchStamped', t, np.zeros(10))})
        with pytest.raises(ParameterError, match='WrenchStamped'):
            start(bag_path=str(tmp_path / 'w'), bag_topic='/f', bag_field='force.x')
        with pytest.raises(BagError, match='not supported'):
            start(bag_path=str(ROS1_BAG), bag_topic='/jackal_velocity_controller/odom')
        # truncated MCAP: the messages of its complete records are replayed (issue 14; the
        # warning naming the file is checked in test_bags_storage.py), nothing left: an error
        io.write_bag(tmp_path / 'tr', {'/floor/accel': ('AccelStamped', np.arange(5000) * 10**6,
                                                        np.zeros(5000))})
        f = next((tmp_path / 'tr').glob('*.mcap'))
        whole = f.read_bytes()
        f.write_bytes(whole[:len(whole) // 2])
        node = start(bag_path=str(tmp_path / 'tr'), realtime=False)
        assert node.source.n == len(io.read_series(tmp_path / 'tr', '/floor/accel')) > 0
        f.write_bytes(whole[:40])
        with pytest.raises(BagError, match='no complete message'):
            start(bag_path=str(tmp_path / 'tr'))
        # NaN and a stamp going backwards: replayed as recorded (the twin's guard decides),
        # counted and logged ...
        bad = _bad_bag(tmp_path)
        node = start(bag_path=str(bad), realtime=False)
        assert node.anomalies == {'nonfinite': 1, 'backwards': 1}
        rec = io.read_series(bad, '/floor/accel')
        assert node.source.n == 200
        np.testing.assert_array_equal(node.source.t, rec.t_ns)
        np.testing.assert_array_equal(node.source.x, rec.values)    # NaN at 7 included
        assert np.isnan(node.source.x[7]) and node.source.t[50] < node.source.t[49]
        # ... or a refusal naming the topic and sample
        with pytest.raises(SignalError, match=r"'/floor/accel'.*sample 7"):
            start(bag_path=str(bad), bad_samples='error')
        with pytest.raises(ParameterError, match="parameter source must be one of"):
            start(source='tape')
        # rig mode publishes nothing
        rig = start(source='none')
        assert rig.source is None and not [p for p in rig.publishers
                                           if p.topic_name.endswith('excitation')]
    finally:
        for n in made:
            n.destroy_node()
        rclpy.try_shutdown(context=ctx)


def test_subprocess_exits_2_on_a_missing_bag(tmp_path):
    proc = NodeProcess(bag_path=str(tmp_path / 'nope'))
    rc = proc.wait(30.0)
    assert rc == 2
    assert str(tmp_path / 'nope') in proc.output and 'does not exist' in proc.output


def test_loop_keeps_stamps_increasing_and_now_stamps_follow_the_clock(collector):
    n0 = 50                                               # 0.1 s of the shock bag at 500 Hz
    node = _inprocess(collector.ctx, bag_path=str(SHOCK_BAG), duration_s=0.1, loop=True,
                      rate=5.0, wait_for_subscribers=1)
    try:
        collector.executor.add_node(node)
        node.start()
        assert collector.spin_until(lambda: len(collector.samples) >= 3 * n0 + 5, 10)
        st = np.array([s[1] for s in collector.samples])
        np.testing.assert_array_equal(np.diff(st), 2_000_000)     # seams keep the 2 ms step
        x = np.array([s[2] for s in collector.samples])
        np.testing.assert_array_equal(x[:n0], x[n0:2 * n0])
    finally:
        node.destroy_node()
    collector.spin_until(lambda: False, 0.5)                  # drain what is still queued
    collector.samples.clear()
    node = _inprocess(collector.ctx, 'excitation_now', bag_path=str(SHOCK_BAG), duration_s=0.2,
                      stamp_mode='now', wait_for_subscribers=1)
    try:
        collector.executor.add_node(node)
        t_start = node.get_clock().now().nanoseconds
        node.start()
        collector.spin_until_done(10.0)
        st = np.array([s[1] for s in collector.samples])
        assert st.size == 100
        np.testing.assert_allclose(np.diff(st), 2_000_000, atol=1)   # due times, not jitter
        assert t_start <= st[0] < t_start + 5 * 10**9
    finally:
        node.destroy_node()
