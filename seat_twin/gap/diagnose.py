"""Sim-to-real gap diagnosis of a rig record (method: ``docs/gap.md``).

1. Split the record: training = first ``1 − holdout``, held-out = the last ``holdout``
   (contiguous). Every model is simulated over the whole record (so the held-out part starts
   from the right state); every gap is scored on the held-out samples. Re-calibrate the
   nuisance set (suspension and body stiffness/damping, log-multipliers, weak prior) on the
   training part: the *baseline* is the re-calibrated twin.
2. WHERE (:mod:`seat_twin.gap.where`): gap per channel, SEAT error, per one-third-octave band,
   per time segment, per excitation level, and by sub-system (human-side replay).
3. WHICH, sequentially: each candidate effect of :data:`seat_twin.gap.effects.REGISTRY` is
   fitted on the training part on top of the current model; the best few by training gap
   are refitted jointly with the nuisance set; all are scored on the held-out part. The best
   is *attributed* when it passes the tests of step 5; the search then starts again on the
   twin augmented with it, until no further effect passes.
4. Confidence: block bootstrap of the held-out part (5 s blocks, 2000 resamples):
   ``P(J_h < J_before)`` and ``P_best(h)`` (share of resamples in which h has the lowest gap).
5. Tests of an effect (thresholds calibrated on drift-only null trials, see
   :func:`load_thresholds`): held-out reduction 1 − J_h/J_before ≥ g_min, P(J_h < J_before) ≥
   p_min, and J_h below the gap of the current model whose nuisance set is refitted *on the
   held-out part itself* — what parameter drift alone can explain (drift is not an effect).
   In the first step that last test is waived for a reduction ≥ g_clear: at least half the
   held-out gap, and twice the largest reduction the best candidate of any calibration
   null reached (:func:`drift_test`). A waived test is taken again on the final model when
   later effects were attributed (without the effect, nuisance refitted on the held-out
   part); unless the final model then beats that refit (``confirmed``) the verdict is
   flagged ``partial``.
   With several effects attributed, each one's drop-one contribution to the final model is
   reported (held-out gap increase without it, nuisance re-fitted); it does not reorder them.
6. Verdict: ``effect`` when at least one effect is attributed and the attributed effects
   explain at least half of the excess gap (J₀ − j_floor); ``unexplained`` when they explain
   less (the attributed ones are the partial explanation) or when none passes and J₀ > j_none;
   else ``none`` (J₀ ≤ j_none and J₀ ≤ r_none × the record's noise floor). An ``effect``
   verdict is flagged ``partial`` when they explain < 80 %, its final gap is still above
   j_none or above r_none × the record's noise floor, or an effect was credited with its
   drift test waived.

The diagnoser knows only the record and the nominal parameters (never the truth of a
validation trial).
"""
from __future__ import annotations

import json
import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import numpy as np

from seat_twin.errors import ParameterError, SignalError
from seat_twin.gap import where as W
from seat_twin.gap.effects import EFFECTS, REGISTRY
from seat_twin.gap.fitting import (
    MASS_CREDIT_Z,
    MASS_PRIOR_SIGMA,
    MASSES,
    NUISANCE,
    WARMUP_S,
    Fit,
    build_context,
    calibrate_nuisance,
    refit_jointly,
)
from seat_twin.gap.model import Augmentation, predict
from seat_twin.gap.rig import RigRecord
from seat_twin.gap.signatures import evidence as compute_evidence
from seat_twin.model.params import TwinParams

THRESHOLDS_FILE = Path(__file__).resolve().parent / 'data' / 'thresholds.json'
BLOCK_S = 5.0
N_BOOT = 2000
MIN_HOLDOUT_S = 10.0
NUISANCE_MAX_NFEV = 10   # baseline re-calibration budget per trust-region round
JOINT_REFIT = 4          # candidates refitted jointly with the nuisance set (first step)
JOINT_REFIT_LATER = 2    # ... in the later steps
MAX_EFFECTS = 3          # at most this many effects attributed
EXPLAINED_MIN = 0.5      # attributed effects must explain this share of the excess gap
PARTIAL_BELOW = 0.8      # an effect verdict explaining less is flagged partial
# the least first-step reduction that waives the drift-refit test (:func:`drift_test`): half
# the held-out gap, the share the verdict asks of an explanation (calibration may raise it)
G_CLEAR_MIN = EXPLAINED_MIN
THRESHOLD_KEYS = ('g_min', 'p_min', 'j_none')
# the keys of an attributed step in the JSON of a diagnosis and of a validation trial
# (docs/gap.md, JSON); the drop-one keys (heldout_gap_without ... effect_size_alone) exist
# only with two or more effects
STEP_KEYS = ('effect', 'params', 'heldout_gap_before', 'heldout_gap_after', 'reduction',
             'confidence', 'p_improves', 'heldout_gap_drift_refit', 'drift_test',
             'heldout_gap_drift_refit_final', 'mass_test', 'heldout_gap_without',
             'heldout_contribution', 'effect_size', 'effect_size_on_top', 'effect_size_alone')


def load_thresholds(recalibrate: bool = True, path: str | Path | None = None
                    ) -> dict[str, Any]:
    """Read the decision thresholds of one pipeline.

    Parameters
    ----------
    recalibrate : bool
        The pipeline with (``recalibrated``) or without (``nominal``) nuisance
        re-calibration.
    path : str or Path, optional
        Thresholds file (JSON, written by ``seat-twin gap validate --calibrate``); default
        the shipped :data:`THRESHOLDS_FILE`.

    Returns
    -------
    dict
        ``g_min``, ``p_min``, ``j_none`` (and ``j_floor``, ``provenance`` when present), plus
        ``file``: the path read.

    Raises
    ------
    ParameterError
        Missing or unreadable file, pipeline or threshold (names the file).
    """
    path = Path(path or THRESHOLDS_FILE)
    key = 'recalibrated' if recalibrate else 'nominal'
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ParameterError(f'thresholds file {path}: cannot be read ({exc})',
                             quantity='thresholds') from exc
    if key not in data:
        raise ParameterError(f'thresholds file {path}: no thresholds for the {key!r} pipeline; '
                             f'calibrate them (gap validate, calibration mode)',
                             quantity='thresholds')
    thr = dict(data[key])
    for k in THRESHOLD_KEYS:
        if k not in thr:
            raise ParameterError(f'thresholds file {path}: {key}: missing threshold {k!r}',
                                 quantity='thresholds')
    thr['file'] = str(path)
    return thr


def store_thresholds(thr: dict, recalibrate: bool, path: str | Path) -> Path:
    """Write ``thr`` as the thresholds of one pipeline in ``path``, keeping the other's.

    Parameters
    ----------
    thr : dict
        Thresholds (``g_min``, ``p_min``, ``j_none``, ...).
    recalibrate : bool
        Which pipeline they belong to.
    path : str or Path
        Destination JSON file (created, or updated).

    Returns
    -------
    Path
    """
    path = Path(path)
    data = json.loads(path.read_text()) if path.is_file() else {}
    data['recalibrated' if recalibrate else 'nominal'] = {k: v for k, v in thr.items()
                                                           if k != 'file'}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + '\n')
    return path


@dataclass
class Diagnosis:
    """Result of :func:`diagnose`.

    :meth:`to_json` gives the object printed by ``seat-twin gap --json``; the rest is for the
    summary and the report.
    """

    verdict: str
    culprit: str | None
    ranking: list[dict]
    where: dict
    evidence: dict
    subsystem: dict | None
    heldout_j0: float
    heldout_j_uncalibrated: float
    recalibrated: dict
    thresholds: dict
    timing_s: dict
    record: dict
    steps: list[dict] = field(default_factory=list)
    rejected: dict | None = None        # the best candidate of the last step, which failed
    explained: float = 0.0              # share of the excess gap the attributed effects explain
    partial: bool = False
    partial_reasons: list[str] = field(default_factory=list)   # why ``partial``, in words
    noise_floor: float = 0.0            # part of J0 that sensor noise explains
    rankings: list[list[dict]] = field(default_factory=list, repr=False)
    fits: dict = field(default_factory=dict, repr=False)      # effect -> Fit (first step)
    predictions: dict = field(default_factory=dict, repr=False)  # model -> channels
    split: int = 0
    blind_spots: list[dict] = field(default_factory=list)   # see :func:`blind_spots`
    #: the masses of the baseline and of the final model in σ of the weighing (:func:`mass_z`)
    mass_z: dict = field(default_factory=dict)

    @property
    def culprits(self) -> list[str]:
        """Attributed effects, dominant first.

        Ordered by ``effect_size`` (each effect's own size in the final model, see
        :func:`effect_sizes`), ties in the order found; ``steps`` keep the order found.
        """
        order = sorted(range(len(self.steps)),
                       key=lambda i: -self.steps[i].get('effect_size', 0.0))
        return [self.steps[i]['effect'] for i in order]

    def to_json(self) -> dict:
        """Return the JSON object of the diagnosis (keys documented in ``docs/gap.md``)."""
        keys = ('effect', 'params', 'heldout_gap_before', 'heldout_gap_after', 'reduction',
                'confidence')
        return {'verdict': self.verdict, 'culprit': self.culprit,
                'culprits': self.culprits,
                'steps': [{k: s[k] for k in STEP_KEYS
                           if k in s}   # the drop-one keys: with two or more effects
                          for s in self.steps],
                'explained': self.explained, 'partial': self.partial,
                'partial_reasons': self.partial_reasons,
                'heldout_gap_noise_floor': self.noise_floor,
                'partial_explanation': (self.culprits if self.verdict == 'unexplained'
                                        else []),
                'blind_spots': self.blind_spots,
                'mass_z': self.mass_z,
                'ranking': [{k: r[k] for k in keys} for r in self.ranking],
                'where': self.where,
                'thresholds_file': self.thresholds.get('file')}

    def full_json(self) -> dict:
        """Return everything (evidence, bootstrap, sub-system, timing) for ``--report``."""
        out = self.to_json()
        out.update({'steps_detail': self.steps, 'rejected': self.rejected,
                    'ranking_detail': self.ranking, 'rankings': self.rankings,
                    'evidence': self.evidence,
                    'subsystem': self.subsystem, 'heldout_gap_baseline': self.heldout_j0,
                    'heldout_gap_uncalibrated': self.heldout_j_uncalibrated,
                    'recalibrated_multipliers': self.recalibrated,
                    'thresholds': self.thresholds, 'timing_s': self.timing_s,
                    'record': self.record})
        return out


def _progress(total: int, enabled: bool, desc: str):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover
        return None
    return tqdm(total=total, desc=desc, file=sys.stderr, leave=False, unit='step')


def block_bootstrap(sq_err: dict[str, np.ndarray], fs_hz: float, n_boot: int = N_BOOT,
                    block_s: float = BLOCK_S, seed: int = 0) -> tuple[np.ndarray, list[str]]:
    """Held-out gap J of each model on block-bootstrap resamples.

    Parameters
    ----------
    sq_err : dict
        Model name -> (C, M) array of squared normalised errors (channels × held-out
        samples).
    fs_hz : float
        Sample rate [Hz].
    n_boot : int
        Resamples.
    block_s : float
        Block length [s] (longer than the residual's correlation time).
    seed : int

    Returns
    -------
    (ndarray, list)
        (n_boot, n_models) array of J, and the model names in column order.
    """
    names = list(sq_err)
    m = next(iter(sq_err.values())).shape[1]
    b = max(1, int(round(block_s * fs_hz)))
    nb = max(2, m // b)
    b = m // nb
    # per model, per block: sum over channels and samples / channels
    sums = np.stack([e[:, :nb * b].reshape(e.shape[0], nb, b).sum(axis=2).mean(axis=0)
                     for e in sq_err.values()], axis=1)   # (nb, n_models)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, nb, size=(n_boot, nb))
    boot = sums[idx].sum(axis=1) / (nb * b)   # (n_boot, n_models)
    return boot, names


def _sq(meas_h: dict, pred: dict, hold: slice, scales: dict) -> np.ndarray:
    """(C, M) squared normalised held-out errors, each channel's residual about its mean."""
    rows = []
    for c, y in meas_h.items():
        r = (y - pred[c][hold]) / scales[c]
        rows.append((r - r.mean()) ** 2)
    return np.stack(rows)


def _multipliers(nominal: TwinParams, nuis: dict) -> dict:
    return {k: v / float(getattr(nominal, k.replace('.', '_'))) for k, v in nuis.items()}


def _ordered_map(fn: Callable, items: Iterable, pool: ThreadPoolExecutor | None) -> Iterator:
    """Iterate over ``fn(item)`` for each item, in order (on ``pool``'s threads if given).

    The candidates' fits are independent and the stepper releases the GIL, so they run side
    by side; results come back in the serial order, so the diagnosis is the same whatever the
    number of threads.
    """
    if pool is None:
        return map(fn, items)
    return pool.map(fn, items)


def diagnose(record: RigRecord, nominal: TwinParams, holdout: float = 0.3, *,
             progress: bool = True, thresholds: dict | None = None,
             effects: tuple[str, ...] = EFFECTS, seed: int = 0,
             recalibrate: bool = True, max_effects: int = MAX_EFFECTS,
             threads: int = 1) -> Diagnosis:
    """Diagnose the gap between ``record`` and the ``nominal`` twin.

    Parameters
    ----------
    record : RigRecord
        Checked rig record (:func:`seat_twin.gap.rig.load_rig_bag`).
    nominal : TwinParams
        The twin's configured parameters.
    holdout : float
        Fraction of the record, at its end, kept for scoring (0.1-0.6).
    progress : bool
        tqdm bar on stderr.
    thresholds : dict, optional
        Override of :func:`load_thresholds`.
    effects : tuple of str
        Candidates to test (default every registered effect).
    seed : int
        Bootstrap seed.
    recalibrate : bool
        Re-calibrate the nuisance set (:data:`~seat_twin.gap.fitting.NUISANCE`) on the
        training part first, refit it jointly with the contenders, and test every effect
        against a nuisance refit on the held-out part. The held-out gap J₀ is then that of
        the re-calibrated baseline.
    max_effects : int
        At most this many effects attributed (1: the single-effect diagnosis).
    threads : int
        Candidates fitted and scored side by side on this many threads (1: serially). The
        result does not depend on it (BLAS is held to one thread either way, as in a
        campaign's workers); a campaign, which runs trials side by side in processes
        already, keeps 1.

    Returns
    -------
    Diagnosis

    Raises
    ------
    ParameterError
        Bad ``holdout``, ``max_effects`` or effect name.
    SignalError
        Record too short for the held-out part.
    """
    if not (0.1 <= holdout <= 0.6):
        raise ParameterError(f'holdout {holdout} must be within 0.1-0.6 (fraction of the '
                             f'record kept for scoring)', quantity='holdout')
    if max_effects < 1:
        raise ParameterError(f'max_effects must be >= 1, got {max_effects}',
                             quantity='max_effects')
    if not (isinstance(threads, int) and threads >= 1):
        raise ParameterError(f'threads must be an integer >= 1, got {threads!r}',
                             quantity='threads')
    from threadpoolctl import threadpool_limits

    pool = ThreadPoolExecutor(threads, thread_name_prefix='gap-fit') if threads > 1 else None
    # single-threaded BLAS, as in a campaign's workers: the same numbers whatever ``threads``
    # (a threaded BLAS sums in another order), and no BLAS threads competing with the fits'
    # threads (on a 10-minute record the joint refits took 58 s on two threads with a
    # threaded BLAS, 36 s with a single-threaded one)
    try:
        with threadpool_limits(limits=1):
            return _diagnose(record, nominal, holdout, progress, thresholds, effects, seed,
                             recalibrate, max_effects, pool)
    finally:
        if pool is not None:
            pool.shutdown()


def _diagnose(record, nominal, holdout, progress, thresholds, effects, seed, recalibrate,
              max_effects, pool) -> Diagnosis:
    t_start = time.perf_counter()
    unknown = [e for e in effects if e not in REGISTRY]
    if unknown:
        raise ParameterError(f'unknown effect(s) {unknown}; known: {list(EFFECTS)}',
                             quantity='effects')
    record.check()
    thr = thresholds or load_thresholds(recalibrate)
    fs = record.fs_hz
    n = record.n
    n_hold = int(round(holdout * n))
    if n_hold / fs < MIN_HOLDOUT_S:
        raise SignalError(f'{record.source}: held-out part {n_hold / fs:.1f} s is shorter than '
                          f'{MIN_HOLDOUT_S:.0f} s; use a longer record or a larger holdout')
    split = n - n_hold
    names = list(record.channels)
    hold = slice(split, n)
    bar = _progress(max_effects * (len(effects) + 1) + 3, progress, 'gap')
    timing: dict[str, Any] = {}

    def tick(label):
        if bar is not None:
            bar.set_postfix_str(label)
            bar.update(1)

    moving_mass = nominal.body_mass_on_seat + nominal.seat_mass
    scales = W.channel_scales(record, moving_mass)
    floors = W.channel_floors(record, moving_mass)
    ctx = build_context(nominal, record.slice(0, split), scales)
    warm = int(round(WARMUP_S * fs))
    ctx_hold = build_context(nominal, record.slice(max(0, split - warm), n), scales) \
        if recalibrate else None

    def pred(aug):
        return predict(nominal, aug, record.floor_x, fs, names, record.floor_z)

    sim_nom = pred(Augmentation())
    base: dict = {}
    if recalibrate:
        # re-calibrate what can plausibly be wrong before blaming physics: trust-region
        # rounds restarted until the training gap stops falling (< 0.5 %)
        base, j_prev = calibrate_nuisance(ctx, Augmentation, {}, max_nfev=NUISANCE_MAX_NFEV)
        for _round in range(3):
            base2, j2 = calibrate_nuisance(ctx, Augmentation, base, max_nfev=NUISANCE_MAX_NFEV)
            improved = j2 < j_prev * (1 - 0.005)
            if j2 < j_prev:
                base, j_prev = base2, j2
            if not improved:
                break
    base_aug = Augmentation(dict(base))
    sim0 = pred(base_aug) if base else sim_nom
    recal = _multipliers(nominal, base)
    timing['calibrate'] = time.perf_counter() - t_start
    tick('calibrate')

    # ---- WHERE (whole record, re-calibrated baseline; nothing of the effects is fitted yet)
    baseline = nominal.replace(**base) if base else nominal
    channels = W.channel_map(record, sim0, scales)
    subsystem = W.subsystem_replay(record, baseline, sim0, scales)
    if subsystem:
        for c, v in subsystem['per_channel'].items():
            channels[c]['human_replay_nmse'] = v
    stroke = nominal.suspension_stroke
    levels = W.level_map(record, sim0, scales)
    where = {'channels': channels,
             'bands': W.band_map(record.floor_x, record.channels, sim0, fs, scales),
             'segments': W.segment_map(record, sim0, scales, stroke),
             'levels': levels}
    ev = compute_evidence(record, sim0, scales, stroke, levels, subsystem)
    timing['where'] = time.perf_counter() - t_start - timing['calibrate']
    tick('where')

    meas_h = {c: record.channels[c][hold] for c in names}
    preds: dict[str, dict] = {'nominal': sim0, 'uncalibrated': sim_nom}
    sq_nom = _sq(meas_h, sim0, hold, scales)
    j0 = float(sq_nom.mean())
    j_uncal = float(_sq(meas_h, sim_nom, hold, scales).mean())

    def heldout_gap(aug: Augmentation) -> float:
        """Held-out gap J of the model ``aug``."""
        return float(_sq(meas_h, pred(aug), hold, scales).mean())

    def drift_refit(aug: Augmentation) -> float:
        """Held-out gap of ``aug`` with its nuisance set refitted on the held-out part."""
        if ctx_hold is None:
            return math.inf
        free = [k for k in NUISANCE if k not in ctx.fixed]
        nuis0 = {k: v for k, v in aug.overrides.items() if k in free}
        rest = aug.without(free)
        nuis, _j = calibrate_nuisance(ctx_hold, rest.with_, nuis0, max_nfev=NUISANCE_MAX_NFEV,
                                      exclude=ctx.fixed)
        return heldout_gap(rest.with_(nuis))

    # ---- WHICH, sequentially
    t_fit = time.perf_counter()
    current, sq_cur, j_cur = base_aug, sq_nom, j0
    ctx.base = base_aug
    steps: list[dict] = []
    rankings: list[list[dict]] = []
    first_fits: dict[str, Fit] = {}
    rejected = None
    remaining = list(effects)
    for k in range(max_effects):
        fits: dict[str, Fit] = {}
        # every step searches every effect not yet attributed: an effect that barely moved the
        # gap while a dominant one was missing can be the next to explain it (a damper
        # asymmetry behind a backrest contact ranked 9th of 11 in step 1 and took 75 % of the
        # gap left in step 2, two-effect trial 17; docs/gap.md, step 5)
        def fit_one(eff):
            try:
                return REGISTRY[eff].fit(ctx.fork())
            except ParameterError:
                return None   # the augmentation cannot be built on this configuration

        for eff, f in zip(remaining, _ordered_map(fit_one, remaining, pool), strict=True):
            if f is not None:
                fits[eff] = f
            tick(f'step {k + 1}: {eff}')
        if not fits:
            break
        if recalibrate:
            # joint refit (effect + nuisance) for the contenders only: the best by training
            # gap (the others cannot win on the held-out part) and, in every step, the
            # structural ones (postures), whose training gap before the refit is no guide
            order_j = sorted(fits, key=lambda e: fits[e].train_j)
            contenders = order_j[:JOINT_REFIT if k == 0 else JOINT_REFIT_LATER]
            contenders += [e for e in order_j if REGISTRY[e].structural
                           and e not in contenders]

            def refit_one(eff, fits=fits):
                try:
                    return refit_jointly(ctx.fork(), fits[eff], REGISTRY[eff])
                except ParameterError:
                    return fits[eff]

            # the structural ones first: with two starts and twice the budget they are the
            # longest, and a thread pool that starts them first ends sooner
            contenders.sort(key=lambda e: not REGISTRY[e].structural)
            fits.update(zip(contenders, _ordered_map(refit_one, contenders, pool), strict=True))
        # score on the held-out part
        sq = {'current': sq_cur}
        step_preds = dict(zip(fits, _ordered_map(lambda f: pred(f.augmentation),
                                                 fits.values(), pool), strict=True))
        for eff in fits:
            sq[eff] = _sq(meas_h, step_preds[eff], hold, scales)
        boot, order = block_bootstrap(sq, fs, seed=seed + k)
        cand = [c for c in order if c != 'current']
        best_idx = np.argmin(boot[:, 1:], axis=1)
        ranking = []
        for i, eff in enumerate(cand):
            jh = float(sq[eff].mean())
            f = fits[eff]
            nuis = f.nuisance if f.nuisance is not None else ctx.nuisance
            ranking.append({
                'effect': eff, 'params': f.params,
                'heldout_gap_before': j_cur, 'heldout_gap_after': jh,
                'reduction': 1.0 - jh / j_cur if j_cur > 0 else 0.0,
                'confidence': float(np.mean(best_idx == i)),
                'p_improves': float(np.mean(boot[:, order.index(eff)] < boot[:, 0])),
                'train_gap': f.train_j,
                'recalibrated': _multipliers(nominal, nuis),
                'evidence': ev.get(eff, {}).get('text', ''),
                'credible': REGISTRY[eff].is_credible(f.params, ctx.fs_hz),
            })
        ranking.sort(key=lambda r: r['heldout_gap_after'])
        rankings.append(ranking)
        if k == 0:
            first_fits = fits
            preds.update(step_preds)
        # the best candidate whose fitted values are not within what the acquisition itself
        # produces (a lag as short as an anti-alias filter's is not an effect)
        best = dict(next((r for r in ranking if r['credible']), ranking[0]))
        best['step'] = k + 1
        gates = best['reduction'] >= thr['g_min'] and best['p_improves'] >= thr['p_min']
        # drift is not an effect: the candidate must beat the current model with its
        # nuisance set refitted on the held-out data itself
        best['heldout_gap_drift_refit'] = drift_refit(current) if (gates or k == 0) \
            else math.nan
        best['drift_test'] = drift_test(best['heldout_gap_after'],
                                        best['heldout_gap_drift_refit'], best['reduction'],
                                        first_step=k == 0,
                                        g_clear=thr.get('g_clear', math.inf))
        tick(f'step {k + 1}: score')
        passed = gates and best['drift_test'] != 'failed' and best['credible']
        if not passed and recalibrate:
            # a mass the re-calibration moved beyond what weighing leaves uncertain is not
            # drift: an effect that is that mass change, physically, is credited when it
            # fits the held-out part better with the masses back within the weighing's error
            alt = mass_credit(ranking, {e: fits[e].augmentation for e in fits},
                              current, nominal, ctx.fixed, thr['p_min'])
            if alt is not None:
                # the drift refit is of the current model, the same for every candidate
                best, passed = dict(alt, step=k + 1, drift_test='mass',
                                    heldout_gap_drift_refit=best['heldout_gap_drift_refit']
                                    ), True
        if not passed:
            rejected = best
            break
        steps.append(best)
        current = fits[best['effect']].augmentation
        sq_cur, j_cur = sq[best['effect']], best['heldout_gap_after']
        preds[f"step{k + 1}"] = step_preds[best['effect']]
        ctx.base = current
        ctx.fixed = ctx.fixed | {p.name for p in REGISTRY[best['effect']].parameters}
        remaining.remove(best['effect'])
    # ---- drop-one contribution of each attributed effect to the final model (reported)
    if len(steps) > 1:
        final_nuis = {k: v for k, v in current.overrides.items()
                      if k in NUISANCE and k not in ctx.fixed}
        for i, s in enumerate(steps):
            others = [o for j, o in enumerate(steps) if j != i]
            j_without = _heldout_without(others, final_nuis, ctx if recalibrate else None,
                                         heldout_gap)
            s['heldout_gap_without'] = j_without
            s['heldout_contribution'] = j_without - j_cur
            if s.get('drift_test') == 'waived' and ctx_hold is not None:
                # a test waived in step 1 is taken again on the final model: without this
                # effect, the others kept and the nuisance set refitted on the held-out part
                # itself, is the final model's gap still the lower? (an effect the first
                # step's model lacked can keep that refit close, two-effect trial 16)
                s['heldout_gap_drift_refit_final'] = _heldout_without(
                    others, final_nuis, ctx_hold, heldout_gap)
                if j_cur < s['heldout_gap_drift_refit_final']:
                    s['drift_test'] = 'confirmed'
        # dominant first: each effect's own size in the final model, the smaller of the
        # mean-square change of the predicted channels it makes on top of the others and
        # alone — how much of the rig's response it accounts for, not how much
        # re-calibration could absorb of it
        sizes = effect_sizes(steps, final_nuis, pred, names, floors)
        for s, size in zip(steps, sizes, strict=True):
            s['effect_size'] = size['size']
            s['effect_size_on_top'] = size['on_top']
            s['effect_size_alone'] = size['alone']
    timing['fit'] = time.perf_counter() - t_fit
    timing['fit_simulations'] = ctx.n_evals
    timing['steps'] = len(rankings)

    # ---- HOW FAR: held-out per channel and SEAT, baseline vs the top 3 of the first step
    ranking = rankings[0] if rankings else []
    top = [r['effect'] for r in ranking[:3]]
    final = preds[f'step{len(steps)}'] if steps else sim0
    for c in names:
        channels[c]['heldout_nmse_before'] = W.nmse(meas_h[c], sim0[c][hold], scales[c])
        channels[c]['heldout_nmse_after'] = {e: W.nmse(meas_h[c], preds[e][c][hold], scales[c])
                                             for e in top}
        channels[c]['heldout_nmse_attributed'] = W.nmse(meas_h[c], final[c][hold], scales[c])
    fx_h = record.floor_x[hold]
    seat0 = W.seat_errors(fx_h, meas_h, {c: sim0[c][hold] for c in names}, fs)
    for key in ('SEAT1', 'SEAT2'):
        if key in seat0:
            after = {}
            for e in top:
                se = W.seat_errors(fx_h, meas_h, {c: preds[e][c][hold] for c in names}, fs)
                after[e] = se[key]
            channels[key] = {'heldout_error_before': seat0[key],
                             'heldout_error_after': after,
                             'heldout_measured': seat0[f'{key}_measured'],
                             'heldout_twin': seat0[f'{key}_twin']}
    tick('how far')

    # ---- verdict
    # the part of the held-out gap that sensor noise explains, from the final model's
    # residual spectrum: what is left above it is the gap to explain
    j_floor = W.noise_floor({c: meas_h[c] - final[c][hold] for c in names}, scales, fs)
    final_masses = mass_z(current, nominal, ctx.fixed)
    masses_off = masses_beyond_weighing(final_masses)
    verdict, explained, partial_reasons = decide_verdict(
        j0, j_cur, j_floor, bool(steps), thr,
        waived=[(s['effect'], s['heldout_gap_after'], s['heldout_gap_drift_refit'])
                for s in steps if s.get('drift_test') == 'waived'],
        masses_off=masses_off)
    if bar is not None:
        bar.close()
    timing['total'] = time.perf_counter() - t_start
    d = Diagnosis(
        verdict=verdict, culprit=None, ranking=ranking, where=where, evidence=ev,
        subsystem=subsystem, heldout_j0=j0, heldout_j_uncalibrated=j_uncal,
        recalibrated=recal, thresholds=thr, timing_s=timing,
        noise_floor=j_floor,
        record={'source': record.source, 'fs_hz': fs, 'duration_s': record.duration_s,
                'channels': names, 'floor_z': record.floor_z is not None,
                'train_s': split / fs, 'heldout_s': n_hold / fs, 'fit_fs_hz': ctx.fs_hz},
        steps=steps, rejected=rejected, explained=float(explained),
        partial=bool(partial_reasons), partial_reasons=partial_reasons,
        rankings=rankings, fits=first_fits, predictions=preds, split=split,
        blind_spots=blind_spots(effects, [s['effect'] for s in steps], names),
        mass_z={'sigma': MASS_PRIOR_SIGMA, 'baseline': mass_z(base_aug, nominal),
                'final': final_masses, 'off': sorted(masses_off)})
    if verdict == 'effect':
        d.culprit = d.culprits[0]
    return d


def mass_z(aug: Augmentation, nominal: TwinParams, exclude=()) -> dict[str, float]:
    """Return each nuisance mass of ``aug`` as log(value / configured) / MASS_PRIOR_SIGMA.

    Parameters
    ----------
    aug : Augmentation
        A model of the diagnosis (re-calibrated values in its overrides).
    nominal : TwinParams
        The configured (weighed) values.
    exclude : iterable of str
        Masses not to report (those an attributed effect owns, e.g. ``seat.mass`` once
        ``seat_mass`` is attributed).

    Returns
    -------
    dict
        ``{mass: z}`` for :data:`~seat_twin.gap.fitting.MASSES` (0 when not overridden):
        how many of the weighing's σ (±5 %) the model's mass is from the configured one.
    """
    mult = _multipliers(nominal, {m: aug.overrides[m] for m in MASSES
                                  if m in aug.overrides and m not in exclude})
    return {m: math.log(mult[m]) / MASS_PRIOR_SIGMA if m in mult else 0.0
            for m in MASSES if m not in exclude}


def masses_beyond_weighing(z: dict[str, float]) -> dict[str, float]:
    """Return the masses of ``z`` (:func:`mass_z`) at least MASS_CREDIT_Z σ off."""
    return {m: v for m, v in z.items() if abs(v) >= MASS_CREDIT_Z - 1e-9}


def mass_credit(ranking: list[dict], models: dict[str, Augmentation], current: Augmentation,
                nominal: TwinParams, fixed, p_min: float) -> dict | None:
    """Return the candidate credited because the current model needs an unweighable mass.

    Masses are weighed, so the re-calibration keeps them near the configured values (prior σ
    :data:`~seat_twin.gap.fitting.MASS_PRIOR_SIGMA`, ±5 %) but may move them up to ±15 %. An
    effect that *is* a mass change (feet on a footrest put their mass on the lower body)
    is then absorbed: the held-out gap cannot tell "M1 16 % heavier than weighed" from "feet
    on the footrest", only the weighed value can. When a mass of the current model is at
    least :data:`~seat_twin.gap.fitting.MASS_CREDIT_Z` σ off, the candidate that stands in
    for it (:attr:`~seat_twin.gap.fitting.Effect.stands_in_for`) is credited if, with every
    mass it does not own back within MASS_CREDIT_Z σ, it still fits the held-out part better
    than the current model (reduction > 0, P(J_h < J_before) ≥ ``p_min``): the two explain
    the record alike, and the effect without a mass no weighing allows.

    Parameters
    ----------
    ranking : list of dict
        The step's ranking (sorted by held-out gap).
    models : dict
        Each candidate's fitted model.
    current : Augmentation
        The model the step started from (the re-calibrated baseline in step 1).
    nominal : TwinParams
        The configured values.
    fixed : iterable of str
        Parameters owned by effects already attributed.
    p_min : float
        Least P(J_h < J_before) (the thresholds').

    Returns
    -------
    dict or None
        The credited ranking row, with ``mass_test``: ``{mass: {'z_before', 'z_after'}}``
        for the masses off by MASS_CREDIT_Z σ or more in the current model (``z_after``
        None for a mass the effect owns: ``seat_mass`` *is* M0); None when no mass is that
        far off or no candidate passes.
    """
    z_cur = mass_z(current, nominal, fixed)
    off = set(masses_beyond_weighing(z_cur))
    if not off:
        return None
    for row in ranking:       # best held-out gap first
        eff = REGISTRY[row['effect']]
        if not (off & set(eff.stands_in_for)) or not row['credible']:
            continue
        if not (row['reduction'] > 0 and row['p_improves'] >= p_min):
            continue
        own = {p.name for p in eff.parameters}
        z_new = mass_z(models[row['effect']], nominal, set(fixed) | own)
        if masses_beyond_weighing(z_new):
            continue
        return dict(row, mass_test={m: {'z_before': z_cur[m], 'z_after': z_new.get(m)}
                                    for m in sorted(off)})
    return None


def blind_spots(effects, attributed, channels) -> list[dict]:
    """Effects the record cannot show apart from rig drift, because a channel is missing.

    Parameters
    ----------
    effects : iterable of str
        Effects searched.
    attributed : iterable of str
        Effects the diagnosis attributed (they are not blind spots: the record showed them).
    channels : iterable of str
        Rig channels the record holds.

    Returns
    -------
    list of dict
        One ``{'effect', 'missing', 'reason'}`` per searched, unattributed effect whose
        :attr:`~seat_twin.gap.fitting.Effect.needs` are not all recorded: its absence from
        the verdict is no evidence that it is absent from the rig.
    """
    have, named = set(channels), set(attributed)
    out = []
    for e in effects:
        missing = [c for c in REGISTRY[e].needs if c not in have]
        if missing and e not in named:
            out.append({'effect': e, 'missing': missing,
                        'reason': f"without {', '.join(missing)} the re-calibration of the "
                                  f"rig's stiffness, damping and masses absorbs it "
                                  f"({REGISTRY[e].summary}): not attributing it is no "
                                  f"evidence that it is absent"})
    return out


def drift_test(heldout_gap: float, drift_refit_gap: float, reduction: float, *,
               first_step: bool, g_clear: float = math.inf) -> str:
    """Outcome of the "drift is not an effect" test of a candidate (module docstring, item 5).

    Parameters
    ----------
    heldout_gap : float
        Held-out gap J_h of the candidate (its values fitted on the training part).
    drift_refit_gap : float
        Held-out gap of the current model with its nuisance set refitted on the held-out part
        itself (NaN when not computed).
    reduction : float
        The candidate's held-out reduction 1 − J_h / J_before.
    first_step : bool
        The candidate is tested against the re-calibrated baseline (step 1).
    g_clear : float
        Reduction from which the test is waived in the first step (thresholds file; ∞ when
        absent).

    Returns
    -------
    str
        ``beaten`` (J_h below the drift refit), ``waived`` (not below it, but a first-step
        reduction ≥ g_clear) or ``failed``.

    Notes
    -----
    The drift refit fits about a dozen stiffness, damping and mass values to the held-out
    part alone, in sample: on 18 s it can take up the signature of a mechanism whose values,
    fitted on the training part, do not carry over exactly (a slide's rest offset drags
    them). g_clear is at least half the held-out gap (:data:`G_CLEAR_MIN`) and twice the
    largest reduction the best candidate of any calibration null reached, with or without
    beating the refit; the nulls' candidates that failed the refit stayed far below it
    (docs/gap.md, step 6). It is waived in the first step only, where the nulls calibrate it
    (their decision is the first step's); a later step measures against a model with
    effects, for which no null was run. A waived step of a multi-effect diagnosis is marked
    ``confirmed`` once the final model beats the same refit without it.
    """
    if heldout_gap < drift_refit_gap:
        return 'beaten'
    if first_step and reduction >= g_clear:
        return 'waived'
    return 'failed'


def decide_verdict(j0: float, j_final: float, j_floor: float, attributed: bool,
                   thr: dict, waived=(), masses_off=None) -> tuple[str, float, list[str]]:
    """Verdict of a diagnosis from its held-out gaps (module docstring, item 6).

    Parameters
    ----------
    j0 : float
        Held-out gap of the re-calibrated baseline.
    j_final : float
        Held-out gap of the model with every attributed effect (``j0`` when none).
    j_floor : float
        Part of the held-out gap that sensor noise explains (final model's residual).
    attributed : bool
        At least one effect passed the tests.
    thr : dict
        Thresholds (``j_none``; ``r_none`` when calibrated).
    waived : iterable of (str, float, float)
        (effect, its held-out gap, the drift refit's) of each attributed effect whose drift
        test was waived (:func:`drift_test`): each makes an ``effect`` verdict partial.
    masses_off : dict, optional
        ``{mass: z}`` of the final model's masses at least
        :data:`~seat_twin.gap.fitting.MASS_CREDIT_Z` σ of the weighing from the configured
        ones (:func:`mass_z`). With nothing attributed they make the verdict
        ``unexplained``: ``none`` says the twin reproduces the record with values a rig may
        have, and a mass no weighing allows is not one.

    Returns
    -------
    verdict : str
        ``effect``, ``unexplained`` or ``none``.
    explained : float
        (J₀ − J_final) / (J₀ − j_floor), at most 1; 1 when effects are attributed and J₀ is
        at the noise floor already (J₀ ≤ j_floor), 0 when nothing is attributed.
    partial_reasons : list of str
        Why an ``effect`` verdict is partial (empty: it is not).
    """
    r_none = thr.get('r_none', math.inf)
    excess = j0 - j_floor
    if not attributed:
        explained = 0.0
    elif excess > 0:
        # a share: a final gap below the floor's estimate explains all of the excess
        explained = min(1.0, (j0 - j_final) / excess)
    else:
        # the held-out gap was at the noise floor already (an effect credited for the mass
        # it stands in for, :func:`mass_credit`): nothing above the floor is left unexplained
        explained = 1.0
    reasons: list[str] = []
    if attributed:
        if explained < EXPLAINED_MIN:
            return 'unexplained', float(explained), reasons
        # something outside the library may remain: too little explained, or a gap left
        # above what noise explains, absolutely (j_none) or relative to this record's noise
        # floor (r_none: no re-calibrated drift-only null left more). A right model whose
        # fit did not converge also leaves more (a body softening fitted 20-30 % off leaves
        # 2.6-3.2 x the floor): the flag then says, truly, that the model is not yet at the
        # noise (docs/gap.md, step 8, for what it flags on the validation campaigns)
        if explained < PARTIAL_BELOW:
            reasons.append(f'they explain only {explained:.0%} (< {PARTIAL_BELOW:.0%})')
        if j_final > thr['j_none']:
            reasons.append(f"the gap left ({j_final:.4f}) is above what noise explains "
                           f"({thr['j_none']:.4f})")
        if j_floor > 0 and j_final > r_none * j_floor:
            reasons.append(f"the gap left ({j_final:.4f}) is {j_final / j_floor:.2f} x this "
                           f"record's noise floor ({j_floor:.4f}), above the "
                           f"{r_none:.2f} x (r_none) that no drift-only null exceeded")
        for eff, j_h, j_drift in waived:
            reasons.append(f"re-tuning the rig's values on the held-out part reproduces it "
                           f"better ({j_drift:.4f}) than {eff} fitted on the training part "
                           f"({j_h:.4f}): {eff} is credited because it takes away at least "
                           f"g_clear of the held-out gap, but its fit does not carry over "
                           f"whole")
        return 'effect', float(explained), reasons
    if above_noise(j0, j_floor, thr):
        return 'unexplained', 0.0, reasons
    if masses_off:
        # within noise, but only with a mass the weighing rules out (no drift-only null's
        # re-calibration moved one 2 sigma, except one at sigma 0.2 whose M2 went -3 sigma)
        return 'unexplained', 0.0, reasons
    return 'none', 0.0, reasons


def above_noise(j: float, j_floor: float, thr: dict) -> bool:
    """Return whether a held-out gap ``j`` is above what noise explains.

    Absolutely (``thr['j_none']``), or relative to the record's own noise floor ``j_floor``
    (``thr['r_none']``, calibrated on drift-only trials; absent: not used).
    """
    return j > thr['j_none'] or (j_floor > 0 and j > thr.get('r_none', math.inf) * j_floor)


def _with_effects(nuisance: dict, steps: list[dict]) -> Augmentation:
    """Return the twin with ``nuisance`` values and the effects of ``steps`` added."""
    aug = Augmentation(dict(nuisance))
    for o in steps:
        aug = REGISTRY[o['effect']].augment(aug, o['params'])
    return aug


def effect_sizes(steps: list[dict], nuisance: dict, pred, names: list[str],
                 floors: dict) -> list[dict[str, float]]:
    """Each attributed effect's own size in the final model.

    The validation calls an effect dominant by its clean gap: the smaller of what it does
    alone to the rig and what it adds on top of the others (two effects can mask or amplify
    each other). The same two measures are taken on the identified model, whose nuisance
    values are ``nuisance`` and whose effects are those of ``steps`` at their fitted
    parameters; each is the normalised mean-square change of the predicted channels over the
    whole record, by the validation's measure (:func:`seat_twin.gap.where.change_size`): mean
    over channels of var(y_a,c − y_b,c) / max(std y_a,c, std y_b,c, floor_c)². Normalised by
    the signals compared, not by the record's scale s_c: a sensor gain g < 1 has already
    scaled the recorded channel down, and by s_c its size would be inflated by 1/g² against
    the effects it is ranked with (two-effect trials 30, 84, 96 of seed 2).

    - ``on_top``: the final model against the final model without effect i;
    - ``alone``: the twin with effect i only against the twin with no effect (both with the
      final nuisance values);
    - ``size`` = min(on_top, alone).

    Parameters
    ----------
    steps : list of dict
        Attributed steps (``effect``, ``params``), in the order found.
    nuisance : dict
        Nuisance values of the final model (flat names).
    pred : callable
        Augmentation -> predicted channels (dict of arrays).
    names : list of str
        Channels scored.
    floors : dict
        Normalisation floors per channel (:func:`seat_twin.gap.where.channel_floors`).

    Returns
    -------
    list of dict
        One ``{'size', 'on_top', 'alone'}`` per step [1].
    """
    def ms(a, b):
        return W.change_size({c: a[c] for c in names}, b, floors)

    sims: dict[tuple, dict] = {}

    def with_steps(idx) -> dict:
        # each subset simulated once: with two effects, "without one" is "the other alone"
        key = tuple(idx)
        if key not in sims:
            sims[key] = pred(_with_effects(nuisance, [steps[j] for j in key]))
        return sims[key]

    n = len(steps)
    full, bare = with_steps(range(n)), with_steps(())
    out = []
    for i in range(n):
        on_top = ms(full, with_steps(j for j in range(n) if j != i))
        alone = ms(with_steps([i]), bare)
        out.append({'size': min(on_top, alone), 'on_top': on_top, 'alone': alone})
    return out


def _heldout_without(others: list[dict], nuisance: dict, ctx, score) -> float:
    """Held-out gap of the final model without one of its attributed effects.

    Parameters
    ----------
    others : list of dict
        The other attributed steps (``effect``, ``params``), applied in the order found.
    nuisance : dict
        Nuisance values of the final model (flat names).
    ctx : FitContext or None
        Training context: the nuisance set is re-fitted on it without the removed effect
        (what the rest of the model can absorb of it); None keeps ``nuisance`` as it is (the
        pipeline without re-calibration).
    score : callable
        Augmentation -> held-out gap J.

    Returns
    -------
    float
    """
    rest = _with_effects(nuisance, others)
    fixed = {p.name for o in others for p in REGISTRY[o['effect']].parameters}
    if ctx is not None:
        free = [k for k in NUISANCE if k not in fixed]
        base = rest.without(free)
        nuis, _j = calibrate_nuisance(ctx, base.with_, {k: v for k, v in rest.overrides.items()
                                                         if k in free},
                                      max_nfev=NUISANCE_MAX_NFEV, exclude=fixed)
        rest = base.with_(nuis)
    return score(rest)


__all__ = ['Diagnosis', 'diagnose', 'decide_verdict', 'drift_test', 'effect_sizes', 'blind_spots',
           'load_thresholds', 'store_thresholds', 'G_CLEAR_MIN', 'block_bootstrap',
           'THRESHOLDS_FILE', 'MAX_EFFECTS']
