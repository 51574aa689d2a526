"""Readable summary and figures of a :class:`~seat_twin.gap.diagnose.Diagnosis`."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from seat_twin.gap.diagnose import above_noise
from seat_twin.gap.fitting import MASS_PRIOR_SIGMA
from seat_twin.jsonio import dumps


def _fmt(x, spec='.4f'):
    bad = x is None or (isinstance(x, float) and not math.isfinite(x))
    return 'n/a' if bad else format(x, spec)


def _params_text(params: dict) -> str:
    out = []
    for k, v in params.items():
        out.append(f'{k}={v:.4g}' if isinstance(v, float) else f'{k}={v}')
    return ', '.join(out)


def _mass_text(step: dict) -> str:
    """How far the masses of a step credited by the mass test were from the weighed ones."""
    out = []
    for m, t in step['mass_test'].items():
        after = ('it is that mass' if t['z_after'] is None
                 else f"{t['z_after']:+.1f} sigma with it")
        out.append(f"{m} {t['z_before']:+.1f} sigma of the weighing (+-"
                   f"{MASS_PRIOR_SIGMA:.0%}) without it, {after}")
    return '; '.join(out)


def summary(d) -> str:
    """Multi-line text: verdict, where, ranking with evidence, how far."""
    r = d.record
    L = [f"gap diagnosis of {r['source']}: {r['duration_s']:.1f} s at {r['fs_hz']:.0f} Hz, "
         f"channels {', '.join(r['channels'])}{' + floor z' if r['floor_z'] else ''}; "
         f"training {r['train_s']:.1f} s (fitted at {r['fit_fs_hz']:.0f} Hz), held-out "
         f"{r['heldout_s']:.1f} s"]
    thr = d.thresholds
    if d.verdict == 'effect':
        names = ' + '.join(d.culprits)
        L.append(f"VERDICT: effect -> {names}; together they explain {d.explained:.0%} of the "
                 f"excess held-out gap")
        if len(d.steps) > 1:
            L.append('  dominant first, by each effect\'s own size in the final model (mean-'
                     'square change of the predicted channels without it): '
                     + ', '.join(f"{s['effect']} {s['effect_size']:.4f}" for s in d.steps)
                     + '; found in the order ' + ', '.join(s['effect'] for s in d.steps))
            L.append('  held-out gap the final model loses without each (drop-one, nuisance '
                     're-fitted): ' + ', '.join(f"{s['effect']} +{s['heldout_contribution']:.4f}"
                                                for s in d.steps))
        if d.partial:
            L.append('  PARTIAL: ' + '; '.join(d.partial_reasons)
                     + '; something outside the library may remain (see WHERE)')
    elif d.verdict == 'none':
        L.append(f"VERDICT: none - the re-calibrated twin explains the data within noise "
                 f"(held-out gap {d.heldout_j0:.4f} <= {thr['j_none']:.4f}, no candidate "
                 f"passes the tests)")
    else:
        if d.steps:
            L.append(f"VERDICT: unexplained - the best library explanation "
                     f"({' + '.join(d.culprits)}) explains only {d.explained:.0%} of the excess "
                     f"held-out gap (< 50 %); it is a partial explanation, see WHERE")
        elif d.mass_z.get('off') and not above_noise(d.heldout_j0, d.noise_floor, thr):
            L.append("VERDICT: unexplained - the re-calibrated twin reproduces the record "
                     "within noise only with "
                     + ', '.join(f"{m} {math.exp(z * MASS_PRIOR_SIGMA) - 1:+.0%} of the "
                                 f"configured value ({z:+.1f} sigma of the weighing)"
                                 for m, z in d.mass_z['final'].items()
                                 if m in d.mass_z['off'])
                     + ": no weighing is that far off, so either the configured masses are "
                       "wrong or the masses absorb something outside the library (see WHERE)")
        else:
            L.append(f"VERDICT: unexplained - held-out gap {d.heldout_j0:.4f} above the noise "
                     f"level {thr['j_none']:.4f} but no library effect passes the tests")
    for s in d.steps:
        L.append(f"  step {s['step']}: {s['effect']} ({_params_text(s['params'])}); held-out "
                 f"gap {s['heldout_gap_before']:.4f} -> {s['heldout_gap_after']:.4f} "
                 f"(reduction {s['reduction']:.0%}, P(improves) {s['p_improves']:.3f}, "
                 f"confidence {s['confidence']:.2f}; drift-only refit on held-out "
                 f"{_fmt(s.get('heldout_gap_drift_refit'))}"
                 + (f", not beaten: test waived for a first-step reduction >= g_clear "
                    f"{thr['g_clear']:.0%}" if s.get('drift_test') == 'waived' else '')
                 + (f", not beaten in step 1 (waived, reduction >= g_clear "
                    f"{thr['g_clear']:.0%}), beaten by the final model: without it "
                    f"{s['heldout_gap_drift_refit_final']:.4f}"
                    if s.get('drift_test') == 'confirmed' else '')
                 + (", not beaten: credited for the mass it stands in for (" + _mass_text(s)
                    + ")" if s.get('drift_test') == 'mass' else '')
                 + ")")
    for b in d.blind_spots:
        L.append(f"  BLIND SPOT: {b['effect']}: {b['reason']}; record "
                 f"{', '.join(b['missing'])} to test it")
    if d.rejected is not None:
        r = d.rejected
        L.append(f"  not attributed (step {r['step']}): {r['effect']} reduction "
                 f"{r['reduction']:.0%} (g_min {thr['g_min']:.0%}), P(improves) "
                 f"{r['p_improves']:.3f} (p_min {thr['p_min']}), held-out gap "
                 f"{r['heldout_gap_after']:.4f} vs drift-only refit "
                 f"{_fmt(r.get('heldout_gap_drift_refit'))}")
    L.append(f"thresholds: {thr.get('file', 'given by the caller')}")
    if d.recalibrated:
        L.append('baseline = nominal re-calibrated on the training part: ' + ', '.join(
            f'{k} x{v:.3f}' for k, v in d.recalibrated.items())
                 + f'; held-out gap nominal {d.heldout_j_uncalibrated:.4f} -> baseline '
                 f'{d.heldout_j0:.4f}')
    L.append('')
    L.append('WHERE (whole record, baseline twin)')
    for c, v in d.where['channels'].items():
        if c.startswith('SEAT'):
            continue
        extra = ''
        if 'human_replay_nmse' in v:
            extra = f", human-side replay NMSE {v['human_replay_nmse']:.4f}"
        anti = (v.get('correlation') or 0) < -0.5
        warn = '  <- anti-correlated: sign convention?' if anti else ''
        L.append(f"  {c:17s} NMSE {v['nmse']:.4f}{extra}{warn}")
    for key in ('SEAT1', 'SEAT2'):
        if key in d.where['channels']:
            s = d.where['channels'][key]
            L.append(f"  {key:17s} held-out measured {s['heldout_measured']:.3f}, twin "
                     f"{s['heldout_twin']:.3f} (error {s['heldout_error_before']:+.1%})")
    if d.subsystem:
        s = d.subsystem
        L.append(f"  sub-system: human-side replay NMSE {s['human_replay_nmse']:.4f} vs full "
                 f"model {s['full_model_nmse']:.4f} on the human channels -> {s['located']}")
    bands = sorted(d.where['bands'], key=lambda b: -(b.get('gap') or 0))[:3]
    if bands:
        L.append('  worst bands: ' + '; '.join(
            f"{b['f_hz']:g} Hz (gap {b['gap']:.4f})" for b in bands))
    seg = [s for s in d.where['segments'] if s['time_share'] > 0]
    L.append('  segments: ' + '; '.join(
        f"{s['kind']} {s['time_share']:.0%} of time, {s['gap_share']:.0%} of gap" for s in seg))
    L.append('  levels: ' + '; '.join(
        f"{x['level']} ({x['rms_lo']:.2f}-{x['rms_hi']:.2f} m/s2) "
        f"rel. NMSE {x['relative_nmse']:.3f}"
        for x in d.where['levels']))
    L.append('')
    L.append('WHICH (held-out gap after fitting on the training part)')
    L.append(f"  {'effect':18s} {'after':>8s} {'reduct.':>8s} {'P(<J0)':>7s} "
             f"{'P_best':>7s}  params")
    for r in d.ranking:
        L.append(f"  {r['effect']:18s} {r['heldout_gap_after']:8.4f} {r['reduction']:8.1%} "
                 f"{r['p_improves']:7.3f} {r['confidence']:7.3f}  {_params_text(r['params'])}")
    L.append('')
    L.append('EVIDENCE (signatures in the nominal residual)')
    for r in d.ranking[:3]:
        L.append(f"  {r['effect']}: {r['evidence']}")
    L.append('')
    L.append('HOW FAR (held-out NMSE per channel: nominal -> top 3)')
    top = [r['effect'] for r in d.ranking[:3]]
    L.append(f"  {'channel':17s} {'nominal':>9s} " + ' '.join(f'{e[:14]:>14s}' for e in top))
    for c, v in d.where['channels'].items():
        if c.startswith('SEAT'):
            L.append(f"  {c + ' error':17s} {v['heldout_error_before']:+9.1%} " + ' '.join(
                f"{v['heldout_error_after'][e]:+14.1%}" for e in top))
        else:
            L.append(f"  {c:17s} {v['heldout_nmse_before']:9.4f} " + ' '.join(
                f"{v['heldout_nmse_after'][e]:14.4f}" for e in top))
    t = d.timing_s
    L.append(f"(time {t['total']:.1f} s: re-calibration {t['calibrate']:.1f}, where "
             f"{t['where']:.1f}, fit and held-out scoring {t['fit']:.1f} over {t['steps']} "
             f"step(s) [{t['fit_simulations']} simulations])")
    return '\n'.join(L)


def write_report(d, record, out_dir: str | Path) -> list[Path]:
    """Write figures (PNG, matplotlib Agg), ``diagnosis.json`` and ``summary.txt``.

    In ``out_dir``: ``gap_bands.png`` (residual ratio, FRF magnitude/phase error per band and
    channel),
    ``gap_segments.png`` (gap share vs time share per segment and per level),
    ``timeseries.png`` (held-out measured vs nominal vs culprit/top candidate per channel).
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    (out / 'diagnosis.json').write_text(dumps(d.full_json(), indent=1) + '\n')
    (out / 'summary.txt').write_text(summary(d) + '\n')
    files += [out / 'diagnosis.json', out / 'summary.txt']

    bands = d.where['bands']
    chans = list(record.channels)
    fig, ax = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for c in chans:
        f = [b['f_hz'] for b in bands if c in b['channels']]
        ch = [b['channels'][c] for b in bands if c in b['channels']]
        ax[0].semilogx(f, [x['nmse_contribution'] for x in ch], 'o-', label=c)
        ax[1].semilogx(f, [x['mag_error_db'] for x in ch], 'o-', label=c)
        ax[2].semilogx(f, [x['phase_error_deg'] for x in ch], 'o-', label=c)
    ax[0].set_ylabel('band share of NMSE')
    if any(b['channels'][c]['nmse_contribution'] > 0 for b in bands for c in b['channels']):
        ax[0].set_yscale('log')
    else:   # the twin reproduces the record in every band: nothing to draw on a log axis
        ax[0].text(0.5, 0.5, 'no gap in any band', transform=ax[0].transAxes, ha='center')
    ax[1].set_ylabel('|H_meas/H_twin| [dB]')
    ax[2].set_ylabel('phase error [deg]')
    ax[2].set_xlabel('one-third-octave band centre [Hz]')
    ax[0].legend(fontsize=7)
    ax[0].set_title('Gap per band (nominal twin, input: floor x)')
    for a in ax:
        a.grid(True, which='both', alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / 'gap_bands.png', dpi=110)
    plt.close(fig)
    files.append(out / 'gap_bands.png')

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    seg = d.where['segments']
    x = np.arange(len(seg))
    ax[0].bar(x - 0.2, [s['time_share'] for s in seg], 0.4, label='time share')
    ax[0].bar(x + 0.2, [s['gap_share'] for s in seg], 0.4, label='gap share')
    ax[0].set_xticks(x, [s['kind'] for s in seg])
    ax[0].legend()
    ax[0].set_title('Gap per time segment')
    lv = d.where['levels']
    ax[1].bar([v['level'] for v in lv], [v['relative_nmse'] for v in lv])
    ax[1].set_title('Relative gap per excitation level (2 s rms terciles)')
    fig.tight_layout()
    fig.savefig(out / 'gap_segments.png', dpi=110)
    plt.close(fig)
    files.append(out / 'gap_segments.png')

    fs = record.fs_hz
    best = d.culprit or (d.ranking[0]['effect'] if d.ranking else None)
    label = best
    if d.steps:   # the final attributed model (every step)
        best, label = f'step{len(d.steps)}', ' + '.join(d.culprits)
    hold = slice(d.split, record.n)
    t = np.arange(record.n)[hold] / fs
    span = slice(0, min(t.size, int(20 * fs)))   # the first 20 s of the held-out part
    fig, ax = plt.subplots(len(chans), 1, figsize=(10, 2.2 * len(chans)), sharex=True,
                           squeeze=False)
    for a, c in zip(ax[:, 0], chans, strict=True):
        a.plot(t[span], record.channels[c][hold][span], 'k', lw=1.0, label='measured')
        a.plot(t[span], d.predictions['uncalibrated'][c][hold][span], 'tab:red', lw=0.8,
               label='nominal twin')
        if best in d.predictions:
            a.plot(t[span], d.predictions[best][c][hold][span], 'tab:blue', lw=0.8, ls='--',
                   label=f'augmented: {label}')
        a.set_ylabel(c, fontsize=8)
    ax[0, 0].legend(fontsize=7, loc='upper right')
    ax[-1, 0].set_xlabel('time [s] (held-out part)')
    fig.tight_layout()
    fig.savefig(out / 'timeseries.png', dpi=110)
    plt.close(fig)
    files.append(out / 'timeseries.png')
    return files
