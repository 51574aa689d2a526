"""``seat-twin gap`` on the command line.

The thresholds it uses and writes (nothing shipped is overwritten by accident), bags of
``seat-twin simulate --out`` through a topic map, and a validation campaign on Dask equal to
the serial run.
"""
import hashlib
import json

import numpy as np
import pytest

from seat_twin.cli.main import main
from seat_twin.errors import ParameterError
from seat_twin.gap.diagnose import THRESHOLDS_FILE
from seat_twin.gap.rig import TOPIC_MAPS, topic_map
from seat_twin.resources import bags_dir


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_calibrate_needs_out_and_keeps_the_shipped_file(capsys):
    before = _digest(THRESHOLDS_FILE)
    assert main(['gap', 'validate', '--calibrate', '--trials', '2', '--no-progress']) == 2
    assert '--out FILE' in capsys.readouterr().err
    assert _digest(THRESHOLDS_FILE) == before


def test_replace_shipped_needs_enough_trials(capsys):
    before = _digest(THRESHOLDS_FILE)
    assert main(['gap', 'validate', '--calibrate', '--replace-shipped', '--trials', '2',
                 '--no-progress']) == 2
    err = capsys.readouterr().err
    assert '--trials >= 30' in err and 'got 2' in err
    assert _digest(THRESHOLDS_FILE) == before


def test_calibrate_writes_the_named_file(tmp_path, capsys):
    """One short drift-only trial (serial) writes the file named by --out, not the shipped."""
    before = _digest(THRESHOLDS_FILE)
    out = tmp_path / 'thr.json'
    assert main(['gap', 'validate', '--calibrate', '--out', str(out), '--trials', '1',
                 '--duration', '35', '--randomise', '0.1', '--workers', '0',
                 '--no-recalibrate', '--no-progress', '--json']) == 0
    obj = json.loads(capsys.readouterr().out)
    data = json.loads(out.read_text())
    thr = data['nominal']
    assert set(thr) >= {'g_min', 'g_clear', 'p_min', 'j_none', 'provenance'}
    assert thr['provenance']['null_trials'] == 1 and obj['file'] == str(out)
    # g_clear = max(g_min, 0.5, 2 x the best null candidate's largest reduction), from the
    # figure the file records beside it
    assert thr['g_clear'] == max(thr['g_min'], 0.5,
                                 2.0 * thr['provenance']['best_reduction_max'])
    assert _digest(THRESHOLDS_FILE) == before


@pytest.fixture(scope='module')
def sim_bag(tmp_path_factory):
    """Write the twin's outputs for a bundled ride, as ``seat-twin simulate --out`` does."""
    out = tmp_path_factory.mktemp('sim') / 'twin_out'
    assert main(['simulate', '--bag', str(bags_dir() / 'niae_ride_14kmh'), '--out',
                 str(out)]) == 0
    return out


def test_simulate_bag_needs_the_twin_topic_map(sim_bag, capsys):
    assert main(['gap', '--bag', str(sim_bag), '--no-progress']) == 2
    err = capsys.readouterr().err
    assert '/rig/floor_accel' in err and '"twin" topic map' in err


def test_simulate_bag_read_with_the_twin_map(sim_bag, capsys, tmp_path):
    """Read the twin's own outputs: every topic, nothing to explain, the thresholds named.

    The JSON names the thresholds file (the shipped one, or the one given).
    """
    assert main(['gap', '--bag', str(sim_bag), '--topic-map', 'twin', '--holdout', '0.4',
                 '--no-recalibrate', '--max-effects', '1', '--no-progress', '--json',
                 '--report', str(tmp_path / 'rep')]) == 0
    cap = capsys.readouterr()
    obj = json.loads(cap.out)
    assert obj['verdict'] == 'none' and obj['culprits'] == []
    assert obj['thresholds_file'] == str(THRESHOLDS_FILE)
    assert f'thresholds: {THRESHOLDS_FILE}' in cap.err
    rec = json.loads((tmp_path / 'rep' / 'diagnosis.json').read_text())['record']
    assert set(rec['channels']) == {'seat_frame_accel', 'seat_accel', 'backrest_accel',
                                    'travel', 'seat_pan_force', 'backrest_force'}
    assert rec['fs_hz'] == pytest.approx(500.0)
    # the same with a copy of the thresholds named on the command line
    mine = tmp_path / 'mine.json'
    mine.write_text(THRESHOLDS_FILE.read_text())
    assert main(['gap', '--bag', str(sim_bag), '--topic-map', 'twin', '--holdout', '0.4',
                 '--no-recalibrate', '--max-effects', '1', '--no-progress', '--json',
                 '--thresholds', str(mine)]) == 0
    assert json.loads(capsys.readouterr().out)['thresholds_file'] == str(mine)


def test_threads_must_be_positive(sim_bag, capsys):
    assert main(['gap', '--bag', str(sim_bag), '--topic-map', 'twin', '--threads', '0',
                 '--no-progress']) == 2
    err = capsys.readouterr().err
    assert '--threads' in err and '>= 1' in err


def test_map_one_channel(sim_bag, capsys, tmp_path):
    """Read one channel from another topic with --map.

    The upper-body acceleration read as the seat channel no longer matches the lower body.
    """
    assert main(['gap', '--bag', str(sim_bag), '--topic-map', 'twin', '--holdout', '0.4',
                 '--map', 'seat_accel=/twin/upper_body_accel', '--no-recalibrate',
                 '--max-effects', '1', '--no-progress', '--json']) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj['where']['channels']['seat_accel']['nmse'] > 0.05
    assert obj['where']['channels']['travel']['nmse'] < 1e-6


def test_topic_map_errors():
    m = topic_map('twin', {'seat_accel': '/imu/seat#accel.linear.y'})
    assert m['seat_accel'] == ('/imu/seat', 'accel.linear.y')
    assert m['travel'] == TOPIC_MAPS['twin']['travel']
    with pytest.raises(ParameterError, match='known'):
        topic_map('nope')
    with pytest.raises(ParameterError, match="unknown rig channel 'seat'"):
        topic_map('rig', {'seat': '/x'})
    with pytest.raises(ParameterError, match='must start with'):
        topic_map('rig', {'travel': 'x'})


def test_validation_on_dask_equals_serial():
    """Two short trials: a local Dask cluster of 2 workers gives the serial results."""
    from seat_twin.gap.validate import validate

    kw = dict(duration_s=35.0, p_none=0.5, randomise=0.0, progress=False,
              recalibrate=False)
    serial = validate(2, 11, workers=0, **kw)
    dask = validate(2, 11, workers=2, **kw)
    drop = ('generate_s', 'diagnose_s')
    for a, b in zip(serial['results'], dask['results'], strict=True):
        assert {k: v for k, v in a.items() if k not in drop} == \
            {k: v for k, v in b.items() if k not in drop}
    assert serial['culprit_accuracy'] == dask['culprit_accuracy'] or \
        np.isnan(serial['culprit_accuracy'])


def test_shipped_g_clear_follows_its_rule_from_the_recorded_null_figures():
    """The shipped g_clear was added from the calibration run's recorded figures."""
    data = json.loads(THRESHOLDS_FILE.read_text())
    for key in ('nominal', 'recalibrated'):
        thr = data[key]
        assert thr['g_clear'] == max(thr['g_min'], 0.5,
                                     2.0 * thr['provenance']['best_reduction_max'])
    # half the gap: above 2 x 0.0971 (the best null candidate's largest reduction, seed
    # 1001, 60 nulls)
    assert data['recalibrated']['g_clear'] == 0.5
