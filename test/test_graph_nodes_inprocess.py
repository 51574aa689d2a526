"""The graph's nodes in-process (own Context on this run's domain, spin_once).

Parameters the ROS way, block in / block out, NaN handling, the seat and constraints nodes on
the twin's blocks.
"""
from __future__ import annotations

import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from seat_twin.graph.blocks import Block, unpack  # noqa: E402
from seat_twin.model.params import PARAMETERS, TwinParams  # noqa: E402
from seat_twin.nodes._common import block_message as pack  # noqa: E402

T0 = 1_136_073_600_000_000_000


def _spin(ex, cond, timeout=10.0):
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    return cond()


def test_twin_parameters_from_the_table(ctx):
    from seat_twin.nodes.twin import TwinNode

    node = TwinNode(context=ctx)
    try:
        for name, spec in PARAMETERS.items():
            assert node.get_parameter(name).value == spec.default
            d = node.describe_parameter(name)
            assert spec.description in d.description
            if spec.kind is float:
                r = d.floating_point_range[0]
                assert (r.from_value, r.to_value) == (spec.low, spec.high)
                assert spec.unit in d.description
        ok = node.set_parameters([Parameter('suspension.stiffness', value=3400.0)])[0]
        assert ok.successful and node.params.suspension_stiffness == 3400.0
        assert node.param_version == 1
        out = node.set_parameters([Parameter('suspension.stiffness', value=-1.0)])[0]
        assert not out.successful and 'suspension.stiffness' in out.reason
        cross = node.set_parameters([Parameter('body.k2', value=0.0)])[0]
        assert not cross.successful and 'body.k2' in cross.reason
        choice = node.set_parameters([Parameter('posture.backrest', value='upright')])[0]
        assert not choice.successful and 'posture.backrest' in choice.reason
        assert node.params.suspension_stiffness == 3400.0 and node.params.body_k2 == 50.0
        assert node.param_version == 1
        # an integer for a double parameter is taken as its double (issue 14), not rejected
        typ = node.set_parameters([Parameter('suspension.stiffness', value=5000)])[0]
        assert typ.successful, typ.reason
        got = node.get_parameter('suspension.stiffness')
        assert got.type_ == Parameter.Type.DOUBLE and got.value == 5000.0
        assert node.params.suspension_stiffness == 5000.0 and node.param_version == 2
        # a set the stepper cannot integrate stably is rejected with the reason, node unchanged
        light = node.set_parameters([Parameter('seat.mass', value=0.1)])[0]
        assert not light.successful and 'not integrable' in light.reason
        assert 'seat.mass' in light.reason
        assert node.params.seat_mass == 15.0 and node.param_version == 2
        ro = node.set_parameters([Parameter('input', value='sample')])[0]
        assert not ro.successful
    finally:
        node.destroy_node()


def test_twin_block_in_block_out_with_nan_and_seat_constraints(ctx):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    from seat_twin.model.stepper import simulate
    from seat_twin.nodes.constraints import ConstraintsNode
    from seat_twin.nodes.seat import SeatNode
    from seat_twin.nodes.twin import TwinNode

    twin, seat, cons = TwinNode(context=ctx), SeatNode(context=ctx), ConstraintsNode(context=ctx)
    drv = rclpy.create_node('inproc_driver', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    for n in (twin, seat, cons, drv):
        ex.add_node(n)
    try:
        pub = drv.create_publisher(Float64MultiArray, 'excitation/block', 100)
        got = []
        drv.create_subscription(Float64MultiArray, 'twin/block', lambda m: got.append(unpack(m)),
                                QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE,
                                           durability=DurabilityPolicy.TRANSIENT_LOCAL))
        assert _spin(ex, lambda: pub.get_subscription_count() >= 1
                     and twin.block_pub.get_subscription_count() >= 3)
        n = 3000
        x = 1.2 * np.sin(2 * np.pi * 1.6 * np.arange(n) / 500.0)
        x[100:110] = np.nan
        t = T0 + np.arange(n, dtype=np.int64) * 2_000_000
        for i in range(0, n, 50):
            pub.publish(pack(Block(t[i:i + 50], {'accel_x': x[i:i + 50]})))
            ex.spin_once(timeout_sec=0.0)
        assert _spin(ex, lambda: sum(len(b) for b in got) >= n
                     and seat.sources['twin'].samples >= n)
        stamps = np.concatenate([b.stamp_ns for b in got])
        np.testing.assert_array_equal(stamps, t)
        floor = np.concatenate([b.channels['floor_accel'] for b in got])
        xh = x.copy()
        xh[100:110] = x[99]
        np.testing.assert_array_equal(floor, xh)
        ref = simulate(TwinParams(), xh, 500.0)
        lower = np.concatenate([b.channels['lower_body_accel'] for b in got])
        np.testing.assert_array_equal(lower, ref.lower_body_accel)   # measured: bit for bit
        g = twin.guard.counters
        assert (g.nonfinite, g.held) == (10, 10)
        vals = seat.sources['twin'].evaluator.values()
        assert np.isfinite(vals['SEAT1']) and np.isfinite(vals['SEAT2'])
        _spin(ex, lambda: cons.params_known, timeout=5.0)
        statuses = {s.name: s for s in cons.diagnostics_statuses()}
        summ = {kv.key: kv.value for kv in statuses['constraints: summary'].values}
        assert summ['frequency_source'] == 'estimated'
        # 1.6 Hz on a Welch bin: measured 6e-7 Hz off; 0.01 Hz is the estimator's bound
        # between bins (test_graph_units.py)
        assert abs(float(summ['frequency_hz']) - 1.6) < 0.01
        assert len(statuses) == 13   # summary + 4 constraints x 3 postures
    finally:
        ex.shutdown()
        for n in (twin, seat, cons, drv):
            n.destroy_node()


def test_twin_keeps_running_on_an_unusable_sample_rate(ctx):
    from std_msgs.msg import Float64MultiArray

    from seat_twin.nodes.twin import TwinNode

    twin = TwinNode(context=ctx)
    try:
        t = T0 + np.arange(100, dtype=np.int64) * 10_000_000      # 100 Hz: below the stepper's
        twin._on_block(pack(Block(t, {'accel_x': np.zeros(100)})))
        assert twin.unusable == 100 and '100 Hz' in twin.last_error
        st = {s.name: s for s in twin.diagnostics_statuses()}['twin: input']
        assert st.level == bytes([2]) and 'cannot be integrated' in st.message
        assert isinstance(pack(Block(t, {})), Float64MultiArray)
    finally:
        twin.destroy_node()
