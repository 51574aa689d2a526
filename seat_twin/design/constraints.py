"""The four suspension design constraints of §5.2 (Fleury & Mistrot 2006) for a stationary sinusoid.

The man/seat model (friction and end stops left out, as in §5) is driven by a floor acceleration
sinusoid at ``freq_hz`` (default 1.6 Hz, §5.1: the pitching frequency of the wheel loader) whose
amplitude is ``sqrt(2) * accel_rms`` (default 1.1 m/s² rms, the Table 1 level of the 10 km/h
ride selected in §2.2.2 — the paper does not state the amplitude it used). For each posture
(backrest ``off``, ``lumbar``, ``whole``) four inequalities must hold (§5.2):

====  ======================================================  ==================  ==========
 no.  quantity (amplitude at the design frequency)           limit               unit
====  ======================================================  ==================  ==========
 1    |lower-body acceleration / floor acceleration|          < 1                 1
 2    |upper-body acceleration / floor acceleration|          < 1                 1
 3    suspension travel amplitude |z0|                        < stroke            m
 4    backrest (K3, C3) connector force amplitude             < force_max (100)   N
====  ======================================================  ==================  ==========

Every constraint is reported with its value, its limit, its margin ``limit − value`` (same unit)
and its normalised margin ``(limit − value) / limit`` (1 = the quantity is zero, 0 = on the
boundary, < 0 = violated), so that constraints of different units can be compared and the
"worst-case" one picked. Without back contact (posture ``off``) the backrest force is
identically 0 and constraint 4 holds with normalised margin 1.

Everything but the suspension Ks, Cs and the design conditions comes from a
:class:`~seat_twin.model.params.TwinParams` (masses, body, M0…). Ks and Cs broadcast: a Ks × Cs
grid is one :func:`~seat_twin.model.linear.frequency_response` call per posture.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from seat_twin.errors import ParameterError
from seat_twin.model.linear import frequency_response
from seat_twin.model.params import BACKREST_POSTURES, TwinParams

#: Constraint number (§5.2) -> (short name, unit).
CONSTRAINTS: dict[int, tuple[str, str]] = {
    1: ('lower-body transmissibility', '1'),
    2: ('upper-body transmissibility', '1'),
    3: ('suspension travel amplitude', 'm'),
    4: ('backrest force amplitude', 'N'),
}

#: Design frequency of §5.1 [Hz].
DEFAULT_FREQ_HZ = 1.6
#: Floor rms acceleration of the selected ride, Table 1, 10 km/h [m/s²].
DEFAULT_ACCEL_RMS = 1.1
#: Maximal back/backrest interaction force chosen in §5.2 [N].
DEFAULT_FORCE_MAX_N = 100.0
#: Stroke of the proposed design, §5.2 [m] (the original suspension has ±13 mm).
PROPOSED_STROKE_M = 0.020


@dataclass(frozen=True)
class DesignConditions:
    """Excitation and limits of the §5.2 design step.

    Attributes
    ----------
    freq_hz : frequency of the stationary sinusoid [Hz], > 0 (default 1.6, §5.1).
    accel_rms : rms of the floor acceleration sinusoid [m/s²], > 0 (default 1.1, Table 1);
        amplitude = sqrt(2) · accel_rms.
    stroke_m : free suspension stroke each side [m], > 0, limit of constraint 3. ``None`` takes
        ``suspension.stroke`` of the parameters.
    force_max_n : limit of constraint 4 [N], > 0 (default 100, §5.2).
    postures : backrest postures evaluated (default all three, §5.2).
    """

    freq_hz: float = DEFAULT_FREQ_HZ
    accel_rms: float = DEFAULT_ACCEL_RMS
    stroke_m: float | None = None
    force_max_n: float = DEFAULT_FORCE_MAX_N
    postures: tuple[str, ...] = field(default=BACKREST_POSTURES)

    def __post_init__(self):
        for name in ('freq_hz', 'accel_rms', 'force_max_n'):
            _positive(getattr(self, name), name)
        if self.stroke_m is not None:
            _positive(self.stroke_m, 'stroke_m')
        posts = tuple(self.postures)
        if not posts:
            raise ParameterError('postures: empty; choose from '
                                 f'{list(BACKREST_POSTURES)}', quantity='postures')
        bad = [p for p in posts if p not in BACKREST_POSTURES]
        if bad:
            raise ParameterError(f'postures: unknown posture(s) {bad}; choose from '
                                 f'{list(BACKREST_POSTURES)}', quantity='postures')
        if len(set(posts)) != len(posts):
            raise ParameterError(f'postures: repeated posture in {list(posts)}',
                                 quantity='postures')
        object.__setattr__(self, 'postures', posts)

    @property
    def accel_amplitude(self) -> float:
        """Amplitude of the floor acceleration sinusoid [m/s²] = sqrt(2) · rms."""
        return math.sqrt(2.0) * self.accel_rms

    def stroke_for(self, params: TwinParams) -> float:
        """Stroke limit [m]: ``stroke_m`` or the parameters' ``suspension.stroke``."""
        return params.suspension_stroke if self.stroke_m is None else float(self.stroke_m)

    def limit(self, constraint: int, params: TwinParams) -> float:
        """Limit of ``constraint`` (1..4) in its unit (1, 1, m, N)."""
        return {1: 1.0, 2: 1.0, 3: self.stroke_for(params), 4: self.force_max_n}[constraint]


def _positive(value, what: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
            or not math.isfinite(value) or value <= 0:
        raise ParameterError(f'{what} must be a finite number > 0, got {value!r}', quantity=what)


@dataclass(frozen=True)
class ConstraintValue:
    """One (constraint, posture) inequality ``value < limit`` evaluated over Ks/Cs.

    Attributes
    ----------
    constraint : 1..4 (§5.2 numbering).
    posture : backrest posture.
    value : amplitude of the constrained quantity, broadcast shape of Ks/Cs (unit: ``unit``).
    limit : the limit (1 for transmissibilities, stroke [m], force_max [N]).
    unit : unit of ``value`` and ``limit``.
    """

    constraint: int
    posture: str
    value: np.ndarray
    limit: float
    unit: str

    @property
    def name(self) -> str:
        """Name of the constrained quantity, e.g. ``'lower-body transmissibility'``.

        From :data:`CONSTRAINTS` by the §5.2 number ``constraint``.
        """
        return CONSTRAINTS[self.constraint][0]

    @property
    def label(self) -> str:
        """Short label ``"(1) off"``."""
        return f'({self.constraint}) {self.posture}'

    @property
    def margin(self) -> np.ndarray:
        """``limit − value`` [unit]; > 0 when the inequality holds."""
        return self.limit - self.value

    @property
    def normalised_margin(self) -> np.ndarray:
        """``(limit − value) / limit`` [1]; 1 = zero response, 0 = boundary, < 0 = violated."""
        return (self.limit - self.value) / self.limit

    @property
    def satisfied(self) -> np.ndarray:
        """Strict inequality ``value < limit`` (bool array)."""
        return self.value < self.limit

    def at(self, index) -> dict:
        """Plain dict of the values at one grid ``index`` (tuple) for reports/JSON."""
        v = float(np.asarray(self.value)[index])
        return {'constraint': self.constraint, 'posture': self.posture, 'value': v,
                'limit': self.limit, 'unit': self.unit, 'margin': self.limit - v,
                'normalised_margin': (self.limit - v) / self.limit}


@dataclass(frozen=True)
class ConstraintSet:
    """All (constraint × posture) inequalities at the same Ks/Cs points.

    ``items`` are ordered posture-major as in ``conditions.postures``, constraints 1..4 within.
    """

    items: tuple[ConstraintValue, ...]
    conditions: DesignConditions
    shape: tuple[int, ...]

    def get(self, constraint: int, posture: str) -> ConstraintValue:
        """Return the inequality of ``constraint`` in ``posture``.

        Parameters
        ----------
        constraint : int
            Constraint number of §5.2 (1..4).
        posture : str
            Backrest posture (``off``, ``lumbar`` or ``whole``).

        Returns
        -------
        ConstraintValue
            The (constraint, posture) item of ``items``.

        Raises
        ------
        KeyError
            The set holds no such (constraint, posture) pair.
        """
        for it in self.items:
            if it.constraint == constraint and it.posture == posture:
                return it
        raise KeyError((constraint, posture))

    @property
    def normalised_margins(self) -> np.ndarray:
        """``(n_items, *shape)`` normalised margins."""
        return np.stack([np.broadcast_to(it.normalised_margin, self.shape) for it in self.items])

    @property
    def worst_normalised_margin(self) -> np.ndarray:
        """Minimum normalised margin over all items [1], shape ``shape``; > 0 ⇔ feasible."""
        return self.normalised_margins.min(axis=0)

    @property
    def feasible(self) -> np.ndarray:
        """All inequalities hold (bool, shape ``shape``)."""
        ok = np.ones(self.shape, dtype=bool)
        for it in self.items:
            ok &= np.broadcast_to(it.satisfied, self.shape)
        return ok

    def violations(self, index=()) -> list[dict]:
        """Return the inequalities violated at one grid ``index``.

        Each is a dict (constraint, posture, value, limit, unit, margin, normalised_margin), as
        :meth:`ConstraintValue.at` gives it.
        """
        return [it.at(index) for it in self.items if not bool(np.asarray(it.satisfied)[index])]

    def margins(self, index=()) -> dict[str, dict[str, dict]]:
        """Return the margins of every inequality at one grid ``index``.

        Nested by constraint number, then posture:
        ``{"1": {"off": {value, limit, unit, margin, normalised_margin}, …}, …}``.
        """
        out: dict[str, dict[str, dict]] = {}
        for it in self.items:
            d = it.at(index)
            out.setdefault(str(it.constraint), {})[it.posture] = {
                k: d[k] for k in ('value', 'limit', 'unit', 'margin', 'normalised_margin')}
        return out


def check_design_values(stiffness, damping) -> tuple[np.ndarray, np.ndarray]:
    """Validate suspension Ks [N/m] and Cs [N·s/m] arrays (finite, >= 0, non-empty)."""
    ks = np.asarray(stiffness, dtype=float)
    cs = np.asarray(damping, dtype=float)
    for arr, what, key in ((ks, 'stiffness Ks [N/m]', 'ks'), (cs, 'damping Cs [N.s/m]', 'cs')):
        if arr.size == 0:
            raise ParameterError(f'{what}: empty set of values', quantity=key)
        if not np.all(np.isfinite(arr)):
            raise ParameterError(f'{what}: values must be finite, got '
                                 f'{arr[~np.isfinite(arr)][:3]}', quantity=key)
        if np.any(arr < 0):
            raise ParameterError(f'{what}: values must be >= 0, got {float(arr.min())}',
                                 quantity=key)
    return ks, cs


def evaluate_constraints(params: TwinParams, stiffness, damping,
                         conditions: DesignConditions | None = None) -> ConstraintSet:
    """Evaluate the twelve (4 constraints × 3 postures) inequalities of §5.2.

    Parameters
    ----------
    params : model parameters; its ``posture.backrest`` is replaced by each posture of
        ``conditions.postures`` (other posture options, e.g. hands on the wheel, are kept).
    stiffness : array_like, suspension Ks [N/m], >= 0.
    damping : array_like, suspension Cs [N·s/m], >= 0; broadcast with ``stiffness``
        (``stiffness=ks[:, None], damping=cs[None, :]`` for a grid).
    conditions : frequency, amplitude and limits (defaults: 1.6 Hz, 1.1 m/s² rms, stroke of
        ``params``, 100 N).

    Returns
    -------
    ConstraintSet over the broadcast shape of Ks and Cs.

    Raises
    ------
    ParameterError : negative / non-finite / empty Ks or Cs, or bad conditions.
    """
    cond = conditions or DesignConditions()
    ks, cs = check_design_values(stiffness, damping)
    shape = np.broadcast_shapes(ks.shape, cs.shape)
    amp = cond.accel_amplitude
    items = []
    for posture in cond.postures:
        q = params if params.posture_backrest == posture else \
            params.replace(**{'posture.backrest': posture})
        r = frequency_response(q, cond.freq_hz, stiffness=ks, damping=cs)
        values = {1: np.abs(r.lower_body_accel), 2: np.abs(r.upper_body_accel),
                  3: np.abs(r.travel) * amp, 4: np.abs(r.backrest_force) * amp}
        for c in (1, 2, 3, 4):
            items.append(ConstraintValue(c, posture, np.broadcast_to(values[c], shape),
                                         cond.limit(c, params), CONSTRAINTS[c][1]))
    return ConstraintSet(tuple(items), cond, shape)


__all__ = ['CONSTRAINTS', 'DEFAULT_FREQ_HZ', 'DEFAULT_ACCEL_RMS', 'DEFAULT_FORCE_MAX_N',
           'PROPOSED_STROKE_M', 'DesignConditions', 'ConstraintValue', 'ConstraintSet',
           'check_design_values', 'evaluate_constraints']
