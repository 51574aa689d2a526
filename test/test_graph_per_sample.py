"""The twin's per-sample topics (for outside consumers) in a real-time graph run.

``seat-twin launch --rate 1 --per-sample on`` on a 5 s bag, recording the excitation and the
twin's per-sample topics (2 500 messages/s into the launcher's recorder). Every sample arrives
once, with its excitation's stamp, and ``seat-twin seat`` on the recorded per-sample topics
gives the SEAT values of ``seat-twin simulate`` on the input bag.
"""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip('rclpy')

from graph_helpers import Proc, last_json, launch_cmd, make_bag, seat_twin  # noqa: E402

TOPICS = ('/excitation', '/twin/seat_frame_accel', '/twin/lower_body_accel',
          '/twin/upper_body_accel', '/twin/suspension_travel')


def test_per_sample_topics_complete_and_consistent(tmp_path):
    from seat_twin.bags.io import read_many
    from seat_twin.model.params import TwinParams
    from seat_twin.model.stepper import simulate

    bag = tmp_path / 'ride'
    t, x = make_bag(bag, 5.0, seed=4)
    out = tmp_path / 'out'
    with Proc(launch_cmd('--bag', bag, '--rate', 1.0, '--per-sample', 'on', '--record', out,
                         '--topics', ','.join(TOPICS), '--json', '--log-dir', tmp_path / 'logs'),
              timeout=120) as p:
        rc, stdout, stderr = p.finish()
    assert rc == 0, f'{stdout}\n{stderr}'
    res = last_json(stdout, stderr, rc)
    assert res['graph']['samples_lost'] == 0
    assert res['graph']['record']['messages'] == {k: len(t) for k in TOPICS}
    fields = [('/excitation', 'accel.linear.x'), ('/twin/lower_body_accel', 'accel.linear.x'),
              ('/twin/suspension_travel', 'vector.x')]
    exc, lower, travel = read_many(out, fields)
    for s in (exc, lower, travel):
        np.testing.assert_array_equal(s.t_ns, t)
    np.testing.assert_array_equal(exc.values, x)
    ref = simulate(TwinParams(), x, 500.0)
    print(f'\nper-sample topics vs offline stepper: lower body '
          f'{np.max(np.abs(lower.values - ref.lower_body_accel)):.1e} m/s^2, travel '
          f'{np.max(np.abs(travel.values - ref.travel)):.1e} m')
    # the stepper is chunk-invariant and the messages carry float64: bit for bit (measured)
    np.testing.assert_array_equal(lower.values, ref.lower_body_accel)
    np.testing.assert_array_equal(travel.values, ref.travel)
    seat = seat_twin('seat', '--bag', out, '--base-topic', '/excitation', '--seat-topic',
                     '/twin/lower_body_accel', '--back-topic', '/twin/upper_body_accel', '--json')
    sim = seat_twin('simulate', '--bag', bag, '--json')
    a, b = last_json(seat.stdout), last_json(sim.stdout)
    print('seat on the recorded topics / graph vs simulate: ' + ', '.join(
        f'{k} {abs(a[k] / b[k] - 1):.1e} / {abs(res[k] / b[k] - 1):.1e}'
        for k in ('SEAT1', 'SEAT2', 'SEAT_vdv')))
    for key in ('SEAT1', 'SEAT2', 'SEAT_vdv'):          # round-off: measured <= 1.7e-15
        assert a[key] == pytest.approx(b[key], rel=1e-13)
        assert res[key] == pytest.approx(b[key], rel=1e-13)
