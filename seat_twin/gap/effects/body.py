"""Body and seat effects: softening of the lower-body connector, mass of the mobile part."""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from seat_twin.gap.effects import register
from seat_twin.gap.fitting import Effect, FitContext, Param, clip, fit_scalar
from seat_twin.gap.model import Augmentation

SOFT = 'body.softening'
SEAT_MASS = 'seat.mass'


def _overrides(base: Augmentation, params: dict) -> Augmentation:
    return base.with_({k: clip(k, v) for k, v in params.items()})


def fit_body_softening(ctx: FitContext):
    """Fit the softening s [1/m²] of the lower-body connector, force K1 x / sqrt(1 + s x²).

    Log grid 10³-10⁸ (and 0), then bounded minimisation in log10 s (paper §3.2.3).
    """
    s0 = ctx.nominal.body_softening
    grid = [0.0] + [10.0 ** e for e in np.arange(3.0, 8.01, 0.5)]
    grid = [g for g in grid if abs(g - s0) > 1e-9 * max(1.0, s0)]

    def mk(v):
        return _overrides(ctx.base, {SOFT: v})
    js = [ctx.j(mk(g)) for g in grid]
    i = int(np.argmin(js))
    v, j = grid[i], js[i]
    # for large s the connector force K1/sqrt(s) vanishes and J reaches a plateau: refine
    # around the best grid point and around the start of the plateau it may sit on
    i_start = next(k for k, jk in enumerate(js) if jk <= 1.05 * js[i])
    for k in sorted({i, i_start}):
        if grid[k] <= 0:
            continue
        lo = grid[k - 1] if k > 0 and grid[k - 1] > 0 else grid[k] / 3.2
        hi = grid[k + 1] if k + 1 < len(grid) else grid[k] * 3.2
        res = optimize.minimize_scalar(lambda u: ctx.j(mk(10.0 ** u)),
                                       bounds=(math.log10(lo), math.log10(hi)),
                                       method='bounded', options={'xatol': 1e-3,
                                                                  'maxiter': 20})
        v2, j2 = 10.0 ** float(res.x), float(res.fun)
        if j2 < j:
            v, j = v2, j2
    return BODY_SOFTENING.make_fit(ctx, {SOFT: clip(SOFT, v)}, j)


def fit_seat_mass(ctx: FitContext):
    """Fit the mass M0 [kg] of the suspension's mobile part (log search, ×0.2-×4)."""
    m0 = ctx.nominal.seat_mass
    grid = [m0 * f for f in (0.3, 0.5, 0.7, 0.85, 1.2, 1.45, 1.8, 2.4, 3.2)]
    m, j = fit_scalar(ctx, lambda m: _overrides(ctx.base, {SEAT_MASS: m}), grid, 0.2 * m0,
                      4.0 * m0, log=True)
    return SEAT_MASS_EFFECT.make_fit(ctx, {SEAT_MASS: clip(SEAT_MASS, m)}, j)


BODY_SOFTENING = register(Effect(
    'body_softening', 'body', 'lower-body connector softening with displacement',
    (Param(SOFT, '1/m^2', 1.0, 1e9, log=True),), _overrides, fit_body_softening,
    'softening'))
SEAT_MASS_EFFECT = register(Effect(
    'seat_mass', 'body', 'mass of the suspension mobile part M0 different',
    (Param(SEAT_MASS, 'kg', 0.5, 200.0, log=True),), _overrides, fit_seat_mass, 'mass',
    stands_in_for=(SEAT_MASS,)))
