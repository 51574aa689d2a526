"""Benchmark of the twin graph at 1 kHz: latency, loss, SEAT age, CPU, on two executors.

    .venv/bin/python bench/bench_graph.py [--duration 20] [--configs block,per_sample,daq]
        [--executors events,single]
    .venv/bin/python bench/bench_graph.py --soak 600

Timing needs a quiet machine: on a shared one, queue it behind the other heavy jobs.

Each configuration runs the real nodes as separate processes on a private ROS domain, once per
executor (``-p executor:=events|single`` on ``twin``, ``seat`` and ``constraints``), one after the
other in one run, so the executors are compared on the same machine state.

Configurations (1000 Hz, random 0.5-8 Hz floor acceleration, stamps = the sample's due time)
    ``block``       excitation node -> ``excitation/block`` (20 samples = 20 ms per message)
                    -> twin -> ``twin/block`` -> seat, constraints; per-sample topics off.
    ``per_sample``  excitation node -> ``excitation`` (AccelStamped per sample) -> twin, which
                    publishes its six per-sample topics (outside consumers) and ``twin/block``
                    (50 samples) -> seat, constraints.
    ``daq``         as ``per_sample``, but the input is ``/rig/floor_accel`` from an outside
                    publisher that does no flow control (``seat-twin rig-sim --stamps now`` on a
                    1 kHz rig bag: one message per sample at its due time, stamped with the
                    publish time, reliable keep-last 1000).

What is measured (this script is the outside consumer)
    - **latency from publication**: for every sample, the DDS *reception* time of the twin's
      output carrying it (``received_timestamp`` of the message info: when it reached this
      process, before any executor of ours touches it) minus the DDS *source* time of the
      input message that carried the sample (``source_timestamp``: when the excitation node or
      the DAQ published it). Per-sample configurations: output ``twin/seat_frame_accel``. Block
      configuration: ``twin/block``, reported both from the publication of the input block and
      from the sample's due time (its stamp: a sample waits up to one block duration for its
      block, so the target there is block duration + 5 ms).
    - **loss**: samples published, received by the twin, evaluated by the seat node, received
      here.
    - **SEAT update age**: on a 1 ms grid over the data phase, the age of the newest sample in
      the SEAT value the seat node had published by then (``seat: twin`` status, sent with
      every value update, ``last_stamp_ns``) = t - publication time of that sample.
    - **CPU** per process (utime + stime from ``/proc/<pid>/stat`` over the data phase, % of one
      core) and messages per second per node (their diagnostics).

This process runs at nice 5 (the nodes it starts at the niceness it was started with) and
decodes each burst in one call, so that measuring disturbs the graph as little as it can; its
own lag does not enter the figures (DDS times). The CPU of every Python thread of the twin and
excitation processes is in ``cpu_percent_by_thread``.

``--soak S``: the ``per_sample`` graph on the default executor for S seconds; samples lost and
the resident memory (VmRSS) of every node at the start and the end of the data, sampled every
10 s. Results: ``bench/results/graph.json`` (``--soak``: ``bench/results/graph_soak.json``);
no machine path is written into them.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'test'))
FS = 1000.0
EXECUTORS = ('events', 'single')
#: niceness added to the measuring process only (its nodes are started back at the original)
MEASURER_NICE = 5
TARGETS = {'per_sample_p99_ms': 5.0, 'block_p99_extra_ms': 5.0, 'seat_age_p99_ms': 150.0,
           'cpu_percent_per_node': 30.0}


def proc_stats(pid: int) -> dict[str, float]:
    """CPU seconds and RSS bytes of a process (``seat_twin.nodes._common.process_stats``)."""
    from seat_twin.nodes._common import process_stats
    return process_stats(pid)


def thread_cpu(pid: int) -> dict[str, float]:
    """CPU seconds per thread name of a process (``/proc/<pid>/task/*/stat``, names summed)."""
    out: dict[str, float] = {}
    tick = os.sysconf('SC_CLK_TCK')
    try:
        tasks = os.listdir(f'/proc/{pid}/task')
    except OSError:
        return out
    for tid in tasks:
        try:
            with open(f'/proc/{pid}/task/{tid}/stat') as f:
                head, rest = f.read().rsplit(')', 1)
            name = head.split('(', 1)[1]
            f_ = rest.split()
            out[name] = out.get(name, 0.0) + (int(f_[11]) + int(f_[12])) / tick
        except (OSError, ValueError, IndexError):
            continue
    return out


def _nice(pid: int) -> int | None:
    """Niceness of a process (``/proc/<pid>/stat`` field 19), None where unreadable."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            return int(f.read().rsplit(')', 1)[1].split()[16])
    except (OSError, ValueError, IndexError):
        return None


def configs(duration: float, daq_bag: Path | None) -> dict:
    gen = ['-p', 'source:=generator', '-p', 'gen_kind:=random', '-p', 'gen_f0_hz:=0.5',
           '-p', 'gen_f1_hz:=8.0', '-p', 'gen_amplitude:=1.0', '-p', f'gen_fs_hz:={FS}',
           '-p', f'gen_duration_s:={float(duration)}', '-p', 'stamp_mode:=now',
           '-p', 'delay_s:=1.0', '-p', 'exit_on_done:=true', '-p', 'wait_timeout_s:=30.0']
    cfg = {
        'block': {
            'excitation': gen + ['-p', 'block_size:=20', '-p', 'publish_samples:=false',
                                 '-p', 'wait_for_subscribers:=2'],
            'twin': ['-p', 'input:=block', '-p', 'publish_samples:=false'],
            'input': ('/excitation/block', 'block'), 'output': ('/twin/block', 'block'),
            'block_readers': 3, 'block_samples': 20},
        'per_sample': {
            'excitation': gen + ['-p', 'block_size:=0', '-p', 'publish_samples:=true',
                                 '-p', 'wait_for_subscribers:=2'],
            'twin': ['-p', 'input:=sample', '-p', 'publish_samples:=true',
                     '-p', 'block_size:=50'],
            'input': ('/excitation', 'sample'), 'output': ('/twin/seat_frame_accel', 'sample'),
            'block_readers': 2},
    }
    if daq_bag is not None:
        cfg['daq'] = {
            'daq': [sys.executable, '-m', 'seat_twin.cli.main', 'rig-sim', '--bag', str(daq_bag),
                    '--stamps', 'now', '--wait-subscribers', '2', '--delay', '1.0',
                    '--linger', '3.0', '--json'],
            'twin': ['-p', 'input:=sample', '-p', 'publish_samples:=true',
                     '-p', 'block_size:=50', '-r', 'excitation:=/rig/floor_accel'],
            'input': ('/rig/floor_accel', 'sample'),
            'output': ('/twin/seat_frame_accel', 'sample'), 'block_readers': 2}
    return cfg


def write_daq_bag(path: Path, duration: float) -> Path:
    """Write a 1 kHz rig bag with ``/rig/floor_accel`` (random 0.5-8 Hz, 1 m/s^2 rms, seed 7)."""
    from scipy import signal as sps

    from seat_twin.bags.io import ACCEL_STAMPED, write_bag

    n = int(round(duration * FS))
    sos = sps.butter(4, [0.5, 8.0], btype='band', fs=FS, output='sos')
    x = sps.sosfilt(sos, np.random.default_rng(7).standard_normal(n))
    x *= 1.0 / np.std(x)
    t = 1_136_073_600_000_000_000 + np.arange(n, dtype=np.int64) * 1_000_000
    write_bag(path, {'/rig/floor_accel': (ACCEL_STAMPED, t, x)}, frame_id='rig')
    return path


_STORE = []


def _typestore():
    if not _STORE:
        from rosbags.typesys import Stores, get_typestore
        _STORE.append(get_typestore(Stores.ROS2_JAZZY))
    return _STORE[0]


class Receiver:
    """The benchmark's rclpy node: input publication times, output receptions, diagnostics.

    Callbacks take the message info (``source_timestamp``, ``received_timestamp``) and the
    burst queued behind each message (``take_message`` on the handle), so the times are the
    middleware's, not this process's executor's.
    """

    def __init__(self, cfg: dict) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import AccelStamped
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import Bool, Float64MultiArray

        from seat_twin.nodes import _common as C

        self.ctx = Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node(f'bench_graph_{os.getpid()}', context=self.ctx)
        # (the EventsExecutor of rclpy 7.1.6 fails here: "SystemError: null argument to
        # internal routine" on the callbacks that take the message info)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.in_stamps: list[np.ndarray] = []     # input sample stamps
        self.in_pub: list[np.ndarray] = []        # ... and their publication times
        self.out_stamps: list[np.ndarray] = []
        self.out_recv: list[np.ndarray] = []
        self.received = 0
        self.seat_updates: list[tuple[int, int]] = []   # (received ns, last_stamp_ns)
        self.status: dict[str, dict] = {}
        self.diag_lag_ns: list[int] = []     # this process's own lag in handling diagnostics
        self.done = False
        types = {'block': Float64MultiArray, 'sample': AccelStamped}
        in_topic, in_kind = cfg['input']
        out_topic, out_kind = cfg['output']
        self._subs = {}
        self._subs['in'] = self.node.create_subscription(
            types[in_kind], in_topic, lambda m, i: self._take('in', in_kind, m, i),
            C.DATA_QOS if in_kind == 'sample' else C.BLOCK_QOS, raw=True)
        self._subs['out'] = self.node.create_subscription(
            types[out_kind], out_topic, lambda m, i: self._take('out', out_kind, m, i),
            C.DATA_QOS if out_kind == 'sample' else C.TWIN_BLOCK_QOS, raw=True)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 200)
        self.node.create_subscription(Bool, '/excitation/done', self._on_done, C.LATCHED_QOS)

    def _take(self, which: str, kind: str, raw, info) -> None:
        sub = self._subs[which]
        msgs = [(raw, info)]
        with sub.handle:
            while len(msgs) < 5000:
                got = sub.handle.take_message(sub.msg_type, sub.raw)
                if got is None:
                    break
                msgs.append(got)
        key = 'source_timestamp' if which == 'in' else 'received_timestamp'
        if kind == 'sample':   # one bulk decode per burst: the cheaper the measurement, the
            # less it disturbs the graph
            from seat_twin.bags.cdr import ACCEL_STAMPED, decode_stream
            stamps = decode_stream([r for r, _i in msgs], ACCEL_STAMPED, 0)[0]
            times = np.fromiter((i[key] for _r, i in msgs), np.int64, len(msgs))
        else:
            parts = [self._stamps(kind, r) for r, _i in msgs]
            stamps = np.concatenate(parts)
            times = np.concatenate([np.full(p.size, i[key], np.int64)
                                    for p, (_r, i) in zip(parts, msgs, strict=True)])
        if which == 'in':
            self.in_stamps.append(stamps)
            self.in_pub.append(times)
        else:
            self.out_stamps.append(stamps)
            self.out_recv.append(times)
            self.received += stamps.size

    @staticmethod
    def _stamps(kind: str, raw: bytes) -> np.ndarray:
        from seat_twin.bags.cdr import ACCEL_STAMPED, decode_stream

        if kind == 'sample':
            return decode_stream([raw], ACCEL_STAMPED, 0)[0]
        from seat_twin.graph.blocks import unpack
        return unpack(_typestore().deserialize_cdr(raw, 'std_msgs/msg/Float64MultiArray')
                      ).stamp_ns

    def _on_diag(self, msg, info) -> None:
        now = info['received_timestamp']
        self.diag_lag_ns.append(time.time_ns() - now)
        for s in msg.status:
            vals = {kv.key: kv.value for kv in s.values}
            self.status[s.name] = vals
            if s.name == 'seat: twin':
                try:
                    last = int(vals.get('last_stamp_ns', -1))
                except ValueError:
                    last = -1
                if last > 0:
                    self.seat_updates.append((now, last))

    def _on_done(self, msg) -> None:
        self.done = self.done or bool(msg.data)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.01)

    def count(self, status: str, key: str) -> float:
        try:
            return float(self.status.get(status, {}).get(key, 'nan'))
        except ValueError:
            return float('nan')

    def close(self) -> None:
        import rclpy
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def _pct(a: np.ndarray, q: float) -> float:
    return round(float(np.percentile(a, q)), 3) if a.size else float('nan')


def _stats(ms: np.ndarray) -> dict:
    return {'p50': _pct(ms, 50), 'p99': _pct(ms, 99),
            'max': round(float(ms.max()), 3) if ms.size else None, 'n': int(ms.size)}


def latency(rx: Receiver, cfg: dict) -> dict:
    """Latencies [ms] of every received output sample (see the module docstring)."""
    if not rx.in_stamps or not rx.out_stamps:
        return {}
    ins, pubs = np.concatenate(rx.in_stamps), np.concatenate(rx.in_pub)
    order = np.argsort(ins, kind='stable')
    ins, pubs = ins[order], pubs[order]
    outs, recv = np.concatenate(rx.out_stamps), np.concatenate(rx.out_recv)
    k = np.searchsorted(ins, outs)
    ok = (k < ins.size) & (ins[np.minimum(k, ins.size - 1)] == outs)
    lat = (recv[ok] - pubs[k[ok]]) * 1e-6
    res = {'from_publication_ms': _stats(lat), 'matched': int(ok.sum()),
           'over_5_ms': int(np.count_nonzero(lat > 5.0))}
    # the twin integrates the first FIRST_ESTIMATE_SAMPLES samples once their rate is
    # estimated from them (seat_twin.bags.rate: the input policy, not the transport): they
    # wait up to 64 ms by design; the same statistics without them, as a diagnostic
    from seat_twin.bags.rate import FIRST_ESTIMATE_SAMPLES
    res['from_publication_ms_after_first_estimate'] = _stats(
        (recv[ok & (k >= FIRST_ESTIMATE_SAMPLES)]
         - pubs[k[ok & (k >= FIRST_ESTIMATE_SAMPLES)]]) * 1e-6)
    if lat.size:   # where the tail comes from: the seconds of the run with a sample over 5 ms
        sec = ((outs[ok] - outs[ok].min()) // 1_000_000_000).astype(np.int64)
        worst = {}
        for s_, v in zip(sec[lat > 5.0].tolist(), lat[lat > 5.0].tolist(), strict=True):
            worst[s_] = max(worst.get(s_, 0.0), round(v, 1))
        res['seconds_with_samples_over_5_ms'] = worst
    if cfg['output'][1] == 'block':
        res['from_due_time_ms'] = _stats((recv - outs) * 1e-6)
    return res


def seat_age(rx: Receiver, t0_ns: int, t1_ns: int) -> dict:
    """SEAT update age [ms] on a 1 ms grid: t - publication of the newest evaluated sample."""
    if not rx.seat_updates or not rx.in_stamps:
        return {}
    ins, pubs = np.concatenate(rx.in_stamps), np.concatenate(rx.in_pub)
    order = np.argsort(ins, kind='stable')
    ins, pubs = ins[order], pubs[order]
    upd = np.asarray(rx.seat_updates, dtype=np.int64)
    k = np.clip(np.searchsorted(ins, upd[:, 1]), 0, ins.size - 1)
    pub_of_last = np.where(ins[k] == upd[:, 1], pubs[k], upd[:, 1])
    t1_ns = min(t1_ns, int(pubs.max()))   # to the last sample's publication
    grid = np.arange(max(t0_ns, int(upd[0, 0])), t1_ns, 1_000_000, dtype=np.int64)
    j = np.searchsorted(upd[:, 0], grid, side='right') - 1
    keep = j >= 0
    age = (grid[keep] - pub_of_last[j[keep]]) * 1e-6
    inside = (upd[:, 0] >= t0_ns) & (upd[:, 0] <= t1_ns)
    at_update = (upd[inside, 0] - pub_of_last[inside]) * 1e-6
    return {'continuous_ms': _stats(age), 'at_update_ms': _stats(at_update),
            'updates': int(inside.sum())}


def _rss_summary(trace: list) -> dict:
    """RSS [MiB] at the start of the data, after the warm-up (60 s, 90 s) and at the end.

    The first tens of seconds fill bounded buffers (the writers' keep-last histories: 500
    blocks of ``twin/block`` are 3.6 MB at 1 kHz, the six per-sample writers 2000 messages
    each), and the twin's rate estimate is refitted on the first 65 536 stamps at 65.5 s (then
    fixed, its stamps dropped), so growth is reported from the start and from both points.
    """
    warm = next((v for t, v in trace if t >= 60.0), trace[-1][1])
    warm90 = next((v for t, v in trace if t >= 90.0), trace[-1][1])
    return {'start': trace[0][1], 'after_60_s': warm, 'after_90_s': warm90,
            'end': trace[-1][1], 'growth': round(trace[-1][1] - trace[0][1], 2),
            'growth_after_60_s': round(trace[-1][1] - warm, 2),
            'growth_after_90_s': round(trace[-1][1] - warm90, 2), 'trace': trace}


def run_config(name: str, cfg: dict, executor: str, duration: float, logdir: Path,
               rss_every_s: float | None = None) -> dict:
    from seat_twin.launch.launcher import node_command
    from seat_twin.nodes._common import PARENT_PID_ENV
    from seat_twin.resources import config_path

    files = [str(config_path('graph')), str(config_path('twin_default'))]
    rx = Receiver(cfg)
    procs: dict[str, subprocess.Popen] = {}
    env = dict(os.environ)
    env[PARENT_PID_ENV] = str(os.getpid())
    tag = f'{name}_{executor}'

    def spawn(node, cmd):
        log = open(logdir / f'{tag}_{node}.log', 'wb')
        # the graph runs at the niceness the benchmark was started with: only this measuring
        # process yields (a child inherits nice 5 otherwise; lowering it needs CAP_SYS_NICE,
        # else `nice` warns in the log and the node runs at 5: reported as node_nice)
        if MEASURER_NICE:
            cmd = ['nice', '-n', str(-MEASURER_NICE), *cmd]
        procs[node] = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                       start_new_session=True, env=env)
        log.close()

    ex_p = ['-p', f'executor:={executor}']
    try:
        for node in ('twin', 'seat', 'constraints'):
            spawn(node, node_command(node, files, {}, None, cfg.get(node, []) + ex_p))
        want = cfg['block_readers']
        end = time.monotonic() + 90
        while time.monotonic() < end:
            rx.spin(0.1)
            if rx.count('twin: input', 'block_subscribers') >= want and \
                    rx.count('seat: twin', 'samples') == 0:
                break
        else:
            raise RuntimeError(f'{tag}: graph did not connect; see the logs')
        rx.spin(1.0)
        if 'daq' in cfg:
            spawn('daq', cfg['daq'])
        else:
            spawn('excitation', node_command('excitation', files, {}, None, cfg['excitation']))
        # data phase: from the first sample received to the end of data
        end = time.monotonic() + duration + 90
        while rx.received == 0 and time.monotonic() < end:
            rx.spin(0.01)
        t0, t0_ns = time.monotonic(), time.time_ns()
        s0 = {n: proc_stats(p.pid) for n, p in procs.items()}
        nice = {n: _nice(p.pid) for n, p in procs.items()}
        th0 = {n: thread_cpu(p.pid) for n, p in procs.items() if n in ('twin', 'excitation')}
        rss_trace = {n: [] for n in procs}
        next_rss = t0
        while time.monotonic() < end:
            if 'daq' in cfg and procs['daq'].poll() is not None:
                break
            if 'daq' not in cfg and rx.done:
                break
            rx.spin(0.05)
            if rss_every_s and time.monotonic() >= next_rss:
                next_rss += rss_every_s
                for n, p in procs.items():
                    st = proc_stats(p.pid)
                    if 'rss_bytes' in st:
                        rss_trace[n].append((round(time.monotonic() - t0, 1),
                                             round(st['rss_bytes'] / 2**20, 2)))
        t1, t1_ns = time.monotonic(), time.time_ns()
        s1 = {n: proc_stats(p.pid) for n, p in procs.items() if p.poll() is None}
        th1 = {n: thread_cpu(procs[n].pid) for n in th0 if procs[n].poll() is None}
        rates = {'twin_in': rx.count('twin: input', 'msgs_in_per_s'),   # at the end of the data
                 'twin_out': rx.count('twin: input', 'msgs_out_per_s'),
                 'seat_in': rx.count('seat: twin', 'node.msgs_in_per_s')}
        n_pub = int(duration * FS)
        end = time.monotonic() + 20
        while time.monotonic() < end and (rx.received < n_pub or
                                          rx.count('seat: twin', 'samples') < n_pub):
            rx.spin(0.1)
        rx.spin(1.5)
        wall = t1 - t0
        cpu = {n: round(100.0 * (s1[n]['cpu_s'] - s0[n]['cpu_s']) / wall, 1)
               for n in s1 if n in s0 and 'cpu_s' in s1[n]}
        twin_in = int(rx.count('twin: input', 'samples_in'))
        seat_n = int(rx.count('seat: twin', 'samples'))
        lat = latency(rx, cfg)
        age = seat_age(rx, t0_ns, t1_ns)
        res = {
            'executor': executor,
            'samples_published': n_pub,
            'samples_lost_twin': n_pub - twin_in,
            'samples_lost_seat': n_pub - seat_n,
            'samples_lost_receiver': n_pub - rx.received,
            'data_phase_wall_s': round(wall, 3),
            'latency': lat,
            'seat_update_age': age,
            'bench_receiver_lag_ms': _stats(np.asarray(rx.diag_lag_ns) * 1e-6),
            'cpu_percent_of_one_core': cpu,
            'node_nice': nice,
            # where a node's CPU goes, per OS thread name: the Python threads (executor, the
            # excitation's publishing thread) are all named after the interpreter, the others
            # are the middleware's
            'cpu_percent_by_thread': {
                n: {k: round(100.0 * (v - th0[n].get(k, 0.0)) / wall, 1)
                    for k, v in sorted(th1[n].items()) if v - th0[n].get(k, 0.0) > 0}
                for n in th1},
            'msgs_per_s': rates,
            'node_executors': {s.split(': ', 1)[1]: v.get('executor')
                               for s, v in rx.status.items() if s.startswith('node: ')},
        }
        if 'daq' in cfg:
            try:
                res['daq'] = json.loads(
                    (logdir / f'{tag}_daq.log').read_text().strip().splitlines()[-1])
            except (OSError, ValueError, IndexError):
                res['daq'] = None
        if rss_every_s:
            res['rss_mib'] = {n: _rss_summary(tr) for n, tr in rss_trace.items() if tr}
        return res
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs.values():
            try:
                p.wait(timeout=8)
            except subprocess.TimeoutExpired:
                p.send_signal(signal.SIGTERM)
                try:
                    p.wait(timeout=3)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait(timeout=5)
        rx.close()


def verdicts(results: dict) -> dict:
    """Each target of issue 13 with the measured figure (default executor: events)."""
    out = {}
    cfgs = results['configs']
    for ex in results['executors']:
        v = {}
        for name in ('per_sample', 'daq'):
            r = cfgs.get(name, {}).get(ex)
            if r and r.get('latency'):
                p99 = r['latency']['from_publication_ms']['p99']
                lost = r['samples_lost_twin']
                v[f'{name}: p99 latency < {TARGETS["per_sample_p99_ms"]} ms, 0 lost'] = {
                    'p99_ms': p99, 'lost': lost,
                    'met': bool(p99 < TARGETS['per_sample_p99_ms'] and lost == 0)}
        r = cfgs.get('block', {}).get(ex)
        if r and r.get('latency'):
            bound = 1000.0 * 20 / FS + TARGETS['block_p99_extra_ms']
            p99 = r['latency']['from_due_time_ms']['p99']
            v[f'block: p99 latency <= block duration + 5 ms = {bound:g} ms'] = {
                'p99_ms': p99, 'met': bool(p99 <= bound)}
        ages = {n: cfgs[n][ex]['seat_update_age']['continuous_ms']['p99']
                for n in cfgs if cfgs[n].get(ex, {}).get('seat_update_age')}
        if ages:
            v[f'SEAT update age p99 < {TARGETS["seat_age_p99_ms"]:g} ms'] = {
                'p99_ms': ages, 'met': bool(max(ages.values()) < TARGETS['seat_age_p99_ms'])}
        cpus = {n: {k: c for k, c in cfgs[n][ex]['cpu_percent_of_one_core'].items()
                    if k in ('twin', 'seat', 'constraints', 'excitation')}
                for n in cfgs if ex in cfgs[n]}
        worst = max((c for d in cpus.values() for c in d.values()), default=float('nan'))
        v[f'CPU per node <= {TARGETS["cpu_percent_per_node"]:g} % of a core'] = {
            'percent': cpus, 'worst': worst,
            'met': bool(worst <= TARGETS['cpu_percent_per_node'])}
        out[ex] = v
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--duration', type=float, default=20.0, help='seconds of data per run')
    ap.add_argument('--configs', default='block,per_sample,daq')
    ap.add_argument('--executors', default=','.join(EXECUTORS))
    ap.add_argument('--soak', type=float, default=None, metavar='S',
                    help='soak mode: per_sample on the default executor for S seconds')
    ap.add_argument('--out', default=None)
    args = ap.parse_args(argv)
    os.nice(MEASURER_NICE)   # the measuring process yields to the graph (2 shared cores)
    if 'ROS_DOMAIN_ID' not in os.environ:
        from ros_domain import claim_domain_id
        os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id(range(150, 230)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    logdir = Path(tempfile.mkdtemp(prefix='bench_graph_'))
    soak = args.soak is not None
    duration = float(args.soak) if soak else args.duration
    names = ['per_sample'] if soak else args.configs.split(',')
    executors = ['events'] if soak else args.executors.split(',')
    daq_bag = write_daq_bag(logdir / 'daq_rig', duration) if 'daq' in names else None
    all_cfg = configs(duration, daq_bag)
    results = {
        'what': ('soak: samples lost and RSS per node over a long run at 1 kHz' if soak else
                 'twin graph at 1 kHz: latency from publication, loss, SEAT age, CPU, per '
                 'executor'),
        'command': ('.venv/bin/python bench/bench_graph.py '
                    + ' '.join(argv if argv is not None else sys.argv[1:])),
        'machine': {'cpus': os.cpu_count(), 'python': platform.python_version(),
                    'loadavg_start': [round(x, 2) for x in os.getloadavg()]},
        'duration_s': duration, 'fs_hz': FS, 'executors': executors,
        'targets': TARGETS,
        # the log folder is machine-local: named on stderr, not in the committed result
        'logs': 'node logs in a temporary folder bench_graph_*, named on stderr',
        'configs': {}}
    print(f'[bench_graph] node logs in {logdir}', file=sys.stderr, flush=True)
    for name in names:
        results['configs'][name] = {}
        for ex in executors:
            print(f'[bench_graph] {name} on {ex} (load {os.getloadavg()[0]:.2f}) ...',
                  file=sys.stderr, flush=True)
            t = time.monotonic()
            r = run_config(name, all_cfg[name], ex, duration, logdir,
                           rss_every_s=10.0 if soak else None)
            r['loadavg_after'] = [round(x, 2) for x in os.getloadavg()]
            results['configs'][name][ex] = r
            short = {k: r[k] for k in ('samples_lost_twin', 'samples_lost_receiver',
                                       'cpu_percent_of_one_core')}
            short['latency'] = {k: v for k, v in r['latency'].items() if k != 'matched'}
            short['seat_age_p99'] = r['seat_update_age'].get('continuous_ms', {}).get('p99')
            print(f'[bench_graph] {name} {ex}: {json.dumps(short)} '
                  f'({time.monotonic() - t:.0f} s)', file=sys.stderr, flush=True)
    results['machine']['loadavg_end'] = [round(x, 2) for x in os.getloadavg()]
    if not soak:
        results['verdicts'] = verdicts(results)
    out = Path(args.out) if args.out else \
        ROOT / 'bench' / 'results' / ('graph_soak.json' if soak else 'graph.json')
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + '\n')
    print(json.dumps(results.get('verdicts', results['configs']), indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
