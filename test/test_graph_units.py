"""ROS-free pieces of the graph: input guard, online estimates, evaluation, launcher commands."""
from __future__ import annotations

import math

import numpy as np
import pytest

from seat_twin.errors import ParameterError
from seat_twin.graph.guard import InputGuard, clean_series

P = 2_000_000  # 500 Hz in ns


def _t(n, start=10**18):
    return start + np.arange(n, dtype=np.int64) * P


# ------------------------------------------------------------------ guard
def test_guard_clean_stream_passes_unchanged_in_any_chunking():
    t, x = _t(1000), np.sin(np.arange(1000) * 0.01)
    segs, g = clean_series(t, x)
    assert g.fs_hz == 500.0 and len(segs) == 1
    np.testing.assert_array_equal(segs[0].values, x)
    guard = InputGuard()
    parts = [guard.push(t[i:i + 7], x[i:i + 7]) for i in range(0, 1000, 7)]
    vals = np.concatenate([s.values for p in parts for s in p])
    np.testing.assert_array_equal(vals, x)
    assert guard.counters.samples_out == 1000


def test_guard_holds_nan_and_counts():
    t, x = _t(100), np.arange(100, dtype=float)
    x[10:13] = np.nan
    x[50] = np.inf
    segs, g = clean_series(t, x, fs_hz=500.0)
    v = np.concatenate([s.values for s in segs])
    assert v.size == 100 and np.all(np.isfinite(v))
    assert list(v[10:13]) == [9.0, 9.0, 9.0] and v[50] == 49.0
    assert g.counters.nonfinite == 4 and g.counters.held == 4
    np.testing.assert_array_equal(np.flatnonzero(segs[0].held), [10, 11, 12, 50])


def test_guard_skip_policy_and_leading_nan():
    t, x = _t(10), np.ones(10)
    x[0] = np.nan
    segs, g = clean_series(t, x, fs_hz=500.0, nan_policy='skip')
    assert len(segs[0]) == 9 and g.counters.skipped == 1
    segs, g = clean_series(t, x, fs_hz=500.0)
    assert segs[0].values[0] == 0.0  # nothing to hold yet: zero


def test_guard_gap_backwards_restart():
    t = np.concatenate([_t(100), _t(100, start=10**18 + 100 * P + 2 * 10**9)])  # 2 s missing
    t = np.concatenate([t, t[-3:-1]])                        # two stamps going back a little
    t = np.concatenate([t, _t(50)])                          # restart from the beginning
    x = np.zeros(t.size)
    segs, g = clean_series(t, x, fs_hz=500.0)
    c = g.counters
    assert c.gaps == 1 and c.gap_s == pytest.approx(2.0, abs=1e-9)
    assert c.backwards == 2 and c.restarts == 1
    assert [s.restart for s in segs] == [False, True] and len(segs[1]) == 50
    assert c.samples_out == 250


def test_guard_rejects_bad_settings():
    with pytest.raises(ParameterError, match='nan_policy'):
        InputGuard(nan_policy='zero')
    with pytest.raises(ParameterError, match='gap_factor'):
        InputGuard(gap_factor=1.0)


# ------------------------------------------------------------------ online estimates
@pytest.mark.parametrize('f0', [1.6, 1.53, 1.67])
def test_excitation_estimator_finds_frequency_and_rms(f0):
    """Estimate 1.6 Hz (on a 0.2 Hz Welch bin) and frequencies between bins.

    Between bins the frequency comes from a parabola through the log-PSD: measured 0.0030 Hz
    off at 1.53 and 1.67 Hz (0 on the bin). rms over a 20 s window that holds no whole number
    of periods: the sine's mean square is off by up to 1 / (4 pi f T), i.e. 1.3e-3 in rms at
    1.53 Hz; measured 9.4e-4 (0 on the bin).
    """
    from seat_twin.graph.online import ExcitationEstimator

    fs = 500.0
    n = int(30 * fs)
    t = np.arange(n) / fs
    x = 1.5 * np.sin(2 * np.pi * f0 * t) + 0.2 * np.sin(2 * np.pi * 7 * t)
    est = ExcitationEstimator(fs, window_s=20.0, segment_s=5.0)
    assert math.isnan(est.estimate().freq_hz)
    for i in range(0, n, 50):
        est.push(x[i:i + 50])
    e = est.estimate()
    assert e.freq_hz == pytest.approx(f0, abs=0.01)
    assert e.accel_rms == pytest.approx(math.sqrt(1.5**2 / 2 + 0.2**2 / 2), rel=3e-3)
    assert e.window_s == pytest.approx(20.0)


def test_end_stop_counter_counts_entries_once():
    from seat_twin.graph.online import EndStopCounter

    c = EndStopCounter(0.013)
    z = np.array([0, 0.012, 0.013, 0.014, 0.013, 0.01, 0.02, 0, -0.013, -0.02, 0])
    c.push(z[:5])
    c.push(z[5:])
    assert (c.forward, c.backward, c.hits) == (2, 1, 3)


# ------------------------------------------------------------------ evaluation
def test_evaluation_equals_whole_record_seat_factors_in_any_chunking():
    from seat_twin.graph.evaluation import evaluate_record
    from seat_twin.iso2631.seat import seat_factors

    rng = np.random.default_rng(2)
    n = 6000
    b = rng.standard_normal(n)
    s = 0.7 * b + 0.2 * rng.standard_normal(n)
    k = 0.4 * b
    ref = seat_factors(b, s, 500.0, back=k)
    for chunk in (None, 1, 37, 500):
        ev = evaluate_record(500.0, b, s, k, chunk=chunk).summary()
        # the same filters and sums in another order: round-off, measured <= 1.6e-15
        assert ev['SEAT1'] == pytest.approx(ref.SEAT1, rel=1e-13)
        assert ev['SEAT2'] == pytest.approx(ref.SEAT2, rel=1e-13)
        assert ev['SEAT_vdv'] == pytest.approx(ref.SEAT_vdv, rel=1e-13)
        assert ev['seat']['vdv_wd'] == pytest.approx(ref.seat_vdv_wd, rel=1e-13)
        # exposure defaults to the duration evaluated (12 s here): A(8) = 1.4 aw sqrt(T / 8 h)
        assert ev['exposure_s'] == pytest.approx(n / 500.0)
        assert ev['a8'] == pytest.approx(1.4 * ref.seat_aw_wd * (n / 500.0 / 28800) ** 0.5,
                                         rel=1e-13)
        assert ev['a8_axis'] == 'x'
    ev = evaluate_record(500.0, b, s, k, exposure_s=8 * 3600.0).summary()
    assert ev['a8'] == pytest.approx(1.4 * ref.seat_aw_wd, rel=1e-13)  # 8 h stated


def test_simulate_cli_matches_seat_cli_on_its_own_output(tmp_path):
    import json
    import subprocess
    import sys

    from graph_helpers import make_bag

    bag = tmp_path / 'ride'
    make_bag(bag, 8.0)
    run = lambda *a: subprocess.run([sys.executable, '-m', 'seat_twin.cli.main', *map(str, a)],  # noqa: E731
                                    capture_output=True, text=True, timeout=120)
    sim = run('simulate', '--bag', bag, '--json', '--out', tmp_path / 'out',
              '-p', 'suspension.stiffness=3400')
    assert sim.returncode == 0, sim.stderr
    a = json.loads(sim.stdout)
    assert set(a) == {'SEAT1', 'SEAT2', 'SEAT_vdv', 'base', 'seat', 'back', 'samples_in',
                      'samples_integrated', 'samples_lost', 'fs_hz', 'fs_source', 'fs_updates',
                      'duration_s', 'input'}
    # 8 s at 500 Hz on an exact 2 ms grid: every sample, nothing lost, the rate exactly
    assert (a['samples_in'], a['samples_integrated'], a['samples_lost']) == (4000, 4000, 0)
    assert (a['fs_hz'], a['fs_source']) == (500.0, 'estimated')
    seat = run('seat', '--bag', tmp_path / 'out', '--base-topic', '/excitation', '--seat-topic',
               '/twin/lower_body_accel', '--back-topic', '/twin/upper_body_accel', '--json')
    assert seat.returncode == 0, seat.stderr
    b = json.loads(seat.stdout)
    print('\nsimulate vs seat on its output: ' + ', '.join(
        f'{k} {abs(a[k] / b[k] - 1):.1e}' for k in ('SEAT1', 'SEAT2', 'SEAT_vdv')))
    for key in ('SEAT1', 'SEAT2', 'SEAT_vdv'):          # round-off: measured <= 5.6e-16
        assert a[key] == pytest.approx(b[key], rel=1e-13)
    bad = run('simulate', '--bag', bag, '-p', 'suspension.stifness=1')
    assert bad.returncode == 2 and 'suspension.stifness' in bad.stderr


# ------------------------------------------------------------------ launcher / CLI helpers
def test_launcher_commands_and_double_literals():
    from seat_twin.launch.launcher import GraphLauncher, LaunchOptions, _float_arg

    assert _float_arg(20) == '20.0' and _float_arg(0.5) == '0.5'
    cmds = GraphLauncher(LaunchOptions(rate=20)).commands()
    assert set(cmds) == {'twin', 'seat', 'constraints', 'excitation'}
    exc = ' '.join(cmds['excitation'])
    assert 'rate:=20.0' in exc and 'publish_samples:=false' in exc
    assert '--params-file' in cmds['twin'] and 'publish_samples:=false' in ' '.join(cmds['twin'])
    rig = GraphLauncher(LaunchOptions(rig=True)).commands()
    assert 'excitation' not in rig
    assert 'excitation:=/rig/floor_accel' in ' '.join(rig['twin'])
    assert "sources:=['twin','rig']" in ' '.join(rig['seat'])


def test_launcher_rejects_bad_input_before_starting(tmp_path):
    from seat_twin.launch.launcher import GraphError, GraphLauncher, LaunchOptions

    with pytest.raises(GraphError, match='--rate'):
        GraphLauncher(LaunchOptions(rate=0))
    with pytest.raises(GraphError, match='does not exist'):
        GraphLauncher(LaunchOptions(bag=str(tmp_path / 'nope')))
    bad = tmp_path / 'p.yaml'
    bad.write_text('twin:\n  ros__parameters:\n    suspension:\n      stiffness: -3.0\n')
    with pytest.raises(ParameterError, match='suspension.stiffness'):
        GraphLauncher(LaunchOptions(params=str(bad)))


def test_launcher_keeps_its_result_when_stopping_fails(monkeypatch, tmp_path):
    """Ctrl-C at start-up, then the stop and the close both raise: the result still comes back.

    The error of the stop is the result's error (exit code 2), the close's a warning: a
    failure while shutting down must not lose the counts and SEAT values of the run.
    """
    from seat_twin.launch import launcher as L

    class FakeWatcher:
        def __init__(self, ns):
            self.closed = False

        def close(self):
            raise RuntimeError('handle still in use')

    monkeypatch.setattr(L, 'Watcher', FakeWatcher)
    g = L.GraphLauncher(L.LaunchOptions(rig=True, log_dir=str(tmp_path)))
    monkeypatch.setattr(g, '_spawn', lambda name, cmd: None)

    def ctrl_c(cmds):
        raise KeyboardInterrupt

    def stop():
        raise OSError('no such process')

    seen = {}

    def result(interrupted, wall_s):
        seen['interrupted'] = interrupted
        return {'graph': {'warnings': [], 'error': g.error}}

    monkeypatch.setattr(g, '_connect', ctrl_c)
    monkeypatch.setattr(g, 'stop', stop)
    monkeypatch.setattr(g, '_result', result)
    res = g.run()
    assert seen == {'interrupted': True}
    assert res['graph']['error'] == 'stopping the graph failed: OSError: no such process'
    assert res['graph']['warnings'] == ["the launcher's own node did not close cleanly: "
                                        'RuntimeError: handle still in use']


def test_param_value_conversion():
    from rcl_interfaces.msg import ParameterType as T

    from seat_twin.launch.params import convert

    assert convert('3400', T.PARAMETER_DOUBLE, 'x') == 3400.0
    assert convert('true', T.PARAMETER_BOOL, 'x') is True
    assert convert('[twin, rig]', T.PARAMETER_STRING_ARRAY, 'x') == ['twin', 'rig']
    with pytest.raises(ParameterError, match='suspension.stiffness'):
        convert('soft', T.PARAMETER_DOUBLE, 'suspension.stiffness')


def test_monitor_render():
    from seat_twin.cli.monitor import directive_verdict, render

    assert directive_verdict(0.3).startswith('below') and 'LIMIT' in directive_verdict(1.2)
    text = render({'seat: twin': {'samples': '100', 'SEAT1': '1.2', 'SEAT2': '1.1',
                                  'SEAT_vdv': '1.3', 'a8': '0.7', 'seat/aw_wd': '0.5',
                                  'seat/x/aw': '0.5', 'a8_axis': 'x', 'exposure_s': '36.0'},
                   'constraints: summary': {'verdict': 'OK', 'frequency_hz': '1.6',
                                            'end_stop_hits': '2'},
                   'constraints: (3) off suspension travel amplitude':
                       {'value': '0.01', 'limit': '0.013', 'unit': 'm', 'verdict': 'OK',
                        'normalised_margin': '0.2'}})
    assert '1.2000' in text and 'above action 0.5' in text and 'end-stop hits 2' in text
    # A(8) is never shown without its axis and the exposure it assumes
    assert 'A(8) 0.700 m/s^2 (axis x, T = 36 s (the data so far))' in text
    assert '(3) off suspension travel amplitude' in text


def test_cdr_of_the_per_sample_outputs_decodes_as_ros_messages():
    # the one codec (seat_twin.bags.cdr) against rclpy's own (de)serialiser
    pytest.importorskip('rclpy')
    from geometry_msgs.msg import AccelStamped, Vector3Stamped, WrenchStamped
    from rclpy.serialization import deserialize_message, serialize_message

    from seat_twin.bags.cdr import (
        ACCEL_STAMPED,
        VECTOR3_STAMPED,
        WRENCH_STAMPED,
        decode_stream,
        encode,
        encode_vectors,
    )

    for fid in ('seat', '', 'floor_x', 'abcdefgh'):
        raw = encode(ACCEL_STAMPED, [12 * 10**9 + 345], [[1.5, 0, 0, 0, 0, -2.0]], fid)
        m = deserialize_message(raw[0].tobytes(), AccelStamped)
        assert (m.header.frame_id, m.header.stamp.sec, m.header.stamp.nanosec,
                m.accel.linear.x, m.accel.angular.z) == (fid, 12, 345, 1.5, -2.0)
        raw = encode_vectors(VECTOR3_STAMPED, [5], [3.0], [4.0], frame_id=fid)
        v = deserialize_message(raw[0].tobytes(), Vector3Stamped)
        assert (v.vector.x, v.vector.y, v.header.stamp.nanosec) == (3.0, 4.0, 5)
        raw = encode(WRENCH_STAMPED, [0], [[7.0, 0, 0, 0, 0, 1.0]], fid)
        w = deserialize_message(raw[0].tobytes(), WrenchStamped)
        assert (w.wrench.force.x, w.wrench.torque.z) == (7.0, 1.0)
        ref = AccelStamped()
        ref.header.frame_id = fid
        ref.header.stamp.sec, ref.header.stamp.nanosec = 7, 9
        ref.accel.linear.x = -0.25
        t, x, bad = decode_stream([serialize_message(ref)] * 2, ACCEL_STAMPED, 0)
        assert t.tolist() == [7 * 10**9 + 9] * 2 and x.tolist() == [-0.25] * 2 and bad == 0
    # a truncated message among good ones is counted, the good ones kept
    good = serialize_message(ref)
    t, x, bad = decode_stream([good, b'\x00\x01\x00\x00', good], ACCEL_STAMPED, 0)
    assert bad == 1 and t.size == 2


def test_twin_params_from_graph_style_file(tmp_path):
    from seat_twin.graph.config import TWIN_NODE_SETTINGS, twin_params_from_file
    from seat_twin.model.params import ROS_NODE_SETTINGS, RUN_NODE_SETTINGS
    from seat_twin.resources import config_path

    p = twin_params_from_file(config_path('twin_proposed'))
    assert p.suspension_stiffness == 3400.0
    f = tmp_path / 'all.yaml'
    f.write_text('twin:\n  ros__parameters:\n    input: block\n    block_size: 20\n'
                 '    suspension:\n      stiffness: 5000.0\nseat:\n  ros__parameters:\n'
                 "    sources: ['twin']\n")
    assert twin_params_from_file(f).suspension_stiffness == 5000.0
    assert twin_params_from_file(f, **{'suspension.stiffness': 1.0}).suspension_stiffness == 1.0
    f.write_text('twin:\n  ros__parameters:\n    suspension:\n      stifness: 5000.0\n')
    with pytest.raises(ParameterError, match='stifness'):
        twin_params_from_file(f)
    import re
    src = (config_path('graph').parent.parent / 'seat_twin' / 'nodes' / 'twin.py').read_text()
    declared = set(re.findall(r"\bp\('([a-z_]+)'", src))
    # executor: declared for every node by nodes._common.run_node
    assert declared == set(TWIN_NODE_SETTINGS) - set(ROS_NODE_SETTINGS) - set(RUN_NODE_SETTINGS)
