"""The graph survives NaN bursts, a 2 s gap and a restarted excitation node (rig wiring).

``seat-twin launch --rig`` runs twin, seat (sources twin and rig) and constraints as processes.
The test plays a rig: it publishes ``/rig/floor_accel``, ``/rig/seat_accel`` and
``/rig/backrest_accel`` at 500 Hz in real time with two NaN bursts in the floor channel, then
pauses 2 s (the stamps jump by 2 s as well). Then an excitation node process replays a bag onto
``/rig/floor_accel``; it is interrupted half-way and started again (stamps go back twice). At
the end the launcher gets Ctrl-C (SIGINT) and must stop every node cleanly and print its
summary. The twin must have counted every anomaly, never stopped, and fed the stepper only
finite samples.
"""
from __future__ import annotations

import time

import numpy as np
import pytest

pytest.importorskip('rclpy')

from graph_helpers import FS, Listener, Proc, last_json, launch_cmd, make_bag, node_cmd, ride  # noqa: E402

NAN_BURSTS = [(300, 320), (800, 805)]   # [start, end) sample indices in the floor channel
N1, N2 = 1500, 1000                     # samples before and after the 2 s gap


def _publish(lis, pubs, t0_ns: int, x: np.ndarray, chunk: int = 10) -> None:
    """Publish x (floor), 0.8 x (seat), 0.5 x (back) at FS in real time."""
    from geometry_msgs.msg import AccelStamped

    period_ns = int(1e9 / FS)
    start = time.monotonic()
    for i in range(0, x.size, chunk):
        for k in range(i, min(i + chunk, x.size)):
            t = t0_ns + k * period_ns
            for pub, gain in pubs:
                m = AccelStamped()
                m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
                m.header.frame_id = 'rig'
                v = x[k] if gain == 1.0 else (0.0 if not np.isfinite(x[k]) else gain * x[k])
                m.accel.linear.x = float(v)
                pub.publish(m)
        lis.ex.spin_once(timeout_sec=0.0)
        due = start + (i + chunk) / FS
        while time.monotonic() < due:
            lis.ex.spin_once(timeout_sec=max(0.0, due - time.monotonic()))


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    from geometry_msgs.msg import AccelStamped

    d = tmp_path_factory.mktemp('graph_robust')
    bag = d / 'ride'
    make_bag(bag, 6.0, seed=9)
    out = d / 'out'
    lis = Listener('robust_test')
    info = {}
    try:
        qos = 1000
        floor = lis.node.create_publisher(AccelStamped, '/rig/floor_accel', qos)
        seat = lis.node.create_publisher(AccelStamped, '/rig/seat_accel', qos)
        back = lis.node.create_publisher(AccelStamped, '/rig/backrest_accel', qos)
        pubs = [(floor, 1.0), (seat, 0.8), (back, 0.5)]
        with Proc(launch_cmd('--rig', '--record', out, '--json', '--log-dir', d / 'logs',
                             '--topics', '/twin/block,/diagnostics'), timeout=170) as p:
            lis.wait_for(lambda: lis.get('twin: input', 'block_subscribers', 0) >= 3
                         and floor.get_subscription_count() >= 2
                         and seat.get_subscription_count() >= 1
                         and back.get_subscription_count() >= 1, 90, 'rig graph up', procs=[p])
            lis.spin(1.0)
            x = ride(N1 + N2, seed=11)
            for a, b in NAN_BURSTS:
                x[a:b] = np.nan
            t1 = time.time_ns()
            _publish(lis, pubs, t1, x[:N1])
            lis.spin(2.0)                                        # 2 s without data ...
            _publish(lis, pubs, t1 + int((N1 / FS + 2.0) * 1e9), x[N1:])  # ... and in stamps
            lis.wait_for(lambda: lis.get('twin: input', 'samples_in', 0) >= N1 + N2, 30,
                         'twin received the rig samples', procs=[p])
            info['after_rig'] = dict(lis.status['twin: input'])
            # excitation node onto the rig floor topic, interrupted half-way, then restarted
            exc_args = ['-p', f'bag_path:={bag}', '-p', 'rate:=2.0', '-p', 'block_size:=0',
                        '-p', 'wait_for_subscribers:=2', '-r', 'excitation:=/rig/floor_accel']
            n0 = lis.get('twin: input', 'samples_in', 0)
            with Proc(node_cmd('excitation', *exc_args), timeout=60, log=d / 'exc1.log') as e1:
                lis.wait_for(lambda: lis.get('twin: input', 'samples_in', 0) >= n0 + 1200, 40,
                             'first excitation run', procs=[p])
                e1.interrupt()
                info['exc1_rc'] = e1.p.wait(timeout=20)
            lis.spin(0.5)
            n1 = lis.get('twin: input', 'samples_in', 0)
            with Proc(node_cmd('excitation', *exc_args, '-p', 'exit_on_done:=true'), timeout=60,
                      log=d / 'exc2.log') as e2:
                info['exc2_rc'] = e2.p.wait(timeout=50)
            lis.wait_for(lambda: lis.get('twin: input', 'samples_in', 0) >= n1 + 3000, 30,
                         'second excitation run integrated', procs=[p])
            lis.spin(1.5)
            info['end'] = dict(lis.status['twin: input'])
            info['seat_rig'] = dict(lis.status.get('seat: rig', {}))
            info['alive_before_ctrl_c'] = p.alive()
            p.interrupt()                                        # Ctrl-C
            rc, stdout, stderr = p.finish(60)
    finally:
        lis.close()
    info.update(rc=rc, res=last_json(stdout, stderr, rc), stderr=stderr, out=out, x=x)
    return info


def test_nan_bursts_held_and_counted(run):
    a = run['after_rig']
    n_nan = sum(b - a_ for a_, b in NAN_BURSTS)
    assert int(a['nonfinite']) == n_nan and int(a['held']) == n_nan
    assert int(a['samples_out']) == N1 + N2
    from seat_twin.graph.recording import read_blocks
    blk = read_blocks(run['out'], '/twin/block')
    for ch in ('floor_accel', 'seat_frame_accel', 'lower_body_accel', 'travel'):
        assert np.all(np.isfinite(blk.channels[ch])), ch
    held = blk.channels['held'][:N1 + N2]
    want = np.zeros(N1 + N2)
    for s, e in NAN_BURSTS:
        want[s:e] = 1
    np.testing.assert_array_equal(held, want)


def test_gap_detected(run):
    a = run['after_rig']
    assert int(a['gaps']) == 1
    # the rig's stamps jump by exactly 2 s (plus one period): a stamp difference, not a
    # timing, so exact up to the float sum
    assert float(a['gap_s']) == pytest.approx(2.0, abs=1e-9)
    # rig mode (launch --rig: loss_from_stamps): the 2 s of missing DAQ stamps are 1000 lost
    # samples, counted and reported, not silent
    assert int(a['missing']) == 1000 and int(a['samples_lost']) == 1000
    assert a['input_topic'] == '/rig/floor_accel' and a['fs_source'] == 'estimated'
    assert float(a['fs_hz']) == FS and int(a['samples_integrated']) == N1 + N2


def test_restarted_excitation_detected_and_integrated(run):
    e = run['end']
    assert run['exc1_rc'] == 0 and run['exc2_rc'] == 0
    assert int(e['restarts']) == 2, e
    assert int(e['samples_out']) >= N1 + N2 + 1200 + 3000
    assert int(e['backwards']) == 0


def test_rig_source_evaluated_side_by_side(run):
    r = run['seat_rig']
    assert int(r['samples']) == N1 + N2
    assert int(r['nonfinite']) == sum(b - a for a, b in NAN_BURSTS)
    assert 0.0 < float(r['SEAT1']) < 2.0
    res = run['res']
    assert 'rig' in res and res['rig']['samples'] == N1 + N2
    assert res['samples'] >= N1 + N2 + 1200 + 3000


def test_ctrl_c_stops_every_node_cleanly(run):
    assert run['alive_before_ctrl_c']
    assert run['rc'] == 130, run['stderr']       # Ctrl-C: 130 (issue 13), summary still printed
    g = run['res']['graph']
    assert g['interrupted'] is True
    for name in ('twin', 'seat', 'constraints'):
        node = g['nodes'][name]
        assert node['returncode'] == 0 and node['stopped_by'] == 'SIGINT', (name, node)
