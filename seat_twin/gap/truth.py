"""Truth model for validating the gap diagnosis (``seat-twin gap validate``).

**Kept apart from the diagnoser**: nothing under ``seat_twin.gap`` except
:mod:`seat_twin.gap.validate` imports this module, and this module imports nothing of the
diagnoser (``diagnose``, ``fitting``, ``effects``, ``model``, ``where``, ``signatures``); its
output-side effects (delay, gain, cross-axis) are implemented here independently (FFT
fractional delay instead of the diagnoser's interpolation).

A trial (:func:`make_trial`): a random excitation window from the bundled floor recordings
at a random level; the rig's stiffness/damping drawn log-normally around the nominal
(``randomise`` σ) and its masses uniformly within ± ``mass_uncertainty``; zero, one or two
library effects at random strengths, or one effect family *outside* the library
(:data:`OUT_OF_LIBRARY`: the stepper driven block by block with a state-dependent
parameter — a spring dead band, a hardening spring, stiction above the sliding friction, a
backrest contact that comes and goes, a saturating damper); sensor noise (3 % of each
channel's rms, white, plus an absolute floor; 2 % on the floor channels); and, with
``imperfections``, the faults of a real acquisition: stamp jitter, DC offsets, 16-bit
quantisation, an anti-alias filter's phase on one channel and one or two channels missing.
An effect whose clean outputs differ from the effect-free rig's by less than
:data:`MIN_EFFECT_J` (mean NMSE of the differences about their means: every channel carries
an unknown DC offset) is redrawn: below that it is invisible under the noise. What is left of
it once the rig's nuisance values are re-tuned to it (:func:`absorbed_gap`) is recorded
beside, for information.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from seat_twin.gap.rig import CHANNELS, RigRecord
from seat_twin.gap.where import change_size
from seat_twin.model.params import TwinParams

TRUTH_EFFECTS = ('slide_friction', 'end_stop', 'body_softening', 'backrest_contact',
                 'hands_on_wheel', 'feet_on_footrest', 'seat_mass', 'damper_asymmetry',
                 'sensor_delay', 'sensor_gain', 'vertical_coupling')
BUNDLED = ('niae_ride_4kmh', 'niae_ride_5kmh', 'niae_ride_10kmh', 'niae_ride_14kmh',
           'niae_ride_15kmh', 'bucket_loading_10cycles', 'quarry_work_cycle_15min')
NOISE_FRACTION = 0.03
FLOOR_NOISE_FRACTION = 0.02
ABS_NOISE = {'seat_frame_accel': 0.003, 'seat_accel': 0.003, 'backrest_accel': 0.003,
             'travel': 2e-5, 'seat_pan_force': 0.3, 'backrest_force': 0.3}
MIN_EFFECT_J = 0.006
#: the ranges within which a rig's values may simply be wrong (drift, not an effect):
#: |log multiplier| of a stiffness or damping and of a mass, about the configured value
DRIFT_BOUND = 0.6
MASS_BOUND = 0.15
#: out-of-library effect families (truth only; the diagnoser's library has none of them)
OUT_OF_LIBRARY = ('spring_dead_band', 'hardening_spring', 'stiction', 'intermittent_backrest',
                  'saturating_damper')
#: masses that are uncertain on a rig (``mass_uncertainty``)
MASSES = ('seat.mass', 'body.lower_mass', 'body.upper_mass')
OOL_BLOCK_S = 0.01      # parameter update interval of the out-of-library truth [s]
#: rig parameters randomised (log-normal) around the nominal when ``randomise`` > 0: the
#: rig's "true" nominal values differ from the configured ones (parameter drift)
RANDOMISED = ('suspension.stiffness', 'suspension.damping', 'body.k1', 'body.c1', 'body.k2',
              'body.c2', 'backrest.k3', 'backrest.c3')
FS_HZ = 500.0


@dataclass
class Trial:
    """One validation trial: the record, its label, the truth spec and its description."""

    record: RigRecord
    effect: str            # 'none' or a TRUTH_EFFECTS name
    truth: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)


_POOL: tuple | None = None


def set_excitation_pool(pool: tuple) -> None:
    """Use ``pool`` (the value of :func:`excitation_pool` made elsewhere) in this process."""
    global _POOL
    _POOL = pool


def excitation_pool() -> tuple[tuple[str, np.ndarray, np.ndarray], ...]:
    """Bundled recordings as (name, a_x, a_z) at 500 Hz [m/s²] (read once per process)."""
    global _POOL
    if _POOL is None:
        _POOL = _read_pool()
    return _POOL


def _read_pool() -> tuple[tuple[str, np.ndarray, np.ndarray], ...]:
    """Read the bundled recordings as (name, a_x, a_z) at 500 Hz [m/s²].

    Those at other rates are resampled (polyphase).
    """
    from scipy import signal

    from seat_twin.bags.io import read_many
    from seat_twin.resources import bags_dir

    out = []
    for name in BUNDLED:
        path = bags_dir() / name
        if not path.exists():
            continue
        sx, sz = read_many(path, [('/floor/accel', 'accel.linear.x'),
                                  ('/floor/accel', 'accel.linear.z')])
        x, z = sx.values, sz.values
        ratio = Fraction(FS_HZ / sx.fs_hz).limit_denominator(1000)
        if ratio != 1:
            up, down = ratio.numerator, ratio.denominator
            x, z = signal.resample_poly(x, up, down), signal.resample_poly(z, up, down)
        out.append((name, x, z))
    if not out:
        raise FileNotFoundError(f'no bundled floor recording found in {bags_dir()}')
    return tuple(out)


def excitation(rng: np.random.Generator, duration_s: float
               ) -> tuple[np.ndarray, np.ndarray, dict]:
    """Draw a random window of ``duration_s`` from the pool.

    Either from one long recording or several rides end to end (each at its own random
    level ×0.7-1.4).
    """
    pool = excitation_pool()
    n = int(round(duration_s * FS_HZ))
    long = [p for p in pool if p[1].size >= n]
    parts_x, parts_z, used = [], [], []
    if long and rng.random() < 0.6:
        name, x, z = long[rng.integers(len(long))]
        s = int(rng.integers(0, x.size - n + 1))
        g = rng.uniform(0.7, 1.4)
        used.append((name, s / FS_HZ, g))
        return x[s:s + n] * g, z[s:s + n] * g, {'windows': used}
    total = 0
    while total < n:
        name, x, z = pool[rng.integers(len(pool))]
        m = min(x.size, n - total)
        s = int(rng.integers(0, x.size - m + 1))
        g = rng.uniform(0.7, 1.4)
        taper = np.ones(m)
        r = min(int(0.5 * FS_HZ), m // 4)
        if r > 0:
            w = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, r))
            taper[:r], taper[-r:] = w, w[::-1]
        parts_x.append(x[s:s + m] * g * taper)
        parts_z.append(z[s:s + m] * g * taper)
        used.append((name, s / FS_HZ, g))
        total += m
    return np.concatenate(parts_x), np.concatenate(parts_z), {'windows': used}


def _frac_delay(x: np.ndarray, fs_hz: float, tau_s: float) -> np.ndarray:
    """X delayed by tau (FFT phase shift on a zero-padded copy)."""
    n = x.size
    m = 1 << int(math.ceil(math.log2(2 * n)))
    f = np.fft.rfftfreq(m, 1 / fs_hz)
    y = np.fft.irfft(np.fft.rfft(x, m) * np.exp(-2j * np.pi * f * tau_s), m)[:n]
    return y


def draw_effect(rng: np.random.Generator, effect: str, nominal: TwinParams,
                channels: list[str]) -> dict:
    """Random strength of ``effect``: flat parameter overrides and/or sensor/input terms."""
    u = rng.uniform
    both = lambda lo, hi, lo2, hi2: u(lo, hi) if rng.random() < 0.5 else u(lo2, hi2)  # noqa
    if effect == 'slide_friction':
        return {'overrides': {'suspension.friction_coefficient': both(0.015, 0.04, 0.11, 0.2)}}
    if effect == 'end_stop':
        return {'overrides': {'suspension.stroke': u(0.005, 0.0105),
                              'suspension.end_stop_stiffness':
                                  nominal.suspension_end_stop_stiffness * math.exp(u(-0.7, 1.1))}}
    if effect == 'body_softening':
        return {'overrides': {'body.softening': 10 ** u(4.0, 5.6)}}
    if effect == 'backrest_contact':
        return {'overrides': {'posture.backrest': ['lumbar', 'whole'][rng.integers(2)]}}
    if effect == 'hands_on_wheel':
        return {'overrides': {'posture.hands_on_wheel': True}}
    if effect == 'feet_on_footrest':
        return {'overrides': {'posture.feet_on_footrest': True,
                              'posture.footrest_mass': u(4.0, 12.0)}}
    if effect == 'seat_mass':
        return {'overrides': {'seat.mass': nominal.seat_mass * both(0.45, 0.75, 1.4, 2.2)}}
    if effect == 'damper_asymmetry':
        return {'overrides': {'suspension.damping_asymmetry': both(-0.6, -0.2, 0.2, 0.6)}}
    if effect == 'sensor_delay':
        return {'delay': (channels[rng.integers(len(channels))], u(0.008, 0.04))}
    if effect == 'sensor_gain':
        return {'gain': (channels[rng.integers(len(channels))], both(0.75, 0.9, 1.1, 1.3))}
    if effect == 'vertical_coupling':
        return {'gamma': both(-0.35, -0.1, 0.1, 0.35)}
    if effect == 'none':
        return {}
    raise ValueError(f'unknown truth effect {effect!r}')


def _simulate(p: TwinParams, a: np.ndarray, fs_hz: float, ool: dict | None):
    """Run the stepper; with ``ool`` a state-dependent parameter law, block by block."""
    from seat_twin.model.stepper import StepOutput, TwinStepper, simulate

    if not ool:
        return simulate(p, a, fs_hz)
    fam = ool['family']
    st = TwinStepper(p, fs_hz)
    block = max(1, int(round(OOL_BLOCK_S * fs_hz)))
    cache: dict = {}
    current = None
    outs = []
    t_switch, contact = 0.0, False
    rng = np.random.default_rng(ool['seed'])
    ks, cs, mu = p.suspension_stiffness, p.suspension_damping, p.suspension_friction_coefficient
    for i in range(0, a.size, block):
        s = st.state
        z, v = s['travel'], s['travel_velocity']
        if fam == 'spring_dead_band':        # no spring force within ±d (secant stiffness)
            f = max(0.02, 1.0 - ool['dead_band_m'] / max(abs(z), 1e-9))
            key = ('suspension.stiffness', round(f * ks, -1))
        elif fam == 'hardening_spring':      # k (1 + (z/z_h)²)
            key = ('suspension.stiffness', round(ks * (1 + (z / ool['z_h_m']) ** 2), -1))
        elif fam == 'stiction':              # static friction above the sliding friction
            key = ('suspension.friction_coefficient',
                   mu * ool['static_ratio'] if s['stuck'] else mu)
        elif fam == 'saturating_damper':     # force saturates above v_sat
            f = min(1.0, ool['v_sat_mps'] / max(abs(v), 1e-9))
            key = ('suspension.damping', round(f * cs, 0))
        elif fam == 'intermittent_backrest':  # contact comes and goes (dwell 3-10 s)
            t = i / fs_hz
            if t >= t_switch:
                contact = not contact if i else bool(rng.random() < 0.5)
                t_switch = t + rng.uniform(3.0, 10.0)
            key = ('posture.backrest', ool['posture'] if contact else p.posture_backrest)
        else:
            raise ValueError(f'unknown out-of-library family {fam!r}')
        if key != current:
            if key not in cache:
                cache[key] = p.replace(**{key[0]: key[1]})
            st.set_params(cache[key])
            current = key
        outs.append(st.step(a[i:i + block]))
    return StepOutput.concatenate(outs)


def draw_out_of_library(rng: np.random.Generator, family: str, nominal: TwinParams) -> dict:
    """Random strength of an out-of-library family (a truth spec with key ``ool``)."""
    u = rng.uniform
    seed = int(rng.integers(2 ** 31))
    if family == 'spring_dead_band':
        return {'ool': {'family': family, 'dead_band_m': u(0.002, 0.005), 'seed': seed}}
    if family == 'hardening_spring':
        return {'ool': {'family': family, 'z_h_m': u(0.004, 0.008), 'seed': seed}}
    if family == 'stiction':
        return {'ool': {'family': family, 'static_ratio': u(1.8, 3.0), 'seed': seed}}
    if family == 'saturating_damper':
        return {'ool': {'family': family, 'v_sat_mps': u(0.02, 0.05), 'seed': seed}}
    if family == 'intermittent_backrest':
        return {'ool': {'family': family, 'posture': ['lumbar', 'whole'][rng.integers(2)],
                        'seed': seed}}
    raise ValueError(f'unknown out-of-library family {family!r}')


def combine(specs: list[dict]) -> dict:
    """Return one truth spec holding every effect of ``specs``."""
    out: dict = {}
    for sp in specs:
        if sp.get('overrides'):
            out.setdefault('overrides', {}).update(sp['overrides'])
        if 'gamma' in sp:
            out['gamma'] = sp['gamma']
        for key in ('delay', 'gain'):
            if key in sp:
                out.setdefault(key + 's', []).append(sp[key])
        for key in ('delays', 'gains'):
            out.setdefault(key, []).extend(sp.get(key, []))
        if 'ool' in sp:
            out['ool'] = sp['ool']
    return out


def truth_outputs(nominal: TwinParams, spec: dict, ax: np.ndarray, az: np.ndarray,
                  fs_hz: float, channels: list[str]) -> dict[str, np.ndarray]:
    """Return the clean rig channels of the truth model ``spec`` (no noise)."""
    spec = combine([spec])
    p = nominal.replace(**spec['overrides']) if spec.get('overrides') else nominal
    a = ax + spec.get('gamma', 0.0) * az
    out = _simulate(p, a, fs_hz, spec.get('ool'))
    y = {c: np.asarray(getattr(out, CHANNELS[c][2]), dtype=float).copy() for c in channels}
    for c, tau in spec.get('delays', []):
        if c in y:
            y[c] = _frac_delay(y[c], fs_hz, tau)
    for c, g in spec.get('gains', []):
        if c in y:
            y[c] = y[c] * g
    return y


def _clean_gap(y: dict, y0: dict) -> float:
    """Mean NMSE between two sets of clean channels, each difference taken about its mean.

    About the mean because every recorded channel carries an unknown DC offset
    (:func:`_imperfections`): a change of a channel's mean is not visible in a record. Each
    channel is normalised by the larger std of the two (:func:`seat_twin.gap.where.change_size`,
    without floors).
    """
    return change_size(y, y0)


class _Absorbed(Exception):
    """Raised inside the nuisance refit once the gap is below :data:`MIN_EFFECT_J`."""


def absorbed_gap(nominal_cfg: TwinParams, drifted: TwinParams, model: dict, y: dict,
                 ax: np.ndarray, az: np.ndarray, fs_hz: float, channels: list[str],
                 max_nfev: int = 6) -> float:
    """Return the clean gap left of ``y`` once ``model``'s nuisance values are re-tuned to it.

    The rig's values are re-tuned to reproduce ``y`` as well as they can.

    What a rig may simply have wrong — log-multipliers of :data:`RANDOMISED` within
    ±:data:`DRIFT_BOUND` (×0.55–×1.8) and of :data:`MASSES` within ±:data:`MASS_BOUND` of the
    configured values, the ranges within which drift is not an effect — is fitted to the
    clean outputs ``y`` by ``scipy.optimize.least_squares`` (trf, bounds, no prior), starting
    from the drifted rig. It bounds from above what re-calibration can absorb of an effect:
    re-calibration works on a noisy training part and weighs a prior, so it may absorb
    less — and the diagnoser does name many effects this bound calls reproducible. The fit
    stops as soon as the gap is below :data:`MIN_EFFECT_J`.

    Parameters
    ----------
    nominal_cfg, drifted : TwinParams
        The configured twin (centre of the ranges) and the rig's drifted values (start).
    model : dict
        Truth spec of the model that is re-tuned (``{}``: no effect; with two effects, the
        other one).
    y : dict
        Clean channels to reproduce (channel -> array).
    ax, az : numpy.ndarray
        Clean floor acceleration [m/s²].

    Returns
    -------
    float
        The centred mean NMSE left (:func:`_clean_gap`); below :data:`MIN_EFFECT_J` when the
        refit stopped early there.
    """
    from scipy import optimize

    y_start = truth_outputs(drifted, model, ax, az, fs_hz, channels)
    chans = [c for c in channels if max(np.std(y[c]), np.std(y_start[c])) > 0]
    if not chans:
        return 0.0
    scale = {c: max(float(np.std(y[c])), float(np.std(y_start[c])))
             * math.sqrt(len(chans) * y[c].size) for c in chans}
    names = [n for n in RANDOMISED + MASSES if getattr(nominal_cfg, n.replace('.', '_')) > 0]
    cfg = np.array([getattr(nominal_cfg, n.replace('.', '_')) for n in names], dtype=float)
    u0 = np.log(np.array([getattr(drifted, n.replace('.', '_')) for n in names]) / cfg)
    bound = np.array([MASS_BOUND if n in MASSES else DRIFT_BOUND for n in names])
    u0 = np.clip(u0, -bound + 1e-9, bound - 1e-9)
    best = [math.inf]

    def residual(u):
        p = nominal_cfg.replace(**{n: float(v) for n, v in zip(names, cfg * np.exp(u),
                                                                 strict=True)})
        ym = truth_outputs(p, model, ax, az, fs_hz, chans)
        r = np.concatenate([(d - d.mean()) / scale[c]
                            for c in chans for d in (y[c] - ym[c],)])
        j = float(r @ r)
        best[0] = min(best[0], j)
        if j < MIN_EFFECT_J:
            raise _Absorbed
        return r
    try:   # least_squares evaluates the start first: the drifted rig's gap is in best
        optimize.least_squares(residual, u0, bounds=(-bound, bound), method='trf',
                               diff_step=0.01, x_scale=0.1, max_nfev=max_nfev, ftol=1e-3,
                               xtol=1e-3)
    except _Absorbed:
        pass
    return best[0]


def _imperfections(rng: np.random.Generator, y: dict, fx: np.ndarray, fz: np.ndarray,
                   fs_hz: float) -> tuple[dict, np.ndarray, np.ndarray, dict]:
    """DC offsets, an anti-alias filter on one channel, 16-bit quantisation."""
    from scipy import signal

    info: dict = {}
    y = dict(y)
    c_aa = sorted(y)[rng.integers(len(y))]
    sos = signal.butter(4, 0.4 * fs_hz, fs=fs_hz, output='sos')   # 4th order at 0.4 fs
    y[c_aa] = signal.sosfilt(sos, y[c_aa])
    info['anti_alias_channel'] = c_aa
    offsets = {}
    for c in y:
        offsets[c] = float(rng.uniform(-0.1, 0.1) * np.std(y[c]))
        y[c] = y[c] + offsets[c]
    fx = fx + rng.uniform(-0.02, 0.02)
    info['dc_offsets'] = offsets

    def quantise(v):
        full = 4.0 * float(np.max(np.abs(v))) or 1.0   # ADC range ±4 × the peak
        lsb = 2.0 * full / 65536.0
        return np.round(v / lsb) * lsb
    y = {c: quantise(v) for c, v in y.items()}
    return y, quantise(fx), quantise(fz), info


def stamps(rng: np.random.Generator, n: int, fs_hz: float, t0_ns: int,
           jitter: float = 0.02) -> np.ndarray:
    """Header stamps [ns] of ``n`` samples with a uniform jitter of ± ``jitter`` periods."""
    t = np.arange(n) / fs_hz + rng.uniform(-jitter, jitter, n) / fs_hz
    return t0_ns + np.round(t * 1e9).astype(np.int64)


def make_trial(rng: np.random.Generator, nominal: TwinParams, duration_s: float = 90.0,
               p_none: float = 0.2, effect: str | None = None,
               channels: list[str] | None = None, fs_hz: float | None = None,
               randomise: float = 0.0, *, effects: list[str] | None = None,
               n_effects: int = 1, mass_uncertainty: float = 0.0,
               out_of_library: str | None = None, imperfections: bool = False,
               retune: bool = False) -> Trial:
    """Draw one validation trial (module docstring).

    Parameters
    ----------
    rng : numpy.random.Generator
    nominal : TwinParams
        The configured twin (the diagnoser gets exactly this).
    duration_s : float
        Record length [s].
    p_none : float
        Probability of a no-effect trial when nothing is forced.
    effect : str, optional
        Force one library effect (or ``'none'``).
    channels : list of str, optional
        Force the recorded channels (default all, less one or two with ``imperfections``).
    fs_hz : float, optional
        Force the rate (default 250 or 500 Hz at random).
    randomise : float
        σ of the log-normal draw of the rig's stiffness/damping (:data:`RANDOMISED`).
    effects : list of str, optional
        Force several library effects at once.
    n_effects : int
        Effects drawn when nothing is forced (1 or 2; distinct, each visible alone and on
        top of the other).
    mass_uncertainty : float
        The rig's masses (:data:`MASSES`) drawn uniformly within ± this fraction.
    out_of_library : str, optional
        One family of :data:`OUT_OF_LIBRARY` (``'random'``: drawn) instead of library
        effects.
    imperfections : bool
        Add the acquisition faults (module docstring).
    retune : bool
        Also record, in ``info['gaps_after_retuning']``, what is left of each effect once
        the rig's nuisance values are re-tuned to it (:func:`absorbed_gap`; a few
        simulations of the record per effect, so the validation asks for it and
        ``bag make rig`` does not).

    Returns
    -------
    Trial
        ``effect`` is ``'none'``, the dominant library effect, or ``'ool:<family>'``;
        ``info['effects']`` lists the library effects by decreasing clean gap.
    """
    if channels is None:
        channels = list(CHANNELS)
        if imperfections:
            k = int(rng.integers(1, 3))
            drop = set(rng.choice(channels, size=k, replace=False).tolist())
            channels = [c for c in channels if c not in drop]
    channels = list(channels)
    nominal_cfg = nominal
    multipliers = {}
    if randomise > 0:
        multipliers = {n: float(math.exp(rng.normal(0.0, randomise))) for n in RANDOMISED}
    if mass_uncertainty > 0:
        multipliers.update({n: float(rng.uniform(1 - mass_uncertainty, 1 + mass_uncertainty))
                            for n in MASSES})
    if multipliers:
        nominal = nominal.replace(**{n: getattr(nominal, n.replace('.', '_')) * m
                                     for n, m in multipliers.items()})
    if out_of_library == 'random':
        out_of_library = OUT_OF_LIBRARY[rng.integers(len(OUT_OF_LIBRARY))]
    if out_of_library is not None:
        names = []
    elif effects is not None:
        names = list(effects)
    elif effect is not None:
        names = [] if effect == 'none' else [effect]
    elif rng.random() < p_none:
        names = []
    else:
        names = [str(x) for x in rng.choice(TRUTH_EFFECTS, size=n_effects, replace=False)]
    fs = fs_hz or (FS_HZ if rng.random() < 0.5 else FS_HZ / 2)
    gaps: dict = {}
    left: dict = {}
    tests: dict = {}
    spec: dict = {}
    for _attempt in range(12):
        ax, az, info = excitation(rng, duration_s)
        if fs != FS_HZ:
            from scipy import signal
            q = int(round(FS_HZ / fs))
            ax, az = signal.decimate(ax, q, ftype='fir'), signal.decimate(az, q, ftype='fir')
        y0 = truth_outputs(nominal, {}, ax, az, fs, channels)
        ok = False
        for _s in range(6):
            if out_of_library is not None:
                specs = [draw_out_of_library(rng, out_of_library, nominal)]
            else:
                specs = [draw_effect(rng, e, nominal, channels) for e in names]
            spec = combine(specs)
            try:
                y = truth_outputs(nominal, spec, ax, az, fs, channels)
            except ValueError:
                continue   # an invalid combination (e.g. whole back contact + hands)
            jc = _clean_gap(y, y0)
            gaps = {}
            # each effect must be visible alone and on top of the others
            tests = {}
            if len(specs) > 1:
                for e, sp in zip(names, specs, strict=True):
                    alone = truth_outputs(nominal, sp, ax, az, fs, channels)
                    others = combine([x for x in specs if x is not sp])
                    gaps[e] = min(_clean_gap(alone, y0),
                                  _clean_gap(y, truth_outputs(nominal, others, ax, az, fs,
                                                              channels)))
                    tests[e] = [({}, alone), (others, y)]
            elif names:
                gaps[names[0]] = jc
                tests[names[0]] = [({}, y)]
            elif out_of_library is not None:
                tests['ool:' + out_of_library] = [({}, y)]
            if not names and out_of_library is None:
                ok = True
            elif out_of_library is not None:
                ok = jc >= MIN_EFFECT_J
            else:
                ok = min(gaps.values()) >= MIN_EFFECT_J
            if ok:
                break
        if ok:
            break
    # for information, not for the draw: what is left of each effect once the rig's
    # nuisance values are re-tuned to it (absorbed_gap, an upper bound on what drift can
    # absorb)
    for e, pairs in (tests.items() if retune else ()):
        left[e] = min(absorbed_gap(nominal_cfg, nominal, model, target, ax, az, fs, channels)
                      for model, target in pairs)
    noisy = {}
    for c, v in y.items():
        sd = NOISE_FRACTION * float(np.std(v)) + ABS_NOISE[c]
        noisy[c] = v + rng.normal(0.0, sd, v.size)
    fx = ax + rng.normal(0.0, FLOOR_NOISE_FRACTION * float(np.std(ax)), ax.size)
    fz = az + rng.normal(0.0, FLOOR_NOISE_FRACTION * float(np.std(az)) + 1e-4, az.size)
    t0 = 1_136_073_600 * 10 ** 9
    if imperfections:
        noisy, fx, fz, imp = _imperfections(rng, noisy, fx, fz, fs)
        info['imperfections'] = imp
        info['t_ns'] = stamps(rng, fx.size, fs, t0)
    rec = RigRecord(fs, fx, fz, noisy, t0_ns=t0, source='truth trial')
    ordered = sorted(gaps, key=lambda e: -gaps[e])
    label = ('ool:' + out_of_library) if out_of_library else (ordered[0] if ordered else 'none')
    info.update({'clean_gap': jc if (names or out_of_library) else 0.0, 'fs_hz': fs,
                 'multipliers': multipliers, 'effects': ordered, 'effect_gaps': gaps,
                 'channels': channels, 'visible': bool(ok), 'gaps_after_retuning': left,
                 'clean_nuisance_gap': _clean_gap(y0, truth_outputs(nominal_cfg, {}, ax, az, fs,
                                                                     channels))
                 if multipliers else 0.0})
    return Trial(rec, label, spec, info)


def truth_label(spec: dict) -> dict:
    """Return a JSON-friendly description of a truth spec."""
    spec = combine([spec])
    out = dict(spec.get('overrides', {}))
    if spec.get('delays'):
        out['delays'] = [{'channel': c, 'delay_s': t} for c, t in spec['delays']]
    if spec.get('gains'):
        out['gains'] = [{'channel': c, 'gain': g} for c, g in spec['gains']]
    if 'ool' in spec:
        out['out_of_library'] = spec['ool']
    if 'gamma' in spec:
        out['gamma'] = spec['gamma']
    return out
