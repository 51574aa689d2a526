"""The fitting rate of the gap diagnosis does not depend on the stamps' jitter.

A 500 Hz DAQ whose rate is estimated from jittered stamps gives 499.99998 Hz on one record
and 500.0000068 Hz on the next (values measured on validation bags); both must be fitted at
250 Hz. A rate 200 ppm off a multiple is a different rate and keeps its own factor.
"""
import numpy as np
import pytest

from seat_twin.gap.fitting import FIT_FS_MAX_HZ, build_context, decimation_factor
from seat_twin.gap.rig import RigRecord
from seat_twin.gap.where import channel_scales
from seat_twin.model.params import TwinParams


@pytest.mark.parametrize('fs_hz, factor', [
    (500.0, 2), (500.0000068, 2), (499.99998, 2), (499.99, 2), (499.9, 1),
    (250.0, 1), (249.99, 1), (200.0, 1), (1000.0, 4), (999.95, 4), (750.0, 3), (2000.0, 8)])
def test_decimation_factor_is_the_nominal_multiple(fs_hz, factor):
    assert decimation_factor(fs_hz) == factor


def test_records_a_few_ppm_either_side_of_500_hz_are_fitted_at_250_hz():
    nominal = TwinParams()
    rng = np.random.default_rng(0)
    rates = []
    for fs in (499.99998, 500.0000068):
        n = int(30 * fs)
        fx = rng.normal(0.0, 1.0, n)
        rec = RigRecord(fs, fx, None, {'seat_accel': 0.5 * fx})
        ctx = build_context(nominal, rec, channel_scales(rec, 80.0))
        rates.append(ctx.fs_hz)
    assert rates == pytest.approx([FIT_FS_MAX_HZ, FIT_FS_MAX_HZ], rel=1e-6)
