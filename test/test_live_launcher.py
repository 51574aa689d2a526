"""The launcher at its limits: loss, dead and stalled input, hung nodes, kill -9, disks, Ctrl-C.

Issue 13 items 2-4, 6-8 and issue 14's recordings, each on the real processes:

- the end-of-data limit comes from the bag's real duration and rate (no process started);
- ``launch --rig`` with nothing publishing: an error naming the topic, exit 2, no NaN;
- a rig that stalls 3 s (stamps continuous) and then drops 100 stamps: the stall is reported
  (STALE, in the summary and in ``monitor``, which ends with ``ended``), exactly 100 samples
  are lost, exit 1;
- Ctrl-C: exit 130, the summary printed, progress lines on stderr while it ran;
- a node stopped with SIGSTOP is reported by its heartbeat age, and the run completes;
- ``kill -9`` of the launcher: every node process ends, the recording is complete and
  readable;
- ``--record`` on a read-only directory: refused before anything starts; on a full disk: the
  run ends with the error, the summary is printed, the MCAP has its footer;
- a recording is read by ``seat``, ``bag export`` and the MCAP library: ``seat`` equals the
  summary of the run, chunks are zstd, the per-sample standard topics hold every sample;
- two graphs in two namespaces run at once and never cross.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip('rclpy')

from graph_helpers import (  # noqa: E402
    FS,
    ROOT,
    T0_NS,
    Listener,
    Proc,
    last_json,
    launch_cmd,
    make_bag,
    seat_twin,
)


def _children(pid: int) -> list[int]:
    """Pids whose parent is ``pid`` (from /proc)."""
    out = []
    for d in Path('/proc').iterdir():
        if not d.name.isdigit():
            continue
        try:
            ppid = int((d / 'stat').read_text().rsplit(')', 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        if ppid == pid:
            out.append(int(d.name))
    return out


def _cmdline(pid: int) -> str:
    try:
        return Path(f'/proc/{pid}/cmdline').read_bytes().replace(b'\0', b' ').decode()[:200]
    except OSError:
        return '?'


def _alive(pid: int) -> bool:
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except OSError:
        return False
    return state != 'Z'


def _can_mount() -> bool:
    if os.geteuid() != 0:
        return False
    import tempfile

    probe = Path(tempfile.mkdtemp(prefix='seat_twin_mount_probe_'))
    ok = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=64k', 'tmpfs', str(probe)],
                        capture_output=True).returncode == 0
    if ok:
        subprocess.run(['umount', str(probe)], capture_output=True)
    probe.rmdir()
    return ok


# --------------------------------------------------------------------------- no processes
def test_end_of_data_limit_follows_the_bags_duration_and_rate(tmp_path):
    """600 s at 200 Hz: the old 500 Hz rule gave up at 540 s; the limit now exceeds the bag."""
    from seat_twin.bags.io import ACCEL_STAMPED, write_bag
    from seat_twin.launch.launcher import GraphLauncher, LaunchOptions

    fs, dur = 200.0, 600.0
    n = int(fs * dur)
    t = T0_NS + np.arange(n, dtype=np.int64) * 5_000_000
    write_bag(tmp_path / 'long', {'/floor/accel': (ACCEL_STAMPED, t, np.zeros(n))})
    old_rule = 60.0 + 2.0 * (n / 500.0)
    assert old_rule < dur                       # the failure of issue 13, item 8
    for rate in (1.0, 2.0, 0.5):
        g = GraphLauncher(LaunchOptions(bag=str(tmp_path / 'long'), rate=rate,
                                        log_dir=str(tmp_path / 'logs')))
        g.bag_info = g._read_bag_info()
        assert g.bag_info['samples'] == n
        assert g.bag_info['duration_s'] == pytest.approx((n - 1) / fs, abs=1e-9)
        assert g.bag_info['fs_hz'] == pytest.approx(fs, rel=1e-12)
        assert g._end_limit_s() > (n - 1) / fs / rate + 20.0


def test_bundled_quarry_cycle_fits_its_limit():
    from seat_twin.launch.launcher import GraphLauncher, LaunchOptions

    g = GraphLauncher(LaunchOptions(bag=str(ROOT / 'bags' / 'quarry_work_cycle_15min')))
    g.bag_info = g._read_bag_info()
    assert g.bag_info['duration_s'] > 14 * 60
    assert g._end_limit_s() > g.bag_info['duration_s'] + 20.0


def test_demo_keeps_discovery_on_this_host_unless_set():
    from seat_twin.cli.demo import localhost_discovery

    env: dict[str, str] = {}
    assert localhost_discovery(env) and env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    env = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}
    assert not localhost_discovery(env) and env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'


def test_namespace_names_and_commands():
    from seat_twin.launch.launcher import GraphError, GraphLauncher, LaunchOptions

    g = GraphLauncher(LaunchOptions(rig=True, namespace='rig_a'))
    cmds = {k: ' '.join(v) for k, v in g.commands().items()}
    for node in ('twin', 'seat', 'constraints'):
        assert '__ns:=/rig_a' in cmds[node]
    assert 'excitation:=/rig_a/rig/floor_accel' in cmds['twin']
    assert 'rig.base_topic:=/rig_a/rig/floor_accel' in cmds['seat']
    assert 'twin_node:=/rig_a/twin' in cmds['constraints']
    with pytest.raises(GraphError, match='namespace'):
        GraphLauncher(LaunchOptions(namespace='2nd rig'))


# --------------------------------------------------------------------------- rig input
def test_dead_input_is_an_error_naming_the_topic(tmp_path):
    with Proc(launch_cmd('--rig', '--input-timeout', '2', '--json', '--log-dir',
                         tmp_path / 'logs'), timeout=120) as p:
        rc, out, err = p.finish()
    assert rc == 2, (out, err)
    assert '/rig/floor_accel' in err and 'dead' in err, err
    res = last_json(out)
    g = res['graph']
    assert 'SEAT1' not in res and 'nan' not in out.lower()
    assert g['samples_lost'] == 0 and isinstance(g['samples_lost'], int)
    assert g['input']['state'] == 'dead'


def _publish_floor(lis, pub, t0_ns: int, k0: int, n: int) -> None:
    """Publish samples k0 .. k0+n-1 of a 500 Hz floor stream in real time (chunks of 10)."""
    from geometry_msgs.msg import AccelStamped

    period = int(1e9 / FS)
    start = time.monotonic()
    for i in range(0, n, 10):
        for k in range(k0 + i, k0 + min(i + 10, n)):
            m = AccelStamped()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(t0_ns + k * period, 10**9)
            m.accel.linear.x = 0.5 * math.sin(2 * math.pi * 1.6 * k / FS)
            pub.publish(m)
        due = start + (i + 10) / FS
        while time.monotonic() < due:
            lis.ex.spin_once(timeout_sec=max(0.0, due - time.monotonic()))


@pytest.fixture(scope='module')
def rig_stall_and_loss(tmp_path_factory):
    from geometry_msgs.msg import AccelStamped

    d = tmp_path_factory.mktemp('rig_stall')
    lis = Listener('stall_test')
    states = []
    try:
        pub = lis.node.create_publisher(AccelStamped, '/rig/floor_accel', 1000)
        mon = Proc([sys.executable, '-m', 'seat_twin.cli.main', 'monitor', '--json', '--period',
                    '0.25', '--duration', '60'], timeout=90, log=d / 'monitor.log')
        with mon, Proc(launch_cmd('--rig', '--duration', '22', '--json', '--log-dir',
                                  d / 'logs'), timeout=150) as p:
            lis.wait_for(lambda: lis.get('twin: input', 'block_subscribers', 0) >= 2
                         and pub.get_subscription_count() >= 2, 90, 'rig graph up', procs=[p])
            t0 = time.time_ns()
            _publish_floor(lis, pub, t0, 0, 1000)            # 2 s
            lis.spin(3.0)                                    # a 3 s stall, stamps continuous
            _publish_floor(lis, pub, t0, 1000, 500)
            _publish_floor(lis, pub, t0, 1600, 500)          # stamps 1500-1599 never sent
            lis.wait_for(lambda: lis.get('twin: input', 'samples_in', 0) >= 2000, 30,
                         'twin received the rig samples', procs=[p])
            rc, out, err = p.finish()
            lis.spin(4.0)                                    # the monitor sees the end
            mon.interrupt()
            mon.finish(20)
        for line in (d / 'monitor.log').read_text().splitlines():
            if line.startswith('{'):
                states.append(json.loads(line)['liveness'])
    finally:
        lis.close()
    return {'rc': rc, 'out': out, 'err': err, 'res': last_json(out), 'states': states}


def test_lost_stamps_are_counted_and_exit_1(rig_stall_and_loss):
    r = rig_stall_and_loss
    g = r['res']['graph']
    assert r['rc'] == 1, r['err']
    assert g['samples_in'] == 2000 and g['samples_lost'] == 100, g['loss']
    assert '100 sample(s) lost' in r['err']
    assert not g['interrupted'] and all(n['returncode'] == 0 for n in g['nodes'].values())


def test_stall_is_reported_stale_in_summary_and_monitor(rig_stall_and_loss):
    from seat_twin.launch.launcher import format_summary

    r = rig_stall_and_loss
    inp = r['res']['graph']['input']
    assert inp['stalls'] >= 1 and inp['longest_stall_s'] >= 1.0, inp
    assert 'STALE' in r['err']                      # reported as it happened
    text = format_summary(r['res'])
    assert 'STALE' in text and 'lost 100' in text
    seq = [s['state'] for s in r['states']]
    assert 'running' in seq and 'STALE' in seq, seq
    assert seq[-1] == 'ended', seq
    live = [s for s in r['states'] if s['state'] == 'running']
    assert live[-1]['input']['samples_in'] > 0 and live[-1]['input']['data_age_s'] is not None
    assert any(s['nodes'] for s in r['states'])


# --------------------------------------------------------------------------- bag runs
def test_ctrl_c_exits_130_after_progress_and_a_summary(tmp_path):
    bag = tmp_path / 'ride'
    make_bag(bag, 14.0, seed=4)
    log = tmp_path / 'launch.log'
    with Proc(launch_cmd('--bag', bag, '--log-dir', tmp_path / 'logs'), timeout=120,
              log=log) as p:
        end = time.monotonic() + 90
        while time.monotonic() < end:
            text = log.read_text()
            if text.count(' samples (') >= 3:
                break
            assert p.alive(), text
            time.sleep(0.2)
        p.interrupt()
        rc = p.p.wait(timeout=60)
    text = log.read_text()
    assert rc == 130, text
    assert 'starting twin, seat, constraints, excitation' in text and 'graph connected' in text
    prog = [ln for ln in text.splitlines() if ' samples (' in ln]
    assert len(prog) >= 3 and all('SEAT1' in ln and 'input' in ln for ln in prog), prog
    assert 'SEAT (twin, ' in text and '(interrupted)' in text and 'lost 0' in text


def test_stopped_node_is_noticed_by_its_heartbeat(tmp_path):
    bag = tmp_path / 'ride'
    make_bag(bag, 20.0, seed=6)
    lis = Listener('hung_test')
    try:
        with Proc(launch_cmd('--bag', bag, '--json', '--log-dir', tmp_path / 'logs'),
                  timeout=150) as p:
            # the seat node's own status (its pid) comes on its heartbeat, which may arrive
            # after the twin's first statuses: wait for both
            lis.wait_for(lambda: lis.get('twin: input', 'samples_in', 0) > 500
                         and lis.get('node: /seat', 'pid') is not None, 90,
                         'data flowing and the seat node heard', procs=[p])
            pid = int(lis.get('node: /seat', 'pid'))
            os.kill(pid, signal.SIGSTOP)
            lis.spin(8.0)                    # > hung_s (5 s) without a heartbeat
            os.kill(pid, signal.SIGCONT)
            rc, out, err = p.finish()
    finally:
        lis.close()
    res = last_json(out)
    assert rc == 0, err
    assert 'node seat' in err and 'has not answered' in err and 'stopped' in err, err
    assert 'node seat answers again' in err
    g = res['graph']
    assert g['nodes']['seat']['hangs'] == 1 and g['samples_lost'] == 0
    assert g['samples_evaluated'] == g['samples_expected'] == 10000


def test_kill_9_of_the_launcher_ends_every_node_and_keeps_the_recording(tmp_path):
    from mcap.reader import make_reader

    from seat_twin.graph.recording import read_blocks

    bag = tmp_path / 'ride'
    make_bag(bag, 30.0, seed=7)
    out = tmp_path / 'rec'
    lis = Listener('kill9_test')
    try:
        with Proc(launch_cmd('--bag', bag, '--record', out, '--log-dir', tmp_path / 'logs'),
                  timeout=150) as p:
            lis.wait_for(lambda: lis.get('twin: input', 'samples_in', 0) > 1500, 90,
                         'data flowing', procs=[p])
            kids = _children(p.p.pid)
            assert len(kids) == 5, kids          # excitation, twin, seat, constraints, recorder
            os.kill(p.p.pid, signal.SIGKILL)
            p.p.wait(timeout=10)
            end = time.monotonic() + 30
            while any(_alive(k) for k in kids) and time.monotonic() < end:
                time.sleep(0.2)
            left = {k: _cmdline(k) for k in kids if _alive(k)}
            for k in left:
                os.kill(k, signal.SIGKILL)
    finally:
        lis.close()
    assert not left, f'node processes still running after kill -9 of the launcher: {left}'
    assert (out / 'metadata.yaml').is_file()
    with open(out / 'rec.mcap', 'rb') as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count > 0
    blk = read_blocks(out, '/twin/block')
    assert len(blk) >= 1000
    np.testing.assert_array_equal(np.diff(blk.stamp_ns), np.full(len(blk) - 1, 2_000_000))


@pytest.fixture()
def small_disk(tmp_path):
    """Yield a directory on a 384 KiB tmpfs (root), else None (then RLIMIT_FSIZE is used)."""
    mnt = tmp_path / 'disk'
    mnt.mkdir()
    if _can_mount():
        subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=384k', 'tmpfs', str(mnt)],
                       check=True)
        yield mnt
        subprocess.run(['umount', '-l', str(mnt)], check=False)
    else:
        yield None


def test_recording_on_a_read_only_directory_is_refused_before_start(tmp_path):
    ro = tmp_path / 'ro'
    ro.mkdir()
    mounted = False
    if _can_mount():
        subprocess.run(['mount', '-t', 'tmpfs', '-o', 'ro,size=64k', 'tmpfs', str(ro)],
                       check=True)
        mounted = True
    elif os.geteuid() != 0:
        ro.chmod(0o500)
    else:
        pytest.skip('root without mount permission: cannot make a read-only directory')
    try:
        res = seat_twin('launch', '--record', ro / 'out', '--log-dir', tmp_path / 'logs',
                        timeout=60)
    finally:
        if mounted:
            subprocess.run(['umount', '-l', str(ro)], check=False)
        else:
            ro.chmod(0o700)
    assert res.returncode == 2, (res.stdout, res.stderr)
    assert 'not writable' in res.stderr and str(ro) in res.stderr
    assert not (tmp_path / 'logs' / 'twin.log').exists()     # refused before any node started


def test_recording_on_a_full_disk_ends_with_error_summary_and_footer(tmp_path, small_disk):
    from mcap.reader import make_reader

    bag = tmp_path / 'ride'
    make_bag(bag, 20.0, seed=8)
    cmd = launch_cmd('--bag', bag, '--log-dir', tmp_path / 'logs', '--topics',
                     'twin/lower_body_accel,twin/upper_body_accel,excitation,twin/block')
    if small_disk is not None:
        out = small_disk / 'rec'
        preexec = None
    else:   # no tmpfs: a 384 KiB file size limit for the launcher and its children
        import resource

        out = tmp_path / 'rec'

        def preexec():
            resource.setrlimit(resource.RLIMIT_FSIZE, (384 * 1024, 384 * 1024))
    proc = subprocess.run([str(c) for c in cmd] + ['--record', str(out)], capture_output=True,
                          text=True, timeout=150, cwd=ROOT, preexec_fn=preexec)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert 'No space left on device' in proc.stderr or 'File too large' in proc.stderr
    assert 'RECORDING FAILED' in proc.stdout and 'SEAT (twin, ' in proc.stdout
    with open(next(out.glob('*.mcap')), 'rb') as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count > 0
    from seat_twin.bags.io import read_series
    s = read_series(out, '/twin/lower_body_accel')
    assert len(s) > 500 and np.all(np.diff(s.t_ns) == 2_000_000)


# --------------------------------------------------------------------------- recordings
@pytest.fixture(scope='module')
def recorded_run(tmp_path_factory):
    d = tmp_path_factory.mktemp('recorded')
    bag = d / 'ride'
    t, x = make_bag(bag, 16.0, seed=3)
    out = d / 'rec'
    with Proc(launch_cmd('--bag', bag, '--rate', 8, '--record', out, '--json', '--log-dir',
                         d / 'logs'), timeout=150) as p:
        rc, stdout, stderr = p.finish()
    assert rc == 0, stderr
    return {'bag': bag, 'out': out, 't': t, 'x': x, 'res': last_json(stdout, stderr, rc), 'dir': d}


def test_seat_on_the_recording_equals_the_summary(recorded_run):
    r = recorded_run
    res = seat_twin('seat', '--bag', r['out'], '--base-topic', '/excitation', '--seat-topic',
                    '/twin/lower_body_accel', '--back-topic', '/twin/upper_body_accel', '--json')
    assert res.returncode == 0, res.stderr
    seat = last_json(res.stdout)
    for key in ('SEAT1', 'SEAT2', 'SEAT_vdv'):
        # same samples, same evaluation code (measured: equal to the last digit)
        assert seat[key] == pytest.approx(r['res'][key], rel=1e-12), key
    assert seat['seat']['aw_wd'] == pytest.approx(r['res']['seat']['aw_wd'], rel=1e-12)


def test_recording_holds_the_per_sample_standard_topics_zstd(recorded_run):
    from mcap.reader import make_reader

    from seat_twin.bags.io import read_metadata, read_series
    from seat_twin.model.params import TwinParams
    from seat_twin.model.stepper import simulate

    r = recorded_run
    n = len(r['t'])
    ref = simulate(TwinParams(), r['x'], FS)
    s = read_series(r['out'], '/twin/lower_body_accel')
    np.testing.assert_array_equal(s.t_ns, r['t'])
    np.testing.assert_array_equal(s.values, ref.lower_body_accel)
    trav = read_series(r['out'], '/twin/suspension_travel', 'vector.y')
    np.testing.assert_array_equal(trav.values, ref.travel_velocity)
    exc = read_series(r['out'], '/excitation')
    np.testing.assert_array_equal(exc.values, r['x'])
    counts = r['res']['graph']['record']['messages']
    assert all(counts[t] == n for t in ('/excitation', '/twin/seat_frame_accel',
                                        '/twin/backrest_force', '/twin/seat_pan_force'))
    with open(next(r['out'].glob('*.mcap')), 'rb') as f:
        summary = make_reader(f).get_summary()
    assert {c.compression for c in summary.chunk_indexes} == {'zstd'}
    meta = read_metadata(r['out'])
    assert 'derived' in json.dumps(meta) or 'seat_twin.derived_topics' in json.dumps(meta)


def test_bag_export_reads_the_recording(recorded_run, tmp_path):
    csv = tmp_path / 'lower.csv'
    res = seat_twin('bag', 'export', recorded_run['out'], '--topic', '/twin/lower_body_accel',
                    '--csv', csv)
    assert res.returncode == 0, res.stderr
    rows = csv.read_text().strip().splitlines()
    assert len(rows) >= len(recorded_run['t'])       # a header line and one row per sample


# --------------------------------------------------------------------------- namespaces
def test_two_graphs_in_two_namespaces_do_not_cross(tmp_path):
    runs = {}
    for ns, seed in (('lab_a', 11), ('lab_b', 12)):
        bag = tmp_path / f'ride_{ns}'
        make_bag(bag, 8.0, seed=seed)
        runs[ns] = {'bag': bag}
    procs = {ns: Proc(launch_cmd('--bag', r['bag'], '--rate', 4, '--namespace', ns, '--json',
                                 '--log-dir', tmp_path / f'logs_{ns}'), timeout=180)
             for ns, r in runs.items()}
    try:
        for ns, p in procs.items():
            runs[ns]['rc'], out, err = p.finish()
            runs[ns]['res'] = last_json(out)
            runs[ns]['err'] = err
    finally:
        for p in procs.values():
            p.__exit__(None, None, None)
    for ns, r in runs.items():
        assert r['rc'] == 0, r['err']
        g = r['res']['graph']
        assert g['namespace'] == f'/{ns}'
        assert g['samples_in'] == g['samples_evaluated'] == 4000, g
        sim = last_json(seat_twin('simulate', '--bag', r['bag'], '--json').stdout)
        for key in ('SEAT1', 'SEAT2', 'SEAT_vdv'):
            assert r['res'][key] == pytest.approx(sim[key], rel=1e-13), (ns, key)
    assert runs['lab_a']['res']['SEAT1'] != runs['lab_b']['res']['SEAT1']


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_monitor_started_in_a_scripts_background_still_stops_on_ctrl_c(sig):
    """A background job of a non-interactive shell inherits SIGINT *ignored* (POSIX).

    ``monitor`` installs its stop signals itself (as the launcher does), so Ctrl-C and
    SIGTERM end it cleanly (exit 0) instead of leaving it running until ``--duration``.
    """
    import select

    p = subprocess.Popen([sys.executable, '-m', 'seat_twin.cli.main', 'monitor', '--json',
                          '--period', '0.2', '--duration', '120'],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                         start_new_session=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        ready, _, _ = select.select([p.stdout], [], [], 60)
        assert ready and p.stdout.readline().startswith('{'), 'monitor printed no view'
        p.send_signal(sig)
        try:
            _out, err = p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            pytest.fail(f'monitor did not stop on {sig.name} (SIGINT inherited ignored)')
        assert p.returncode == 0, err
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.communicate()
