"""The validation's truth side: what counts as a visible effect, and what drift can absorb.

Numbers come from closed forms (a channel's mean and a pure gain) or from the construction
of the record (a change that lies inside the rig's drift ranges is, by definition,
reproducible by re-tuning the rig's values).
"""
import math

import numpy as np
import pytest

from seat_twin.gap import truth as T
from seat_twin.model.params import TwinParams

FS = 250.0


def _floor(seconds=20.0):
    pool = T.excitation_pool()
    _name, x, z = next(p for p in pool if p[0] == 'quarry_work_cycle_15min')
    n = int(seconds * FS)
    s = 2 * int(120 * FS)
    return x[s:s + 2 * n:2].copy(), z[s:s + 2 * n:2].copy()


def test_visibility_is_measured_about_the_channel_means():
    # every record channel carries an unknown DC offset, so a shifted mean is not a gap
    t = np.arange(5000) / FS
    y = np.sin(2 * np.pi * 1.3 * t)
    assert T._clean_gap({'a': y + 0.7}, {'a': y}) == pytest.approx(0.0, abs=1e-20)
    # a gain g: var((g - 1) y) / (g std y)^2 = ((g - 1) / g)^2
    g = 1.2
    assert T._clean_gap({'a': g * y + 0.3}, {'a': y}) == pytest.approx(((g - 1) / g) ** 2,
                                                                       rel=1e-9)


def test_a_change_inside_the_drift_ranges_is_absorbed_by_re_tuning(monkeypatch):
    nominal = TwinParams()
    ax, az = _floor()
    ch = ['seat_frame_accel', 'seat_accel', 'travel', 'seat_pan_force']
    spec = {'overrides': {'suspension.stiffness': nominal.suspension_stiffness * 1.3,
                          'body.c1': nominal.body_c1 * 0.8}}
    y = T.truth_outputs(nominal, spec, ax, az, FS, ch)
    y0 = T.truth_outputs(nominal, {}, ax, az, FS, ch)
    assert T._clean_gap(y, y0) > 3 * T.MIN_EFFECT_J      # plainly visible before re-tuning
    # the refit stops as soon as it is below the visibility limit ...
    assert T.absorbed_gap(nominal, nominal, {}, y, ax, az, FS, ch) < T.MIN_EFFECT_J
    # ... and, let run, re-tuning reproduces the record (both values are inside the ranges)
    monkeypatch.setattr(T, 'MIN_EFFECT_J', 0.0)
    left = T.absorbed_gap(nominal, nominal, {}, y, ax, az, FS, ch, max_nfev=30)
    assert left < 1e-5 * T._clean_gap(y, y0)    # measured 3e-6 of it


def test_re_tuning_cannot_reach_beyond_the_drift_ranges():
    # a stiffness x3 (log 1.10) lies beyond the range (|log| <= 0.6): re-tuning with all
    # other values held at the truth leaves at least what the edge of the range leaves
    nominal = TwinParams()
    ax, az = _floor()
    ch = ['seat_frame_accel', 'travel']
    y = T.truth_outputs(nominal.replace(**{'suspension.stiffness':
                                           nominal.suspension_stiffness * 3.0}),
                        {}, ax, az, FS, ch)
    edge = T.truth_outputs(nominal.replace(**{'suspension.stiffness':
                                              nominal.suspension_stiffness
                                              * math.exp(T.DRIFT_BOUND)}), {}, ax, az, FS, ch)
    left = T.absorbed_gap(nominal, nominal, {}, y, ax, az, FS, ch)
    assert left >= T.MIN_EFFECT_J
    assert left <= T._clean_gap(y, T.truth_outputs(nominal, {}, ax, az, FS, ch)) + 1e-12
    assert T._clean_gap(y, edge) > T.MIN_EFFECT_J    # the edge itself does not reproduce it


def test_a_validation_trial_records_what_re_tuning_leaves_of_its_effect():
    kw = dict(duration_s=20.0, effect='sensor_delay', fs_hz=FS, randomise=0.1,
              mass_uncertainty=0.05)
    plain = T.make_trial(np.random.default_rng(4), TwinParams(), **kw)
    trial = T.make_trial(np.random.default_rng(4), TwinParams(), retune=True, **kw)
    assert plain.info['gaps_after_retuning'] == {}          # bag make rig: not asked for
    assert trial.info['effect_gaps'] == plain.info['effect_gaps']   # the same draw
    left = trial.info['gaps_after_retuning']['sensor_delay']
    # re-tuning starts from the drifted rig, whose gap is the clean gap: it can only lower it
    assert 0.0 <= left <= trial.info['effect_gaps']['sensor_delay'] + 1e-12
