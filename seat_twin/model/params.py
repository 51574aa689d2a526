"""Parameters of the seated-human / seat-suspension model (Fleury & Mistrot 2006, Table 2, §4.4).

All values SI: kg, N/m, N·s/m, N·m/rad, N·m·s/rad, m. Fore-and-aft x is positive forward.

The model's parameters are addressed everywhere by one flat set of names — the ROS parameter
names of the ``twin`` node (``suspension.stiffness``, ``body.k1``, ``posture.backrest``, …). The
table :data:`PARAMETERS` holds, for each name, its type, default, unit, admissible range and
meaning; nodes build their ``ParameterDescriptor`` from it and the command line parses
``-p name=value`` with it, so the three never disagree.

Defaults are the industrial-seat column of Table 2 and the suspension of §4.4 (two springs of
5000 N/m in parallel, 600 N·s/m, friction coefficient 0.07, ±13 mm stroke, 38 000 N/m buffers).
The mass M0 of the suspension's mobile part is not given by the paper: 15 kg is an assumption
(seat cushion, backrest and upper slide of an industrial seat).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

from seat_twin.errors import ParameterError

GRAVITY = 9.80665  # m/s², standard gravity (ISO 80000-3)

BACKREST_POSTURES = ('off', 'lumbar', 'whole')


@dataclass(frozen=True)
class ParamSpec:
    """Metadata of one flat parameter."""

    name: str
    kind: type            # float, bool or str
    default: Any
    unit: str
    description: str
    low: float | None = None    # inclusive lower bound (floats)
    high: float | None = None   # inclusive upper bound (floats)
    choices: tuple[str, ...] | None = None


def _f(name, default, unit, description, low=0.0, high=None):
    return ParamSpec(name, float, float(default), unit, description, low, high)


#: Every parameter of the twin, by its flat (ROS) name.
PARAMETERS: dict[str, ParamSpec] = {p.name: p for p in [
    _f('seat.mass', 15.0, 'kg', 'M0, mass of the suspension mobile part (assumption: not in '
       'the paper)', 1e-3, 500.0),
    _f('suspension.stiffness', 10000.0, 'N/m', 'Ks, spring stiffness (2 x 5000 N/m, §4.4)',
       0.0, 1e6),
    _f('suspension.damping', 600.0, 'N.s/m', 'Cs, viscous damper coefficient (§4.4)', 0.0, 1e5),
    _f('suspension.friction_coefficient', 0.07, '1', 'slide friction coefficient; friction force '
       '= coefficient x weight carried by the slide (§4.4)', 0.0, 1.0),
    _f('suspension.stroke', 0.013, 'm', 'free stroke each side before the end-stop buffers '
       '(±13 mm, §4.4)', 1e-4, 0.5),
    _f('suspension.end_stop_stiffness', 38000.0, 'N/m', 'end-stop buffer stiffness (§4.4)',
       0.0, 1e8),
    _f('suspension.end_stop_damping', 0.0, 'N.s/m', 'end-stop buffer damping while in contact '
       '(not given by the paper; 0 = elastic buffers)', 0.0, 1e6),
    _f('suspension.damping_asymmetry', 0.0, '1', 'damper asymmetry a: coefficient Cs(1+a) when '
       'the travel velocity is positive (forward), Cs(1-a) when negative', -0.95, 0.95),
    ParamSpec('suspension.locked', bool, False, '', 'suspension locked (rigid, zero travel)'),
    _f('body.lower_mass', 31.0, 'kg', 'M1, lower body (pelvis, thighs) mass (Table 2)',
       1e-3, 300.0),
    _f('body.upper_mass', 49.0, 'kg', 'M2, upper body (trunk, arms, head) mass (Table 2)',
       1e-3, 300.0),
    _f('body.k1', 13605.0, 'N/m', 'K1, lower body to seat stiffness (Table 2, industrial seat)',
       0.0, 1e7),
    _f('body.c1', 258.0, 'N.s/m', 'C1, lower body to seat damping (Table 2)', 0.0, 1e6),
    _f('body.k2', 50.0, 'N.m/rad', 'K2, pelvis hinge rotational stiffness (Table 2)', 0.0, 1e6),
    _f('body.c2', 37.0, 'N.m.s/rad', 'C2, pelvis hinge rotational damping (Table 2)', 0.0, 1e5),
    _f('body.cg_height', 0.4, 'm', 'L, height of the upper-body centre of gravity above the '
       'hinge (Table 2)', 1e-3, 2.0),
    _f('body.depth', 0.0, 'm', 'depth of the rectangle whose inertia models the upper body: '
       'J_G = M2((2L)^2 + depth^2)/12 (0 = the paper\'s thin rectangle)', 0.0, 2.0),
    ParamSpec('body.gravity', bool, False, '', 'include the inverted-pendulum gravity stiffness '
              '-M2 g L of the upper body (the paper omits it)'),
    _f('body.softening', 0.0, '1/m^2', 's, softening of the K1 connector: force '
       'K1 x / sqrt(1 + s x^2) (0 = linear, as the paper)', 0.0, 1e9),
    ParamSpec('posture.backrest', str, 'off', '', 'back contact: off | lumbar (Mi moves from the '
              'upper to the lower body, K3/C3 in parallel with K1/C1) | whole (upper body merged '
              'into the lower body, K3/C3 in parallel)', choices=BACKREST_POSTURES),
    ParamSpec('posture.hands_on_wheel', bool, False, '', 'hands on the steering wheel: the top of '
              'the upper body (2L above the hinge) moves with the floor in x (§4.3)'),
    ParamSpec('posture.feet_on_footrest', bool, False, '', 'feet on a footrest: footrest_mass '
              'added to the lower body (§4.3)'),
    _f('posture.footrest_mass', 7.0, 'kg', 'mass added to the lower body with the feet on a '
       'footrest (§4.3)', 0.0, 50.0),
    _f('backrest.k3', 14760.0, 'N/m', 'K3, backrest connector stiffness (Table 2)', 0.0, 1e7),
    _f('backrest.c3', 340.0, 'N.s/m', 'C3, backrest connector damping (Table 2)', 0.0, 1e6),
    _f('backrest.transferred_mass', 32.0, 'kg', 'Mi, mass moved from the upper to the lower body '
       'with lumbar contact (Table 2)', 0.0, 300.0),
]}


@dataclass(frozen=True)
class TwinParams:
    """The complete parameter set of the man/seat model, validated on construction.

    Attribute names are the flat names with ``.`` replaced by ``_`` (``suspension_stiffness``).
    Use :meth:`from_flat` / :meth:`to_flat` / :meth:`replace` with the flat names.
    """

    seat_mass: float = 15.0
    suspension_stiffness: float = 10000.0
    suspension_damping: float = 600.0
    suspension_friction_coefficient: float = 0.07
    suspension_stroke: float = 0.013
    suspension_end_stop_stiffness: float = 38000.0
    suspension_end_stop_damping: float = 0.0
    suspension_damping_asymmetry: float = 0.0
    suspension_locked: bool = False
    body_lower_mass: float = 31.0
    body_upper_mass: float = 49.0
    body_k1: float = 13605.0
    body_c1: float = 258.0
    body_k2: float = 50.0
    body_c2: float = 37.0
    body_cg_height: float = 0.4
    body_depth: float = 0.0
    body_gravity: bool = False
    body_softening: float = 0.0
    posture_backrest: str = 'off'
    posture_hands_on_wheel: bool = False
    posture_feet_on_footrest: bool = False
    posture_footrest_mass: float = 7.0
    backrest_k3: float = 14760.0
    backrest_c3: float = 340.0
    backrest_transferred_mass: float = 32.0

    def __post_init__(self):
        validate(self.to_flat())

    # --- flat-name interface -------------------------------------------------------------
    def to_flat(self) -> dict[str, Any]:
        """``{'suspension.stiffness': 10000.0, ...}`` for every parameter."""
        return {name: getattr(self, _attr(name)) for name in PARAMETERS}

    @classmethod
    def from_flat(cls, values: Mapping[str, Any] | None = None, *, source: str = 'parameters'
                  ) -> 'TwinParams':
        """Build from flat names; unknown names raise :class:`ParameterError` listing them."""
        values = dict(values or {})
        unknown = sorted(set(values) - set(PARAMETERS))
        if unknown:
            raise ParameterError(f'{source}: unknown parameter name(s) {unknown}; '
                                 f'known: {sorted(PARAMETERS)}')
        kwargs = {_attr(k): coerce(k, v, source=source) for k, v in values.items()}
        return cls(**kwargs)

    def replace(self, **flat: Any) -> 'TwinParams':
        """Copy with some parameters changed, given by flat name as keyword
        (``p.replace(**{'suspension.stiffness': 3400})``)."""
        merged = self.to_flat()
        merged.update(flat)
        return TwinParams.from_flat(merged)

    # --- derived quantities ----------------------------------------------------------------
    @property
    def backrest_on(self) -> bool:
        return self.posture_backrest in ('lumbar', 'whole')

    @property
    def lower_mass_effective(self) -> float:
        """Mass of the lower body in the posture [kg]: M1 (+ Mi with lumbar contact,
        + footrest mass with the feet on the footrest; + M2 with whole-back contact is handled
        by the constraint θ = 0, see :mod:`seat_twin.model.structure`)."""
        m = self.body_lower_mass
        if self.posture_backrest == 'lumbar':
            m += self.backrest_transferred_mass
        if self.posture_feet_on_footrest:
            m += self.posture_footrest_mass
        return m

    @property
    def upper_mass_effective(self) -> float:
        """Mass of the upper body in the posture [kg]: M2 (− Mi with lumbar contact)."""
        m = self.body_upper_mass
        if self.posture_backrest == 'lumbar':
            m -= self.backrest_transferred_mass
        return m

    @property
    def body_mass_on_seat(self) -> float:
        """Body mass carried by the seat [kg] (both bodies, whatever the posture)."""
        return self.lower_mass_effective + self.upper_mass_effective

    @property
    def friction_force(self) -> float:
        """Coulomb slide friction force [N]: coefficient × g × (M0 + body mass on the seat).

        The normal load is the weight of the suspension's mobile part and of the body masses it
        carries (§4.4 gives only the coefficient, 0.07).
        """
        return (self.suspension_friction_coefficient * GRAVITY
                * (self.seat_mass + self.body_mass_on_seat))


def _attr(flat_name: str) -> str:
    return flat_name.replace('.', '_')


def coerce(name: str, value: Any, *, source: str = 'parameters') -> Any:
    """Convert ``value`` (possibly a string from a command line or YAML) to the type of
    parameter ``name``; raise :class:`ParameterError` naming it on failure."""
    spec = PARAMETERS.get(name)
    if spec is None:
        raise ParameterError(f'{source}: unknown parameter {name!r}')
    if spec.kind is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ('true', '1', 'yes', 'on'):
            return True
        if isinstance(value, str) and value.strip().lower() in ('false', '0', 'no', 'off'):
            return False
        if isinstance(value, (int, float)) and value in (0, 1):
            return bool(value)
        raise ParameterError(f'{source}: {name} must be a boolean, got {value!r}')
    if spec.kind is float:
        if isinstance(value, bool):
            raise ParameterError(f'{source}: {name} must be a number [{spec.unit}], got {value!r}')
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ParameterError(f'{source}: {name} must be a number [{spec.unit}], '
                                 f'got {value!r}') from None
    return str(value)


def validate(flat: Mapping[str, Any]) -> None:
    """Check every parameter and the cross-parameter conditions for a physical, stable model.

    Raises :class:`ParameterError` whose message names the offending parameter, the value seen
    and what is required.
    """
    for name, spec in PARAMETERS.items():
        val = flat[name]
        if spec.kind is float:
            if not isinstance(val, (int, float)) or isinstance(val, bool) or not math.isfinite(val):
                raise ParameterError(f'{name} must be a finite number [{spec.unit}], got {val!r}')
            if spec.low is not None and val < spec.low:
                raise ParameterError(f'{name} = {val} {spec.unit} is below its minimum {spec.low} '
                                     f'({spec.description})')
            if spec.high is not None and val > spec.high:
                raise ParameterError(f'{name} = {val} {spec.unit} is above its maximum {spec.high}')
        elif spec.kind is bool and not isinstance(val, bool):
            raise ParameterError(f'{name} must be a boolean, got {val!r}')
        elif spec.choices is not None and val not in spec.choices:
            raise ParameterError(f'{name} must be one of {list(spec.choices)}, got {val!r}')
    for name in ('seat.mass', 'body.lower_mass', 'body.upper_mass', 'body.cg_height',
                 'suspension.stroke'):
        if flat[name] <= 0.0:
            raise ParameterError(f'{name} must be > 0, got {flat[name]}')
    if flat['posture.backrest'] == 'lumbar' and \
            flat['backrest.transferred_mass'] >= flat['body.upper_mass']:
        raise ParameterError(
            f"backrest.transferred_mass = {flat['backrest.transferred_mass']} kg must be smaller "
            f"than body.upper_mass = {flat['body.upper_mass']} kg with lumbar contact")
    if flat['posture.backrest'] == 'whole' and flat['posture.hands_on_wheel']:
        raise ParameterError('posture.hands_on_wheel cannot be combined with posture.backrest = '
                             'whole: the merged body would be rigidly tied to the floor')
    body_k = flat['body.k1'] + (flat['backrest.k3'] if flat['posture.backrest'] != 'off' else 0.0)
    if body_k <= 0.0:
        raise ParameterError('body.k1 (+ backrest.k3) must be > 0: the lower body would float '
                             'freely on the seat')
    rotational = flat['posture.backrest'] != 'whole' and not flat['posture.hands_on_wheel']
    if rotational:
        m2 = flat['body.upper_mass'] - (flat['backrest.transferred_mass']
                                        if flat['posture.backrest'] == 'lumbar' else 0.0)
        k_rot = flat['body.k2'] - (m2 * GRAVITY * flat['body.cg_height']
                                   if flat['body.gravity'] else 0.0)
        if k_rot <= 0.0:
            raise ParameterError(
                f"body.k2 = {flat['body.k2']} N.m/rad does not hold the upper body: the net "
                f"rotational stiffness K2 - M2 g L = {k_rot:.1f} N.m/rad must be > 0 "
                f"(body.gravity = {flat['body.gravity']}); raise body.k2 or use a backrest posture")


def default_params() -> TwinParams:
    """The twin's defaults: industrial seat (Table 2), original suspension (§4.4)."""
    return TwinParams()


# --- presets ---------------------------------------------------------------------------------
def load_human_presets(path: str | Path | None = None) -> dict[str, dict[str, float]]:
    """Table 2 presets from ``config/human_table2.yaml``: surface name -> flat ``body.*`` values
    (plus the ``backrest.*`` extension)."""
    import yaml

    from seat_twin.resources import config_path

    path = Path(path) if path else config_path('human_table2')
    data = yaml.safe_load(path.read_text())
    backrest = {f'backrest.{k}': float(v) for k, v in data['backrest'].items()}
    out = {}
    for surface, vals in data['surfaces'].items():
        flat = {f'body.{k}': float(v) for k, v in vals.items() if k != 'description'}
        flat.update(backrest)
        out[surface] = flat
    return out


def human_preset(surface: str, base: TwinParams | None = None) -> TwinParams:
    """``base`` (default: :func:`default_params`) with the Table 2 body parameters of
    ``surface`` (``flat_rigid``, ``rigid_foam_20mm``, ``industrial_seat``)."""
    presets = load_human_presets()
    if surface not in presets:
        raise ParameterError(f'unknown Table 2 surface {surface!r}; have {sorted(presets)}')
    return (base or default_params()).replace(**presets[surface])


def load_ros_params_file(path: str | Path, node: str = 'twin',
                         ignore: Iterable[str] = ('use_sim_time',)) -> dict[str, Any]:
    """Read the flat twin parameters from a ROS 2 parameters YAML file.

    Accepts the node key ``twin``, ``/twin``, any namespaced ``/ns/twin`` or the wildcard
    ``/**``; returns the flat dict of model parameters. Names in ``ignore`` (node settings that
    are not model parameters, such as ``use_sim_time``) are dropped; any other unknown name
    raises :class:`ParameterError`.
    """
    import yaml

    path = Path(path)
    if not path.is_file():
        raise ParameterError(f'parameters file {path} does not exist')
    try:
        doc = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ParameterError(f'parameters file {path}: not valid YAML ({exc})') from None
    if not isinstance(doc, dict):
        raise ParameterError(f'parameters file {path}: expected a mapping of node names')
    flat: dict[str, Any] = {}
    for key, section in doc.items():
        name = str(key).rstrip('/').split('/')[-1]
        if name not in (node, '**') or not isinstance(section, dict):
            continue
        ros = section.get('ros__parameters')
        if not isinstance(ros, dict):
            raise ParameterError(f'parameters file {path}: node {key!r} has no ros__parameters')
        flat.update(_flatten(ros))
    for name in ignore:
        flat.pop(name, None)
    unknown = sorted(set(flat) - set(PARAMETERS))
    if unknown:
        raise ParameterError(f'parameters file {path}: unknown parameter name(s) for node '
                             f'{node!r}: {unknown}')
    return flat


def _flatten(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in tree.items():
        name = f'{prefix}{k}'
        if isinstance(v, dict):
            out.update(_flatten(v, name + '.'))
        else:
            out[name] = v
    return out


def params_from_file(path: str | Path, node: str = 'twin', *,
                     ignore: Iterable[str] = ('use_sim_time',), **overrides: Any) -> TwinParams:
    """:class:`TwinParams` from a ROS 2 parameters file (see :func:`load_ros_params_file`),
    with flat-name overrides."""
    flat = load_ros_params_file(path, node, ignore)
    flat.update(overrides)
    return TwinParams.from_flat(flat, source=str(path))


__all__ = ['GRAVITY', 'PARAMETERS', 'ParamSpec', 'TwinParams', 'coerce', 'validate',
           'default_params', 'load_human_presets', 'human_preset', 'load_ros_params_file',
           'params_from_file', 'BACKREST_POSTURES']

# dataclasses.fields order must match PARAMETERS (checked once at import).
assert [f.name for f in dataclasses.fields(TwinParams)] == [_attr(n) for n in PARAMETERS]
assert all(f.default == PARAMETERS[n].default
           for f, n in zip(dataclasses.fields(TwinParams), PARAMETERS))
