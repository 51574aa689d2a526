"""Parameters of the seated-human / seat-suspension model (Fleury & Mistrot 2006, Table 2, §4.4).

All values SI: kg, N/m, N·s/m, N·m/rad, N·m·s/rad, m. Fore-and-aft x is positive forward.

The model's parameters are addressed everywhere by one flat set of names — the ROS parameter
names of the ``twin`` node (``suspension.stiffness``, ``body.k1``, ``posture.backrest``, …). The
table :data:`PARAMETERS` holds, for each name, its type, default, unit, admissible range and
meaning. It is the only place the defaults are written: the fields of :class:`TwinParams` are
generated from it, nodes build their ``ParameterDescriptor`` from it and every command parses
``-p name=value`` with it, so none of them can disagree.

Defaults are the industrial-seat column of Table 2 and the suspension of §4.4 (two springs of
5000 N/m in parallel, 600 N·s/m, friction coefficient 0.07, ±13 mm stroke, 38 000 N/m buffers).
The mass M0 of the suspension's mobile part is not given by the paper: 15 kg is an assumption
(seat cushion, backrest and upper slide of an industrial seat).

Parameters files
----------------
:func:`load_twin_parameters` is the one loader of the twin's parameters, used by every command
and by the ``twin`` node: a ROS 2 parameters file (section ``twin:``, ``/twin:``,
``/ns/twin:`` or a wildcard ``/**:``, then ``ros__parameters:``) and/or flat-name overrides.
One rule for the names it meets: a name of :data:`PARAMETERS` is a model parameter (converted
to its type, so an integer is accepted for a float parameter); a name of
:data:`TWIN_NODE_SETTINGS` is a setting of the twin node (input transport, block size, …),
returned apart in :attr:`TwinParameterSet.settings` for the node and ignored by the model; any
other name is an error with a "did you mean". The file is read strictly: duplicate keys, a
YAML 1.1 boolean word (``off``, ``on``, ``yes``, ``no``) given to a string parameter, and a
file that sets nothing for the twin are errors naming the file, the line and the fix.
:func:`format_parameters_file` writes a file the loader (and ROS) reads back.
"""
from __future__ import annotations

import difflib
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


#: Settings rclpy declares on every node (not model parameters; a dump of a node holds them).
ROS_NODE_SETTINGS = ('use_sim_time', 'start_type_description_service')

#: Settings every seat_twin node declares (``seat_twin.nodes._common.run_node``: the executor).
RUN_NODE_SETTINGS = ('executor',)

#: The twin node's own settings, not model parameters (declared by :mod:`seat_twin.nodes.twin`):
#: accepted in a parameters file and as overrides by every command, handed to the node by the
#: launcher, ignored by the model.
TWIN_NODE_SETTINGS = ('input', 'input_channel', 'sample_rate_hz', 'block_size',
                      'block_timeout_s', 'nan_policy', 'gap_factor', 'restart_s',
                      'reset_on_restart', 'loss_from_stamps', 'input_timeout_s',
                      'stale_after_s', 'frame_id', 'diagnostics_period_s',
                      'publish_samples') + RUN_NODE_SETTINGS + ROS_NODE_SETTINGS


def _attr(flat_name: str) -> str:
    return flat_name.replace('.', '_')


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """Suggest the closest of ``known`` to a misspelt ``name`` (difflib).

    Returns
    -------
    str
        `` (did you mean 'x'?)`` (one or two names), or ``''`` when none is close.
    """
    close = difflib.get_close_matches(name, list(known), n=2, cutoff=0.6)
    if not close:
        return ''
    return ' (did you mean ' + ' or '.join(repr(c) for c in close) + '?)'


def _fields_from_table(cls):
    """Give ``cls`` one field per entry of :data:`PARAMETERS`.

    Attribute name (flat name with ``_`` for ``.``), type and default come from the table; so
    does the attribute list of the docstring.
    """
    cls.__annotations__ = {_attr(n): s.kind for n, s in PARAMETERS.items()}
    doc = []
    for n, s in PARAMETERS.items():
        setattr(cls, _attr(n), s.default)
        unit = f' [{s.unit}]' if s.unit else ''
        doc.append(f'    {_attr(n)} : {s.kind.__name__}, default {s.default!r}\n'
                   f'        ``{n}``{unit}: {s.description}.')
    cls.__doc__ = (cls.__doc__ or '').rstrip() + '\n\n    Attributes\n    ----------\n' + \
        '\n'.join(doc) + '\n'
    return cls


@dataclass(frozen=True)
@_fields_from_table
class TwinParams:
    """The complete parameter set of the man/seat model, validated on construction.

    One field per entry of :data:`PARAMETERS` (type and default from the table); the attribute
    names are the flat names with ``.`` replaced by ``_`` (``params.suspension_stiffness`` is
    ``suspension.stiffness``). Use :meth:`from_flat` / :meth:`to_flat` / :meth:`replace` with
    the flat names. Instances are frozen (hashable, safe to share between threads).

    Raises
    ------
    ParameterError
        On construction, when a value is of the wrong type, outside its range or the set is
        not physical (see :func:`validate`); the message names the parameter.
    """

    def __post_init__(self):
        validate(self.to_flat())

    # --- flat-name interface -------------------------------------------------------------
    def to_flat(self) -> dict[str, Any]:
        """Return ``{'suspension.stiffness': 10000.0, ...}`` for every parameter."""
        return {name: getattr(self, _attr(name)) for name in PARAMETERS}

    @classmethod
    def from_flat(cls, values: Mapping[str, Any] | None = None, *, source: str = 'parameters'
                  ) -> 'TwinParams':
        """Build from flat names, each value converted to its type (see :func:`coerce`).

        Parameters
        ----------
        values : mapping, optional
            Flat name -> value; names left out take their defaults.
        source : str
            Where the values come from, for the error messages.

        Raises
        ------
        ParameterError
            An unknown name (with a "did you mean"), a value of the wrong type or an invalid
            set.
        """
        values = dict(values or {})
        unknown = sorted(set(values) - set(PARAMETERS))
        if unknown:
            hints = ''.join(did_you_mean(u, PARAMETERS) for u in unknown)
            raise ParameterError(f'{source}: unknown parameter name(s) {unknown}{hints}; '
                                 f'known: {sorted(PARAMETERS)}')
        kwargs = {_attr(k): coerce(k, v, source=source) for k, v in values.items()}
        return cls(**kwargs)

    def replace(self, **flat: Any) -> 'TwinParams':
        """Copy with some parameters changed, given by flat name as keyword.

        ``p.replace(**{'suspension.stiffness': 3400})``; raises :class:`ParameterError` as
        :meth:`from_flat`.
        """
        merged = self.to_flat()
        merged.update(flat)
        return TwinParams.from_flat(merged)

    # --- derived quantities ----------------------------------------------------------------
    @property
    def backrest_on(self) -> bool:
        """Whether the back touches the backrest (posture ``lumbar`` or ``whole``)."""
        return self.posture_backrest in ('lumbar', 'whole')

    @property
    def lower_mass_effective(self) -> float:
        """Mass of the lower body in the posture [kg].

        M1 (+ Mi with lumbar contact, + footrest mass with the feet on the footrest; + M2
        with whole-back contact is handled by the constraint θ = 0, see
        :mod:`seat_twin.model.structure`).
        """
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


_TRUE_WORDS = ('true', '1', 'yes', 'on')
_FALSE_WORDS = ('false', '0', 'no', 'off')


def coerce(name: str, value: Any, *, source: str = 'parameters') -> Any:
    """Convert ``value`` to the type of parameter ``name``.

    Parameters
    ----------
    name : str
        Flat parameter name (a key of :data:`PARAMETERS`).
    value : any
        A value of the right type, an integer for a float parameter, or a string (command
        line, YAML): ``'3400'``, ``'true'`` / ``'off'`` for booleans.
    source : str
        Where the value comes from, for the error message.

    Returns
    -------
    float, bool or str
        The value as the parameter's type.

    Raises
    ------
    ParameterError
        Unknown name (with a "did you mean") or a value that does not convert; the message
        names ``source`` and the parameter.
    """
    spec = PARAMETERS.get(name)
    if spec is None:
        raise ParameterError(f'{source}: unknown parameter {name!r}'
                             f'{did_you_mean(name, PARAMETERS)}')
    if spec.kind is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in _TRUE_WORDS:
            return True
        if isinstance(value, str) and value.strip().lower() in _FALSE_WORDS:
            return False
        if isinstance(value, (int, float)) and value in (0, 1):
            return bool(value)
        raise ParameterError(f'{source}: {name} must be a boolean (true or false), '
                             f'got {value!r}')
    if spec.kind is float:
        if isinstance(value, bool):
            raise ParameterError(f'{source}: {name} must be a number [{spec.unit}], got {value!r}')
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ParameterError(f'{source}: {name} must be a number [{spec.unit}], '
                                 f'got {value!r}') from None
    if isinstance(value, bool):
        raise ParameterError(f'{source}: {name} must be a string, got the boolean {value!r}')
    return str(value)


def validate(flat: Mapping[str, Any]) -> None:
    """Check every parameter and the cross-parameter conditions for a physical model.

    Parameters
    ----------
    flat : mapping
        Every flat name of :data:`PARAMETERS` -> its value (already of the right type).

    Raises
    ------
    ParameterError
        Names the offending parameter, the value seen and what is required.

    Notes
    -----
    This checks the physics only; whether the stepper can integrate the set stably at a given
    sample rate is :func:`seat_twin.model.stepper.check_integrable`.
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
    """Return the twin's defaults: industrial seat (Table 2), original suspension (§4.4)."""
    return TwinParams()


# --- presets ---------------------------------------------------------------------------------
def load_human_presets(path: str | Path | None = None) -> dict[str, dict[str, float]]:
    """Table 2 presets from ``config/human_table2.yaml``.

    Parameters
    ----------
    path : str or Path, optional
        Another presets file of the same layout.

    Returns
    -------
    dict
        Surface name -> flat ``body.*`` values (plus the ``backrest.*`` extension).
    """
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
    """Return ``base`` with the Table 2 body parameters of ``surface``.

    Parameters
    ----------
    surface : str
        ``flat_rigid``, ``rigid_foam_20mm`` or ``industrial_seat``.
    base : TwinParams, optional
        Default :func:`default_params`.
    """
    presets = load_human_presets()
    if surface not in presets:
        raise ParameterError(f'unknown Table 2 surface {surface!r}'
                             f'{did_you_mean(surface, presets)}; have {sorted(presets)}')
    return (base or default_params()).replace(**presets[surface])


# --- ROS 2 parameters files ------------------------------------------------------------------
class _Word:
    """A YAML 1.1 boolean written as a word other than true/false (``off``, ``yes``, …)."""

    __slots__ = ('text', 'value')

    def __init__(self, text: str, value: bool) -> None:
        self.text = text
        self.value = value


class _Mapping(dict):
    """A YAML mapping that remembers the line (1-based) of each of its keys."""

    def __init__(self) -> None:
        super().__init__()
        self.lines: dict[Any, int] = {}


class _DuplicateKey(Exception):
    def __init__(self, key: Any, first: int, again: int) -> None:
        super().__init__(key)
        self.key, self.first, self.again = key, first, again


def _strict_loader():
    """Build a SafeLoader that refuses duplicate keys, keeps key lines, marks boolean words."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    def mapping(loader, node):
        out = _Mapping()
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            try:
                seen = key in out
            except TypeError:
                raise yaml.constructor.ConstructorError(
                    None, None, f'unhashable key {key!r}', key_node.start_mark) from None
            if seen:
                raise _DuplicateKey(key, out.lines[key], line)
            out[key] = loader.construct_object(value_node, deep=True)
            out.lines[key] = line
        return out

    def boolean(loader, node):
        value = yaml.SafeLoader.construct_yaml_bool(loader, node)
        return value if node.value.lower() in ('true', 'false') else _Word(node.value, value)

    Loader.add_constructor('tag:yaml.org,2002:map', mapping)
    Loader.add_constructor('tag:yaml.org,2002:bool', boolean)
    return Loader


@dataclass(frozen=True)
class ParametersFile:
    """What a ROS 2 parameters file sets for one node (see :func:`read_parameters_file`).

    Attributes
    ----------
    path : Path
        The file.
    node : str
        The node name whose sections were read (``twin``).
    values : dict
        Flat parameter name -> value as YAML typed it (a boolean word such as ``off`` as
        ``False``, as ROS reads it).
    lines : dict
        Flat name -> line of the file (1-based) where it is set.
    words : dict
        Flat name -> the boolean word as written, for the values YAML 1.1 read as a boolean
        from ``on``, ``off``, ``yes``, ``no``, ``y``, ``n`` (any case).
    sections : tuple of str
        The top-level keys that matched the node (``twin``, ``/**``, …).
    top_keys : tuple of str
        Every top-level key of the file.
    section_of : dict
        Flat name -> the top-level key of the section that set it.
    """

    path: Path
    node: str
    values: dict
    lines: dict
    words: dict
    sections: tuple
    top_keys: tuple
    section_of: dict

    def from_wildcard(self, name: str) -> bool:
        """Whether ``name`` was set by a wildcard section (``/**``, ``/ns/*``)."""
        return _is_wildcard(self.section_of.get(name, ''))

    def where(self, name: str) -> str:
        """``'FILE line N'`` of parameter ``name`` (``'FILE'`` if unknown)."""
        line = self.lines.get(name)
        return f'{self.path} line {line}' if line else str(self.path)


def _is_wildcard(key: str) -> bool:
    return str(key).rstrip('/').split('/')[-1] in ('*', '**')


def _matches(key: str, node: str) -> bool:
    """Whether top-level key ``key`` of a parameters file addresses node ``node``.

    ``twin``, ``/twin``, ``/ns/twin``, and the wildcards ``/**``, ``/*``, ``/**/twin``,
    ``/ns/*`` (the namespace is not known here, so any namespace matches).
    """
    last = str(key).rstrip('/').split('/')[-1]
    return last in (node, '*', '**')


def read_parameters_file(path: str | Path, node: str = 'twin') -> ParametersFile:
    """Read what a ROS 2 parameters file sets for ``node``, strictly.

    Parameters
    ----------
    path : str or Path
        A ROS 2 parameters file: top-level keys are node names (``twin``, ``/twin``,
        ``/ns/twin``, wildcards ``/**`` …), each with a ``ros__parameters`` mapping whose
        nested keys are joined with ``.`` (``suspension: {stiffness: 3400}`` is
        ``suspension.stiffness``).
    node : str
        Node name (without namespace).

    Returns
    -------
    ParametersFile
        Flat values of every matching section, in file order (a later section overrides an
        earlier one, as ROS does), with their lines.

    Raises
    ------
    ParameterError
        One line naming the file (and the line) and the fix: the file does not exist or is not
        YAML; a key appears twice in a mapping; a name is set twice (nested and dotted
        forms); the top level is not a mapping of node names; a matching section has no
        ``ros__parameters`` mapping. A file with no section for ``node`` is *not* an error
        here (``sections`` is empty): :func:`load_twin_parameters` decides.
    """
    import yaml

    path = Path(path)
    if not path.is_file():
        raise ParameterError(f'parameters file {path} does not exist'
                             + (' (it is a directory)' if path.is_dir() else ''))
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f'parameters file {path} cannot be read: {exc}') from None
    try:
        doc = yaml.load(text, Loader=_strict_loader())  # noqa: S506 - a SafeLoader subclass
    except _DuplicateKey as dup:
        raise ParameterError(f'parameters file {path} line {dup.again}: key {dup.key!r} appears '
                             f'twice in the same mapping (first on line {dup.first}); keep one '
                             'of them') from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        at = f' line {mark.line + 1}' if mark is not None else ''
        what = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
        raise ParameterError(f'parameters file {path}{at}: not valid YAML ({what}); fix the '
                             'syntax (indentation, a missing ":")') from None
    if doc is None:
        doc = _Mapping()
    if not isinstance(doc, dict):
        raise ParameterError(f'parameters file {path}: expected node names as top-level keys '
                             f'(e.g. "{node}:"), got a {type(doc).__name__}')
    values: dict[str, Any] = {}
    lines: dict[str, int] = {}
    words: dict[str, str] = {}
    sections = []
    section_of: dict[str, str] = {}
    for key, section in doc.items():
        if not _matches(key, node):
            continue
        sections.append(str(key))
        line = doc.lines.get(key, 0)
        ros = section.get('ros__parameters') if isinstance(section, dict) else None
        if isinstance(section, dict) and 'ros__parameters' in section and ros is None:
            ros = _Mapping()   # "ros__parameters:" with nothing under it
        if not isinstance(ros, dict):
            found = sorted(map(str, section)) if isinstance(section, dict) else section
            raise ParameterError(
                f'parameters file {path} line {line}: section {key!r} has no '
                f"'ros__parameters:' mapping (found {found!r}); put the parameters under "
                f"'{key}:' -> 'ros__parameters:'")
        own: dict[str, int] = {}
        _flatten(ros, '', values, own, words, path)
        lines.update(own)
        section_of.update(dict.fromkeys(own, str(key)))
    return ParametersFile(path=path, node=node, values=values, lines=lines, words=words,
                          sections=tuple(sections), top_keys=tuple(map(str, doc)),
                          section_of=section_of)


def _flatten(tree: Mapping, prefix: str, values: dict, lines: dict, words: dict,
             path: Path) -> None:
    for k, v in tree.items():
        name = f'{prefix}{k}'
        line = tree.lines.get(k, 0) if isinstance(tree, _Mapping) else 0
        if isinstance(v, dict):
            _flatten(v, name + '.', values, lines, words, path)
            continue
        if name in lines:
            raise ParameterError(f'parameters file {path} line {line}: parameter {name!r} is '
                                 f'set twice in one section (first on line {lines[name]}); '
                                 'keep one of them')
        if isinstance(v, _Word):
            words[name] = v.text
            v = v.value
        elif isinstance(v, list):
            v = [x.value if isinstance(x, _Word) else x for x in v]
        values[name] = v
        lines[name] = line


@dataclass(frozen=True)
class TwinParameterSet:
    """The twin's parameters as loaded by :func:`load_twin_parameters`.

    Attributes
    ----------
    params : TwinParams
        The validated model parameters (defaults or ``base`` for names not given).
    settings : dict
        Twin node settings (names of :data:`TWIN_NODE_SETTINGS`) given by the file or the
        overrides; not model parameters: the ``twin`` node uses them, the model ignores them.
    given : tuple of str
        Model parameter names set by the file or the overrides.
    source : str
        Where the parameters came from (file path, ``'defaults'``, the overrides label).
    """

    params: TwinParams
    settings: dict
    given: tuple
    source: str


def _yaml_scalar(text: str) -> Any:
    """Read a node setting's override text as ROS reads ``-p name:=value`` (YAML scalar)."""
    import yaml

    if not text.strip():
        return text
    try:
        val = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    return text if val is None else val


def _twin_value(name: str, value: Any, where: str, word: str | None,
                wildcard: bool = False) -> tuple[str, Any]:
    """Apply the one rule to one name: ('model', typed value) | ('setting', value).

    ``('other', value)`` for a name of a wildcard section that is not the twin's and not
    close to one of its names (it may be another node's parameter).
    """
    if name in PARAMETERS:
        spec = PARAMETERS[name]
        if word is not None and spec.kind is float:
            value = word      # "must be a number, got 'off'" rather than "got False"
        elif word is not None and spec.kind is str:
            raise ParameterError(
                f'{where}: {name}: {word} (unquoted) is read as the boolean '
                f'{str(value).lower()} by YAML 1.1 and by ROS; quote it: {name.split(".")[-1]}: '
                f"'{word}'")
        return 'model', coerce(name, value, source=where)
    if name in TWIN_NODE_SETTINGS:
        return 'setting', value
    known = list(PARAMETERS) + list(TWIN_NODE_SETTINGS)
    hint = did_you_mean(name, known)
    if wildcard and not hint:
        return 'other', value
    rest = '' if hint else (f'; model parameters: {", ".join(PARAMETERS)}; node settings: '
                            f'{", ".join(TWIN_NODE_SETTINGS)}')
    raise ParameterError(f'{where}: unknown parameter {name!r} for node \'twin\'{hint}{rest}')


def load_twin_parameters(path: str | Path | None = None,
                         overrides: Mapping[str, Any] | None = None, *,
                         base: TwinParams | None = None, node: str = 'twin',
                         overrides_label: str = 'override') -> TwinParameterSet:
    """Load the twin's parameters: the one loader of every command and of the twin node.

    Parameters
    ----------
    path : str or Path, optional
        ROS 2 parameters file (see :func:`read_parameters_file`); ``None``: no file.
    overrides : mapping, optional
        Flat name -> value, applied after the file (strings are converted: ``'3400'`` for a
        float parameter, ``'off'`` for a string one; a node setting's string is read as a YAML
        scalar, as ROS reads ``-p name:=value``).
    base : TwinParams, optional
        Values of the model parameters neither the file nor the overrides set (default: the
        table's defaults).
    node : str
        Node name of the file's section (``twin``).
    overrides_label : str
        How the error messages name an override (``'override'``; the command line passes its
        option name).

    Returns
    -------
    TwinParameterSet
        Validated :class:`TwinParams`, the node settings given, the names set and the source.

    Raises
    ------
    ParameterError
        One line naming the file and line (or the override) and the fix: every error of
        :func:`read_parameters_file`; a file that sets nothing for the node (lists the keys
        it found); an unknown name (with a "did you mean"); a YAML 1.1 boolean word given to
        a string parameter ("quote it: 'off'"); a value of the wrong type; an invalid set.

    Notes
    -----
    The one rule for names: model parameters (:data:`PARAMETERS`, converted to their type,
    integers accepted for floats); node settings (:data:`TWIN_NODE_SETTINGS`, returned in
    ``settings``); anything else is an error.
    """
    model: dict[str, Any] = {}
    settings: dict[str, Any] = {}
    sources = []
    if path is not None:
        pf = read_parameters_file(path, node)
        sources.append(str(pf.path))
        if not pf.sections:
            hint = ''.join(did_you_mean(str(k).rstrip('/').split('/')[-1], [node])
                           for k in pf.top_keys[:1]) if len(pf.top_keys) == 1 else ''
            hint = hint.replace(f"'{node}'", f"'{node}:'")
            raise ParameterError(
                f'parameters file {pf.path} sets nothing for node {node!r}: its top-level keys '
                f'are {list(pf.top_keys)}{hint}; the section must be "{node}:" (or "/{node}:", '
                f'"/**:" for every node) with "ros__parameters:" under it')
        for name, value in pf.values.items():
            kind, val = _twin_value(name, value, pf.where(name), pf.words.get(name),
                                    pf.from_wildcard(name))
            if kind == 'model':
                model[name] = val
            elif kind == 'setting':
                settings[name] = val
        if not model and not settings:
            raise ParameterError(
                f'parameters file {pf.path} sets nothing for node {node!r}: its section(s) '
                f'{list(pf.sections)} set no parameter of the twin (found {sorted(pf.values)})')
    if overrides:
        sources.append(overrides_label)
        for name, value in overrides.items():
            where = f'{overrides_label} {name}={value}'
            if name in TWIN_NODE_SETTINGS and isinstance(value, str):
                value = _yaml_scalar(value)
            kind, val = _twin_value(name, value, where, None)
            (model if kind == 'model' else settings)[name] = val
    source = ' with '.join(sources) if sources else 'defaults'
    merged = (base or TwinParams()).to_flat()
    merged.update(model)
    try:
        params = TwinParams(**{_attr(k): v for k, v in merged.items()})
    except ParameterError as exc:
        raise ParameterError(f'{source}: {exc}') from None
    return TwinParameterSet(params=params, settings=settings, given=tuple(model),
                            source=source)


def params_from_file(path: str | Path, node: str = 'twin', **overrides: Any) -> TwinParams:
    """:class:`TwinParams` of a ROS 2 parameters file, with flat-name overrides.

    Shorthand for ``load_twin_parameters(path, overrides, node=node).params`` (node settings
    in the file are accepted and ignored).
    """
    return load_twin_parameters(path, overrides, node=node).params


def yaml_literal(value: Any) -> str:
    """Write one YAML scalar / flow list that ROS reads back with the same type.

    Floats keep a ``.`` or an exponent (``3400.0``, ``1.0e-10``: ROS declares them DOUBLE);
    strings that YAML would type otherwise are quoted (``'off'``, ``'1.5'``). Also the value
    text of a ROS ``-p name:=value``.
    """
    import yaml

    if isinstance(value, float) and math.isfinite(value):
        text = repr(value)
        if 'e' in text and '.' not in text.split('e')[0]:
            base, exp = text.split('e')
            text = f'{base}.0e{exp}'
        return text
    text = yaml.safe_dump(value, default_flow_style=True, width=10**6).strip()
    if text.endswith('\n...'):
        text = text[:-4]
    elif text.endswith('...'):
        text = text[:-3].strip()
    return text


def format_parameters_file(values: Mapping[str, Any], node: str = 'twin',
                           header: str | None = None) -> str:
    """Write a ROS 2 parameters file (YAML text) setting ``values`` for ``node``.

    Parameters
    ----------
    values : mapping
        Flat parameter name -> value (float, int, bool, str or a list of them).
    node : str
        Top-level key (node name, ``/**`` for every node).
    header : str, optional
        Comment lines put at the top (``#`` added).

    Returns
    -------
    str
        Names nested by their ``.`` components (as ``config/twin_default.yaml``), units of the
        model parameters as comments; floats always written with a ``.`` or an exponent, so
        ROS declares them as DOUBLE. :func:`read_parameters_file` and ROS read it back
        unchanged.
    """
    out = []
    for line in (header or '').splitlines():
        out.append(f'# {line}'.rstrip())
    out += [f'{yaml_literal(node)}:', '  ros__parameters:']

    def emit(items, indent):
        groups: dict[str, list] = {}
        for parts, name, value in items:
            groups.setdefault(parts[0], []).append((parts, name, value))
        for head, group in groups.items():
            pad = ' ' * indent
            if all(len(p) > 1 for p, _n, _v in group):
                out.append(f'{pad}{yaml_literal(head)}:')
                emit([(p[1:], n, v) for p, n, v in group], indent + 2)
                continue
            for parts, name, value in group:   # a leaf (and maybe longer names beside it)
                key = '.'.join(parts)
                spec = PARAMETERS.get(name)
                unit = f'  # [{spec.unit}]' if spec is not None and spec.unit and \
                    spec.unit != '1' else ''
                out.append(f'{pad}{yaml_literal(key)}: {yaml_literal(value)}{unit}')

    emit([(name.split('.'), name, v) for name, v in values.items()], 4)
    return '\n'.join(out) + '\n'


__all__ = ['GRAVITY', 'PARAMETERS', 'ParamSpec', 'TwinParams', 'coerce', 'validate',
           'default_params', 'load_human_presets', 'human_preset', 'BACKREST_POSTURES',
           'TWIN_NODE_SETTINGS', 'ROS_NODE_SETTINGS', 'ParametersFile', 'read_parameters_file',
           'TwinParameterSet', 'load_twin_parameters', 'params_from_file',
           'format_parameters_file', 'yaml_literal', 'did_you_mean']
