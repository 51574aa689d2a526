"""Gap diagnosis end to end: named effects, two effects in order, drift, out-of-library.

Bags: records from the truth model of :mod:`seat_twin.gap.truth`, written as rig bags and
read back, as ``seat-twin gap`` does.

- default set: every effect named (first step only) by the pipeline without nuisance
  re-calibration on a rig that is nominal apart from the effect (``--no-recalibrate``, a
  few seconds each), plus the
  default pipeline (re-calibration on) on drifted rigs (stiffness/damping σ = 0.1, masses
  ±5 %, acquisition faults): a drift-only bag gives ``none``, a friction bag names
  ``slide_friction`` and recovers its level (the same to the last digit on two threads);
  a record without ``seat_frame_accel`` lists the footrest as a blind spot;
- ``-m slow``: two effects attributed in order, a posture found in the second step, an
  effect masked in the first step found in the second, a
  large first-step effect credited though the held-out drift refit beats it (alone: partial;
  confirmed once the second effect is in), a saturating damper (outside the library)
  reported as unexplained or partial, the effect most confounded with the masses (M0), and
  a drift-only bag at σ = 0.2.
"""
import json

import numpy as np
import pytest

from seat_twin.gap.diagnose import diagnose
from seat_twin.gap.effects import EFFECTS
from seat_twin.gap.rig import load_rig_bag, write_rig_bag
from seat_twin.gap.truth import make_trial
from seat_twin.model.params import TwinParams

DURATION_S = 60.0
FS_HZ = 250.0


def _bag(tmp_path, effect, seed, randomise, **kw):
    idx = EFFECTS.index(effect) if effect in EFFECTS else 99
    trial = make_trial(np.random.default_rng([seed, idx]), TwinParams(), DURATION_S,
                       effect=effect, fs_hz=FS_HZ, randomise=randomise, **kw)
    path = write_rig_bag(tmp_path / 'rig', trial.record, t_ns=trial.info.get('t_ns'))
    return load_rig_bag(path), trial


def _check_named(d, trial, effect):
    top3 = [(r['effect'], round(r['reduction'], 3)) for r in d.ranking[:3]]
    assert d.verdict == 'effect', (trial.truth, top3, d.rejected)
    assert d.culprit == effect and d.culprits == [effect], (trial.truth, d.culprits, top3)
    top = d.steps[0]
    assert top['reduction'] > d.thresholds['g_min']
    assert top['heldout_gap_after'] < top['heldout_gap_drift_refit']
    js = d.to_json()
    assert list(js)[:4] == ['verdict', 'culprit', 'culprits', 'steps']
    assert set(js['ranking'][0]) == {'effect', 'params', 'heldout_gap_before',
                                     'heldout_gap_after', 'reduction', 'confidence'}
    assert set(js['where']) == {'channels', 'bands', 'segments', 'levels'}
    assert js['thresholds_file']


def test_blind_spot_reported_without_the_seat_frame_channel(tmp_path):
    """A record without seat_frame_accel says a footrest is not tested, in JSON and summary."""
    from seat_twin.gap.report import summary

    effects = ('sensor_gain', 'feet_on_footrest')
    for channels, expected in ((['seat_accel', 'travel', 'seat_pan_force'], ['feet_on_footrest']),
                               (['seat_frame_accel', 'seat_accel', 'travel'], [])):
        trial = make_trial(np.random.default_rng([7, 0]), TwinParams(), DURATION_S, effect='none',
                           fs_hz=FS_HZ, channels=channels)
        d = diagnose(trial.record, TwinParams(), progress=False, recalibrate=False,
                     max_effects=1, effects=effects)
        assert [b['effect'] for b in d.to_json()['blind_spots']] == expected
        assert ('BLIND SPOT: feet_on_footrest' in summary(d)) == bool(expected)


@pytest.mark.parametrize('effect', EFFECTS)
def test_each_effect_is_named(tmp_path, effect):
    rec, trial = _bag(tmp_path, effect, 7, randomise=0.0)
    d = diagnose(rec, TwinParams(), progress=False, recalibrate=False, max_effects=1)
    _check_named(d, trial, effect)


DRIFT = dict(mass_uncertainty=0.05, imperfections=True)


def _without_timing(d):
    js = d.full_json()
    js.pop('timing_s')
    return json.dumps(js, sort_keys=True)


def test_friction_on_drifted_rig(tmp_path):
    """Default pipeline: nuisance re-calibrated, friction named, its level recovered."""
    # seed 8: friction lowered to μ 0.030 with the travel recorded. (With μ raised until the
    # slide never slips on the training part — seed 7, μ 0.18 — only a lower bound of μ is
    # identifiable: every higher value gives the same record.)
    rec, trial = _bag(tmp_path, 'slide_friction', 8, randomise=0.1, **DRIFT)
    d = diagnose(rec, TwinParams(), progress=False, threads=2)
    _check_named(d, trial, 'slide_friction')
    # candidates fitted on two threads: the same diagnosis, to the last digit, as serially
    serial = diagnose(rec, TwinParams(), progress=False, threads=1)
    assert _without_timing(d) == _without_timing(serial)
    p = TwinParams()

    def force(mu, mult):     # the friction force μ g (M0 + M1 + M2) is what acts
        m = sum(getattr(p, n.replace('.', '_')) * mult.get(n, 1.0)
                for n in ('seat.mass', 'body.lower_mass', 'body.upper_mass'))
        return mu * 9.81 * m
    fit = next(r for r in d.ranking if r['effect'] == 'slide_friction')
    f_true = force(trial.truth['overrides']['suspension.friction_coefficient'],
                   trial.info['multipliers'])
    f_fit = force(d.steps[0]['params']['suspension.friction_coefficient'],
                  fit['recalibrated'])
    assert f_fit == pytest.approx(f_true, rel=0.15)
    assert d.explained > 0.8
    # the fitted level is not exact, so the gap left may exceed r_none x the noise floor
    # (1.94 x here): flagged partial for that reason, and for no other
    j_final = d.steps[-1]['heldout_gap_after']
    assert d.partial == (j_final > d.thresholds['r_none'] * d.noise_floor)
    assert all('noise floor' in x for x in d.partial_reasons), d.partial_reasons


def test_drift_only_gives_none(tmp_path):
    """Default pipeline on a drifted rig without effect: ``none``, nothing attributed."""
    rec, _trial = _bag(tmp_path, 'none', 7, randomise=0.1, **DRIFT)
    d = diagnose(rec, TwinParams(), progress=False)
    assert d.verdict == 'none', d.rejected
    assert d.culprit is None and d.culprits == [] and d.steps == []
    assert d.heldout_j0 <= d.thresholds['j_none']


@pytest.mark.slow
def test_two_effects_in_order(tmp_path):
    """Friction and a sensor delay: both attributed, the dominant first.

    Each comes with its parameters; the second's own reduction is measured against the model
    holding the first.
    """
    trial = make_trial(np.random.default_rng(21), TwinParams(), DURATION_S, fs_hz=FS_HZ,
                       randomise=0.1, effects=['slide_friction', 'sensor_delay'], **DRIFT)
    rec = load_rig_bag(write_rig_bag(tmp_path / 'rig', trial.record, t_ns=trial.info['t_ns']))
    d = diagnose(rec, TwinParams(), progress=False)
    assert d.verdict == 'effect', (d.steps, d.rejected)
    assert d.culprits == trial.info['effects'], (d.culprits, trial.info['effect_gaps'])
    s1, s2 = d.steps
    assert s2['heldout_gap_before'] == pytest.approx(s1['heldout_gap_after'])
    tau = trial.truth['delays'][0][1]
    step = {s['effect']: s for s in d.steps}
    assert step['sensor_delay']['params']['channel'] == trial.truth['delays'][0][0]
    assert step['sensor_delay']['params']['delay_s'] == pytest.approx(tau, abs=2e-3)


@pytest.mark.slow
def test_out_of_library_is_not_passed_off():
    """A saturating damper (not in the library) is ``unexplained`` or flagged partial.

    Trial 22 of ``gap validate --out-of-library --seed 5`` (the validation's own path:
    written as a bag, read back, diagnosed from the nominal parameters file).
    """
    r = _trial(5, 22, 1, out_of_library='random')
    assert r['truth'] == 'ool:saturating_damper'
    assert r['verdict'] == 'unexplained' or r['partial'], (r['verdict'], r['culprits'])


@pytest.mark.slow
def test_a_dead_band_absorbed_only_by_masses_no_weighing_allows_is_unexplained():
    """Trial 14 of ``gap validate --out-of-library --seed 5``: a spring dead band.

    Re-calibration brings the held-out gap to the noise only by moving M0 and M2 to +15 %
    and M1 to -15 % (the bounds, ±3 σ of the ±5 % weighing, whose truth draws stay within
    ±1 σ); no stand-in brings them back, so nothing is credited, and ``none`` would claim
    that values a rig may have explain the record.
    """
    r = _trial(5, 14, 1, out_of_library='random')
    assert r['truth'] == 'ool:spring_dead_band'
    assert r['steps'] == [] and r['verdict'] == 'unexplained', r['verdict']
    assert set(r['mass_z']['off']) == {'seat.mass', 'body.lower_mass', 'body.upper_mass'}
    assert all(abs(z) > 2.5 for z in r['mass_z']['baseline'].values())


def _trial(seed, index, n_effects, out_of_library=None):
    """Trial ``index`` of a ``gap validate`` campaign of ``seed``, by the validation's path."""
    from seat_twin.gap.validate import run_trial

    return run_trial(dict(seed=seed, index=index, duration_s=60.0,
                          p_none=0.2 if out_of_library else 0.0, effect=None,
                          n_effects=n_effects, randomise=0.1, mass_uncertainty=0.05,
                          out_of_library=out_of_library, thresholds=None, recalibrate=True))


@pytest.mark.slow
def test_an_imitation_that_leaves_gap_above_the_noise_floor_is_flagged_partial():
    """A hardening spring k (1 + (z/z_h)²), z_h = 4.3 mm, imitated by a short end stop.

    Trial 8 of ``gap validate --out-of-library --seed 5``. The end stop (stroke ≈ 4.6 mm)
    explains > 80 % of the excess gap, but what it leaves is more than r_none times the
    record's noise floor — more than any re-calibrated drift-only null left. Before the
    noise-floor flag it was reported as an unflagged ``end_stop``.
    """
    r = _trial(5, 8, 1, out_of_library='random')
    assert r['truth'] == 'ool:hardening_spring'
    assert r['verdict'] == 'effect' and r['culprits'] == ['end_stop'], r['steps']
    assert r['explained'] > 0.8
    assert r['heldout_gap_after'] > 1.73 * r['noise_floor']
    assert r['partial'] and any('noise floor' in x for x in r['partial_reasons'])


@pytest.mark.slow
def test_posture_found_after_another_effect():
    """Hands on the wheel beside a cross-axis coupling: both named.

    Trial 60 of ``gap validate --effects 2 --seed 2`` (the validation's own path). The
    coupling (γ = −0.29) is attributed first; hands on the wheel then has to be searched and
    refitted with the nuisance set in the second step, where, unrefitted, it ranks last.
    """
    r = _trial(2, 60, 2)
    assert sorted(r['truth_effects']) == ['hands_on_wheel', 'vertical_coupling']
    assert r['verdict'] == 'effect', r['steps']
    assert sorted(r['culprits']) == sorted(r['truth_effects']), r['culprits']


@pytest.mark.slow
def test_an_effect_masked_in_the_first_step_is_searched_in_the_second():
    """A backrest contact and a damper asymmetry: both named, the contact first.

    Trial 17 of ``gap validate --effects 2 --seed 2``. Beside the contact (97 % of the
    held-out gap) the asymmetry ranked 9th of 11 in step 1, with no reduction; a second
    step that searched only the six best of the first never looked for it again.
    """
    r = _trial(2, 17, 2)
    assert r['truth_effects'] == ['backrest_contact', 'damper_asymmetry']
    assert r['verdict'] == 'effect', r['steps']
    assert r['culprits'] == r['truth_effects'], r['steps']
    asym = next(s for s in r['steps'] if s['effect'] == 'damper_asymmetry')
    a = r['truth_params']['suspension.damping_asymmetry']
    # measured 0.562 for 0.566
    assert asym['params']['suspension.damping_asymmetry'] == pytest.approx(a, rel=0.05)


@pytest.mark.slow
def test_a_large_first_step_effect_is_credited_though_the_drift_refit_beats_it():
    """A damper asymmetry a = −0.52 whose fit does not carry over to the held-out part.

    Trial 75 of ``gap validate --effects 1 --seed 1``. A slide's rest offset in the first
    seconds drags the fit (a ≈ −0.87): held-out gap 0.079 -> 0.035, a reduction of 56 %, above
    the 50 % of g_clear (more than twice the best any calibration null reached), yet the
    nuisance set refitted on the held-out part alone reaches 0.010. Before the waiver the
    verdict was ``unexplained`` with nothing named; now the asymmetry is named, partial.
    """
    r = _trial(1, 75, 1)
    assert r['truth_effects'] == ['damper_asymmetry']
    assert r['verdict'] == 'effect' and r['culprits'] == ['damper_asymmetry'], r['steps']
    step = r['steps'][0]
    assert step['drift_test'] == 'waived'
    assert step['heldout_gap_drift_refit'] < step['heldout_gap_after']
    assert r['partial'] and any('re-tuning' in x for x in r['partial_reasons'])


@pytest.mark.slow
def test_a_waived_drift_test_is_confirmed_by_the_final_model():
    """A 15 ms delay of the seat-frame channel beside a damper asymmetry a = 0.58.

    Trial 16 of ``gap validate --effects 2 --seed 2``. In step 1 the asymmetry (reduction
    69 %) does not beat the held-out drift refit, which the missing delay keeps close; once
    the delay is attributed, the final model without the asymmetry, nuisance refitted on the
    held-out part, no longer matches the final model: confirmed, not partial. Before the
    waiver nothing was named (``unexplained``).
    """
    r = _trial(2, 16, 2)
    assert sorted(r['truth_effects']) == ['damper_asymmetry', 'sensor_delay']
    assert r['verdict'] == 'effect', r['steps']
    assert sorted(r['culprits']) == sorted(r['truth_effects']), r['culprits']
    asym = next(s for s in r['steps'] if s['effect'] == 'damper_asymmetry')
    assert asym['drift_test'] == 'confirmed'
    assert asym['heldout_gap_drift_refit_final'] > r['heldout_gap_after']
    assert not r['partial'], r['partial_reasons']


@pytest.mark.slow
@pytest.mark.parametrize('effect', ['seat_mass'])
def test_mass_like_effects_on_drifted_rig(tmp_path, effect):
    rec, trial = _bag(tmp_path, effect, 7, randomise=0.1, **DRIFT)
    d = diagnose(rec, TwinParams(), progress=False)
    _check_named(d, trial, effect)


@pytest.mark.slow
def test_strong_drift_only_is_no_effect(tmp_path):
    rec, _trial = _bag(tmp_path, 'none', 8, randomise=0.2, **DRIFT)
    d = diagnose(rec, TwinParams(), progress=False)
    assert d.verdict != 'effect', (d.steps, d.rejected)


def test_drop_one_contribution_of_two_effects(tmp_path):
    """Two sensor effects on two channels: each one's drop-one contribution is closed form.

    Measured = twin with a gain g on channel A and a lag τ on channel B (nominal rig, no
    acquisition faults, pipeline without re-calibration). Removing the gain from the final
    model leaves the residual (g − 1) y_A on A, removing the lag y_B(t − τ) − y_B(t) on B;
    each adds its mean square / s_c² / (number of channels) to the held-out gap.
    """
    from seat_twin.gap.model import Augmentation, predict, shift
    from seat_twin.gap.where import channel_scales

    chans = ['seat_frame_accel', 'seat_accel', 'travel', 'seat_pan_force']
    trial = make_trial(np.random.default_rng(31), TwinParams(), DURATION_S, fs_hz=FS_HZ,
                       effects=['sensor_gain', 'sensor_delay'], channels=chans)
    rec = load_rig_bag(write_rig_bag(tmp_path / 'rig', trial.record,
                                     t_ns=trial.info.get('t_ns')))
    d = diagnose(rec, TwinParams(), progress=False, recalibrate=False)
    assert sorted(d.culprits) == ['sensor_delay', 'sensor_gain'], (d.culprits, d.rejected)
    (ca, g), = trial.truth['gains']
    (cb, tau), = trial.truth['delays']
    assert ca != cb
    p = TwinParams()
    y = predict(p, Augmentation(), rec.floor_x, rec.fs_hz, rec.channels, rec.floor_z)
    scales = channel_scales(rec, p.body_mass_on_seat + p.seat_mass)
    hold = slice(d.split, rec.n)

    def ms(r, c):
        r = r[hold]
        return float(np.mean((r - r.mean()) ** 2)) / scales[c] ** 2 / len(rec.channels)
    expect = {'sensor_gain': ms((g - 1.0) * y[ca], ca),
              'sensor_delay': ms(shift(y[cb], rec.fs_hz, tau) - y[cb], cb)}
    got = {s['effect']: s['heldout_contribution'] for s in d.steps}
    for e in expect:   # measured within 0.3 % (fitted g and τ, noise cross terms)
        assert got[e] == pytest.approx(expect[e], rel=0.02), (got, expect)
    # each effect's own size in the final model: the same changes over the whole record (no
    # measurement involved), each normalised by the larger std of the two signals compared,
    # hence the dominant one: (g − 1)² / max(g, 1)² for the gain
    n_ch = len(rec.channels)
    y_lag = shift(y[cb], rec.fs_hz, tau)
    size = {'sensor_gain': (g - 1.0) ** 2 / max(g, 1.0) ** 2 / n_ch,
            'sensor_delay': float(np.var(y_lag - y[cb]))
            / max(np.std(y_lag), np.std(y[cb])) ** 2 / n_ch}
    got = {s['effect']: s['effect_size'] for s in d.steps}
    for e in size:
        assert got[e] == pytest.approx(size[e], rel=0.02), (got, size)
    assert d.culprits == sorted(size, key=lambda e: -size[e])
    assert d.culprit == d.culprits[0]
    assert d.to_json()['culprits'] == d.culprits


def test_a_footrest_absorbed_into_the_lower_body_mass_is_credited_by_the_weighing(tmp_path):
    """Without seat_frame_accel re-calibration takes a 6.0 kg footrest into M1.

    Truth: feet on the footrest with 6.01 kg on a drifted rig whose M1 is 3.8 % above the
    configured 31 kg. The baseline moves M1 to its +15 % bound (ln 1.1618 / 0.05 = 3.0 σ of
    the weighing), where the held-out gap cannot tell the two apart. The footrest model
    fitted with M1 back near 31 kg is credited for the mass, with its mass within 20 % of
    the truth's and no blind spot left.
    """
    rec, trial = _bag(tmp_path, 'feet_on_footrest', 2, randomise=0.1,
                      channels=['seat_accel', 'backrest_accel', 'travel', 'seat_pan_force',
                                'backrest_force'], **DRIFT)
    true_mass = trial.truth['overrides']['posture.footrest_mass']
    assert true_mass == pytest.approx(6.005, abs=1e-3)
    d = diagnose(rec, TwinParams(), progress=False)
    assert d.recalibrated['body.lower_mass'] > 1.1
    assert (d.verdict, d.culprits) == ('effect', ['feet_on_footrest']), (d.steps, d.rejected)
    step = d.steps[0]
    assert step['drift_test'] == 'mass'
    t = step['mass_test']['body.lower_mass']
    assert t['z_before'] >= 2.0 and abs(t['z_after']) < 2.0
    assert step['params']['posture.footrest_mass'] == pytest.approx(true_mass, rel=0.2)
    assert d.to_json()['blind_spots'] == []
    from seat_twin.gap.report import summary
    assert 'credited for the mass it stands in for (body.lower_mass +3.0 sigma' in summary(d)
