"""seat_twin.bags.io: round trips, the vectorised codec against rosbags' own, error cases.

Reference values are independent of the code under test: rosbags' serialize_cdr /
deserialize (the library's own codec), the real ROS 1 bag slice decoded by rosbags, and the
counts stated in the fixtures' provenance (test/data/*.PROVENANCE).
"""
import os
import shutil
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from seat_twin.bags import cdr, io
from seat_twin.errors import BagError, SignalError

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / 'data' / 'jackal_imu_rosbag2'
ROS1_BAG = HERE / 'data' / 'jackal_ros1_12s.bag'   # real ROS 1 bag, first 12 s of test2.bag
T0 = 1_700_000_000_123_456_789


def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def _stamps(n, dt_ns=2_000_000):
    return T0 + np.arange(n, dtype=np.int64) * dt_ns


def _rosbags_series(path, topic, getter):
    """Decode every message with rosbags' own deserializer (the reference)."""
    from rosbags.highlevel import AnyReader
    with AnyReader([Path(path)], default_typestore=_typestore()) as r:
        conns = [c for c in r.connections if c.topic == topic]
        out = []
        for c, _t, raw in r.messages(connections=conns):
            m = r.deserialize(raw, c.msgtype)
            out.append((m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec, getter(m)))
    return np.array([o[0] for o in out], dtype=np.int64), np.array([o[1] for o in out])


@pytest.mark.parametrize('msgtype,field,getter', [
    ('geometry_msgs/msg/AccelStamped', 'accel.linear.z', lambda m: m.accel.linear.z),
    ('sensor_msgs/msg/Imu', 'linear_acceleration.y', lambda m: m.linear_acceleration.y),
    ('geometry_msgs/msg/Vector3Stamped', 'vector.x', lambda m: m.vector.x),
    ('geometry_msgs/msg/WrenchStamped', 'force.z', lambda m: m.wrench.force.z),
])
def test_write_read_round_trip_matches_rosbags_decoder(tmp_path, msgtype, field, getter):
    rng = np.random.default_rng(1)
    n = 257
    vals = rng.normal(size=(n, 3))
    t = _stamps(n)
    io.write_bag(tmp_path / 'b', {'/t': (msgtype, t, vals)}, {'k': 'v', 'n': 3})
    s = io.read_series(tmp_path / 'b', '/t', field)
    comp = 'xyz'.index(field[-1])
    assert s.field.endswith(field)
    np.testing.assert_array_equal(s.t_ns, t)
    np.testing.assert_array_equal(s.values, vals[:, comp])
    ref_t, ref_v = _rosbags_series(tmp_path / 'b', '/t', getter)
    np.testing.assert_array_equal(ref_t, t)
    np.testing.assert_array_equal(ref_v, vals[:, comp])
    assert s.fs_hz == pytest.approx(500.0)
    assert s.t_s[-1] == pytest.approx((n - 1) * 0.002)
    assert s.ok and s.msgtype == msgtype
    assert io.read_metadata(tmp_path / 'b') == {'k': 'v', 'n': 3}


@pytest.mark.parametrize('msgtype', io.SUPPORTED_TYPES)
@pytest.mark.parametrize('frame', ['', 'f', 'floor', 'base_link_with_long_name'])
def test_vectorised_serializer_equals_rosbags_serialize_cdr(msgtype, frame):
    store = _typestore()
    t = np.array([0, 1_500_000_001, T0], dtype=np.int64)
    nd = len(cdr.LAYOUTS[msgtype])
    doubles = np.arange(3 * nd, dtype=float).reshape(3, nd) * 0.37 - 2.0
    ours = cdr.encode(msgtype, t, doubles, frame)
    for k in range(3):
        msg = store.deserialize_cdr(ours[k].tobytes(), msgtype)
        assert msg.header.frame_id == frame
        assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == t[k]
        assert bytes(store.serialize_cdr(msg, msgtype)) == ours[k].tobytes()


def test_imu_accepts_accel_linear_alias():
    assert io.resolve_field('sensor_msgs/msg/Imu', 'accel.linear.x')[0] == 'linear_acceleration.x'
    with pytest.raises(BagError, match='linear_acceleration'):
        io.resolve_field('sensor_msgs/msg/Imu', 'accel.nope.x')


def test_real_rosbag2_fixture_sqlite3_imu():
    # jackal_imu_rosbag2.PROVENANCE: 600 Imu messages at 50 Hz, the first 12 s of test2.bag
    s = io.read_series(FIXTURE, '/imu/data', 'accel.linear.x')
    assert len(s) == 600
    assert s.fs_hz == pytest.approx(50.0, rel=1e-9)   # its stamps step exactly 20 ms
    assert s.field == 'linear_acceleration.x' and s.frame_id == 'base_link'
    ref_t, ref_v = _rosbags_series(FIXTURE, '/imu/data', lambda m: m.linear_acceleration.x)
    np.testing.assert_array_equal(s.t_ns, ref_t)
    np.testing.assert_array_equal(s.values, ref_v)


def test_ros1_bag_fast_path_equals_rosbags_and_fixture():
    s1 = io.read_many(ROS1_BAG, [('/imu/data', 'linear_acceleration.x'),
                                 ('/imu/data', 'angular_velocity.z')])
    assert len(s1[0]) == 600  # jackal_ros1_12s.bag.PROVENANCE: 600 Imu messages
    ref_t, ref_v = _rosbags_series(ROS1_BAG, '/imu/data', lambda m: m.angular_velocity.z)
    np.testing.assert_array_equal(s1[1].t_ns, ref_t)
    np.testing.assert_array_equal(s1[1].values, ref_v)
    fx = io.read_series(FIXTURE, '/imu/data', 'linear_acceleration.x')
    np.testing.assert_array_equal(fx.values, s1[0].values[:600])
    np.testing.assert_array_equal(fx.t_ns, s1[0].t_ns[:600])


def test_bare_mcap_file_reads(tmp_path):
    t = _stamps(50)
    io.write_bag(tmp_path / 'b', {'/a': ('AccelStamped', t, np.arange(50.0))})
    mcap = next((tmp_path / 'b').glob('*.mcap'))
    s = io.read_series(mcap, '/a')
    np.testing.assert_array_equal(s.values, np.arange(50.0))


def test_missing_path_topic_type_field(tmp_path):
    with pytest.raises(BagError, match='does not exist'):
        io.read_series(tmp_path / 'nope', '/a')
    t = _stamps(10)
    io.write_bag(tmp_path / 'b', {'/a': ('AccelStamped', t, np.zeros(10)),
                                  '/w': ('WrenchStamped', t, np.zeros(10))})
    with pytest.raises(BagError) as exc:
        io.read_series(tmp_path / 'b', '/missing')
    msg = str(exc.value)
    assert '/missing' in msg and '/a [geometry_msgs/msg/AccelStamped]' in msg
    assert '/w [geometry_msgs/msg/WrenchStamped]' in msg
    with pytest.raises(BagError, match='vector.y'):
        io.read_series(tmp_path / 'b', '/a', 'vector.y')


def test_unsupported_type(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    store = _typestore()
    String = store.types['std_msgs/msg/String']
    with Writer(tmp_path / 's', version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection('/s', 'std_msgs/msg/String', typestore=store)
        w.write(c, 1, store.serialize_cdr(String(data='x'), 'std_msgs/msg/String'))
    with pytest.raises(BagError, match='std_msgs/msg/String.*not supported'):
        io.read_series(tmp_path / 's', '/s')


def _within(fn, timeout_s=30.0):
    """Run fn in a thread; fail (instead of hanging) if it does not return in time."""
    box = {}

    def run():
        try:
            box['ret'] = fn()
        except BaseException as exc:  # noqa: BLE001
            box['exc'] = exc
    th = threading.Thread(target=run, daemon=True)
    th.start()
    th.join(timeout_s)
    assert not th.is_alive(), f'did not return within {timeout_s} s'
    return box


@pytest.mark.parametrize('keep', [0.5, 0.97, 40])
def test_truncated_mcap_is_recovered_or_a_bag_error_never_a_hang(tmp_path, keep):
    """A cut file returns its complete records with a note, or (nothing left) a BagError.

    The recovery itself is checked message by message in test_bags_storage.py.
    """
    t = _stamps(20000)
    v = np.sin(np.arange(20000.0))
    io.write_bag(tmp_path / 'b', {'/a': ('AccelStamped', t, v)})
    f = next((tmp_path / 'b').glob('*.mcap'))
    data = f.read_bytes()
    cut = int(len(data) * keep) if keep < 1 else keep
    f.write_bytes(data[:cut])
    for path in (tmp_path / 'b', f):
        box = _within(lambda p=path: io.read_series(p, '/a'))
        if keep < 1:
            s = box['ret']
            assert 0 < len(s) < 20000
            np.testing.assert_array_equal(s.values, v[:len(s)])
            assert str(f) in s.notes[0]
        else:
            assert isinstance(box.get('exc'), BagError), box
            assert str(f) in str(box['exc'])


def test_nan_and_backwards_are_counted_not_dropped(tmp_path):
    t = _stamps(100)
    t[40] = t[38] - 1          # backwards
    t[70] = t[69]              # repeated
    v = np.arange(100.0)
    v[5] = np.nan
    io.write_bag(tmp_path / 'b', {'/a': ('AccelStamped', t, v)})
    s = io.read_series(tmp_path / 'b', '/a')
    assert len(s) == 100
    assert (s.n_nonfinite, s.n_backwards, s.n_repeated) == (1, 1, 1)
    assert not s.ok
    with pytest.raises(SignalError) as exc:
        s.validate()
    msg = str(exc.value)
    assert "'/a'" in msg and 'sample 5' in msg and 'sample 40' in msg and 'sample 70' in msg
    c, removed = s.cleaned()
    assert removed == {'nonfinite': 1, 'backwards': 2}
    assert len(c) == 97 and c.ok
    assert np.all(np.diff(c.t_ns) > 0)


def test_existing_output_is_not_overwritten(tmp_path):
    (tmp_path / 'b').mkdir()
    with pytest.raises(BagError, match='exists'):
        io.write_bag(tmp_path / 'b', {'/a': ('AccelStamped', _stamps(2), np.zeros(2))})


def test_450k_messages_write_and_read_fast(tmp_path):
    """Write and read 450 000 messages (the 15-min quarry bag at 500 Hz), values intact.

    Measured on 2 shared cores: write ~2 s, read ~1 s (printed with -s; no timed assertion,
    the machine is shared).
    """
    n = 450_000
    t = _stamps(n)
    v = np.column_stack([np.sin(np.arange(n) * 1e-3), np.zeros(n), np.cos(np.arange(n) * 1e-3)])
    t0 = time.perf_counter()
    io.write_bag(tmp_path / 'big', {'/floor/accel': ('AccelStamped', t, v)})
    t_write = time.perf_counter() - t0
    t0 = time.perf_counter()
    x, z = io.read_many(tmp_path / 'big', [('/floor/accel', 'accel.linear.x'),
                                           ('/floor/accel', 'accel.linear.z')])
    t_read = time.perf_counter() - t0
    print(f'450k AccelStamped: write {t_write:.2f} s, read {t_read:.2f} s')
    np.testing.assert_array_equal(x.values, v[:, 0])
    np.testing.assert_array_equal(z.t_ns, t)
    shutil.rmtree(tmp_path / 'big')


def test_bag_info_counts_rates_and_gaps(tmp_path):
    t = _stamps(1000)
    t[500:] += 1_000_000_000   # one 1 s gap
    io.write_bag(tmp_path / 'b', {'/a': ('AccelStamped', t, np.zeros(1000)),
                                  '/v': ('Vector3Stamped', _stamps(100, 20_000_000),
                                         np.zeros(100))}, {'synthesised': True})
    info = io.bag_info(tmp_path / 'b')
    top = {d['topic']: d for d in info['topics']}
    assert top['/a']['count'] == 1000 and top['/v']['count'] == 100
    assert top['/a']['rate_hz'] == pytest.approx(500.0)
    assert top['/v']['rate_hz'] == pytest.approx(50.0)
    assert top['/a']['gaps'] == 1 and top['/a']['max_gap_s'] == pytest.approx(1.002)
    assert info['storage'] == 'mcap' and info['metadata'] == {'synthesised': True}
    assert info['message_count'] == 1100
    assert os.path.isdir(tmp_path / 'b')


def test_bag_topics_lists_bag_info_topics_without_reading_messages(tmp_path, monkeypatch):
    io.write_bag(tmp_path / 'b', {'/a': ('AccelStamped', _stamps(300), np.zeros(300)),
                                  '/w': ('WrenchStamped', _stamps(30, 20_000_000),
                                         np.zeros(30))}, {})
    expected = {d['topic']: d['type'] for d in io.bag_info(tmp_path / 'b')['topics']}

    from seat_twin.bags import storage
    real_open = storage.open_bag

    def open_without_messages(path):
        reader, check = real_open(path)

        def no_messages(*_a, **_k):
            raise AssertionError('bag_topics read a message')
        reader.messages = no_messages
        return reader, check

    monkeypatch.setattr(storage, 'open_bag', open_without_messages)
    assert io.bag_topics(tmp_path / 'b') == expected == {
        '/a': 'geometry_msgs/msg/AccelStamped', '/w': 'geometry_msgs/msg/WrenchStamped'}
    with pytest.raises(BagError, match='does not exist'):
        io.bag_topics(tmp_path / 'nope')
