"""Posture effects: back contact, hands on the steering wheel, feet on the footrest.

Postures are enumerated (the configured one excluded); with the feet on the footrest the
footrest mass is fitted.
"""
from __future__ import annotations

from seat_twin.gap.effects import register
from seat_twin.gap.fitting import Effect, FitContext, Param, clip, fit_scalar
from seat_twin.gap.model import Augmentation

BACK = 'posture.backrest'
HANDS = 'posture.hands_on_wheel'
FEET = 'posture.feet_on_footrest'
FOOT_MASS = 'posture.footrest_mass'


def _overrides(base: Augmentation, params: dict) -> Augmentation:
    return base.with_({k: (clip(k, v) if isinstance(v, float) else v)
                       for k, v in params.items()})


def fit_backrest_contact(ctx: FitContext):
    """Enumerate back postures other than the configured one (off / lumbar / whole)."""
    p = ctx.nominal
    best = None
    for posture in ('off', 'lumbar', 'whole'):
        if posture == p.posture_backrest:
            continue
        if posture == 'whole' and p.posture_hands_on_wheel:
            continue
        if posture == 'lumbar' and p.backrest_transferred_mass >= p.body_upper_mass:
            continue
        f = BACKREST_CONTACT.make_fit(ctx, {BACK: posture})
        if best is None or f.train_j < best.train_j:
            best = f
    return best


def fit_hands_on_wheel(ctx: FitContext):
    """Toggle the hands on the steering wheel against the configuration (None if invalid)."""
    p = ctx.nominal
    val = not p.posture_hands_on_wheel
    if val and p.posture_backrest == 'whole':
        return None
    return HANDS_ON_WHEEL.make_fit(ctx, {HANDS: val})


def fit_feet_on_footrest(ctx: FitContext):
    """Toggle the feet on the footrest; with the feet on, fit the footrest mass [kg]."""
    val = not ctx.nominal.posture_feet_on_footrest
    if not val:
        return FEET_ON_FOOTREST.make_fit(ctx, {FEET: False})
    m, j = fit_scalar(ctx, lambda m: _overrides(ctx.base, {FEET: True, FOOT_MASS: m}),
                      [1.0, 3.0, 5.0, 7.0, 10.0, 15.0, 22.0], 0.2, 30.0)
    return FEET_ON_FOOTREST.make_fit(ctx, {FEET: True, FOOT_MASS: clip(FOOT_MASS, m)}, j)


BACKREST_CONTACT = register(Effect(
    'backrest_contact', 'posture', 'back posture other than configured (off/lumbar/whole)',
    (Param(BACK, '', continuous=False),), _overrides, fit_backrest_contact, 'posture',
    structural=True))
HANDS_ON_WHEEL = register(Effect(
    'hands_on_wheel', 'posture', 'hands on the steering wheel toggled',
    (Param(HANDS, '', continuous=False),), _overrides, fit_hands_on_wheel, 'posture',
    structural=True))
FEET_ON_FOOTREST = register(Effect(
    'feet_on_footrest', 'posture', 'feet on the footrest toggled (+ footrest mass)',
    (Param(FEET, '', continuous=False), Param(FOOT_MASS, 'kg', 0.2, 30.0, log=True)),
    _overrides, fit_feet_on_footrest, 'mass', structural=True,
    # without the seat frame's acceleration the suspension's stiffness and damping re-adjust
    # to what a heavier lower body does to the other channels (validation: named by the
    # held-out tests in 8 of the 10 single-effect trials that recorded it, none of the 4
    # that did not; those 4 are named by the mass test, M1 having moved 2.2-3.0 sigma, but a
    # footrest that moves M1 less stays unseen without the channel)
    needs=('seat_frame_accel',),
    # the footrest mass adds to M1 (TwinParams.lower_mass_effective): an M1 re-calibrated far
    # above the weighed value is what it looks like once drift has absorbed it
    stands_in_for=('body.lower_mass',)))
