"""Bag in -> graph (separate processes, real DDS) -> recorded bag out, against the offline twin.

``seat-twin launch --bag B --record OUT --json`` on a 16 s test bag replayed 8x faster; then
``seat-twin simulate --bag B --json`` on the same bag. Checked: SEAT1 / SEAT2 / SEAT_vdv equal
within 1e-13 relative (the graph and simulate run the same guard, stepper and evaluation code,
fed in other chunks: measured <= 1.5e-15), no sample lost anywhere (excitation -> twin -> seat,
and the recording holds every sample with its original stamp), the recorded outputs equal the
offline stepper bit for bit (measured).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip('rclpy')

from graph_helpers import Proc, last_json, launch_cmd, make_bag, seat_twin  # noqa: E402

RATE = 8.0
DURATION_S = 16.0


@pytest.fixture(scope='module')
def graph_run(tmp_path_factory):
    d = tmp_path_factory.mktemp('graph_bag')
    bag = d / 'ride'
    t, x = make_bag(bag, DURATION_S, seed=3)
    out = d / 'out'
    with Proc(launch_cmd('--bag', bag, '--rate', RATE, '--record', out, '--json',
                         '--log-dir', d / 'logs'), timeout=150) as p:
        rc, stdout, stderr = p.finish()
    assert rc == 0, f'launch failed ({rc}):\n{stdout}\n{stderr}'
    return {'bag': bag, 'out': out, 't': t, 'x': x, 'res': last_json(stdout, stderr, rc), 'dir': d}


def test_graph_seat_equals_simulate(graph_run):
    sim = seat_twin('simulate', '--bag', graph_run['bag'], '--json')
    assert sim.returncode == 0, sim.stderr
    offline = last_json(sim.stdout)
    graph = graph_run['res']
    rels = {}
    for key in ('SEAT1', 'SEAT2', 'SEAT_vdv'):
        rel = rels[key] = abs(graph[key] - offline[key]) / abs(offline[key])
        assert rel < 1e-13, f'{key}: graph {graph[key]} vs simulate {offline[key]} (rel {rel:.2e})'
    for ch, w in (('base', 'aw_wd'), ('base', 'aw_wc'), ('seat', 'aw_wd'), ('back', 'aw_wc')):
        rels[f'{ch}.{w}'] = abs(graph[ch][w] / offline[ch][w] - 1)
        assert graph[ch][w] == pytest.approx(offline[ch][w], rel=1e-13)
    print('\ngraph vs simulate, relative: ' + ', '.join(f'{k} {v:.1e}' for k, v in rels.items()))
    assert math.isfinite(graph['a8']) and graph['exposure_s'] > 0


def test_graph_loses_no_sample(graph_run):
    n = len(graph_run['t'])
    g = graph_run['res']['graph']
    assert g['samples_expected'] == n
    assert g['samples_in'] == n
    assert g['samples_integrated'] == n
    assert g['samples_evaluated'] == n
    assert g['samples_lost'] == 0
    assert all(v == 0 for v in g['twin_input'].values()), g['twin_input']
    for name, node in g['nodes'].items():
        assert node['returncode'] == 0, f'{name} exited {node["returncode"]} ({node["stopped_by"]})'


def test_recorded_bag_holds_every_sample_and_equals_offline_stepper(graph_run):
    from seat_twin.graph.recording import read_blocks, read_statuses
    from seat_twin.model.params import TwinParams
    from seat_twin.model.stepper import simulate

    blk = read_blocks(graph_run['out'], '/twin/block')
    np.testing.assert_array_equal(blk.stamp_ns, graph_run['t'])
    np.testing.assert_array_equal(blk.channels['floor_accel'], graph_run['x'])
    ref = simulate(TwinParams(), graph_run['x'], 500.0)
    worst = {}
    for ch, ref_ch in (('seat_frame_accel', ref.seat_frame_accel),
                       ('lower_body_accel', ref.lower_body_accel),
                       ('upper_body_accel', ref.upper_body_accel), ('travel', ref.travel),
                       ('backrest_force', ref.backrest_force)):
        worst[ch] = float(np.max(np.abs(blk.channels[ch] - ref_ch)))
        np.testing.assert_array_equal(blk.channels[ch], ref_ch, err_msg=ch)
    print('\nrecorded twin blocks vs offline stepper, max |difference|: '
          + ', '.join(f'{k} {v:.1e}' for k, v in worst.items()))
    assert np.all(blk.channels['param_version'] == 0)
    exc = read_blocks(graph_run['out'], '/excitation/block')
    np.testing.assert_array_equal(exc.stamp_ns, graph_run['t'])
    names = {name for _t, name, _v in read_statuses(graph_run['out'])}
    assert {'twin: input', 'seat: twin', 'constraints: summary'} <= names


def test_recorded_seat_topics_end_at_the_summary(graph_run):
    from seat_twin.graph.recording import read_messages

    last = read_messages(graph_run['out'], '/seat/twin/SEAT1')[-1][1].data
    assert last == pytest.approx(graph_run['res']['SEAT1'], rel=1e-12)
