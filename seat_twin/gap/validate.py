"""Validation of the gap diagnosis on synthetic rig bags whose effects are withheld.

Each trial (:func:`run_trial`) draws a truth with :mod:`seat_twin.gap.truth`, writes it as a
rig bag (jittered stamps) plus the nominal parameters file into a temporary directory, and
runs the diagnoser on those two files only (``load_rig_bag`` + ``params_from_file`` +
``diagnose``) — the same path as ``seat-twin gap``. :func:`validate` runs the trials as a
campaign (:func:`seat_twin.campaign.run_tasks`: a local Dask cluster, an existing one, or
serially) and scores them; :func:`calibrate` runs drift-only null trials to set the decision
thresholds. Every task carries its own seed, so the result does not depend on the workers.
"""
from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from seat_twin.gap.effects import EFFECTS

VERDICT_COLUMNS = list(EFFECTS) + ['none', 'unexplained']
RANDOMISE = 0.1        # default σ (log) of the rig's stiffness/damping around the nominal
MASS_UNCERTAINTY = 0.05  # default: the rig's masses within ±5 % of the configured ones
MIN_SHIPPED_TRIALS = 30  # calibration trials needed to replace the shipped thresholds
NEVER_DECIDE = {'g_min': 1e9, 'p_min': 1.0, 'j_none': 1e9}


def _nominal_yaml(path: Path, flat: dict) -> None:
    import yaml

    tree: dict = {}
    for k, v in flat.items():
        node = tree
        parts = k.split('.')
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = v
    path.write_text(yaml.safe_dump({'twin': {'ros__parameters': tree}}, sort_keys=True))


def run_trial(task: dict, pool=None) -> dict:
    """Run one trial and return its JSON-ready result.

    Parameters
    ----------
    task : dict
        ``seed``, ``index``, ``duration_s``, ``p_none``, ``effect`` (forced, or None),
        ``n_effects``, ``randomise``, ``mass_uncertainty``, ``out_of_library``,
        ``thresholds`` (or None: the file's), ``thresholds_file``, ``recalibrate``.
    pool : tuple, optional
        The excitation recordings (:func:`seat_twin.gap.truth.excitation_pool`), sent to each
        worker once by the campaign.

    Returns
    -------
    dict
    """
    from seat_twin.gap import truth as T
    from seat_twin.gap.diagnose import STEP_KEYS, diagnose, load_thresholds
    from seat_twin.gap.rig import load_rig_bag, write_rig_bag
    from seat_twin.jsonio import to_jsonable
    from seat_twin.model.params import TwinParams, params_from_file

    if pool is not None:
        T.set_excitation_pool(pool)
    rng = np.random.default_rng([task['seed'], task['index']])
    nominal = TwinParams()
    t0 = time.perf_counter()
    trial = T.make_trial(rng, nominal, task['duration_s'], p_none=task['p_none'],
                         effect=task.get('effect'), randomise=task['randomise'],
                         n_effects=task.get('n_effects', 1),
                         mass_uncertainty=task.get('mass_uncertainty', 0.0),
                         out_of_library=task.get('out_of_library'), imperfections=True,
                         retune=True)
    thr = task.get('thresholds') or load_thresholds(task['recalibrate'],
                                                    task.get('thresholds_file'))
    with tempfile.TemporaryDirectory(prefix='gap_trial_') as tmp:
        bag = write_rig_bag(Path(tmp) / 'rig', trial.record, t_ns=trial.info.get('t_ns'))
        pfile = Path(tmp) / 'twin.yaml'
        _nominal_yaml(pfile, nominal.to_flat())
        t1 = time.perf_counter()
        rec = load_rig_bag(bag)
        d = diagnose(rec, params_from_file(pfile), progress=False, thresholds=thr,
                     recalibrate=task['recalibrate'],
                     max_effects=task.get('max_effects', 3))
    top = d.ranking[0] if d.ranking else None
    truth_effects = trial.info['effects']
    first = d.rankings[0] if d.rankings else []
    true_rank = next((r for r in first if truth_effects and r['effect'] == truth_effects[0]),
                     None)
    j_final = d.steps[-1]['heldout_gap_after'] if d.steps else d.heldout_j0
    best = d.steps[0] if d.steps else d.rejected
    return {
        'index': task['index'], 'truth': trial.effect, 'truth_effects': truth_effects,
        'truth_params': T.truth_label(trial.truth), 'effect_gaps': trial.info['effect_gaps'],
        'visible': trial.info['visible'], 'channels': trial.info['channels'],
        'gaps_after_retuning': trial.info['gaps_after_retuning'],
        'imperfections': {k: v for k, v in trial.info.get('imperfections', {}).items()},
        'clean_gap': trial.info['clean_gap'], 'fs_hz': trial.info['fs_hz'],
        'multipliers': trial.info['multipliers'],
        'clean_nuisance_gap': trial.info['clean_nuisance_gap'],
        'windows': trial.info['windows'],
        'verdict': d.verdict, 'culprit': d.culprit, 'culprits': d.culprits,
        'partial': d.partial, 'partial_reasons': d.partial_reasons, 'explained': d.explained,
        'blind_spots': [b['effect'] for b in d.blind_spots],
        'mass_z': d.mass_z,
        'predicted': d.culprit if d.verdict == 'effect' else d.verdict,
        'steps': [{k: s.get(k) for k in STEP_KEYS} for s in d.steps],
        # the candidate the last step turned down: what a further effect would have had to
        # beat (the later steps' null distribution, on trials whose effects are all named)
        # (in JSON form: a drift refit not computed, NaN, is null, so results compare equal
        # across runs)
        'rejected': (to_jsonable({k: d.rejected.get(k)
                                  for k in ('step', 'effect', 'params', 'reduction',
                                            'p_improves', 'heldout_gap_before',
                                            'heldout_gap_after', 'heldout_gap_drift_refit',
                                            'drift_test', 'credible')})
                     if d.rejected else None),
        'top': top['effect'] if top else None,
        'top_reduction': best['reduction'] if best else 0.0,
        'top_p_improves': best['p_improves'] if best else 0.0,
        # the first step's own outcome (a waived then confirmed step did not beat it there)
        'top_beats_drift': bool(best and best['drift_test'] == 'beaten'),
        'top_params': top['params'] if top else {},
        'true_effect_reduction': true_rank['reduction'] if true_rank else None,
        'heldout_gap_before': d.heldout_j0,
        'heldout_gap_after': j_final,
        'heldout_gap_uncalibrated': d.heldout_j_uncalibrated,
        'noise_floor': d.noise_floor,
        'reduction_attributed': 1.0 - j_final / d.heldout_j0 if d.heldout_j0 > 0 else 0.0,
        'generate_s': t1 - t0, 'diagnose_s': d.timing_s['total'],
        'thresholds_file': thr.get('file'),
    }


def _run_many(tasks: list[dict], workers: int | None, scheduler: str | None, progress: bool,
              desc: str) -> list[dict]:
    from seat_twin.campaign import run_tasks
    from seat_twin.gap.truth import excitation_pool

    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(tasks), desc=desc, file=sys.stderr, unit='trial')

    def tick(done, total):
        if bar is not None:
            bar.update(done - bar.n)
    try:
        out = run_tasks(run_trial, tasks, shared={'pool': excitation_pool()}, workers=workers,
                        scheduler=scheduler, progress=tick)
    finally:
        if bar is not None:
            bar.close()
    return out


def _rate(k: int, n: int) -> float:
    return k / n if n else math.nan


def rate_interval(k: int, n: int, level: float = 0.95) -> list[float]:
    """Wilson score interval of a rate k/n (``scipy.stats.binomtest``), [low, high].

    A campaign of n trials measures each rate with a binomial uncertainty: 28/30 is
    compatible with anything from 79 % to 98 % at 95 %. Printed beside every score so that
    a rate is never read as more certain than its trials make it. ``[nan, nan]`` for n = 0.
    """
    if not n:
        return [math.nan, math.nan]
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=level, method='wilson')
    return [float(ci.low), float(ci.high)]


def summarise(results: list[dict]) -> dict:
    """Score a campaign.

    Categories: ``single`` (one library effect), ``double`` (two), ``none`` (drift only),
    ``ool`` (out-of-library family).

    Returns
    -------
    dict
        ``culprit_accuracy`` (single: first culprit right), ``single_set_accuracy`` (right
        and nothing extra), ``set_accuracy`` / ``first_culprit_accuracy`` (double),
        ``false_alarm_rate`` (none: an effect named), ``none_unexplained_rate``,
        ``ool_flagged_rate`` (``unexplained`` or a partial effect), ``ool_unexplained_rate``,
        ``right_set_partial_rate`` / ``wrong_set_flagged_rate`` (effect trials whose set is
        right and yet flagged partial / whose set is wrong and flagged partial or
        ``unexplained``), ``mass_credit_right_rate`` (of the effects credited by the mass
        test, the share that are true effects), ``median_heldout_reduction`` (effect
        trials: 1 − J_final/J₀ of the attributed model), the confusion matrix of the first
        culprit, and the misses (each with what re-tuning the rig's values leaves of its
        effects, ``gaps_after_retuning``). Every
        rate also has its ``counts`` [successes, trials] and its Wilson 95 % interval
        (``intervals_95``, :func:`rate_interval`).
    """
    def kind(r):
        if r['truth'].startswith('ool:'):
            return 'ool'
        return {0: 'none', 1: 'single'}.get(len(r['truth_effects']), 'double')
    cats: dict[str, list] = {'single': [], 'double': [], 'none': [], 'ool': []}
    for r in results:
        cats[kind(r)].append(r)
    single, double, null, ool = cats['single'], cats['double'], cats['none'], cats['ool']

    def first_ok(r):
        return r['verdict'] == 'effect' and r['culprits'][:1] == r['truth_effects'][:1]

    def set_ok(r):
        return r['verdict'] == 'effect' and sorted(r['culprits']) == sorted(r['truth_effects'])

    def flagged(r):     # not told as the whole answer: unexplained, or an effect flagged partial
        return r['verdict'] == 'unexplained' or r['partial']
    rows = [r for r in results if kind(r) in ('single', 'double', 'none')]
    confusion: dict = {}
    for r in rows:
        confusion.setdefault(r['truth'], {})
        confusion[r['truth']][r['predicted']] = confusion[r['truth']].get(r['predicted'], 0) + 1
    eff = single + double
    eff_right = [r for r in eff if set_ok(r)]
    eff_wrong = [r for r in eff if not set_ok(r)]
    red = [r['reduction_attributed'] for r in eff]
    # per true effect left unnamed: whether the diagnosis listed it as a blind spot (a
    # channel it needs was not recorded)
    unnamed = [e in r.get('blind_spots', ()) for r in eff for e in r['truth_effects']
               if not (r['verdict'] == 'effect' and e in r['culprits'])]
    credited = [s['effect'] in r['truth_effects'] for r in results
                for s in r.get('steps', ()) if s.get('drift_test') == 'mass']
    misses = [r for r in results if
              (kind(r) in ('single', 'double') and not set_ok(r))
              or (kind(r) == 'none' and r['verdict'] != 'none')
              or (kind(r) == 'ool' and not flagged(r))]
    # every rate as (successes, trials): the rate, its count and its 95 % interval
    counts = {
        'culprit_accuracy': (sum(map(first_ok, single)), len(single)),
        'single_set_accuracy': (sum(map(set_ok, single)), len(single)),
        'set_accuracy': (sum(map(set_ok, double)), len(double)),
        'first_culprit_accuracy': (sum(map(first_ok, double)), len(double)),
        'false_alarm_rate': (sum(r['verdict'] == 'effect' for r in null), len(null)),
        'none_unexplained_rate': (sum(r['verdict'] == 'unexplained' for r in null), len(null)),
        'ool_flagged_rate': (sum(map(flagged, ool)), len(ool)),
        'ool_unexplained_rate': (sum(r['verdict'] == 'unexplained' for r in ool), len(ool)),
        # what the caveats are worth on effect trials: how often a right set still carries
        # the partial flag, and how often a wrong one (an effect missed or extra, nothing
        # named) is flagged partial or unexplained rather than told as the whole answer
        'right_set_partial_rate': (sum(r['partial'] for r in eff_right), len(eff_right)),
        'wrong_set_flagged_rate': (sum(map(flagged, eff_wrong)), len(eff_wrong)),
        'unnamed_blind_spot_rate': (sum(unnamed), len(unnamed)),
        # effects credited by the mass test (step 6): the share that were true effects
        'mass_credit_right_rate': (sum(credited), len(credited)),
    }
    out = {'trials': len(results), 'single_trials': len(single),
           'double_trials': len(double), 'null_trials': len(null), 'ool_trials': len(ool),
           'false_alarms': counts['false_alarm_rate'][0]}
    out.update({key: _rate(k, n) for key, (k, n) in counts.items()})
    out['counts'] = {key: [int(k), int(n)] for key, (k, n) in counts.items()}
    out['intervals_95'] = {key: rate_interval(k, n) for key, (k, n) in counts.items()}
    return {
        **out,
        'median_heldout_reduction': float(np.median(red)) if red else math.nan,
        'median_diagnose_s': float(np.median([r['diagnose_s'] for r in results]))
        if results else math.nan,
        'max_diagnose_s': float(max((r['diagnose_s'] for r in results), default=math.nan)),
        'confusion': confusion,
        'misses': [{k: r[k] for k in ('index', 'truth', 'truth_effects', 'verdict', 'culprits',
                                      'partial', 'explained', 'top', 'top_reduction',
                                      'top_p_improves', 'clean_gap', 'gaps_after_retuning',
                                      'truth_params')}
                   for r in misses],
    }


def _tasks(trials: int, seed: int, **kw) -> list[dict]:
    return [dict(seed=seed, index=i, **kw) for i in range(trials)]


def validate(trials: int, seed: int, *, duration_s: float = 90.0, p_none: float = 0.2,
             n_effects: int = 1, randomise: float = RANDOMISE,
             mass_uncertainty: float = 0.0, out_of_library: bool = False,
             workers: int | None = None, scheduler: str | None = None,
             progress: bool = True, thresholds: dict | None = None,
             thresholds_file: str | None = None, recalibrate: bool = True) -> dict:
    """Run ``trials`` trials (seed ``seed``) and return the summary (+ ``results``).

    Parameters
    ----------
    trials, seed : int
    duration_s : float
        Record length per trial [s].
    p_none : float
        Probability of a drift-only trial.
    n_effects : int
        Library effects per effect trial (1 or 2).
    randomise : float
        σ of the log-normal draw of the rig's stiffness/damping.
    mass_uncertainty : float
        The rig's masses within ± this fraction.
    out_of_library : bool
        Every trial carries one random out-of-library family instead.
    workers : int, optional
        Local Dask cluster size (0: serial in this process).
    scheduler : str, optional
        Address of an existing Dask scheduler.
    progress : bool
    thresholds : dict, optional
        Decision thresholds (default: read from ``thresholds_file`` or the shipped file).
    thresholds_file : str, optional
    recalibrate : bool
        The diagnoser re-calibrates its nuisance set.

    Returns
    -------
    dict
    """
    from seat_twin.gap.diagnose import load_thresholds

    thr = thresholds or load_thresholds(recalibrate, thresholds_file)
    tasks = _tasks(trials, seed, duration_s=duration_s, p_none=p_none, effect=None,
                   n_effects=n_effects, randomise=randomise,
                   mass_uncertainty=mass_uncertainty,
                   out_of_library='random' if out_of_library else None, thresholds=thr,
                   recalibrate=recalibrate)
    res = _run_many(tasks, workers, scheduler, progress, 'gap validate')
    out = summarise(res)
    out.update({'seed': seed, 'duration_s': duration_s, 'p_none': p_none,
                'n_effects': n_effects, 'randomise': randomise,
                'mass_uncertainty': mass_uncertainty, 'out_of_library': out_of_library,
                'recalibrate': recalibrate, 'thresholds_file': thr.get('file'),
                'thresholds': {k: thr[k] for k in ('g_min', 'g_clear', 'p_min', 'j_none')
                               if k in thr},
                'results': res})
    return out


def calibrate(trials: int, seed: int, *, duration_s: float = 90.0,
              randomise: tuple[float, ...] = (0.1, 0.2),
              mass_uncertainty: float = MASS_UNCERTAINTY, workers: int | None = None,
              scheduler: str | None = None, progress: bool = True,
              recalibrate: bool = True) -> dict:
    """Set the decision thresholds from drift-only null trials.

    No effect; the rig's stiffness and damping drawn at each σ of ``randomise`` (``trials``
    each), the masses uncertain by ± ``mass_uncertainty``.

    Rule:

    - ``g_min`` = max(0.03, 1.25 × the 95th percentile of the best candidate's held-out
      reduction over all null trials, 2 × the largest reduction of a null candidate that
      also beat the held-out drift refit);
    - ``j_none`` = 3 × the 95th percentile of the baseline's held-out gap J₀;
    - ``r_none`` = 1.25 × the largest ratio of J₀ to the record's noise floor;
    - ``g_clear`` = max(g_min, 0.5, 2 × the largest reduction of the best null candidate):
      from it the first step waives the drift-refit test
      (:func:`seat_twin.gap.diagnose.drift_test`; 0.5 = ``G_CLEAR_MIN``);
    - ``p_min`` = 0.95.

    Returns
    -------
    dict
        ``thresholds`` (with their ``provenance``) and ``results``.
    """
    from seat_twin.gap.diagnose import G_CLEAR_MIN

    tasks = []
    for k, sigma in enumerate(randomise):
        tasks += [dict(t, index=k * trials + t['index'])
                  for t in _tasks(trials, seed, duration_s=duration_s, p_none=1.0,
                                  effect='none', randomise=sigma,
                                  mass_uncertainty=mass_uncertainty,
                                  thresholds=NEVER_DECIDE, recalibrate=recalibrate)]
    res = _run_many(tasks, workers, scheduler, progress, 'gap calibrate')
    best = np.array([r['top_reduction'] for r in res])
    beat = np.array([r['top_reduction'] for r in res if r['top_beats_drift']] or [0.0])
    j0 = np.array([r['heldout_gap_before'] for r in res])
    ratio = np.array([r['heldout_gap_before'] / r['noise_floor'] for r in res
                      if r['noise_floor'] > 0] or [1.0])
    sig = ' '.join(f'{s:g}' for s in randomise)
    g_min = float(max(0.03, 1.25 * np.quantile(best, 0.95), 2.0 * beat.max()))
    thr = {
        'g_min': g_min,
        'g_clear': float(max(g_min, G_CLEAR_MIN, 2.0 * best.max())),
        'p_min': 0.95,
        'j_none': float(3.0 * np.quantile(j0, 0.95)),
        'r_none': float(1.25 * ratio.max()),
        'provenance': {
            'command': f'seat-twin gap validate --calibrate --trials {trials} --seed {seed} '
                       f'--randomise {sig} --mass-uncertainty {mass_uncertainty} '
                       f'--duration {duration_s:g}'
                       + ('' if recalibrate else ' --no-recalibrate'),
            'null_trials': len(res), 'seed': seed, 'duration_s': duration_s,
            'randomise': list(randomise), 'mass_uncertainty': mass_uncertainty,
            'recalibrate': recalibrate,
            'best_reduction_max': float(best.max()),
            'best_reduction_p95': float(np.quantile(best, 0.95)),
            'beats_drift_count': int(sum(r['top_beats_drift'] for r in res)),
            'beats_drift_reduction_max': float(beat.max()),
            'j0_p95': float(np.quantile(j0, 0.95)), 'j0_max': float(j0.max()),
            'j0_over_noise_floor_max': float(ratio.max()),
            'rule': 'g_min = max(0.03, 1.25 x p95 null best reduction, 2 x max null reduction '
                    'that beat the held-out drift refit); j_none = 3 x p95 null J0; '
                    'r_none = 1.25 x max null J0 / noise floor; g_clear = max(g_min, 0.5, 2 x '
                    'max null best reduction); p_min = 0.95',
            'date': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
        },
    }
    return {'thresholds': thr, 'results': res}


__all__ = ['validate', 'calibrate', 'run_trial', 'summarise', 'VERDICT_COLUMNS',
           'MIN_SHIPPED_TRIALS']
