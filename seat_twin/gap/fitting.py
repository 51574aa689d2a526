"""Fitting machinery of the gap diagnosis: training data, nuisance re-calibration, joint refits.

The candidate effects themselves live in :mod:`seat_twin.gap.effects` (one small module per
family, each effect a self-describing :class:`Effect` in a registry). This module holds what
they share:

- :class:`FitContext`: the training part of the record, decimated to at most
  :data:`FIT_FS_MAX_HZ` and cut into at most :data:`FIT_MAX_S` of chunks, with a cache of
  simulations (:class:`SimCache`, shared by its :meth:`~FitContext.fork` copies, so that
  candidates can be fitted from several threads) and the gap J of an augmentation (mean
  over channels of the normalised mean-square error, each channel's residual taken about
  its mean so that a sensor's DC offset is not a gap);
- :func:`fit_scalar`: coarse grid, then bounded scalar minimisation (the objective is
  non-smooth in stroke, friction and delay);
- the *nuisance set* (:data:`NUISANCE`): log-multipliers of the stiffnesses and dampings that
  may be wrong on any rig, re-calibrated by output-error least squares with a weak Gaussian
  prior (:func:`calibrate_nuisance`);
- :func:`refit_jointly`: the effect's continuous parameters and the nuisance set fitted
  together (``scipy.optimize.least_squares``, trf, bounds).
"""
from __future__ import annotations

import dataclasses
import math
import threading
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy import optimize

from seat_twin.gap.model import Augmentation, apply_output, simulate_channels
from seat_twin.model.params import PARAMETERS, TwinParams

FIT_FS_MAX_HZ = 250.0   # fitting rate ceiling [Hz] (records are decimated to ≤ this)
RATE_TOLERANCE = 1e-4   # a rate within this relative distance of k × FIT_FS_MAX_HZ counts as it
FIT_MAX_S = 90.0        # at most this much training record is simulated per evaluation [s]
FIT_CHUNK_S = 30.0      # chunk length when the training part is longer than FIT_MAX_S [s]
WARMUP_S = 3.0          # discarded start of every chunk (the twin starts at rest) [s]


@dataclass
class Chunk:
    """One contiguous piece of the training record (decimated).

    Attributes
    ----------
    floor_x, floor_z : ndarray, shape (N,)
        Floor accelerations [m/s²] (``floor_z`` None when not recorded).
    meas : dict
        Channel -> (N,) measured values.
    skip : int
        Samples discarded at the start (the twin starts at rest).
    """

    floor_x: np.ndarray
    floor_z: np.ndarray | None
    meas: dict
    skip: int


class SimCache:
    """Bounded cache of chunk simulations, keyed by an augmentation's mechanical key.

    Safe to share between threads: the dictionary is only touched under a lock, while the
    simulation itself runs outside it (the stepper releases the GIL). Two threads that miss
    the same key both simulate it; both results are equal, so which one is kept does not
    matter, and both runs are counted.

    Attributes
    ----------
    size : int
        Entries kept (first in, first out): bounded memory on long records.
    runs : int
        Simulations run (each a set of chunks) since the cache was made.
    """

    def __init__(self, size: int = 64):
        self.size = size
        self.runs = 0
        self._entries: dict = {}
        self._lock = threading.Lock()

    def get(self, key):
        """Return the cached simulation of ``key``, or None."""
        with self._lock:
            return self._entries.get(key)

    def put(self, key, value) -> None:
        """Store the simulation ``value`` of ``key`` (evicting the oldest beyond :attr:`size`)."""
        with self._lock:
            self._entries[key] = value
            self.runs += 1
            while len(self._entries) > self.size:
                self._entries.pop(next(iter(self._entries)))


@dataclass
class FitContext:
    """Training data for the fits: decimated chunks and a cache of simulations.

    Attributes
    ----------
    nominal : TwinParams
        The configured twin.
    names : list of str
        Rig channels present.
    scales : dict
        Channel normalisations s_c of :func:`seat_twin.gap.where.channel_scales`.
    fs_hz : float
        Rate of the chunks [Hz].
    chunks : list of Chunk
    has_z : bool
        The floor's vertical acceleration was recorded.
    base : Augmentation
        What every candidate is fitted on top of: the re-calibrated nuisance values and the
        effects already attributed (sequential attribution).
    fixed : frozenset
        Flat parameters set by the effects already attributed: no longer nuisance.
    cache : SimCache
        Simulations of the chunks, shared with the context's :meth:`fork` copies.
    """

    nominal: TwinParams
    names: list
    scales: dict
    fs_hz: float
    chunks: list
    has_z: bool
    base: Augmentation = field(default_factory=Augmentation)
    fixed: frozenset = frozenset()
    cache: SimCache = field(default_factory=SimCache)

    @property
    def n_evals(self) -> int:
        """Simulations run so far (by this context and its forks)."""
        return self.cache.runs

    def fork(self, base: Augmentation | None = None) -> FitContext:
        """Return a copy fitted on top of ``base`` (default the same), sharing the data and cache.

        A fit changes nothing of the context it is given, so each thread of a parallel
        search takes its own fork; the chunks and the simulation cache are shared.
        """
        return dataclasses.replace(self, base=self.base if base is None else base)

    @property
    def nuisance(self) -> dict:
        """Nuisance values (flat names) of :attr:`base`."""
        return {k: v for k, v in self.base.overrides.items()
                if k in NUISANCE and k not in self.fixed}

    def aug(self, overrides: dict | None = None, **kw) -> Augmentation:
        """Return :attr:`base` with more terms (arguments of :meth:`Augmentation.with_`)."""
        return self.base.with_(overrides, **kw)

    def sims(self, aug: Augmentation) -> list[dict]:
        """Return the simulated channels of each chunk for ``aug`` (cached by mechanical key)."""
        key = aug.mechanical
        out = self.cache.get(key)
        if out is None:
            p = aug.params(self.nominal)
            out = [simulate_channels(p, ch.floor_x, self.fs_hz, self.names, ch.floor_z,
                                     aug.vertical_gamma) for ch in self.chunks]
            self.cache.put(key, out)
        return out

    def residual_of(self, outs: list[dict]) -> np.ndarray:
        """Concatenated normalised residual of simulated outputs ``outs`` (one per chunk).

        Each channel's residual (y_meas − y_twin) / s_c is taken about its mean over the chunk
        (a DC offset is not a gap) and the whole is divided by sqrt(channels), so that
        sum(r²) / samples = J.
        """
        parts = []
        for ch, out in zip(self.chunks, outs, strict=True):
            for c in self.names:
                r = (ch.meas[c][ch.skip:] - out[c][ch.skip:]) / self.scales[c]
                parts.append(r - r.mean())
        return np.concatenate(parts) / math.sqrt(len(self.names))

    def residual(self, aug: Augmentation) -> np.ndarray:
        """Normalised residual of ``aug`` (see :meth:`residual_of`)."""
        return self.residual_of([apply_output(aug, s, self.fs_hz) for s in self.sims(aug)])

    @property
    def n_train(self) -> int:
        """Samples scored per channel."""
        return sum(ch.floor_x.size - ch.skip for ch in self.chunks)

    def j(self, aug: Augmentation) -> float:
        """Training gap J (mean NMSE over channels) of ``aug``."""
        r = self.residual(aug)
        return float(np.sum(r ** 2) / self.n_train)


def build_context(nominal: TwinParams, train, scales: dict) -> FitContext:
    """Build the :class:`FitContext` of a training record.

    Parameters
    ----------
    nominal : TwinParams
    train : RigRecord
        Training part of the record.
    scales : dict
        Channel normalisations.

    Returns
    -------
    FitContext
        The record decimated to ≤ :data:`FIT_FS_MAX_HZ` (FIR, zero phase) and cut into at
        most :data:`FIT_MAX_S` of :data:`FIT_CHUNK_S` chunks spread over it.
    """
    from scipy import signal

    q = decimation_factor(train.fs_hz)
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
        length = int((FIT_CHUNK_S + WARMUP_S) * fs)
        starts = np.linspace(0, n - length, k).astype(int)
        bounds = [(s, s + length) for s in starts]
    chunks = [Chunk(fx[a:b], None if fz is None else fz[a:b],
                    {c: v[a:b] for c, v in meas.items()}, warm) for a, b in bounds]
    return FitContext(nominal, list(train.channels), scales, fs, chunks, fz is not None)


def decimation_factor(fs_hz: float) -> int:
    """Integer factor that brings a record at ``fs_hz`` [Hz] to ≤ :data:`FIT_FS_MAX_HZ`.

    A rate estimated from jittered stamps lands a few ppm either side of its nominal value
    (499.99998 or 500.0000068 Hz for a 500 Hz DAQ); within :data:`RATE_TOLERANCE` of a
    multiple of the ceiling it is taken as that multiple, so the same rig is always fitted
    at the same rate.
    """
    return max(1, int(math.floor(fs_hz / FIT_FS_MAX_HZ * (1.0 + RATE_TOLERANCE))))


def fit_scalar(ctx: FitContext, make: Callable[[float], Augmentation], grid, lo: float,
               hi: float, log: bool = False) -> tuple[float, float]:
    """Minimise the training gap over one parameter.

    Parameters
    ----------
    ctx : FitContext
    make : callable
        Value -> augmentation.
    grid : iterable of float
        Coarse grid (values outside [lo, hi] are dropped).
    lo, hi : float
        Bounds of the value.
    log : bool
        Refine in log10 of the value (> 0).

    Returns
    -------
    (float, float)
        Best value and its training J: the best grid point, refined by bounded
        ``scipy.optimize.minimize_scalar`` between its grid neighbours.
    """
    grid = sorted({float(g) for g in grid if lo <= g <= hi})
    js = [ctx.j(make(g)) for g in grid]
    i = int(np.argmin(js))
    a = grid[i - 1] if i > 0 else lo
    b = grid[i + 1] if i < len(grid) - 1 else hi
    if b <= a:
        return grid[i], js[i]
    if log:
        a, b = math.log10(max(a, 1e-12)), math.log10(b)

        def f(u):
            return ctx.j(make(10.0 ** u))
    else:
        def f(u):
            return ctx.j(make(u))
    res = optimize.minimize_scalar(f, bounds=(a, b), method='bounded',
                                   options={'xatol': 1e-3 * (b - a) + 1e-9, 'maxiter': 14})
    best = 10.0 ** res.x if log else float(res.x)
    if res.fun < js[i]:
        return best, float(res.fun)
    return grid[i], js[i]


def clip(name: str, value: float) -> float:
    """Return ``value`` clipped to the valid range of flat parameter ``name``."""
    spec = PARAMETERS[name]
    lo = spec.low if spec.low is not None else -math.inf
    hi = spec.high if spec.high is not None else math.inf
    return float(min(max(value, lo), hi))


# ------------------------------------------------------------------------- nuisance set
#: parameters that can plausibly be wrong on any rig: log-multipliers of the suspension and
#: body stiffness/damping, backrest included (an incomplete set turns their misfit into
#: false alarms)
STIFFNESS_DAMPING = ('suspension.stiffness', 'suspension.damping', 'body.k1', 'body.c1',
                     'body.k2', 'body.c2', 'backrest.k3', 'backrest.c3')
#: masses a rig knows to a few per cent (weighed): nuisance with a tight prior, so that their
#: uncertainty is not credited to an effect
MASSES = ('seat.mass', 'body.lower_mass', 'body.upper_mass')
NUISANCE = STIFFNESS_DAMPING + MASSES
NUISANCE_BOUND = 0.6        # |log multiplier| ≤ 0.6 (×0.55 … ×1.8), stiffness and damping
NUISANCE_PRIOR_SIGMA = 0.15  # weak prior: log-multiplier σ, stiffness and damping
MASS_BOUND = 0.15           # |log multiplier| of a mass
MASS_PRIOR_SIGMA = 0.05     # masses known to about ±5 %
#: a re-calibrated mass this many MASS_PRIOR_SIGMA from the weighed value is not taken for
#: the weighing's error (its log multiplier, about twice the ±5 % a rig knows it to): an
#: effect that reproduces the record as well with the masses back within it is credited
#: (:func:`seat_twin.gap.diagnose.mass_credit`)
MASS_CREDIT_Z = 2.0
NUISANCE_PRIOR_WEIGHT = 5e-5  # J cost of a 1-σ deviation (a twentieth of a 3 % noise floor)


def _bound(name: str) -> float:
    return MASS_BOUND if name in MASSES else NUISANCE_BOUND


def _sigma(name: str) -> float:
    return MASS_PRIOR_SIGMA if name in MASSES else NUISANCE_PRIOR_SIGMA


def active_nuisance(p: TwinParams, exclude=()) -> list[str]:
    """Return the nuisance parameters that act in configuration ``p`` (less ``exclude``)."""
    out = []
    for n in NUISANCE:
        if n in exclude:
            continue
        if n.startswith('suspension.') and p.suspension_locked:
            continue
        if n.startswith('backrest.') and not p.backrest_on:
            continue
        if n in ('body.k2', 'body.c2') and p.posture_backrest == 'whole':
            continue
        out.append(n)
    return out


def _prior_weights(ctx: FitContext, names) -> np.ndarray:
    return np.array([math.sqrt(NUISANCE_PRIOR_WEIGHT * ctx.n_train) / _sigma(n)
                     for n in names])


def calibrate_nuisance(ctx: FitContext, make: Callable[[dict], Augmentation], start: dict,
                       max_nfev: int = 6, exclude=None) -> tuple[dict, float]:
    """Re-calibrate the nuisance set on the training chunks.

    Output-error least squares (``scipy.optimize.least_squares``, trf, bounded
    log-multipliers |u| ≤ :data:`NUISANCE_BOUND` with a Gaussian prior σ =
    :data:`NUISANCE_PRIOR_SIGMA` on u for stiffness and damping, ≤ :data:`MASS_BOUND` with
    σ = :data:`MASS_PRIOR_SIGMA` for the masses).

    Parameters
    ----------
    ctx : FitContext
    make : callable
        Nuisance overrides (flat name -> value) -> augmentation to simulate.
    start : dict
        Starting nuisance values (flat names; missing = nominal).
    max_nfev : int
        Iteration budget (finite-difference Jacobians are not counted by scipy).
    exclude : iterable of str, optional
        Parameters held (default ``ctx.fixed``: set by attributed effects).

    Returns
    -------
    (dict, float)
        Nuisance overrides and their training J (the start when nothing improves).
    """
    exclude = ctx.fixed if exclude is None else exclude
    names = active_nuisance(make(start).params(ctx.nominal), exclude)
    if not names:
        return dict(start), ctx.j(make(start))
    nom = {n: float(getattr(ctx.nominal, n.replace('.', '_'))) for n in names}
    names = [n for n in names if nom[n] > 0]
    u0 = np.array([math.log(start.get(n, nom[n]) / nom[n]) for n in names])
    bnd = np.array([_bound(n) for n in names])
    u0 = np.clip(u0, -bnd + 1e-6, bnd - 1e-6)
    w = _prior_weights(ctx, names)

    def vals(u):
        return {**start, **{n: nom[n] * math.exp(x) for n, x in zip(names, u, strict=True)}}

    def res(u):
        return np.concatenate([ctx.residual(make(vals(u))), w * u])
    try:
        r = optimize.least_squares(res, u0, bounds=(-bnd, bnd),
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


# ------------------------------------------------------------------------- effects
@dataclass(frozen=True)
class Param:
    """One parameter of an effect.

    Attributes
    ----------
    name : str
        Key in the fit's ``params`` (a flat twin parameter name, or ``channel``, ``delay_s``,
        ``gain``, ``gamma``).
    unit : str
    low, high : float, optional
        Bounds of the joint refit (continuous parameters).
    log : bool
        Refitted in log of the value (> 0, scale-like).
    scale : float
        The refit works on value / scale (e.g. a delay in ms).
    continuous : bool
        False for enumerated parameters (channel, posture), held fixed in the joint refit.
    """

    name: str
    unit: str = ''
    low: float | None = None
    high: float | None = None
    log: bool = False
    scale: float = 1.0
    continuous: bool = True


@dataclass
class Fit:
    """Result of fitting one candidate on the training part.

    Attributes
    ----------
    effect : str
    augmentation : Augmentation
        The fitted model (base + effect).
    params : dict
        The effect's parameter values (:attr:`Effect.parameters` names).
    train_j : float
        Training gap J.
    nuisance : dict, optional
        Nuisance values of a joint refit (None: those of the context's base).
    """

    effect: str
    augmentation: Augmentation
    params: dict
    train_j: float
    nuisance: dict | None = None


@dataclass(frozen=True)
class Effect:
    """A named unmodelled effect of the library.

    Attributes
    ----------
    name : str
        Name reported by the diagnosis.
    family : str
        Where it acts: ``suspension``, ``body``, ``posture``, ``sensor``, ``input``.
    summary : str
        What it is, physically (one line).
    parameters : tuple of Param
    augment : callable
        ``augment(base, params) -> Augmentation``: the twin ``base`` with the effect at
        ``params`` added.
    fit : callable
        ``fit(ctx) -> Fit | None`` on the training part (None: not applicable to this
        configuration or record).
    evidence : str
        Key of its signature in :func:`seat_twin.gap.signatures.evidence`.
    structural : bool
        Changes the model's structure (posture): always refitted jointly, from the
        re-calibrated and from the configured nuisance values.
    credible : callable, optional
        ``credible(params, fs_hz) -> bool``: False when fitted values are within what the
        acquisition itself produces (e.g. a lag no longer than an anti-alias filter's); such
        a fit is ranked but never attributed.
    needs : tuple of str
        Rig channels without which the validation found the effect absorbed by the
        re-calibration of the rig's values: on a record without them, not attributing it is
        no evidence that it is absent (reported as a blind spot of the diagnosis).
    stands_in_for : tuple of str
        Masses of :data:`MASSES` whose change the effect is, physically (feet on a footrest
        put their mass on the lower body, M1): the re-calibration can absorb the effect into
        them, and only the weighed value tells the two apart
        (:func:`seat_twin.gap.diagnose.mass_credit`).
    """

    name: str
    family: str
    summary: str
    parameters: tuple[Param, ...]
    augment: Callable[[Augmentation, dict], Augmentation]
    fit: Callable[[FitContext], Fit | None]
    evidence: str
    structural: bool = False
    credible: Callable[[dict, float], bool] | None = None
    needs: tuple[str, ...] = ()
    stands_in_for: tuple[str, ...] = ()

    def is_credible(self, params: dict, fs_hz: float) -> bool:
        """Return whether fitted ``params`` may be attributed (see :attr:`credible`)."""
        return self.credible is None or bool(self.credible(params, fs_hz))

    def make_fit(self, ctx: FitContext, params: dict, train_j: float | None = None) -> Fit:
        """Return the :class:`Fit` of ``params`` on ``ctx.base`` (J computed if not given)."""
        aug = self.augment(ctx.base, params)
        return Fit(self.name, aug, dict(params), ctx.j(aug) if train_j is None else train_j)


def _to_x(p: Param, v: float) -> float:
    v = float(v) / p.scale
    return math.log(max(v, 1e-12)) if p.log else v


def _from_x(p: Param, x: float) -> float:
    v = math.exp(x) if p.log else float(x)
    v *= p.scale
    if p.low is not None:
        v = max(v, p.low)
    if p.high is not None:
        v = min(v, p.high)
    return v


def _x_bounds(p: Param) -> tuple[float, float]:
    lo = -1e9 if p.low is None else _to_x(p, p.low if not p.log else max(p.low, 1e-12))
    hi = 1e9 if p.high is None else _to_x(p, p.high)
    return lo, hi


def refit_jointly(ctx: FitContext, fit: Fit, effect: Effect, max_nfev: int = 4) -> Fit:
    """Refit an effect's continuous parameters jointly with the nuisance set.

    Joint output-error least squares (``scipy.optimize.least_squares``, trf, bounds, the weak
    prior on the nuisance) from two starts: the candidate fitted on the re-calibrated base,
    and the candidate fitted on the configured nuisance values (the base's re-calibration may
    have absorbed part of the effect, e.g. Ks raised to mimic friction). Structural
    candidates get twice the budget.

    Parameters
    ----------
    ctx : FitContext
    fit : Fit
        The candidate fitted on ``ctx.base``.
    effect : Effect
        Its definition.
    max_nfev : int
        Iteration budget per start.

    Returns
    -------
    Fit
        The best of the starts by training gap (``fit`` itself when nothing improves).
    """
    starts = [(ctx.base, fit)]
    nuis0 = ctx.nuisance
    free = set(NUISANCE) - set(ctx.fixed)
    if nuis0:
        configured = ctx.base.without(free)
        fit_nom = effect.fit(ctx.fork(base=configured))
        if fit_nom is not None:
            starts.append((configured, fit_nom))
    cont = [p for p in effect.parameters if p.continuous]
    best, best_j = fit, fit.train_j
    for base0, f0 in starts:
        cont_here = [p for p in cont if p.name in f0.params]
        own = {p.name for p in effect.parameters}
        names = active_nuisance(effect.augment(base0, f0.params).params(ctx.nominal),
                                set(ctx.fixed) | own)
        nom = {n: float(getattr(ctx.nominal, n.replace('.', '_'))) for n in names}
        names = [n for n in names if nom[n] > 0]
        k = len(names)
        w = _prior_weights(ctx, names)

        def build(x, names=names, nom=nom, k=k, base0=base0, f0=f0, cont_here=cont_here):
            nuis = {n: nom[n] * math.exp(u) for n, u in zip(names, x[:k], strict=True)}
            params = dict(f0.params)
            for p, v in zip(cont_here, x[k:], strict=True):
                params[p.name] = _from_x(p, v)
            return effect.augment(base0.with_(nuis), params), params, nuis

        def res(x, build=build, w=w, k=k):
            return np.concatenate([ctx.residual(build(x)[0]), w * x[:k]])

        bx = [_x_bounds(p) for p in cont_here]
        bnd = [_bound(n) for n in names]
        lo = np.concatenate([-np.array(bnd), [b[0] for b in bx]])
        hi = np.concatenate([np.array(bnd), [b[1] for b in bx]])
        nuis_start = {n: v for n, v in base0.overrides.items() if n in names}
        u0 = [math.log(nuis_start.get(n, nom[n]) / nom[n]) for n in names]
        x0 = np.array(u0 + [_to_x(p, f0.params[p.name]) for p in cont_here], float)
        x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
        nfev = max_nfev * (2 if effect.structural else 1)
        try:
            r = optimize.least_squares(res, x0, bounds=(lo, hi), diff_step=0.01,
                                       max_nfev=nfev, x_scale='jac', method='trf')
        except (ValueError, np.linalg.LinAlgError):
            continue
        aug, params, nuis = build(r.x)
        j = ctx.j(aug)
        if j < best_j:
            best, best_j = Fit(fit.effect, aug, params, j, nuisance=nuis), j
    return best


def values_of(aug: Augmentation, names) -> dict[str, Any]:
    """Return the overrides of ``aug`` for the flat parameter ``names`` present in it."""
    return {n: aug.overrides[n] for n in names if n in aug.overrides}


__all__ = ['FitContext', 'SimCache', 'Chunk', 'build_context', 'fit_scalar', 'clip', 'NUISANCE',
           'MASSES', 'MASS_PRIOR_SIGMA', 'MASS_CREDIT_Z', 'active_nuisance',
           'calibrate_nuisance', 'Param', 'Fit', 'Effect',
           'refit_jointly', 'values_of', 'decimation_factor', 'FIT_FS_MAX_HZ', 'FIT_MAX_S',
           'WARMUP_S', 'RATE_TOLERANCE']
