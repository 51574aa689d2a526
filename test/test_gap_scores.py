"""Campaign scores of ``gap validate``: counts and the binomial interval of every rate.

The interval is checked against the Wilson score interval written out by hand,
(p + z²/2n ± z √(p(1 − p)/n + z²/4n²)) / (1 + z²/n) with z the 97.5 % normal quantile,
and against its value for 28/30 computed on paper (78.7 %, 98.2 %).
"""
from __future__ import annotations

import math

import pytest

from seat_twin.gap.validate import rate_interval, summarise

Z975 = 1.959963984540054  # 97.5 % quantile of the standard normal


def _wilson(k: int, n: int) -> tuple[float, float]:
    p = k / n
    centre = p + Z975 ** 2 / (2 * n)
    half = Z975 * math.sqrt(p * (1 - p) / n + Z975 ** 2 / (4 * n * n))
    return (centre - half) / (1 + Z975 ** 2 / n), (centre + half) / (1 + Z975 ** 2 / n)


@pytest.mark.parametrize('k,n', [(28, 30), (23, 30), (0, 30), (30, 30), (95, 100)])
def test_interval_is_the_wilson_score_interval(k, n):
    lo, hi = rate_interval(k, n)
    want = _wilson(k, n)
    assert lo == pytest.approx(want[0], abs=1e-12)
    assert hi == pytest.approx(want[1], abs=1e-12)
    assert lo <= k / n <= hi


def test_interval_of_28_of_30_by_hand():
    lo, hi = rate_interval(28, 30)
    assert lo == pytest.approx(0.7868, abs=5e-4)
    assert hi == pytest.approx(0.9815, abs=5e-4)


def test_no_trials_gives_no_interval():
    assert all(math.isnan(x) for x in rate_interval(0, 0))


def _trial(i, truth_effects, verdict, culprits, partial=False, ool=None):
    truth = f'ool:{ool}' if ool else ('+'.join(truth_effects) or 'none')
    return {'index': i, 'truth': truth, 'truth_effects': truth_effects, 'verdict': verdict,
            'culprits': culprits, 'predicted': culprits[0] if culprits else verdict,
            'partial': partial, 'explained': 1.0, 'top': None, 'top_reduction': 0.0,
            'top_p_improves': 0.0, 'clean_gap': [], 'gaps_after_retuning': [],
            'truth_params': {}, 'reduction_attributed': 0.9 if culprits else 0.0,
            'diagnose_s': 1.0}


def test_summary_counts_each_rate_with_its_interval():
    results = (
        [_trial(i, ['end_stop'], 'effect', ['end_stop']) for i in range(9)]
        + [_trial(9, ['end_stop'], 'none', [])]
        + [_trial(10, [], 'none', []), _trial(11, [], 'effect', ['seat_mass']),
           _trial(12, [], 'unexplained', [])]
        + [_trial(13, [], 'unexplained', [], ool='stiction'),
           _trial(14, [], 'effect', ['slide_friction'], partial=True, ool='stiction'),
           _trial(15, [], 'effect', ['slide_friction'], ool='stiction')])
    s = summarise(results)
    assert s['counts']['culprit_accuracy'] == [9, 10]
    assert s['culprit_accuracy'] == pytest.approx(0.9)
    assert s['counts']['false_alarm_rate'] == [1, 3]
    assert s['false_alarms'] == 1
    assert s['counts']['none_unexplained_rate'] == [1, 3]
    assert s['counts']['ool_flagged_rate'] == [2, 3]
    assert s['counts']['ool_unexplained_rate'] == [1, 3]
    assert s['counts']['set_accuracy'] == [0, 0] and math.isnan(s['set_accuracy'])
    assert s['intervals_95']['culprit_accuracy'] == pytest.approx(list(_wilson(9, 10)))
    assert s['intervals_95']['ool_flagged_rate'] == pytest.approx(list(_wilson(2, 3)))
    assert [m['index'] for m in s['misses']] == [9, 11, 12, 15]
    # effect trials: 9 right sets, none partial; 1 wrong set (nothing named), not flagged
    assert s['counts']['right_set_partial_rate'] == [0, 9]
    assert s['counts']['wrong_set_flagged_rate'] == [0, 1]


def test_caveat_rates_count_partial_right_sets_and_flagged_wrong_ones():
    results = [
        _trial(0, ['end_stop'], 'effect', ['end_stop'], partial=True),      # right, partial
        _trial(1, ['end_stop'], 'effect', ['end_stop']),                    # right
        _trial(2, ['end_stop', 'seat_mass'], 'effect', ['end_stop'], partial=True),  # flagged
        _trial(3, ['end_stop', 'seat_mass'], 'effect', ['end_stop']),       # wrong, told whole
        _trial(4, ['seat_mass'], 'unexplained', []),                        # wrong, flagged
        _trial(5, [], 'effect', ['seat_mass'], partial=True),               # null: not counted
        _trial(6, [], 'unexplained', [], ool='stiction')]                   # ool: not counted
    s = summarise(results)
    assert s['counts']['right_set_partial_rate'] == [1, 2]
    assert s['counts']['wrong_set_flagged_rate'] == [2, 3]
    assert s['wrong_set_flagged_rate'] == pytest.approx(2 / 3)


def test_unnamed_true_effects_count_those_listed_as_blind_spots():
    t = [_trial(0, ['feet_on_footrest'], 'none', []),                       # unnamed, listed
         _trial(1, ['feet_on_footrest'], 'none', []),                       # unnamed, not
         _trial(2, ['slide_friction', 'feet_on_footrest'], 'effect', ['slide_friction']),
         _trial(3, ['feet_on_footrest'], 'effect', ['feet_on_footrest']),   # named
         _trial(4, ['end_stop'], 'unexplained', ['end_stop']),              # partial only
         _trial(5, [], 'none', [])]                                         # null
    t[0]['blind_spots'] = ['feet_on_footrest']
    t[2]['blind_spots'] = ['feet_on_footrest']
    s = summarise(t)
    assert s['counts']['unnamed_blind_spot_rate'] == [2, 4]
    # results stored before blind spots were reported count as not listed
    assert summarise([_trial(0, ['end_stop'], 'none', [])])['counts'][
        'unnamed_blind_spot_rate'] == [0, 1]


def test_mass_credits_count_the_true_ones():
    t = [_trial(0, ['feet_on_footrest'], 'effect', ['feet_on_footrest']),
         _trial(1, ['slide_friction'], 'effect', ['slide_friction', 'feet_on_footrest']),
         _trial(2, [], 'effect', ['seat_mass']),
         _trial(3, ['end_stop'], 'effect', ['end_stop'])]
    t[0]['steps'] = [{'effect': 'feet_on_footrest', 'drift_test': 'mass'}]         # true
    t[1]['steps'] = [{'effect': 'slide_friction', 'drift_test': 'beaten'},
                     {'effect': 'feet_on_footrest', 'drift_test': 'mass'}]         # extra
    t[2]['steps'] = [{'effect': 'seat_mass', 'drift_test': 'mass'}]                # null
    t[3]['steps'] = [{'effect': 'end_stop', 'drift_test': 'waived'}]               # not one
    assert summarise(t)['counts']['mass_credit_right_rate'] == [1, 3]
