"""Daily exposure: A(8), VDV extrapolation, and the values of directive 2002/44/EC.

- A(8) = k a_w sqrt(T / T0), T0 = 8 h (directive 2002/44/EC Annex B, ISO 2631-1:1997 Annex B
  for the time dependence), m/s^2; ``k`` = 1.4 for x and y, 1.0 for z (seated or standing).
- VDV over an exposure of T_exp from a measurement over T_meas:
  ``VDV_exp = VDV_meas (T_exp / T_meas)^(1/4)`` (the fourth-power time dependence of
  ISO 2631-1:1997 6.3.2 and Annex B), m/s^1.75;
  the daily VDV of the directive applies the same axis factor ``k``.
- Directive 2002/44/EC, article 3: exposure action value A(8) = 0.5 m/s^2 (VDV 9.1 m/s^1.75),
  exposure limit value A(8) = 1.15 m/s^2 (VDV 21 m/s^1.75).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from seat_twin.errors import ParameterError

#: Reference duration of the daily exposure A(8), s.
EIGHT_HOURS_S = 8.0 * 3600.0
#: Axis multiplying factors of directive 2002/44/EC Annex B (ISO 2631-1 clause 7, health).
AXIS_FACTORS = {'x': 1.4, 'y': 1.4, 'z': 1.0}
#: Directive 2002/44/EC art. 3: daily exposure action / limit values.
A8_ACTION_M_S2 = 0.5
A8_LIMIT_M_S2 = 1.15
VDV_ACTION_M_S175 = 9.1
VDV_LIMIT_M_S175 = 21.0


def _positive(value: float, what: str, unit: str, allow_zero: bool = True) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        expect = 'a finite number >= 0' if allow_zero else 'a finite number > 0'
        raise ParameterError(f'{what}={value!r}: expected {expect} in {unit}')
    return v


def axis_factor(axis: str) -> float:
    """Multiplying factor k of the axis ``'x'``, ``'y'`` or ``'z'`` (1.4, 1.4, 1.0)."""
    key = str(axis).strip().lower()
    if key not in AXIS_FACTORS:
        raise ParameterError(f'axis {axis!r}: expected one of x, y, z '
                             '(x fore-and-aft, y lateral, z vertical)')
    return AXIS_FACTORS[key]


def daily_exposure_a8(aw_m_s2: float, exposure_s: float, axis: str = 'x') -> float:
    """A(8) = k a_w sqrt(T / 8 h), m/s^2.

    Parameters
    ----------
    aw_m_s2 : float
        Weighted rms acceleration of the axis over the exposure, m/s^2 (Wd for x, y; Wk for z
        on a seat).
    exposure_s : float
        Daily exposure duration T, s.
    axis : str
        ``'x'``, ``'y'`` or ``'z'`` (factor 1.4, 1.4, 1.0).

    Returns
    -------
    float
        The daily exposure A(8), m/s^2.
    """
    aw = _positive(aw_m_s2, 'aw_m_s2', 'm/s^2')
    t = _positive(exposure_s, 'exposure_s', 's')
    return axis_factor(axis) * aw * math.sqrt(t / EIGHT_HOURS_S)


def vdv_extrapolated(vdv_m_s175: float, measured_s: float,
                     exposure_s: float = EIGHT_HOURS_S) -> float:
    """VDV over ``exposure_s`` from a VDV measured over ``measured_s``: VDV (T_exp/T_meas)^(1/4).

    Without an axis factor; with the default exposure this is the 8-h VDV of ISO 2631-1.
    """
    v = _positive(vdv_m_s175, 'vdv_m_s175', 'm/s^1.75')
    t_meas = _positive(measured_s, 'measured_s', 's', allow_zero=False)
    t_exp = _positive(exposure_s, 'exposure_s', 's')
    return v * (t_exp / t_meas) ** 0.25


def daily_vdv(vdv_m_s175: float, measured_s: float, exposure_s: float = EIGHT_HOURS_S,
              axis: str = 'x') -> float:
    """Daily VDV of directive 2002/44/EC: k VDV_meas (T_exp / T_meas)^(1/4), m/s^1.75."""
    return axis_factor(axis) * vdv_extrapolated(vdv_m_s175, measured_s, exposure_s)


@dataclass(frozen=True)
class DirectiveAssessment:
    """Daily exposure against directive 2002/44/EC (None where the input was not given)."""

    a8_m_s2: float | None
    vdv_m_s175: float | None
    a8_above_action: bool | None
    a8_above_limit: bool | None
    vdv_above_action: bool | None
    vdv_above_limit: bool | None

    def as_dict(self) -> dict:
        """Plain dict (for JSON)."""
        return asdict(self)


def assess_directive(a8_m_s2: float | None = None,
                     daily_vdv_m_s175: float | None = None) -> DirectiveAssessment:
    """Compare A(8) and/or the daily VDV with the action and limit values of 2002/44/EC."""
    a8 = None if a8_m_s2 is None else _positive(a8_m_s2, 'a8_m_s2', 'm/s^2')
    dv = None if daily_vdv_m_s175 is None else _positive(daily_vdv_m_s175, 'daily_vdv_m_s175',
                                                          'm/s^1.75')
    return DirectiveAssessment(
        a8_m_s2=a8, vdv_m_s175=dv,
        a8_above_action=None if a8 is None else a8 > A8_ACTION_M_S2,
        a8_above_limit=None if a8 is None else a8 > A8_LIMIT_M_S2,
        vdv_above_action=None if dv is None else dv > VDV_ACTION_M_S175,
        vdv_above_limit=None if dv is None else dv > VDV_LIMIT_M_S175)


# ------------------------------------------------------------------ ISO 2631-1 Annex B (health)
#: Health guidance caution zone of ISO 2631-1:1997 Annex B, equation (B.1) (a_w T^(1/2)
#: constant), expressed at the 8-h reference: lower and upper boundary of the k-weighted rms
#: of the dominant axis scaled to 8 h, m/s^2 (the boundaries of Figure B.1 at 8 h).
HGCZ_A8_LOWER_M_S2 = 0.43
HGCZ_A8_UPPER_M_S2 = 0.87
#: The zone in VDV (equation (B.2), fourth-power time dependence), m/s^1.75.
HGCZ_VDV_LOWER_M_S175 = 8.5
HGCZ_VDV_UPPER_M_S175 = 17.0
#: Annex B bases the zone mainly on daily exposures of 4 h to 8 h, s.
HGCZ_BASIS_S = (4.0 * 3600.0, 8.0 * 3600.0)


def zone_of(value: float, lower: float, upper: float) -> str:
    """``'below'``, ``'within'`` or ``'above'`` a zone [lower, upper]; ``'unknown'`` for nan."""
    v = float(value)
    if not math.isfinite(v):
        return 'unknown'
    if v < lower:
        return 'below'
    return 'within' if v <= upper else 'above'


@dataclass(frozen=True)
class HealthGuidance:
    """Position of an exposure against the health guidance caution zone (ISO 2631-1 Annex B).

    Attributes
    ----------
    a8_m_s2 : float
        Dominant-axis k a_w scaled to 8 h (equals A(8)), m/s^2.
    a8_zone : str
        ``'below'``, ``'within'`` or ``'above'`` the zone 0.43-0.87 m/s^2 (eq. (B.1)).
    vdv_m_s175 : float or None
        Dominant-axis k VDV over the exposure, m/s^1.75 (None if not given).
    vdv_zone : str or None
        Position against 8.5-17 m/s^1.75 (eq. (B.2)).
    exposure_s : float
        Daily exposure the values are for, s.
    within_basis : bool
        Exposure within the 4-8 h the zone is mainly based on (Annex B.3.1).
    """

    a8_m_s2: float
    a8_zone: str
    vdv_m_s175: float | None
    vdv_zone: str | None
    exposure_s: float
    within_basis: bool

    def as_dict(self) -> dict:
        """Plain dict (for JSON)."""
        return asdict(self)


def health_guidance(a8_m_s2: float, exposure_s: float,
                    daily_vdv_m_s175: float | None = None) -> HealthGuidance:
    """Compare A(8) and the daily VDV with the health guidance caution zone of Annex B.

    Parameters
    ----------
    a8_m_s2 : float
        k a_w sqrt(T / 8 h) of the dominant axis, m/s^2. A point (T, k a_w) lies in the zone
        of eq. (B.1) exactly when this 8-h equivalent lies in 0.43-0.87 m/s^2.
    exposure_s : float
        Daily exposure T, s.
    daily_vdv_m_s175 : float, optional
        k VDV of the dominant axis over the exposure, m/s^1.75.

    Returns
    -------
    HealthGuidance
    """
    a8 = _positive(a8_m_s2, 'a8_m_s2', 'm/s^2')
    t = _positive(exposure_s, 'exposure_s', 's', allow_zero=False)
    dv = None if daily_vdv_m_s175 is None else _positive(daily_vdv_m_s175,
                                                         'daily_vdv_m_s175', 'm/s^1.75')
    return HealthGuidance(
        a8_m_s2=a8, a8_zone=zone_of(a8, HGCZ_A8_LOWER_M_S2, HGCZ_A8_UPPER_M_S2),
        vdv_m_s175=dv,
        vdv_zone=None if dv is None else zone_of(dv, HGCZ_VDV_LOWER_M_S175,
                                                 HGCZ_VDV_UPPER_M_S175),
        exposure_s=t, within_basis=HGCZ_BASIS_S[0] <= t <= HGCZ_BASIS_S[1])


def msdv_over(aw_m_s2: float, exposure_s: float) -> float:
    """Motion sickness dose value over an exposure, m/s^1.5: ``a_w T^(1/2)``.

    ISO 2631-1:1997 9.2.2: for a continuous exposure of duration T at Wf-weighted rms a_w,
    MSDV_z = a_w T^(1/2) (the integral of a_w^2 over T, square-rooted).
    """
    aw = _positive(aw_m_s2, 'aw_m_s2', 'm/s^2')
    t = _positive(exposure_s, 'exposure_s', 's')
    return aw * math.sqrt(t)
