"""Nonlinear time-domain stepper of the man/seat model (§4.4–4.5): stick–slip friction, end stops.

The equations are those of :mod:`seat_twin.model.structure` (eqs. (1), (2), (4)–(6) in
floor-relative coordinates, postures as constraints), with the §4.4 suspension nonlinearities:

    M0 z̈0 = −M0 a_f + F_spring + F_damper + F_friction + F_end_stop + G
    Mb ÿ  = Tbᵀ Q − inertial · a_f,        Q = [−G, −K_rot θ − C2 θ̇]
    G     = K1 φ(d) + K3' d + (C1 + C3') ḋ,  d = z1 − z0,  φ(d) = d / sqrt(1 + s d²)

Forces on the suspension's mobile part, + forward (x positive forward, SI units):

- spring ``F_spring = −Ks z0``;
- damper ``F_damper = −Cs (1 + a·sgn ż0) ż0`` (``suspension.damping_asymmetry`` a);
- slide friction (Coulomb, true stick–slip, no smoothing): while slipping
  ``F_friction = −F_f sgn ż0`` with ``F_f = params.friction_force`` (μ g (M0 + body mass)).
  While stuck ż0 ≡ 0 exactly and the friction force is the holding force ``−D`` with
  ``D = −M0 a_f − Ks z0 + F_end_stop + G`` (everything else acting on the mobile part, at
  ż0 = 0). Breakaway when |D| exceeds F_f, in the direction of D; when ż0 crosses 0 while
  slipping the slide sticks if |D| ≤ F_f there, else it reverses;
- end-stop buffers beyond ±stroke: ``F_end_stop = −(k_b (z0 ∓ stroke) + c_b ż0)`` while in
  contact, where contact means penetration > 0 AND a compressive (never pulling) force; with
  c_b > 0 the buffer releases when that force falls to 0 (possibly before the penetration
  does); ``end_stop_contact`` is +1 at the forward stop, −1 at the rear one;
- ``suspension.locked``: z0 ≡ 0 and all suspension forces are reported as 0 (the lock carries
  the load; ``stuck`` is False).

Outputs (per input sample, at the sample instants): absolute accelerations
``seat_frame_accel = z̈0 + a_f``, ``lower_body_accel = z̈1 + a_f``,
``upper_body_accel = z̈1 + L θ̈ + a_f`` (upper-body centre of gravity), travel z0 and its
velocity, the four suspension forces above, ``seat_pan_force = −(K1 φ(d) + C1 ḋ)`` and
``backrest_force = −(K3' d + C3' ḋ)`` (force of the seat on the body, + forward), ``stuck``
and ``end_stop_contact``.

Numerical method
----------------
Floor acceleration is a first-order hold: linear between consecutive samples (the state carries
the previous sample, so feeding a record in chunks of any size gives bit-identical output). A
numba kernel integrates each sample interval with classical RK4 in ``ceil(1 ms · fs)``
sub-steps (h ≤ 1 ms). Each mode (stuck / slipping forward / backward, end-stop contact) is
smooth; a mode's guard functions are checked at the end and (on the step's cubic Hermite
interpolant) at the middle of every (sub-)step, so that a grazing excursion shorter than a step
is not missed; when one has crossed, its zero is located on the interpolant by bisection (to
~1e-16 of a sample), the step is re-integrated from its start to the event, the mode is
switched and the rest of the step is integrated in the new mode. Energies are quadrature
states of the same RK4 scheme, so the balance closes to the integration error (~1e-8
relative on a 60 s ride record).

The kernel is compiled by numba on first use and cached on disk (``cache=True``: about 10 s
once per checkout, then well under a second per process); :func:`warm_up` (called by the first
:class:`TwinStepper`, by the twin node at start-up and by ``make setup``, see
``python -m seat_twin.model.stepper``) loads it so the first :meth:`TwinStepper.step` of a
live node is fast.

Energy bookkeeping (``TwinStepper.energy``, cumulative J since reset) in the floor frame:
``input_work`` = ∫ −a_f (M0 ż0 + inertialᵀ ẏ) dt (work of the floor's inertial forces);
dissipated ``damper`` (∫ Cs(1 ± a) ż0²), ``friction`` (∫ F_f |ż0|), ``end_stop`` (buffer
damping, plus the elastic energy of a buffer that releases before the penetration is gone),
``body_damping`` (C1, C3, C2); ``stored`` = relative kinetic + springs (Ks, K1 φ, K3, K_rot) +
buffers ½ k_b penetration²; ``parameter_work`` = jumps of the stored energy caused by
:meth:`TwinStepper.set_params`. Balance: input_work + parameter_work = damper + friction +
end_stop + body_damping + stored (``residual`` is the difference).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

import numpy as np
from numba import njit

from seat_twin.errors import ParameterError, SignalError
from seat_twin.model.params import TwinParams
from seat_twin.model.structure import body_structure, integration_modes

FS_MIN_HZ = 200.0
FS_MAX_HZ = 5000.0
MAX_SUBSTEP_S = 1e-3   # RK4 sub-step bound [s]
_MAX_EVENTS = 16       # mode switches handled inside one sub-step (more: accepted as is)
_BISECT_ITERS = 56     # bisection halvings of a (sub-)step when locating an event

# --- flat parameter vector P (float64) -----------------------------------------------------
(_M0, _KS, _CS, _ASYM, _FF, _STROKE, _KB, _CB, _LOCKED, _ESON,
 _K1, _K3, _CC, _C1, _C3, _SOFT, _KROT, _CROT, _L,
 _TB00, _TB01, _TB10, _TB11,
 _MI00, _MI01, _MI10, _MI11,
 _IN0, _IN1,
 _MB00, _MB01, _MB10, _MB11) = range(33)
_NP = 33

# --- persistent state vector S (float64) ---------------------------------------------------
# S[0:11] = integrated state x: z0, ż0, y0, y1, ẏ0, ẏ1, then the cumulative energies
_NX = 11
_X_EIN, _X_EDAMP, _X_EFRIC, _X_EES, _X_EBODY = 6, 7, 8, 9, 10
_S_APREV, _S_STARTED, _S_STUCK, _S_SIGN, _S_ES, _S_RECHECK, _S_PWORK = 11, 12, 13, 14, 15, 16, 17
_NS = 18

# --- output rows ---------------------------------------------------------------------------
_OUT_FIELDS = ('seat_frame_accel', 'lower_body_accel', 'upper_body_accel', 'travel',
               'travel_velocity', 'spring_force', 'damper_force', 'friction_force',
               'end_stop_force', 'seat_pan_force', 'backrest_force')
_NOUT = len(_OUT_FIELDS)


# =========================================================================================
# numba kernel
# =========================================================================================
# Every kernel function works on ONE flat float64 workspace ``W`` addressed by offsets (no
# array views are created in the loop: views cost reference-count updates in numba).
_OX, _OK1, _OK2, _OK3, _OK4, _OXT, _OX1, _OF1, _OXI = (k * _NX for k in range(9))
_OG = 9 * _NX          # guards of the step end (3)
_OG2 = _OG + 3         # guards during bisection (3)
_NWORK = _OG2 + 3


@njit(cache=True, inline='always')
def _af(th, a0, a1):
    """Floor acceleration [m/s²] at fraction ``th`` ∈ [0, 1] of the sample interval (FOH)."""
    if th == 0.0:
        return a0
    if th == 1.0:
        return a1
    return a0 + (a1 - a0) * th


@njit(cache=True, inline='always')
def _connector(W, o, P):
    """Body kinematics and connector tension of state W[o:o+6]: (G, d, ḋ, φ(d), θ, θ̇)."""
    y0 = W[o + 2]
    y1 = W[o + 3]
    w0 = W[o + 4]
    w1 = W[o + 5]
    z1 = P[_TB00] * y0 + P[_TB01] * y1
    th = P[_TB10] * y0 + P[_TB11] * y1
    z1d = P[_TB00] * w0 + P[_TB01] * w1
    thd = P[_TB10] * w0 + P[_TB11] * w1
    d = z1 - W[o]
    dd = z1d - W[o + 1]
    phi = d
    soft = P[_SOFT]
    if soft > 0.0:
        phi = d / math.sqrt(1.0 + soft * d * d)
    g = P[_K1] * phi + P[_K3] * d + P[_CC] * dd
    return g, d, dd, phi, th, thd


@njit(cache=True, inline='always')
def _holding(W, o, af, P, es):
    """Return D [N], the net force on the mobile part other than friction, at ż0 = 0.

    W[o+1] must be 0 for the connector damping to be the stuck one.
    """
    g = _connector(W, o, P)[0]
    z0 = W[o]
    dh = g - P[_M0] * af - P[_KS] * z0
    if es != 0:
        dh -= P[_KB] * (z0 - es * P[_STROKE])
    return dh


@njit(cache=True, inline='always')
def _rhs(W, o, af, P, stuck, s, es, do):
    """Write d/dt of the augmented state W[o:o+11] into W[do:do+11].

    The augmented state is motion + energy quadratures; mode (stuck, s, es), floor
    acceleration af.
    """
    g, d, dd, phi, th, thd = _connector(W, o, P)
    w0 = W[o + 4]
    w1 = W[o + 5]
    qt = -P[_KROT] * th - P[_CROT] * thd
    i0 = P[_IN0]
    i1 = P[_IN1]
    # Tbᵀ Q − inertial a_f, Q = [−G, −K_rot θ − C2 θ̇]
    g0 = -P[_TB00] * g + P[_TB10] * qt - i0 * af
    g1 = -P[_TB01] * g + P[_TB11] * qt - i1 * af
    W[do + 2] = w0
    W[do + 3] = w1
    W[do + 4] = P[_MI00] * g0 + P[_MI01] * g1
    W[do + 5] = P[_MI10] * g0 + P[_MI11] * g1
    pin = -af * (i0 * w0 + i1 * w1)
    pbody = P[_CC] * dd * dd + P[_CROT] * thd * thd
    if stuck != 0 or P[_LOCKED] != 0.0:
        W[do] = 0.0
        W[do + 1] = 0.0
        pd = 0.0
        pf = 0.0
        pe = 0.0
    else:
        z0 = W[o]
        v0 = W[o + 1]
        m0 = P[_M0]
        cd = P[_CS] * (1.0 + P[_ASYM] * s)
        ff = P[_FF]
        f = g - P[_KS] * z0 - cd * v0 - ff * s
        pe = 0.0
        if es != 0:
            f -= P[_KB] * (z0 - es * P[_STROKE]) + P[_CB] * v0
            pe = P[_CB] * v0 * v0
        elif P[_ESON] != 0.0:
            # buffer penetrated but not pushing (released): its elastic energy drains away
            pen = z0 - P[_STROKE]
            if pen > 0.0:
                pe = -P[_KB] * pen * v0
            pen = -P[_STROKE] - z0
            if pen > 0.0:
                pe = P[_KB] * pen * v0
        W[do] = v0
        W[do + 1] = f / m0 - af
        pin -= af * m0 * v0
        pd = cd * v0 * v0
        pf = ff * s * v0
    W[do + _X_EIN] = pin
    W[do + _X_EDAMP] = pd
    W[do + _X_EFRIC] = pf
    W[do + _X_EES] = pe
    W[do + _X_EBODY] = pbody


@njit(cache=True, inline='always')
def _events(W, o, af, P, stuck, s, es, og):
    """Guard functions of the mode at state W[o:]; W[og+k] > 0 means guard k has crossed.

    k = 0: stuck -> |D| − F_f (breakaway); slipping -> −s ż0 (velocity reversal).
    k = 1, 2: forward / rear end stop; out of contact -> min(penetration, buffer force),
    in contact -> −buffer force (release).
    """
    W[og + 1] = -1.0
    W[og + 2] = -1.0
    if stuck != 0:
        W[og] = abs(_holding(W, o, af, P, es)) - P[_FF]
        return
    z0 = W[o]
    v0 = W[o + 1]
    W[og] = -s * v0
    if P[_ESON] == 0.0:
        return
    kb = P[_KB]
    cb = P[_CB]
    st = P[_STROKE]
    if es == 0:
        pen = z0 - st
        W[og + 1] = min(pen, kb * pen + cb * v0)
        pen = -st - z0
        W[og + 2] = min(pen, kb * pen - cb * v0)
    elif es > 0:
        W[og + 1] = -(kb * (z0 - st) + cb * v0)
    else:
        W[og + 2] = -(kb * (-st - z0) - cb * v0)


@njit(cache=True)
def _switch(k, W, af, P, stuck, s, es):
    """Return the new mode after guard ``k`` crossed at the state W[_OX:] (may zero ż0)."""
    if k == 0:
        if stuck != 0:                       # breakaway, in the direction of D
            dh = _holding(W, _OX, af, P, es)
            return 0, (1 if dh >= 0.0 else -1), es
        W[_OX + 1] = 0.0                     # ż0 crossed 0: stick or reverse
        dh = _holding(W, _OX, af, P, es)
        ff = P[_FF]
        if ff > 0.0 and abs(dh) <= ff:
            return 1, s, es
        if dh > 0.0:
            return 0, 1, es
        if dh < 0.0:
            return 0, -1, es
        return 0, -s, es
    if k == 1:
        return stuck, s, (1 if es == 0 else 0)
    return stuck, s, (-1 if es == 0 else 0)


@njit(cache=True)
def _settle(W, af, P):
    """Mode consistent with the state W[_OX:] at the start or after a parameter change."""
    if P[_LOCKED] != 0.0:
        W[_OX] = 0.0
        W[_OX + 1] = 0.0
        return 0, 1, 0
    es = 0
    z0 = W[_OX]
    v0 = W[_OX + 1]
    if P[_ESON] != 0.0:
        kb = P[_KB]
        cb = P[_CB]
        st = P[_STROKE]
        pen = z0 - st
        if pen > 0.0 and kb * pen + cb * v0 > 0.0:
            es = 1
        pen = -st - z0
        if pen > 0.0 and kb * pen - cb * v0 > 0.0:
            es = -1
    if v0 != 0.0:
        return 0, (1 if v0 > 0.0 else -1), es
    dh = _holding(W, _OX, af, P, es)
    ff = P[_FF]
    if ff > 0.0 and abs(dh) <= ff:
        return 1, 1, es
    return 0, (1 if dh >= 0.0 else -1), es


@njit(cache=True)
def _rk4(W, th0, th1, a0, a1, T, P, stuck, s, es):
    """Take one classical RK4 step of W[_OX:] into W[_OX1:].

    The step goes from fraction th0 to th1 of the sample interval; W[_OK1:] holds the slope at
    its start.
    """
    h = (th1 - th0) * T
    afm = _af(0.5 * (th0 + th1), a0, a1)
    afe = _af(th1, a0, a1)
    hh = 0.5 * h
    for j in range(_NX):
        W[_OXT + j] = W[_OX + j] + hh * W[_OK1 + j]
    _rhs(W, _OXT, afm, P, stuck, s, es, _OK2)
    for j in range(_NX):
        W[_OXT + j] = W[_OX + j] + hh * W[_OK2 + j]
    _rhs(W, _OXT, afm, P, stuck, s, es, _OK3)
    for j in range(_NX):
        W[_OXT + j] = W[_OX + j] + h * W[_OK3 + j]
    _rhs(W, _OXT, afe, P, stuck, s, es, _OK4)
    h6 = h / 6.0
    for j in range(_NX):
        W[_OX1 + j] = W[_OX + j] + h6 * (W[_OK1 + j] + 2.0 * (W[_OK2 + j] + W[_OK3 + j])
                                         + W[_OK4 + j])


@njit(cache=True, inline='always')
def _interp(W, th0, th1, th, T):
    """Write the cubic Hermite interpolant of the last step, at fraction th, to W[_OXI:_OXI+6].

    th is a fraction of the sample interval (length T); the step th0 -> th1 goes from W[_OX:]
    to W[_OX1:] with slopes W[_OK1:], W[_OF1:].
    """
    h = (th1 - th0) * T
    t = (th - th0) / (th1 - th0)
    t1 = 1.0 - t
    h00 = (1.0 + 2.0 * t) * t1 * t1
    h10 = t * t1 * t1 * h
    h01 = t * t * (3.0 - 2.0 * t)
    h11 = -t * t * t1 * h
    for j in range(6):
        W[_OXI + j] = (h00 * W[_OX + j] + h10 * W[_OK1 + j] + h01 * W[_OX1 + j]
                       + h11 * W[_OF1 + j])


@njit(cache=True)
def _locate(k, W, th0, th1, th_hi, a0, a1, T, P, stuck, s, es):
    """Return the fraction of the interval just after guard k's zero in [th0, th_hi].

    Bisection (guard ≤ 0 at th0, > 0 at th_hi) on the cubic Hermite interpolant of the step
    th0 -> th1.
    """
    lo = th0
    hi = th_hi
    for _ in range(_BISECT_ITERS):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        _interp(W, th0, th1, mid, T)
        _events(W, _OXI, _af(mid, a0, a1), P, stuck, s, es, _OG2)
        if W[_OG2 + k] > 0.0:
            hi = mid
        else:
            lo = mid
    return hi


@njit(cache=True)
def _interval(W, a0, a1, T, nsub, P, stuck, s, es, k1_valid):
    """Integrate W[_OX:] over one sample interval (floor accel a0 -> a1), with events.

    Guards are checked at the end and, on the Hermite interpolant, at the middle of every
    step (so that an excursion shorter than a step, e.g. a grazing breakaway, is not missed).
    Returns the mode and whether W[_OK1:] holds the slope at the final state.
    """
    locked = P[_LOCKED] != 0.0
    for j in range(nsub):
        th = j / nsub
        th_end = (j + 1) / nsub
        count = 0
        while th < th_end:
            if not k1_valid:
                _rhs(W, _OX, _af(th, a0, a1), P, stuck, s, es, _OK1)
            k1_valid = False
            _rk4(W, th, th_end, a0, a1, T, P, stuck, s, es)
            afe = _af(th_end, a0, a1)
            if locked or count >= _MAX_EVENTS:
                for i in range(_NX):
                    W[_OX + i] = W[_OX1 + i]
                break
            _rhs(W, _OX1, afe, P, stuck, s, es, _OF1)
            _events(W, _OX1, afe, P, stuck, s, es, _OG)
            th_mid = 0.5 * (th + th_end)
            # Hermite midpoint; slipping, the guards depend on (z0, ż0) only
            h8 = 0.125 * (th_end - th) * T
            for i in range(2 if stuck == 0 else 6):
                W[_OXI + i] = (0.5 * (W[_OX + i] + W[_OX1 + i])
                               + h8 * (W[_OK1 + i] - W[_OF1 + i]))
            _events(W, _OXI, _af(th_mid, a0, a1), P, stuck, s, es, _OG2)
            g_mid0 = W[_OG2]
            g_mid1 = W[_OG2 + 1]
            g_mid2 = W[_OG2 + 2]
            if (W[_OG] <= 0.0 and W[_OG + 1] <= 0.0 and W[_OG + 2] <= 0.0
                    and g_mid0 <= 0.0 and g_mid1 <= 0.0 and g_mid2 <= 0.0):
                for i in range(_NX):
                    W[_OX + i] = W[_OX1 + i]
                    W[_OK1 + i] = W[_OF1 + i]     # FSAL: slope at the new state
                k1_valid = True
                break
            best = th_end
            which = -1
            for k in range(3):
                gm = g_mid0 if k == 0 else (g_mid1 if k == 1 else g_mid2)
                if gm > 0.0:
                    hi = th_mid
                elif W[_OG + k] > 0.0:
                    hi = th_end
                else:
                    continue
                tk = _locate(k, W, th, th_end, hi, a0, a1, T, P, stuck, s, es)
                if which < 0 or tk < best:
                    best = tk
                    which = k
            if best < th_end:
                # re-integrate from the step start to the event
                _rk4(W, th, best, a0, a1, T, P, stuck, s, es)
            for i in range(_NX):
                W[_OX + i] = W[_OX1 + i]
            th = best
            stuck, s, es = _switch(which, W, _af(th, a0, a1), P, stuck, s, es)
            count += 1
    return stuck, s, es, k1_valid


@njit(cache=True)
def _output(W, af, P, stuck, s, es, out, stuck_out, es_out, i, k1_valid):
    """Write the outputs of sample i from the state W[_OX:].

    W[_OK1:] holds (if k1_valid) or receives its slope, which is also the first k1 of the next
    interval.
    """
    if not k1_valid:
        _rhs(W, _OX, af, P, stuck, s, es, _OK1)
    g, d, dd, phi, th, thd = _connector(W, _OX, P)
    z1dd = P[_TB00] * W[_OK1 + 4] + P[_TB01] * W[_OK1 + 5]
    thdd = P[_TB10] * W[_OK1 + 4] + P[_TB11] * W[_OK1 + 5]
    z0 = W[_OX]
    v0 = W[_OX + 1]
    out[0, i] = W[_OK1 + 1] + af
    out[1, i] = z1dd + af
    out[2, i] = z1dd + P[_L] * thdd + af
    out[3, i] = z0
    out[4, i] = v0
    if P[_LOCKED] != 0.0:
        out[5, i] = 0.0
        out[6, i] = 0.0
        out[7, i] = 0.0
        out[8, i] = 0.0
    else:
        out[5, i] = -P[_KS] * z0
        fes = 0.0
        if es != 0:
            fes = -(P[_KB] * (z0 - es * P[_STROKE]) + P[_CB] * v0)
        out[8, i] = fes
        if stuck != 0:
            out[6, i] = 0.0
            out[7, i] = -(g - P[_M0] * af - P[_KS] * z0 + fes)
        else:
            out[6, i] = -P[_CS] * (1.0 + P[_ASYM] * s) * v0
            out[7, i] = -P[_FF] * s
    out[9, i] = -(P[_K1] * phi + P[_C1] * dd)
    out[10, i] = -(P[_K3] * d + P[_C3] * dd)
    stuck_out[i] = stuck != 0
    es_out[i] = es


@njit(cache=True, nogil=True)
def _run(a, P, S, W, out, stuck_out, es_out, nsub, T):
    """Advance the stepper over samples ``a``.

    Returns -1, or the index of the first non-finite sample (state untouched). It touches
    only its array arguments, so it releases the GIL: independent steppers (the gap
    diagnosis's candidate fits) run on several cores from threads, and a live node's other
    callbacks are not held up while it integrates.
    """
    n = a.shape[0]
    for i in range(n):
        if not math.isfinite(a[i]):
            return i
    for j in range(_NX):
        W[_OX + j] = S[j]
    a_prev = S[_S_APREV]
    started = S[_S_STARTED] != 0.0
    stuck = int(S[_S_STUCK])
    s = int(S[_S_SIGN])
    es = int(S[_S_ES])
    recheck = S[_S_RECHECK] != 0.0
    k1_valid = False
    for i in range(n):
        ak = a[i]
        if not started:
            started = True
            recheck = False
            k1_valid = False
            stuck, s, es = _settle(W, ak, P)
        else:
            if recheck:
                recheck = False
                k1_valid = False
                stuck, s, es = _settle(W, a_prev, P)
            stuck, s, es, k1_valid = _interval(W, a_prev, ak, T, nsub, P, stuck, s, es,
                                               k1_valid)
        _output(W, ak, P, stuck, s, es, out, stuck_out, es_out, i, k1_valid)
        k1_valid = True     # W[_OK1:] = slope at (state, ak): the next interval's first k1
        a_prev = ak
    for j in range(_NX):
        S[j] = W[_OX + j]
    S[_S_APREV] = a_prev
    S[_S_STARTED] = 1.0 if started else 0.0
    S[_S_STUCK] = stuck
    S[_S_SIGN] = s
    S[_S_ES] = es
    S[_S_RECHECK] = 1.0 if recheck else 0.0
    return -1


@njit(cache=True)
def _stored(x, P):
    """Return the stored energy [J] of state x[0:6]: relative kinetic + springs + buffers."""
    g, d, dd, phi, th, thd = _connector(x, 0, P)
    z0 = x[0]
    v0 = x[1]
    w0 = x[4]
    w1 = x[5]
    e = 0.5 * P[_M0] * v0 * v0
    e += 0.5 * (w0 * (P[_MB00] * w0 + P[_MB01] * w1) + w1 * (P[_MB10] * w0 + P[_MB11] * w1))
    soft = P[_SOFT]
    if soft > 0.0:
        e += P[_K1] * d * d / (1.0 + math.sqrt(1.0 + soft * d * d))   # ∫ φ = (√(1+sd²)−1)/s
    else:
        e += 0.5 * P[_K1] * d * d
    e += 0.5 * P[_K3] * d * d + 0.5 * P[_KROT] * th * th + 0.5 * P[_KS] * z0 * z0
    if P[_ESON] != 0.0:
        pen = z0 - P[_STROKE]
        if pen > 0.0:
            e += 0.5 * P[_KB] * pen * pen
        pen = -P[_STROKE] - z0
        if pen > 0.0:
            e += 0.5 * P[_KB] * pen * pen
    return e


# =========================================================================================
# Python interface
# =========================================================================================
@dataclass(slots=True)
class StepOutput:
    """Per-sample outputs of :class:`TwinStepper`.

    (N,) float64 arrays unless noted; SI, + forward. Arrays are fresh per call (views into one
    block), safe to keep.

    Attributes
    ----------
    seat_frame_accel, lower_body_accel, upper_body_accel : numpy.ndarray
        Absolute accelerations [m/s²] of the suspension's mobile part, the lower body and the
        upper-body centre of gravity.
    travel : numpy.ndarray
        z0, suspension travel relative to the floor [m].
    travel_velocity : numpy.ndarray
        ż0 [m/s].
    spring_force, damper_force, friction_force, end_stop_force : numpy.ndarray
        Forces on the mobile part [N].
    seat_pan_force, backrest_force : numpy.ndarray
        Force of the seat pan / backrest on the body [N].
    stuck : numpy.ndarray of bool, shape (N,)
        Slide stuck by friction.
    end_stop_contact : numpy.ndarray of int8, shape (N,)
        +1 forward stop, −1 rear stop, 0 none.
    """

    seat_frame_accel: np.ndarray
    lower_body_accel: np.ndarray
    upper_body_accel: np.ndarray
    travel: np.ndarray
    travel_velocity: np.ndarray
    spring_force: np.ndarray
    damper_force: np.ndarray
    friction_force: np.ndarray
    end_stop_force: np.ndarray
    seat_pan_force: np.ndarray
    backrest_force: np.ndarray
    stuck: np.ndarray
    end_stop_contact: np.ndarray

    def __len__(self) -> int:
        return self.seat_frame_accel.shape[0]

    def as_dict(self) -> dict[str, np.ndarray]:
        """``{field name: array}`` in declaration order."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @property
    def seat_total_force(self) -> np.ndarray:
        """Total force of the seat (pan + backrest) on the body [N]."""
        return self.seat_pan_force + self.backrest_force

    @classmethod
    def concatenate(cls, parts) -> 'StepOutput':
        """Join consecutive outputs (e.g. of chunked ``step`` calls) into one."""
        parts = list(parts)
        if not parts:
            return _empty_output()
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                      for f in fields(cls)})


def _empty_output() -> StepOutput:
    out = np.empty((_NOUT, 0))
    return StepOutput(*out, np.empty(0, np.bool_), np.empty(0, np.int8))


def _check_fs(fs_hz: Any) -> float:
    try:
        fs = float(fs_hz)
    except (TypeError, ValueError):
        raise ParameterError(f'fs_hz must be a number of Hz in [{FS_MIN_HZ:g}, {FS_MAX_HZ:g}], '
                             f'got {fs_hz!r}') from None
    if not math.isfinite(fs) or not FS_MIN_HZ <= fs <= FS_MAX_HZ:
        raise ParameterError(f'fs_hz = {fs_hz!r}: the stepper needs a finite sample rate in '
                             f'[{FS_MIN_HZ:g}, {FS_MAX_HZ:g}] Hz (resample the record)')
    return fs


def _as_params(params: Any) -> TwinParams:
    if isinstance(params, TwinParams):
        return params
    if isinstance(params, Mapping):
        return TwinParams.from_flat(params)
    raise ParameterError(f'params must be a TwinParams or a mapping of flat parameter names, '
                         f'got {type(params).__name__}')


def _pack(p: TwinParams) -> np.ndarray:
    """Flat float64 parameter vector of the kernel (body sub-model from structure.py)."""
    b = body_structure(p)
    P = np.zeros(_NP)
    P[_M0] = p.seat_mass
    P[_KS] = p.suspension_stiffness
    P[_CS] = p.suspension_damping
    P[_ASYM] = p.suspension_damping_asymmetry
    P[_FF] = p.friction_force
    P[_STROKE] = p.suspension_stroke
    P[_KB] = p.suspension_end_stop_stiffness
    P[_CB] = p.suspension_end_stop_damping
    P[_LOCKED] = 1.0 if p.suspension_locked else 0.0
    P[_ESON] = 1.0 if (P[_KB] > 0.0 or P[_CB] > 0.0) else 0.0
    P[_K1], P[_K3], P[_CC], P[_C1], P[_C3] = b.k1, b.k3, b.c_conn, b.c1, b.c3
    P[_SOFT], P[_KROT], P[_CROT], P[_L] = b.softening, b.k_rot, b.c_rot, b.cg_height
    tb = np.zeros((2, 2))
    tb[:, :b.n] = b.Tb
    mi = np.zeros((2, 2))
    mi[:b.n, :b.n] = b.Mb_inv
    mb = np.zeros((2, 2))
    mb[:b.n, :b.n] = b.Mb
    P[_TB00:_TB11 + 1] = tb.ravel()
    P[_MI00:_MI11 + 1] = mi.ravel()
    P[_IN0:_IN0 + b.n] = b.inertial
    P[_MB00:_MB11 + 1] = mb.ravel()
    return P


def _tb(P: np.ndarray) -> np.ndarray:
    return P[_TB00:_TB11 + 1].reshape(2, 2)


class TwinStepper:
    """Stateful nonlinear man/seat model fed floor acceleration at a fixed sample rate.

    Parameters
    ----------
    params : TwinParams, or a mapping of flat parameter names validated here (a complete
        set: names left out take their defaults; use ``TwinParams.replace`` to change a few).
    fs_hz : sample rate of the floor acceleration [Hz], finite, in [200, 5000].

    Attributes
    ----------
    params : the current parameters; fs_hz : sample rate [Hz];
    n_samples : number of samples stepped since construction / :meth:`reset`.

    The model starts at rest (all displacements and velocities 0 relative to the floor). Output
    sample k is the state at the instant of input sample k; the first sample is the initial
    state under a_f[0]; between samples the floor acceleration is linear.

    Raises
    ------
    ParameterError : bad ``params`` (names the parameter) or ``fs_hz``, or a parameter set
        the RK4 sub-steps cannot integrate stably at ``fs_hz`` (:func:`check_integrable`).
    """

    def __init__(self, params: TwinParams, fs_hz: float):
        self.fs_hz = _check_fs(fs_hz)
        self._T = 1.0 / self.fs_hz
        self._nsub = substeps(self.fs_hz)
        self._S = np.zeros(_NS)
        self._W = np.zeros(_NWORK)
        self.n_samples = 0
        self.params = _as_params(params)
        check_integrable(self.params, self.fs_hz)
        self._P = _pack(self.params)
        self.reset()
        warm_up()

    # --------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to rest (zero state, zero energies, ``n_samples`` = 0); parameters kept."""
        self._S[:] = 0.0
        self._S[_S_SIGN] = 1.0
        self.n_samples = 0

    def set_params(self, params: TwinParams) -> None:
        """Use ``params`` from the next sample on (the interval ending at it), keeping the state.

        A posture change maps the body state to the new constraint (least squares on
        [z1, θ]); locking sets z0 = ż0 = 0. The resulting jump of stored energy is booked as
        ``parameter_work``. Invalid parameters, or parameters the stepper cannot integrate
        stably at its sample rate (:func:`check_integrable`), raise :class:`ParameterError`
        and leave the stepper unchanged.
        """
        new = _as_params(params)
        check_integrable(new, self.fs_hz)
        P_new = _pack(new)
        S = self._S
        x = S[:_NX].copy()
        e_old = _stored(x, self._P)
        tb_old, tb_new = _tb(self._P), _tb(P_new)
        if not np.array_equal(tb_old, tb_new):
            for off in (2, 4):  # displacements, then velocities
                full = tb_old @ x[off:off + 2]
                x[off:off + 2] = np.linalg.lstsq(tb_new, full, rcond=None)[0]
        if P_new[_LOCKED] != 0.0:
            x[0] = x[1] = 0.0
        S[:_NX] = x
        S[_S_PWORK] += _stored(x, P_new) - e_old
        S[_S_RECHECK] = 1.0
        self.params = new
        self._P = P_new

    def set_rate(self, fs_hz: float) -> None:
        """Integrate at ``fs_hz`` from the next sample on (the interval ending at it).

        The state is kept; only the sample interval and its RK4 sub-steps change (a refined
        estimate of the sample rate, :mod:`seat_twin.bags.rate`).

        Parameters
        ----------
        fs_hz : float
            New sample rate [Hz], finite, in [200, 5000].

        Raises
        ------
        ParameterError
            A bad rate, or one at which the parameters are not integrable
            (:func:`check_integrable`); the stepper is left unchanged.
        """
        fs = _check_fs(fs_hz)
        if fs == self.fs_hz:
            return
        check_integrable(self.params, fs)
        self.fs_hz = fs
        self._T = 1.0 / fs
        self._nsub = substeps(fs)

    def step(self, floor_accel_x) -> StepOutput:
        """Advance over a chunk of floor acceleration samples [m/s², + forward].

        ``floor_accel_x``: scalar or 1-D array-like of any length (0 allowed). Returns the
        outputs at those samples. Chunked calls give exactly the result of one call.

        Raises :class:`SignalError` naming the sample index if a sample is not finite (the
        state is then unchanged).
        """
        a = np.asarray(floor_accel_x, dtype=np.float64)
        if a.ndim != 1:
            if a.ndim == 0:
                a = a.reshape(1)
            else:
                raise SignalError(f'floor_accel_x must be a scalar or a 1-D array of samples, '
                                  f'got shape {a.shape}')
        if not a.flags.c_contiguous:
            a = np.ascontiguousarray(a)
        n = a.shape[0]
        out = np.empty((_NOUT, n))
        st = np.empty(n, np.bool_)
        es = np.empty(n, np.int8)
        bad = _run(a, self._P, self._S, self._W, out, st, es, self._nsub, self._T)
        if bad >= 0:
            raise SignalError(f'floor_accel_x sample {self.n_samples + bad} (index {bad} of '
                              f'this chunk) is {a[bad]!r}: the stepper needs finite floor '
                              f'acceleration [m/s^2]; drop or fill non-finite samples first')
        self.n_samples += n
        return StepOutput(out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7],
                          out[8], out[9], out[10], st, es)

    # --------------------------------------------------------------------------------------
    @property
    def energy(self) -> dict[str, float]:
        """Cumulative energies [J] since reset (see the module docstring)."""
        S = self._S
        stored = float(_stored(S[:_NX].copy(), self._P))
        e = {'input_work': float(S[_X_EIN]), 'damper': float(S[_X_EDAMP]),
             'friction': float(S[_X_EFRIC]), 'end_stop': float(S[_X_EES]),
             'body_damping': float(S[_X_EBODY]), 'stored': stored,
             'parameter_work': float(S[_S_PWORK])}
        e['residual'] = (e['input_work'] + e['parameter_work'] - e['damper'] - e['friction']
                         - e['end_stop'] - e['body_damping'] - e['stored'])
        return e

    @property
    def state(self) -> dict[str, float]:
        """Current state: travel z0 [m], ż0 [m/s], z1 [m], θ [rad], ż1, θ̇, stuck, contact."""
        S = self._S
        tb = _tb(self._P)
        full = tb @ S[2:4]
        fulld = tb @ S[4:6]
        return {'travel': float(S[0]), 'travel_velocity': float(S[1]),
                'lower_body': float(full[0]), 'upper_body_pitch': float(full[1]),
                'lower_body_velocity': float(fulld[0]), 'upper_body_pitch_rate': float(fulld[1]),
                'stuck': bool(S[_S_STUCK]), 'end_stop_contact': int(S[_S_ES])}


_WARM = False


def warm_up() -> bool:
    """Compile (or load from numba's on-disk cache) the kernels once per process.

    Called by the first :class:`TwinStepper`, so a live node pays it at construction, not at
    the first sample; ``make setup`` calls it once so the on-disk cache exists before the
    first ``make demo``. It marks itself done only after the kernels ran: an interrupted or
    failed compilation is tried again by the next call.

    Returns
    -------
    bool
        True if this call compiled or loaded the kernels, False if they were ready already.
    """
    global _WARM
    if _WARM:
        return False
    P = _pack(TwinParams())
    S = np.zeros(_NS)
    S[_S_SIGN] = 1.0
    W = np.zeros(_NWORK)
    a = np.array([0.0, 1.0, -1.0])
    out = np.empty((_NOUT, 3))
    _run(a, P, S, W, out, np.empty(3, np.bool_), np.empty(3, np.int8), 1, 1e-3)
    _stored(S[:_NX].copy(), P)
    _WARM = True
    return True


def simulate(params: TwinParams, floor_accel_x, fs_hz: float) -> StepOutput:
    """Run the nonlinear model from rest over a whole record of floor acceleration.

    Parameters: params (TwinParams or flat mapping); floor_accel_x, (N,) m/s² + forward;
    fs_hz, sample rate [Hz] in [200, 5000]. Returns :class:`StepOutput` (N samples).
    """
    return TwinStepper(params, fs_hz).step(floor_accel_x)


# --- stability of the RK4 sub-steps ---------------------------------------------------------
#: |z| where classical RK4 loses stability on the negative real axis: the real root of
#: 1 + z/2 + z²/6 + z³/24 = 0 (|R(z)| = 1), z = −2.7853
RK4_REAL_AXIS_LIMIT = 2.785293563405282
#: the same on the imaginary axis: |R(iy)|² = 1 − y⁶/72 + y⁸/576 = 1 at y = 2√2
RK4_IMAGINARY_AXIS_LIMIT = 2.0 * math.sqrt(2.0)


def substeps(fs_hz: float) -> int:
    """Count the RK4 sub-steps per sample interval: ``ceil(1/(fs · 1 ms))`` (h ≤ 1 ms).

    Parameters
    ----------
    fs_hz : float
        Sample rate [Hz].

    Returns
    -------
    int
        Sub-steps per sample; the sub-step is ``h = 1 / (fs_hz · substeps(fs_hz))`` s.
    """
    return max(1, int(math.ceil(1.0 / (float(fs_hz) * MAX_SUBSTEP_S) - 1e-9)))


def rk4_amplification(z):
    """Amplification factor R(z) of one classical RK4 step on ẋ = λx, z = λh.

    Parameters
    ----------
    z : complex or ndarray
        λh (eigenvalue [1/s] times step [s]).

    Returns
    -------
    complex or ndarray
        ``1 + z + z²/2 + z³/6 + z⁴/24``; the step is stable for the mode when ``|R| ≤ 1``.
    """
    return 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))


@functools.lru_cache(maxsize=512)
def _worst_mode(params: TwinParams, h: float):
    """(amplification, mode, λ) of the least stable eigenvalue over the stepper's modes.

    Cached: fits simulate the same parameter set on several chunks of a record.
    """
    worst = (-1.0, '', 0j)
    for mode, A in integration_modes(params):
        lam = np.linalg.eigvals(A)
        amp = np.abs(rk4_amplification(lam * h))
        k = int(np.argmax(amp))
        if amp[k] > worst[0]:
            worst = (float(amp[k]), mode, complex(lam[k]))
    return worst


def _largest_stable_step(params: TwinParams, h_hi: float) -> float:
    """Largest sub-step [s] below ``h_hi`` at which every mode is stable (bisection)."""
    lams = np.concatenate([np.linalg.eigvals(A) for _m, A in integration_modes(params)])
    lo, hi = 0.0, h_hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if np.max(np.abs(rk4_amplification(lams * mid))) <= 1.0 + _STABILITY_TOL:
            lo = mid
        else:
            hi = mid
    return lo


_STABILITY_TOL = 1e-9   # |R| = 1 exactly for a zero eigenvalue (Ks = 0: the seat floats)


def _remedies(params: TwinParams, h: float, amp0: float) -> list[str]:
    """List the float parameters whose 10 % change most reduces the amplification."""
    from seat_twin.model.params import PARAMETERS

    flat = params.to_flat()
    found = []
    for name, spec in PARAMETERS.items():
        val = flat[name]
        if spec.kind is not float or val == 0.0:
            continue
        best = None
        for factor, verb in ((1.1, 'raise'), (1.0 / 1.1, 'lower')):
            try:
                q = params.replace(**{name: val * factor})
            except ParameterError:
                continue
            amp = _worst_mode(q, h)[0]
            if amp < amp0 * (1.0 - 1e-6) and (best is None or amp < best[0]):
                best = (amp, verb)
        if best is not None:
            found.append((math.log(best[0] / amp0), f'{best[1]} {name} ({val:g} {spec.unit})'))
    found.sort()
    return [text for _gain, text in found[:3]]


def check_integrable(params: TwinParams, fs_hz: float | None = None) -> float:
    """Check that the stepper's RK4 sub-steps integrate ``params`` stably at ``fs_hz``.

    Parameters
    ----------
    params : TwinParams, or a mapping of flat parameter names
        The parameter set.
    fs_hz : float, optional
        Sample rate [Hz] in use. ``None`` (rate not known yet): the largest sub-step the
        stepper ever takes, 1 ms, so a set that passes is integrable at every rate.

    Returns
    -------
    float
        The largest amplification ``|R(λh)|`` per sub-step over the eigenvalues of every mode
        (≤ 1).

    Raises
    ------
    ParameterError
        When some mode has ``|R(λh)| > 1``: the model would blow up within a few hundred
        sub-steps. The message names the mode, its eigenvalue, the sub-step, the parameters
        whose change helps most (e.g. "raise seat.mass") and the sample rate that would
        make the set integrable, when there is one.

    Notes
    -----
    Each sample interval is integrated with classical RK4 in :func:`substeps` sub-steps of
    ``h = 1/(fs · substeps)`` ≤ 1 ms. In every smooth mode of the model (slide moving, with
    each damper side; end-stop contact, whose buffer stiffness and damping add to the
    suspension's; slide stuck or suspension locked) the linearised system
    ``ẋ = A x`` (:func:`seat_twin.model.structure.integration_modes`) is integrated stably
    only if every eigenvalue λ of A has ``|R(λh)| ≤ 1``, with R the RK4 stability polynomial
    (:func:`rk4_amplification`): ``|λh| ≤ 2.785`` on the negative real axis (an overdamped
    mode, e.g. a light seat mass on the damper: λ ≈ −(Cs + C1)/M0), ``≤ 2.83`` on the
    imaginary axis (an undamped one: λ = ±iω). Nonlinear terms (friction, softening) do not
    raise the stiffness above this linearisation.
    """
    p = _as_params(params)
    if fs_hz is None:
        h = MAX_SUBSTEP_S
        at = f'with its largest sub-step h = {h * 1e3:g} ms (the sample rate is not known yet)'
        fs = None
    else:
        fs = _check_fs(fs_hz)
        h = 1.0 / (fs * substeps(fs))
        at = f'at {fs:.6g} Hz (RK4 sub-steps of h = {h * 1e3:.4g} ms)'
    amp, mode, lam = _worst_mode(p, h)
    if amp <= 1.0 + _STABILITY_TOL:
        return amp
    z = lam * h
    kind = 'overdamped' if abs(lam.imag) < 1e-9 * abs(lam) else \
        f'{abs(lam) / (2.0 * math.pi):.4g} Hz, damping ratio {-lam.real / abs(lam):.3g}'
    fixes = _remedies(p, h, amp)
    h_ok = _largest_stable_step(p, h)
    rate = ''
    fs_ok = math.inf
    if h_ok > 0.0:
        fs_ok = 1.0 / h_ok   # one sub-step per sample above 1 kHz
    if fs_ok <= FS_MAX_HZ:
        rate = f', or a sample rate of at least {math.ceil(fs_ok):d} Hz'
    fix = ('; ' + ' or '.join(fixes) if fixes else '') + rate
    raise ParameterError(
        f'parameter set not integrable {at}: mode "{mode}" has the eigenvalue '
        f'λ = {lam.real:.4g}{lam.imag:+.4g}j 1/s ({kind}), |λh| = {abs(z):.3g}, and RK4 '
        f'amplifies it by |R(λh)| = {amp:.3g} > 1 per sub-step, so the model would blow up '
        f'(RK4 is stable for |λh| <= {RK4_REAL_AXIS_LIMIT:.3f} on the real axis, '
        f'{RK4_IMAGINARY_AXIS_LIMIT:.3f} on the imaginary axis){fix}')


__all__ = ['TwinStepper', 'StepOutput', 'simulate', 'warm_up', 'FS_MIN_HZ', 'FS_MAX_HZ',
           'MAX_SUBSTEP_S', 'substeps', 'rk4_amplification', 'check_integrable',
           'RK4_REAL_AXIS_LIMIT', 'RK4_IMAGINARY_AXIS_LIMIT']


def _main() -> int:
    """``python -m seat_twin.model.stepper``: compile / load the kernels and say how long."""
    import time

    t0 = time.perf_counter()
    compiled = warm_up()
    print(f'seat_twin stepper kernels {"ready" if compiled else "already loaded"} in '
          f'{time.perf_counter() - t0:.1f} s (numba cache beside the package)')
    return 0


if __name__ == '__main__':
    raise SystemExit(_main())
