"""The candidates of the gap diagnosis can be fitted from several threads.

A fit changes nothing of the :class:`~seat_twin.gap.fitting.FitContext` it is given (each
thread takes a :meth:`~seat_twin.gap.fitting.FitContext.fork`), the simulation cache is safe
to share, and the stepper releases the GIL. The reference for every fit is the same fit run
serially in this process: thread-safety means the same numbers to the last bit.
"""
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from seat_twin.gap import truth as T
from seat_twin.gap.effects import REGISTRY
from seat_twin.gap.fitting import SimCache, build_context, calibrate_nuisance, refit_jointly
from seat_twin.gap.model import Augmentation
from seat_twin.gap.rig import CHANNELS, RigRecord
from seat_twin.gap.where import channel_scales
from seat_twin.model.params import TwinParams

FS = 250.0
N = int(24 * FS)


def _ctx():
    nominal = TwinParams()
    _name, x, z = next(p for p in T.excitation_pool() if p[0] == 'quarry_work_cycle_15min')
    s = 2 * int(120 * FS)
    ax, az = x[s:s + 2 * N:2].copy(), z[s:s + 2 * N:2].copy()
    # a friction change on a rig whose suspension stiffness is 20 % high: the fits have
    # something to find, and the re-calibration something to absorb
    spec = {'overrides': {'suspension.friction_coefficient': 0.03,
                          'suspension.stiffness': 1.2 * nominal.suspension_stiffness}}
    y = T.truth_outputs(nominal, spec, ax, az, FS, list(CHANNELS))
    rec = RigRecord(FS, ax, az, y)
    return build_context(nominal, rec, channel_scales(rec, nominal.body_mass_on_seat
                                                      + nominal.seat_mass))


def test_cache_keeps_the_newest_entries_and_counts_every_run():
    c = SimCache(size=4)
    for k in range(7):
        c.put(k, [k])
    assert [c.get(k) for k in range(7)] == [None, None, None, [3], [4], [5], [6]]
    assert c.runs == 7


def test_cache_shared_by_threads_stays_bounded_and_consistent():
    c = SimCache(size=16)
    errors = []

    def work(seed):
        rng = np.random.default_rng(seed)
        try:
            for key in rng.integers(0, 40, 2000):
                got = c.get(int(key))
                if got is not None and got != [int(key)]:
                    errors.append((int(key), got))
                c.put(int(key), [int(key)])
        except Exception as exc:  # noqa: BLE001 - any error is the failure reported
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(s,)) for s in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert c.runs == 8 * 2000
    assert len(c._entries) <= 16


def test_fork_shares_data_and_cache_not_the_base():
    ctx = _ctx()
    other = Augmentation({'suspension.stiffness': 5000.0})
    f = ctx.fork(base=other)
    assert f.base is other and ctx.base == Augmentation()
    assert f.cache is ctx.cache and f.chunks is ctx.chunks
    n0 = ctx.n_evals
    f.j(other)
    assert ctx.n_evals == n0 + 1     # counted once, for both


def test_joint_refit_leaves_the_context_as_it_was():
    ctx = _ctx()
    base, _j = calibrate_nuisance(ctx, Augmentation, {}, max_nfev=4)
    ctx.base = Augmentation(dict(base))
    before = ctx.base
    fit = REGISTRY['slide_friction'].fit(ctx)
    refit_jointly(ctx, fit, REGISTRY['slide_friction'], max_nfev=2)
    assert ctx.base is before


def test_fits_from_two_threads_equal_the_serial_fits():
    ctx = _ctx()
    names = ['slide_friction', 'damper_asymmetry', 'seat_mass', 'sensor_delay']
    serial = [REGISTRY[e].fit(ctx.fork()) for e in names]
    ctx2 = _ctx()                       # a fresh cache: every simulation is run again
    with ThreadPoolExecutor(2) as pool:
        threaded = list(pool.map(lambda e: REGISTRY[e].fit(ctx2.fork()), names))
    for a, b in zip(serial, threaded, strict=True):
        assert a.params == b.params and a.train_j == b.train_j, (a, b)
    # the friction fit found the level (a check that the fits did their work)
    assert serial[0].params['suspension.friction_coefficient'] == pytest.approx(0.03, rel=0.3)
