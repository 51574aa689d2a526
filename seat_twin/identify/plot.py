"""Figures of the apparent-mass workflow (matplotlib, Agg backend; imported only when drawing).

- :func:`plot_apparent_mass`: magnitude [kg], phase [deg] and coherence of an H1 estimate,
  with its ±2σ band and optionally the seat-alone estimate and a model curve;
- :func:`plot_fit`: measured vs fitted apparent mass, magnitude and phase vs frequency — the
  analogue of Fleury & Mistrot (2006) Fig. 11 — with the fitted values in the legend.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np


def _figure(rows: int):
    import matplotlib
    matplotlib.use('Agg', force=False)
    import matplotlib.pyplot as plt

    heights = [3, 2, 1.3][:rows]
    fig, axes = plt.subplots(rows, 1, sharex=True, figsize=(7.0, 1.9 * sum(heights) / 1.6),
                             gridspec_kw={'height_ratios': heights})
    return plt, fig, np.atleast_1d(axes)


def _mag_phase(ax_m, ax_p, f, h, sigma=None, label='', **kw):
    line, = ax_m.plot(f, np.abs(h), label=label, **kw)
    if sigma is not None:
        ax_m.fill_between(f, np.abs(h) - 2 * sigma, np.abs(h) + 2 * sigma,
                          color=line.get_color(), alpha=0.2, lw=0)
    kw_p = {k: v for k, v in kw.items() if k != 'color'}
    ax_p.plot(f, np.degrees(np.angle(h)), color=line.get_color(), **kw_p)
    return line


def plot_apparent_mass(estimate, path, model=None, model_label: str = 'model',
                       title: str | None = None) -> Path:
    """Draw an :class:`~seat_twin.identify.spectra.ApparentMassEstimate` to ``path`` (PNG/PDF).

    ``model``: optional complex apparent mass [kg] on ``estimate.freq_hz`` to overlay.
    """
    plt, fig, (ax_m, ax_p, ax_c) = _figure(3)
    f = estimate.freq_hz
    _mag_phase(ax_m, ax_p, f, estimate.apparent_mass, estimate.std,
               label='subject (H1' + (', seat subtracted)' if estimate.seat is not None else ')'))
    ax_c.plot(f, estimate.coherence, label='subject run')
    if estimate.seat is not None:
        s = estimate.seat
        _mag_phase(ax_m, ax_p, s.freq_hz, s.apparent_mass, None, label='seat alone', ls='--')
        ax_c.plot(s.freq_hz, s.coherence, ls='--', label='seat alone')
    if model is not None:
        _mag_phase(ax_m, ax_p, f, np.asarray(model), None, label=model_label, color='k', lw=1)
    ax_m.set_ylabel('|F/a| [kg]')
    ax_p.set_ylabel('phase [deg]')
    ax_c.set_ylabel('coherence γ²')
    ax_c.set_xlabel('frequency [Hz]')
    ax_c.set_ylim(min(0.9, float(np.min(estimate.coherence)) - 0.01), 1.001)
    ax_m.legend(fontsize=8)
    ax_c.legend(fontsize=7, loc='lower left')
    w = estimate.welch
    ax_m.set_title(title or f'apparent mass, H1, Hann {w.nperseg / w.fs_hz:g} s segments, '
                            f'{w.n_segments} averages (band ±2σ)', fontsize=9)
    for ax in (ax_m, ax_p, ax_c):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_fit(result, path, title: str | None = None) -> Path:
    """Plot measured vs fitted apparent mass (Fig. 11 analogue) to ``path``.

    ``result`` is a :class:`~seat_twin.identify.fit.FitResult`; returns the written path.
    """
    from seat_twin.model.params import PARAMETERS

    plt, fig, (ax_m, ax_p) = _figure(2)
    f = result.freq_hz
    _mag_phase(ax_m, ax_p, f, result.measured, result.sigma, label='measured (±2σ)',
               marker='.', ls='none', ms=4)
    text = ', '.join(f'{n.split(".")[-1]} = {v:.4g} ± {s:.2g} {PARAMETERS[n].unit}'
                     for n, v, s in zip(result.names, result.values, result.standard_errors,
                                       strict=True))
    _mag_phase(ax_m, ax_p, f, result.fitted, None, label='fitted model', color='k', lw=1.2)
    ax_m.set_ylabel('|F/a| [kg]')
    ax_p.set_ylabel('phase [deg]')
    ax_p.set_xlabel('frequency [Hz]')
    ax_m.legend(fontsize=8)
    ax_m.set_title(title or f'fit, backrest {result.params.posture_backrest}: {text}',
                   fontsize=7)
    ax_p.text(0.99, 0.95, f'residual rms {result.residual_rms_kg:.3g} kg, '
                          f'χ²/dof {result.chi2_reduced:.3g}', transform=ax_p.transAxes,
              ha='right', va='top', fontsize=7)
    for ax in (ax_m, ax_p):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


__all__ = ['plot_apparent_mass', 'plot_fit']
