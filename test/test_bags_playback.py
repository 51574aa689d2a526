"""ROS-free replay scheduling and the excitation generators, against closed forms."""
import numpy as np
import pytest
from scipy import signal

from seat_twin.bags import playback as pb
from seat_twin.bags import synth
from seat_twin.errors import ParameterError, SignalError

MS = 1_000_000


def _bag(n=10, dt=2 * MS, loop=False, **kw):
    t = 5 + np.arange(n, dtype=np.int64) * dt
    return pb.BagSource(t, np.arange(n, dtype=float), loop=loop, **kw)


def test_samples_become_due_at_their_scaled_time():
    p = pb.Playback(_bag(), rate=1.0)
    p.start(1000 * MS)
    assert list(p.due(1000 * MS)) == [0]
    assert list(p.due(1003 * MS)) == [1]          # sample 1 at 2 ms is due at 1002 ms
    assert list(p.due(1007 * MS)) == [2, 3]
    p.set_rate(2.0, 1007 * MS)                    # play time 7 ms, then twice as fast
    assert list(p.due(1008 * MS)) == [4]          # play 9 ms: sample 4 (8 ms)
    assert p.due_wall_ns(5) == pytest.approx(1008.5 * MS)
    assert list(p.due(1100 * MS)) == [5, 6, 7, 8, 9]
    assert p.finished


def test_pause_freezes_and_resume_skips_nothing():
    p = pb.Playback(_bag(n=100))
    p.start(0)
    taken = list(p.due(10 * MS))
    p.pause(11 * MS)
    assert p.play_ns(500 * MS) == 11 * MS
    assert len(p.due(500 * MS)) == 0 and p.due_wall_ns(p.next_i) is None
    p.resume(500 * MS)
    taken += list(p.due(520 * MS))               # play time 31 ms
    assert taken == list(range(16))


def test_loop_keeps_stamps_increasing_with_nominal_seam():
    src = _bag(n=5, loop=True)
    t = src.t_rel_ns(np.arange(12))
    assert np.all(np.diff(t) == 2 * MS)
    assert src.n_total is None
    np.testing.assert_array_equal(src.values(np.arange(7))[0], [0, 1, 2, 3, 4, 0, 1])


def test_offset_and_duration_select_bag_time():
    src = _bag(n=100, start_offset_s=0.010, duration_s=0.020)
    assert src.n == 10 and src.x[0] == 5.0
    with pytest.raises(ParameterError, match='selects no sample'):
        _bag(n=10, start_offset_s=1.0)
    with pytest.raises(SignalError, match='no samples'):
        pb.BagSource(np.zeros(0, np.int64), np.zeros(0))


def test_asap_takes_bursts():
    p = pb.Playback(_bag(n=10))
    p.start(0)
    assert list(p.take_all(4)) == [0, 1, 2, 3]
    assert list(p.take_all(100)) == list(range(4, 10))
    assert p.finished


def test_bad_rate_rejected():
    p = pb.Playback(_bag())
    p.start(0)
    for bad in (0.0, -1.0, float('nan'), float('inf')):
        with pytest.raises(ParameterError, match='rate'):
            p.set_rate(bad, 0)


def test_sine_generator_amplitude_frequency_and_live_change():
    g = pb.GeneratorSource(pb.GeneratorSettings(kind='sine', amplitude=2.0, freq_hz=4.0,
                                                fs_hz=400.0))
    k = np.arange(400)
    x, _ = g.values(k)
    np.testing.assert_allclose(x, 2.0 * np.sin(2 * np.pi * 4.0 * k / 400.0), atol=1e-12)
    g.settings.amplitude = 0.5
    assert np.max(np.abs(g.values(k)[0])) == pytest.approx(0.5)
    assert g.n_total is None


def test_sweep_instantaneous_frequency_log():
    # logarithmic sweep f(t) = f0 (f1/f0)^(t/T): zero crossings spacing gives f
    fs, f0, f1, T = 2000.0, 1.0, 16.0, 8.0
    t = np.arange(int(T * fs)) / fs
    x = synth.swept_sine(t, f0, f1, T, 1.0)
    z = np.flatnonzero(np.diff(np.signbit(x)))
    tz = t[z] - x[z] / fs / (x[z + 1] - x[z])          # crossing interpolated in its sample
    f_est = 0.5 / np.diff(tz)
    t_mid = 0.5 * (tz[1:] + tz[:-1])
    f_true = f0 * (f1 / f0) ** (t_mid / T)
    # what is left is the half period's mean frequency taken at its midpoint: measured 7.9e-4
    np.testing.assert_allclose(f_est, f_true, rtol=2e-3)
    assert np.max(np.abs(x)) == pytest.approx(1.0, abs=1e-9)          # measured 2.4e-10


def test_band_limited_random_rms_and_band():
    g = synth.BandLimitedRandom(1.2, 0.5, 8.0, 200.0, period_s=64.0, seed=3)   # §3.1's test
    x = g(np.arange(int(64 * 200)))
    assert np.sqrt(np.mean(x ** 2)) == pytest.approx(1.2, rel=1e-12)   # scaled to it
    # one period's DFT: nothing outside 0.5-8 Hz (measured 1e-31 of the energy)
    spec = np.abs(np.fft.rfft(x)) ** 2
    fr = np.fft.rfftfreq(x.size, 1 / 200.0)
    assert spec[(fr < 0.5) | (fr > 8.0)].sum() < 1e-20 * spec.sum()
    # Welch's Hann segments leak a little across the band edges: measured 0.66 %
    f, p = signal.welch(x, fs=200.0, nperseg=4096)
    df = f[1] - f[0]
    inside = p[(f >= 0.5) & (f <= 8.0)].sum() * df
    assert inside / (p.sum() * df) > 0.98
    # periodic: sample k and k + period are equal
    np.testing.assert_array_equal(g(np.arange(10)), g(np.arange(10) + 64 * 200))


def test_triangular_shock_closed_form():
    t = np.array([0.0, 0.05, 0.1, 0.5, 0.9, 1.0]) + 1.0
    x = synth.triangular_shock(t, t0_s=1.0)
    np.testing.assert_allclose(x, [0.0, -2.25, -4.5, -4.5 * 0.4 / 0.8, 0.0, 0.0], rtol=0,
                               atol=1e-14)                              # measured 1.8e-15
    g = pb.GeneratorSource(pb.GeneratorSettings(kind='shock', amplitude=4.5, fs_hz=500.0))
    assert g.n_total == int(round((1.0 + 0.9 + 2.1) * 500))
    vals = g.values(np.arange(g.n_total))[0]
    assert vals.min() == pytest.approx(-4.5) and np.argmin(vals) == int(1.1 * 500)


def test_generator_parameter_errors_name_the_parameter():
    with pytest.raises(ParameterError, match="kind 'square'"):
        pb.GeneratorSource(pb.GeneratorSettings(kind='square'))
    with pytest.raises(ParameterError, match='freq_hz'):
        pb.GeneratorSource(pb.GeneratorSettings(kind='sine', freq_hz=-1.0))
    with pytest.raises(ParameterError, match='t_peak_s'):
        synth.triangular_shock(np.zeros(1), t_peak_s=1.0, duration_s=0.5)


def test_replay_plan_publishes_the_record_as_recorded():
    """NaN values and stamps going back are published; the schedule is the recording time."""
    t = 10**15 + np.arange(20, dtype=np.int64) * 2 * MS
    x = np.arange(20, dtype=float)
    x[5] = np.nan
    t[8] = t[7]                                 # repeated stamp
    t[12:] -= 3_000 * MS                        # the clock went back 3 s
    log = np.maximum.accumulate(t)              # how write_bag records it (and rosbag2 plays)
    series = type('S', (), {'t_ns': t, 'values': x, 'log_ns': log})()
    plan = pb.replay_plan(series)
    assert plan.n == plan.n_total == 20
    np.testing.assert_array_equal(plan.stamp_ns, t)
    np.testing.assert_array_equal(plan.values, x)             # NaN included
    np.testing.assert_array_equal(plan.play_ns, log - log[0])
    assert np.all(np.diff(plan.play_ns) >= 0)
    # offset and duration select recording time, as ros2 bag play --start-offset
    part = pb.replay_plan(series, start_offset_s=0.004, duration_s=0.010)
    np.testing.assert_array_equal(part.index, [2, 3, 4, 5, 6])
    # a loop shifts stamps and playback time by the span plus one period per pass
    lp = pb.replay_plan(series, duration_s=0.010, loop=True, period_ns=2 * MS)
    st, v = lp.samples(np.arange(12))
    assert lp.n_total is None and lp.loop_period_ns == 10 * MS
    np.testing.assert_array_equal(st[5:10], t[:5] + 10 * MS)
    np.testing.assert_array_equal(v[10:12], x[:2])


def test_the_launcher_expects_what_the_replay_publishes(tmp_path):
    from seat_twin.bags.io import ACCEL_STAMPED, read_series, write_bag
    from seat_twin.launch.launcher import GraphLauncher, LaunchOptions

    n = 300
    t = 10**18 + np.arange(n, dtype=np.int64) * 2 * MS
    x = np.sin(np.arange(n) * 0.1)
    x[10:20] = np.nan
    t[100] = t[99]
    write_bag(tmp_path / 'b', {'/floor/accel': (ACCEL_STAMPED, t, x)})
    src = pb.BagSource(t, x)
    plan = pb.replay_plan(read_series(tmp_path / 'b', '/floor/accel'))
    launcher = GraphLauncher(LaunchOptions(bag=str(tmp_path / 'b'), log_dir=str(tmp_path / 'l')))
    assert launcher._read_bag_info()['samples'] == plan.n == src.n == n   # nothing cleaned away
