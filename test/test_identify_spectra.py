"""H1 apparent-mass estimation (§3.1) against the analytic model that generated the data.

Oracle: :func:`seat_twin.model.linear.apparent_mass` (tested against the paper's eqs. (1)-(3)
in test_model_linear.py) of the parameters given to the generator; the records come from an
independent time-domain route (state space + first-order hold, seat_twin.identify.shaker).
Noise: white, 30 dB broadband SNR on each channel (41 dB inside 0.5-8 Hz).
"""
import numpy as np
import pytest

from seat_twin.bags.io import Series
from seat_twin.errors import ParameterError, SignalError
from seat_twin.identify.shaker import shaker_record
from seat_twin.identify.spectra import (
    align_channels,
    bin_error_correlation,
    effective_averages,
    h1_apparent_mass,
    parse_band,
    subtract_seat,
)
from seat_twin.model import apparent_mass, human_preset

BASE = human_preset('industrial_seat')


def _measure(params, seed, duration_s, resolution_hz=0.05):
    r = shaker_record(params, seed=seed, duration_s=duration_s)
    s = shaker_record(None, seed=seed + 1000, duration_s=duration_s)
    subj = h1_apparent_mass(r.force, r.accel, r.fs_hz, resolution_hz=resolution_hz)
    seat = h1_apparent_mass(s.force, s.accel, s.fs_hz, resolution_hz=resolution_hz)
    return subj, seat, subtract_seat(subj, seat)


@pytest.mark.parametrize('posture', ['off', 'lumbar', 'whole'])
def test_h1_equals_analytic_within_2_percent_where_coherent(posture):
    # 30 min record: random error ~0.5 %, so what is left is the estimator's bias.
    p = BASE.replace(**{'posture.backrest': posture})
    _subj, _seat, est = _measure(p, seed=11, duration_s=1800.0)
    ref = apparent_mass(p, est.freq_hz)
    err = np.abs(est.apparent_mass - ref) / np.abs(ref)
    good = est.coherence > 0.95
    assert good.all()                                  # measured: every bin, all postures
    # The band-edge bins see Hann leakage across the excitation edge (0.5 Hz: the window's
    # main lobe reaches 0.4 Hz where there is no excitation), a bias of ~1.7 % where the
    # apparent mass changes fast (backrest off). Measured: interior 0.68 % (off), 0.48 %
    # (lumbar), 0.59 % (whole); all bins 1.71 %, 0.80 %, 0.89 %.
    interior = good.copy()
    interior[:2] = interior[-2:] = False
    assert err[interior].max() < 0.015, (posture,
                                         est.freq_hz[interior][np.argmax(err[interior])])
    assert err[good].max() < 0.025


def test_h1_errors_match_reported_uncertainty_on_a_150_s_record():
    """Check that the reported per-bin std describes the error of a 150 s record.

    On the bundled bags' record length (150 s, 14 averages) the error is random, up to ~3 % in
    places: rms of |error|/σ near 1, pooled over 3 seeds x 151 bins.
    """
    z = []
    for seed in range(3):
        _s, _t, est = _measure(BASE, seed=seed, duration_s=150.0)
        ref = apparent_mass(BASE, est.freq_hz)
        z.append(np.abs(est.apparent_mass - ref) / est.std)
    z = np.concatenate(z)
    # statistical bounds, about 3 sd for 453 bins with the neighbour correlation 4/9: measured
    # rms z 1.049, 97.4 % within 2σ
    assert 0.9 < np.sqrt(np.mean(z ** 2)) < 1.15
    # circular complex Gaussian error with E|e|^2 = σ^2: P(|e| < 2σ) = 1 - exp(-4) = 98 %
    assert 0.955 < np.mean(z < 2.0) <= 1.0


def test_seat_alone_is_its_mass_and_subtraction_is_complex():
    subj, seat, est = _measure(BASE, seed=5, duration_s=150.0)
    # seat alone: F = M0 a + noise -> 15 kg, real, within its reported 3.5σ (measured largest
    # of 151 bins 3.42σ) and on average within 0.02 kg (measured -0.008 kg)
    assert np.all(np.abs(seat.apparent_mass - 15.0) < 3.5 * seat.std)
    assert abs(np.mean(seat.apparent_mass.real) - 15.0) < 0.02
    np.testing.assert_array_equal(est.apparent_mass, subj.apparent_mass - seat.apparent_mass)
    np.testing.assert_array_equal(est.variance, subj.variance + seat.variance)
    # before subtraction the seat mass is in the low-frequency mass: M0 + M1 + M2 ~ 95 kg
    low = apparent_mass(BASE, np.array([0.5]))[0] + 15.0
    # the 0.5 Hz edge bin of a 150 s record (leakage + random): measured 1.5 %
    assert abs(subj.apparent_mass[0] - low) / abs(low) < 0.03


def test_welch_settings_reported():
    _s, _t, est = _measure(BASE, seed=2, duration_s=150.0)
    w = est.welch
    assert (w.nperseg, w.noverlap, w.window, w.n_segments) == (4000, 2000, 'hann', 14)
    assert w.resolution_hz == pytest.approx(0.05)
    assert w.n_eff == pytest.approx(14 / (1 + 2 * (13 / 14) / 36), rel=1e-12)  # Hann 50 %: c=1/6
    assert est.freq_hz[0] == pytest.approx(0.5) and est.freq_hz[-1] == pytest.approx(8.0)


def _lag1_correlation(snr_db, n_seeds=6):
    e = []
    for seed in range(n_seeds):
        r = shaker_record(BASE, seed=100 + seed, duration_s=150.0, snr_db=snr_db)
        subj = h1_apparent_mass(r.force, r.accel, r.fs_hz)
        ref = apparent_mass(BASE, subj.freq_hz) + 15.0
        x = (subj.apparent_mass - ref) / subj.std
        e.append(np.r_[x.real, np.nan, x.imag, np.nan])
    e = np.concatenate(e)
    a, b = e[:-1], e[1:]
    ok = np.isfinite(a) & np.isfinite(b)
    return np.corrcoef(a[ok], b[ok])[0, 1]


def test_hann_bin_error_correlation():
    """Check the correlation of neighbouring-bin errors: 4/9 from noise, ~0 from leakage.

    Measurement noise makes neighbouring-bin errors correlate by the window's (2/3)^2 = 4/9;
    the leakage error (response to excitation outside a segment, the only error of a
    noise-free record) is nearly uncorrelated. This is why the fit estimates the correlation
    from its residuals, bounded by the window's value (seat_twin.identify.fit).
    """
    rho = bin_error_correlation('hann', 4000, max_lag=3)
    np.testing.assert_allclose(rho, [1, 4 / 9, 1 / 36, 0], rtol=0, atol=1e-15)  # meas. 2e-17
    # correlations estimated from ~1800 neighbour pairs: sampling sd about 0.02 (statistical
    # bounds); measured 4/9 + 0.006 and -0.044
    assert abs(_lag1_correlation(12.0) - 4 / 9) < 0.05      # noise-dominated
    assert abs(_lag1_correlation(None)) < 0.1                # leakage only


def test_effective_averages_no_overlap_is_k():
    assert effective_averages('hann', 1000, 0, 10) == pytest.approx(10.0, rel=1e-12)


# ------------------------------------------------------------------------------ bad input
@pytest.fixture(scope='module')
def rec():
    return shaker_record(BASE, seed=3, duration_s=150.0)


def test_record_too_short_for_resolution(rec):
    n = int(60 * rec.fs_hz)
    with pytest.raises(SignalError, match=r'too short.*0.05 Hz resolution.*at least 8') as ei:
        h1_apparent_mass(rec.force[:n], rec.accel[:n], rec.fs_hz,
                         force_name='/rig/seat_frame_force', accel_name='/rig/seat_accel')
    assert '/rig/seat_accel' in str(ei.value)
    # a coarser resolution makes the same record usable
    h1_apparent_mass(rec.force[:n], rec.accel[:n], rec.fs_hz, resolution_hz=0.1)


def test_band_outside_excitation(rec):
    with pytest.raises(SignalError, match=r'analysis band 0.5:20 Hz reaches outside the excitation '
                                          r'of /rig/seat_accel.*0.45-8.05 Hz'):
        h1_apparent_mass(rec.force, rec.accel, rec.fs_hz, (0.5, 20.0),
                         accel_name='/rig/seat_accel')
    with pytest.raises(SignalError, match='outside the excitation'):
        h1_apparent_mass(rec.force, rec.accel, rec.fs_hz, (0.2, 8.0))


def test_band_below_resolution_and_above_nyquist(rec):
    with pytest.raises(SignalError,
                       match=r'analysis band: low edge 0.05 Hz is below two frequency'):
        h1_apparent_mass(rec.force, rec.accel, rec.fs_hz, (0.05, 8.0))
    with pytest.raises(ParameterError, match='Nyquist'):
        h1_apparent_mass(rec.force, rec.accel, rec.fs_hz, (0.5, 150.0))


@pytest.mark.parametrize('text', ['8:0.5', 'abc', '0.5', '-1:8', '0.5:nan'])
def test_bad_band_text_names_the_quantity(text):
    with pytest.raises(ParameterError, match='analysis band') as info:
        parse_band(text)
    assert info.value.quantity == "band"


def test_length_mismatch_and_nonfinite(rec):
    with pytest.raises(SignalError, match='same length'):
        h1_apparent_mass(rec.force[:-3], rec.accel, rec.fs_hz)
    f = rec.force.copy()
    f[123] = np.nan
    with pytest.raises(SignalError, match=r'/rig/seat_frame_force: 1 of \d+ samples are not '
                                          r'finite.*first at index 123'):
        h1_apparent_mass(f, rec.accel, rec.fs_hz, force_name='/rig/seat_frame_force')


def _series(topic, t_ns, values, mt='geometry_msgs/msg/AccelStamped'):
    return Series(t_ns=t_ns, values=values, topic=topic, msgtype=mt, field='x', path='test.bag')


def test_align_rejects_different_rates(rec):
    t = rec.t_ns()
    a = _series('/rig/seat_accel', t, rec.accel)
    f = _series('/rig/seat_frame_force', t[0] + np.arange(t.size // 2) * 10_000_000,
                rec.force[:t.size // 2])
    with pytest.raises(SignalError, match=r'/rig/seat_accel is sampled at 200 Hz and '
                                          r'/rig/seat_frame_force at 100 Hz'):
        align_channels(a, f)


def test_align_rejects_fractional_stamp_offset_and_drift(rec):
    t = rec.t_ns()
    a = _series('/rig/seat_accel', t, rec.accel)
    f = _series('/rig/seat_frame_force', t + 1_500_000, rec.force)   # 1.5 ms = 0.3 samples
    with pytest.raises(SignalError, match=r'stamps of /rig/seat_frame_force and /rig/seat_accel '
                                          r'differ by 1.500 ms'):
        align_channels(a, f)
    t2 = t + (np.arange(t.size) * 0.2).astype(np.int64) * 1000   # clock drift 200 ppm
    with pytest.raises(SignalError, match='drift apart'):
        align_channels(a, _series('/rig/seat_frame_force', t2, rec.force))


def test_align_trims_whole_sample_offset_and_rejects_gaps(rec):
    t = rec.t_ns()
    a = _series('/rig/seat_accel', t, rec.accel)
    f = _series('/rig/seat_frame_force', t[7:], rec.force[7:])
    av, fv, fs, t0 = align_channels(a, f)
    assert av.size == fv.size == t.size - 7 and t0 == t[7] and fs == pytest.approx(200.0)
    np.testing.assert_array_equal(av, rec.accel[7:])
    keep = np.r_[0:1000, 1010:t.size]
    with pytest.raises(SignalError, match=r"'/rig/seat_frame_force' is not uniformly sampled"):
        align_channels(a, _series('/rig/seat_frame_force', t[keep], rec.force[keep]))


def test_align_rejects_repeated_stamps(rec):
    t = rec.t_ns().copy()
    t[50] = t[49]
    with pytest.raises(SignalError, match=r"'/rig/seat_frame_force'.*repeated stamp"):
        align_channels(_series('/rig/seat_accel', rec.t_ns(), rec.accel),
                       _series('/rig/seat_frame_force', t, rec.force))
