"""Start, watch and stop the twin graph as separate processes (``seat-twin launch``, ``demo``).

There is no ``ros2 launch`` in the PyPI wheels, so this module is the launcher:

1. one rclpy node inside the launcher (*watcher*) follows ``/diagnostics`` and the latched
   ``excitation/done``, and records topics to an MCAP bag (:class:`~seat_twin.launch.recorder.
   BagRecorder`) when asked;
2. ``twin``, ``seat`` and ``constraints`` start as ``python -m seat_twin.nodes.<name> --ros-args
   --params-file config/graph.yaml --params-file <twin parameters> -p … -r …``, each in its own
   session (a terminal Ctrl-C reaches the launcher only, which then stops them in order);
3. when every subscription of the graph is matched, the ``excitation`` node starts (bag replay
   at ``rate``, block transport ``excitation/block``, ``wait_for_subscribers``);
4. at the end of the data (``excitation/done`` = true) the launcher waits until the ``seat``
   node has evaluated every sample the twin integrated (``samples`` counters in the
   diagnostics, or the counters unchanged for ``quiet_s``), then stops the nodes: SIGINT, after
   ``sigint_timeout_s`` SIGTERM, after ``sigterm_timeout_s`` SIGKILL. Ctrl-C (SIGINT) or
   SIGTERM of the launcher does the same at once.

A node that exits early, a graph that does not connect within ``startup_timeout_s`` or data
that does not drain within ``drain_timeout_s`` raises :class:`GraphError` naming the node and
showing the end of its log: the launcher never falls back silently.

``--rig``: no bag replay (unless a bag is given, then it is replayed onto ``/rig/floor_accel``);
the twin integrates ``/rig/floor_accel`` (per-sample input) and the ``seat`` node evaluates two
sources side by side: ``twin`` (the twin's block) and ``rig`` (``/rig/floor_accel``,
``/rig/seat_accel``, ``/rig/backrest_accel``). It runs until Ctrl-C or ``duration_s``.
"""
from __future__ import annotations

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
from seat_twin.model.params import load_twin_parameters, yaml_literal
from seat_twin.model.stepper import check_integrable

GRAPH_NODES = ('twin', 'seat', 'constraints')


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
    node_args: dict[str, list[str]] = field(default_factory=dict)  # extra --ros-args per node
    log_dir: str | None = None
    startup_timeout_s: float = 40.0
    drain_timeout_s: float = 60.0
    run_timeout_s: float | None = None        # overall limit of the data phase (None: bag-based)
    quiet_s: float = 2.0
    sigint_timeout_s: float = 10.0
    sigterm_timeout_s: float = 3.0
    echo_logs: bool = False                   # node logs also to stderr


@dataclass
class NodeProcess:
    name: str
    cmd: list[str]
    log_path: Path
    proc: subprocess.Popen | None = None
    returncode: int | None = None
    how_stopped: str = ''

    def log_tail(self, n: int = 25) -> str:
        try:
            lines = self.log_path.read_text(errors='replace').splitlines()
        except OSError:
            return '(no log)'
        return '\n'.join(lines[-n:])


def _float_arg(v: float) -> str:
    """A ROS ``-p`` double literal (``20`` would be read as an integer)."""
    s = repr(float(v))
    return s if ('.' in s or 'e' in s or 'n' in s) else s + '.0'


def node_command(module: str, params_files: list[str], params: dict[str, str],
                 remaps: dict[str, str] | None = None, extra: list[str] | None = None) -> list[str]:
    """``python -m seat_twin.nodes.<module> --ros-args --params-file … -p k:=v -r a:=b``."""
    cmd = [sys.executable, '-m', f'seat_twin.nodes.{module}', '--ros-args']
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


class Watcher:
    """The launcher's own rclpy node: diagnostics, end of data, recording."""

    def __init__(self, record: str | None, record_topics) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from std_msgs.msg import Bool

        from seat_twin.nodes import _common as C

        self.ctx = Context()
        rclpy.init(context=self.ctx, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f'seat_twin_launcher_{os.getpid()}', context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.status: dict[str, dict] = {}      # latest DiagnosticStatus values by name
        self.status_level: dict[str, int] = {}
        self.status_message: dict[str, str] = {}
        self.done = None                        # None, False (started), True (end of data)
        self.done_wall = None
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag,
                                      C.RESULT_QOS)
        self.node.create_subscription(Bool, '/excitation/done', self._on_done, C.LATCHED_QOS)
        self.recorder = None
        if record:
            from seat_twin.graph.recording import DEFAULT_TOPICS
            from seat_twin.launch.recorder import BagRecorder
            self.recorder = BagRecorder(self.node, record, record_topics or DEFAULT_TOPICS)

    def _on_diag(self, msg) -> None:
        for st in msg.status:
            vals = {kv.key: _parse(kv.value) for kv in st.values}
            self.status[st.name] = vals
            self.status_level[st.name] = st.level[0] if isinstance(st.level, bytes) else st.level
            self.status_message[st.name] = st.message

    def _on_done(self, msg) -> None:
        self.done = bool(msg.data)
        if self.done:
            self.done_wall = time.monotonic()

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            self.executor.spin_once(timeout_sec=max(0.0, min(left, 0.05)))
            if left <= 0:
                break
        if self.recorder is not None:
            self.recorder.poll()

    def count_subscribers(self, topic: str) -> int:
        return self.node.count_subscribers(topic)

    def node_names(self) -> set[str]:
        return {('/' if ns == '/' else ns + '/') + n
                for n, ns in self.node.get_node_names_and_namespaces()}

    def close(self) -> None:
        import rclpy

        if self.recorder is not None:
            self.recorder.close()
        try:
            self.executor.shutdown()
            self.node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self.ctx)


class GraphLauncher:
    """Runs the graph once (see the module docstring); :meth:`run` returns the result dict."""

    def __init__(self, opts: LaunchOptions) -> None:
        from seat_twin.resources import bags_dir, config_path

        self.opts = opts
        if opts.rate <= 0 or not math.isfinite(opts.rate):
            raise GraphError(f'--rate must be a finite number > 0, got {opts.rate}')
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
            raise GraphError(f"per-sample topics: expected on | off | auto, got {opts.per_sample!r}")
        self.per_sample = per_sample == 'on'
        self.log_dir = Path(opts.log_dir or tempfile.mkdtemp(prefix='seat_twin_graph_'))
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.twin_params_file = self._write_twin_parameters()
        self.procs: dict[str, NodeProcess] = {}
        self.watcher: Watcher | None = None
        self.expected_samples: int | None = None
        self._stopping = False
        self.timing: dict[str, float] = {}
        self._t0 = time.monotonic()

    def _mark(self, what: str) -> None:
        self.timing[what] = round(time.monotonic() - self._t0, 3)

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

    def commands(self) -> dict[str, list[str]]:
        """The command line of every node process (without starting anything)."""
        o = self.opts
        files = self._files()
        ps = 'true' if self.per_sample else 'false'
        cmds = {}
        twin_p = {'publish_samples': ps}
        twin_r = {}
        seat_p = {}
        if o.rig:
            twin_p.update({'input': 'sample', 'block_size': str(int(o.block_size)),
                           'loss_from_stamps': 'true'})   # a rig DAQ: missing stamps are lost
            twin_r['excitation'] = '/rig/floor_accel'
            seat_p['sources'] = "['twin','rig']"
        for name in self.twin_parameters.settings:   # node settings given with -p win
            if name in (o.param_overrides or {}):
                twin_p[name] = yaml_literal(self.twin_parameters.settings[name])
        cmds['twin'] = node_command('twin', self._files('twin'), twin_p, twin_r,
                                    o.node_args.get('twin'))
        cmds['seat'] = node_command('seat', files, seat_p, None, o.node_args.get('seat'))
        cmds['constraints'] = node_command('constraints', files, {}, None,
                                           o.node_args.get('constraints'))
        if self.bag is not None:
            exc_p = {'source': 'bag', 'bag_path': str(self.bag), 'bag_topic': o.topic,
                     'rate': _float_arg(o.rate),
                     'block_size': str(int(o.block_size)),
                     'publish_samples': 'true' if (self.per_sample or o.rig) else 'false'}
            exc_r = {}
            if o.rig:
                exc_p['block_size'] = '0'
                exc_p['wait_for_subscribers'] = '2'   # the twin and the seat node's rig source
                exc_r['excitation'] = '/rig/floor_accel'
            cmds['excitation'] = node_command('excitation', files, exc_p, exc_r,
                                              o.node_args.get('excitation'))
        return cmds

    # ------------------------------------------------------------------ processes
    def _spawn(self, name: str, cmd: list[str]) -> NodeProcess:
        log_path = self.log_dir / f'{name}.log'
        logf = open(log_path, 'wb')
        env = dict(os.environ)
        env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
        env['PYTHONUNBUFFERED'] = '1'
        proc = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)
        logf.close()
        np_ = NodeProcess(name, cmd, log_path, proc)
        self.procs[name] = np_
        return np_

    def _check_alive(self) -> None:
        if self._stopping:
            return
        for np_ in self.procs.values():
            rc = np_.proc.poll()
            if rc is not None:
                np_.returncode = rc
                raise GraphError(f'node {np_.name} exited with status {rc} while the graph was '
                                 f'running; end of its log ({np_.log_path}):\n{np_.log_tail()}')

    def _wait(self, cond, timeout_s: float, what: str) -> None:
        deadline = time.monotonic() + timeout_s
        while not cond():
            self._check_alive()
            if time.monotonic() > deadline:
                logs = '\n'.join(f'--- {n} ({p.log_path}):\n{p.log_tail(8)}'
                                 for n, p in self.procs.items())
                raise GraphError(f'{what} not reached within {timeout_s:.0f} s\n{logs}')
            self.watcher.spin(0.05)

    def stop(self) -> None:
        """SIGINT every node, then SIGTERM, then SIGKILL after the timeouts."""
        self._stopping = True
        o = self.opts
        live = [p for p in self.procs.values() if p.proc.poll() is None]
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
        for p in self.procs.values():
            p.returncode = p.proc.poll()
        self._mark('stopped')

    # ------------------------------------------------------------------ run
    def _expected(self) -> int | None:
        if self.bag is None:
            return None
        try:   # exactly the samples the excitation node publishes (bags.playback)
            from seat_twin.bags.io import read_series
            from seat_twin.bags.playback import replay_plan
            return replay_plan(read_series(self.bag, self.opts.topic)).n
        except Exception:  # noqa: BLE001 - only used to finish early; quiescence otherwise
            return None

    def _seat_samples(self) -> int:
        return int(self.watcher.status.get('seat: twin', {}).get('samples', 0) or 0)

    def _twin_integrated(self) -> int:
        return int(self.watcher.status.get('twin: input', {}).get('samples_out', 0) or 0)

    def run(self) -> dict:
        o = self.opts
        t_start = self._t0
        interrupted = False
        # Ctrl-C and SIGTERM both mean: stop the graph in order (SIGINT is installed explicitly:
        # a launcher started in the background of a script inherits it ignored)
        old_term = signal.signal(signal.SIGTERM, _raise_interrupt)
        old_int = signal.signal(signal.SIGINT, signal.default_int_handler)
        try:
            self.watcher = Watcher(o.record, o.record_topics)
            cmds = self.commands()
            if 'excitation' in cmds:
                # started paused now (its start-up overlaps the others'), resumed when connected
                self.expected_samples = self._expected()
                self._spawn('excitation', cmds['excitation'] + ['-p', 'paused:=true'])
            for name in GRAPH_NODES:
                self._spawn(name, cmds[name])
            want_block = 2 + (1 if self.watcher.recorder and '/twin/block'
                              in self.watcher.recorder.topics else 0)
            in_topic = '/rig/floor_accel' if o.rig else '/excitation/block'
            self._wait(lambda: {'/twin', '/seat', '/constraints'} <= self.watcher.node_names()
                       and self.watcher.count_subscribers('/twin/block') >= want_block
                       and self.watcher.count_subscribers(in_topic) >= 1,
                       o.startup_timeout_s, 'graph start-up (twin, seat, constraints connected)')
            if self.watcher.recorder is not None:
                self._wait(lambda: not self.watcher.recorder.poll() or
                           time.monotonic() - t_start > 5.0, o.startup_timeout_s,
                           'recorder subscriptions')
            # the twin's own view: its twin/block writer has matched every reader
            self._wait(lambda: int(self.watcher.status.get('twin: input', {}).get(
                'block_subscribers', 0) or 0) >= want_block, o.startup_timeout_s,
                'twin/block subscribers matched (twin diagnostics)')
            if 'excitation' in cmds:   # ... and its input reader matched the excitation
                self._wait(lambda: int(self.watcher.status.get('twin: input', {}).get(
                    'input_publishers', 0) or 0) >= 1, o.startup_timeout_s,
                    f'twin input matched the excitation ({in_topic})')
            rec = self.watcher.recorder
            if rec is not None and 'excitation' in cmds:
                # the (paused) excitation's topics that are recorded: matched by the recorder
                # before the first sample, or the recording would miss the first messages
                published = ['/rig/floor_accel'] if o.rig else \
                    ['/excitation/block'] + (['/excitation'] if self.per_sample else [])
                exc_topics = [t for t in published if t in rec.topics]
                self._wait(lambda: all(rec.publisher_count(t) >= 1 for t in exc_topics),
                           o.startup_timeout_s, f'recorder matched {exc_topics}')
            self._mark('connected')
            self.watcher.spin(0.3)
            t_data = time.monotonic()
            if 'excitation' in cmds:
                self._resume_excitation()
                self._mark('resumed')
            self._data_phase(t_data)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            signal.signal(signal.SIGTERM, old_term)
            signal.signal(signal.SIGINT, old_int)
            try:
                self.stop()
            finally:
                result = self._result(interrupted, time.monotonic() - t_start)
                if self.watcher is not None:
                    self.watcher.close()
        return result

    def _resume_excitation(self) -> None:
        """Un-pause the excitation node (``~/pause`` service, std_srvs/SetBool false)."""
        from std_srvs.srv import SetBool

        cli = self.watcher.node.create_client(SetBool, '/excitation/pause')
        try:
            self._wait(cli.service_is_ready, self.opts.startup_timeout_s,
                       'excitation node ready (/excitation/pause service)')
            fut = cli.call_async(SetBool.Request(data=False))
            self._wait(fut.done, 10.0, 'excitation resumed (/excitation/pause)')
            res = fut.result()
            if not res.success:
                raise GraphError(f'excitation did not resume: {res.message}')
        finally:
            self.watcher.node.destroy_client(cli)

    def _data_phase(self, t_data: float) -> None:
        o = self.opts
        w = self.watcher
        if o.rig and 'excitation' not in self.procs:
            end = None if o.duration_s is None else t_data + o.duration_s
            while end is None or time.monotonic() < end:
                self._check_alive()
                w.spin(0.1)
            return
        # bag replay: wait for the end of data
        limit = o.run_timeout_s
        if limit is None:
            n = self.expected_samples or 0
            limit = 60.0 + 2.0 * (n / 500.0) / o.rate
        if o.duration_s is not None:
            limit = min(limit, o.duration_s)
        deadline = t_data + limit
        while w.done is not True:
            self._check_alive()
            if time.monotonic() > deadline:
                if o.duration_s is not None:
                    return
                raise GraphError(f'end of data (excitation/done) not seen within {limit:.0f} s; '
                                 f'end of the excitation log:\n'
                                 f'{self.procs["excitation"].log_tail()}')
            w.spin(0.1)
        self._mark('end_of_data')
        # drain: the seat node has evaluated everything the twin integrated
        drain_end = time.monotonic() + o.drain_timeout_s
        counts, counts_since = None, time.monotonic()
        while True:
            self._check_alive()
            w.spin(0.1)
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

    def _result(self, interrupted: bool, wall_s: float) -> dict:
        w = self.watcher
        st = w.status if w is not None else {}
        out: dict = {}
        seat = st.get('seat: twin')
        if seat:
            out.update(_seat_keys(seat))
        if 'seat: rig' in st:
            out['rig'] = _seat_keys(st['seat: rig'])
        twin = st.get('twin: input', {})
        cons = st.get('constraints: summary', {})
        exp = self.expected_samples
        n_int = int(twin.get('samples_out', 0) or 0)
        n_seat = int(seat.get('samples', 0) or 0) if seat else 0
        ended = w is not None and w.done is True   # the whole bag was replayed
        graph = {
            'interrupted': interrupted, 'wall_s': round(wall_s, 3),
            'rate': self.opts.rate, 'per_sample_topics': self.per_sample,
            'samples_expected': exp, 'samples_in': int(twin.get('samples_in', 0) or 0),
            'samples_integrated': n_int, 'samples_evaluated': n_seat,
            'end_of_data': ended,
            'samples_lost': (exp - n_seat) if (exp is not None and ended) else None,
            'twin_input': {k: twin.get(k) for k in ('nonfinite', 'held', 'skipped', 'gaps',
                                                   'gap_s', 'backwards', 'restarts')
                           if k in twin},
            'constraints': {k: cons.get(k) for k in ('verdict', 'worst', 'frequency_hz',
                                                    'frequency_source', 'accel_rms',
                                                    'end_stop_hits') if k in cons},
            'timing_s': dict(self.timing),
            'nodes': {n: {'returncode': p.returncode, 'stopped_by': p.how_stopped,
                          'log': str(p.log_path)} for n, p in self.procs.items()},
        }
        if w is not None and w.recorder is not None:
            graph['record'] = {'path': str(w.recorder.path),
                               'messages': dict(w.recorder.counts)}
        out['graph'] = graph
        return out


def _seat_keys(vals: dict) -> dict:
    g = lambda k: float(vals[k]) if k in vals else math.nan  # noqa: E731
    return {'SEAT1': g('SEAT1'), 'SEAT2': g('SEAT2'), 'SEAT_vdv': g('SEAT_vdv'),
            'base': {'aw_wd': g('base/aw_wd'), 'aw_wc': g('base/aw_wc')},
            'seat': {'aw_wd': g('seat/aw_wd')}, 'back': {'aw_wc': g('back/aw_wc')},
            'A8': g('A8'), 'samples': int(vals.get('samples', 0) or 0)}


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def format_summary(res: dict) -> str:
    """Human-readable end-of-run summary."""
    g = res.get('graph', {})
    lines = []
    if 'SEAT1' in res:
        lines.append(f'SEAT (twin, {g.get("samples_evaluated")} samples): SEAT1 {res["SEAT1"]:.4f}'
                     f'  SEAT2 {res["SEAT2"]:.4f}  SEAT_vdv {res["SEAT_vdv"]:.4f}')
        lines.append(f'  aw_wd base {res["base"]["aw_wd"]:.4g}  seat {res["seat"]["aw_wd"]:.4g}'
                     f' m/s^2   aw_wc base {res["base"]["aw_wc"]:.4g}  back '
                     f'{res["back"]["aw_wc"]:.4g} m/s^2   A(8) {res["A8"]:.3g} m/s^2')
    else:
        lines.append('SEAT (twin): no result received from the seat node')
    if 'rig' in res:
        r = res['rig']
        lines.append(f'SEAT (rig, {r["samples"]} samples): SEAT1 {r["SEAT1"]:.4f}  SEAT2 '
                     f'{r["SEAT2"]:.4f}  SEAT_vdv {r["SEAT_vdv"]:.4f}')
    ti = g.get('twin_input', {})
    lines.append(f'samples: expected {g.get("samples_expected")}, integrated '
                 f'{g.get("samples_integrated")}, evaluated {g.get("samples_evaluated")}, lost '
                 f'{g.get("samples_lost")}; input anomalies {ti}')
    c = g.get('constraints', {})
    if c:
        lines.append(f'constraints: {c.get("verdict")} (worst {c.get("worst")}) at '
                     f'{c.get("frequency_hz", math.nan):.3f} Hz ({c.get("frequency_source")}),'
                     f' {c.get("accel_rms", math.nan):.3f} m/s^2; end-stop hits '
                     f'{c.get("end_stop_hits")}')
    if 'record' in g:
        lines.append(f'recorded {sum(g["record"]["messages"].values())} messages to '
                     f'{g["record"]["path"]}')
    lines.append(f'wall time {g.get("wall_s")} s at rate {g.get("rate")}'
                 + (' (interrupted)' if g.get('interrupted') else ''))
    return '\n'.join(lines)


__all__ = ['GraphError', 'LaunchOptions', 'GraphLauncher', 'node_command', 'format_summary',
           'GRAPH_NODES']
