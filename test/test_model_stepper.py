"""Nonlinear stepper (seat_twin.model.stepper) against independent oracles.

Oracles: the linear frequency response (``linear.frequency_response``, itself checked against
the paper's eqs. (1)-(6) in test_model_linear.py) where the model is linear; an independent
solve_ivp reference written from the paper's equations (``reference_ivp.py``: other
coordinates, constraints as Lagrange multipliers, events for every mode switch); closed-form
breakaway (μ g); Newton's second law for the body; the energy balance.

Run ``pytest -s test/test_model_stepper.py`` to see the measured figures. Tolerances are a few
times (2-5x) what was measured on this machine; the measured figure is beside each bound.
"""
import math

import numpy as np
import pytest
from reference_ivp import RideSignal, reference_response

from seat_twin.errors import ParameterError, SignalError
from seat_twin.model import default_params, frequency_response
from seat_twin.model.params import GRAVITY
from seat_twin.model.stepper import StepOutput, TwinStepper, simulate

FS = 1000.0
LINEAR_FREQS = np.array([0.5, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0])
LINEAR_OUTPUTS = ('seat_frame_accel', 'lower_body_accel', 'upper_body_accel', 'travel',
                  'seat_pan_force', 'backrest_force')
ACCELS = ('seat_frame_accel', 'lower_body_accel', 'upper_body_accel')

# Linear regime: no friction, end stops out of reach.
LINEAR_BASE = {'suspension.friction_coefficient': 0.0, 'suspension.stroke': 0.5}
POSTURES = {
    'backrest_off': {},
    'lumbar': {'posture.backrest': 'lumbar'},
    'whole_back': {'posture.backrest': 'whole'},
    'hands_on_wheel': {'posture.hands_on_wheel': True},
    'lumbar_hands_feet': {'posture.backrest': 'lumbar', 'posture.hands_on_wheel': True,
                          'posture.feet_on_footrest': True},
    'locked': {'suspension.locked': True},
    'locked_whole_back': {'suspension.locked': True, 'posture.backrest': 'whole'},
}

# Nonlinear features all switched on for the reference / energy runs.
NONLINEAR = {'suspension.damping_asymmetry': 0.2, 'suspension.end_stop_damping': 300.0,
             'body.softening': 1000.0}


def sine_fit(t, x, f):
    """Complex amplitude Z of x ≈ Im(Z e^{iωt}) + c (least squares over the given samples)."""
    w = 2 * np.pi * f
    A = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    c = np.linalg.lstsq(A, x, rcond=None)[0]
    return c[0] + 1j * c[1]


def steady_sine_response(params, f, fs=FS, settle_s=8.0, fit_s=3.0):
    """Return the stepper's complex amplitudes for a unit sine at f [Hz].

    Fitted after the transients, over a whole number of periods.
    """
    n_fit = max(2, math.ceil(fit_s * f))
    n_settle = math.ceil(settle_s * f)
    n = int(round((n_settle + n_fit) / f * fs))
    t = np.arange(n + 1) / fs
    out = simulate(params, np.sin(2 * np.pi * f * t), fs)
    m = t >= n_settle / f
    return {k: sine_fit(t[m], getattr(out, k)[m], f) for k in LINEAR_OUTPUTS}


@pytest.mark.parametrize('posture', list(POSTURES))
def test_steady_sine_matches_linear_frequency_response(posture):
    p = default_params().replace(**LINEAR_BASE, **POSTURES[posture])
    lin = frequency_response(p, LINEAR_FREQS)
    worst_mag, worst_ph = 0.0, 0.0
    for i, f in enumerate(LINEAR_FREQS):
        got = steady_sine_response(p, f)
        for k in LINEAR_OUTPUTS:
            want = complex(getattr(lin, k)[i])
            if abs(want) < 1e-9:          # e.g. backrest force without back contact
                assert abs(got[k]) < 1e-9, (posture, f, k)
                continue
            mag = abs(abs(got[k]) / abs(want) - 1.0)
            ph = abs(np.degrees(np.angle(got[k] / want)))
            worst_mag, worst_ph = max(worst_mag, mag), max(worst_ph, ph)
            # measured: 0.0329 % in every posture (the first-order hold of the input,
            # sinc^2(10 Hz / 1 kHz) - 1 = -0.0329 %), phase <= 0.0029 deg (hands on wheel)
            assert mag < 1e-3, (posture, f, k, mag)
            assert ph < 0.01, (posture, f, k, ph)
    print(f'\nlinear agreement {posture}: max |mag err| {100 * worst_mag:.4f} %, '
          f'max |phase err| {worst_ph:.5f} deg (0.5-10 Hz)')


# measured worst |gain - 1|, |phase| [deg] after the hold's sinc^2: 200 Hz 2.66e-5, 0.00215;
# 5 kHz 2.7e-9, 5.2e-7 (the integration error falls as 1/fs^2)
EXTREME_RATE_TOL = {200.0: (1e-4, 0.01), 5000.0: (1e-8, 2e-6)}


@pytest.mark.parametrize('fs', [200.0, 5000.0])
def test_linear_agreement_at_extreme_rates(fs):
    """Check 200 Hz and 5 kHz: the only systematic difference is the input's hold.

    The first-order hold of the input has the gain sinc²(f/fs) at f, with zero phase.
    """
    p = default_params().replace(**LINEAR_BASE)
    tol_mag, tol_ph = EXTREME_RATE_TOL[fs]
    worst_mag = worst_ph = 0.0
    for f in (0.8, 2.5, 10.0):
        got = steady_sine_response(p, f, fs=fs)
        lin = frequency_response(p, f)
        foh = np.sinc(f / fs) ** 2
        for k in ACCELS + ('travel',):
            ratio = got[k] / (complex(getattr(lin, k)) * foh)
            mag, ph = abs(abs(ratio) - 1), abs(np.degrees(np.angle(ratio)))
            worst_mag, worst_ph = max(worst_mag, mag), max(worst_ph, ph)
            assert mag < tol_mag, (fs, f, k, ratio)
            assert ph < tol_ph, (fs, f, k, ratio)
    print(f'\nlinear agreement at {fs:g} Hz after the hold: |gain - 1| {worst_mag:.2e}, '
          f'|phase| {worst_ph:.2e} deg')


# --- against the independent solve_ivp reference --------------------------------------------
@pytest.fixture(scope='module')
def ride_run():
    """Run the stepper and the reference on a 60 s ride-like signal.

    Band-limited random around 1.6 Hz, 1.1 m/s² rms, 4 shocks: stepper at 1 kHz and the
    reference on the continuous signal, default suspension with friction, end stops, damping
    asymmetry, buffer damping and a softening body.
    """
    p = default_params().replace(**NONLINEAR)
    sig = RideSignal(duration_s=60.0)
    t = np.arange(int(60.0 * FS) + 1) / FS
    a = sig(t)
    st = TwinStepper(p, FS)
    out = st.step(a)
    ref = reference_response(p, sig, t)
    return p, t, a, out, ref, st.energy


def test_ride_signal_matches_solve_ivp_reference(ride_run):
    p, t, a, out, ref, _ = ride_run
    assert 1.0 < np.sqrt(np.mean(a ** 2)) < 1.25
    # the run must exercise both nonlinearities, in the stepper and in the reference
    assert ref['n_events']['stick'] >= 20 and ref['n_events']['contact'] >= 3
    assert out.stuck.mean() > 0.1 and np.count_nonzero(out.end_stop_contact) > 100
    assert np.any(out.end_stop_contact > 0) and np.any(out.end_stop_contact < 0)
    figures = {}
    for k in ACCELS + ('travel', 'seat_pan_force', 'friction_force'):
        err = np.sqrt(np.mean((getattr(out, k) - ref[k]) ** 2)) / np.sqrt(np.mean(ref[k] ** 2))
        figures[k] = err
        # measured 1.05e-5 .. 1.69e-5 (seat_frame_accel) of the rms for every channel
        assert err < 5e-5, (k, err)
    # modes agree sample by sample except where an event falls within a sample (measured: 1
    # stuck sample differs, no contact sample)
    n_stuck = np.count_nonzero(out.stuck != ref['stuck'])
    n_contact = np.count_nonzero(out.end_stop_contact != ref['end_stop_contact'])
    assert n_stuck <= 3 and n_contact <= 2, (n_stuck, n_contact)
    print('\nstepper vs solve_ivp reference, rms error / rms: '
          + ', '.join(f'{k} {100 * v:.5f} %' for k, v in figures.items())
          + f"; events {ref['n_events']}; samples in another mode: stuck {n_stuck}, "
          f'contact {n_contact}')


SHORT_REFERENCE_CASES = {
    # heavy, stiffly sprung seat, light friction: velocity reversals through 0 without sticking
    'reversals_with_friction': {'seat.mass': 100.0, 'suspension.friction_coefficient': 0.02,
                                'suspension.stiffness': 40000.0,
                                'suspension.end_stop_damping': 500.0},
    'whole_back_damped_buffers': {'posture.backrest': 'whole',
                                  'suspension.end_stop_stiffness': 0.0,
                                  'suspension.end_stop_damping': 2000.0,
                                  'suspension.damping_asymmetry': -0.3},
    'hands_lumbar_gravity_depth': {'posture.backrest': 'lumbar', 'posture.hands_on_wheel': True,
                                   'posture.feet_on_footrest': True, 'body.gravity': True,
                                   'body.k2': 400.0, 'body.depth': 0.25,
                                   'body.softening': 5000.0, 'suspension.stiffness': 3400.0},
}


@pytest.mark.parametrize('case', list(SHORT_REFERENCE_CASES))
def test_short_records_match_reference_in_other_regimes(case):
    p = default_params().replace(**SHORT_REFERENCE_CASES[case])
    sig = RideSignal(duration_s=6.0, rms=3.0, f_centre=4.0, f_width=1.0,
                     shocks=((2.0, 12.0), (4.0, -15.0)), shock_sigma=0.03, fade_s=1.0)
    t = np.arange(int(6.0 * FS) + 1) / FS
    out = simulate(p, sig(t), FS)
    ref = reference_response(p, sig, t)
    assert ref['n_events']['contact'] >= 2
    if case == 'reversals_with_friction':
        assert ref['n_events']['reversal'] >= 10 and ref['n_events']['stick'] >= 1
    errs = {}
    for k in ACCELS:
        err = np.sqrt(np.mean((getattr(out, k) - ref[k]) ** 2)) / np.sqrt(np.mean(ref[k] ** 2))
        errs[k] = err
        # measured 1.8e-5 .. 5.9e-5; except the seat frame against purely viscous buffers:
        # 0.46 %, because the buffer force (and with it the seat acceleration) jumps at
        # contact and release, inside a sample, which the sampled output cannot place
        tol = 0.01 if (case, k) == ('whole_back_damped_buffers', 'seat_frame_accel') else 2e-4
        assert err < tol, (case, k, err)
    n_stuck = np.count_nonzero(out.stuck != ref['stuck'])
    assert n_stuck <= 2, n_stuck                     # measured 0, 1, 0
    print(f'\n{case}: rms error / rms ' + ', '.join(f'{k} {v:.2e}' for k, v in errs.items())
          + f', samples stuck in one only {n_stuck}')


def test_no_chatter_while_stuck(ride_run):
    _, _, _, out, ref, _ = ride_run
    stuck = out.stuck
    assert np.all(out.travel_velocity[stuck] == 0.0)
    # travel constant within every stuck phase, and as many stick phases as the reference
    edges = np.flatnonzero(np.diff(stuck.astype(np.int8)))
    starts = np.flatnonzero(np.diff(np.concatenate([[0], stuck.astype(np.int8)])) == 1)
    ends = np.flatnonzero(np.diff(np.concatenate([stuck.astype(np.int8), [0]])) == -1)
    for s0, s1 in zip(starts, ends, strict=True):
        assert np.all(out.travel[s0:s1 + 1] == out.travel[s0])
        assert np.count_nonzero(np.diff(np.sign(out.travel_velocity[s0:s1 + 1]))) == 0
    n_ref = ref['n_events']['stick'] + int(ref['stuck'][0])
    assert abs(len(starts) - n_ref) <= 1, (len(starts), n_ref)
    assert len(edges) >= 20
    # the holding force never exceeds the friction force
    assert np.all(np.abs(out.friction_force[stuck]) <= default_params().friction_force + 1e-9)


def test_energy_balance_closes(ride_run):
    p, t, a, out, _, e = ride_run
    dissipated = e['damper'] + e['friction'] + e['end_stop'] + e['body_damping']
    closure = abs(e['input_work'] - dissipated - e['stored']) / e['input_work']
    assert e['damper'] > 0 and e['friction'] > 0 and e['end_stop'] > 0
    residual = abs(e['residual']) / e['input_work']
    assert closure < 1e-7                             # measured 2.03e-8
    assert residual < 1e-7                            # measured 2.03e-8
    # cross-check two dissipations from the sampled outputs (trapezoid rule)
    v = out.travel_velocity
    fric = np.trapezoid(-out.friction_force * v, t)
    damp = np.trapezoid(-out.damper_force * v, t)
    assert fric == pytest.approx(e['friction'], rel=2e-6)     # measured 5.0e-7
    assert damp == pytest.approx(e['damper'], rel=5e-6)       # measured 1.8e-6
    print(f"\nenergy over 60 s: input {e['input_work']:.2f} J, dissipated {dissipated:.2f} J "
          f"(damper {e['damper']:.2f}, friction {e['friction']:.2f}, end stop "
          f"{e['end_stop']:.3f}, body {e['body_damping']:.2f}), stored {e['stored']:.4f} J, "
          f"closure {closure:.2e}, residual {residual:.2e}; trapezoid rule vs integrated: "
          f"friction {fric / e['friction'] - 1:.1e}, damper {damp / e['damper'] - 1:.1e}")


def test_energy_balance_with_parameter_change_and_lock():
    p = default_params().replace(**NONLINEAR)
    sig = RideSignal(duration_s=12.0, shocks=((4.0, 4.0),))
    a = sig(np.arange(12001) / FS)
    st = TwinStepper(p, FS)
    st.step(a[:5000])
    st.set_params(p.replace(**{'suspension.stiffness': 3400.0, 'posture.backrest': 'lumbar'}))
    st.step(a[5000:9000])
    st.set_params(p.replace(**{'suspension.locked': True}))
    st.step(a[9000:])
    e = st.energy
    assert e['parameter_work'] != 0.0
    residual = abs(e['residual']) / e['input_work']
    print(f'\nenergy with parameter changes: residual {residual:.2e} of the input work')
    assert residual < 5e-8                            # measured 1.86e-8


# --- stick / breakaway --------------------------------------------------------------------------
def test_stays_stuck_below_breakaway():
    p = default_params()
    breakaway = p.friction_force / (p.seat_mass + p.body_mass_on_seat)
    t = np.arange(10000) / FS
    out = simulate(p, 0.3 * breakaway * np.sin(2 * np.pi * 1.6 * t), FS)
    assert out.stuck.all()
    assert np.all(out.travel == 0.0) and np.all(out.travel_velocity == 0.0)
    assert np.all(out.seat_frame_accel == 0.3 * breakaway * np.sin(2 * np.pi * 1.6 * t))
    assert np.abs(out.friction_force).max() < p.friction_force


def test_breakaway_level_is_mu_g():
    """Check the breakaway on a slow ramp of floor acceleration.

    Quasi-statically the whole seat + body mass pushes on the slide, so it breaks away at
    a_f = F_f / (M0 + body mass) = μ g.
    """
    p = default_params()
    rate = 0.05                               # m/s³
    t = np.arange(int(20 * FS)) / FS
    a = rate * t
    out = simulate(p, a, FS)
    i = np.argmax(~out.stuck)
    assert i > 0
    mu_g = p.suspension_friction_coefficient * GRAVITY
    # breakaway is seen at sample resolution: one sample of the ramp is 7.3e-5 of μ g;
    # measured 5.0e-5 late
    print(f'\nbreakaway at {a[i] / mu_g - 1:.1e} relative to μ g')
    assert a[i] == pytest.approx(mu_g, rel=1.5e-4)
    assert p.friction_force / (p.seat_mass + p.body_mass_on_seat) == pytest.approx(mu_g)
    # holding force just before breakaway = total mass × a_f (measured 4e-13 relative);
    # slide then moves backwards
    assert out.friction_force[i - 1] == pytest.approx(
        (p.seat_mass + p.body_mass_on_seat) * a[i - 1], rel=2e-12)
    assert out.travel[-1] < 0 and out.travel_velocity[i + 1] < 0


# --- identities ----------------------------------------------------------------------------------
def test_newton_for_seat_and_body():
    p = default_params().replace(**NONLINEAR, **{'posture.backrest': 'lumbar'})
    a = RideSignal(duration_s=10.0, shocks=((5.0, 4.0),))(np.arange(10001) / FS)
    o = simulate(p, a, FS)
    m1, m2 = p.lower_mass_effective, p.upper_mass_effective
    # Identities up to round-off: measured 4.3e-16 (body) and 3.3e-16 (seat) of the largest
    # force. Bound 1e-14, looser than 5x because the order of the floating-point operations
    # (fused multiply-add) may change with the numba / LLVM version.
    scale = np.abs(o.seat_total_force).max()
    # body as a whole: m1 ẍ1 + m2 ẍ2 = force of the seat on it
    body = m1 * o.lower_body_accel + m2 * o.upper_body_accel
    np.testing.assert_allclose(body, o.seat_total_force, rtol=0, atol=1e-14 * scale)
    # mobile part: M0 ẍ0 = suspension forces + reaction of the body
    susp = o.spring_force + o.damper_force + o.friction_force + o.end_stop_force
    np.testing.assert_allclose(p.seat_mass * o.seat_frame_accel, susp - o.seat_total_force,
                               rtol=0, atol=1e-14 * scale)
    assert np.all(o.end_stop_force[o.end_stop_contact > 0] <= 0)
    assert np.all(o.end_stop_force[o.end_stop_contact < 0] >= 0)
    assert np.all(o.end_stop_force[o.end_stop_contact == 0] == 0)


def test_locked_suspension_has_no_travel():
    p = default_params().replace(**{'suspension.locked': True})
    a = RideSignal(duration_s=5.0)(np.arange(5001) / FS)
    o = simulate(p, a, FS)
    assert np.all(o.travel == 0) and np.all(o.seat_frame_accel == a) and not o.stuck.any()


# --- chunking and live parameter changes ---------------------------------------------------
@pytest.mark.parametrize('fs', [250.0, 1000.0])
def test_chunked_equals_one_piece(fs):
    p = default_params().replace(**NONLINEAR)
    sig = RideSignal(duration_s=8.0, shocks=((3.0, 4.0), (6.0, -4.0)))
    a = sig(np.arange(int(8 * fs)) / fs)
    whole_st = TwinStepper(p, fs)
    whole = whole_st.step(a)
    assert whole.stuck.any() and whole.end_stop_contact.any()
    rng = np.random.default_rng(1)
    st = TwinStepper(p, fs)
    parts, i = [], 0
    while i < len(a):
        n = int(rng.choice([0, 1, 1, 2, 3, 7, 50, 333]))
        parts.append(st.step(a[i:i + n]))
        i += n
    chunked = StepOutput.concatenate(parts)
    assert st.n_samples == len(a)
    for k, v in whole.as_dict().items():
        np.testing.assert_array_equal(getattr(chunked, k), v, err_msg=k)
    assert st.energy == whole_st.energy
    # scalars and lists are chunks too
    st2 = TwinStepper(p, fs)
    one = [st2.step(float(v)) for v in a[:200]]
    np.testing.assert_array_equal(StepOutput.concatenate(one).seat_frame_accel,
                                  whole.seat_frame_accel[:200])


def test_set_params_applies_from_next_sample_and_keeps_state():
    p = default_params()
    a = RideSignal(duration_s=6.0)(np.arange(6000) / FS)
    ref = simulate(p, a, FS)
    # same parameters again: nothing changes, bit for bit
    st = TwinStepper(p, FS)
    o1 = st.step(a[:3000])
    st.set_params(p)
    o2 = st.step(a[3000:])
    np.testing.assert_array_equal(np.concatenate([o1.travel, o2.travel]), ref.travel)
    np.testing.assert_array_equal(np.concatenate([o1.seat_frame_accel, o2.seat_frame_accel]),
                                  ref.seat_frame_accel)
    # a stiffer spring: the samples before are untouched, the next one uses the new Ks
    q = p.replace(**{'suspension.stiffness': 20000.0})
    st = TwinStepper(p, FS)
    o1 = st.step(a[:3000])
    st.set_params(q)
    assert st.params is q
    o2 = st.step(a[3000:])
    np.testing.assert_array_equal(o1.travel, ref.travel[:3000])
    assert o1.spring_force[-1] == -10000.0 * o1.travel[-1]
    assert o2.spring_force[0] == -20000.0 * o2.travel[0]
    assert np.max(np.abs(o2.travel - ref.travel[3000:])) > 1e-4
    # state kept: the first new sample continues from the old state (travel continuous)
    assert abs(o2.travel[0] - o1.travel[-1]) <= 2 * np.abs(np.diff(ref.travel)).max()
    # locking mid-run: travel 0 from the next sample on
    st.set_params(p.replace(**{'suspension.locked': True}))
    o3 = st.step(a[:100])
    assert np.all(o3.travel == 0.0)


def test_reset_restarts_from_rest():
    p = default_params()
    a = RideSignal(duration_s=3.0)(np.arange(3000) / FS)
    st = TwinStepper(p, FS)
    first = st.step(a)
    st.reset()
    assert st.n_samples == 0 and st.energy['input_work'] == 0.0
    again = st.step(a)
    np.testing.assert_array_equal(first.upper_body_accel, again.upper_body_accel)


# --- errors ------------------------------------------------------------------------------
@pytest.mark.parametrize('name,value', [
    ('seat.mass', -1.0), ('suspension.stiffness', -10.0), ('body.k1', float('nan')),
    ('suspension.stroke', 0.0), ('body.upper_mass', float('inf')),
    ('suspension.end_stop_damping', -1.0), ('suspension.damping_asymmetry', 1.5),
])
def test_bad_parameters_name_the_parameter(name, value):
    with pytest.raises(ParameterError, match=name.replace('.', r'\.')):
        TwinStepper({name: value}, FS)
    st = TwinStepper(default_params(), FS)
    a = np.sin(np.arange(500) / 50.0)
    before = st.step(a[:250])
    with pytest.raises(ParameterError, match=name.replace('.', r'\.')):
        st.set_params({name: value})
    after = st.step(a[250:])      # unchanged by the rejected update
    np.testing.assert_array_equal(np.concatenate([before.travel, after.travel]),
                                  simulate(default_params(), a, FS).travel)


@pytest.mark.parametrize('fs', [199.9, 5000.1, 0.0, -1000.0, float('nan'), float('inf'), 'fast'])
def test_bad_sample_rate(fs):
    with pytest.raises(ParameterError, match='fs_hz'):
        TwinStepper(default_params(), fs)


def test_non_finite_sample_is_rejected_with_its_index():
    st = TwinStepper(default_params(), FS)
    a = np.sin(np.arange(40) / 10.0)
    st.step(a[:10])
    bad = a[10:20].copy()
    bad[5] = np.nan
    with pytest.raises(SignalError, match=r'sample 15 \(index 5'):
        st.step(bad)
    assert st.n_samples == 10
    rest = st.step(a[10:])
    np.testing.assert_array_equal(rest.travel, simulate(default_params(), a, FS).travel[10:])
    with pytest.raises(SignalError, match='inf'):
        st.step([0.0, float('inf')])
    with pytest.raises(SignalError, match='1-D'):
        st.step(np.zeros((3, 2)))


def test_stepper_kernel_releases_the_gil():
    """The per-chunk kernel is compiled to run without the GIL.

    It holds no Python object, so the gap diagnosis's candidate fits run on several threads
    and a live node's other callbacks are not held up while it integrates.
    """
    from seat_twin.model import stepper
    assert stepper._run.targetoptions.get('nogil') is True
