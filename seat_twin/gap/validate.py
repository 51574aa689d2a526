"""Validation of the gap diagnosis on synthetic rig bags whose effect is withheld.

Each trial (:func:`run_trial`) draws a truth with :mod:`seat_twin.gap.truth`, writes it as a
rig bag plus the nominal parameters file into a temporary directory, and runs the diagnoser on
those two files only (``load_rig_bag`` + ``params_from_file`` + ``diagnose``) — the same path
as ``seat-twin gap``. :func:`validate` runs trials in worker processes and scores them;
:func:`calibrate` runs null trials (no effect) to set the decision thresholds.
"""
from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from seat_twin.gap.library import EFFECTS

VERDICT_COLUMNS = list(EFFECTS) + ['none', 'unexplained']
RANDOMISE = 0.1   # default σ (log) of the rig's stiffness/damping around the nominal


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


def run_trial(args: tuple) -> dict:
    """One trial: (seed, index, duration_s, p_none, thresholds or None, effect or None,
    randomise σ, recalibrate)."""
    seed, index, duration_s, p_none, thresholds, effect, randomise, recalibrate = args
    from seat_twin.gap.diagnose import diagnose
    from seat_twin.gap.rig import load_rig_bag, write_rig_bag
    from seat_twin.gap.truth import make_trial, truth_label
    from seat_twin.model.params import TwinParams, params_from_file

    rng = np.random.default_rng([seed, index])
    nominal = TwinParams()
    t0 = time.perf_counter()
    trial = make_trial(rng, nominal, duration_s, p_none=p_none, effect=effect,
                       randomise=randomise)
    with tempfile.TemporaryDirectory(prefix='gap_trial_') as tmp:
        bag = write_rig_bag(Path(tmp) / 'rig', trial.record)
        pfile = Path(tmp) / 'twin.yaml'
        _nominal_yaml(pfile, nominal.to_flat())
        t1 = time.perf_counter()
        rec = load_rig_bag(bag)
        d = diagnose(rec, params_from_file(pfile), progress=False, thresholds=thresholds,
                     recalibrate=recalibrate)
    top = d.ranking[0] if d.ranking else None
    true_rank = next((r for r in d.ranking if r['effect'] == trial.effect), None)
    return {
        'index': index, 'truth': trial.effect, 'truth_params': truth_label(trial.truth),
        'clean_gap': trial.info['clean_gap'], 'fs_hz': trial.info['fs_hz'],
        'multipliers': trial.info['multipliers'],
        'clean_nuisance_gap': trial.info['clean_nuisance_gap'],
        'heldout_gap_uncalibrated': d.heldout_j_uncalibrated,
        'windows': trial.info['windows'],
        'verdict': d.verdict, 'culprit': d.culprit,
        'predicted': d.culprit if d.verdict == 'effect' else d.verdict,
        'top': top['effect'] if top else None,
        'top_reduction': top['reduction'] if top else 0.0,
        'top_p_improves': top['p_improves'] if top else 0.0,
        'top_confidence': top['confidence'] if top else 0.0,
        'top_params': top['params'] if top else {},
        'true_effect_reduction': true_rank['reduction'] if true_rank else None,
        'heldout_gap_before': d.heldout_j0,
        'heldout_gap_after': top['heldout_gap_after'] if top else d.heldout_j0,
        'generate_s': t1 - t0, 'diagnose_s': d.timing_s['total'],
    }


def _run_many(jobs: list[tuple], workers: int, progress: bool, desc: str) -> list[dict]:
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(jobs), desc=desc, file=sys.stderr, unit='trial')
    out = []
    if workers <= 1:
        for j in jobs:
            out.append(run_trial(j))
            if bar:
                bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            for r in ex.map(run_trial, jobs):
                out.append(r)
                if bar:
                    bar.update(1)
    if bar:
        bar.close()
    return sorted(out, key=lambda r: r['index'])


def summarise(results: list[dict]) -> dict:
    """Culprit accuracy, confusion matrix, false alarms on ``none``, median reduction."""
    eff = [r for r in results if r['truth'] != 'none']
    null = [r for r in results if r['truth'] == 'none']
    rows = sorted({r['truth'] for r in results}, key=lambda k: (VERDICT_COLUMNS + ['none']).index(k))
    confusion = {t: {c: 0 for c in VERDICT_COLUMNS} for t in rows}
    for r in results:
        confusion[r['truth']][r['predicted']] += 1
    confusion = {t: {c: n for c, n in row.items() if n} for t, row in confusion.items()}
    correct_eff = sum(r['predicted'] == r['truth'] for r in eff)
    correct_all = correct_eff + sum(r['predicted'] == 'none' for r in null)
    fa = sum(r['verdict'] == 'effect' for r in null)
    red = [r['top_reduction'] for r in eff]
    return {
        'trials': len(results), 'effect_trials': len(eff), 'null_trials': len(null),
        'culprit_accuracy': correct_eff / len(eff) if eff else math.nan,
        'overall_accuracy': correct_all / len(results) if results else math.nan,
        'false_alarm_rate': fa / len(null) if null else math.nan,
        'false_alarms': fa,
        'median_heldout_reduction': float(np.median(red)) if red else math.nan,
        'median_true_effect_reduction': float(np.median(
            [r['true_effect_reduction'] for r in eff if r['true_effect_reduction'] is not None]
            or [math.nan])),
        'confusion': confusion,
        'median_diagnose_s': float(np.median([r['diagnose_s'] for r in results])),
        'misses': [{k: r[k] for k in ('index', 'truth', 'predicted', 'top', 'top_reduction',
                                      'top_p_improves', 'clean_gap', 'truth_params')}
                   for r in results if r['predicted'] != r['truth']
                   and not (r['truth'] == 'none' and r['predicted'] == 'none')],
    }


def validate(trials: int, seed: int, *, duration_s: float = 90.0, p_none: float = 0.2,
             workers: int | None = None, progress: bool = True,
             thresholds: dict | None = None, randomise: float = RANDOMISE,
             recalibrate: bool = True) -> dict:
    """Run ``trials`` trials (seed ``seed``) and return the summary (+ ``results``).

    ``randomise``: σ of the log-normal draw of the rig's stiffness/damping around the
    nominal (0: the rig is nominal apart from the effect); ``recalibrate``: the diagnoser
    re-calibrates its nuisance set."""
    workers = workers or min(2, os.cpu_count() or 1)
    jobs = [(seed, i, duration_s, p_none, thresholds, None, randomise, recalibrate)
            for i in range(trials)]
    res = _run_many(jobs, workers, progress, 'gap validate')
    out = summarise(res)
    out.update({'seed': seed, 'duration_s': duration_s, 'p_none': p_none,
                'randomise': randomise, 'recalibrate': recalibrate, 'results': res})
    return out


def calibrate(trials: int, seed: int, *, duration_s: float = 90.0, workers: int | None = None,
              progress: bool = True, write: str | Path | None = None,
              randomise: float = RANDOMISE, recalibrate: bool = True) -> dict:
    """Set the thresholds from ``trials`` null trials (truth = nominal + noise):

    - ``g_min`` = max(0.03, 2 × the largest best-candidate held-out reduction seen) — a
      margin above the 95th percentile the note recommends, because N is small;
    - ``j_none`` = 3 × the 95th percentile of the nominal held-out gap J₀;
    - ``p_min`` = 0.95 (note §3 step 5).

    With ``write``, store them (with their provenance) as JSON at that path.
    """
    workers = workers or min(2, os.cpu_count() or 1)
    big = {'g_min': 1e9, 'p_min': 1.0, 'j_none': 1e9}   # never decide: collect raw numbers
    jobs = [(seed, i, duration_s, 1.0, big, 'none', randomise, recalibrate)
            for i in range(trials)]
    res = _run_many(jobs, workers, progress, 'gap calibrate')
    best = np.array([r['top_reduction'] for r in res])
    j0 = np.array([r['heldout_gap_before'] for r in res])
    thr = {
        'g_min': float(max(0.03, 2.0 * best.max())),
        'p_min': 0.95,
        'j_none': float(3.0 * np.quantile(j0, 0.95)),
        'provenance': {
            'command': f'seat-twin gap validate --calibrate --trials {trials} --seed {seed} '
                       f'--randomise {randomise}' + ('' if recalibrate else ' --no-recalibrate'),
            'null_trials': trials, 'seed': seed, 'duration_s': duration_s,
            'randomise': randomise, 'recalibrate': recalibrate,
            'best_reduction_max': float(best.max()),
            'best_reduction_p95': float(np.quantile(best, 0.95)),
            'j0_p95': float(np.quantile(j0, 0.95)), 'j0_max': float(j0.max()),
            'rule': 'g_min = max(0.03, 2 x max null best reduction); j_none = 3 x p95 null J0; '
                    'p_min = 0.95',
            'date': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
        },
    }
    if write:
        from seat_twin.gap.diagnose import store_thresholds
        store_thresholds(thr, recalibrate, write)
    return {'thresholds': thr, 'results': res}


__all__ = ['validate', 'calibrate', 'run_trial', 'summarise', 'VERDICT_COLUMNS']
