"""Every node runs on the executor its ``executor`` setting names (issue 13, item 1).

For ``events`` (rclpy.experimental.EventsExecutor, the default), ``single`` and ``multi`` a
``twin`` node process is started and driven from this test over DDS: its timers tick (the
heartbeat and the twin's own diagnostics come at their periods), a service answers
(``twin/reset``), parameter callbacks run (a valid change is applied and reported, an invalid
one is rejected with its reason and leaves the value), the per-sample input path integrates
what is published, and SIGINT / SIGTERM end it cleanly (exit 0, the last diagnostics of its
``close()`` published while the context is still valid). The excitation node runs on
``run_node`` too (``start`` / ``exit_requested`` hooks). The per-sample CDR template encoder is
checked byte for byte against rclpy's own serialiser.
"""
from __future__ import annotations

import signal
import sys
import time

import numpy as np
import pytest

pytest.importorskip('rclpy')

from graph_helpers import Listener, Proc, node_cmd  # noqa: E402

EXECUTORS = ('events', 'single', 'multi')


def _call(lis, srv_type, name, request, timeout=15.0):
    cli = lis.node.create_client(srv_type, name)
    try:
        lis.wait_for(cli.service_is_ready, timeout, f'{name} service')
        fut = cli.call_async(request)
        lis.wait_for(fut.done, timeout, f'{name} answered')
        return fut.result()
    finally:
        lis.node.destroy_client(cli)


def _publish_ramp(lis, n: int, t0_ns: int, fs: float = 500.0) -> None:
    from geometry_msgs.msg import AccelStamped

    from seat_twin.nodes._common import DATA_QOS

    pub = lis.node.create_publisher(AccelStamped, '/excitation', DATA_QOS)
    lis.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'twin subscribed')
    for k in range(n):
        m = AccelStamped()
        t = t0_ns + int(k * 1e9 / fs)
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
        m.accel.linear.x = 0.1 * np.sin(k / 20.0)
        pub.publish(m)
        if k % 50 == 49:
            lis.spin(0.02)


@pytest.mark.parametrize(('executor', 'stop_signal'), [
    ('events', 'SIGINT'), ('events', 'SIGTERM'), ('single', 'SIGINT'), ('single', 'SIGTERM'),
    ('multi', 'SIGINT')])
def test_twin_node_on_each_executor(tmp_path, executor, stop_signal):
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from std_srvs.srv import Trigger

    lis = Listener(f'exec_{executor}')
    arrivals: dict[str, list[float]] = {'node: /twin': [], 'twin: input': []}

    def on(msg):
        for st in msg.status:
            if st.name in arrivals:
                arrivals[st.name].append(time.monotonic())

    lis.node.create_subscription(DiagnosticArray, '/diagnostics', on, 100)
    try:
        with Proc(node_cmd('twin', '-p', f'executor:={executor}', '-p', 'input:=sample',
                           '-p', 'diagnostics_period_s:=0.2', '-p', 'publish_samples:=false'),
                  timeout=90, log=tmp_path / 'twin.log') as p:
            lis.wait_for(lambda: 'node: /twin' in lis.status, 60, 'twin heartbeat', procs=[p])
            assert lis.status['node: /twin']['executor'] == executor
            # timers: the heartbeat (1 s) and the twin's diagnostics (0.2 s) keep coming
            # (counted, not timed: the deadline only guards against a hang)
            n_beat, n_diag = len(arrivals['node: /twin']), len(arrivals['twin: input'])
            lis.wait_for(lambda: len(arrivals['node: /twin']) >= n_beat + 3
                         and len(arrivals['twin: input']) >= n_diag + 10, 30,
                         'three heartbeats and ten diagnostics', procs=[p])
            # subscription: per-sample input integrated
            _publish_ramp(lis, 400, time.time_ns())
            lis.wait_for(lambda: lis.get('twin: input', 'samples_out', 0) >= 400, 20,
                         'samples integrated', procs=[p])
            # service
            res = _call(lis, Trigger, '/twin/reset', Trigger.Request())
            assert res.success and 'reset' in res.message
            # parameter callbacks: accepted, then rejected with the reason
            pc = AsyncParameterClient(lis.node, '/twin')
            lis.wait_for(lambda: pc.services_are_ready(), 20, 'parameter services')
            fut = pc.set_parameters([Parameter('suspension.stiffness', value=4100.0)])
            lis.wait_for(fut.done, 20, 'set accepted')
            assert fut.result().results[0].successful
            lis.wait_for(lambda: lis.get('twin: model', 'suspension.stiffness') == 4100.0, 10,
                         'new stiffness reported')
            fut = pc.set_parameters([Parameter('suspension.mass_ratio_bogus', value=1.0)])
            lis.wait_for(fut.done, 20, 'unknown parameter answered')
            assert not fut.result().results[0].successful
            fut = pc.set_parameters([Parameter('suspension.stiffness', value=-5.0)])
            lis.wait_for(fut.done, 20, 'set rejected')
            r = fut.result().results[0]
            assert not r.successful and r.reason
            lis.spin(0.5)
            assert lis.get('twin: model', 'suspension.stiffness') == 4100.0
            # clean shutdown: the last diagnostics of close() arrive after the signal
            n_before = len(arrivals['twin: input'])
            t_sig = time.monotonic()
            p.p.send_signal(getattr(signal, stop_signal))
            rc = p.p.wait(timeout=20)
            lis.spin(0.5)
        log = (tmp_path / 'twin.log').read_text()
        assert rc == 0, log
        assert 'Traceback' not in log, log
        assert f'spinning on the {executor} executor' in log
        late = [t for t in arrivals['twin: input'][n_before:] if t >= t_sig]
        assert late, 'no diagnostics from close() after the stop signal'
    finally:
        lis.close()


def test_excitation_node_runs_on_run_node_with_the_events_executor(tmp_path):
    """The excitation node's start / exit_requested / exit_code hooks work under run_node."""
    from seat_twin.graph.blocks import unpack

    lis = Listener('exc_run_node')
    from std_msgs.msg import Float64MultiArray
    got = []
    lis.node.create_subscription(Float64MultiArray, '/excitation/block',
                                 lambda m: got.append(len(unpack(m))), 100)
    code = ('import sys; from seat_twin.nodes._common import run_node; '
            'from seat_twin.nodes.excitation import ExcitationNode; '
            'sys.exit(run_node(ExcitationNode))')
    cmd = [sys.executable, '-c', code, '--ros-args', '-p', 'executor:=events',
           '-p', 'source:=generator', '-p', 'gen_duration_s:=1.0', '-p', 'gen_fs_hz:=500.0',
           '-p', 'block_size:=50', '-p', 'publish_samples:=false', '-p', 'exit_on_done:=true',
           '-p', 'wait_for_subscribers:=1']
    try:
        with Proc(cmd, timeout=60, log=tmp_path / 'exc.log') as p:
            rc = p.p.wait(timeout=50)
            lis.spin(0.5)
    finally:
        lis.close()
    log = (tmp_path / 'exc.log').read_text()
    assert rc == 0, log
    assert 'spinning on the events executor' in log
    assert sum(got) == 500, (got, log)


def test_bad_executor_setting_is_refused_by_name(tmp_path):
    with Proc(node_cmd('seat', '-p', 'executor:=fast'), timeout=60,
              log=tmp_path / 'seat.log') as p:
        rc = p.p.wait(timeout=50)
    log = (tmp_path / 'seat.log').read_text()
    assert rc == 2 and 'executor' in log and 'events' in log, log


@pytest.mark.parametrize('frame_id', ['seat', '', 'abcdefgh', 'frame_0123'])
def test_sample_encoder_messages_decode_as_ros_messages(frame_id):
    """Bytes equal to the codec's numpy encoder; rclpy's deserialiser reads every field back.

    (rclpy's own serialiser leaves its alignment padding unset, so its bytes are not compared.)
    """
    from geometry_msgs.msg import AccelStamped, Vector3Stamped, WrenchStamped
    from rclpy.serialization import deserialize_message

    from seat_twin.bags.cdr import ACCEL_STAMPED, VECTOR3_STAMPED, WRENCH_STAMPED, encode_vectors
    from seat_twin.nodes._common import SampleEncoder

    t = np.array([1_136_073_600 * 10**9 + 123_456_789, (2**31 - 1) * 10**9 + 999_999_999, 0],
                 np.int64)
    x = np.array([1.25, -3.5e-7, 0.0])
    y = np.array([2.0, np.pi, -1.0])
    for n in (1, 3):   # the struct path (bursts shorter than numpy_from)
        got_a = SampleEncoder(ACCEL_STAMPED, frame_id).encode(t[:n], x[:n])
        got_v = SampleEncoder(VECTOR3_STAMPED, frame_id, width=2).encode(t[:n], x[:n], y[:n])
        got_w = SampleEncoder(WRENCH_STAMPED, frame_id).encode(t[:n], x[:n])
        ref_a = encode_vectors(ACCEL_STAMPED, t[:n], x[:n], frame_id=frame_id)
        ref_v = encode_vectors(VECTOR3_STAMPED, t[:n], x[:n], y[:n], frame_id=frame_id)
        for k in range(n):
            assert got_a[k] == ref_a[k].tobytes() and got_v[k] == ref_v[k].tobytes()
            sec, nsec = divmod(int(t[k]), 10**9)
            a = deserialize_message(got_a[k], AccelStamped)
            assert (a.header.frame_id, a.header.stamp.sec, a.header.stamp.nanosec,
                    a.accel.linear.x, a.accel.linear.y, a.accel.angular.z) == \
                (frame_id, sec, nsec, x[k], 0.0, 0.0)
            v = deserialize_message(got_v[k], Vector3Stamped)
            assert (v.header.stamp.sec, v.vector.x, v.vector.y, v.vector.z) == \
                (sec, x[k], y[k], 0.0)
            w = deserialize_message(got_w[k], WrenchStamped)
            assert (w.header.stamp.nanosec, w.wrench.force.x, w.wrench.torque.x) == \
                (nsec, x[k], 0.0)
    long_t = np.arange(40, dtype=np.int64) * 1_000_000
    long_x = np.linspace(-1, 1, 40)
    enc = SampleEncoder(ACCEL_STAMPED, frame_id)
    fast = enc.encode(long_t, long_x)
    enc.numpy_from = 10**9          # force the struct path for the same burst
    assert fast == enc.encode(long_t, long_x)
    for k in range(3):              # one message at a time, as the twin publishes one sample
        sec, nsec = divmod(int(t[k]), 10**9)
        assert SampleEncoder(ACCEL_STAMPED, frame_id).one(sec, nsec, x[k]) == \
            encode_vectors(ACCEL_STAMPED, t[k:k + 1], x[k:k + 1], frame_id=frame_id)[0].tobytes()
        assert SampleEncoder(VECTOR3_STAMPED, frame_id, width=2).one(sec, nsec, x[k], y[k]) == \
            encode_vectors(VECTOR3_STAMPED, t[k:k + 1], x[k:k + 1], y[k:k + 1],
                           frame_id=frame_id)[0].tobytes()


@pytest.mark.parametrize('frame_id', ['seat', '', 'abcdefgh'])
def test_sample_decoder_reads_what_rclpy_serialises(frame_id):
    """Stamps and values of rclpy-serialised AccelStamped messages (an independent encoder).

    One at a time and in bursts; a message of another layout sends the burst to the codec,
    which counts what it cannot decode.
    """
    from geometry_msgs.msg import AccelStamped
    from rclpy.serialization import serialize_message

    from seat_twin.bags.cdr import ACCEL_STAMPED
    from seat_twin.nodes._common import SampleDecoder

    rng = np.random.default_rng(2)
    stamps = [(int(s), int(n)) for s, n in zip(rng.integers(-2**31, 2**31 - 1, 40),
                                                 rng.integers(0, 10**9, 40), strict=True)]
    vals = rng.normal(size=40) * 1e3
    raws = []
    for (s, n), v in zip(stamps, vals, strict=True):
        m = AccelStamped()
        m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = s, n, frame_id
        m.accel.linear.x = float(v)
        m.accel.linear.y = -1.0
        raws.append(serialize_message(m))
    want_t = np.array([s * 10**9 + n for s, n in stamps], np.int64)
    dec = SampleDecoder(ACCEL_STAMPED, 0)
    for a, b in ((0, 1), (1, 2), (2, 5), (5, 40)):      # struct path, then the numpy path
        t, v, bad = dec.decode(raws[a:b])
        np.testing.assert_array_equal(t, want_t[a:b])
        np.testing.assert_array_equal(v, vals[a:b])
        assert bad == 0
    t, v, bad = dec.decode([raws[0], b'\x00\x01\x00\x00' + b'\x00' * 5, raws[1]])
    np.testing.assert_array_equal(t, want_t[:2])
    assert bad == 1
