"""The one sample-rate estimator (seat_twin.bags.rate) against the truth of synthetic clocks.

The stamps are made the way rigs make them: an exact DAQ grid, float64 epoch seconds turned
into ns in float64 (steps of 256 ns near 1.7e18 ns, i.e. ±128 ns, as in issue 13), host
jitter (σ 50 µs, 1 % of samples 2 ms late), a clock 3 ppm off nominal, lost samples and gaps.
The truth is the rate the stamps were generated with; the precision bound is the least-squares
slope's standard deviation σ √12 / N^1.5 (independent of the code).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from seat_twin.bags.rate import (
    FIRST_ESTIMATE_SAMPLES,
    REFINE_AT,
    RateTracker,
    fit_rate,
    missing_samples,
    sample_rate,
)
from seat_twin.errors import SignalError

EPOCH_S = 1.7e9          # 2023-11: float64 ns since the epoch have a 256 ns step here


def daq_stamps(n, fs, *, ppm=0.0, jitter_s=0.0, late_frac=0.0, late_s=2e-3, seed=0,
               float_epoch=True):
    """Return (stamps ns, true rate Hz) of a clock ``ppm`` fast, stamped by a host."""
    rng = np.random.default_rng(seed)
    true_fs = fs * (1.0 + ppm * 1e-6)
    t = EPOCH_S + np.arange(n) / true_fs
    if jitter_s:
        t = t + rng.normal(0.0, jitter_s, n)
    if late_frac:
        t = t + np.where(rng.random(n) < late_frac, late_s, 0.0)
    if float_epoch:                       # what a driver that stamps with time.time() sends
        return (t * 1e9).astype(np.int64), true_fs
    return np.rint((t - EPOCH_S) * 1e9).astype(np.int64) + int(EPOCH_S) * 10**9, true_fs


def test_exact_grid_gives_the_exact_rate():
    for period in (2_000_000, 1_000_000, 5_000_000):
        t = 1_136_073_600_000_000_000 + np.arange(5000, dtype=np.int64) * period
        est = fit_rate(t)
        assert est.fs_hz == 1e9 / period          # exact integer sums, one rounding
        assert (est.n_outliers, est.n_missing, est.residual_rms_ns) == (0, 0, 0.0)
    assert sample_rate(t, declared_hz=250.0).fs_hz == 250.0
    assert sample_rate(t, declared_hz=250.0).source == 'declared'
    assert sample_rate(t).source == 'estimated'


@pytest.mark.parametrize('fs', [500.0, 1000.0])
def test_float64_epoch_quantisation(fs):
    t, truth = daq_stamps(20000, fs)
    q = np.diff(t)
    assert q.min() < 1e9 / fs - 100 and q.max() > 1e9 / fs + 100   # the steps really jitter
    med = 1e9 / np.median(q)                                       # the old formula
    est = fit_rate(t)
    # quantisation noise ±128 ns uniform (σ 74 ns) on 20 000 samples: σ√12/N^1.5 = 9e-5 ns
    # of the period, 5e-11 relative; 1 ppm is 2e4 σ. The median step, the old estimator, is
    # 64 ppm off at both rates (499.968 Hz at 500 Hz, as issue 13 reports).
    assert abs(est.fs_hz / truth - 1) < 1e-9
    assert abs(med / truth - 1) == pytest.approx(64e-6, rel=0.01)   # measured 64.004 ppm


@pytest.mark.parametrize('fs', [500.0, 1000.0])
def test_host_jitter_late_samples_and_drift_within_1_ppm(fs):
    n = REFINE_AT[-1]
    for seed in range(3):
        t, truth = daq_stamps(n, fs, ppm=3.0, jitter_s=50e-6, late_frac=0.01, seed=seed)
        est = fit_rate(t)
        # σ 50 µs, N = 65 536: σ√12/N^1.5 = 1.0e-8 s per sample period, 5e-9 of 2 ms:
        # 1 ppm is > 100 σ; a 3 ppm clock is told from nominal
        assert abs(est.fs_hz / truth - 1) < 1e-6, (seed, est)
        assert abs(est.fs_hz / fs - 1) > 2e-6


def test_precision_follows_the_least_squares_bound():
    """The spread over seeds is the closed-form slope deviation σ √12 / N^1.5 (± 50 %)."""
    fs, n, sigma = 500.0, 4096, 50e-6
    errs = []
    for seed in range(40):
        t, truth = daq_stamps(n, fs, jitter_s=sigma, seed=100 + seed, float_epoch=False)
        errs.append(fit_rate(t).fs_hz / truth - 1)
    bound = sigma * math.sqrt(12) / n ** 1.5 * fs      # relative rate error of the slope
    assert 0.5 * bound < np.std(errs) < 1.5 * bound, (np.std(errs), bound)
    assert abs(np.mean(errs)) < 3 * bound / math.sqrt(40)


def test_missing_samples_and_gaps_do_not_bias_the_rate():
    rng = np.random.default_rng(3)
    n = 30000
    t, truth = daq_stamps(n, 500.0, ppm=-3.0, float_epoch=False)
    keep = rng.random(n) > 0.1                       # 10 % lost at random
    keep[10000:11000] = False                        # and a 2 s hole
    est = fit_rate(t[keep])
    assert abs(est.fs_hz / truth - 1) < 1e-9
    assert est.n_missing == int((~keep[np.flatnonzero(keep)[0]:np.flatnonzero(keep)[-1]]).sum())
    miss = missing_samples(t[keep], truth)
    assert int(miss.sum()) == est.n_missing


def test_stamps_that_jump_are_outliers_and_backwards_ones_ignored():
    t = 10**18 + np.arange(3000, dtype=np.int64) * 2_000_000
    t[[100, 900, 2000]] += 700_000                    # 0.35 periods late: off the grid
    t = np.insert(t, 1500, t[1400])                   # a stamp going back
    est = fit_rate(t)
    assert est.n_outliers == 3 and est.n_stamps == 3000
    assert est.fs_hz == 500.0
    with pytest.raises(SignalError, match='at least 2 increasing stamps'):
        fit_rate([5, 5, 4])


def test_tracker_is_a_function_of_the_prefix_only():
    t, _ = daq_stamps(70000, 1000.0, ppm=3.0, jitter_s=50e-6, late_frac=0.01, seed=7)
    rng = np.random.default_rng(1)
    ways = []
    for chunking in ('one', 'random', 'small'):
        tr = RateTracker()
        rates = []
        i = 0
        while i < t.size:
            m = {'one': t.size, 'random': int(rng.integers(1, 3000)), 'small': 7}[chunking]
            tr.add(t[i:i + m])
            i += m
            if tr.ready:
                rates.append(tr.take(tr.n_added - tr.n_taken))
        ways.append(np.concatenate(rates))
    np.testing.assert_array_equal(ways[0], ways[1])
    np.testing.assert_array_equal(ways[0], ways[2])
    rates = ways[0]
    # the documented schedule: first estimate from the first 64 stamps, refits on prefixes
    assert rates[0] == fit_rate(t[:FIRST_ESTIMATE_SAMPLES]).fs_hz
    edges = [0, *REFINE_AT, t.size]
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        want = fit_rate(t[:FIRST_ESTIMATE_SAMPLES if k == 0 else a]).fs_hz
        assert np.all(rates[a:b] == want), k
    assert tr.final and tr._stamps == []             # stamps no longer kept (bounded memory)
    assert len(tr.schedule) == 1 + len(REFINE_AT)


def test_tracker_declared_rate_and_short_streams():
    tr = RateTracker(declared_hz=512.0)
    tr.add([1, 2, 3])
    assert tr.ready and tr.final and list(tr.take(3)) == [512.0] * 3
    tr = RateTracker()
    tr.add(10**9 + np.arange(10) * 2_000_000)
    assert not tr.ready
    assert tr.finish() and tr.fs_hz == 500.0           # end of stream: fitted on what there is
    tr = RateTracker()
    tr.add([7])
    assert not tr.finish() and not tr.ready            # one stamp: no rate
