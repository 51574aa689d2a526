"""Sim-to-real gap diagnosis of a rig record (issue 9; GAP-DX of the research note §3).

1. Split the record: training = first ``1 − holdout``, held-out = the last ``holdout``
   (contiguous). Every model is simulated over the whole record (so the held-out part starts
   from the right state); every gap is scored on the held-out samples. Re-calibrate the
   nuisance set (suspension and body stiffness/damping, log-multipliers, weak prior) on the
   training part: the *baseline* is the re-calibrated twin (GAP-DX step 1).
2. WHERE (:mod:`seat_twin.gap.where`): gap per channel, SEAT error, per one-third-octave band,
   per time segment, per excitation level, and by sub-system (human-side replay).
3. WHICH (:mod:`seat_twin.gap.library`): each candidate effect fitted on (a decimated,
   shortened copy of) the training part on the re-calibrated baseline; the four best by
   training gap and the posture candidates are refitted jointly with the nuisance set (one
   round of coordinate descent; postures also from the configured values, since the
   baseline was calibrated in the wrong posture); all are scored on the held-out part and
   ranked by held-out gap.
4. Confidence: block bootstrap of the held-out part (5 s blocks, 2000 resamples):
   ``P(J_h < J_0)`` and ``P_best(h)`` (share of resamples in which h has the lowest gap).
5. Verdict (thresholds calibrated on null trials, ``seat_twin/gap/data/thresholds.json``):
   ``effect`` if the best candidate's held-out reduction GRR = 1 − J_h/J₀ ≥ g_min and
   P(J_h < J₀) ≥ p_min; else ``none`` if J₀ ≤ j_none (the twin explains the data within
   noise); else ``unexplained``.

The diagnoser knows only the record and the nominal parameters (never the truth of a
validation trial).
"""
from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from seat_twin.errors import ParameterError, SignalError
from seat_twin.gap import where as W
from seat_twin.gap.library import (EFFECTS, FITTERS, STRUCTURAL, Fit, build_context,
                                   calibrate_nuisance, refit_jointly)
from seat_twin.gap.model import Augmentation, predict
from seat_twin.gap.rig import RigRecord
from seat_twin.gap.signatures import evidence as compute_evidence
from seat_twin.model.params import TwinParams

THRESHOLDS_FILE = Path(__file__).resolve().parent / 'data' / 'thresholds.json'
BLOCK_S = 5.0
N_BOOT = 2000
MIN_HOLDOUT_S = 10.0
NUISANCE_MAX_NFEV = 10   # baseline re-calibration budget per trust-region round
JOINT_REFIT = 4          # candidates refitted jointly with the nuisance set


def load_thresholds(recalibrate: bool = True, path: str | Path | None = None
                    ) -> dict[str, Any]:
    """Decision thresholds ``g_min``, ``p_min``, ``j_none`` (+ ``provenance``) of the pipeline
    with (``recalibrated``) or without (``nominal``) nuisance re-calibration, from the
    package data file (written by ``seat-twin gap validate --calibrate``)."""
    path = Path(path or THRESHOLDS_FILE)
    key = 'recalibrated' if recalibrate else 'nominal'
    data = json.loads(path.read_text())
    if key not in data:
        raise ParameterError(f'{path}: no thresholds for the {key!r} pipeline; run seat-twin '
                             f'gap validate --calibrate{"" if recalibrate else " --no-recalibrate"}')
    thr = data[key]
    for k in ('g_min', 'p_min', 'j_none'):
        if k not in thr:
            raise ParameterError(f'{path}: {key}: missing threshold {k!r}')
    return thr


def store_thresholds(thr: dict, recalibrate: bool, path: str | Path | None = None) -> Path:
    """Write ``thr`` as the thresholds of one pipeline, keeping the other's."""
    path = Path(path or THRESHOLDS_FILE)
    data = json.loads(path.read_text()) if path.is_file() else {}
    data['recalibrated' if recalibrate else 'nominal'] = thr
    path.write_text(json.dumps(data, indent=2) + '\n')
    return path


@dataclass
class Diagnosis:
    """Result of :func:`diagnose`. :meth:`to_json` gives the object of issue 9; the rest is
    for the summary and the report."""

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
    fits: dict = field(default_factory=dict, repr=False)      # effect -> Fit
    predictions: dict = field(default_factory=dict, repr=False)  # 'nominal'/effect -> channels
    split: int = 0

    def to_json(self) -> dict:
        return {'verdict': self.verdict, 'culprit': self.culprit,
                'ranking': [{k: r[k] for k in ('effect', 'params', 'heldout_gap_before',
                                               'heldout_gap_after', 'reduction', 'confidence')}
                            for r in self.ranking],
                'where': self.where}

    def full_json(self) -> dict:
        """Everything (evidence, bootstrap, sub-system, timing) for ``--report``."""
        out = self.to_json()
        out.update({'ranking_detail': self.ranking, 'evidence': self.evidence,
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


def block_bootstrap(sq_err: dict[str, np.ndarray], scales: dict, fs_hz: float,
                    n_boot: int = N_BOOT, block_s: float = BLOCK_S, seed: int = 0
                    ) -> tuple[np.ndarray, list[str]]:
    """Held-out gap J of each model on block-bootstrap resamples.

    Args:
        sq_err: model name -> {channel: (M,) squared error} flattened as dict of arrays
            (model -> (C, M) array of squared normalised errors).
    Returns:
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


def diagnose(record: RigRecord, nominal: TwinParams, holdout: float = 0.3, *,
             progress: bool = True, thresholds: dict | None = None,
             effects: tuple[str, ...] = EFFECTS, seed: int = 0,
             recalibrate: bool = True) -> Diagnosis:
    """Diagnose the gap between ``record`` and the ``nominal`` twin.

    Args:
        record: checked rig record (:func:`seat_twin.gap.rig.load_rig_bag`).
        nominal: the twin's configured parameters.
        holdout: fraction of the record, at its end, kept for scoring (0.1-0.6).
        progress: tqdm bar on stderr.
        thresholds: override of :func:`load_thresholds`.
        effects: candidates to test (default all of :data:`~seat_twin.gap.library.EFFECTS`).
        seed: bootstrap seed.
        recalibrate: re-calibrate the nuisance set (:data:`~seat_twin.gap.library.NUISANCE`,
            log-multipliers of Ks, Cs, K1, C1, K2, C2, K3, C3) on the training part first, and
            refit it jointly with every candidate (GAP-DX steps 1 and 4.2). The held-out gap
            J₀ is then that of the re-calibrated baseline.

    Returns:
        :class:`Diagnosis`.

    Raises:
        ParameterError: bad ``holdout`` or effect name; SignalError: record too short.
    """
    t_start = time.perf_counter()
    if not (0.1 <= holdout <= 0.6):
        raise ParameterError(f'--holdout {holdout} must be within 0.1-0.6 (fraction of the '
                             f'record kept for scoring)')
    unknown = [e for e in effects if e not in FITTERS]
    if unknown:
        raise ParameterError(f'unknown effect(s) {unknown}; known: {list(EFFECTS)}')
    record.check()
    thr = thresholds or load_thresholds(recalibrate)
    fs = record.fs_hz
    n = record.n
    n_hold = int(round(holdout * n))
    if n_hold / fs < MIN_HOLDOUT_S:
        raise SignalError(f'{record.source}: held-out part {n_hold / fs:.1f} s is shorter than '
                          f'{MIN_HOLDOUT_S:.0f} s; record longer or raise --holdout')
    split = n - n_hold
    names = list(record.channels)
    hold = slice(split, n)
    bar = _progress(len(effects) + 4, progress, 'gap')
    timing = {}

    def tick(label):
        if bar is not None:
            bar.set_postfix_str(label)
            bar.update(1)

    scales = W.channel_scales(record, nominal.body_mass_on_seat + nominal.seat_mass)
    ctx = build_context(nominal, record.slice(0, split), scales)
    sim_nom = predict(nominal, Augmentation(), record.floor_x, fs, names, record.floor_z)
    base: dict = {}
    if recalibrate:
        # GAP-DX step 1: re-calibrate what can plausibly be wrong before blaming physics
        # restarted trust-region rounds until the training gap stops falling (< 0.5 %): the
        # candidates get extra nuisance iterations in their joint refit, so an unconverged
        # baseline would hand them a spurious reduction
        base, j_prev = calibrate_nuisance(ctx, lambda nuis: Augmentation(nuis), {},
                                          max_nfev=NUISANCE_MAX_NFEV)
        for _round in range(3):
            base2, j2 = calibrate_nuisance(ctx, lambda nuis: Augmentation(nuis), base,
                                           max_nfev=NUISANCE_MAX_NFEV)
            improved = j2 < j_prev * (1 - 0.005)
            if j2 < j_prev:
                base, j_prev = base2, j2
            if not improved:
                break
        ctx.base = base
    base_aug = Augmentation(dict(base))
    sim0 = predict(nominal, base_aug, record.floor_x, fs, names, record.floor_z) if base \
        else sim_nom
    recal = {k: v / float(getattr(nominal, k.replace('.', '_'))) for k, v in base.items()}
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

    # ---- WHICH: fit every candidate on the training part (then jointly with the nuisance set)
    t_fit = time.perf_counter()
    fits: dict[str, Fit] = {}
    for eff in effects:
        if bar is not None:
            bar.set_postfix_str(eff)
        try:
            f = FITTERS[eff](ctx)
        except ParameterError:
            f = None   # the augmentation cannot be built on this configuration
        if f is not None:
            fits[eff] = f
        tick(eff)
    if recalibrate:
        # joint refit (effect + nuisance) for the contenders only: the JOINT_REFIT best by
        # training gap (the others cannot win on the held-out part)
        contenders = sorted(fits, key=lambda e: fits[e].train_j)[:JOINT_REFIT]
        contenders += [e for e in STRUCTURAL if e in fits and e not in contenders]
        for eff in contenders:
            try:
                fits[eff] = refit_jointly(ctx, fits[eff])
            except ParameterError:
                pass
    timing['fit'] = time.perf_counter() - t_fit
    timing['fit_simulations'] = ctx.n_evals

    # ---- score on the held-out part
    t_score = time.perf_counter()
    meas_h = {c: record.channels[c][hold] for c in names}
    preds = {'nominal': sim0, 'uncalibrated': sim_nom}
    sq = {'nominal': np.stack([(meas_h[c] - sim0[c][hold]) ** 2 / scales[c] ** 2
                               for c in names])}
    for eff, f in fits.items():
        pr = predict(nominal, f.augmentation, record.floor_x, fs, names, record.floor_z)
        preds[eff] = pr
        sq[eff] = np.stack([(meas_h[c] - pr[c][hold]) ** 2 / scales[c] ** 2 for c in names])
    j0 = float(sq['nominal'].mean())
    j_uncal = float(np.mean([W.nmse(meas_h[c], sim_nom[c][hold], scales[c]) for c in names]))
    boot, order = block_bootstrap(sq, scales, fs, seed=seed)
    cand = [k for k in order if k != 'nominal']
    ci = [order.index(k) for k in cand]
    best_idx = np.argmin(boot[:, ci], axis=1) if cand else np.zeros(0, int)
    ranking = []
    for k, eff in enumerate(cand):
        jh = float(sq[eff].mean())
        col = order.index(eff)
        ranking.append({
            'effect': eff,
            'params': fits[eff].params,
            'heldout_gap_before': j0,
            'heldout_gap_after': jh,
            'reduction': 1.0 - jh / j0 if j0 > 0 else 0.0,
            'confidence': float(np.mean(best_idx == k)),
            'p_improves': float(np.mean(boot[:, col] < boot[:, 0])),
            'train_gap': fits[eff].train_j,
            'recalibrated': ({k: v / float(getattr(nominal, k.replace('.', '_')))
                              for k, v in fits[eff].nuisance.items()}
                             if fits[eff].nuisance is not None else recal),
            'evidence': ev.get(eff, {}).get('text', ''),
        })
    ranking.sort(key=lambda r: r['heldout_gap_after'])
    timing['score'] = time.perf_counter() - t_score
    tick('score')

    # ---- HOW FAR: held-out per channel and SEAT, nominal vs the top 3
    top = [r['effect'] for r in ranking[:3]]
    for c in names:
        channels[c]['heldout_nmse_before'] = W.nmse(meas_h[c], sim0[c][hold], scales[c])
        channels[c]['heldout_nmse_after'] = {e: W.nmse(meas_h[c], preds[e][c][hold], scales[c])
                                             for e in top}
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
    verdict, culprit = 'none', None
    if ranking:
        best = ranking[0]
        if best['reduction'] >= thr['g_min'] and best['p_improves'] >= thr['p_min']:
            verdict, culprit = 'effect', best['effect']
        elif j0 > thr['j_none']:
            verdict = 'unexplained'
    elif j0 > thr['j_none']:
        verdict = 'unexplained'
    if bar is not None:
        bar.close()
    timing['total'] = time.perf_counter() - t_start
    return Diagnosis(
        verdict=verdict, culprit=culprit, ranking=ranking, where=where, evidence=ev,
        subsystem=subsystem, heldout_j0=j0, heldout_j_uncalibrated=j_uncal,
        recalibrated=recal, thresholds=thr, timing_s=timing,
        record={'source': record.source, 'fs_hz': fs, 'duration_s': record.duration_s,
                'channels': names, 'floor_z': record.floor_z is not None,
                'train_s': split / fs, 'heldout_s': n_hold / fs, 'fit_fs_hz': ctx.fs_hz},
        fits=fits, predictions=preds, split=split)


__all__ = ['Diagnosis', 'diagnose', 'load_thresholds', 'store_thresholds', 'block_bootstrap',
           'THRESHOLDS_FILE']
