"""Dominant first: an effect's size is the smaller of its size on top and alone.

What it does on top of the others, and alone (:func:`seat_twin.gap.diagnose.effect_sizes`), as
the validation defines its dominant effect.

Closed form on one channel y(t) of the nominal twin carrying a gain g and a lag τ (both act
on the recorded output, so no simulation beyond y is needed to derive the answer):

- the gain alone changes y by (g − 1) y; on top of the lag by (g − 1) y(t − τ): the same
  variance, to the held edge samples;
- the lag alone changes y by y(t − τ) − y(t); on top of the gain by g (y(t − τ) − y(t)):
  g² times the variance alone, so its size is the part alone.

Each mean square is var(·) / s_c² over the one channel scored.
"""
from __future__ import annotations

import numpy as np
import pytest

from seat_twin.gap.diagnose import effect_sizes
from seat_twin.gap.model import Augmentation, predict, shift
from seat_twin.model.params import TwinParams

FS_HZ = 250.0
GAIN = 1.4
LAG_S = 0.012
CHANNEL = 'seat_accel'
SCALE = 0.7    # s_c, any positive value [m/s²]


def test_size_is_the_smaller_of_on_top_and_alone():
    rng = np.random.default_rng(3)
    floor_x = rng.normal(0.0, 1.0, int(20 * FS_HZ))
    p = TwinParams()

    def pred(aug):
        return predict(p, aug, floor_x, FS_HZ, [CHANNEL])
    y = pred(Augmentation())[CHANNEL]
    steps = [{'effect': 'sensor_gain', 'params': {'channel': CHANNEL, 'gain': GAIN}},
             {'effect': 'sensor_delay', 'params': {'channel': CHANNEL, 'delay_s': LAG_S}}]
    gain, lag = effect_sizes(steps, {}, pred, [CHANNEL], {CHANNEL: SCALE})
    lag_alone = float(np.var(shift(y, FS_HZ, LAG_S) - y)) / SCALE ** 2
    gain_alone = float(np.var((GAIN - 1.0) * y)) / SCALE ** 2
    assert lag['alone'] == pytest.approx(lag_alone, rel=1e-9)
    assert lag['on_top'] == pytest.approx(GAIN ** 2 * lag_alone, rel=1e-9)
    assert lag['size'] == lag['alone']
    assert gain['alone'] == pytest.approx(gain_alone, rel=1e-9)
    # on top of the lag: (g − 1) y(t − τ), whose variance differs from that of (g − 1) y only
    # by the few samples the lag holds at the start (3 of 5000)
    assert gain['on_top'] == pytest.approx(gain_alone, rel=2e-3)
    assert gain['size'] == min(gain['on_top'], gain['alone'])
