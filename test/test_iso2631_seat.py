"""SEAT factors of the paper (section 5.2): closed forms with Table 3 values, rolling vs whole.

Oracle for whole-record values: sines at one frequency f, where every weighted rms is
|W(f)| times the unweighted rms, with |Wd(8 Hz)| = 0.253 and |Wc(8 Hz)| = 0.891 taken from
ISO 2631-1 Tables 3 and 4 (rounding 0.0005, i.e. <= 0.2 %). A bound against a table value
includes the table's rounding; the measured errors are beside the bounds.
"""
import math

import numpy as np
import pytest

from seat_twin.errors import ParameterError, SignalError
from seat_twin.iso2631 import (
    RollingSeat,
    apply_weighting,
    seat1_from_rms,
    seat2_from_rms,
    seat_factors,
)
from seat_twin.iso2631.seat import seat_factors_for_axis

FS = 500.0
WD_8HZ, WC_8HZ = 0.253, 0.891  # ISO 2631-1 Table 3 (Wd) and Table 4 (Wc) at 8 Hz


def _sines(duration_s=60.0, f=8.0, g_seat=0.5, h_back=2.0, phase=0.7):
    t = np.arange(int(duration_s * FS)) / FS
    base = 1.2 * np.sin(2 * np.pi * f * t)
    seat = g_seat * 1.2 * np.sin(2 * np.pi * f * t + phase)
    back = h_back * 1.2 * np.sin(2 * np.pi * f * t - phase)
    return base, seat, back


def test_formulas_of_the_paper():
    assert seat1_from_rms(0.3, 0.6) == pytest.approx(0.5)
    # sqrt((1.4*1)^2 + (0.8*2)^2) / sqrt((1.4*1)^2 + (0.8*1)^2)
    assert seat2_from_rms(1.0, 2.0, 1.0, 1.0) == pytest.approx(
        math.sqrt(1.96 + 2.56) / math.sqrt(1.96 + 0.64))
    assert math.isnan(seat1_from_rms(1.0, 0.0))


def test_whole_record_seat_of_sines_matches_closed_form():
    g, h = 0.5, 2.0
    base, seat, back = _sines(g_seat=g, h_back=h)
    res = seat_factors(base, seat, FS, back=back)
    # the weighting cancels in the ratios; what is left is the start-up transient of sines
    # switched on at full amplitude: measured 7.3e-5 (SEAT1), 3.7e-4 (SEAT_vdv)
    assert res.SEAT1 == pytest.approx(g, rel=3e-4)
    assert res.SEAT_vdv == pytest.approx(g, rel=1e-3)
    expected_seat2 = (math.hypot(1.4 * g * WD_8HZ, 0.8 * h * WC_8HZ)
                      / math.hypot(1.4 * WD_8HZ, 0.8 * WC_8HZ))
    assert res.SEAT2 == pytest.approx(expected_seat2, rel=1e-3)   # measured 3.2e-4
    a_rms = 1.2 / math.sqrt(2)
    # table rounding 0.0005 is 2.0e-3 of Wd(8 Hz) and 5.6e-4 of Wc(8 Hz); transient <= 3.5e-4;
    # measured 7.3e-4, 2.7e-4, 0.4e-4
    assert res.base_aw_wd == pytest.approx(WD_8HZ * a_rms, rel=2.5e-3)
    assert res.base_aw_wc == pytest.approx(WC_8HZ * a_rms, rel=1.3e-3)
    assert res.back_aw_wc == pytest.approx(WC_8HZ * h * a_rms, rel=1.3e-3)


def test_seat2_is_nan_without_back():
    base, seat, _ = _sines(duration_s=10.0)
    res = seat_factors(base, seat, FS)
    assert math.isnan(res.SEAT2) and math.isnan(res.back_aw_wc)


def _record(seconds=40.0, seed=5):
    """Stationary random base and a 'suspension' output (different spectrum)."""
    from scipy import signal

    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    base = signal.sosfilt(signal.butter(2, [0.5, 10.0], 'bandpass', fs=FS, output='sos'),
                          rng.normal(size=n))
    seat = signal.sosfilt(signal.butter(2, 1.5, 'lowpass', fs=FS, output='sos'), base) * 1.3
    back = 0.6 * base + 0.2 * rng.normal(size=n)
    return base, seat, back


def test_rolling_cumulative_fed_in_chunks_ends_at_the_whole_record_value():
    base, seat, back = _record()
    whole = seat_factors(base, seat, FS, back=back)
    rolling = RollingSeat(FS, with_back=True)
    rng = np.random.default_rng(0)
    cuts = np.sort(rng.choice(np.arange(1, base.size), size=60, replace=False))
    last = None
    for b, s, k in zip(np.split(base, cuts), np.split(seat, cuts), np.split(back, cuts),
                       strict=True):
        last = rolling.update(b, s, k)
    assert rolling.n_samples == base.size
    # the same sums in another order: round-off, measured <= 3.3e-16
    assert rolling.seat1 == pytest.approx(whole.SEAT1, rel=1e-13)
    assert rolling.seat2 == pytest.approx(whole.SEAT2, rel=1e-13)
    assert rolling.seat_vdv == pytest.approx(whole.SEAT_vdv, rel=1e-13)
    assert last.SEAT1[-1] == pytest.approx(whole.SEAT1, rel=1e-13)
    assert last.SEAT2[-1] == pytest.approx(whole.SEAT2, rel=1e-13)
    cur = rolling.current()
    assert cur['base_aw_wd'] == pytest.approx(whole.base_aw_wd, rel=1e-13)


def test_rolling_per_sample_values_equal_a_direct_cumulative_computation():
    base, seat, _ = _record(seconds=10.0)
    r = RollingSeat(FS)
    vals = np.concatenate([r.update(b, s).SEAT1
                           for b, s in zip(np.array_split(base, 7), np.array_split(seat, 7),
                                           strict=True)])
    wb, ws = apply_weighting(base, FS, 'Wd'), apply_weighting(seat, FS, 'Wd')
    direct = np.sqrt(np.cumsum(ws ** 2) / np.cumsum(wb ** 2))
    np.testing.assert_allclose(vals[100:], direct[100:], rtol=1e-13)    # measured 3.1e-15


def test_rolling_window_equals_brute_force_trailing_window():
    base, seat, back = _record(seconds=12.0)
    window_s = 3.0
    r = RollingSeat(FS, window_s=window_s, with_back=True)
    out = [r.update(b, s, k) for b, s, k in zip(np.array_split(base, 13),
                                                 np.array_split(seat, 13),
                                                 np.array_split(back, 13), strict=True)]
    seat1 = np.concatenate([o.SEAT1 for o in out])
    seat_vdv = np.concatenate([o.SEAT_vdv for o in out])
    wb, ws = apply_weighting(base, FS, 'Wd'), apply_weighting(seat, FS, 'Wd')
    w = int(window_s * FS)
    for i in (50, w - 1, w, w + 1, 4000, base.size - 1):
        lo = max(0, i + 1 - w)
        # running sums against sums of the window: round-off, measured <= 2.4e-15
        expected = math.sqrt(np.sum(ws[lo:i + 1] ** 2) / np.sum(wb[lo:i + 1] ** 2))
        assert seat1[i] == pytest.approx(expected, rel=1e-13)
        expected_vdv = (np.sum(ws[lo:i + 1] ** 4) / np.sum(wb[lo:i + 1] ** 4)) ** 0.25
        assert seat_vdv[i] == pytest.approx(expected_vdv, rel=1e-13)
    last_window = slice(base.size - w, base.size)
    assert r.seat1 == pytest.approx(
        math.sqrt(np.sum(ws[last_window] ** 2) / np.sum(wb[last_window] ** 2)), rel=1e-13)


def test_rolling_window_of_a_stationary_record_converges_to_whole_record():
    g, h = 0.5, 2.0
    base, seat, back = _sines(duration_s=40.0, g_seat=g, h_back=h)
    whole = seat_factors(base, seat, FS, back=back)
    r = RollingSeat(FS, window_s=10.0, with_back=True)
    for b, s, k in zip(np.array_split(base, 40), np.array_split(seat, 40),
                       np.array_split(back, 40), strict=True):
        r.update(b, s, k)
    # measured 1.1e-4, 5.3e-4, 5.5e-4 (the whole record includes the start-up)
    assert r.seat1 == pytest.approx(whole.SEAT1, rel=1.5e-3)
    assert r.seat2 == pytest.approx(whole.SEAT2, rel=1.5e-3)
    assert r.seat_vdv == pytest.approx(whole.SEAT_vdv, rel=1.5e-3)


def test_rolling_cumulative_of_a_stationary_multisine_converges_to_closed_form():
    # base: 1, 2.5 and 6.3 Hz components; seat: each passed with its own gain. Whole-record
    # SEAT1 = sqrt(sum (g_i Wd_i A_i)^2 / sum (Wd_i A_i)^2), Wd_i from ISO 2631-1 Table 3.
    freqs = np.array([1.0, 2.5, 6.3])
    wd_table = np.array([1.011, 0.776, 0.323])
    amps = np.array([1.0, 0.8, 1.5])
    gains = np.array([1.2, 0.6, 0.3])
    t = np.arange(int(80 * FS)) / FS
    base = np.sum(amps[:, None] * np.sin(2 * np.pi * freqs[:, None] * t), axis=0)
    seat = np.sum((gains * amps)[:, None] * np.sin(2 * np.pi * freqs[:, None] * t + 0.3),
                  axis=0)
    expected = math.sqrt(np.sum((gains * wd_table * amps) ** 2) / np.sum((wd_table * amps) ** 2))
    r = RollingSeat(FS)
    errors = []
    for b, s in zip(np.array_split(base, 8), np.array_split(seat, 8), strict=True):
        r.update(b, s)
        errors.append(abs(r.seat1 / expected - 1))
    # the start-up transient's share falls as 1/T: measured 2.8e-3 after 10 s, 7.0e-4 after
    # 40 s, 3.6e-4 after 80 s (the table's rounding moves the expected value by 3.4e-5)
    assert np.all(np.diff(errors) < 0), errors
    assert errors[-1] < 7e-4
    assert max(errors[3:]) < 1e-3  # from 40 s on


def test_rolling_reset_and_first_sample_nan():
    r = RollingSeat(FS)
    v = r.update(np.zeros(3), np.zeros(3))
    assert np.all(np.isnan(v.SEAT1))
    assert math.isnan(r.seat1)
    base, seat, _ = _sines(duration_s=4.0)
    r.update(base, seat)
    r.reset()
    assert r.n_samples == 0 and math.isnan(r.seat1)


def test_seat_input_errors():
    base, seat, back = _sines(duration_s=2.0)
    with pytest.raises(SignalError, match='equal lengths'):
        seat_factors(base, seat[:-1], FS)
    with pytest.raises(SignalError, match='empty'):
        seat_factors([], [], FS)
    bad = seat.copy()
    bad[10] = np.nan
    with pytest.raises(SignalError, match='seat acceleration: 1 of'):
        seat_factors(base, bad, FS)
    with pytest.raises(SignalError, match='200'):
        seat_factors(base, seat, 100.0)
    r = RollingSeat(FS, with_back=True)
    with pytest.raises(SignalError, match='back'):
        r.update(base, seat)
    with pytest.raises(SignalError, match='back'):
        RollingSeat(FS).update(base, seat, back)
    with pytest.raises(ParameterError, match='window_s'):
        RollingSeat(FS, window_s=0.0)
    r2 = RollingSeat(FS)
    r2.update(base[:100], seat[:100])
    with pytest.raises(SignalError):
        r2.update(base[100:200], bad[100:200] * np.nan)
    assert r2.n_samples == 100


def test_a_channel_that_was_not_recorded_is_refused_not_given_seat_0():
    # a fore-and-aft rig records no z on the seat: exact zeros. SEAT 0 (or inf for the base)
    # would look like a result; it must be an error naming the channel.
    fs = 500.0
    t = np.arange(int(10 * fs)) / fs
    x = np.sin(2 * np.pi * 2.0 * t)
    with pytest.raises(SignalError, match='seat acceleration is exactly 0'):
        seat_factors_for_axis(x, np.zeros_like(x), fs, axis='z')
    with pytest.raises(SignalError, match='base acceleration is exactly 0'):
        seat_factors_for_axis(np.zeros_like(x), x, fs, axis='x')
