"""Rolling ISO 2631 evaluation of one source (base, seat, backrest channels).

The ``seat`` node runs one :class:`SourceEvaluator` per source (the twin's prediction, a rig's
measurement); ``seat-twin simulate`` runs the same class on the offline twin's output, so the
graph and the offline command compute SEAT with the same code.

Channels (fore-and-aft x, m/s^2, unweighted, one common sample rate and time base):

- ``base``: seat base / floor (Wd and Wc weighted),
- ``seat``: seat surface / lower body (Wd),
- ``back``: backrest / upper body (Wc), optional (SEAT2 needs it).

Quantities (see :mod:`seat_twin.iso2631.seat` for SEAT, :mod:`seat_twin.iso2631.metrics`):

- overall weighted rms since the start (or the last reset) ``aw`` [m/s^2] and SEAT1, SEAT2,
  SEAT_vdv: :class:`seat_twin.iso2631.seat.RollingSeat` (cumulative);
- running rms (ISO 2631-1 6.3.1, τ = ``tau_s``, 1 s) and its maximum MTVV [m/s^2]:
  :class:`seat_twin.iso2631.metrics.RunningRms` on the weighted channels;
- VDV since the start [m/s^1.75]: (Σ a_w^4 / fs)^(1/4);
- A(8) projection [m/s^2] of the seat channel: k a_w sqrt(T / 8 h) with k = 1.4 (x) and the
  daily exposure ``exposure_s`` (:func:`seat_twin.iso2631.exposure.daily_exposure_a8`).

:meth:`SourceEvaluator.summary` returns the keys of ``seat-twin seat --json``:
``SEAT1, SEAT2, SEAT_vdv, base: {aw_wd, aw_wc}, seat: {aw_wd}, back: {aw_wc}`` plus extras.
"""
from __future__ import annotations

import math

import numpy as np

from seat_twin.iso2631.exposure import EIGHT_HOURS_S, daily_exposure_a8
from seat_twin.iso2631.metrics import RUNNING_RMS_TAU_S, RunningRms
from seat_twin.iso2631.seat import RollingSeat
from seat_twin.iso2631.weighting import WeightingFilter

#: (channel, weighting) pairs evaluated per source
CHANNEL_WEIGHTINGS = (('base', 'wd'), ('base', 'wc'), ('seat', 'wd'), ('back', 'wc'))


class SourceEvaluator:
    """Streaming evaluation of one source; feed chunks with :meth:`update`.

    Args:
        fs_hz: sample rate [Hz] (>= 200 Hz for Wd / Wc).
        with_back: a back channel is given in every update (SEAT2 computed).
        tau_s: running-rms integration time [s].
        exposure_s: daily exposure duration used for the A(8) projection [s].
    """

    def __init__(self, fs_hz: float, with_back: bool = True, tau_s: float = RUNNING_RMS_TAU_S,
                 exposure_s: float = EIGHT_HOURS_S) -> None:
        self.fs_hz = float(fs_hz)
        self.with_back = bool(with_back)
        self.tau_s = float(tau_s)
        self.exposure_s = float(exposure_s)
        self.rolling = RollingSeat(self.fs_hz, window_s=None, with_back=self.with_back)
        self.pairs = [p for p in CHANNEL_WEIGHTINGS if self.with_back or p[0] != 'back']
        self._filters = {p: WeightingFilter(p[1].capitalize(), self.fs_hz) for p in self.pairs}
        self._running = {p: RunningRms(self.fs_hz, self.tau_s) for p in self.pairs}
        self._sum4 = {p: 0.0 for p in self.pairs}
        self.n_samples = 0

    def reset(self) -> None:
        """Start again from rest."""
        self.rolling.reset()
        for f in self._filters.values():
            f.reset()
        for r in self._running.values():
            r.reset()
        self._sum4 = {p: 0.0 for p in self.pairs}
        self.n_samples = 0

    def update(self, base, seat, back=None) -> None:
        """Feed equal-length chunks (m/s^2, finite). Raises SignalError on bad input."""
        self.rolling.update(base, seat, back if self.with_back else None)
        data = {'base': base, 'seat': seat, 'back': back}
        for p in self.pairs:
            y = self._filters[p].process(data[p[0]])
            self._running[p].process(y)
            self._sum4[p] += float(np.sum((y * y) ** 2))
        self.n_samples += int(np.asarray(base).size)

    # ------------------------------------------------------------------ results
    def values(self) -> dict[str, float]:
        """Flat dict of every current value (topic-like keys ``base/aw_wd``, ``SEAT1`` …)."""
        cur = self.rolling.current()
        out: dict[str, float] = {'SEAT1': cur['SEAT1'], 'SEAT2': cur['SEAT2'],
                                 'SEAT_vdv': cur['SEAT_vdv']}
        aw = {('base', 'wd'): cur['base_aw_wd'], ('base', 'wc'): cur['base_aw_wc'],
              ('seat', 'wd'): cur['seat_aw_wd'], ('back', 'wc'): cur['back_aw_wc']}
        for p in self.pairs:
            c, w = p
            out[f'{c}/aw_{w}'] = float(aw[p])
            out[f'{c}/rms_{w}'] = float(self._running[p].current)
            out[f'{c}/mtvv_{w}'] = float(self._running[p].mtvv)
            out[f'{c}/vdv_{w}'] = float((self._sum4[p] / self.fs_hz) ** 0.25)
        seat_aw = out['seat/aw_wd']
        out['A8'] = (daily_exposure_a8(seat_aw, self.exposure_s, 'x')
                     if math.isfinite(seat_aw) else math.nan)
        out['duration_s'] = self.n_samples / self.fs_hz
        out['n_samples'] = float(self.n_samples)
        return out

    def summary(self) -> dict:
        """The ``seat-twin seat --json`` keys plus VDV, A(8), duration and sample count."""
        v = self.values()
        out = {'SEAT1': v['SEAT1'], 'SEAT2': v['SEAT2'], 'SEAT_vdv': v['SEAT_vdv'],
               'base': {'aw_wd': v['base/aw_wd'], 'aw_wc': v['base/aw_wc'],
                        'vdv_wd': v['base/vdv_wd']},
               'seat': {'aw_wd': v['seat/aw_wd'], 'vdv_wd': v['seat/vdv_wd']},
               'back': {'aw_wc': v.get('back/aw_wc', math.nan)},
               'A8': v['A8'], 'duration_s': v['duration_s'], 'n_samples': self.n_samples,
               'fs_hz': self.fs_hz}
        return out


def evaluate_record(fs_hz: float, base, seat, back=None, *, chunk: int | None = None,
                    tau_s: float = RUNNING_RMS_TAU_S,
                    exposure_s: float = EIGHT_HOURS_S) -> SourceEvaluator:
    """Run a whole record through a :class:`SourceEvaluator` (in chunks of ``chunk`` samples
    if given) and return it."""
    ev = SourceEvaluator(fs_hz, with_back=back is not None, tau_s=tau_s, exposure_s=exposure_s)
    b = np.asarray(base, dtype=np.float64)
    s = np.asarray(seat, dtype=np.float64)
    k = None if back is None else np.asarray(back, dtype=np.float64)
    step = int(chunk) if chunk else max(b.size, 1)
    for i in range(0, b.size, step):
        ev.update(b[i:i + step], s[i:i + step], None if k is None else k[i:i + step])
    return ev


__all__ = ['CHANNEL_WEIGHTINGS', 'SourceEvaluator', 'evaluate_record']
