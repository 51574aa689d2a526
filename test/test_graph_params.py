"""A parameter change in the running graph (separate processes, real DDS).

While an 80 s bag replays at 2x, ``seat-twin param set twin suspension.stiffness 3400`` (the
paper's proposed stiffness) is sent mid-run. (80 s, not 40: the four ``param`` calls are each
a process that starts rclpy; on a loaded 2-core machine they and the constraints node's next
status outlasted the 20 s of wall time a 40 s bag gives, and the graph ended first.)
Checked on the recorded ``/twin/block``: the change takes effect from one sample k on (its
``param_version`` channel switches exactly once), the recorded outputs equal an offline
stepper fed the same samples with ``set_params`` at k, and they differ from the unchanged
twin after k. The constraints node's verdict follows the change. Invalid values (out of
range; a non-physical cross-parameter combination) are rejected with their reason and the
graph keeps running without losing a sample.
"""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip('rclpy')

from graph_helpers import Listener, Proc, last_json, launch_cmd, make_bag, seat_twin  # noqa: E402

RATE = 2.0
DURATION_S = 80.0


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp('graph_params')
    bag = d / 'ride'
    t, x = make_bag(bag, DURATION_S, seed=5)
    out = d / 'out'
    lis = Listener('params_test')
    calls = {}
    try:
        with Proc(launch_cmd('--bag', bag, '--rate', RATE, '--record', out, '--json',
                             '--log-dir', d / 'logs'), timeout=150) as p:
            lis.wait_for(lambda: lis.get('twin: input', 'samples_out', 0) >= 3000, 90,
                         'twin integrating', procs=[p])
            calls['set'] = seat_twin('param', 'set', 'twin', 'suspension.stiffness', '3400',
                                     timeout=30)
            calls['range'] = seat_twin('param', 'set', 'twin', 'suspension.stiffness', '-1',
                                       timeout=30)
            calls['cross'] = seat_twin('param', 'set', 'twin', 'body.k2', '0', timeout=30)
            calls['get'] = seat_twin('param', 'get', 'twin', 'suspension.stiffness', timeout=30)
            n_after_reject = lis.get('twin: input', 'samples_out', 0)
            lis.wait_for(lambda: lis.get('constraints: summary', 'suspension.stiffness')
                         == 3400.0, 30, 'constraints node following the twin', procs=[p])
            lis.wait_for(lambda: lis.get('twin: input', 'samples_out', 0) > n_after_reject + 500,
                         30, 'twin still integrating after the rejected values', procs=[p])
            calls['running'] = p.alive()
            rc, stdout, stderr = p.finish()
    finally:
        lis.close()
    assert rc == 0, f'launch failed ({rc}):\n{stdout}\n{stderr}'
    return {'t': t, 'x': x, 'out': out, 'res': last_json(stdout, stderr, rc), 'calls': calls}


def test_set_accepted_and_read_back(run):
    c = run['calls']
    assert c['set'].returncode == 0, c['set'].stderr
    assert c['get'].stdout.strip() == '3400.0'


def test_invalid_values_rejected_with_reason_graph_keeps_running(run):
    c = run['calls']
    assert c['range'].returncode == 1
    assert 'suspension.stiffness' in c['range'].stderr and 'range' in c['range'].stderr
    assert c['cross'].returncode == 1
    assert 'body.k2' in c['cross'].stderr and 'does not hold the upper body' in c['cross'].stderr
    assert c['running']
    g = run['res']['graph']
    assert g['samples_lost'] == 0 and g['samples_evaluated'] == len(run['t'])


def test_change_takes_effect_from_the_next_sample(run):
    from seat_twin.graph.recording import read_blocks
    from seat_twin.model.params import TwinParams
    from seat_twin.model.stepper import TwinStepper

    blk = read_blocks(run['out'], '/twin/block')
    np.testing.assert_array_equal(blk.stamp_ns, run['t'])
    ver = blk.channels['param_version']
    switches = np.flatnonzero(np.diff(ver) != 0)
    assert switches.size == 1 and ver[0] == 0 and ver[-1] == 1, np.unique(ver)
    k = int(switches[0]) + 1
    assert 1000 < k < len(ver) - 1000, k
    x = run['x']
    st = TwinStepper(TwinParams(), 500.0)
    before = st.step(x[:k])
    st.set_params(TwinParams().replace(**{'suspension.stiffness': 3400.0}))
    after = st.step(x[k:])
    for ch, a, b in (('travel', before.travel, after.travel),
                     ('lower_body_accel', before.lower_body_accel, after.lower_body_accel)):
        np.testing.assert_allclose(blk.channels[ch], np.concatenate([a, b]), rtol=0, atol=1e-12,
                                   err_msg=ch)
    unchanged = TwinStepper(TwinParams(), 500.0).step(x)
    np.testing.assert_array_equal(blk.channels['travel'][:k], unchanged.travel[:k])
    diff = np.abs(blk.channels['travel'][k:] - unchanged.travel[k:])
    scale = np.abs(unchanged.travel).max()
    # sample k differs by one sample interval integrated with the new stiffness (state kept,
    # no jump); afterwards the outputs are visibly those of the softer suspension
    assert diff[0] < 0.01 * scale and diff.max() > 0.05 * scale, (diff[0], diff.max(), scale)


def test_constraints_verdict_follows_the_change(run):
    from seat_twin.graph.recording import read_statuses

    st = read_statuses(run['out'])
    summ = [v for _t, n, v in st if n == 'constraints: summary']
    stiff = [float(v['suspension.stiffness']) for v in summ]
    assert stiff[0] == 10000.0 and stiff[-1] == 3400.0
    name = 'constraints: (2) lumbar upper-body transmissibility'
    rows = [v for _t, n, v in st if n == name]
    assert rows[0]['verdict'] == 'ERROR' and rows[-1]['verdict'] == 'OK'
    assert float(rows[-1]['value']) < float(rows[0]['value'])
    assert run['res']['graph']['constraints']['frequency_source'] == 'estimated'
