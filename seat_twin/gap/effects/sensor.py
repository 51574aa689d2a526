"""Sensor effects: a time shift or a calibration factor on one channel.

Both act on the output side only: the simulations of the base are reused and each channel
is examined alone (the others keep the base prediction).
"""
from __future__ import annotations

import numpy as np
from scipy import optimize

from seat_twin.gap.effects import register
from seat_twin.gap.fitting import Effect, FitContext, Param
from seat_twin.gap.model import Augmentation, apply_output, shift

DELAY_MAX_S = 0.08      # sensor_delay search range ±[s]
#: shortest lag attributed [s]: an anti-alias filter near the Nyquist frequency delays a
#: channel by a few milliseconds (4th-order Butterworth at 0.4 fs: 2.6/(2π·0.4 fs), 5.2 ms at
#: 200 Hz); a lag below max(this, 1.5 sample periods) is acquisition, not an effect
DELAY_MIN_S = 0.006
GAIN_MAX = 5.0          # |g| bound


def _with_delay(base: Augmentation, params: dict) -> Augmentation:
    return base.with_(delay=(params['channel'], params['delay_s']))


def _with_gain(base: Augmentation, params: dict) -> Augmentation:
    return base.with_(gain=(params['channel'], params['gain']))


def _base_outputs(ctx: FitContext) -> list[dict]:
    return [apply_output(ctx.base, s, ctx.fs_hz) for s in ctx.sims(ctx.base)]


def _j_one_channel(ctx: FitContext, base_out: list[dict], c: str, ys: list) -> float:
    """Training J when only channel ``c`` takes the values ``ys`` (one array per chunk)."""
    outs = [{**b, c: y} for b, y in zip(base_out, ys, strict=True)]
    r = ctx.residual_of(outs)
    return float(np.sum(r ** 2) / ctx.n_train)


def _delayed_channels(ctx: FitContext) -> set:
    return {c for c, _tau in ctx.base.delays}


def fit_sensor_delay(ctx: FitContext):
    """Fit a time shift τ [s] of one channel (measured = twin(t − τ)).

    The channel is enumerated (those already delayed in the base are skipped); τ by a
    one-sample grid over ±80 ms, then bounded refinement (a delay makes the FRF phase
    linear in frequency).
    """
    base_out = _base_outputs(ctx)
    best = None
    taus = np.arange(-DELAY_MAX_S, DELAY_MAX_S + 1e-12, 1.0 / ctx.fs_hz)
    for c in ctx.names:
        if c in _delayed_channels(ctx):
            continue

        def jt(tau, c=c):
            return _j_one_channel(ctx, base_out, c, [shift(b[c], ctx.fs_hz, tau)
                                                     for b in base_out])
        js = [jt(t) for t in taus]
        i = int(np.argmin(js))
        lo, hi = taus[max(i - 1, 0)], taus[min(i + 1, taus.size - 1)]
        res = optimize.minimize_scalar(jt, bounds=(lo, hi), method='bounded',
                                       options={'xatol': 1e-5})
        tau, j = (float(res.x), float(res.fun)) if res.fun < js[i] else (float(taus[i]), js[i])
        if best is None or j < best[0]:
            best = (j, c, tau)
    if best is None:
        return None
    j, c, tau = best
    return SENSOR_DELAY.make_fit(ctx, {'channel': c, 'delay_s': tau}, j)


def fit_sensor_gain(ctx: FitContext):
    """Fit a calibration factor g [1] of one channel (measured = g × twin).

    Least squares per channel in closed form (on the residual about its mean), the channel
    enumerated (a gain error is a constant magnitude ratio). Returns None when no channel
    can be fitted (all simulated channels identically zero).
    """
    base_out = _base_outputs(ctx)
    best = None
    for c in ctx.names:
        num = den = 0.0
        for ch, b in zip(ctx.chunks, base_out, strict=True):
            y = ch.meas[c][ch.skip:] - ch.meas[c][ch.skip:].mean()
            s = b[c][ch.skip:] - b[c][ch.skip:].mean()
            num += float(np.dot(y, s))
            den += float(np.dot(s, s))
        if den <= 0:
            continue
        g = float(np.clip(num / den, -GAIN_MAX, GAIN_MAX))
        j = _j_one_channel(ctx, base_out, c, [b[c] * g for b in base_out])
        if best is None or j < best[0]:
            best = (j, c, g)
    if best is None:
        return None
    j, c, g = best
    return SENSOR_GAIN.make_fit(ctx, {'channel': c, 'gain': g}, j)


def delay_credible(params: dict, fs_hz: float) -> bool:
    """Return whether a fitted lag is longer than acquisition lags (:data:`DELAY_MIN_S`)."""
    return abs(params['delay_s']) >= max(DELAY_MIN_S, 1.5 / fs_hz)


SENSOR_DELAY = register(Effect(
    'sensor_delay', 'sensor', 'one channel recorded late (DAQ skew, filter lag)',
    (Param('channel', continuous=False),
     Param('delay_s', 's', -DELAY_MAX_S, DELAY_MAX_S, scale=1e-3)),
    _with_delay, fit_sensor_delay, 'delay', credible=delay_credible))
SENSOR_GAIN = register(Effect(
    'sensor_gain', 'sensor', 'one channel mis-calibrated (constant factor)',
    (Param('channel', continuous=False), Param('gain', '1', -GAIN_MAX, GAIN_MAX)),
    _with_gain, fit_sensor_gain, 'gain'))
