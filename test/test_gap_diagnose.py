"""Gap diagnosis (issue 9): each library effect alone is named on a fixed-seed rig bag, and a
bag of the nominal twin plus noise gives ``none``.

Fast set: 75 s records at 250 Hz (the truth model of :mod:`seat_twin.gap.truth`, written as a
rig bag and read back, as ``seat-twin gap`` does), the rig's stiffness/damping drawn 10 %
around the nominal as in ``seat-twin gap validate``; the default pipeline (nuisance
re-calibration on). About 8 s per case on one core.
"""
import numpy as np
import pytest

from seat_twin.gap.diagnose import diagnose
from seat_twin.gap.library import EFFECTS
from seat_twin.gap.rig import load_rig_bag, write_rig_bag
from seat_twin.gap.truth import make_trial
from seat_twin.model.params import TwinParams

DURATION_S = 75.0
FS_HZ = 250.0


def _bag(tmp_path, effect, seed):
    trial = make_trial(np.random.default_rng([seed, EFFECTS.index(effect) if effect in EFFECTS
                                              else 99]),
                       TwinParams(), DURATION_S, effect=effect, fs_hz=FS_HZ, randomise=0.1)
    path = write_rig_bag(tmp_path / f'rig_{effect}', trial.record)
    return load_rig_bag(path), trial


@pytest.mark.parametrize('effect', EFFECTS)
def test_each_effect_is_named(tmp_path, effect):
    rec, trial = _bag(tmp_path, effect, 7)
    d = diagnose(rec, TwinParams(), progress=False)
    assert d.verdict == 'effect', (trial.truth, d.ranking[:2])
    assert d.culprit == effect, (trial.truth, [(r['effect'], r['reduction']) for r in d.ranking[:3]])
    top = d.ranking[0]
    assert top['reduction'] > 2 * d.thresholds['g_min']
    assert top['confidence'] > 0.9
    js = d.to_json()
    assert list(js) == ['verdict', 'culprit', 'ranking', 'where']
    assert set(js['ranking'][0]) == {'effect', 'params', 'heldout_gap_before',
                                     'heldout_gap_after', 'reduction', 'confidence'}
    assert set(js['where']) == {'channels', 'bands', 'segments', 'levels'}


def test_fitted_parameter_is_recovered(tmp_path):
    rec, trial = _bag(tmp_path, 'slide_friction', 7)
    d = diagnose(rec, TwinParams(), progress=False)
    mu_true = trial.truth['overrides']['suspension.friction_coefficient']
    mu = d.ranking[0]['params']['suspension.friction_coefficient']
    assert mu == pytest.approx(mu_true, rel=0.1)


def test_nominal_bag_gives_none(tmp_path):
    rec, _trial = _bag(tmp_path, 'none', 7)
    d = diagnose(rec, TwinParams(), progress=False)
    assert d.verdict == 'none', [(r['effect'], r['reduction'], r['p_improves'])
                                 for r in d.ranking[:3]]
    assert d.culprit is None
    assert d.ranking[0]['reduction'] < d.thresholds['g_min']
