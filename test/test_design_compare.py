"""Time-domain comparison of designs (nonlinear twin + ISO 2631 SEAT) on short signals.

Oracles: for a stationary sinusoid with friction off and no end-stop contact the nonlinear
model is linear, and its SEAT factors equal closed forms of the linear transmissibilities and the
ISO 2631-1 analogue weightings at that frequency (SEAT1 = |T1|; SEAT2 from |T1|, |T2|, |Wd|,
|Wc|); end-stop hits are counted against a hand-made contact record.
"""
import json
import math

import numpy as np
import pytest

from seat_twin.bags.io import ACCEL_STAMPED, write_series
from seat_twin.cli.main import main
from seat_twin.design.compare import (
    SuspensionDesign,
    compare_designs,
    count_entries,
    parse_design,
    seat_ratios,
)
from seat_twin.errors import ParameterError
from seat_twin.iso2631 import analog_response
from seat_twin.model import default_params, frequency_response

FS = 200.0
F0 = 1.6


def sinusoid(duration_s=24.0, rms=1.1, fade_s=2.0):
    t = np.arange(int(duration_s * FS)) / FS
    env = np.clip(t / fade_s, 0, 1)
    return env * math.sqrt(2) * rms * np.sin(2 * math.pi * F0 * t)


def test_frictionless_sinusoid_seat_equals_linear_closed_form():
    p = default_params().replace(**{'suspension.friction_coefficient': 0.0})
    # 60 s with a 15 s fade-in: the start-up's share of the whole-record values is small
    a = sinusoid(60.0, fade_s=15.0)
    designs = [SuspensionDesign(10000, 600, 0.05), SuspensionDesign(3400, 600, 0.05)]
    runs = compare_designs(p, a, FS, designs, posture='off')
    wd, wc = abs(analog_response('Wd', F0)), abs(analog_response('Wc', F0))
    for d, r in zip(designs, runs, strict=True):
        lin = frequency_response(p, F0, stiffness=d.ks, damping=d.cs)
        t1, t2 = abs(complex(lin.lower_body_accel)), abs(complex(lin.upper_body_accel))
        seat2 = math.hypot(1.4 * wd * t1, 0.8 * wc * t2) / math.hypot(1.4 * wd, 0.8 * wc)
        assert r.end_stop_hits == 0 and r.peak_travel_m < d.stroke
        # the fade-in lowers the whole-record values: measured -0.27 % / -0.15 % (SEAT1) and
        # -0.27 % / -0.15 % (SEAT2) for 10 000 / 3400 N/m
        assert r.seat1 == pytest.approx(t1, rel=8e-3)
        assert r.seat2 == pytest.approx(seat2, rel=8e-3)
        # travel amplitude of the linear model (constraint 3) is the time-domain peak:
        # measured -0.02 % (the 200 Hz sampling of the peak) and +0.27 % (the softer design's
        # start-up overshoot)
        amp = abs(complex(lin.travel)) * math.sqrt(2) * 1.1
        assert r.peak_travel_m == pytest.approx(amp, rel=1e-2)
    ratio = seat_ratios(runs)[0]
    assert ratio['SEAT1_ratio'] == pytest.approx(runs[1].seat1 / runs[0].seat1)
    assert ratio['paper_ratio'] == 0.5


def test_short_stroke_hits_the_end_stops():
    p = default_params()
    runs = compare_designs(p, sinusoid(12.0, rms=2.0), FS, [SuspensionDesign(3400, 600, 0.005)])
    r = runs[0]
    # two hits per cycle at 1.6 Hz: at least over the 10 s after the 2 s fade, at most over all
    # 12 s (measured 35)
    assert 2 * F0 * 10.0 <= r.end_stop_hits <= 2 * F0 * 12.0
    assert r.peak_travel_m > 0.005 and r.end_stop_time_s > 0
    assert r.posture == 'off'


def test_count_entries():
    c = np.array([0, 1, 1, 0, -1, -1, 1, 0, 0, 1], dtype=np.int8)
    assert count_entries(c) == 4
    assert count_entries(np.array([1, 1, 0], dtype=np.int8)) == 1
    assert count_entries(np.zeros(0, dtype=np.int8)) == 0


@pytest.mark.parametrize('text,match', [
    ('3400:600', 'KS:CS:STROKE'), ('3400:600:0', 'stroke must be finite and > 0'),
    ('-1:600:0.02', 'stiffness'), ('3400:x:0.02', 'KS:CS:STROKE'),
])
def test_bad_design_names_the_quantity(text, match):
    # the core names the quantity; the CLI maps it to --design (test_cli_* below)
    with pytest.raises(ParameterError, match=f'suspension design.*{match}') as info:
        parse_design(text)
    assert info.value.quantity == 'design'
    assert '--' not in str(info.value)


def test_cli_on_a_short_bag(tmp_path, capsys):
    a = sinusoid(8.0)
    t_ns = (np.arange(a.size) * (1e9 / FS)).astype(np.int64) + 1_000_000_000
    bag = write_series(tmp_path / 'ride', '/floor/accel', ACCEL_STAMPED, t_ns, a)
    png = tmp_path / 'seat.png'
    code = main(['compare', '--bag', str(bag), '--design', '10000:600:0.013',
                 '--design', '3400:600:0.020', '--posture', 'whole', '--plot', str(png),
                 '--json'])
    out, err = capsys.readouterr()
    assert code == 0, err
    r = json.loads(out)
    assert [d['label'] for d in r['designs']] == ['10000:600:0.013', '3400:600:0.02']
    for d in r['designs']:
        assert {'SEAT1', 'SEAT2', 'SEAT_vdv', 'end_stop_hits', 'peak_travel_m'} <= set(d)
        assert d['posture'] == 'whole'
    assert r['ratios'][0]['paper_ratio'] == 0.5 and 0 < r['ratios'][0]['SEAT1_ratio'] < 1
    assert png.read_bytes()[:4] == b'\x89PNG'
    assert main(['compare', '--bag', str(bag), '--design', '1:2']) == 2
    assert '--design' in capsys.readouterr().err
    assert main(['compare', '--bag', str(bag), '--posture', 'sofa']) == 2
    assert '--posture' in capsys.readouterr().err
