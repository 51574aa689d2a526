"""The verdict rule of the gap diagnosis on hand-computed held-out gaps.

explained = (J0 - J_final) / (J0 - j_floor); thresholds as shipped in spirit (j_none 0.038,
r_none 1.73). Every expected value below is worked out by hand in the comment beside it.
"""
import pytest

from seat_twin.gap.diagnose import decide_verdict

THR = {'j_none': 0.038, 'r_none': 1.73}


def test_an_effect_that_leaves_only_noise_is_not_partial():
    # explained = 0.097 / 0.098 = 0.98980; gap left 1.5 x the floor (< 1.73)
    v, ex, why = decide_verdict(0.1, 0.003, 0.002, True, THR)
    assert (v, why) == ('effect', [])
    assert ex == pytest.approx(0.097 / 0.098, rel=1e-12)


def test_a_gap_left_above_r_none_times_the_floor_is_partial_though_within_j_none():
    # explained = 0.096 / 0.098 = 0.97959 (> 80 %), gap left 0.004 < j_none, but it is
    # 0.004 / 0.002 = 2.00 x the floor, above r_none 1.73: something may remain
    v, ex, why = decide_verdict(0.1, 0.004, 0.002, True, THR)
    assert v == 'effect' and ex == pytest.approx(0.096 / 0.098, rel=1e-12)
    assert len(why) == 1 and '2.00 x' in why[0] and 'r_none' in why[0]
    # 0.0034 / 0.002 = 1.70 x (< 1.73): not partial
    assert decide_verdict(0.1, 0.0034, 0.002, True, THR)[2] == []
    # a thresholds file without r_none flags by j_none only
    assert decide_verdict(0.1, 0.004, 0.002, True, {'j_none': 0.038})[2] == []


def test_too_little_explained_is_partial_or_unexplained():
    # explained = 0.07 / 0.098 = 0.714 (< 80 %); gap left 0.03 < j_none, but 15.00 x the floor
    v, ex, why = decide_verdict(0.1, 0.03, 0.002, True, THR)
    assert v == 'effect' and ex == pytest.approx(0.07 / 0.098) and len(why) == 2
    assert '71%' in why[0] and '15.00 x' in why[1]
    # explained = 0.07 / 0.08 = 0.875 with a floor of 0.02: gap left 0.03 = 1.5 x it, not
    # partial; a floor of 0.025 (explained 0.07 / 0.075 = 0.933, 1.2 x): not partial either
    assert decide_verdict(0.1, 0.03, 0.02, True, THR)[2] == []
    assert decide_verdict(0.1, 0.03, 0.025, True, THR)[2] == []
    # explained = 0.04 / 0.098 = 0.408 (< 50 %): the effects are a partial explanation only
    v, ex, why = decide_verdict(0.1, 0.06, 0.002, True, THR)
    assert v == 'unexplained' and ex == pytest.approx(0.04 / 0.098)


def test_a_gap_left_above_j_none_is_partial_even_when_well_explained():
    # explained = 0.36 / 0.375 = 0.96; gap left 0.04 > j_none 0.038 (1.6 x the floor 0.025)
    v, _ex, why = decide_verdict(0.4, 0.04, 0.025, True, THR)
    assert v == 'effect' and len(why) == 1 and '0.0400' in why[0]


def test_without_an_attributed_effect_the_gap_decides_none_or_unexplained():
    assert decide_verdict(0.003, 0.003, 0.002, False, THR)[0] == 'none'          # 1.5 x
    assert decide_verdict(0.004, 0.004, 0.002, False, THR)[0] == 'unexplained'   # 2.0 x
    assert decide_verdict(0.05, 0.05, 0.04, False, THR)[0] == 'unexplained'      # > j_none
    assert decide_verdict(0.004, 0.004, 0.0, False, THR)[0] == 'none'            # no floor


def test_a_thresholds_file_without_r_none_uses_j_none_only():
    thr = {'j_none': 0.038}
    assert decide_verdict(0.004, 0.004, 0.002, False, thr)[0] == 'none'


def test_the_drift_test_is_waived_only_in_the_first_step_and_only_beyond_g_clear():
    from seat_twin.gap.diagnose import drift_test
    # beaten whatever the step: 0.03 < 0.04
    assert drift_test(0.03, 0.04, 0.1, first_step=False, g_clear=0.19) == 'beaten'
    # not beaten (0.0346 > 0.0099): a first-step reduction 0.561 >= 0.19 waives it ...
    assert drift_test(0.0346, 0.0099, 0.561, first_step=True, g_clear=0.19) == 'waived'
    # ... a reduction just below g_clear does not, nor does a later step, nor a file
    # without g_clear (infinite)
    assert drift_test(0.0346, 0.0099, 0.189, first_step=True, g_clear=0.19) == 'failed'
    assert drift_test(0.0346, 0.0099, 0.561, first_step=False, g_clear=0.19) == 'failed'
    assert drift_test(0.0346, 0.0099, 0.561, first_step=True) == 'failed'
    # a drift refit not computed (NaN) is never beaten: 0.03 < nan is False
    assert drift_test(0.03, float('nan'), 0.05, first_step=True, g_clear=0.19) == 'failed'


def test_an_effect_credited_with_its_drift_test_waived_makes_the_verdict_partial():
    # explained = (0.0788 - 0.0079) / (0.0788 - 0.0057) = 0.9699 (> 80 %), gap left below
    # j_none: only the waiver flags it, naming the effect and both gaps
    v, ex, why = decide_verdict(0.0788, 0.0079, 0.0057, True, THR,
                                waived=[('damper_asymmetry', 0.0079, 0.0062)])
    assert v == 'effect' and ex == pytest.approx(0.0709 / 0.0731, rel=1e-12)
    assert len(why) == 1 and 'damper_asymmetry' in why[0]
    assert '0.0062' in why[0] and '0.0079' in why[0]
    # explained below 50 %: unexplained, the waiver does not rescue it
    assert decide_verdict(0.0788, 0.05, 0.0057, True, THR,
                          waived=[('damper_asymmetry', 0.05, 0.0099)])[0] == 'unexplained'


def test_a_footrest_without_the_seat_frame_channel_is_a_blind_spot():
    from seat_twin.gap.diagnose import blind_spots
    from seat_twin.gap.effects import EFFECTS

    without = ['seat_accel', 'travel', 'seat_pan_force']
    spots = blind_spots(EFFECTS, [], without)
    assert [b['effect'] for b in spots] == ['feet_on_footrest']
    assert spots[0]['missing'] == ['seat_frame_accel']
    assert 'no evidence' in spots[0]['reason']
    # recorded, or attributed anyway, or not searched: no blind spot
    assert blind_spots(EFFECTS, [], without + ['seat_frame_accel']) == []
    assert blind_spots(EFFECTS, ['feet_on_footrest'], without) == []
    assert blind_spots([e for e in EFFECTS if e != 'feet_on_footrest'], [], without) == []
