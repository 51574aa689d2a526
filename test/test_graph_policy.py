"""One input policy, offline and live: the twin node in-process against ``simulate_series``.

The node runs in this process (own Context on this run's domain) and is fed through DDS by a
driver node, in chunks of random size; its ``twin/block`` output is compared sample for sample
with :func:`seat_twin.graph.chain.simulate_series` on the same record (the reference is the
offline chain; the node must not add a second policy, a second rate or a second count). Also:
the excitation node replays a record with NaN bursts, a repeated stamp and a jump back as
recorded, and the graph's SEAT equals ``simulate``'s; lost samples are counted; dead, stale
and ended inputs are reported with the documented keys; a diverged state is reset and
counted, never published.
"""
from __future__ import annotations

import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from seat_twin.graph.blocks import Block, unpack  # noqa: E402
from seat_twin.graph.chain import simulate_series  # noqa: E402
from seat_twin.model.params import TwinParams  # noqa: E402
from seat_twin.nodes._common import block_message as pack  # noqa: E402

T0 = 1_136_073_600_000_000_000
OUT_QOS = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
IN_QOS = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
COMPARED = ('seat_frame_accel', 'lower_body_accel', 'upper_body_accel', 'travel',
            'seat_pan_force', 'backrest_force', 'friction_force')


class Graph:
    """In-process twin (and optionally seat) nodes plus a driver node on one executor."""

    def __init__(self, ros_domain_id, seat=False, **twin_params):
        from seat_twin.nodes.seat import SeatNode
        from seat_twin.nodes.twin import TwinNode

        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=ros_domain_id)
        ov = [Parameter(k, value=v) for k, v in twin_params.items()]
        self.twin = TwinNode(context=self.ctx, parameter_overrides=ov)
        self.seat = SeatNode(context=self.ctx) if seat else None
        self.drv = rclpy.create_node('policy_driver', context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.nodes = [n for n in (self.twin, self.seat, self.drv) if n is not None]
        for n in self.nodes:
            self.ex.add_node(n)
        from geometry_msgs.msg import AccelStamped
        from std_msgs.msg import Bool, Float64MultiArray
        self.blocks: list[Block] = []
        self.block_pub = self.drv.create_publisher(Float64MultiArray, 'excitation/block', IN_QOS)
        self.sample_pub = self.drv.create_publisher(AccelStamped, 'excitation', IN_QOS)
        self.done_pub = self.drv.create_publisher(Bool, 'excitation/done', OUT_QOS)
        self.drv.create_subscription(Float64MultiArray, 'twin/block',
                                     lambda m: self.blocks.append(unpack(m)), OUT_QOS)
        self._Bool, self._Accel = Bool, AccelStamped

    def spin(self, cond=lambda: False, timeout=10.0) -> bool:
        end = time.monotonic() + timeout
        while not cond() and time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.01)
        return cond()

    def connected(self, readers=1, pub=None) -> None:
        pub = pub or self.block_pub
        assert self.spin(lambda: pub.get_subscription_count() >= 1
                         and self.twin.block_pub.get_subscription_count() >= readers)

    def feed_blocks(self, t, x, seed=0, seq=None, max_chunk=200) -> None:
        """Publish in random chunks, waiting until the twin took each (nothing dropped)."""
        rng = np.random.default_rng(seed)
        i = 0
        while i < t.size:
            m = int(rng.integers(1, max_chunk))
            ch = {'accel_x': x[i:i + m]}
            if seq is not None:
                ch['seq'] = seq[i:i + m].astype(float)
            n0 = self.twin.count.msgs_in
            self.block_pub.publish(pack(Block(t[i:i + m], ch)))
            assert self.spin(lambda n0=n0: self.twin.count.msgs_in > n0, 5.0)
            i += m

    def feed_samples(self, t, x) -> None:
        for k in range(t.size):
            m = self._Accel()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(t[k]), 1_000_000_000)
            m.accel.linear.x = float(x[k])
            self.sample_pub.publish(m)
            if k % 50 == 49:
                self.ex.spin_once(timeout_sec=0.0)
        assert self.spin(lambda: self.twin.count.samples_in >= t.size, 10.0)

    def done(self) -> None:
        self.done_pub.publish(self._Bool(data=True))

    def output(self) -> dict[str, np.ndarray]:
        out = {'stamp_ns': np.concatenate([b.stamp_ns for b in self.blocks])}
        for k in self.blocks[0].channels:
            out[k] = np.concatenate([b.channels[k] for b in self.blocks])
        return out

    def status(self, name='twin: input'):
        st = {s.name: s for s in self.twin.diagnostics_statuses()}[name]
        return st.level[0], st.message, {kv.key: kv.value for kv in st.values}

    def close(self) -> None:
        self.ex.shutdown()
        for n in self.nodes:
            n.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


@pytest.fixture
def graph(ros_domain_id, request):
    g = Graph(ros_domain_id, **getattr(request, 'param', {}))
    yield g
    g.close()


def ride(n, fs, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    x = 1.2 * np.sin(2 * np.pi * 1.6 * t) + 0.4 * np.sin(2 * np.pi * 3.3 * t + 1.0)
    return x + 0.1 * rng.standard_normal(n)


def jittered_stamps(n, fs, seed=2):
    """Stamp a DAQ 3 ppm fast by a host: σ 50 µs, 1 % of samples 2 ms late, float64 s."""
    rng = np.random.default_rng(seed)
    true_fs = fs * (1 + 3e-6)
    ts = 1.7e9 + np.arange(n) / true_fs + rng.normal(0, 50e-6, n)
    ts += np.where(rng.random(n) < 0.01, 2e-3, 0.0)
    return (ts * 1e9).astype(np.int64), true_fs


def _compare(live: dict, run) -> float:
    """Largest relative difference of the compared channels (live vs offline)."""
    np.testing.assert_array_equal(live['stamp_ns'], run.t_ns)
    np.testing.assert_array_equal(live['floor_accel'], run.floor_accel)
    worst = 0.0
    for k in COMPARED:
        a, b = live[k], getattr(run.output, k)
        worst = max(worst, float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)))
    return worst


@pytest.mark.parametrize('fs', [500.0, 1000.0])
def test_live_equals_offline_sample_for_sample_with_host_jitter_and_drift(graph, fs):
    """Issue 13 item 2: jittered, quantised, 3 ppm-off stamps; live == simulate, rate < 1 ppm."""
    n = 70_000
    t, true_fs = jittered_stamps(n, fs)
    x = ride(n, fs)
    x[30_000:30_040] = np.nan                       # a NaN burst: held by the one guard
    graph.connected()
    graph.feed_blocks(t, x)
    assert graph.spin(lambda: sum(len(b) for b in graph.blocks) >= graph.twin.samples_integrated
                      and graph.twin.samples_integrated > 0)
    graph.twin._flush_block()
    assert graph.spin(lambda: sum(len(b) for b in graph.blocks) == graph.twin.samples_integrated)
    run = simulate_series(TwinParams(), t, x, evaluate=False)
    worst = _compare(graph.output(), run)
    print(f'\nlive vs offline, 70 000 jittered samples at {fs:g} Hz: max relative difference '
          f'{worst:.1e}; '
          f'rate in use {graph.twin.guard.fs_hz!r} Hz, truth {true_fs!r} Hz '
          f'({(graph.twin.guard.fs_hz / true_fs - 1) * 1e6:+.3f} ppm), refined '
          f'{graph.twin.fs_updates} times, {graph.twin.guard.counters.backwards} late stamps '
          'dropped as backwards')
    assert worst <= 1e-9                               # measured: 0 (bit for bit)
    assert abs(graph.twin.guard.fs_hz / true_fs - 1) < 1e-6
    assert graph.twin.guard.fs_hz == run.fs_hz
    assert graph.twin.fs_updates == len(run.rate_schedule) - 1 > 0
    level, _msg, vals = graph.status()
    assert vals['fs_source'] == 'estimated' and float(vals['fs_hz']) == run.fs_hz
    assert int(vals['samples_integrated']) == len(run) and int(vals['samples_in']) == n
    g = run.counters
    assert int(vals['nonfinite']) == g.nonfinite == 40 and int(vals['held']) == g.held
    assert int(vals['backwards']) == g.backwards and int(vals['gaps']) == g.gaps
    assert vals['samples_lost'] == '0' and vals['input_state'] == 'ok'


def _ride_with_anomalies(tmp_path):
    """Write the bundled 10 km/h ride with two NaN bursts, a repeated stamp, a 4 s jump back."""
    from seat_twin.bags.io import ACCEL_STAMPED, read_series, write_bag
    from seat_twin.resources import bags_dir

    s = read_series(bags_dir() / 'niae_ride_10kmh', '/floor/accel')
    t, x = s.t_ns.copy(), s.values.copy()
    x[3000:3050] = np.nan
    x[12000:12007] = np.nan
    t[5001] = t[5000]                                  # a duplicate stamp
    t[9000:] -= 4_000_000_000                          # the DAQ clock went back 4 s
    write_bag(tmp_path / 'anomalous', {'/floor/accel': (ACCEL_STAMPED, t, x)},
              frame_id='floor')
    return tmp_path / 'anomalous', t, x


@pytest.mark.parametrize('graph', [{'seat': True, 'input': 'block'}], indirect=True)
def test_replay_as_recorded_gives_simulates_seat(graph, tmp_path):
    """Issue 14: NaN bursts (1.3514 vs 1.3527) and stamps going back (1.3500 vs 1.3532)."""
    from seat_twin.bags.io import read_series
    from seat_twin.bags.playback import replay_plan
    from seat_twin.nodes.excitation import ExcitationNode

    bag, t, x = _ride_with_anomalies(tmp_path)
    ov = [Parameter(k, value=v) for k, v in dict(
        bag_path=str(bag), realtime=False, block_size=50, publish_samples=False,
        wait_for_subscribers=1).items()]
    exc = ExcitationNode('excitation', context=graph.ctx, parameter_overrides=ov)
    graph.ex.add_node(exc)
    graph.nodes.append(exc)
    exc.start()
    series = read_series(bag, '/floor/accel')
    plan = replay_plan(series)
    run = simulate_series(TwinParams(), series.t_ns, series.values)
    assert graph.spin(lambda: graph.twin.input_state()[0] == 'ended', 60)
    assert graph.spin(lambda: graph.seat.sources['twin'].samples >= len(run), 20)
    assert exc.published == plan.n == t.size                 # the one count
    live = graph.seat.sources['twin'].evaluator.values()
    off = run.seat_summary()
    print(f'\nreplayed as recorded: graph SEAT1 {live["SEAT1"]:.6f}, simulate '
          f'{off["SEAT1"]:.6f}; guard {run.counters.as_dict()}')
    for k in ('SEAT1', 'SEAT2', 'SEAT_vdv'):
        assert live[k] == pytest.approx(off[k], rel=1e-12)
    c = graph.twin.guard.counters
    assert (c.nonfinite, c.held, c.backwards, c.restarts) == (57, 57, 1, 1)
    assert c.as_dict() == run.counters.as_dict()
    assert graph.twin.samples_integrated == len(run) == t.size - 1
    level, _msg, vals = graph.status()
    assert vals['input_state'] == 'ended' and vals['samples_lost'] == '0'   # seq: exact


@pytest.mark.parametrize('graph', [{'input': 'sample', 'loss_from_stamps': True}],
                         indirect=True)
def test_rig_input_counts_every_missing_stamp_as_lost(graph):
    """Issue 13 item 3: the twin knows the period; a DAQ sample that never came is lost."""
    n = 3000
    t = T0 + np.arange(n, dtype=np.int64) * 2_000_000
    x = ride(n, 500.0)
    rng = np.random.default_rng(4)
    drop = np.zeros(n, bool)
    drop[rng.choice(np.arange(100, n - 1), 40, replace=False)] = True
    drop[2000:2200] = True                           # and a 0.4 s outage
    graph.connected(pub=graph.sample_pub)
    graph.feed_samples(t[~drop], x[~drop])
    level, msg, vals = graph.status()
    assert int(vals['samples_lost']) == int(drop.sum()) == graph.twin.guard.counters.lost
    assert level == 1 and f'{int(drop.sum())} lost' in msg
    run = simulate_series(TwinParams(), t[~drop], x[~drop], loss_from_stamps=True,
                          evaluate=False)
    assert run.input_summary()['samples_lost'] == int(drop.sum())


@pytest.mark.parametrize('graph', [{'input_timeout_s': 0.5, 'stale_after_s': 0.3}],
                         indirect=True)
def test_dead_stale_and_ended_input_and_a_record_too_short(graph):
    """Issue 13 item 4 / issue 14: ERROR naming the topic, STALE with the age, ended state."""
    level, msg, vals = graph.status()
    assert vals['input_state'] == 'waiting' and level == 0
    assert vals['fs_hz'] == 'unknown' and vals['samples_lost'] == '0'
    graph.spin(timeout=0.7)
    level, msg, vals = graph.status()
    assert vals['input_state'] == 'dead' and level == 2
    assert '/excitation' in msg and 'input_timeout_s' in msg
    assert '/excitation/block' in vals['input_topic'] and float(vals['data_age_s']) > 0.5
    # 15 samples (as the 15-sample bag of issue 14): fewer than the 64 of the first rate
    # estimate, so they wait ...
    t = T0 + np.arange(15, dtype=np.int64) * 2_000_000
    graph.connected()
    graph.feed_blocks(t, np.ones(15), max_chunk=20)
    level, msg, vals = graph.status()
    assert vals['input_state'] == 'ok' and vals['samples_waiting'] == '15'
    graph.spin(timeout=0.5)
    level, msg, vals = graph.status()
    assert vals['input_state'] == 'stale' and level == 3 and float(vals['data_age_s']) >= 0.3
    assert 'no data on /excitation/block' in msg
    # ... until the replay says it ended: then they are integrated, and the record is too short
    graph.done()
    assert graph.spin(lambda: graph.twin.input_state()[0] == 'ended', 5.0)
    level, msg, vals = graph.status()
    assert vals['samples_integrated'] == '15' and vals['samples_waiting'] == '0'
    assert float(vals['fs_hz']) == 500.0 and level == 2
    assert 'too short' in msg and 'at least 2 s (1000 samples)' in msg
    assert graph.spin(lambda: sum(len(b) for b in graph.blocks) == 15, 5.0)


@pytest.mark.parametrize('graph', [{'seat': True}], indirect=True)
def test_a_diverged_state_is_reset_counted_and_never_published(graph):
    """Issue 14 (seat.mass = 0.1 case): reset to rest, reported, recovered; SEAT finite."""
    from seat_twin.model.stepper import TwinStepper

    n, k = 3000, 1000
    t = T0 + np.arange(n, dtype=np.int64) * 2_000_000
    x = ride(n, 500.0)
    x[k] = 1e300                                     # finite, but the state overflows
    graph.connected(readers=2)
    graph.feed_blocks(t, x)
    graph.twin._flush_block()
    assert graph.spin(lambda: sum(len(b) for b in graph.blocks) == n - 1)
    out = graph.output()
    assert np.all([np.all(np.isfinite(out[c])) for c in COMPARED])
    np.testing.assert_array_equal(out['stamp_ns'], np.delete(t, k))
    before = TwinStepper(TwinParams(), 500.0).step(x[:k])
    after = TwinStepper(TwinParams(), 500.0).step(x[k + 1:])   # from rest at sample k + 1
    np.testing.assert_array_equal(out['lower_body_accel'][:k], before.lower_body_accel)
    np.testing.assert_array_equal(out['lower_body_accel'][k:], after.lower_body_accel)
    level, msg, vals = graph.status('twin: model')
    assert level == 1 and vals['model_resets'] == '1'
    assert vals['last_model_reset_stamp_ns'] == str(t[k]) and 'diverged' in msg
    assert graph.spin(lambda: graph.seat.sources['twin'].samples >= n - 1)
    seat = graph.seat.sources['twin'].evaluator.values()
    assert np.isfinite(seat['SEAT1']) and np.isfinite(seat['SEAT2'])
    # offline the same record is an error that blames the model's parameters
    from seat_twin.errors import ParameterError
    with pytest.raises(ParameterError, match='diverged at sample 1000.*parameter set'):
        simulate_series(TwinParams(), t, x)
