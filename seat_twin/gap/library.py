"""WHICH effect: the library of named model augmentations and their fits (GAP-DX steps 3-4).

Each candidate adds one or a few parameters to the nominal twin and fits them on the training
part of the record, on a decimated and possibly shortened copy (:class:`FitContext`): a coarse
grid first (the objective is non-smooth in stroke, friction and delay), then
``scipy.optimize.minimize_scalar`` (bounded) for one parameter or
``scipy.optimize.least_squares`` (trf, bounds) for two; discrete ones (postures) are
enumerated. The fitted augmentation is then scored on the held-out part by the caller.

Names (fixed, issue 9): see :data:`EFFECTS`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy import optimize

from seat_twin.gap.model import Augmentation, apply_output, shift, simulate_channels
from seat_twin.model.params import PARAMETERS, TwinParams

EFFECTS = ('slide_friction', 'end_stop', 'body_softening', 'backrest_contact', 'hands_on_wheel',
           'feet_on_footrest', 'seat_mass', 'damper_asymmetry', 'sensor_delay', 'sensor_gain',
           'vertical_coupling')

FIT_FS_MAX_HZ = 250.0   # fitting rate ceiling [Hz] (records are decimated to ≤ this)
FIT_MAX_S = 90.0        # at most this much training record is simulated per evaluation [s]
FIT_CHUNK_S = 30.0      # chunk length when the training part is longer than FIT_MAX_S [s]
WARMUP_S = 3.0          # discarded start of every chunk (the twin starts at rest) [s]
DELAY_MAX_S = 0.08      # sensor_delay search range ±[s]


@dataclass
class Chunk:
    floor_x: np.ndarray
    floor_z: np.ndarray | None
    meas: dict
    skip: int            # samples discarded at the start


@dataclass
class FitContext:
    """Training data for the fits: decimated chunks and a cache of simulations.

    ``scales`` are the channel normalisations of :func:`seat_twin.gap.where.channel_scales`.
    """

    nominal: TwinParams
    names: list
    scales: dict
    fs_hz: float
    chunks: list
    has_z: bool
    base: dict = field(default_factory=dict)   # re-calibrated nuisance values (flat names)
    n_evals: int = 0
    _cache: dict = field(default_factory=dict)

    def aug(self, overrides: dict | None = None, **kw) -> Augmentation:
        """Augmentation on top of the re-calibrated baseline (``base``)."""
        return Augmentation({**self.base, **(overrides or {})}, **kw)

    def sims(self, aug: Augmentation) -> list[dict]:
        key = aug.mechanical
        if key not in self._cache:
            p = aug.params(self.nominal)
            self._cache[key] = [simulate_channels(p, ch.floor_x, self.fs_hz, self.names,
                                                  ch.floor_z, aug.vertical_gamma)
                                for ch in self.chunks]
            self.n_evals += 1
            if len(self._cache) > 64:   # bounded memory on long records
                self._cache.pop(next(iter(self._cache)))
        return self._cache[key]

    def residual(self, aug: Augmentation) -> np.ndarray:
        """Concatenated normalised residual (y_meas − y_aug)/s_c over chunks and channels."""
        parts = []
        for ch, sim in zip(self.chunks, self.sims(aug)):
            out = apply_output(aug, sim, self.fs_hz)
            for c in self.names:
                parts.append((ch.meas[c][ch.skip:] - out[c][ch.skip:]) / self.scales[c])
        r = np.concatenate(parts)
        return r / math.sqrt(len(self.names))

    def j(self, aug: Augmentation) -> float:
        """Training gap J (mean NMSE over channels) of ``aug``."""
        r = self.residual(aug)
        return float(np.sum(r ** 2) / (r.size / len(self.names)))


def build_context(nominal: TwinParams, train, scales: dict, progress=None) -> FitContext:
    """Decimate the training :class:`~seat_twin.gap.rig.RigRecord` to ≤ FIT_FS_MAX_HZ and cut
    it into at most FIT_MAX_S of chunks spread over it."""
    from scipy import signal

    q = max(1, int(math.floor(train.fs_hz / FIT_FS_MAX_HZ + 1e-9)))
    fs = train.fs_hz / q

    def dec(v):
        if v is None:
            return None
        return signal.decimate(v, q, ftype='fir', zero_phase=True) if q > 1 else v.copy()

    fx, fz = dec(train.floor_x), dec(train.floor_z)
    meas = {c: dec(v) for c, v in train.channels.items()}
    n = fx.size
    warm = int(WARMUP_S * fs)
    if n / fs <= FIT_MAX_S + WARMUP_S:
        bounds = [(0, n)]
    else:
        k = int(math.ceil(FIT_MAX_S / FIT_CHUNK_S))
        L = int((FIT_CHUNK_S + WARMUP_S) * fs)
        starts = np.linspace(0, n - L, k).astype(int)
        bounds = [(s, s + L) for s in starts]
    chunks = [Chunk(fx[a:b], None if fz is None else fz[a:b], {c: v[a:b] for c, v in meas.items()},
                    warm) for a, b in bounds]
    return FitContext(nominal, list(train.channels), scales, fs, chunks, fz is not None)


# ------------------------------------------------------------------------- generic fitters
def _fit_scalar(ctx: FitContext, make: Callable[[float], Augmentation], grid, lo, hi,
                log: bool = False) -> tuple[float, float]:
    """Coarse grid then bounded scalar minimisation between the grid neighbours of the best
    point. Returns (value, training J). ``log``: search in log10 of the value (> 0)."""
    grid = sorted(set(float(g) for g in grid if lo <= g <= hi))
    js = [ctx.j(make(g)) for g in grid]
    i = int(np.argmin(js))
    a = grid[i - 1] if i > 0 else lo
    b = grid[i + 1] if i < len(grid) - 1 else hi
    if b <= a:
        return grid[i], js[i]
    if log:
        a, b = math.log10(max(a, 1e-12)), math.log10(b)
        f = lambda u: ctx.j(make(10.0 ** u))  # noqa: E731
    else:
        f = lambda u: ctx.j(make(u))  # noqa: E731
    res = optimize.minimize_scalar(f, bounds=(a, b), method='bounded',
                                   options={'xatol': 1e-3 * (b - a) + 1e-9, 'maxiter': 14})
    best = 10.0 ** res.x if log else float(res.x)
    if res.fun < js[i]:
        return best, float(res.fun)
    return grid[i], js[i]


def _clip(name: str, value: float) -> float:
    spec = PARAMETERS[name]
    lo = spec.low if spec.low is not None else -math.inf
    hi = spec.high if spec.high is not None else math.inf
    return float(min(max(value, lo), hi))


# ------------------------------------------------------------------------- nuisance set
#: parameters that can plausibly be wrong on any rig (GAP-DX step 1: log-multipliers of the
#: suspension and body stiffness/damping, backrest included — an incomplete set turns their
#: misfit into false alarms, note §4 run A)
NUISANCE = ('suspension.stiffness', 'suspension.damping', 'body.k1', 'body.c1', 'body.k2',
            'body.c2', 'backrest.k3', 'backrest.c3')
NUISANCE_BOUND = 0.6        # |log multiplier| ≤ 0.6 (×0.55 … ×1.8)
NUISANCE_PRIOR_SIGMA = 0.15  # weak prior: log-multiplier σ
NUISANCE_PRIOR_WEIGHT = 5e-5  # J cost of a 1-σ deviation (a twentieth of a 3 % noise floor)


def active_nuisance(p: TwinParams) -> list[str]:
    """The nuisance parameters that act in configuration ``p``."""
    out = []
    for n in NUISANCE:
        if n.startswith('suspension.') and p.suspension_locked:
            continue
        if n.startswith('backrest.') and not p.backrest_on:
            continue
        if n in ('body.k2', 'body.c2') and p.posture_backrest == 'whole':
            continue
        out.append(n)
    return out


def calibrate_nuisance(ctx: FitContext, make: Callable[[dict], Augmentation], start: dict,
                       max_nfev: int = 6) -> tuple[dict, float]:
    """Re-calibrate the nuisance set by output-error least squares on the training chunks
    (``scipy.optimize.least_squares``, trf, bounded log-multipliers, weak Gaussian prior).

    Args:
        make: nuisance overrides (flat name -> value) -> augmentation to simulate.
        start: starting nuisance values (flat names; missing = nominal).
        max_nfev: iteration budget (finite-difference Jacobians are not counted by scipy).

    Returns:
        (nuisance overrides, training J).
    """
    names = active_nuisance(make(start).params(ctx.nominal))
    if not names:
        return dict(start), ctx.j(make(start))
    nom = {n: float(getattr(ctx.nominal, n.replace('.', '_'))) for n in names}
    names = [n for n in names if nom[n] > 0]
    u0 = np.array([math.log(start.get(n, nom[n]) / nom[n]) for n in names])
    u0 = np.clip(u0, -NUISANCE_BOUND + 1e-6, NUISANCE_BOUND - 1e-6)
    n_t = sum(ch.floor_x.size - ch.skip for ch in ctx.chunks)
    w = math.sqrt(NUISANCE_PRIOR_WEIGHT * n_t) / NUISANCE_PRIOR_SIGMA

    def vals(u):
        return {**start, **{n: nom[n] * math.exp(x) for n, x in zip(names, u)}}

    def res(u):
        return np.concatenate([ctx.residual(make(vals(u))), w * u])
    try:
        r = optimize.least_squares(res, u0, bounds=(-NUISANCE_BOUND, NUISANCE_BOUND),
                                   diff_step=0.01, max_nfev=max_nfev, x_scale=0.1,
                                   method='trf')
        u = r.x
    except (ValueError, np.linalg.LinAlgError):
        u = u0
    best = vals(u)
    j = ctx.j(make(best))
    j0 = ctx.j(make(vals(u0)))
    if j0 <= j:
        return vals(u0), j0
    return best, j


#: candidates that change the model's structure (posture): always refitted jointly, from the
#: re-calibrated and from the configured nuisance values
STRUCTURAL = ('backrest_contact', 'hands_on_wheel', 'feet_on_footrest')


#: effect parameters searched in log (positive, scale-like); others linear
_LOG_PARAMS = ('seat.mass', 'posture.footrest_mass', 'suspension.stroke',
               'suspension.end_stop_stiffness', 'body.softening',
               'suspension.friction_coefficient')


def _effect_vector(aug: Augmentation, base: dict):
    """Continuous effect parameters of ``aug`` as (x0, lower, upper, rebuild(x, nuis))."""
    over = {k: v for k, v in aug.overrides.items() if k not in base}
    keys = [k for k, v in over.items() if isinstance(v, float) and not isinstance(v, bool)]
    x0, lo, hi = [], [], []
    for k in keys:
        spec = PARAMETERS[k]
        v = over[k]
        if k in _LOG_PARAMS:
            floor = 1e-3 if k == 'suspension.friction_coefficient' else 1e-9
            x0.append(math.log(max(v, floor)))
            lo.append(math.log(max(spec.low or floor, floor)))
            hi.append(math.log(spec.high))
        else:
            x0.append(v)
            lo.append(spec.low if spec.low is not None else -1e9)
            hi.append(spec.high if spec.high is not None else 1e9)
    extra = []
    if aug.vertical_gamma != 0.0:
        extra.append('gamma')
        x0.append(aug.vertical_gamma), lo.append(-1.5), hi.append(1.5)
    if aug.delay is not None:
        extra.append('delay')   # in ms, so that the finite-difference step is sub-ms
        x0.append(aug.delay[1] * 1e3), lo.append(-DELAY_MAX_S * 1e3), hi.append(DELAY_MAX_S * 1e3)
    if aug.gain is not None:
        extra.append('gain')
        x0.append(aug.gain[1]), lo.append(-5.0), hi.append(5.0)

    def rebuild(x, nuis):
        o = {**nuis, **over}
        for k, v in zip(keys, x):
            o[k] = _clip(k, math.exp(v) if k in _LOG_PARAMS else float(v))
        rest = list(x[len(keys):])
        g = rest.pop(0) if 'gamma' in extra else aug.vertical_gamma
        d = (aug.delay[0], float(rest.pop(0)) * 1e-3) if 'delay' in extra else aug.delay
        gn = (aug.gain[0], float(rest.pop(0))) if 'gain' in extra else aug.gain
        return Augmentation(o, float(g), d, gn)
    x0 = np.clip(np.array(x0, float), np.array(lo) + 1e-9, np.array(hi) - 1e-9)
    return x0, np.array(lo, float), np.array(hi, float), rebuild


def refit_jointly(ctx: FitContext, fit: 'Fit', max_nfev: int = 4) -> 'Fit':
    """GAP-DX step 4.2: joint output-error least squares of the nuisance log-multipliers and
    the effect's continuous parameters (``scipy.optimize.least_squares``, trf, bounds, weak
    prior on the nuisance) from two starts: the candidate fitted on the re-calibrated
    baseline, and the candidate fitted on the configured values (the baseline's
    re-calibration may have absorbed part of the effect, e.g. Ks raised to mimic friction).
    Posture candidates (:data:`STRUCTURAL`) get twice the budget. Keeps the best training
    gap (the fit itself when nothing improves)."""
    aug = fit.augmentation
    # start 1: the candidate fitted on the re-calibrated baseline
    starts = [(dict(ctx.base), fit)]
    if ctx.base:
        # start 2: the candidate fitted on the configured (nominal) values — the baseline's
        # re-calibration may have absorbed the effect and sit in the wrong valley
        old = ctx.base
        ctx.base = {}
        try:
            fit_nom = FITTERS[fit.effect](ctx)
        finally:
            ctx.base = old
        if fit_nom is not None:
            starts.append(({}, fit_nom))
    best_aug, best_j = aug, fit.train_j
    for base0, f0 in starts:
        x_eff, lo_eff, hi_eff, rebuild = _effect_vector(f0.augmentation, base0)
        names = active_nuisance(rebuild(x_eff, base0).params(ctx.nominal))
        nom = {n: float(getattr(ctx.nominal, n.replace('.', '_'))) for n in names}
        names = [n for n in names if nom[n] > 0]
        n_t = sum(ch.floor_x.size - ch.skip for ch in ctx.chunks)
        w = math.sqrt(NUISANCE_PRIOR_WEIGHT * n_t) / NUISANCE_PRIOR_SIGMA
        k = len(names)

        def build(x, names=names, nom=nom, k=k, rebuild=rebuild, base0=base0):
            nuis = {n: nom[n] * math.exp(u) for n, u in zip(names, x[:k])}
            return rebuild(x[k:], {**base0, **nuis})

        def res(x, build=build, w=w, k=k):
            return np.concatenate([ctx.residual(build(x)), w * x[:k]])

        lo = np.concatenate([np.full(k, -NUISANCE_BOUND), lo_eff])
        hi = np.concatenate([np.full(k, NUISANCE_BOUND), hi_eff])
        u0 = np.array([math.log(base0.get(n, nom[n]) / nom[n]) for n in names])
        x0 = np.clip(np.concatenate([u0, x_eff]), lo + 1e-9, hi - 1e-9)
        nfev = max_nfev * (2 if fit.effect in STRUCTURAL else 1)
        try:
            r = optimize.least_squares(res, x0, bounds=(lo, hi), diff_step=0.01,
                                       max_nfev=nfev, x_scale='jac', method='trf')
        except (ValueError, np.linalg.LinAlgError):
            continue
        cand = build(r.x)
        j = ctx.j(cand)
        if j < best_j:
            best_aug, best_j, best_fit = cand, j, f0
    if best_aug is aug:
        return fit
    nuis = {n: best_aug.overrides[n] for n in NUISANCE if n in best_aug.overrides}
    params = {}
    for key in best_fit.params:
        if key in best_aug.overrides:
            params[key] = best_aug.overrides[key]
        elif key == 'gamma':
            params[key] = best_aug.vertical_gamma
        elif key == 'delay_s':
            params[key] = best_aug.delay[1]
        elif key == 'gain':
            params[key] = best_aug.gain[1]
        else:
            params[key] = best_fit.params[key]
    return Fit(fit.effect, best_aug, params, best_j, nuisance=nuis)


# ------------------------------------------------------------------------- the candidates
@dataclass
class Fit:
    """Result of fitting one candidate on the training part."""

    effect: str
    augmentation: Augmentation
    params: dict
    train_j: float
    nuisance: dict | None = None   # re-calibrated baseline it was fitted on (None: ctx.base)


def fit_slide_friction(ctx: FitContext) -> Fit:
    """Friction level of the slide: coefficient μ (friction force = μ g × carried mass)."""
    name = 'suspension.friction_coefficient'
    mu0 = ctx.nominal.suspension_friction_coefficient
    grid = [0.0] + [mu0 * f for f in (0.25, 0.5, 0.75, 1.35, 2.0, 3.0, 4.5)] + [0.01, 0.2]
    mk = lambda v: ctx.aug({name: _clip(name, v)})  # noqa: E731
    v, j = _fit_scalar(ctx, mk, grid, 0.0, 1.0)
    return Fit('slide_friction', mk(v), {name: _clip(name, v)}, j)


def fit_end_stop(ctx: FitContext) -> Fit:
    """Stroke d [m] and buffer stiffness k_b [N/m] (grid, then least_squares on d, log10 k_b)."""
    p = ctx.nominal
    d0, k0 = p.suspension_stroke, max(p.suspension_end_stop_stiffness, 1.0)

    def mk(d, k):
        return ctx.aug({'suspension.stroke': _clip('suspension.stroke', d),
                             'suspension.end_stop_stiffness':
                                 _clip('suspension.end_stop_stiffness', k)})
    best = (math.inf, d0, k0)
    for fd in (0.35, 0.5, 0.65, 0.8, 0.9, 1.25, 1.7):
        for fk in (0.3, 1.0, 3.0):
            j = ctx.j(mk(d0 * fd, k0 * fk))
            if j < best[0]:
                best = (j, d0 * fd, k0 * fk)
    x0 = np.array([best[1] / d0, math.log10(best[2] / k0)])
    lb, ub = np.array([0.15, -1.5]), np.array([3.0, 1.5])
    x0 = np.clip(x0, lb + 1e-6, ub - 1e-6)
    try:
        res = optimize.least_squares(lambda x: ctx.residual(mk(x[0] * d0, k0 * 10 ** x[1])),
                                     x0, bounds=(lb, ub), diff_step=0.01, max_nfev=12,
                                     x_scale=[0.1, 0.3])
        d, k = res.x[0] * d0, k0 * 10 ** res.x[1]
        j = ctx.j(mk(d, k))
    except (ValueError, np.linalg.LinAlgError):
        j = math.inf
    if not j < best[0]:
        j, d, k = best
    aug = mk(d, k)
    return Fit('end_stop', aug, {k: aug.overrides[k] for k in
                                 ('suspension.stroke', 'suspension.end_stop_stiffness')}, j)


def fit_body_softening(ctx: FitContext) -> Fit:
    """Softening s [1/m²] of the lower-body connector, force K1 x / sqrt(1 + s x²) (§3.2.3)."""
    name = 'body.softening'
    s0 = ctx.nominal.body_softening
    grid = [0.0] + [10.0 ** e for e in np.arange(3.0, 8.01, 0.5)]
    grid = [g for g in grid if abs(g - s0) > 1e-9 * max(1.0, s0)]
    mk = lambda v: ctx.aug({name: _clip(name, v)})  # noqa: E731
    js = [ctx.j(mk(g)) for g in grid]
    i = int(np.argmin(js))
    v, j = grid[i], js[i]
    if v > 0:
        lo = grid[i - 1] if i > 0 and grid[i - 1] > 0 else v / 3.2
        hi = grid[i + 1] if i + 1 < len(grid) else v * 3.2
        v2, j2 = _fit_scalar(ctx, mk, [lo, v, hi], lo, hi, log=True)
        if j2 < j:
            v, j = v2, j2
    return Fit('body_softening', mk(v), {name: _clip(name, v)}, j)


def fit_backrest_contact(ctx: FitContext) -> Fit | None:
    """Back posture other than the configured one (off / lumbar / whole), enumerated."""
    p = ctx.nominal
    best = None
    for posture in ('off', 'lumbar', 'whole'):
        if posture == p.posture_backrest:
            continue
        if posture == 'whole' and p.posture_hands_on_wheel:
            continue
        if posture == 'lumbar' and p.backrest_transferred_mass >= p.body_upper_mass:
            continue
        aug = ctx.aug({'posture.backrest': posture})
        j = ctx.j(aug)
        if best is None or j < best.train_j:
            best = Fit('backrest_contact', aug, {'posture.backrest': posture}, j)
    return best


def fit_hands_on_wheel(ctx: FitContext) -> Fit | None:
    """Hands on the steering wheel toggled against the configuration."""
    p = ctx.nominal
    val = not p.posture_hands_on_wheel
    if val and p.posture_backrest == 'whole':
        return None
    aug = ctx.aug({'posture.hands_on_wheel': val})
    return Fit('hands_on_wheel', aug, {'posture.hands_on_wheel': val}, ctx.j(aug))


def fit_feet_on_footrest(ctx: FitContext) -> Fit:
    """Feet on the footrest toggled; with feet on, the footrest mass [kg] is fitted."""
    p = ctx.nominal
    val = not p.posture_feet_on_footrest
    if not val:
        aug = ctx.aug({'posture.feet_on_footrest': False})
        return Fit('feet_on_footrest', aug, {'posture.feet_on_footrest': False}, ctx.j(aug))
    name = 'posture.footrest_mass'

    def mk(m):
        return ctx.aug({'posture.feet_on_footrest': True, name: _clip(name, m)})
    m, j = _fit_scalar(ctx, mk, [1.0, 3.0, 5.0, 7.0, 10.0, 15.0, 22.0], 0.2, 30.0)
    return Fit('feet_on_footrest', mk(m), {'posture.feet_on_footrest': True,
                                           name: _clip(name, m)}, j)


def fit_seat_mass(ctx: FitContext) -> Fit:
    """Mass M0 [kg] of the suspension's mobile part (log-scale search, ×0.2-×4)."""
    name = 'seat.mass'
    m0 = ctx.nominal.seat_mass
    mk = lambda m: ctx.aug({name: _clip(name, m)})  # noqa: E731
    grid = [m0 * f for f in (0.3, 0.5, 0.7, 0.85, 1.2, 1.45, 1.8, 2.4, 3.2)]
    m, j = _fit_scalar(ctx, mk, grid, 0.2 * m0, 4.0 * m0, log=True)
    return Fit('seat_mass', mk(m), {name: _clip(name, m)}, j)


def fit_damper_asymmetry(ctx: FitContext) -> Fit:
    """Damper asymmetry a: Cs(1+a) extending forward, Cs(1−a) backward."""
    name = 'suspension.damping_asymmetry'
    a0 = ctx.nominal.suspension_damping_asymmetry
    mk = lambda a: ctx.aug({name: _clip(name, a)})  # noqa: E731
    grid = [a0 + d for d in (-0.8, -0.5, -0.3, -0.15, -0.07, 0.07, 0.15, 0.3, 0.5, 0.8)]
    a, j = _fit_scalar(ctx, mk, grid, -0.95, 0.95)
    return Fit('damper_asymmetry', mk(a), {name: _clip(name, a)}, j)


def _per_channel_j(ctx: FitContext, out_by_chunk: list[dict], c: str) -> float:
    """Training J when only channel ``c`` changes (the others as the nominal)."""
    num = 0.0
    cnt = 0
    nom = ctx.sims(ctx.aug())
    for ch, sim, out in zip(ctx.chunks, nom, out_by_chunk):
        for k in ctx.names:
            y = out[k] if k == c else sim[k]
            num += float(np.sum((ch.meas[k][ch.skip:] - y[ch.skip:]) ** 2)) / ctx.scales[k] ** 2
        cnt += ch.floor_x.size - ch.skip
    return num / cnt / len(ctx.names)


def fit_sensor_delay(ctx: FitContext) -> Fit:
    """Time shift τ [s] of one channel (measured = twin(t − τ)), channel enumerated, τ by a
    1-sample grid over ±80 ms then bounded refinement (note §2: phase linear in f)."""
    nom = ctx.sims(ctx.aug())
    best = None
    taus = np.arange(-DELAY_MAX_S, DELAY_MAX_S + 1e-12, 1.0 / ctx.fs_hz)
    for c in ctx.names:
        def jt(tau, c=c):
            outs = [{c: shift(s[c], ctx.fs_hz, tau)} for s in nom]
            return _per_channel_j(ctx, outs, c)
        js = [jt(t) for t in taus]
        i = int(np.argmin(js))
        lo, hi = taus[max(i - 1, 0)], taus[min(i + 1, taus.size - 1)]
        res = optimize.minimize_scalar(jt, bounds=(lo, hi), method='bounded',
                                       options={'xatol': 1e-5})
        tau, j = (float(res.x), float(res.fun)) if res.fun < js[i] else (float(taus[i]), js[i])
        if best is None or j < best[0]:
            best = (j, c, tau)
    j, c, tau = best
    return Fit('sensor_delay', ctx.aug(delay=(c, tau)), {'channel': c, 'delay_s': tau}, j)


def fit_sensor_gain(ctx: FitContext) -> Fit:
    """Calibration factor g [1] of one channel (measured = g × twin), least squares per
    channel in closed form, channel enumerated (note §2: constant magnitude ratio)."""
    nom = ctx.sims(ctx.aug())
    best = None
    for c in ctx.names:
        num = sum(float(np.dot(ch.meas[c][ch.skip:], s[c][ch.skip:]))
                  for ch, s in zip(ctx.chunks, nom))
        den = sum(float(np.dot(s[c][ch.skip:], s[c][ch.skip:])) for ch, s in zip(ctx.chunks, nom))
        if den <= 0:
            continue
        g = float(np.clip(num / den, -5.0, 5.0))
        j = _per_channel_j(ctx, [{c: s[c] * g} for s in nom], c)
        if best is None or j < best[0]:
            best = (j, c, g)
    if best is None:
        return None
    j, c, g = best
    return Fit('sensor_gain', ctx.aug(gain=(c, g)), {'channel': c, 'gain': g}, j)


def fit_vertical_coupling(ctx: FitContext) -> Fit | None:
    """Cross-axis gain γ [1]: fore-and-aft input a_x + γ a_z (needs the floor's z channel)."""
    if not ctx.has_z:
        return None
    mk = lambda g: ctx.aug(vertical_gamma=float(g))  # noqa: E731
    grid = (-0.8, -0.4, -0.2, -0.1, -0.04, 0.04, 0.1, 0.2, 0.4, 0.8)
    g, j = _fit_scalar(ctx, mk, grid, -1.5, 1.5)
    return Fit('vertical_coupling', mk(g), {'gamma': g}, j)


FITTERS: dict[str, Callable[[FitContext], Fit | None]] = {
    'slide_friction': fit_slide_friction,
    'end_stop': fit_end_stop,
    'body_softening': fit_body_softening,
    'backrest_contact': fit_backrest_contact,
    'hands_on_wheel': fit_hands_on_wheel,
    'feet_on_footrest': fit_feet_on_footrest,
    'seat_mass': fit_seat_mass,
    'damper_asymmetry': fit_damper_asymmetry,
    'sensor_delay': fit_sensor_delay,
    'sensor_gain': fit_sensor_gain,
    'vertical_coupling': fit_vertical_coupling,
}
assert tuple(FITTERS) == EFFECTS

__all__ = ['EFFECTS', 'FITTERS', 'Fit', 'FitContext', 'build_context', 'NUISANCE',
           'calibrate_nuisance', 'refit_jointly', 'active_nuisance']
