"""``seat-twin bag info / export / import`` on real and synthetic bags (in-process CLI)."""
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from seat_twin.bags import io
from seat_twin.cli.main import main

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / 'data' / 'jackal_imu_rosbag2'
HUSKY = HERE / 'data' / 'husky_ros1_30s.bag'   # real ROS 1 bag, first 30 s of test1.bag


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_info_on_real_rosbag2_sqlite3(capsys):
    info = _json(capsys, ['bag', 'info', str(FIXTURE), '--json'])
    assert info['storage'] == 'sqlite3'
    (t,) = info['topics']
    # PROVENANCE: 600 Imu messages, 50 Hz, 12 s
    assert (t['topic'], t['type'], t['count']) == ('/imu/data', 'sensor_msgs/msg/Imu', 600)
    assert t['rate_hz'] == pytest.approx(50.0, rel=1e-9)        # stamps step exactly 20 ms
    assert t['duration_s'] == pytest.approx(11.98, abs=1e-6)     # 599 steps of 20 ms


def _header_rate_and_gaps(path, topic, factor=2.0):
    """Return the reference rate and gaps of rosbags-decoded header stamps.

    The rate is the least-squares slope of stamp on sample number (``numpy.polyfit``), valid
    because no sample of these recordings is missing (every interval < 1.5 mean periods,
    asserted); a gap is an interval longer than ``factor`` periods.
    """
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    with AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        conns = [c for c in r.connections if c.topic == topic]
        t = np.array([(lambda m: m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)(
            r.deserialize(raw, c.msgtype)) for c, _t, raw in r.messages(connections=conns)])
    d = np.diff(t)
    assert d.max() < 1.5 * (t[-1] - t[0]) / (t.size - 1), 'a sample is missing: not a reference'
    period = np.polyfit(np.arange(t.size), t - t[0], 1)[0]
    return 1e9 / period, int(np.count_nonzero(d > factor * period)), d.max() * 1e-9


def test_info_on_real_ros1_bag(capsys):
    info = _json(capsys, ['bag', 'info', str(HUSKY), '--json'])
    top = {t['topic']: t for t in info['topics']}
    # husky_ros1_30s.bag.PROVENANCE (counted with rosbags' reader): /imu/data 901 messages,
    # 30.012 Hz median; odom 300, 10.098 Hz; /fix 75, 2.500 Hz; span 29.986 s
    assert (top['/imu/data']['count'], top['/husky_velocity_controller/odom']['count'],
            top['/fix']['count']) == (901, 300, 75)
    assert info['message_count'] == 901 + 300 + 75
    assert top['/imu/data']['type'] == 'sensor_msgs/msg/Imu'
    # receive rate = 1 / median receive interval, as the provenance (printed to 3 decimals)
    assert top['/imu/data']['receive_rate_hz'] == pytest.approx(30.012, abs=5e-4)
    assert top['/husky_velocity_controller/odom']['receive_rate_hz'] == pytest.approx(
        10.098, abs=5e-4)
    assert top['/fix']['receive_rate_hz'] == pytest.approx(2.500, abs=5e-4)
    assert info['duration_s'] == pytest.approx(29.986, abs=1e-3)
    assert info['storage'] == 'ros1'
    # sample rate and gaps from the header stamps (every topic here has a header), against
    # the stamps as rosbags decodes them (odom: 10.0001 Hz; the median interval, the old
    # estimator, said 10.094 Hz for its irregular stamps)
    for topic, t in top.items():
        rate, gaps, max_gap = _header_rate_and_gaps(HUSKY, topic)
        assert t['stamp_source'] == 'header' and t['serialization_format'] == 'ros1'
        assert t['rate_hz'] == pytest.approx(rate, rel=1e-12), topic
        assert (t['gaps'], t['max_gap_s']) == (gaps, max_gap), topic


def test_info_shows_what_ros2_bag_info_shows(capsys):
    bag = io.__file__.replace('seat_twin/bags/io.py', 'bags/shaker_industrial_off')
    info = _json(capsys, ['bag', 'info', '--bag', bag, '--json'])
    meta = yaml.safe_load((Path(bag) / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
    mcap = Path(bag) / 'shaker_industrial_off.mcap'
    # files, size, storage id, distro, count, per-topic type / count / serialization format:
    # as metadata.yaml (what ros2 bag info prints) and the file system say
    assert info['files'] == [{'name': mcap.name, 'bytes': mcap.stat().st_size}]
    assert info['bytes'] == mcap.stat().st_size
    assert info['storage'] == meta['storage_identifier'] == 'mcap'
    assert info['ros_distro'] == meta['ros_distro']
    assert info['message_count'] == meta['message_count']
    assert info['duration_s'] == pytest.approx(meta['duration']['nanoseconds'] * 1e-9, abs=1e-9)
    assert info['start_ns'] == meta['starting_time']['nanoseconds_since_epoch']
    assert info['start_utc'] == '2026-01-01 00:00:00.000000000 UTC'    # T0 of the shaker bags
    assert info['end_utc'] == '2026-01-01 00:02:29.995000000 UTC'      # + 149.995 s
    want = {t['topic_metadata']['name']: (t['topic_metadata']['type'], t['message_count'],
                                          t['topic_metadata']['serialization_format'])
            for t in meta['topics_with_message_count']}
    assert {t['topic']: (t['type'], t['count'], t['serialization_format'])
            for t in info['topics']} == want
    # 200 Hz stamps (5 ms), no gap
    assert all(t['rate_hz'] == pytest.approx(200.0, rel=1e-12) and t['gaps'] == 0
               for t in info['topics'])
    # text: the ros2 bag info lines, with units
    assert main(['bag', 'info', bag]) == 0
    out = capsys.readouterr().out
    for line in ('Files:             shaker_industrial_off.mcap', 'Storage id:        mcap',
                 'Duration:          149.995000000 s', 'Messages:          60000',
                 'Start:             2026-01-01 00:00:00.000000000 UTC (1767225600.000000000 s)',
                 'Topic information: Topic: /rig/seat_accel | Type: '
                 'geometry_msgs/msg/AccelStamped | Count: 30000 | Serialization Format: cdr'):
        assert line in out, line
    assert 'rate [Hz]' in out and 'seat_mass_above_sensor_kg: 15.0' in out


def test_info_rates_and_gaps_are_from_header_stamps_not_receive_times(tmp_path, capsys):
    n = 5000
    t = 1_000_000_000_000 + np.arange(n, dtype=np.int64) * 2_000_000       # 500 Hz stamps
    t[3000:] += 700_000_000                                                # one 0.702 s gap
    rng = np.random.default_rng(3)
    log_ns = np.sort(t[0] + np.arange(n) * 2_000_000 + rng.integers(0, 1_500_000, n))
    io.write_bag(tmp_path / 'b', {'/a': ('AccelStamped', t, np.zeros(n), log_ns)})
    info = _json(capsys, ['bag', 'info', str(tmp_path / 'b'), '--json'])
    (top,) = info['topics']
    assert top['rate_hz'] == pytest.approx(500.0, rel=1e-12)
    assert top['gaps'] == 1 and top['max_gap_s'] == pytest.approx(0.702, abs=1e-12)
    assert top['first_gap_at_s'] == pytest.approx(2999 * 0.002, abs=1e-12)
    assert top['duration_s'] == pytest.approx((t[-1] - t[0]) * 1e-9, abs=1e-12)
    # the receive times are jittered and have no gap: another rate
    assert top['receive_rate_hz'] != pytest.approx(500.0, rel=1e-3)
    assert main(['bag', 'info', str(tmp_path / 'b')]) == 0
    assert 'first gap 5.998 s after the first stamp' in capsys.readouterr().out


def test_info_text_shows_metadata(capsys):
    assert main(['bag', 'info', str(io.__file__).replace('seat_twin/bags/io.py',
                                                          'bags/triangular_shock')]) == 0
    out = capsys.readouterr().out
    assert 'synthesised: true' in out and '/floor/accel' in out and '500.000' in out


def test_piping_into_head_does_not_crash():
    """A reader that closes the pipe early: no traceback, the shell's SIGPIPE exit code."""
    import subprocess
    import sys
    exe = Path(sys.executable).parent / 'seat-twin'
    bag = str(HERE.parent / 'bags' / 'niae_ride_10kmh')
    for argv in (['bag', 'info', bag], ['bag', 'info', bag, '--json']):
        p = subprocess.Popen([str(exe), *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        p.stdout.close()               # before the command writes anything
        err = p.stderr.read().decode()
        assert p.wait() == 141, err
        assert 'Traceback' not in err and 'BrokenPipe' not in err


def test_bag_path_positional_or_option(capsys, tmp_path):
    a = _json(capsys, ['bag', 'info', str(FIXTURE), '--json'])
    b = _json(capsys, ['bag', 'info', '--bag', str(FIXTURE), '--json'])
    assert a == b
    assert main(['bag', 'info', str(FIXTURE), '--bag', str(HUSKY)]) == 2
    assert 'two bags given' in capsys.readouterr().err
    assert main(['bag', 'info']) == 2
    assert 'PATH or --bag PATH' in capsys.readouterr().err
    assert main(['bag', 'export', '--bag', str(FIXTURE), '--topic', '/imu/data', '--csv',
                 str(tmp_path / 'x.csv')]) == 0
    assert '600 rows' in capsys.readouterr().out


def test_export_import_round_trip(tmp_path, capsys):
    csv = tmp_path / 'imu.csv'
    assert main(['bag', 'export', str(FIXTURE), '--topic', '/imu/data', '--csv', str(csv),
                 '--field', 'accel.linear.x', '--field', 'linear_acceleration.z']) == 0
    assert '600 rows' in capsys.readouterr().out
    rows = csv.read_text().splitlines()
    assert rows[0] == 'stamp_ns,t_s,linear_acceleration.x,linear_acceleration.z'
    assert len(rows) == 601
    out = tmp_path / 'bag'
    s = _json(capsys, ['bag', 'import', str(csv), str(out), '--time-col', 'stamp_ns',
                       '--time-unit', 'ns', '--cols', 'linear_acceleration.x', '--json',
                       '--meta', 'lab=test'])
    assert s['messages'] == 600
    a = io.read_series(FIXTURE, '/imu/data', 'linear_acceleration.x')
    b = io.read_series(out, '/floor/accel', 'accel.linear.x')
    np.testing.assert_array_equal(a.t_ns, b.t_ns)
    np.testing.assert_array_equal(a.values, b.values)
    assert io.read_metadata(out)['lab'] == 'test'


def test_import_plain_csv_seconds(tmp_path):
    csv = tmp_path / 'lab.csv'
    t = np.arange(100) / 200.0
    np.savetxt(csv, np.column_stack([t, np.sin(t), np.cos(t)]), delimiter=',',
               header='time,ax,az', comments='')
    assert main(['bag', 'import', str(csv), str(tmp_path / 'b'), '--cols', 'ax,1,az',
                 '--type', 'Imu', '--topic', '/imu', '--start-ns', '1000']) == 0
    s = io.read_series(tmp_path / 'b', '/imu', 'linear_acceleration.z')
    assert s.fs_hz == pytest.approx(200.0)
    assert s.t_ns[0] == 1000
    np.testing.assert_allclose(s.values, np.cos(t))


def test_import_rejects_time_going_backwards_naming_the_line(tmp_path, capsys):
    csv = tmp_path / 'bad.csv'
    csv.write_text('t,a\n0.0,1\n0.1,2\n0.05,3\n')
    assert main(['bag', 'import', str(csv), str(tmp_path / 'b')]) == 2
    err = capsys.readouterr().err
    assert 'line 4' in err and 'strictly increase' in err
    csv.write_text('t,a\n0.0,1\n0.1,nan\n')
    assert main(['bag', 'import', str(csv), str(tmp_path / 'c')]) == 2
    assert 'line 3' in capsys.readouterr().err


def test_errors_exit_2_with_the_thing_named(tmp_path, capsys):
    assert main(['bag', 'info', str(tmp_path / 'missing')]) == 2
    assert 'missing' in capsys.readouterr().err
    assert main(['bag', 'export', str(FIXTURE), '--topic', '/nope', '--csv',
                 str(tmp_path / 'x.csv')]) == 2
    err = capsys.readouterr().err
    assert '/nope' in err and '/imu/data [sensor_msgs/msg/Imu]' in err
    assert main(['bag', 'make', 'no_such_recipe', '--out', str(tmp_path)]) == 2
    assert 'niae_ride_10kmh' in capsys.readouterr().err


def test_low_rate_imu_info_and_export_resampled(tmp_path, capsys):
    """The 50 Hz IMU of the fixture: bag info and export work; --resample gives 500 Hz."""
    info = _json(capsys, ['bag', 'info', str(FIXTURE), '--json'])
    assert info['topics'][0]['rate_hz'] == pytest.approx(50.0, rel=1e-12)   # 20 ms stamps
    csv = tmp_path / 'imu500.csv'
    s = _json(capsys, ['bag', 'export', str(FIXTURE), '--topic', '/imu/data', '--csv', str(csv),
                       '--field', 'accel.linear.x', '--resample', '500', '--json'])
    # 600 samples x 10 (polyphase up 10, down 1)
    assert s['rows'] == 6000 and s['fs_hz'] == 500.0
    assert (s['resampled']['up'], s['resampled']['down']) == (10, 1)
    assert s['resampled']['band_limit_hz'] == 25.0
    lines = csv.read_text().splitlines()
    assert lines[0].startswith('# resampled from 50 Hz to 500 Hz by scipy.signal.resample_poly')
    assert 'no content above 25 Hz' in lines[0]
    assert lines[1] == 'stamp_ns,t_s,linear_acceleration.x'
    data = np.loadtxt(csv, delimiter=',', comments='#', skiprows=2)
    a = io.read_series(FIXTURE, '/imu/data', 'linear_acceleration.x')
    assert data.shape == (6000, 3)
    np.testing.assert_array_equal(np.diff(data[:, 0]), 2_000_000)     # 2 ms stamps
    assert data[0, 0] == a.t_ns[0]
    # the csv can be imported back (the '#' lines are skipped) and is read at 500 Hz
    assert main(['bag', 'import', str(csv), str(tmp_path / 'b'), '--time-col', 'stamp_ns',
                 '--time-unit', 'ns', '--cols', 'linear_acceleration.x']) == 0
    assert io.read_series(tmp_path / 'b', '/floor/accel').fs_hz == pytest.approx(500.0)


def test_resampled_sine_equals_the_sine_at_the_new_stamps(tmp_path, capsys):
    """Independent oracle: a 2 Hz sine at 50 Hz resampled to 500 Hz is that sine.

    At the new stamps, within the Kaiser-window FIR passband ripple (measured 1.6e-3 in the
    interior; edges of 1 s excluded, where the filter runs off the record).
    """
    fs, n = 50.0, 600
    t_ns = 3_000_000_000 + np.arange(n, dtype=np.int64) * 20_000_000
    x = np.sin(2 * np.pi * 2.0 * (t_ns - t_ns[0]) * 1e-9 + 0.3)
    io.write_bag(tmp_path / 'b', {'/imu': ('Imu', t_ns, np.column_stack([x, 0 * x, 0 * x]))})
    csv = tmp_path / 'x.csv'
    assert main(['bag', 'export', str(tmp_path / 'b'), '--topic', '/imu', '--csv', str(csv),
                 '--resample', '500']) == 0
    out = capsys.readouterr().out
    assert '6000 rows' in out and '500 Hz' in out and 'resampled' in out
    d = np.loadtxt(csv, delimiter=',', comments='#', skiprows=2)
    ts = (d[:, 0] - t_ns[0]) * 1e-9
    sel = (ts > 1.0) & (ts < n / fs - 1.0)
    assert np.max(np.abs(d[sel, 2] - np.sin(2 * np.pi * 2.0 * ts[sel] + 0.3))) < 5e-3


def test_resample_refuses_non_uniform_stamps_and_bad_rates(tmp_path, capsys):
    t = 1_000_000_000 + np.arange(200, dtype=np.int64) * 20_000_000
    t[100:] += 7_000_000
    io.write_bag(tmp_path / 'b', {'/a': ('AccelStamped', t, np.zeros(200))})
    argv = ['bag', 'export', str(tmp_path / 'b'), '--topic', '/a', '--csv',
            str(tmp_path / 'x.csv'), '--resample']
    assert main(argv + ['500']) == 2
    err = capsys.readouterr().err
    assert "'/a' is not uniformly sampled" in err and 'between samples 99 and 100' in err
    assert main(['bag', 'export', str(FIXTURE), '--topic', '/imu/data', '--csv',
                 str(tmp_path / 'y.csv'), '--resample', '0']) == 2
    err = capsys.readouterr().err
    assert 'must be > 0 Hz' in err and '(option --resample)' in err


def test_export_reads_the_graphs_block_topics(tmp_path, capsys):
    """What ``launch --record`` keeps by default (Float64MultiArray blocks) exports too."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from seat_twin.graph.blocks import Block, layout
    store = get_typestore(Stores.ROS2_JAZZY)
    F64 = store.types['std_msgs/msg/Float64MultiArray']
    Lay, Dim = store.types['std_msgs/msg/MultiArrayLayout'], store.types[
        'std_msgs/msg/MultiArrayDimension']
    t = 5_000_000_000 + np.arange(300, dtype=np.int64) * 2_000_000
    chans = {'lower_body_accel': np.sin(np.arange(300) * 0.1), 'travel': np.arange(300) * 1e-5}
    with Writer(tmp_path / 'rec', version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection('/twin/block', 'std_msgs/msg/Float64MultiArray', typestore=store)
        for k in range(3):
            sl = slice(100 * k, 100 * (k + 1))
            dims, data = layout(Block(t[sl], {n: v[sl] for n, v in chans.items()}))
            msg = F64(layout=Lay(dim=[Dim(label=a, size=b, stride=s) for a, b, s in dims],
                                 data_offset=0), data=data)
            w.write(c, int(t[100 * k]), store.serialize_cdr(msg, 'std_msgs/msg/Float64MultiArray'))
    csv = tmp_path / 'b.csv'
    assert main(['bag', 'export', str(tmp_path / 'rec'), '--topic', '/twin/block', '--csv',
                 str(csv)]) == 0
    assert '300 rows of lower_body_accel, travel, 500 Hz' in capsys.readouterr().out
    d = np.loadtxt(csv, delimiter=',', skiprows=1)
    np.testing.assert_array_equal(d[:, 0].astype(np.int64), t)
    np.testing.assert_array_equal(d[:, 2], chans['lower_body_accel'])
    np.testing.assert_array_equal(d[:, 3], chans['travel'])
    assert main(['bag', 'export', str(tmp_path / 'rec'), '--topic', '/twin/block', '--csv',
                 str(csv), '--field', 'seat_accel']) == 2
    err = capsys.readouterr().err
    assert "no channel 'seat_accel'" in err and 'lower_body_accel' in err
