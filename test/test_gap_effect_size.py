"""Dominant first: an effect's size, by the validation's measure of a change.

:func:`seat_twin.gap.diagnose.effect_sizes` takes, for each attributed effect, the smaller of
what it does on top of the others and alone, each as var(y_a − y_b) / max(std y_a, std y_b)²
on the channels scored (:func:`seat_twin.gap.where.change_size`), as the validation defines
its dominant effect.

Closed forms on one channel y(t) of the nominal twin (the sensor effects act on the recorded
output, so no simulation beyond y is needed to derive the answers):

- a gain g changes y by (g − 1) y, so its size is (g − 1)² / max(g, 1)²: a gain g and a
  gain 1/g are changes of one size, (1 − g)² for g < 1. Normalised by the recorded channel
  instead (g y), a gain below 1 would be inflated by 1/g² against the effects beside it;
- a lag τ changes y by y(t − τ) − y(t); on top of a gain g by g (y(t − τ) − y(t)), against a
  signal g times larger: the same size on top and alone;
- min(on top, alone), with two effects that cancel: a pred in which gains g_a and g_b of two
  sensors both act on one channel as y (g_a + g_b − 1). With g_a = 1.5, g_b = 0.5 the full
  model is the bare twin; alone, g_a has size (0.5/1.5)² = 1/9 and on top (y against
  0.5 y) 1/4; g_b alone 1/4 and on top (y against 1.5 y) 1/9. Each effect's size is 1/9,
  one through its part alone, the other through its part on top.
"""
from __future__ import annotations

import numpy as np
import pytest

from seat_twin.gap.diagnose import effect_sizes
from seat_twin.gap.model import Augmentation, predict, shift
from seat_twin.model.params import TwinParams

FS_HZ = 250.0
LAG_S = 0.012
CHANNEL = 'seat_accel'
NO_FLOORS: dict = {}


def _twin():
    rng = np.random.default_rng(3)
    floor_x = rng.normal(0.0, 1.0, int(20 * FS_HZ))
    p = TwinParams()

    def pred(aug):
        return predict(p, aug, floor_x, FS_HZ, [CHANNEL])
    return pred, pred(Augmentation())[CHANNEL]


def _gain(g, channel=CHANNEL):
    return {'effect': 'sensor_gain', 'params': {'channel': channel, 'gain': g}}


@pytest.mark.parametrize('g', [0.78, 1.0 / 0.78, 1.4])
def test_a_gain_has_the_size_of_its_change_against_the_larger_signal(g):
    pred, _y = _twin()
    (size,) = effect_sizes([_gain(g)], {}, pred, [CHANNEL], NO_FLOORS)
    expect = (g - 1.0) ** 2 / max(g, 1.0) ** 2
    assert size['alone'] == pytest.approx(expect, rel=1e-9)
    assert size['on_top'] == pytest.approx(expect, rel=1e-9)
    if g < 1.0:   # the gain g and the gain 1/g: one size, (1 − g)²
        assert size['size'] == pytest.approx((1.0 - g) ** 2, rel=1e-9)


def test_a_lag_on_top_of_a_gain_has_its_size_alone():
    pred, y = _twin()
    g = 0.8
    steps = [_gain(g), {'effect': 'sensor_delay',
                        'params': {'channel': CHANNEL, 'delay_s': LAG_S}}]
    gain, lag = effect_sizes(steps, {}, pred, [CHANNEL], NO_FLOORS)
    y_lag = shift(y, FS_HZ, LAG_S)
    lag_alone = float(np.var(y_lag - y)) / max(np.std(y_lag), np.std(y)) ** 2
    assert lag['alone'] == pytest.approx(lag_alone, rel=1e-9)
    assert lag['on_top'] == pytest.approx(lag_alone, rel=1e-9)
    assert gain['alone'] == pytest.approx((1.0 - g) ** 2, rel=1e-9)
    # on top of the lag: (g − 1) y(t − τ) against y(t − τ), exactly the same ratio
    assert gain['on_top'] == pytest.approx((1.0 - g) ** 2, rel=1e-9)


def test_size_is_the_smaller_of_on_top_and_alone():
    _pred, y = _twin()

    def pred(aug):
        g = dict(aug.gains)
        return {CHANNEL: y * (g.get('sensor_a', 1.0) + g.get('sensor_b', 1.0) - 1.0)}
    a, b = effect_sizes([_gain(1.5, 'sensor_a'), _gain(0.5, 'sensor_b')], {}, pred, [CHANNEL],
                        NO_FLOORS)
    assert a['alone'] == pytest.approx(1 / 9, rel=1e-12)
    assert a['on_top'] == pytest.approx(1 / 4, rel=1e-12)
    assert b['alone'] == pytest.approx(1 / 4, rel=1e-12)
    assert b['on_top'] == pytest.approx(1 / 9, rel=1e-12)
    assert a['size'] == pytest.approx(1 / 9, rel=1e-12)
    assert b['size'] == pytest.approx(1 / 9, rel=1e-12)


def test_a_floor_keeps_a_near_zero_channel_from_counting_large():
    _pred, y = _twin()
    tiny = 1e-6 * y / np.std(y)            # a channel both models hold near zero

    def pred(aug):
        return {CHANNEL: tiny * dict(aug.gains).get(CHANNEL, 1.0)}
    floor = 1e-3
    (size,) = effect_sizes([_gain(1.5)], {}, pred, [CHANNEL], {CHANNEL: floor})
    # var(0.5 tiny) / floor², not (0.5/1.5)²
    assert size['size'] == pytest.approx(0.25e-12 / floor ** 2, rel=1e-9)
