"""Start, watch and stop the twin graph as separate processes (``seat-twin launch``, ``demo``).

There is no ``ros2 launch`` in the PyPI wheels, so this module is the launcher:

1. one rclpy node inside the launcher (*watcher*) follows ``diagnostics`` (every node's
   statuses and its ``node: <name>`` heartbeat) and the latched ``excitation/done``;
2. ``twin``, ``seat`` and ``constraints`` (and the recorder, :mod:`seat_twin.launch.recorder`,
   with ``--record``) start as ``python -m seat_twin.nodes.<name> --ros-args --params-file
   config/graph.yaml --params-file <twin parameters> -p … -r …``, each in its own session (a
   terminal Ctrl-C reaches the launcher only, which then stops them in order) and each armed to
   end when the launcher dies (``PR_SET_PDEATHSIG``, :func:`seat_twin.nodes._common.
   die_with_parent`: ``kill -9`` of the launcher leaves no node running and the recorder
   closes its bag);
3. when every subscription of the graph is matched, the ``excitation`` node starts (bag replay
   at ``rate``, block transport ``excitation/block``, ``wait_for_subscribers``);
4. at the end of the data (``excitation/done`` = true) the launcher waits until the ``seat``
   node has evaluated every sample the twin integrated, then stops the nodes (SIGINT, after
   ``sigint_timeout_s`` SIGTERM, after ``sigterm_timeout_s`` SIGKILL; a stopped process gets
   SIGCONT first) and then the recorder. Ctrl-C (SIGINT) or SIGTERM of the launcher does the
   same at once (exit status 130).

Watching while it runs
    - progress on stderr every ``progress_period_s`` (samples done / total, elapsed, SEAT so
      far, input state), off under ``--json`` unless asked;
    - the input: ``waiting`` (no sample yet), ``ok``, ``stale`` (no sample for ``stale_s``),
      ``dead`` (none within ``input_timeout_s`` of the start: the run ends with the error naming
      the topic, exit 2, no NaN summary), ``ended`` (end of the bag). The twin's ``twin: input``
      status (``input_state``, ``data_age_s``, ``samples_lost``) is used when it has them,
      otherwise the launcher derives them from the counters;
    - every node's heartbeat (``node: <name>`` status, 1 s): a node silent for ``hung_s``
      while its process lives is reported (with its process state, e.g. stopped by SIGSTOP);
      silent for ``hung_timeout_s`` it fails the run (exit 2);
    - the recorder: a write that fails (disk full) ends the run with its error (exit 2), the
      summary still printed and the bag closed with its footer.

End-of-data limit
    From the bag's real duration and the replay rate: ``30 s + 1.25 x duration / rate`` of
    wall time after the data started (a 600 s record at 200 Hz gets 780 s at rate 1).

``--rig``: no bag replay (unless a bag is given, then it is replayed onto ``rig/floor_accel``);
the twin integrates ``rig/floor_accel`` (per-sample input) and the ``seat`` node evaluates two
sources side by side: ``twin`` (the twin's block) and ``rig`` (``rig/floor_accel``,
``rig/seat_accel``, ``rig/backrest_accel``). It runs until Ctrl-C or ``duration_s``; in rig
mode every missing stamp is a lost sample.

``--namespace NAME``: every node, topic and service of the graph under ``/NAME`` (the rig topics
become ``/NAME/rig/*``), so two graphs on one network never cross.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from seat_twin.errors import SeatTwinError
from seat_twin.launch.signals import install_stop_signals, restore_signals
from seat_twin.model.params import load_twin_parameters, yaml_literal
from seat_twin.model.stepper import check_integrable

GRAPH_NODES = ('twin', 'seat', 'constraints')
INPUT_STATES = ('waiting', 'ok', 'stale', 'dead', 'ended')
EXIT_OK, EXIT_LOST, EXIT_ERROR, EXIT_INTERRUPTED = 0, 1, 2, 130


class GraphError(SeatTwinError, RuntimeError):
    """The graph could not start, lost a node, or did not finish in time."""


@dataclass
class LaunchOptions:
    """What to run. Paths may be str or Path; ``None`` = default."""

    bag: str | None = None                    # default: the bundled default ride
    topic: str = '/floor/accel'               # excitation topic of the bag (AccelStamped / Imu)
    params: str | None = None                 # twin parameters (ROS 2 YAML); default: defaults
    param_overrides: dict[str, str] = field(default_factory=dict)  # -p NAME=VALUE of the twin
    graph_config: str | None = None           # node settings; default config/graph.yaml
    rate: float = 1.0                         # replay speed factor
    rig: bool = False
    record: str | None = None                 # output bag directory (must not exist)
    record_topics: tuple[str, ...] | None = None
    per_sample: str = 'auto'                  # per-sample topics: on | off | auto (on if rate<=1)
    block_size: int = 50
    duration_s: float | None = None           # stop after this wall time (rig mode)
    namespace: str | None = None              # ROS namespace of the whole graph
    executor: str | None = None               # events | single | multi (None: the nodes' own)
    node_args: dict[str, list[str]] = field(default_factory=dict)  # extra --ros-args per node
    log_dir: str | None = None
    startup_timeout_s: float = 40.0
    drain_timeout_s: float = 60.0
    run_timeout_s: float | None = None        # overall limit of the data phase (None: bag-based)
    input_timeout_s: float = 5.0              # no sample within this -> dead input
    stale_s: float = 1.0                      # no new sample for this long -> stale
    hung_s: float = 5.0                       # heartbeat older than this -> reported
    hung_timeout_s: float = 30.0              # heartbeat older than this -> the run fails
    quiet_s: float = 2.0
    sigint_timeout_s: float = 10.0
    sigterm_timeout_s: float = 3.0
    progress: bool = False                    # progress lines on stderr
    progress_period_s: float = 2.0
    echo_logs: bool = False                   # node logs also to stderr


@dataclass
class NodeProcess:
    """One process of the graph, its log and how it ended."""

    name: str
    cmd: list[str]
    log_path: Path
    proc: subprocess.Popen | None = None
    returncode: int | None = None
    how_stopped: str = ''
    silent_max_s: float = 0.0                 # longest heartbeat silence seen
    hangs: int = 0                            # times it went silent for more than hung_s
    hung_since: float | None = None

    def log_tail(self, n: int = 25) -> str:
        """Return the last ``n`` lines of the node's log."""
        try:
            lines = self.log_path.read_text(errors='replace').splitlines()
        except OSError:
            return '(no log)'
        return '\n'.join(lines[-n:])

    def state(self) -> str:
        """Process state from ``/proc`` (``running``, ``sleeping``, ``stopped`` …)."""
        try:
            with open(f'/proc/{self.proc.pid}/stat') as f:
                code = f.read().rsplit(')', 1)[1].split()[0]
        except (OSError, IndexError, AttributeError):
            return 'unknown'
        return {'R': 'running', 'S': 'sleeping', 'D': 'in disk wait', 'T': 'stopped (SIGSTOP?)',
                't': 'stopped by a debugger', 'Z': 'zombie'}.get(code, code)


def _float_arg(v: float) -> str:
    """Return a ROS ``-p`` double literal (``20`` would be read as an integer)."""
    s = repr(float(v))
    return s if ('.' in s or 'e' in s or 'n' in s) else s + '.0'


def node_command(module: str, params_files: list[str], params: dict[str, str],
                 remaps: dict[str, str] | None = None, extra: list[str] | None = None,
                 package: str = 'seat_twin.nodes') -> list[str]:
    """``python -m seat_twin.nodes.<module> --ros-args --params-file … -p k:=v -r a:=b``."""
    cmd = [sys.executable, '-m', f'{package}.{module}', '--ros-args']
    for f in params_files:
        cmd += ['--params-file', str(f)]
    for k, v in params.items():
        cmd += ['-p', f'{k}:={v}']
    for a, b in (remaps or {}).items():
        cmd += ['-r', f'{a}:={b}']
    return cmd + list(extra or [])


def _parse(value: str):
    if value in ('true', 'false'):
        return value == 'true'
    try:
        iv = int(value)
        return iv
    except ValueError:
        pass
    try:
        return float(value)
    except ValueError:
        return value


def normalise_namespace(ns: str | None) -> str:
    """``'rig_a'`` -> ``'/rig_a'``; ``None`` / ``''`` / ``'/'`` -> ``''`` (the root).

    Raises
    ------
    GraphError
        A name ROS does not accept (letters, digits, ``_`` and ``/`` only, no leading digit).
    """
    import re

    if not ns or ns == '/':
        return ''
    ns = '/' + ns.strip('/')
    for part in ns.split('/')[1:]:
        if not re.fullmatch(r'[A-Za-z_][A-Za-z0-9_]*', part):
            raise GraphError(f'--namespace {ns!r}: each part must start with a letter or _ and '
                             'hold letters, digits and _ only')
    return ns


class Watcher:
    """The launcher's own rclpy node: diagnostics, heartbeats, end of data."""

    def __init__(self, namespace: str = '') -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from std_msgs.msg import Bool

        from seat_twin.nodes import _common as C

        self.ctx = Context()
        rclpy.init(context=self.ctx, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f'seat_twin_launcher_{os.getpid()}',
                                      namespace=namespace or '/', context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.status: dict[str, dict] = {}      # latest DiagnosticStatus values by name
        self.status_level: dict[str, int] = {}
        self.status_message: dict[str, str] = {}
        self.status_wall: dict[str, float] = {}  # monotonic arrival time of each status name
        self.done = None                        # None, False (started), True (end of data)
        self.done_wall = None
        self.samples_in_changed: float | None = None   # when twin samples_in last grew
        self._samples_in = -1
        self.node.create_subscription(DiagnosticArray, 'diagnostics', self._on_diag,
                                      C.RESULT_QOS)
        self.node.create_subscription(Bool, 'excitation/done', self._on_done, C.LATCHED_QOS)

    def _on_diag(self, msg) -> None:
        now = time.monotonic()
        for st in msg.status:
            vals = {kv.key: _parse(kv.value) for kv in st.values}
            self.status[st.name] = vals
            self.status_level[st.name] = st.level[0] if isinstance(st.level, bytes) else st.level
            self.status_message[st.name] = st.message
            self.status_wall[st.name] = now
            if st.name == 'twin: input':
                n = int(vals.get('samples_in', 0) or 0)
                if n != self._samples_in:
                    if n > self._samples_in >= 0 or (n > 0 and self._samples_in < 0):
                        self.samples_in_changed = now
                    self._samples_in = n

    def _on_done(self, msg) -> None:
        self.done = bool(msg.data)
        if self.done:
            self.done_wall = time.monotonic()

    def spin(self, seconds: float) -> None:
        """Handle what arrives for ``seconds``."""
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            self.executor.spin_once(timeout_sec=max(0.0, min(left, 0.05)))
            if left <= 0:
                break

    def count_subscribers(self, topic: str) -> int:
        """Subscriptions of ``topic`` (relative names in the graph's namespace)."""
        return self.node.count_subscribers(topic)

    def node_names(self) -> set[str]:
        """Fully qualified names of the nodes on the graph."""
        return {('/' if ns == '/' else ns + '/') + n
                for n, ns in self.node.get_node_names_and_namespaces()}

    def close(self) -> None:
        """Destroy the node and shut its context down."""
        import rclpy

        try:
            self.executor.shutdown()
            self.node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self.ctx)


class _Progress:
    """Progress lines on stderr (redrawn in place on a terminal, else one line per period)."""

    def __init__(self, enabled: bool, period_s: float) -> None:
        self.enabled = enabled
        self.period_s = period_s
        self.tty = enabled and sys.stderr.isatty()
        self._next = 0.0
        self._open = False

    def say(self, text: str) -> None:
        """Print a one-off line (start-up steps)."""
        if not self.enabled:
            return
        self.end_line()
        print(f'seat-twin graph: {text}', file=sys.stderr, flush=True)

    def tick(self, text_fn, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now < self._next:
            return
        self._next = now + self.period_s
        text = text_fn()
        if self.tty:
            sys.stderr.write('\r\x1b[2K' + text)
            self._open = True
        else:
            sys.stderr.write(text + '\n')
        sys.stderr.flush()

    def end_line(self) -> None:
        if self._open:
            sys.stderr.write('\n')
            sys.stderr.flush()
            self._open = False


class GraphLauncher:
    """Runs the graph once (see the module docstring); :meth:`run` returns the result dict."""

    def __init__(self, opts: LaunchOptions) -> None:
        from seat_twin.resources import bags_dir, config_path

        self.opts = opts
        if opts.rate <= 0 or not math.isfinite(opts.rate):
            raise GraphError(f'--rate must be a finite number > 0, got {opts.rate}')
        if opts.executor is not None:
            from seat_twin.nodes._common import EXECUTORS
            if opts.executor not in EXECUTORS:
                raise GraphError(f'--executor must be one of {list(EXECUTORS)}, got '
                                 f'{opts.executor!r}')
        if not (opts.input_timeout_s > 0):
            raise GraphError(f'--input-timeout must be > 0 s, got {opts.input_timeout_s}')
        self.ns = normalise_namespace(opts.namespace)
        self.graph_config = Path(opts.graph_config) if opts.graph_config else \
            config_path('graph')
        self.params_file = Path(opts.params) if opts.params else None
        # the twin's parameters through the one loader, before anything else
        self.twin_parameters = load_twin_parameters(self.params_file, opts.param_overrides,
                                                    overrides_label='-p')
        fs = self.twin_parameters.settings.get('sample_rate_hz')
        check_integrable(self.twin_parameters.params, float(fs) if fs else None)
        if not self.graph_config.is_file():
            raise GraphError(f'graph config file {self.graph_config} does not exist')
        if opts.bag is None and not opts.rig:
            from seat_twin.bags.synth import DEFAULT_BAG
            self.bag = bags_dir() / DEFAULT_BAG
        else:
            self.bag = Path(opts.bag) if opts.bag else None
        if self.bag is not None and not self.bag.exists():
            raise GraphError(f'--bag {self.bag} does not exist')
        per_sample = opts.per_sample
        if per_sample == 'auto':
            per_sample = 'on' if opts.rate <= 1.0 else 'off'
        if per_sample not in ('on', 'off'):
            raise GraphError(f'per-sample topics: expected on | off | auto, got '
                             f'{opts.per_sample!r}')
        self.per_sample = per_sample == 'on'
        self.record = Path(opts.record) if opts.record else None
        if self.record is not None:
            _check_record_path(self.record)
        self.log_dir = Path(opts.log_dir or tempfile.mkdtemp(prefix='seat_twin_graph_'))
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.twin_params_file = self._write_twin_parameters()
        self.procs: dict[str, NodeProcess] = {}
        self.recorder: NodeProcess | None = None
        self.watcher: Watcher | None = None
        self.bag_info: dict | None = None
        self.expected_samples: int | None = None
        self.error: str | None = None           # why the run failed (printed, exit 2)
        self.input_error: str | None = None     # dead input (printed, exit 2)
        self.warnings: list[str] = []
        self.stalls: list[float] = []           # lengths of the input stalls [s]
        self._stall_since: float | None = None
        self._t_data: float | None = None
        self._stopping = False
        self.timing: dict[str, float] = {}
        self._t0 = time.monotonic()
        self.progress = _Progress(opts.progress, opts.progress_period_s)

    def _mark(self, what: str) -> None:
        self.timing[what] = round(time.monotonic() - self._t0, 3)

    # ------------------------------------------------------------------ names
    def topic(self, rel: str) -> str:
        """Absolute name of a graph topic (``twin/block`` -> ``/NS/twin/block``)."""
        return f'{self.ns}/{rel.lstrip("/")}'

    @property
    def input_topic(self) -> str:
        """The twin's input topic (absolute)."""
        if self.opts.rig:
            return self.topic('rig/floor_accel')
        return self.topic('excitation/block')

    # ------------------------------------------------------------------ commands
    def _write_twin_parameters(self) -> Path:
        """Write the twin's parameters file of this run (in the log directory).

        Every model parameter typed by the table (so ``stiffness: 3400`` reaches the node as
        the DOUBLE 3400.0) and the node settings of ``--params``; the ``-p`` node settings go
        on the command line (they win there).
        """
        from seat_twin.model.params import PARAMETERS, format_parameters_file

        tp = self.twin_parameters
        from_file = {k: v for k, v in tp.settings.items()
                     if k not in (self.opts.param_overrides or {})}
        values = {**tp.params.to_flat(), **from_file}
        path = self.log_dir / 'twin_parameters.yaml'
        path.write_text(format_parameters_file(
            values, 'twin', header=f'twin parameters of this run, from {tp.source} '
                                   f'(written by the launcher; {len(PARAMETERS)} model '
                                   'parameters)'))
        return path

    def _files(self, node: str = '') -> list[str]:
        if node == 'twin':
            return [str(self.graph_config), str(self.twin_params_file)]
        files = [str(self.graph_config)]
        if self.params_file is not None:   # its sections for the other nodes
            files.append(str(self.params_file))
        return files

    def record_topics(self) -> list[str]:
        """Topics the recorder takes (relative to the graph's namespace)."""
        from seat_twin.launch.recorder import DEFAULT_TOPICS, RIG_TOPICS

        if self.opts.record_topics:
            return list(self.opts.record_topics)
        topics = list(DEFAULT_TOPICS)
        if self.opts.rig:
            topics = [t for t in topics if not t.startswith('excitation')] + list(RIG_TOPICS)
        return topics

    def commands(self) -> dict[str, list[str]]:
        """Return the command line of every node process (without starting anything)."""
        o = self.opts
        files = self._files()
        ps = 'true' if self.per_sample else 'false'
        cmds = {}
        common_p: dict[str, str] = {}
        if o.executor:
            common_p['executor'] = o.executor
        twin_p = {'publish_samples': ps, **common_p}
        twin_r = {}
        seat_p = dict(common_p)
        cons_p = dict(common_p)
        ns_r = {'__ns': self.ns} if self.ns else {}
        if o.rig:
            twin_p.update({'input': 'sample', 'block_size': str(int(o.block_size)),
                           'loss_from_stamps': 'true'})   # a rig DAQ: missing stamps are lost
            twin_r['excitation'] = self.topic('rig/floor_accel')
            seat_p['sources'] = "['twin','rig']"
            if self.ns:
                seat_p.update({'rig.base_topic': self.topic('rig/floor_accel'),
                               'rig.seat_topic': self.topic('rig/seat_accel'),
                               'rig.back_topic': self.topic('rig/backrest_accel')})
        if self.ns:
            cons_p['twin_node'] = self.topic('twin')
        for name in self.twin_parameters.settings:   # node settings given with -p win
            if name in (o.param_overrides or {}):
                twin_p[name] = yaml_literal(self.twin_parameters.settings[name])
        cmds['twin'] = node_command('twin', self._files('twin'), twin_p, {**twin_r, **ns_r},
                                    o.node_args.get('twin'))
        cmds['seat'] = node_command('seat', files, seat_p, ns_r or None,
                                    o.node_args.get('seat'))
        cmds['constraints'] = node_command('constraints', files, cons_p, ns_r or None,
                                           o.node_args.get('constraints'))
        if self.bag is not None:
            exc_p = {'source': 'bag', 'bag_path': str(self.bag), 'bag_topic': o.topic,
                     'rate': _float_arg(o.rate),
                     'block_size': str(int(o.block_size)),
                     'publish_samples': 'true' if (self.per_sample or o.rig) else 'false',
                     **common_p}
            exc_r = {}
            if o.rig:
                exc_p['block_size'] = '0'
                exc_p['wait_for_subscribers'] = '2'   # the twin and the seat node's rig source
                exc_r['excitation'] = self.topic('rig/floor_accel')
            cmds['excitation'] = node_command('excitation', files, exc_p, {**exc_r, **ns_r},
                                              o.node_args.get('excitation'))
        if self.record is not None:
            topics = '[' + ','.join(f"'{t}'" for t in self.record_topics()) + ']'
            rec_p = {'path': str(self.record), 'topics': topics,
                     'result_file': str(self.log_dir / 'recorder.json'), **common_p}
            cmds['recorder'] = node_command('recorder', [], rec_p, ns_r or None,
                                            o.node_args.get('recorder'),
                                            package='seat_twin.launch')
        return cmds

    # ------------------------------------------------------------------ processes
    def _spawn(self, name: str, cmd: list[str]) -> NodeProcess:
        from seat_twin.nodes._common import PARENT_PID_ENV

        log_path = self.log_dir / f'{name}.log'
        logf = open(log_path, 'wb')
        env = dict(os.environ)
        env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
        env['PYTHONUNBUFFERED'] = '1'
        env[PARENT_PID_ENV] = str(os.getpid())   # the child ends when the launcher dies
        proc = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)
        logf.close()
        np_ = NodeProcess(name, cmd, log_path, proc)
        if name == 'recorder':
            self.recorder = np_
        else:
            self.procs[name] = np_
        return np_

    def _all_procs(self) -> list[NodeProcess]:
        return list(self.procs.values()) + ([self.recorder] if self.recorder else [])

    def _check_alive(self) -> None:
        if self._stopping:
            return
        for np_ in self._all_procs():
            rc = np_.proc.poll()
            if rc is not None:
                np_.returncode = rc
                raise GraphError(f'node {np_.name} exited with status {rc} while the graph was '
                                 f'running; end of its log ({np_.log_path}):\n{np_.log_tail()}')
        self._check_heartbeats()
        self._check_recorder()

    def _heartbeat_age(self, name: str) -> float | None:
        """Seconds since the last ``node: <name>`` status (None before the first)."""
        w = self.watcher
        key = f'node: {self.topic(name)}'
        t = w.status_wall.get(key) if w is not None else None
        return None if t is None else time.monotonic() - t

    def _check_heartbeats(self) -> None:
        o = self.opts
        for np_ in self._all_procs():
            age = self._heartbeat_age(np_.name)
            if age is None:
                continue
            np_.silent_max_s = max(np_.silent_max_s, age)
            if age > o.hung_s:
                if np_.hung_since is None:
                    np_.hung_since = time.monotonic() - age
                    np_.hangs += 1
                    msg = (f'node {np_.name} (pid {np_.proc.pid}) has not answered for '
                           f'{age:.1f} s (no heartbeat on diagnostics); process state: '
                           f'{np_.state()}')
                    self.warnings.append(msg)
                    self.progress.end_line()
                    print(f'seat-twin graph: warning: {msg}', file=sys.stderr, flush=True)
                if age > o.hung_timeout_s:
                    raise GraphError(f'node {np_.name} (pid {np_.proc.pid}) hung: no heartbeat '
                                     f'for {age:.1f} s (process state: {np_.state()}); end of '
                                     f'its log ({np_.log_path}):\n{np_.log_tail(8)}')
            elif np_.hung_since is not None:
                gone = time.monotonic() - np_.hung_since
                np_.hung_since = None
                msg = f'node {np_.name} answers again after {gone:.1f} s'
                self.warnings.append(msg)
                self.progress.end_line()
                print(f'seat-twin graph: {msg}', file=sys.stderr, flush=True)

    def _check_recorder(self) -> None:
        st = self.watcher.status.get('recorder') if self.watcher else None
        if st and st.get('error'):
            raise GraphError(str(st['error']))

    def _wait(self, cond, timeout_s: float, what: str) -> None:
        t0 = time.monotonic()
        deadline = t0 + timeout_s
        next_say = t0 + 5.0
        while not cond():
            self._check_alive()
            if time.monotonic() > next_say:   # never silent while the graph comes up
                next_say += 5.0
                self.progress.say(f'waiting for {what} ({time.monotonic() - t0:.0f} s)')
            if time.monotonic() > deadline:
                logs = '\n'.join(f'--- {p.name} ({p.log_path}):\n{p.log_tail(8)}'
                                 for p in self._all_procs())
                raise GraphError(f'{what} not reached within {timeout_s:.0f} s\n{logs}')
            self.watcher.spin(0.05)

    def _signal_all(self, procs: list[NodeProcess]) -> None:
        """SIGINT, then SIGTERM, then SIGKILL after the timeouts (SIGCONT first)."""
        o = self.opts
        live = [p for p in procs if p.proc.poll() is None]
        for p in live:   # a stopped (SIGSTOP) process handles nothing until continued
            try:
                p.proc.send_signal(signal.SIGCONT)
            except ProcessLookupError:
                pass
        for sig, timeout, label in ((signal.SIGINT, o.sigint_timeout_s, 'SIGINT'),
                                    (signal.SIGTERM, o.sigterm_timeout_s, 'SIGTERM'),
                                    (signal.SIGKILL, 5.0, 'SIGKILL')):
            if not live:
                break
            for p in live:
                try:
                    p.proc.send_signal(sig)
                    p.how_stopped = label
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + timeout
            while live and time.monotonic() < deadline:
                if self.watcher is not None:
                    self.watcher.spin(0.05)
                else:
                    time.sleep(0.05)
                live = [p for p in live if p.proc.poll() is None]
        for p in procs:
            p.returncode = p.proc.poll()

    def stop(self) -> None:
        """Stop the graph's nodes, then the recorder (it records their last messages)."""
        self._stopping = True
        self._signal_all(list(self.procs.values()))
        if self.recorder is not None:
            self._signal_all([self.recorder])
        self._mark('stopped')

    # ------------------------------------------------------------------ run
    def _read_bag_info(self) -> dict | None:
        """Read samples, real duration [s] and rate [Hz] of the bag's excitation topic."""
        if self.bag is None:
            return None
        try:   # exactly the samples the excitation node publishes (bags.playback)
            from seat_twin.bags.io import read_series
            from seat_twin.bags.playback import replay_plan
            plan = replay_plan(read_series(self.bag, self.opts.topic))
        except Exception as exc:  # noqa: BLE001 - the excitation node reports a bad bag itself
            self.warnings.append(f'could not read {self.bag} {self.opts.topic} to plan the run '
                                 f'({exc}); end of data is awaited for 1 h')
            return None
        n = plan.n
        dur = float(plan.play_ns[-1] - plan.play_ns[0]) * 1e-9 if n > 1 else 0.0
        fs = (n - 1) / dur if dur > 0 else math.nan
        return {'samples': n, 'duration_s': dur, 'fs_hz': fs}

    def _end_limit_s(self) -> float:
        """Wall time allowed for the data phase: the bag's duration at the replay rate."""
        o = self.opts
        if o.run_timeout_s is not None:
            return o.run_timeout_s
        if self.bag_info is None:
            return 3600.0
        return 30.0 + 1.25 * self.bag_info['duration_s'] / o.rate

    def _twin(self) -> dict:
        return self.watcher.status.get('twin: input', {}) if self.watcher else {}

    def _seat_samples(self) -> int:
        return int(self.watcher.status.get('seat: twin', {}).get('samples', 0) or 0)

    def _twin_integrated(self) -> int:
        t = self._twin()
        return int(t.get('samples_integrated', t.get('samples_out', 0)) or 0)

    def input_state(self) -> tuple[str, float | None]:
        """Return the input's state and data age [s] (the twin's own when it reports them)."""
        twin = self._twin()
        w = self.watcher
        if w is not None and w.done is True and not self.opts.rig:
            return 'ended', None
        state = twin.get('input_state')
        age = twin.get('data_age_s')
        if isinstance(state, str) and state in INPUT_STATES:
            return state, (float(age) if isinstance(age, (int, float)) else None)
        # derived here: from when the twin's samples_in last grew
        now = time.monotonic()
        if w is None or w.samples_in_changed is None:
            return ('dead' if self._dead_for() > self.opts.input_timeout_s else 'waiting'), None
        age = now - w.samples_in_changed
        return ('stale' if age > self.opts.stale_s else 'ok'), age

    def _watch_input(self) -> None:
        """Dead input ends the run; stalls are counted (and reported as they happen)."""
        state, age = self.input_state()
        now = time.monotonic()
        if state == 'dead' and not self._twin_integrated() and self._dead_for() > (
                self.opts.input_timeout_s if self._rig_only() else
                max(self.opts.input_timeout_s, 20.0)):
            self.input_error = (f'no data on {self.input_topic} within '
                                f'{self.opts.input_timeout_s:g} s (input dead); is the '
                                f'publisher running on ROS_DOMAIN_ID='
                                f'{os.environ.get("ROS_DOMAIN_ID", "0")}'
                                f'{" under namespace " + self.ns if self.ns else ""}?')
            raise GraphError(self.input_error)
        if state in ('stale', 'dead'):
            if self._stall_since is None:
                self._stall_since = now - (age or 0.0)
                self.progress.end_line()
                print(f'seat-twin graph: input {self.input_topic} STALE: no sample for '
                      f'{age or 0.0:.1f} s', file=sys.stderr, flush=True)
        elif self._stall_since is not None:
            gone = now - self._stall_since
            self.stalls.append(gone)
            self._stall_since = None
            self.progress.end_line()
            print(f'seat-twin graph: input {self.input_topic} back after {gone:.1f} s',
                  file=sys.stderr, flush=True)

    def _rig_only(self) -> bool:
        """Rig mode without a bag replay: the input comes from outside the graph."""
        return self.opts.rig and 'excitation' not in self.procs

    def _dead_for(self) -> float:
        """Seconds since the data phase started, while no sample came."""
        return time.monotonic() - self._t_data if self._t_data is not None else 0.0

    def _progress_text(self) -> str:
        w = self.watcher
        seat = w.status.get('seat: twin', {})
        n = self._twin_integrated()
        total = self.expected_samples
        el = time.monotonic() - (self._t_data or time.monotonic())
        done = f'{n}/{total} samples ({100.0 * n / total:.0f} %)' if total else f'{n} samples'
        seat1 = seat.get('SEAT1')
        s1 = f'SEAT1 {seat1:.4f}' if isinstance(seat1, float) and math.isfinite(seat1) \
            else 'SEAT1 -'
        state, age = self.input_state()
        inp = state.upper() if state in ('stale', 'dead') else state
        if age is not None and state != 'ok':
            inp += f' ({age:.1f} s)'
        lost = self._lost_now()
        return (f'[{el:6.1f} s] {done}  {s1}  input {inp}  lost {lost}'
                + (f'  (bag {self.bag_info["duration_s"] / self.opts.rate:.0f} s)'
                   if self.bag_info else ''))

    def _lost_now(self) -> int:
        return self._loss()['samples_lost']

    def run(self) -> dict:
        """Start the graph, run the data, stop it; return the result (see :meth:`_result`)."""
        t_start = self._t0
        interrupted = False
        # Ctrl-C and SIGTERM both mean: stop the graph in order
        old_handlers = install_stop_signals()
        try:
            self.watcher = Watcher(self.ns)
            cmds = self.commands()
            self.progress.say(f'starting {", ".join(cmds)} (logs in {self.log_dir})')
            if 'excitation' in cmds:
                # started paused now (its start-up overlaps the others'), resumed when connected
                self.bag_info = self._read_bag_info()
                self.expected_samples = self.bag_info['samples'] if self.bag_info else None
                self._spawn('excitation', cmds['excitation'] + ['-p', 'paused:=true'])
            for name in GRAPH_NODES:
                self._spawn(name, cmds[name])
            if 'recorder' in cmds:
                self._spawn('recorder', cmds['recorder'])
            self._connect(cmds)
            self._mark('connected')
            self.progress.say(f'graph connected in {self.timing["connected"]:.1f} s')
            self.watcher.spin(0.3)
            self._t_data = time.monotonic()
            if 'excitation' in cmds:
                self._resume_excitation()
                self._mark('resumed')
            self._data_phase(self._t_data)
        except KeyboardInterrupt:
            interrupted = True
        except GraphError as exc:
            if self.error is None and self.input_error is None:
                self.error = str(exc)
            if self.watcher is None:
                raise
        finally:
            restore_signals(old_handlers)
            self.progress.end_line()
            # nothing is lost: a failure while stopping or closing becomes the result's error
            # or warning, and the result (counts, SEAT so far) is still returned and printed
            try:
                self.stop()
            except Exception as exc:  # noqa: BLE001 - reported in the result, exit code 2
                if self.error is None:
                    self.error = f'stopping the graph failed: {type(exc).__name__}: {exc}'
            result = self._result(interrupted, time.monotonic() - t_start)
            if self.watcher is not None:
                try:
                    self.watcher.close()
                except Exception as exc:  # noqa: BLE001 - the nodes are stopped already
                    result['graph']['warnings'].append(
                        f"the launcher's own node did not close cleanly: "
                        f'{type(exc).__name__}: {exc}')
        return result

    def _connect(self, cmds: dict) -> None:
        o = self.opts
        w = self.watcher
        rec_topics = [self.topic(t) for t in self.record_topics()] if 'recorder' in cmds \
            else []
        from seat_twin.launch.recorder import DERIVED_TOPICS
        rec_block = any(t == self.topic('twin/block') or
                        DERIVED_TOPICS.get(t[len(self.ns) + 1:], ('',))[0] == 'twin/block'
                        for t in rec_topics)
        want_block = 2 + (1 if rec_block else 0)
        names = {self.topic(n) for n in GRAPH_NODES} | (
            {self.topic('recorder')} if 'recorder' in cmds else set())
        in_topic = 'rig/floor_accel' if o.rig else 'excitation/block'
        self._wait(lambda: names <= w.node_names()
                   and w.count_subscribers('twin/block') >= want_block
                   and w.count_subscribers(in_topic) >= 1,
                   o.startup_timeout_s, 'graph start-up (twin, seat, constraints connected)')
        # the twin's own view: its twin/block writer has matched every reader
        self._wait(lambda: int(self._twin().get('block_subscribers', 0) or 0) >= want_block,
                   o.startup_timeout_s, 'twin/block subscribers matched (twin diagnostics)')
        if 'excitation' in cmds:   # ... and its input reader matched the excitation
            self._wait(lambda: int(self._twin().get('input_publishers', 0) or 0) >= 1,
                       o.startup_timeout_s, f'twin input matched the excitation '
                       f'({self.topic(in_topic)})')
        if 'recorder' in cmds and 'excitation' in cmds:
            # the (paused) excitation's recorded topics matched by the recorder before the
            # first sample, or the recording would miss the first messages
            published = [self.topic('rig/floor_accel')] if o.rig else \
                [self.topic('excitation/block')] + \
                ([self.topic('excitation')] if self.per_sample else [])
            exc_topics = [t for t in published if t in rec_topics]
            if self.topic('excitation') in rec_topics and not self.per_sample:
                exc_topics.append(self.topic('excitation'))   # written from excitation/block
            rec = lambda: w.status.get('recorder', {})  # noqa: E731
            self._wait(lambda: all(int(rec().get(f'publishers.{t}', 0) or 0) >= 1
                                   for t in exc_topics),
                       o.startup_timeout_s, f'recorder matched {exc_topics}')

    def _resume_excitation(self) -> None:
        """Un-pause the excitation node (``excitation/pause`` service, SetBool false)."""
        from std_srvs.srv import SetBool

        cli = self.watcher.node.create_client(SetBool, 'excitation/pause')
        try:
            self._wait(cli.service_is_ready, self.opts.startup_timeout_s,
                       f'excitation node ready ({self.topic("excitation/pause")} service)')
            fut = cli.call_async(SetBool.Request(data=False))
            self._wait(fut.done, 10.0, 'excitation resumed (excitation/pause)')
            res = fut.result()
            if not res.success:
                raise GraphError(f'excitation did not resume: {res.message}')
        finally:
            self.watcher.node.destroy_client(cli)

    def _step(self, period: float = 0.1) -> None:
        self._check_alive()
        self.watcher.spin(period)
        self._watch_input()
        self.progress.tick(self._progress_text)

    def _data_phase(self, t_data: float) -> None:
        o = self.opts
        w = self.watcher
        if self._rig_only():
            end = None if o.duration_s is None else t_data + o.duration_s
            while end is None or time.monotonic() < end:
                self._step()
            self._mark('duration_reached')
            return
        # bag replay: wait for the end of data
        limit = self._end_limit_s()
        if o.duration_s is not None:
            limit = min(limit, o.duration_s)
        deadline = t_data + limit
        while w.done is not True:
            self._step()
            if time.monotonic() > deadline:
                if o.duration_s is not None:
                    self._mark('duration_reached')
                    return
                raise GraphError(f'end of data (excitation/done) not seen within {limit:.0f} s '
                                 f'(the bag lasts {self.bag_info["duration_s"]:.1f} s at rate '
                                 f'{o.rate:g}); end of the excitation log:\n'
                                 f'{self.procs["excitation"].log_tail()}'
                                 if self.bag_info else
                                 f'end of data (excitation/done) not seen within {limit:.0f} s')
        self._mark('end_of_data')
        # drain: the seat node has evaluated everything the twin integrated
        drain_end = time.monotonic() + o.drain_timeout_s
        counts, counts_since = None, time.monotonic()
        while True:
            self._step()
            seat_n, twin_n = self._seat_samples(), self._twin_integrated()
            if (seat_n, twin_n) != counts:
                counts, counts_since = (seat_n, twin_n), time.monotonic()
            if w.status.get('twin: input', {}).get('input_state') == 'ended' and \
                    w.status_level.get('twin: input') == 2:   # e.g. a record too short
                raise GraphError(f'twin: {w.status_message.get("twin: input")}')
            exp = self.expected_samples
            if exp is not None and seat_n >= exp and twin_n >= exp:
                w.spin(0.3)   # last values / diagnostics in flight
                self._mark('drained')
                return
            if time.monotonic() - counts_since > o.quiet_s and seat_n and seat_n == twin_n:
                self._mark('drained')
                return
            if time.monotonic() > drain_end:
                raise GraphError(f'graph did not drain within {o.drain_timeout_s:.0f} s after '
                                 f'the end of data: twin integrated {twin_n}, seat evaluated '
                                 f'{seat_n}, expected {exp} samples')

    # ------------------------------------------------------------------ result
    def _loss(self) -> dict:
        """Count the samples lost (always a number) and where.

        ``before_twin``: bag mode, samples the excitation published that the twin never
        received (expected - received, once the bag ended); rig mode, the stamps missing in
        the rig's stream (the twin's ``samples_lost``, else the missing time of its gaps times
        the rate). ``twin_to_seat``: integrated by the twin, never evaluated by the seat node.
        """
        twin = self._twin()
        w = self.watcher
        n_in = int(twin.get('samples_in', 0) or 0)
        n_int = self._twin_integrated()
        n_seat = self._seat_samples() if w is not None else 0
        ended = w is not None and w.done is True
        if self._rig_only():
            if isinstance(twin.get('samples_lost'), (int, float)):
                before = int(twin['samples_lost'])
                source = 'twin (missing stamps)'
            else:
                fs = twin.get('fs_hz', twin.get('sample_rate_hz'))
                gap_s = float(twin.get('gap_s', 0.0) or 0.0)
                before = int(round(gap_s * float(fs))) if isinstance(fs, (int, float)) and \
                    math.isfinite(fs) else 0
                source = 'launcher (twin gap time x rate)'
        else:
            exp = self.expected_samples
            before = max(0, exp - n_in) if (exp is not None and ended) else 0
            source = 'launcher (bag samples - received)'
        to_seat = max(0, n_int - n_seat) if n_seat or n_int else 0
        return {'samples_lost': before + to_seat, 'before_twin': before,
                'twin_to_seat': to_seat, 'counted_by': source}

    def _recording(self) -> dict | None:
        if self.recorder is None:
            return None
        path = self.log_dir / 'recorder.json'
        try:
            res = json.loads(path.read_text())
        except (OSError, ValueError):
            st = self.watcher.status.get('recorder', {}) if self.watcher else {}
            res = {'path': str(self.record), 'messages': st.get('messages'),
                   'error': st.get('error') or
                   f'the recorder left no result (exit status {self.recorder.returncode})'}
        return res

    def _result(self, interrupted: bool, wall_s: float) -> dict:
        w = self.watcher
        st = w.status if w is not None else {}
        out: dict = {}
        seat = st.get('seat: twin')
        has_data = bool(seat) and int(seat.get('samples', 0) or 0) > 0
        if has_data:
            out.update(_seat_keys(seat))
        rig = st.get('seat: rig')
        if rig and int(rig.get('samples', 0) or 0) > 0:
            out['rig'] = _seat_keys(rig)
        twin = st.get('twin: input', {})
        cons = st.get('constraints: summary', {})
        loss = self._loss() if w is not None else {'samples_lost': 0}
        state, age = self.input_state() if w is not None else ('waiting', None)
        stopped_s = None   # the input stopped and did not come back before the end
        if self._stall_since is not None:
            stopped_s = time.monotonic() - self._stall_since
        ended = w is not None and w.done is True
        graph = {
            'interrupted': interrupted, 'wall_s': round(wall_s, 3),
            'rate': self.opts.rate, 'per_sample_topics': self.per_sample,
            'namespace': self.ns or '/', 'executor': self.opts.executor or 'node default',
            'samples_expected': self.expected_samples,
            'samples_in': int(twin.get('samples_in', 0) or 0),
            'samples_integrated': self._twin_integrated() if w is not None else 0,
            'samples_evaluated': int(seat.get('samples', 0) or 0) if seat else 0,
            'end_of_data': ended,
            'samples_lost': int(loss['samples_lost']),
            'loss': loss,
            'input': {'topic': self.input_topic, 'state': state,
                      'data_age_s': None if age is None else round(age, 3),
                      'stalls': len(self.stalls),
                      'longest_stall_s': round(max(self.stalls), 3) if self.stalls else 0.0,
                      'stopped_before_end_s': None if stopped_s is None else round(stopped_s, 3),
                      'fs_hz': twin.get('fs_hz', twin.get('sample_rate_hz')),
                      'fs_source': twin.get('fs_source')},
            'twin_input': {k: twin.get(k) for k in ('nonfinite', 'held', 'skipped', 'gaps',
                                                   'gap_s', 'backwards', 'restarts')
                           if k in twin},
            'constraints': {k: cons.get(k) for k in ('verdict', 'worst', 'frequency_hz',
                                                    'frequency_source', 'accel_rms',
                                                    'end_stop_hits') if k in cons},
            'timing_s': dict(self.timing),
            'nodes': {p.name: {'returncode': p.returncode, 'stopped_by': p.how_stopped,
                               'hangs': p.hangs, 'longest_silence_s': round(p.silent_max_s, 3),
                               'log': str(p.log_path)} for p in self._all_procs()},
            'warnings': list(self.warnings),
        }
        if self.bag_info:
            graph['bag'] = {k: (round(v, 6) if isinstance(v, float) else v)
                            for k, v in self.bag_info.items()}
        rec = self._recording()
        if rec is not None:
            graph['record'] = rec
            if rec.get('error') and not self.error:
                self.error = str(rec['error'])
        if self.input_error:
            graph['error'] = self.input_error
        elif self.error:
            graph['error'] = self.error
        out['graph'] = graph
        return out

    def exit_code(self, res: dict) -> int:
        """0 ok, 1 samples lost, 2 error (dead input, failed node or recording), 130 Ctrl-C."""
        g = res['graph']
        if g.get('error'):
            return EXIT_ERROR
        if g['interrupted']:
            return EXIT_INTERRUPTED
        if g['samples_lost']:
            return EXIT_LOST
        return EXIT_OK


def _check_record_path(path: Path) -> None:
    """Refuse a recording path that exists or whose directory cannot be written, now."""
    if path.exists():
        raise GraphError(f'--record {path} exists already; expected a new path')
    parent = path.parent if str(path.parent) else Path('.')
    if not parent.is_dir():
        raise GraphError(f'--record {path}: the directory {parent} does not exist')
    if not os.access(parent, os.W_OK):
        raise GraphError(f'--record {path}: the directory {parent} is not writable (read-only '
                         'file system or no permission); record to another directory')
    try:
        free = os.statvfs(parent)
        free_b = free.f_bavail * free.f_frsize
    except OSError:
        return
    if free_b < 256 * 1024:
        raise GraphError(f'--record {path}: only {free_b / 1024:.0f} KiB free on the disk of '
                         f'{parent}; free space or record to another disk')


def _seat_keys(vals: dict) -> dict:
    g = lambda k: float(vals[k]) if k in vals else math.nan  # noqa: E731
    return {'SEAT1': g('SEAT1'), 'SEAT2': g('SEAT2'), 'SEAT_vdv': g('SEAT_vdv'),
            'base': {'aw_wd': g('base/aw_wd'), 'aw_wc': g('base/aw_wc')},
            'seat': {'aw_wd': g('seat/aw_wd')}, 'back': {'aw_wc': g('back/aw_wc')},
            'a8': g('a8'), 'a8_axis': vals.get('a8_axis', ''), 'exposure_s': g('exposure_s'),
            'exposure_source': vals.get('exposure_source', ''),
            'samples': int(vals.get('samples', 0) or 0)}


def format_summary(res: dict) -> str:
    """Human-readable end-of-run summary (never a NaN without saying why)."""
    g = res.get('graph', {})
    inp = g.get('input', {})
    lines = []
    if 'SEAT1' in res:
        lines.append(f'SEAT (twin, {g.get("samples_evaluated")} samples): SEAT1 {res["SEAT1"]:.4f}'
                     f'  SEAT2 {res["SEAT2"]:.4f}  SEAT_vdv {res["SEAT_vdv"]:.4f}')
        lines.append(f'  aw_wd base {res["base"]["aw_wd"]:.4g}  seat {res["seat"]["aw_wd"]:.4g}'
                     f' m/s^2   aw_wc base {res["base"]["aw_wc"]:.4g}  back '
                     f'{res["back"]["aw_wc"]:.4g} m/s^2')
        lines.append(f'  A(8) {res["a8"]:.3g} m/s^2 (seat axis {res["a8_axis"] or "?"}, '
                     f'k aw sqrt(T / 8 h), T = {res["exposure_s"] / 3600:.3g} h: '
                     + ('the exposure_hours of the seat node)'
                        if res.get('exposure_source') == 'stated' else
                        'the duration evaluated; set the seat node\'s exposure_hours for a '
                        'daily exposure)'))
    else:
        why = g.get('error') or f'input {inp.get("topic")} {inp.get("state")}'
        lines.append(f'SEAT (twin): no data evaluated ({why})')
    if 'rig' in res:
        r = res['rig']
        lines.append(f'SEAT (rig, {r["samples"]} samples): SEAT1 {r["SEAT1"]:.4f}  SEAT2 '
                     f'{r["SEAT2"]:.4f}  SEAT_vdv {r["SEAT_vdv"]:.4f}')
    ti = g.get('twin_input', {})
    loss = g.get('loss', {})
    lines.append(f'samples: expected {g.get("samples_expected")}, received '
                 f'{g.get("samples_in")}, integrated {g.get("samples_integrated")}, evaluated '
                 f'{g.get("samples_evaluated")}, lost {g.get("samples_lost", 0)}'
                 + (f' ({loss.get("before_twin", 0)} before the twin, '
                    f'{loss.get("twin_to_seat", 0)} between twin and seat; counted by '
                    f'{loss.get("counted_by")})' if g.get('samples_lost') else ''))
    state = str(inp.get('state', '?'))
    stall = (f'; {inp["stalls"]} stall(s), longest {inp["longest_stall_s"]:.1f} s (STALE)'
             if inp.get('stalls') else '')
    if inp.get('stopped_before_end_s') is not None:
        stall += f'; no data for the last {inp["stopped_before_end_s"]:.1f} s of the run'
    fs = inp.get('fs_hz')
    fs_txt = f' at {fs:.6g} Hz' if isinstance(fs, (int, float)) and math.isfinite(fs) else ''
    lines.append(f'input {inp.get("topic")}{fs_txt}: '
                 f'{state.upper() if state in ("stale", "dead") else state}{stall}; anomalies '
                 f'{ti}')
    c = g.get('constraints', {})
    if c and 'SEAT1' in res:
        met = {'OK': 'all met', 'ERROR': 'NOT MET'}.get(c.get('verdict'), c.get('verdict'))
        lines.append(f'constraints (§5.2, the twin\'s suspension): {met} '
                     f'(worst {c.get("worst")}) at '
                     f'{c.get("frequency_hz", math.nan):.3f} Hz ({c.get("frequency_source")}),'
                     f' {c.get("accel_rms", math.nan):.3f} m/s^2; end-stop hits '
                     f'{c.get("end_stop_hits")}')
    hung = {n: v for n, v in g.get('nodes', {}).items() if v.get('hangs')}
    for n, v in hung.items():
        lines.append(f'node {n}: did not answer {v["hangs"]} time(s), longest '
                     f'{v["longest_silence_s"]:.1f} s')
    rec = g.get('record')
    if rec:
        n = sum((rec.get('messages') or {}).values()) if isinstance(rec.get('messages'), dict) \
            else rec.get('messages')
        lines.append(f'recorded {n} messages to {rec.get("path")}'
                     + (f' -- RECORDING FAILED: {rec["error"]}' if rec.get('error') else ''))
    lines.append(f'wall time {g.get("wall_s")} s at rate {g.get("rate")}'
                 + (' (interrupted)' if g.get('interrupted') else ''))
    if g.get('error'):
        lines.append(f'error: {g["error"]}')
    return '\n'.join(lines)


__all__ = ['GraphError', 'LaunchOptions', 'GraphLauncher', 'node_command', 'format_summary',
           'normalise_namespace', 'GRAPH_NODES', 'INPUT_STATES']
