"""The vectorised input guard equals a sample-by-sample reading of its documented policy.

The reference below is a plain loop over the samples written from the policy in the module
docstring of :mod:`seat_twin.graph.guard` (its first pass is the guard's first
implementation); the vectorised guard must give the same segments, values, flags, rates and
counters on streams with every anomaly (NaN/inf, gaps, duplicates and stamps going backwards,
restarts, lost sequence numbers), fed in random chunks, with the rate given or estimated. With
the rate estimated, the reference applies the rate schedule of :mod:`seat_twin.bags.rate`
as documented there: per source run, the fit of the first 64 kept stamps up to sample 256,
then the fit of the first R stamps from sample R on (R = 256, 1024, ...), or the fit of all of
them when the run is shorter than 64.
"""
import math

import numpy as np
import pytest

from seat_twin.bags.rate import FIRST_ESTIMATE_SAMPLES, REFINE_AT, fit_rate
from seat_twin.graph.guard import InputGuard


def _rates(stamps, fs_hz):
    """Rate of each kept sample of one source run (declared, or the documented schedule)."""
    n = len(stamps)
    if fs_hz:
        return [fs_hz] * n
    t = np.asarray(stamps, dtype=np.int64)
    if n < 2:
        return [None] * n
    if n < FIRST_ESTIMATE_SAMPLES:
        return [fit_rate(t).fs_hz] * n
    fits = {r: fit_rate(t[:r]).fs_hz for r in (FIRST_ESTIMATE_SAMPLES, *REFINE_AT) if r <= n}
    out = []
    for i in range(n):
        done = [r for r in REFINE_AT if r <= i]
        out.append(fits[done[-1] if done else FIRST_ESTIMATE_SAMPLES])
    return out


def reference_guard(t, v, fs_hz, nan_policy, gap_factor=1.5, restart_s=1.0,
                    loss_from_stamps=False, seq=None):
    """Return ([(stamps, values, held, restart, rates)], counters dict) for one stream."""
    c = dict(samples_in=0, samples_out=0, nonfinite=0, held=0, skipped=0, gaps=0, gap_s=0.0,
             max_gap_s=0.0, missing=0, lost=0, backwards=0, restarts=0, no_rate=0)
    # pass 1, rate-free: runs of kept samples (stamp, value, held, passed on, step or None)
    runs, cur, last, last_finite = [], [], None, 0.0
    for ti, vi in zip(t.tolist(), v.tolist(), strict=True):
        c['samples_in'] += 1
        step = None
        if last is not None:
            step = ti - last
            if step <= 0:
                if -step > restart_s * 1e9:
                    c['restarts'] += 1
                    runs.append(cur)
                    cur, last, step = [], None, None
                else:
                    c['backwards'] += 1
                    c['nonfinite'] += not math.isfinite(vi)
                    continue
        last = ti
        held, out = False, True
        if math.isfinite(vi):
            last_finite = vi
        else:
            c['nonfinite'] += 1
            held = True
            if nan_policy == 'skip':
                c['skipped'] += 1
                out = False
            else:
                c['held'] += 1
                vi = last_finite
        cur.append((ti, vi, held, out, step))
    runs.append(cur)
    if seq is not None:            # every skipped sequence number is lost; a new run from 0
        prev = -1
        for s in seq.tolist():
            c['lost'] += s - prev - 1 if s > prev else s
            prev = s
    # pass 2: the rate of every kept sample, gaps, segments
    segs = []
    for k, run in enumerate(runs):
        rates = _rates([r[0] for r in run], fs_hz)
        if run and rates[0] is None:
            c['no_rate'] += len(run)
            continue
        seg = ([], [], [], k > 0, [])
        for (ti, vi, held, out, step), fs in zip(run, rates, strict=True):
            period = 1e9 / fs
            if step is not None and step > gap_factor * period:
                c['gaps'] += 1
                c['gap_s'] += (step - period) * 1e-9
                c['max_gap_s'] = max(c['max_gap_s'], step * 1e-9)
                c['missing'] += round(step / period) - 1
                c['lost'] += (round(step / period) - 1) if (loss_from_stamps and seq is None) \
                    else 0
            if out:
                for lst, val in zip(seg, (ti, vi, held, None, fs), strict=True):
                    if lst is not seg[3]:
                        lst.append(val)
        if seg[0]:
            segs.append(seg)
    c['samples_out'] = sum(len(s[0]) for s in segs)
    return segs, c


def anomalous_stream(rng, n):
    t = np.cumsum(np.full(n, 2_000_000)).astype(np.int64)          # 500 Hz
    v = rng.normal(size=n)
    for _ in range(5):                                               # time gaps
        t[rng.integers(1, n):] += rng.integers(3_000_000, 50_000_000)
    for _ in range(5):                                               # duplicates / backwards
        i = rng.integers(1, n)
        t[i] = t[i - 1] - rng.integers(0, 5_000_000)
    for _ in range(2):                                               # restarts (> 1 s back)
        t[rng.integers(1, n):] -= rng.integers(1_500_000_000, 3_000_000_000)
    v[rng.random(n) < 0.05] = np.nan
    v[rng.integers(0, n, 3)] = np.inf
    return t, v


def _join(got):
    """Chunking and rate changes may split a segment: join the parts without a restart flag."""
    joined = []
    for s in got:
        rates = np.full(len(s), s.fs_hz)
        if joined and not s.restart:
            p = joined[-1]
            joined[-1] = (np.r_[p[0], s.stamp_ns], np.r_[p[1], s.values], np.r_[p[2], s.held],
                          p[3], np.r_[p[4], rates])
        else:
            joined.append((s.stamp_ns, s.values, s.held, s.restart, rates))
    return joined


@pytest.mark.parametrize('fs_hz', [500.0, None])
@pytest.mark.parametrize('nan_policy', ['hold', 'skip'])
def test_vectorised_guard_equals_the_sample_loop(nan_policy, fs_hz):
    rng = np.random.default_rng(7)
    for trial in range(150 if fs_hz else 60):
        n = int(rng.integers(2, 400 if fs_hz else 1500))
        t, v = anomalous_stream(rng, n)
        if not fs_hz and trial % 3 == 0:        # host-stamped: jitter on top of the anomalies
            t = t + rng.integers(-60_000, 60_000, n)
        loss = bool(trial % 2)
        guard = InputGuard(fs_hz=fs_hz, nan_policy=nan_policy, loss_from_stamps=loss)
        cuts = np.sort(rng.integers(0, n, rng.integers(0, 6)))
        got = []
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, n], strict=True):
            got += guard.push(t[a:b], v[a:b])
        got += guard.flush()
        want, counters = reference_guard(t, v, fs_hz, nan_policy, loss_from_stamps=loss)
        joined = [s for s in _join(got) if len(s[0])]
        want = [w for w in want if w[0]]
        # a restart whose first run was dropped (no rate) carries its flag to the next run
        assert [len(g[0]) for g in joined] == [len(w[0]) for w in want]
        for g, w in zip(joined, want, strict=True):
            np.testing.assert_array_equal(g[0], w[0])
            np.testing.assert_array_equal(g[1], w[1])
            np.testing.assert_array_equal(g[2], w[2])
            np.testing.assert_array_equal(g[4], w[4])
        got_c = guard.counters.as_dict()
        assert got_c.pop('gap_s') == pytest.approx(counters.pop('gap_s'), rel=1e-12, abs=1e-15)
        assert got_c == counters


def test_sequence_numbers_count_every_lost_sample():
    rng = np.random.default_rng(5)
    n = 3000
    seq = np.arange(n)
    keep = rng.random(n) > 0.07
    keep[:3] = False                                 # the first three never arrived either
    seq = np.r_[seq[keep], np.arange(40)]            # then the source restarts from 0
    t = np.r_[10**18 + np.flatnonzero(keep) * 2_000_000, 10**18 + np.arange(40) * 2_000_000]
    v = np.zeros(t.size)
    guard = InputGuard(fs_hz=500.0)
    cuts = np.sort(rng.integers(0, t.size, 8))
    for a, b in zip(np.r_[0, cuts], np.r_[cuts, t.size], strict=True):
        guard.push(t[a:b], v[a:b], seq=seq[a:b])
    want = int((~keep).sum())
    assert guard.counters.lost == want
    assert reference_guard(t, v, 500.0, 'hold', seq=seq)[1]['lost'] == want
    assert guard.counters.restarts == 1


def test_missing_stamps_are_lost_only_for_a_regular_clock():
    t = 10**18 + np.r_[np.arange(100), np.arange(103, 200), np.arange(1200, 1300)] * 2_000_000
    for loss, lost in ((False, 0), (True, 3 + 1000)):
        guard = InputGuard(fs_hz=500.0, loss_from_stamps=loss)
        guard.push(t, np.zeros(t.size))
        c = guard.counters
        assert (c.gaps, c.missing, c.lost) == (2, 1003, lost)
        assert c.gap_s == pytest.approx((3 + 1000) * 2e-3, abs=1e-12)


def test_a_source_of_one_sample_has_no_rate():
    t = np.array([10**18, 10**18 - 5 * 10**9, 10**18 - 5 * 10**9 + 2_000_000 * 3])
    segs = InputGuard().push(t, np.ones(3))
    guard = InputGuard()
    segs = guard.push(t, np.ones(3)) + guard.flush()
    c = guard.counters
    assert (c.restarts, c.no_rate, c.samples_out) == (1, 1, 2)
    assert len(segs) == 1 and segs[0].restart and segs[0].fs_hz == pytest.approx(500.0 / 3)


@pytest.mark.parametrize('fs_hz', [500.0, None])
@pytest.mark.parametrize('nan_policy', ['hold', 'skip'])
def test_sample_by_sample_pushes_equal_the_sample_loop(nan_policy, fs_hz):
    """Pushes of 1-3 samples (the live per-sample path) equal the sample loop too.

    Once the rate is known they go through the guard's plain-Python form; with the rate
    estimated the streams cross the refinements at 256 and 1024 samples.
    """
    rng = np.random.default_rng(11)
    for trial in range(40 if fs_hz else 12):
        n = int(rng.integers(2, 600 if fs_hz else 2500))
        t, v = anomalous_stream(rng, n)
        if not fs_hz and trial % 2 == 0:
            t = t + rng.integers(-60_000, 60_000, n)
        loss = bool(trial % 2)
        guard = InputGuard(fs_hz=fs_hz, nan_policy=nan_policy, loss_from_stamps=loss)
        got, a = [], 0
        while a < n:
            b = min(n, a + int(rng.integers(1, 4)))
            got += guard.push(t[a:b], v[a:b])
            a = b
        got += guard.flush()
        want, counters = reference_guard(t, v, fs_hz, nan_policy, loss_from_stamps=loss)
        joined = [s for s in _join(got) if len(s[0])]
        want = [w for w in want if w[0]]
        assert [len(g[0]) for g in joined] == [len(w[0]) for w in want]
        for g, w in zip(joined, want, strict=True):
            for k in (0, 1, 2, 4):
                np.testing.assert_array_equal(g[k], w[k])
        got_c = guard.counters.as_dict()
        assert got_c.pop('gap_s') == pytest.approx(counters.pop('gap_s'), rel=1e-12, abs=1e-15)
        assert got_c == counters


def test_plain_python_form_equals_the_vectorised_form_exactly(monkeypatch):
    """Pushes of 1-5 samples with and without the plain-Python form give the same result.

    Identical segments (restart flags included), rates and counters, bit for bit.
    """
    import seat_twin.graph.guard as G

    rng = np.random.default_rng(3)
    for trial in range(20):
        n = int(rng.integers(100, 3000))
        t, v = anomalous_stream(rng, n)
        t = t + rng.integers(-60_000, 60_000, n)
        cuts = np.cumsum(rng.integers(1, 6, n))
        cuts = np.r_[0, cuts[cuts < n], n]
        runs = []
        for small in (G.SMALL_PUSH, 0):
            monkeypatch.setattr(G, 'SMALL_PUSH', small)
            guard = InputGuard(fs_hz=None if trial % 2 else 500.0,
                               nan_policy=('hold', 'skip')[trial % 3 == 0],
                               loss_from_stamps=bool(trial % 4 == 1))
            segs = []
            for a, b in zip(cuts[:-1], cuts[1:], strict=True):
                segs += guard.push(t[a:b], v[a:b])
            segs += guard.flush()
            runs.append(([(s.stamp_ns.tolist(), s.values.tolist(), s.held.tolist(), s.restart,
                           s.fs_hz) for s in segs], guard.counters.as_dict(), guard.fs_hz))
        assert runs[0][0] == runs[1][0]
        assert runs[0][1:] == runs[1][1:]
