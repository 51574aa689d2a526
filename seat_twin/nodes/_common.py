"""Helpers shared by the graph's nodes (rclpy imported here, so only nodes import this module).

- QoS profiles of the graph's topics (reliable everywhere; deep queues on data topics so a burst
  is queued, not dropped; transient_local for latched status).
- :class:`MessageCounter`: messages in/out per second, reported in every node's diagnostics
  (the message budget of the graph, see ``docs/GRAPH.md``).
- :func:`status`: a ``diagnostic_msgs/DiagnosticStatus`` from a dict, values written with
  ``repr`` so a float survives the string round trip exactly.
- :func:`run_node`: the Jazzy ``main()`` body (init, spin, Ctrl-C / SIGTERM, destroy,
  ``try_shutdown``) with start-up errors reported by name instead of a traceback.
- :func:`descriptor_for`: ``ParameterDescriptor`` of a model parameter from
  :data:`seat_twin.model.params.PARAMETERS`; :func:`declare_model_parameters` declares them
  all with their start-up values read by the one loader
  (:func:`seat_twin.model.params.load_twin_parameters`), :func:`node_param` one node setting;
  both accept an integer start-up value for a DOUBLE parameter (``stiffness: 3400`` in a
  parameters file), and :func:`accept_integers_for_doubles` does the same for later sets.
"""
from __future__ import annotations

import sys
import time
from typing import Any, Callable, Mapping

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: data topics between nodes (per-sample and blocks)
DATA_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2000,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
#: block topics (one message = many samples)
BLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=500,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
#: the twin's block topic: transient_local, so a subscriber matched a little after the first
#: blocks (start-up under load) still receives them from the writer's history
TWIN_BLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=500,
                            reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: low-rate results (Float64 values, diagnostics)
RESULT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
#: latched status (the last message is delivered to late subscribers)
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

STEADY = ClockType.STEADY_TIME


def steady_clock() -> Clock:
    """A steady clock for node timers: diagnostics and flushes keep running when a node uses
    sim time and /clock stops (end of a bag)."""
    return Clock(clock_type=STEADY)


def stamp_ns(header) -> int:
    """Header stamp -> integer ns."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def take_queued(sub, limit: int) -> list:
    """Messages already queued on ``sub`` (up to ``limit``), taken without going through the
    executor: one callback then handles a burst, instead of paying rclpy's per-callback wait-set
    cost for every per-sample message (the same ``handle.take_message`` call rclpy's executor
    and ``wait_for_message`` make). Returns [] if this rclpy does not offer it."""
    out = []
    try:
        with sub.handle:
            while len(out) < limit:
                info = sub.handle.take_message(sub.msg_type, sub.raw)
                if info is None:
                    break
                out.append(info[0])
    except Exception:  # noqa: BLE001 - destroyed handle or another rclpy: just no batching
        pass
    return out


class MessageCounter:
    """Counts messages (and samples) in and out; rates over the last report interval."""

    def __init__(self) -> None:
        self.msgs_in = 0
        self.msgs_out = 0
        self.samples_in = 0
        self._t0 = time.monotonic()
        self._last = (self._t0, 0, 0)
        self.rate_in = 0.0
        self.rate_out = 0.0

    def update_rates(self) -> None:
        now = time.monotonic()
        t, i, o = self._last
        dt = now - t
        if dt > 0:
            self.rate_in = (self.msgs_in - i) / dt
            self.rate_out = (self.msgs_out - o) / dt
        self._last = (now, self.msgs_in, self.msgs_out)

    def as_dict(self) -> dict:
        return {'msgs_in': self.msgs_in, 'msgs_out': self.msgs_out,
                'msgs_in_per_s': round(self.rate_in, 1), 'msgs_out_per_s': round(self.rate_out, 1)}


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return str(value)


def status(name: str, hardware_id: str, values: Mapping[str, Any], level: int = 0,
           message: str = 'OK'):
    """``DiagnosticStatus`` with ``values`` as KeyValue strings (floats via repr)."""
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

    st = DiagnosticStatus()
    st.level = bytes([int(level)])
    st.name = name
    st.hardware_id = hardware_id
    st.message = message
    st.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in values.items()]
    return st


def diagnostic_array(node, statuses):
    from diagnostic_msgs.msg import DiagnosticArray

    arr = DiagnosticArray()
    arr.header.stamp = Clock(clock_type=ClockType.SYSTEM_TIME).now().to_msg()
    arr.status = list(statuses)
    return arr


def descriptor_for(spec, read_only: bool = False):
    """Build the ``ParameterDescriptor`` of a :class:`seat_twin.model.params.ParamSpec`.

    Type, range (floats: ``floating_point_range``, rclpy then rejects out-of-range values by
    itself), meaning with the unit at the end of ``description`` (``… [N/m]``), range or
    choices in ``additional_constraints``.
    """
    from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType

    kind = {float: ParameterType.PARAMETER_DOUBLE, bool: ParameterType.PARAMETER_BOOL,
            str: ParameterType.PARAMETER_STRING}[spec.kind]
    unit = f' [{spec.unit}]' if spec.unit else ''
    d = ParameterDescriptor(name=spec.name, type=kind, description=spec.description + unit,
                            read_only=read_only)
    if spec.kind is float and (spec.low is not None or spec.high is not None):
        lo = spec.low if spec.low is not None else -1e308
        hi = spec.high if spec.high is not None else 1e308
        d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                     step=0.0)]
        d.additional_constraints = f'{lo} <= value <= {hi} {spec.unit}'.strip()
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return d


def parameter_overrides(node) -> dict[str, Any]:
    """Start-up values of a node's parameters (``--params-file``, ``-p name:=value``).

    Parameters
    ----------
    node : rclpy.node.Node
        The node, before it declares its parameters.

    Returns
    -------
    dict
        Parameter name -> value as ROS typed it (``3400`` is an int).

    Notes
    -----
    rclpy keeps these in ``Node._parameter_overrides`` (every release since Foxy) and has no
    public accessor; without it the dict is empty and ROS's own type check applies.
    """
    overrides = getattr(node, '_parameter_overrides', None) or {}
    return {name: getattr(prm, 'value', prm) for name, prm in overrides.items()}


def declare_model_parameters(node):
    """Declare every model parameter of the twin and return the validated set.

    Parameters
    ----------
    node : rclpy.node.Node
        The twin node, before it declares any model parameter.

    Returns
    -------
    TwinParams
        The start-up parameters.

    Raises
    ------
    ParameterError
        A start-up value that the one loader
        (:func:`seat_twin.model.params.load_twin_parameters`) rejects (wrong type, out of
        range, invalid set), naming the parameter.

    Notes
    -----
    Each parameter is declared with the type, range, unit and description of
    :data:`seat_twin.model.params.PARAMETERS`. The start-up values go through the same loader
    as every command's (so an integer is accepted for a float parameter and declared as
    DOUBLE) and are declared with ``ignore_override=True``: ROS never sees the raw value.
    """
    from seat_twin.model.params import PARAMETERS, load_twin_parameters

    given = {k: v for k, v in parameter_overrides(node).items() if k in PARAMETERS}
    loaded = load_twin_parameters(None, given,
                                  overrides_label=f'{node.get_name()} start-up parameter')
    flat = loaded.params.to_flat()
    for name, spec in PARAMETERS.items():
        node.declare_parameter(name, flat[name], descriptor_for(spec), ignore_override=True)
    return loaded.params


def accept_integers_for_doubles(node) -> None:
    """Convert an INTEGER value set on a DOUBLE parameter of ``node`` to DOUBLE.

    Installs a pre-set callback, so ``ros2 param set /twin suspension.stiffness 3400`` (an
    integer) sets 3400.0 instead of being rejected with "expecting type DOUBLE"; the on-set
    callback then validates the converted value.
    """
    from rcl_interfaces.msg import ParameterType
    from rclpy.parameter import Parameter

    def convert(parameters):
        out = []
        for prm in parameters:
            if prm.type_ == Parameter.Type.INTEGER and node.has_parameter(prm.name) and \
                    node.describe_parameter(prm.name).type == ParameterType.PARAMETER_DOUBLE:
                prm = Parameter(prm.name, Parameter.Type.DOUBLE, float(prm.value))
            out.append(prm)
        return out

    node.add_pre_set_parameters_callback(convert)


def node_param(node, name: str, default: Any, description: str, read_only: bool = True,
               choices: tuple[str, ...] | None = None, low: float | None = None,
               high: float | None = None):
    """Declare one of a node's own (non-model) parameters and return its value.

    An integer start-up value for a float setting (``sample_rate_hz: 500``) is declared as
    its float.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    d = ParameterDescriptor(description=description, read_only=read_only)
    if isinstance(default, float) and (low is not None or high is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=float(low if low is not None else -1e308),
            to_value=float(high if high is not None else 1e308), step=0.0)]
    elif isinstance(default, int) and not isinstance(default, bool) and \
            (low is not None or high is not None):
        d.integer_range = [IntegerRange(from_value=int(low if low is not None else -2**62),
                                        to_value=int(high if high is not None else 2**62),
                                        step=1)]
    if choices:
        d.additional_constraints = 'one of: ' + ', '.join(choices)
    given = parameter_overrides(node).get(name)
    if isinstance(default, float) and isinstance(given, int) and not isinstance(given, bool):
        value = node.declare_parameter(name, float(given), d, ignore_override=True).value
    else:
        value = node.declare_parameter(name, default, d).value
    if choices and value not in choices:
        from seat_twin.errors import ParameterError
        raise ParameterError(f'{node.get_name()}: parameter {name} must be one of '
                             f'{list(choices)}, got {value!r}')
    return value


def run_node(factory: Callable[[], Any], args=None) -> int:
    """Jazzy node ``main()``: ``rclpy.init``, spin, Ctrl-C / SIGTERM ends it, destroy the node,
    ``try_shutdown``. A :class:`~seat_twin.errors.SeatTwinError` or rclpy parameter error at
    start-up is printed as one line naming the parameter and gives exit code 2. A node may end
    the spin itself (``node.context.try_shutdown()``); its ``exit_code`` attribute, if any, is
    the exit code."""
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException

    from seat_twin.errors import SeatTwinError

    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = factory()
        rclpy.spin(node)
        code = int(getattr(node, 'exit_code', 0) or 0)   # a node that ended itself (status)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (SeatTwinError, ParameterException) as exc:
        print(f'{getattr(factory, "__name__", "node")}: error: {exc}', file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            try:
                node.close()
            except Exception:  # noqa: BLE001 - best effort on the way out
                pass
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def block_message(block):
    """``std_msgs/Float64MultiArray`` of a :class:`seat_twin.graph.blocks.Block`."""
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    from seat_twin.graph.blocks import layout

    dims, data = layout(block)
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=lab, size=n, stride=st) for lab, n, st in dims]
    msg.data = data.tolist()
    return msg
