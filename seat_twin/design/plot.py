"""Figures of the design step: the Ks–Cs diagram (Fig. 12) and the SEAT bar chart (Fig. 13).

matplotlib is imported inside the functions with the non-interactive Agg backend, so importing
this module costs nothing and works without a display.
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from seat_twin.design.diagram import PAPER_LINES, Design, DesignDiagram

_POSTURE_STYLE = {'off': '-', 'lumbar': '--', 'whole': ':'}
_CONSTRAINT_COLOUR = {1: 'tab:blue', 2: 'tab:green', 3: 'tab:red', 4: 'tab:purple'}


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def plot_design_diagram(diag: DesignDiagram, path: str | Path,
                        evaluated: Sequence[Design] = ()) -> Path:
    """Draw the Ks–Cs plane of ``diag`` to ``path`` and return the written path.

    Feasible region shaded, every (constraint, posture) boundary (contour of margin 0) drawn
    and labelled ``(c) posture`` — binding ones thicker and with the paper's letter a/b/c of
    Fig. 12 when it matches — evaluated designs (x, green = feasible, red = not) and the
    proposed designs (star: max worst-case margin, diamond: lowest predicted SEAT1). Ks in
    kN/m on x, Cs in N·s/m on y.
    """
    plt = _pyplot()
    path = Path(path)
    ks_k = diag.ks / 1000.0
    fig, ax = plt.subplots(figsize=(11.0, 6.0), constrained_layout=True)
    if diag.ks.size >= 2 and diag.cs.size >= 2:
        ax.contourf(ks_k, diag.cs, diag.feasible.T.astype(float), levels=[0.5, 1.5],
                    colors=['#9fd89f'], alpha=0.7)
        binding = {(c, p) for c, p, _ in diag.binding}
        letters = dict(PAPER_LINES)
        extra = iter('defghijklmnopqrstuvwxyz')
        for c, p in sorted(binding):
            if (c, p) not in letters:
                letters[(c, p)] = next(extra)
        handles = []
        for it in diag.constraints.items:
            m = np.asarray(it.margin).T
            if not (np.nanmin(m) < 0 < np.nanmax(m)):
                continue  # no boundary inside the grid
            key = (it.constraint, it.posture)
            bound = key in binding
            cs_ = ax.contour(ks_k, diag.cs, m, levels=[0.0],
                             colors=[_CONSTRAINT_COLOUR[it.constraint]],
                             linestyles=[_POSTURE_STYLE.get(it.posture, '-')],
                             linewidths=[2.6 if bound else 1.0], alpha=1.0 if bound else 0.6)
            text = f'{letters[key]}: ' if bound else ''
            text += f'({it.constraint}) {it.posture}'
            try:
                ax.clabel(cs_, fmt={0.0: text}, fontsize=7, inline=True)
            except (ValueError, IndexError):
                pass
            handles.append(plt.Line2D([], [], color=_CONSTRAINT_COLOUR[it.constraint],
                                      linestyle=_POSTURE_STYLE.get(it.posture, '-'),
                                      linewidth=2.6 if bound else 1.0,
                                      label=f'{text} {it.name}'))
        handles.append(plt.Rectangle((0, 0), 1, 1, color='#9fd89f', alpha=0.7,
                                     label=f'feasible ({100 * diag.feasible_fraction:.2f} % of '
                                           f'grid)'))
    else:
        handles = []
    for e in evaluated:
        ax.plot(e.ks / 1000.0, e.cs, 'x', ms=10, mew=2.5,
                color='tab:green' if e.feasible else 'tab:red')
        n_all = len(diag.constraints.items)
        state = 'feasible' if e.feasible else f'violates {len(e.violations)} of {n_all}'
        ax.annotate(f'{e.ks:g}/{e.cs:g}: {state}', (e.ks / 1000.0, e.cs),
                    textcoords='offset points', xytext=(6, 6), fontsize=7)
    for d, marker, name in ((diag.max_margin, '*', 'max worst-case margin'),
                            (diag.min_seat1, 'D', 'lowest predicted SEAT1')):
        if d is None:
            continue
        ax.plot(d.ks / 1000.0, d.cs, marker, ms=12 if marker == '*' else 8, color='k',
                mfc='gold')
        handles.append(plt.Line2D([], [], marker=marker, color='k', mfc='gold', linestyle='',
                                  label=f'{name}: {d.ks:g} N/m, {d.cs:g} N·s/m'))
    c = diag.conditions
    ax.set_xlabel('suspension stiffness Ks [kN/m]')
    ax.set_ylabel('suspension damping Cs [N·s/m]')
    ax.set_xlim(ks_k[0], ks_k[-1] if ks_k[-1] > ks_k[0] else ks_k[0] + 1)
    ax.set_ylim(diag.cs[0], diag.cs[-1] if diag.cs[-1] > diag.cs[0] else diag.cs[0] + 1)
    ax.set_title(f'Ks–Cs design diagram (§5.2, Fig. 12): {c.freq_hz:g} Hz, '
                 f'{c.accel_rms:g} m/s² rms, stroke ±{1000 * c.stroke_for(diag.params):g} mm, '
                 f'backrest force < {c.force_max_n:g} N, M0 = {diag.params.seat_mass:g} kg',
                 fontsize=9)
    if handles:
        ax.legend(handles=handles, fontsize=7, loc='upper left', bbox_to_anchor=(1.01, 1.0),
                  framealpha=0.85)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_seat_bars(results: Sequence, path: str | Path, paper_ratio: float = 0.5) -> Path:
    """Bar chart of SEAT1 and SEAT2 per design (Fig. 13), with SEAT_vdv beside them.

    ``results`` are :class:`seat_twin.design.compare.DesignRun` (``label``, ``seat1``,
    ``seat2``, ``seat_vdv``). The first design is the reference (white bars in the paper).
    """
    plt = _pyplot()
    path = Path(path)
    metrics = [('SEAT1', 'seat1'), ('SEAT2', 'seat2'), ('SEAT_vdv', 'seat_vdv')]
    n = len(results)
    width = 0.8 / max(n, 1)
    x = np.arange(len(metrics))
    fig, ax = plt.subplots(figsize=(7.0, 4.5), constrained_layout=True)
    shades = ['white', 'black', '0.55', '0.8', '0.3']
    for i, r in enumerate(results):
        vals = [getattr(r, attr) for _, attr in metrics]
        bars = ax.bar(x + (i - (n - 1) / 2) * width, vals, width, label=r.label,
                      color=shades[i % len(shades)], edgecolor='black')
        for b, v in zip(bars, vals, strict=True):
            ax.annotate(f'{v:.2f}', (b.get_x() + b.get_width() / 2, v), ha='center',
                        va='bottom', fontsize=7)
    if n >= 2:   # the paper's Fig. 13 outcome: the proposed design at about half the original
        ref = results[0]
        for k, (_, attr) in enumerate(metrics[:2]):
            xc = x[k] + (1 - (n - 1) / 2) * width
            half = paper_ratio * getattr(ref, attr)
            ax.plot([xc - width / 2, xc + width / 2], [half, half], color='tab:orange', lw=2,
                    ls='--', label=f'paper: {paper_ratio:g} x {ref.label}' if k == 0 else None)
    ax.set_xticks(x, [m for m, _ in metrics])
    ax.set_ylabel('SEAT [1]')
    if n >= 2:
        ref = results[0]
        ratios = ', '.join(f'{m} {getattr(r, a) / getattr(ref, a):.2f}'
                           for m, a in metrics[:2] for r in results[1:2])
        posture = getattr(ref, 'posture', '')
        ax.set_title(f'SEAT factors (Fig. 13), nonlinear twin, posture {posture}\nratio '
                     f'{results[1].label} / {ref.label}: {ratios} (paper: about {paper_ratio:g})',
                     fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(axis='y', alpha=0.3)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


__all__ = ['plot_design_diagram', 'plot_seat_bars']
