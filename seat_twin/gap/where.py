"""WHERE the twin is wrong: the gap map of a residual.

All functions take measured and simulated channels on one clock and return plain dicts (JSON
ready). The gap measure throughout is the normalised mean-square error

    NMSE_c = mean((y_meas − y_twin)²) / s_c²,   s_c = max(rms(y_meas), floor_c)

with a per-quantity floor ``floor_c`` (5 % of what a rigid transmission of the floor
acceleration would give, :func:`channel_scales`) so that a channel which the twin and the rig
both hold near zero (the backrest force without back contact) does not count as a 100 % gap.
The record gap J is the mean NMSE over the channels present (J₀ for the baseline).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import signal

from seat_twin.gap.rig import ACCEL_CHANNELS, CHANNELS, RigRecord

#: one-third-octave centre frequencies examined [Hz] (IEC 61260 base-10 nominal series)
THIRD_OCTAVE_HZ = (0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0,
                   12.5, 16.0, 20.0)
LEVEL_WINDOW_S = 2.0        # running-rms window for the excitation levels [s]
SHOCK_FACTOR = 3.5          # |a_f| > factor × rms(a_f) marks a shock
SHOCK_HALF_WINDOW_S = 0.5   # s either side of a shock sample
STOP_FRACTION = 0.8         # |travel| > fraction × stroke counts as "near the stroke"
STOP_HALF_WINDOW_S = 0.2


def channel_floors(rec: RigRecord, body_mass_kg: float) -> dict[str, float]:
    """Floor of the normalisation per channel (module docstring), units of the channel.

    5 % of what a rigid transmission of the record's floor acceleration would give: its
    rms for an acceleration, times the moving mass for a force, its 1.6 Hz displacement for
    the travel.
    """
    a_ref = float(np.sqrt(np.mean(rec.floor_x ** 2))) or 1.0
    floors = {'travel': 0.05 * a_ref / (2 * math.pi * 1.6) ** 2,  # m, rigid 1.6 Hz displacement
              'seat_pan_force': 0.05 * a_ref * body_mass_kg,
              'backrest_force': 0.05 * a_ref * body_mass_kg}
    return {c: floors.get(c, 0.05 * a_ref) for c in rec.channels}


def channel_scales(rec: RigRecord, body_mass_kg: float) -> dict[str, float]:
    """Normalisation s_c per channel (module docstring), units of the channel."""
    floors = channel_floors(rec, body_mass_kg)
    return {c: max(float(np.sqrt(np.mean((v - v.mean()) ** 2))), floors[c])
            for c, v in rec.channels.items()}


def change_size(a: dict, b: dict, floors: dict | None = None) -> float:
    """Normalised size [1] of the change between two sets of channels, ``a`` against ``b``.

    Mean over the channels of ``a`` of var(a_c − b_c) / s_c² with s_c = max(std(a_c),
    std(b_c), floor_c): about the means, since a recorded channel's DC offset is unknown, and
    by the larger of the two signals compared, so that a gain g and a gain 1/g on a channel
    are changes of one size, (1 − g)² for g < 1, whichever of the two is the reference.
    ``floors`` (:func:`channel_floors`, none by default) keeps a channel both hold near zero
    from counting a small change as a large one; a channel with s_c = 0 is skipped.

    The validation's clean gap (:mod:`seat_twin.gap.truth`) and the diagnoser's effect sizes
    (:func:`seat_twin.gap.diagnose.effect_sizes`) are both this measure.
    """
    js = []
    for c in a:
        s = max(float(np.std(a[c])), float(np.std(b[c])), (floors or {}).get(c, 0.0))
        if s > 0:
            js.append(float(np.var(a[c] - b[c])) / s ** 2)
    return float(np.mean(js)) if js else 0.0


def nmse(meas: np.ndarray, sim: np.ndarray, scale: float) -> float:
    """Normalised mean-square error [1] (module docstring)."""
    return float(np.mean((meas - sim) ** 2) / scale ** 2)


def gap_j(meas: dict, sim: dict, scales: dict, sl=slice(None)) -> float:
    """Record gap J = mean NMSE over the channels of ``meas`` on samples ``sl``."""
    return float(np.mean([nmse(meas[c][sl], sim[c][sl], scales[c]) for c in meas]))


def seat_errors(floor_x: np.ndarray, meas: dict, sim: dict, fs_hz: float) -> dict[str, float]:
    """Return the relative SEAT error of the twin, SEAT_twin / SEAT_meas − 1.

    (Fleury & Mistrot §5.2,
    :func:`seat_twin.iso2631.seat.seat_factors`): SEAT1 from ``seat_accel``, SEAT2 with
    ``backrest_accel`` when both are present. Empty dict without ``seat_accel``.
    """
    from seat_twin.iso2631.seat import seat_factors

    if 'seat_accel' not in meas:
        return {}
    back_m = meas.get('backrest_accel')
    back_s = sim.get('backrest_accel')
    fm = seat_factors(floor_x, meas['seat_accel'], fs_hz, back=back_m)
    fsim = seat_factors(floor_x, sim['seat_accel'], fs_hz, back=back_s)
    out = {'SEAT1': fsim.SEAT1 / fm.SEAT1 - 1.0,
           'SEAT1_measured': fm.SEAT1, 'SEAT1_twin': fsim.SEAT1}
    if back_m is not None:
        out.update({'SEAT2': fsim.SEAT2 / fm.SEAT2 - 1.0, 'SEAT2_measured': fm.SEAT2,
                    'SEAT2_twin': fsim.SEAT2})
    return out


def _welch_len(n: int, fs_hz: float) -> int:
    # ~10 s segments (0.1 Hz resolution, enough for the 0.5 Hz third octave), at least 4 of them
    nper = int(2 ** round(math.log2(10.0 * fs_hz)))
    while nper > n // 4 and nper > 256:
        nper //= 2
    return nper


def frf(x: np.ndarray, y: np.ndarray, fs_hz: float, nperseg: int | None = None):
    """H1 = S_xy / S_xx, coherence and frequencies (scipy.signal.csd / welch, Hann, 50 %)."""
    nper = nperseg or _welch_len(x.size, fs_hz)
    f, sxx = signal.welch(x, fs_hz, nperseg=nper)
    _, syy = signal.welch(y, fs_hz, nperseg=nper)
    _, sxy = signal.csd(x, y, fs_hz, nperseg=nper)
    h = sxy / np.where(sxx > 0, sxx, np.inf)
    coh = np.abs(sxy) ** 2 / np.where(sxx * syy > 0, sxx * syy, np.inf)
    return f, h, coh, sxx, syy


def band_map(floor_x: np.ndarray, meas: dict, sim: dict, fs_hz: float,
             scales: dict) -> list[dict]:
    """Map the gap per one-third-octave band and channel.

    FRF magnitude error [dB] and phase error
    [deg] of H_meas/H_twin (input: floor x; coherence-weighted mean over the band's bins),
    measured coherence, the residual/measured power ratio in the band, and ``gap``: the band's
    contribution to the record gap J (residual power in the band / s_c², mean over channels;
    the bands together sum to about J). Bands above fs/5 are left out.
    """
    nper = _welch_len(floor_x.size, fs_hz)
    out = []
    per_ch = {}
    for c in meas:
        f, hm, coh, _sxx, syy = frf(floor_x, meas[c], fs_hz, nper)
        _, hs, _, _, _ = frf(floor_x, sim[c], fs_hz, nper)
        _, srr = signal.welch(meas[c] - sim[c], fs_hz, nperseg=nper)
        per_ch[c] = (f, hm, hs, coh, syy, srr)
    for fc in THIRD_OCTAVE_HZ:
        if fc > fs_hz / 5:
            break
        lo, hi = fc * 2 ** (-1 / 6), fc * 2 ** (1 / 6)
        entry = {'f_hz': fc, 'channels': {}}
        gaps = []
        for c, (f, hm, hs, coh, syy, srr) in per_ch.items():
            sel = (f >= lo) & (f < hi)
            if not np.any(sel) or not np.any(np.abs(hs[sel]) > 0):
                continue
            w = coh[sel] + 1e-12
            hs_sel = np.where(np.abs(hs[sel]) > 0, hs[sel], np.nan)
            ratio = hm[sel] / hs_sel
            good = np.isfinite(ratio)
            if not np.any(good):
                continue
            r = np.sum(w[good] * ratio[good]) / np.sum(w[good])
            df = f[1] - f[0]
            power = float(np.sum(syy[sel]))
            resid = float(np.sum(srr[sel])) / power if power > 0 else math.nan
            contrib = float(np.sum(srr[sel]) * df) / scales[c] ** 2
            entry['channels'][c] = {
                'mag_error_db': 20 * math.log10(max(abs(r), 1e-12)),
                'phase_error_deg': math.degrees(np.angle(r)),
                'coherence': float(np.mean(coh[sel])),
                'residual_ratio': resid,
                'nmse_contribution': contrib,
            }
            gaps.append(contrib)
        if entry['channels']:
            entry['gap'] = float(np.sum(gaps)) / len(meas)
            out.append(entry)
    return out


def running_rms(x: np.ndarray, fs_hz: float, window_s: float = LEVEL_WINDOW_S) -> np.ndarray:
    """Centred moving rms over ``window_s`` [same unit as x]."""
    n = max(1, int(round(window_s * fs_hz)))
    k = np.ones(n) / n
    return np.sqrt(np.convolve(x ** 2, k, mode='same'))


def _dilate(mask: np.ndarray, half: int) -> np.ndarray:
    if half <= 0 or not mask.any():
        return mask
    k = np.ones(2 * half + 1)
    return np.convolve(mask.astype(float), k, mode='same') > 0


def segment_masks(rec: RigRecord, sim: dict, stroke_m: float) -> dict[str, np.ndarray]:
    """Return boolean masks of the time segments.

    ``shock`` (|a_f| > 3.5 rms, ±0.5 s),
    ``near_stroke`` (|travel| > 0.8 stroke, measured travel if recorded else the twin's,
    ±0.2 s), ``quiet`` (2 s running rms below its lower tercile) and ``other``.
    """
    fs = rec.fs_hz
    a = rec.floor_x
    rms = float(np.sqrt(np.mean(a ** 2)))
    shock = _dilate(np.abs(a) > SHOCK_FACTOR * rms, int(SHOCK_HALF_WINDOW_S * fs))
    z = rec.channels.get('travel', sim.get('travel'))
    if z is None:
        near = np.zeros_like(shock)
    else:
        near = _dilate(np.abs(z) > STOP_FRACTION * stroke_m, int(STOP_HALF_WINDOW_S * fs))
    rr = running_rms(a, fs)
    quiet = (rr < np.quantile(rr, 1 / 3)) & ~shock & ~near
    other = ~(shock | near | quiet)
    return {'shock': shock, 'near_stroke': near, 'quiet': quiet, 'other': other}


def segment_map(rec: RigRecord, sim: dict, scales: dict, stroke_m: float) -> list[dict]:
    """Map the gap per time segment.

    Share of the record's time, share of the residual energy, NMSE
    within the segment, and the concentration = gap share / time share (> 1: the gap sits
    there). Also the number of separate episodes.
    """
    masks = segment_masks(rec, sim, stroke_m)
    e = sum((rec.channels[c] - sim[c]) ** 2 / scales[c] ** 2 for c in rec.channels)
    total = float(e.sum()) or 1.0
    out = []
    for kind, m in masks.items():
        n = int(m.sum())
        episodes = int(np.count_nonzero(np.diff(m.astype(np.int8)) == 1) + (1 if m[0] else 0))
        share_t = n / m.size
        share_g = float(e[m].sum()) / total
        out.append({'kind': kind, 'episodes': episodes, 'time_share': share_t,
                    'gap_share': share_g,
                    'nmse': float(e[m].mean()) / len(rec.channels) if n else math.nan,
                    'concentration': share_g / share_t if n else math.nan})
    return out


def level_map(rec: RigRecord, sim: dict, scales: dict) -> list[dict]:
    """Map the gap per excitation level.

    Terciles of the 2 s running rms of a_f; per tercile its rms
    range [m/s²] and the NMSE relative to the channel energy in that tercile.
    """
    rr = running_rms(rec.floor_x, rec.fs_hz)
    q1, q2 = np.quantile(rr, [1 / 3, 2 / 3])
    labels = [('low', rr < q1), ('mid', (rr >= q1) & (rr < q2)), ('high', rr >= q2)]
    out = []
    for name, m in labels:
        rel = [float(np.sum((rec.channels[c][m] - sim[c][m]) ** 2)
                     / max(np.sum((rec.channels[c][m] - rec.channels[c][m].mean()) ** 2),
                           m.sum() * (0.05 * scales[c]) ** 2))
               for c in rec.channels]
        ab = [nmse(rec.channels[c][m], sim[c][m], scales[c]) for c in rec.channels]
        out.append({'level': name, 'rms_lo': float(rr[m].min()), 'rms_hi': float(rr[m].max()),
                    'nmse': float(np.mean(ab)), 'relative_nmse': float(np.mean(rel))})
    return out


def channel_map(rec: RigRecord, sim: dict, scales: dict) -> dict[str, dict]:
    """Map the gap per channel on the whole record.

    NMSE, with the correlation of measured and twin
    (a correlation < −0.5 hints at a sign convention error, see :mod:`seat_twin.gap.rig`).
    """
    out = {}
    for c, y in rec.channels.items():
        s = sim[c]
        den = float(np.std(y) * np.std(s))
        corr = float(np.mean((y - y.mean()) * (s - s.mean())) / den) if den > 0 else math.nan
        out[c] = {'nmse': nmse(y, s, scales[c]), 'correlation': corr, 'unit': CHANNELS[c][3]}
    return out


def noise_floor(residuals: dict, scales: dict, fs_hz: float) -> float:
    """Estimate the part of a gap J that white sensor noise explains.

    The twin's outputs carry little power above a few tens of hertz; the residual's power
    spectral density there (``scipy.signal.welch``, median over 0.1-0.3 fs, at least 25 Hz)
    is taken as a white noise level P [unit²/Hz], and its variance over the whole band,
    P·fs/2, normalised by s_c².

    Parameters
    ----------
    residuals : dict
        Channel -> (M,) residual (measured − model) on one clock.
    scales : dict
        Channel normalisations s_c.
    fs_hz : float
        Sample rate [Hz].

    Returns
    -------
    float
        Mean over the channels of σ²_noise,c / s_c² [1] (0 when no channel is long enough).
    """
    out = []
    for c, r in residuals.items():
        nper = min(256, r.size // 4)
        if nper < 64:
            continue
        f, p = signal.welch(r - r.mean(), fs_hz, nperseg=nper)
        band = (f >= max(25.0, 0.1 * fs_hz)) & (f <= 0.3 * fs_hz)
        if not band.any():
            continue
        out.append(float(np.median(p[band])) * fs_hz / 2.0 / scales[c] ** 2)
    return float(np.mean(out)) if out else 0.0


HUMAN_CHANNELS = ('seat_accel', 'backrest_accel', 'seat_pan_force', 'backrest_force')


def subsystem_replay(rec: RigRecord, nominal, full_sim: dict, scales: dict) -> dict | None:
    """Locate the gap by sub-system: replay the human sub-model on the measured seat frame.

    The human sub-model (suspension locked) is driven by the measured seat-frame acceleration
    as its "floor" and its human channels compared with the measured ones.

    Returns None without ``seat_frame_accel`` or human channel. Otherwise ``human_replay_nmse``
    (mean NMSE of the human channels under replay), ``full_model_nmse`` (same channels, nominal
    twin driven by the floor), per-channel replay NMSE and ``located``: ``human`` when the
    replay keeps most of the gap (the body model is wrong), ``suspension`` when the replay
    removes it (the gap enters below the seat frame), ``both`` otherwise, ``none`` when both
    are small.
    """
    from seat_twin.gap.model import simulate_channels

    human = [c for c in HUMAN_CHANNELS if c in rec.channels]
    if 'seat_frame_accel' not in rec.channels or not human:
        return None
    locked = nominal.replace(**{'suspension.locked': True})
    rep = simulate_channels(locked, rec.channels['seat_frame_accel'], rec.fs_hz, human)
    per = {c: nmse(rec.channels[c], rep[c], scales[c]) for c in human}
    j_rep = float(np.mean(list(per.values())))
    j_full = float(np.mean([nmse(rec.channels[c], full_sim[c], scales[c]) for c in human]))
    if max(j_rep, j_full) < 0.01:
        where = 'none'
    elif j_rep > 0.5 * j_full:
        where = 'human'
    elif j_rep < 0.2 * j_full:
        where = 'suspension'
    else:
        where = 'both'
    return {'human_replay_nmse': j_rep, 'full_model_nmse': j_full, 'per_channel': per,
            'located': where}


__all__ = ['THIRD_OCTAVE_HZ', 'channel_scales', 'nmse', 'gap_j', 'seat_errors', 'frf',
           'band_map', 'segment_masks', 'segment_map', 'level_map', 'channel_map',
           'subsystem_replay', 'running_rms', 'noise_floor', 'ACCEL_CHANNELS']
