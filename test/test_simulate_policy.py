"""``seat-twin simulate`` says what it did: counters, rate, loss, too-short records, bad models.

Each case of issue 14 that concerns ``simulate`` is reproduced on a small bag and the command
must give the right number, or a clear error naming the minimum / the parameter. The expected
counts are those the bags were built with.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from seat_twin.bags.io import ACCEL_STAMPED, read_series, write_bag
from seat_twin.cli.main import main

T0 = 1_136_073_600_000_000_000
P = 2_000_000                         # 500 Hz


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _bag(path, t, x):
    write_bag(path, {'/floor/accel': (ACCEL_STAMPED, np.asarray(t, np.int64), x)},
              frame_id='floor')
    return path


def _ride(n):
    k = np.arange(n)
    return 1.2 * np.sin(2 * np.pi * 1.6 * k / 500.0) + 0.3 * np.sin(2 * np.pi * 4.1 * k / 500.0)


def test_json_carries_the_input_counters_and_the_rate(tmp_path, capsys):
    n = 5000
    t = T0 + np.arange(n, dtype=np.int64) * P
    x = _ride(n)
    x[1000:1010] = np.nan                             # 10 held
    t[2001] = t[2000]                                 # 1 backwards (repeated stamp)
    t[3000:] += 1_000_000_000                         # 1 gap of 1 s: 500 samples missing
    t[4000:] -= 3_000_000_000                         # 1 restart (back by 2 s)
    bag = _bag(tmp_path / 'b', t, x)
    code, out, err = _run(capsys, 'simulate', '--bag', bag, '--json')
    assert code == 0, err
    r = json.loads(out)
    assert (r['samples_in'], r['samples_integrated'], r['samples_lost']) == (5000, 4999, 0)
    assert (r['fs_hz'], r['fs_source']) == (500.0, 'estimated')
    c = r['input']
    # the repeated stamp is dropped, which leaves its grid slot empty: a 1-sample gap
    assert (c['nonfinite'], c['held'], c['backwards'], c['gaps'], c['missing'],
            c['restarts']) == (10, 10, 1, 2, 501, 1)
    assert c['gap_s'] == pytest.approx(1.002, abs=1e-9)
    # a rig DAQ clock (the twin node's loss_from_stamps setting): the 500 are lost samples
    f = tmp_path / 'rig.yaml'
    f.write_text('twin:\n  ros__parameters:\n    loss_from_stamps: true\n'
                 '    sample_rate_hz: 500\n')
    code, out, err = _run(capsys, 'simulate', '--bag', bag, '--params', f, '--json')
    r = json.loads(out)
    assert r['samples_lost'] == 501 and r['fs_source'] == 'declared'
    code, out, err = _run(capsys, 'simulate', '--bag', bag)
    assert code == 0 and '10 non-finite (hold)' in out and '1 restarts' in out
    assert 'nan' not in out.lower()


def test_a_record_too_short_is_an_error_naming_the_minimum(tmp_path, capsys):
    for n in (3, 15, 999):
        bag = _bag(tmp_path / f'short{n}', T0 + np.arange(n) * P, _ride(n))
        code, out, err = _run(capsys, 'simulate', '--bag', bag)
        assert code == 2 and out == '', (n, out)
        assert f'{n} samples' in err and 'at least 2 s (1000 samples)' in err, err
        assert 'option --bag' in err
    bag = _bag(tmp_path / 'ok', T0 + np.arange(1000) * P, _ride(1000))
    assert _run(capsys, 'simulate', '--bag', bag)[0] == 0
    bag = _bag(tmp_path / 'one', [T0], [0.5])
    code, out, err = _run(capsys, 'simulate', '--bag', bag)
    assert code == 2 and 'cannot be told' in err


def test_a_model_that_cannot_be_integrated_blames_the_parameters(tmp_path, capsys):
    bag = _bag(tmp_path / 'b', T0 + np.arange(2000) * P, _ride(2000))
    code, out, err = _run(capsys, 'simulate', '--bag', bag, '-p', 'seat.mass=0.1')
    assert code == 2 and 'not integrable' in err and 'seat.mass' in err
    assert 'remove' not in err and 'bad samples' not in err     # not blamed on the input


def test_no_excitation_says_so_instead_of_nan(tmp_path, capsys):
    bag = _bag(tmp_path / 'still', T0 + np.arange(2000) * P, np.zeros(2000))
    code, out, err = _run(capsys, 'simulate', '--bag', bag)
    assert code == 0, err
    assert 'nan' not in out.lower()
    assert out.count('undefined (the floor') == 3
    code, out, err = _run(capsys, 'simulate', '--bag', bag, '--json')
    r = json.loads(out)
    assert r['SEAT1'] is None and r['SEAT2'] is None and r['base']['aw_wd'] == 0.0


def test_simulate_reads_the_record_as_recorded(tmp_path, capsys):
    """The guard, not a cleaning step, decides: a jump back of 4 s resets the model."""
    from seat_twin.graph.chain import simulate_series
    from seat_twin.model.params import TwinParams

    n = 6000
    t = T0 + np.arange(n, dtype=np.int64) * P
    t[3000:] -= 4_000_000_000
    x = _ride(n)
    bag = _bag(tmp_path / 'back', t, x)
    code, out, err = _run(capsys, 'simulate', '--bag', bag, '--json')
    r = json.loads(out)
    assert r['input']['restarts'] == 1 and r['samples_integrated'] == n
    s = read_series(bag, '/floor/accel')
    run = simulate_series(TwinParams(), s.t_ns, s.values)
    assert run.restarts_at == [3000]
    assert r['SEAT1'] == run.seat_summary()['SEAT1']
