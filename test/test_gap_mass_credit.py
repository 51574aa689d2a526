"""The mass test of the gap diagnosis: an effect that *is* a mass change, credited by the scale.

Feet on a footrest put their mass on the lower body (M1). The re-calibration may move a mass
up to ±15 % (log), the weighing leaves it uncertain by σ = 5 %: the held-out gap cannot tell
"M1 16 % heavier than weighed" from "feet on the footrest", the weighed value can. Every
expected z below is ln(multiplier) / 0.05, worked out by hand beside it.
"""
import math

import numpy as np
import pytest

from seat_twin.gap.diagnose import decide_verdict, mass_credit, mass_z
from seat_twin.gap.model import Augmentation
from seat_twin.model.params import TwinParams

NOM = TwinParams()
M1 = NOM.body_lower_mass        # 31 kg (Table 2)
M0 = NOM.seat_mass
P_MIN = 0.95
FEET = {'posture.feet_on_footrest': True, 'posture.footrest_mass': 5.0}


def _row(effect, reduction=0.02, p=1.0, credible=True):
    return {'effect': effect, 'reduction': reduction, 'p_improves': p, 'credible': credible,
            'params': {}, 'heldout_gap_after': 0.005 * (1 - reduction)}


def _aug(**mult):
    return Augmentation({'body.lower_mass': M1 * mult.get('m1', 1.0),
                         'seat.mass': M0 * mult.get('m0', 1.0),
                         'suspension.stiffness': NOM.suspension_stiffness * 1.2})


def test_mass_z_is_the_log_multiplier_in_weighing_sigmas():
    z = mass_z(_aug(m1=1.16, m0=0.95), NOM)
    assert z['body.lower_mass'] == pytest.approx(2.96840, abs=1e-4)   # ln 1.16 / 0.05
    assert z['seat.mass'] == pytest.approx(-1.02587, abs=1e-4)        # ln 0.95 / 0.05
    assert z['body.upper_mass'] == 0.0                                 # not re-calibrated
    assert 'seat.mass' not in mass_z(_aug(), NOM, exclude={'seat.mass'})


def test_a_footrest_absorbed_into_m1_is_credited_once_m1_is_back():
    current = _aug(m1=1.16)                                    # z 2.97 >= 2
    models = {'sensor_gain': _aug(m1=1.16),
              'feet_on_footrest': _aug(m1=1.01).with_(FEET)}   # z 0.199
    ranking = [_row('sensor_gain', 0.05), _row('feet_on_footrest', 0.01)]
    got = mass_credit(ranking, models, current, NOM, set(), P_MIN)
    # the better sensor gain does not stand in for a mass: the footrest is credited
    assert got['effect'] == 'feet_on_footrest'
    t = got['mass_test']['body.lower_mass']
    assert t['z_before'] == pytest.approx(math.log(1.16) / 0.05)
    assert t['z_after'] == pytest.approx(0.19900, abs=1e-4)            # ln 1.01 / 0.05
    assert list(got['mass_test']) == ['body.lower_mass']


@pytest.mark.parametrize('case', ['m1 within weighing', 'footrest leaves m1 off',
                                  'no improvement', 'not significant', 'not credible'])
def test_no_credit_without_every_condition(case):
    current = _aug(m1=1.09 if case == 'm1 within weighing' else 1.16)   # z 1.72 < 2
    m1_after = 1.11 if case == 'footrest leaves m1 off' else 1.0         # z 2.09 >= 2
    models = {'feet_on_footrest': _aug(m1=m1_after).with_(FEET)}
    row = _row('feet_on_footrest', reduction=-0.001 if case == 'no improvement' else 0.01,
               p=0.9 if case == 'not significant' else 1.0,
               credible=case != 'not credible')
    assert mass_credit([row], models, current, NOM, set(), P_MIN) is None


def test_seat_mass_owns_the_mass_it_stands_in_for():
    current = _aug(m0=1.16)
    models = {'seat_mass': _aug(m0=1.16).with_({'seat.mass': M0 * 1.7})}
    got = mass_credit([_row('seat_mass')], models, current, NOM, set(), P_MIN)
    assert got['mass_test'] == {'seat.mass': {'z_before': pytest.approx(2.96840, abs=1e-4),
                                              'z_after': None}}
    # once an attributed effect owns M0, its value is no longer a re-calibrated mass
    assert mass_credit([_row('seat_mass')], models, current, NOM, {'seat.mass'}, P_MIN) is None


def test_a_gap_at_the_noise_floor_already_is_all_explained():
    thr = {'j_none': 0.038, 'r_none': 1.73}
    # J0 0.0059 below the floor's estimate 0.0060: nothing in excess, the effect credited
    # for its mass leaves nothing above the floor
    v, ex, why = decide_verdict(0.0059, 0.0058, 0.0060, True, thr)
    assert (v, ex, why) == ('effect', 1.0, [])
    # a final gap below the floor's estimate: the share is capped at all of it
    v, ex, _ = decide_verdict(0.0060, 0.0050, 0.0058, True, thr)
    assert v == 'effect' and ex == 1.0                 # (0.0010 / 0.0002 = 5) -> 1
    assert decide_verdict(0.0059, 0.0059, 0.0060, False, thr)[:2] == ('none', 0.0)
    assert np.isfinite(ex)


def test_none_needs_masses_a_weighing_allows():
    thr = {'j_none': 0.038, 'r_none': 1.73}
    off = {'body.upper_mass': -3.0}
    # within noise (1.5 x the floor), nothing attributed: none, unless a mass is 2 sigma off
    assert decide_verdict(0.003, 0.003, 0.002, False, thr)[0] == 'none'
    assert decide_verdict(0.003, 0.003, 0.002, False, thr, masses_off=off)[0] == 'unexplained'
    assert decide_verdict(0.003, 0.003, 0.002, False, thr, masses_off={})[0] == 'none'
    # an attributed effect's verdict is left as it was
    assert decide_verdict(0.1, 0.003, 0.002, True, thr, masses_off=off)[:2] == \
        decide_verdict(0.1, 0.003, 0.002, True, thr)[:2]
