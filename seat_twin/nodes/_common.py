"""Helpers shared by the graph's nodes (rclpy imported here, so only nodes import this module).

- QoS profiles of the graph's topics (reliable everywhere; deep queues on data topics so a burst
  is queued, not dropped; transient_local for latched status). Why each depth: ``docs/GRAPH.md``
  (section QoS).
- :class:`MessageCounter`: messages in/out per second, reported in every node's diagnostics
  (the message budget of the graph, see ``docs/GRAPH.md``).
- :func:`status`: a ``diagnostic_msgs/DiagnosticStatus`` from a dict, values written with
  ``repr`` so a float survives the string round trip exactly.
- :func:`run_node`: the Jazzy ``main()`` body (init, spin on the executor the node's
  ``executor`` setting names, Ctrl-C / SIGTERM, a last flush, destroy, ``try_shutdown``) with
  start-up errors reported by name instead of a traceback, and a ``node: <name>`` heartbeat on
  ``/diagnostics``; :func:`make_executor` builds ``events`` (``rclpy.experimental.
  EventsExecutor``, the default), ``single`` or ``multi``.
- :func:`die_with_parent`: a node process started by the launcher ends when the launcher dies
  (``prctl(PR_SET_PDEATHSIG)``), even after ``kill -9`` of the launcher.
- :func:`descriptor_for`: ``ParameterDescriptor`` of a model parameter from
  :data:`seat_twin.model.params.PARAMETERS`; :func:`declare_model_parameters` declares them
  all with their start-up values read by the one loader
  (:func:`seat_twin.model.params.load_twin_parameters`), :func:`node_param` one node setting;
  both accept an integer start-up value for a DOUBLE parameter (``stiffness: 3400`` in a
  parameters file), and :func:`accept_integers_for_doubles` does the same for later sets.
"""
from __future__ import annotations

import os
import signal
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
#: blocks (start-up under load) still receives them from the writer's history. 250 blocks =
#: 5 s of 20-sample blocks at 1 kHz (12.5 s of the 50-sample blocks of per-sample input): a
#: reader may stall that long without loss; each block kept costs the writer several kB
#: (500 made the twin's RSS grow 5.75 MiB in the 10-minute soak)
TWIN_BLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=250,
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
    """Return a steady clock for node timers.

    Diagnostics and flushes keep running when a node uses sim time and /clock stops (end of a
    bag).
    """
    return Clock(clock_type=STEADY)


def stamp_ns(header) -> int:
    """Header stamp -> integer ns."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def take_queued(sub, limit: int) -> list:
    """Take the messages already queued on ``sub`` (up to ``limit``) without the executor.

    One callback then handles a burst, instead of paying the executor's per-callback cost for
    every per-sample message (the same ``handle.take_message`` call rclpy's executors and
    ``wait_for_message`` make; the EventsExecutor finds the queue empty for the events of the
    messages taken here and skips them). Returns [] if this rclpy does not offer it.
    """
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


class SampleEncoder:
    """CDR bytes of one fixed-layout topic for a few samples at a time (per-sample publishing).

    :func:`seat_twin.bags.cdr.encode` builds N messages in one numpy pass; for the one or two
    samples an EventsExecutor callback usually carries, its fixed cost (~15 us a call, six
    topics per sample in the twin) dominates. Here the message of
    :func:`~seat_twin.bags.cdr.encode` with zero stamp and doubles is the template, and each
    sample only packs its stamp and its vector into a copy (``struct``), byte for byte the
    same message. Bursts longer than ``numpy_from`` go through ``encode`` itself.

    Parameters
    ----------
    msgtype : str
        One of :data:`seat_twin.bags.cdr.SUPPORTED_TYPES`.
    frame_id : str
        Header frame_id.
    start : int
        Index of the first double set (as ``encode_vectors``' ``start``).
    width : int
        Doubles set from ``start`` (1-3: x[, y[, z]]).
    """

    numpy_from = 16

    def __init__(self, msgtype: str, frame_id: str = '', start: int = 0, width: int = 1):
        import struct

        from seat_twin.bags.cdr import LAYOUTS, cdr_doubles_offset, encode

        self.msgtype, self.frame_id, self.start, self.width = msgtype, frame_id, start, width
        nd = len(LAYOUTS[msgtype])
        self.template = bytes(encode(msgtype, [0], [[0.0] * nd], frame_id)[0])
        self.off = cdr_doubles_offset(len(frame_id.encode('utf-8'))) + 8 * start
        self._stamp = struct.Struct('<iI').pack_into
        self._vec = struct.Struct('<' + 'd' * width).pack_into

    def one(self, sec: int, nanosec: int, *values: float) -> bytes:
        """Return the message of one sample (stamp as ``sec``, ``nanosec``; ``width`` values)."""
        b = bytearray(self.template)
        self._stamp(b, 4, sec, nanosec)
        self._vec(b, self.off, *values)
        return bytes(b)

    def encode(self, t_ns, *columns) -> list[bytes]:
        """Return one message per stamp (``columns``: ``width`` arrays of values)."""
        n = len(t_ns)
        if n >= self.numpy_from:
            from seat_twin.bags.cdr import encode_vectors

            buf = encode_vectors(self.msgtype, t_ns, *columns, start=self.start,
                                 frame_id=self.frame_id)
            raw, step = buf.tobytes(), buf.shape[1]
            return [raw[k * step:(k + 1) * step] for k in range(n)]
        out = []
        tl = [int(v) for v in t_ns]
        cols = [[float(v) for v in c] for c in columns]
        for k in range(n):
            b = bytearray(self.template)
            self._stamp(b, 4, tl[k] // 1_000_000_000, tl[k] % 1_000_000_000)
            self._vec(b, self.off, *[c[k] for c in cols])
            out.append(bytes(b))
        return out


class SampleDecoder:
    """Stamps and one double of a few CDR messages of one fixed-layout topic (per-sample input).

    :func:`seat_twin.bags.cdr.decode_stream` decodes a burst in one numpy pass; for the one
    message an EventsExecutor callback usually carries its fixed cost (~25 us) dominates. The
    layout of the first well-formed message (length, encapsulation, frame_id length) is
    learnt with :func:`seat_twin.bags.cdr.decode`; messages of that exact layout are then read
    with ``struct``, giving the same stamps and values. Bursts longer than ``numpy_from``, and
    any burst with a message of another layout, go through ``decode_stream`` itself (which
    also counts the undecodable ones).

    Parameters
    ----------
    msgtype : str
        One of :data:`seat_twin.bags.cdr.SUPPORTED_TYPES`.
    index : int
        Position of the double wanted (0 = ``accel.linear.x`` of AccelStamped).
    """

    numpy_from = 16

    def __init__(self, msgtype: str, index: int = 0) -> None:
        import struct

        self.msgtype, self.index = msgtype, index
        self._layout: tuple[int, bytes] | None = None   # (length, frame_id length bytes)
        self._off = 0
        self._stamp = struct.Struct('<iI').unpack_from
        self._value = struct.Struct('<d').unpack_from

    def _learn(self, raw: bytes) -> None:
        from seat_twin.bags.cdr import cdr_doubles_offset, decode

        if decode([raw], self.msgtype, [self.index]) is None:
            return
        strlen = int.from_bytes(raw[12:16], 'little')
        self._off = cdr_doubles_offset(max(strlen, 1) - 1) + 8 * self.index
        self._layout = (len(raw), bytes(raw[12:16]))

    def decode(self, raws) -> tuple:
        """Return ``(stamps_ns, values, n_bad)`` as :func:`~seat_twin.bags.cdr.decode_stream`."""
        import numpy as np

        from seat_twin.bags.cdr import decode_stream

        if raws and len(raws) < self.numpy_from:
            if self._layout is None:
                self._learn(raws[0])
            lay = self._layout
            if lay is not None:
                length, strlen = lay
                t, v = [], []
                for r in raws:
                    if len(r) != length or r[0] != 0 or r[1] != 1 or r[12:16] != strlen:
                        break
                    sec, nsec = self._stamp(r, 4)
                    t.append(sec * 1_000_000_000 + nsec)
                    v.append(self._value(r, self._off)[0])
                else:
                    return np.array(t, dtype=np.int64), np.array(v, dtype=np.float64), 0
        return decode_stream(raws, self.msgtype, self.index)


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


#: executors a node can spin on (node setting ``executor``); the first is the default
EXECUTORS = ('events', 'single', 'multi')

#: environment variable the launcher sets in every child: its own pid (see die_with_parent)
PARENT_PID_ENV = 'SEAT_TWIN_PARENT_PID'

_PR_SET_PDEATHSIG = 1


def die_with_parent(sig: int = signal.SIGTERM) -> bool:
    """End this process with ``sig`` when the launcher that started it dies.

    Parameters
    ----------
    sig : int
        Signal the kernel sends when the parent dies (default SIGTERM: the node shuts down
        cleanly, a recorder closes its bag with the footer).

    Returns
    -------
    bool
        True when the death signal was armed (the process was started by a launcher that set
        ``SEAT_TWIN_PARENT_PID``), False otherwise (started by hand: nothing to do).

    Notes
    -----
    ``prctl(PR_SET_PDEATHSIG)`` (Linux) through ``ctypes``: it holds across ``execve``, so it
    also covers the re-executed interpreter of the ROS wheels. It is armed here, in the child,
    because a ``preexec_fn`` in the launcher is unsafe while DDS threads run there. If the
    parent died before the signal was armed (the parent pid is no longer the one the launcher
    wrote), the process ends at once.
    """
    want = os.environ.get(PARENT_PID_ENV)
    if not want or not sys.platform.startswith('linux'):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if str(os.getppid()) != want:      # the launcher is already gone
        os.kill(os.getpid(), sig)
    return True


def make_executor(kind: str, context=None):
    """Build an rclpy executor by name.

    Parameters
    ----------
    kind : {'events', 'single', 'multi'}
        ``events``: ``rclpy.experimental.EventsExecutor`` (C++ event queue: p99 delivery
        latency 0.7 ms at 1 kHz against 23 ms for ``single``, see ``docs/GRAPH.md``);
        ``single``: ``SingleThreadedExecutor``; ``multi``: ``MultiThreadedExecutor`` with two
        threads (the nodes' callbacks share one mutually exclusive group, so they still run one
        at a time).
    context : rclpy.context.Context, optional
        Context of the executor (default: the global one).

    Returns
    -------
    rclpy.executors.Executor
        The executor (the EventsExecutor quacks like one).

    Raises
    ------
    ParameterError
        ``kind`` is not one of :data:`EXECUTORS`, or ``events`` is asked of an rclpy without
        ``rclpy.experimental`` (then choose ``single``).
    """
    from seat_twin.errors import ParameterError

    if kind == 'events':
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError as exc:
            raise ParameterError(f'executor events: this rclpy has no '
                                 f'rclpy.experimental.EventsExecutor ({exc}); set the node '
                                 "setting executor to 'single'", quantity='executor') from None
        return EventsExecutor(context=context)
    if kind == 'single':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor(context=context)
    if kind == 'multi':
        from rclpy.executors import MultiThreadedExecutor
        return MultiThreadedExecutor(num_threads=2, context=context)
    raise ParameterError(f'executor must be one of {list(EXECUTORS)}, got {kind!r}',
                         quantity='executor')


def process_stats(pid: int | None = None) -> dict[str, float]:
    """CPU time [s] and resident memory [bytes] of a process, from ``/proc`` (Linux).

    Parameters
    ----------
    pid : int, optional
        Process id (default: this process).

    Returns
    -------
    dict
        ``cpu_s`` (utime + stime), ``rss_bytes`` (VmRSS); empty where ``/proc`` is missing.
    """
    pid = os.getpid() if pid is None else pid
    out: dict[str, float] = {}
    try:
        with open(f'/proc/{pid}/stat') as f:
            rest = f.read().rsplit(')', 1)[1].split()
        out['cpu_s'] = (int(rest[11]) + int(rest[12])) / os.sysconf('SC_CLK_TCK')
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    out['rss_bytes'] = float(line.split()[1]) * 1024.0
                    break
    except (OSError, ValueError, IndexError):
        pass
    return out


class _Heartbeat:
    """The ``node: <fully qualified name>`` status every ``period_s`` on ``/diagnostics``.

    The launcher notices a node that stopped answering (SIGSTOP, a callback stuck) by the age
    of its heartbeat; the values (executor, pid, CPU, RSS, uptime) feed ``seat-twin monitor``
    and the soak benchmark.
    """

    def __init__(self, node, executor_kind: str, period_s: float = 1.0) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        self.node = node
        self.kind = executor_kind
        self.t0 = time.monotonic()
        self.beats = 0
        self.pub = node.create_publisher(DiagnosticArray, 'diagnostics', RESULT_QOS)
        self.timer = node.create_timer(period_s, self.beat, clock=steady_clock())

    def beat(self) -> None:
        self.beats += 1
        name = self.node.get_fully_qualified_name()
        vals = {'executor': self.kind, 'pid': os.getpid(), 'beats': self.beats,
                'uptime_s': round(time.monotonic() - self.t0, 3), **process_stats()}
        try:
            self.pub.publish(diagnostic_array(self.node, [status(f'node: {name}', name, vals)]))
        except Exception:  # noqa: BLE001 - context going down: nothing to report to
            pass


class _StopRequest:
    """SIGINT / SIGTERM set a flag; a second SIGINT raises KeyboardInterrupt.

    The spin loop ends on the flag and the context stays valid for the node's last flush.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old = {}
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._on)
            except ValueError:   # not the main thread: rclpy's own handlers stay
                pass

    def _on(self, signum, frame) -> None:
        if self.signum is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.signum = signum

    def restore(self) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def _wait_acked(node, budget_s: float) -> None:
    """Wait (at most ``budget_s`` in all) until the readers acknowledged the last messages.

    Destroying a node drops what its reliable writers still hold unacknowledged.
    """
    from rclpy.duration import Duration

    end = time.monotonic() + budget_s
    for pub in list(getattr(node, 'publishers', ())):
        left = end - time.monotonic()
        if left <= 0:
            return
        try:
            if pub.get_subscription_count():
                pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        except Exception:  # noqa: BLE001 - best effort on the way out
            pass


def freeze_startup_objects() -> int:
    """Exclude every object alive now from the cyclic garbage collector's collections.

    Returns
    -------
    int
        Objects frozen.

    Notes
    -----
    A node process holds ~150 000 objects after start-up (rclpy, numpy, scipy, numba, the
    message types); a full (generation 2) collection walks them all: 50-100 ms during which
    the callbacks stand still, a latency spike of every sample queued meanwhile (at 1 kHz,
    50-100 samples over the 5 ms target). Those objects live as long as the process, so
    ``gc.freeze()`` moves them to a permanent generation that collections skip (a constant
    time move, no collection: a collection here would itself stall a publishing thread that
    already runs, the excitation node's); what the node allocates later is collected as
    before.
    """
    import gc

    gc.freeze()
    return gc.get_freeze_count()


def run_node(factory: Callable[[], Any], args=None) -> int:
    """Jazzy node ``main()``: init, spin on the chosen executor, stop on Ctrl-C / SIGTERM.

    Parameters
    ----------
    factory : callable
        Builds the node (after ``rclpy.init``); usually the node class.
    args : list of str, optional
        Command line (``--ros-args …``); default ``sys.argv``.

    Returns
    -------
    int
        Exit code: 0 (stopped by a signal or the node asked to exit), 2 for a start-up error
        (printed as one line naming the parameter), or the node's ``exit_code``.

    Notes
    -----
    - The node setting ``executor`` (read-only, ``events`` | ``single`` | ``multi``, default
      ``events``) chooses the executor (:func:`make_executor`); a node may declare it itself.
    - Optional node hooks: ``start()`` is called once the node is on its executor;
      ``exit_requested`` (a ``threading.Event``) ends the spin loop; ``exit_code`` is returned;
      ``close()`` runs after the loop while the context is still valid (last block, last
      diagnostics), then the node is destroyed.
    - SIGINT and SIGTERM are handled here (not by rclpy), so the context stays valid for
      ``close()``; a second Ctrl-C interrupts a ``close()`` that hangs. The loop wakes at least
      every 0.1 s to notice them.
    - :func:`die_with_parent` is armed first: a node started by the launcher ends when the
      launcher dies.
    - Once the node is built, :func:`freeze_startup_objects` takes the
      start-up objects out of the garbage collector's full collections (no 50-100 ms pauses).
    """
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    from seat_twin.errors import SeatTwinError

    die_with_parent()
    stop = _StopRequest()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    executor = None
    code = 0
    label = getattr(factory, '__name__', 'node')
    try:
        node = factory()
        if node.has_parameter('executor'):
            kind = node.get_parameter('executor').value
        else:
            kind = node_param(node, 'executor', EXECUTORS[0],
                              'executor the node spins on: events (rclpy.experimental.'
                              'EventsExecutor) | single | multi', choices=EXECUTORS)
        executor = make_executor(kind)
        executor.add_node(node)
        _Heartbeat(node, kind)
        node.get_logger().info(f'spinning on the {kind} executor (pid {os.getpid()})')
        freeze_startup_objects()
        if hasattr(node, 'start'):
            node.start()
        done = getattr(node, 'exit_requested', None)
        while stop.signum is None and rclpy.ok() and not (done is not None and done.is_set()):
            executor.spin_once(timeout_sec=0.1)
        code = int(getattr(node, 'exit_code', 0) or 0)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (SeatTwinError, ParameterException) as exc:
        print(f'{label}: error: {exc}', file=sys.stderr)
        code = 2
    finally:
        try:
            if node is not None:
                try:
                    if hasattr(node, 'close'):
                        node.close()
                    _wait_acked(node, 1.0)   # the last messages reach their readers
                except Exception as exc:  # noqa: BLE001 - reported, the node still goes down
                    print(f'{label}: error while closing: {type(exc).__name__}: {exc}',
                          file=sys.stderr)
                if executor is not None:
                    try:
                        executor.shutdown()
                    except Exception:  # noqa: BLE001
                        pass
                node.destroy_node()
        finally:
            rclpy.try_shutdown()
            stop.restore()
    return code


def block_message(block):
    """``std_msgs/Float64MultiArray`` of a :class:`seat_twin.graph.blocks.Block`."""
    import array

    import numpy as np
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    from seat_twin.graph.blocks import layout

    dims, data = layout(block)
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=lab, size=n, stride=st) for lab, n, st in dims]
    # an array.array('d') is taken by the generated setter as is (a list is checked element
    # by element: ~0.1 us a value, 15 us for a 50-sample twin/block)
    msg.data = array.array('d', np.ascontiguousarray(data, dtype=np.float64).tobytes())
    return msg


# A node process started by the launcher ends when the launcher dies (also a node that does not
# go through run_node): armed as soon as a node module imports this one. Nothing happens in a
# process the launcher did not start (no SEAT_TWIN_PARENT_PID in its environment).
die_with_parent()
