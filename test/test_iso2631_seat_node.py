"""The seat node evaluates every axis live, with the same core as ``iso evaluate``.

ROS-free part: :class:`seat_twin.graph.evaluation.SourceEvaluator` weights each channel once and
its per-axis values equal the offline :class:`seat_twin.iso2631.evaluator.VibrationEvaluator`.
In-process part (own Context on this run's domain): a rig source on AccelStamped topics with x,
y, z; the published per-axis a_w, a_v, A(8) and exposure are checked against ISO 2631-1 Table 3
weights of sines and the clause 7.2.3 factors.
"""
from __future__ import annotations

import math
import time

import numpy as np
import pytest

FS = 500.0
T0 = 1_136_073_600_000_000_000
# axis -> (amplitude m/s^2, frequency Hz, Table 3 factor): x Wd 2 Hz, y Wd 4 Hz, z Wk 6.3 Hz
SINES = {'x': (1.0, 2.0, 0.890), 'y': (0.6, 4.0, 0.512), 'z': (1.2, 6.3, 1.054)}


def _fade(t, ramp_s=2.0):
    return np.where(t < ramp_s, np.sin(0.5 * np.pi * np.minimum(t, ramp_s) / ramp_s) ** 2, 1.0)


def _signals(duration_s):
    t = np.arange(int(duration_s * FS)) / FS
    sig = {a: amp * np.sin(2 * np.pi * f * t) * _fade(t) for a, (amp, f, _w) in SINES.items()}
    rms = {a: amp / math.sqrt(2) * math.sqrt(np.mean(_fade(t) ** 2))
           for a, (amp, _f, _w) in SINES.items()}
    return sig, rms


def test_source_evaluator_weights_each_channel_once_and_matches_offline():
    from seat_twin.graph.evaluation import SourceEvaluator
    from seat_twin.iso2631.evaluator import VibrationEvaluator

    sig, _ = _signals(30.0)
    base = 2.0 * sig['x']
    ev = SourceEvaluator(FS, with_back=False, seat_axes=('x', 'y', 'z'), exposure_s=3600.0)
    assert ev.channels[('seat', 'wd')] is ev.body.channel('x', 'Wd')   # one filter, shared
    n = sig['x'].size
    for i in range(0, n, 128):
        ev.update(base[i:i + 128], sig['x'][i:i + 128], seat_y=sig['y'][i:i + 128],
                  seat_z=sig['z'][i:i + 128])
    off = VibrationEvaluator(FS, purposes=['health'])
    off.update(sig)
    h = off.result(exposure_s=3600.0).purposes['health']
    v = ev.values()
    for a in 'xyz':
        assert v[f'seat/{a}/aw'] == pytest.approx(h.axes[a].stats.aw, rel=1e-12)
        assert v[f'seat/{a}/mtvv'] == pytest.approx(h.axes[a].stats.mtvv, rel=1e-12)
    assert v['av'] == pytest.approx(h.av, rel=1e-12)
    assert v['a8'] == pytest.approx(h.exposure['a8'], rel=1e-12)
    assert v['SEAT1'] == pytest.approx(0.5, rel=1e-9)
    assert v['exposure_s'] == 3600.0 and ev.dominant_axis() == h.dominant_axis


rclpy = pytest.importorskip('rclpy')


def test_seat_node_publishes_every_seat_axis_av_and_a8_with_its_exposure(ctx):
    from geometry_msgs.msg import AccelStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from std_msgs.msg import Float64

    from seat_twin.nodes.seat import SeatNode

    seat = SeatNode(context=ctx, parameter_overrides=[
        Parameter('sources', value=['rig']), Parameter('rig.back_topic', value=''),
        Parameter('rig.sample_rate_hz', value=FS), Parameter('exposure_hours', value=6.0),
        Parameter('publish_period_s', value=0.05)])
    drv = rclpy.create_node('seat_axes_driver', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(seat)
    ex.add_node(drv)
    got: dict[str, float] = {}
    keys = ['a8', 'av', 'exposure_s'] + [f'seat/{a}/{m}' for a in 'xyz'
                                          for m in ('aw', 'mtvv', 'vdv')]
    for k in keys:
        drv.create_subscription(Float64, f'seat/rig/{k}',
                                lambda m, k=k: got.__setitem__(k, m.data), 100)
    pubs = {k: drv.create_publisher(AccelStamped, f'/rig/{k}', 1000)
            for k in ('floor_accel', 'seat_accel')}
    try:
        end = time.monotonic() + 10
        while time.monotonic() < end and not all(p.get_subscription_count() for p in
                                                  pubs.values()):
            ex.spin_once(timeout_sec=0.02)
        sig, rms = _signals(20.0)
        n = sig['x'].size
        for i in range(n):
            t = T0 + i * 2_000_000
            for k, xyz in (('floor_accel', (2 * sig['x'][i], 0.0, 0.0)),
                           ('seat_accel', (sig['x'][i], sig['y'][i], sig['z'][i]))):
                m = AccelStamped()
                m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
                m.accel.linear.x, m.accel.linear.y, m.accel.linear.z = map(float, xyz)
                pubs[k].publish(m)
            if i % 50 == 49:             # let the node take them (queue depth bounded)
                for _ in range(3):
                    ex.spin_once(timeout_sec=0.0)
        end = time.monotonic() + 20
        while time.monotonic() < end and seat.sources['rig'].samples < n:
            ex.spin_once(timeout_sec=0.02)
        assert seat.sources['rig'].samples == n
        end = time.monotonic() + 5
        while time.monotonic() < end and got.get('exposure_s') != 6 * 3600.0:
            ex.spin_once(timeout_sec=0.02)
        for _ in range(20):
            ex.spin_once(timeout_sec=0.02)
        k_axis = {'x': 1.4, 'y': 1.4, 'z': 1.0}
        kaw = {}
        for a, (_amp, _f, w) in SINES.items():
            assert got[f'seat/{a}/aw'] == pytest.approx(w * rms[a], rel=5e-3), a
            kaw[a] = k_axis[a] * w * rms[a]
        assert got['av'] == pytest.approx(math.sqrt(sum(v * v for v in kaw.values())), rel=5e-3)
        assert got['exposure_s'] == 6 * 3600.0
        assert got['a8'] == pytest.approx(max(kaw.values()) * math.sqrt(6 / 8), rel=5e-3)
        diag = {kv.key: kv.value for kv in seat.diagnostics_statuses()[0].values}
        assert diag['a8_axis'] == max(kaw, key=kaw.get) and diag['exposure_source'] == 'stated'
        assert diag['seat_axes'] == 'xyz'
    finally:
        ex.shutdown()
        seat.destroy_node()
        drv.destroy_node()
