"""``seat-twin iso``: ISO 2631-1 weightings and clause-6 metrics from the command line.

Thin shell over :mod:`seat_twin.iso2631`:

- ``seat-twin iso weighting --kind Wd --freqs 0.5,1,2 [--fs 500] [--json]``: weighting factors
  (linear magnitude) of the analogue definition and, with ``--fs``, of the digital filter;
- ``seat-twin iso metrics --bag PATH --topic T [--field accel.linear.x] [--weighting NAME]
  [--json]``: a_w, MTVV, VDV, crest factor of one recorded channel; the weighting follows the
  axis of the field (Wd x/y, Wk z on the seat; Wc / Wd / Wd on the backrest) unless named;
- ``seat-twin iso evaluate --bag PATH --topic T [--topic T2 ...] [--location seat|back|feet]
  [--purpose health,comfort,motion_sickness] [--exposure 6h] [--json] [--report DIR]``: the
  whole ISO 2631-1 evaluation of every axis of AccelStamped / Imu topics (per-axis weighting
  and factor, a_w, peak, crest factor, MTVV, VDV and their ratios, a_v, A(8) and daily VDV
  against directive 2002/44/EC and the Annex B caution zone, MSDV), one-third-octave spectra,
  running rms and VDV growth; ``--report`` writes PNG figures, ``evaluation.json`` and
  ``summary.txt``.

Records below 200 Hz (a 50 Hz IMU) are evaluated over the band their rate supports and the
output says so; ``--resample HZ`` resamples them first (``scipy.signal.resample_poly``).
JSON keys are lower snake_case; units are in ``units`` (m/s^2 accelerations, m/s^1.75 VDV,
m/s^1.5 MSDV, s, Hz).
"""
from __future__ import annotations

import argparse
import logging

log = logging.getLogger('seat_twin.iso')

DEFAULT_FIELD = 'accel.linear.x'
LOCATIONS = ('seat', 'back', 'feet')
#: core quantities -> the options that set them (error messages)
OPTION_FOR = {'exposure': '--exposure', 'purpose': '--purpose', 'location': '--location',
              'fs_hz': '--resample', 'record': '--bag'}
#: JSON units of ``iso evaluate``
UNITS = {'acceleration': 'm/s^2 (aw, k_aw, peak, mtvv, av, a8, band rms, running_rms)',
         'vdv': 'm/s^1.75 (vdv, k_vdv, daily_vdv)', 'msdv': 'm/s^1.5',
         'time': 's (duration_s, exposure_s, t_s)', 'frequency': 'Hz'}
HISTORY_PERIOD_S = 0.1


def register(subparsers) -> None:
    """Add ``iso`` with its ``weighting``, ``metrics`` and ``evaluate`` subcommands."""
    p = subparsers.add_parser(
        'iso', help='ISO 2631-1 frequency weightings and a_w / MTVV / VDV of a recording',
        description='ISO 2631-1:1997 evaluation: weighting factors (Annex A) and the clause-6 '
                    'metrics of a bag channel.')
    p.set_defaults(func=lambda args: _no_subcommand(p))
    sub = p.add_subparsers(dest='iso_command', metavar='SUBCOMMAND')

    w = sub.add_parser('weighting', help='weighting factors at given frequencies',
                       description='Magnitude (linear) of a frequency weighting of ISO 2631-1 '
                                   'Annex A at the given frequencies: the analogue definition '
                                   'and, with --fs, the digital filter used by the twin.')
    w.add_argument('--kind', required=True, metavar='NAME',
                   help='weighting: Wk, Wd, Wf, Wc, We, Wj (ISO 2631-1) or Wb (ISO 2631-4)')
    w.add_argument('--freqs', required=True, metavar='F1,F2,...',
                   help='comma-separated frequencies in Hz, e.g. 0.5,1,2,4,8,16')
    w.add_argument('--fs', type=float, default=None, metavar='HZ',
                   help='also report the digital filter at this sample rate (Hz, >= 200)')
    w.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    w.set_defaults(func=run_weighting)

    m = sub.add_parser('metrics', help='a_w, MTVV, VDV and crest factor of a bag channel',
                       description='Weight one channel of a bag and report the ISO 2631-1 '
                                   'clause-6 metrics: overall weighted rms a_w (m/s^2), MTVV '
                                   '(running rms, tau = 1 s, m/s^2), VDV (m/s^1.75), crest '
                                   'factor.')
    m.add_argument('--bag', required=True, metavar='PATH', help='rosbag2 directory or .mcap')
    m.add_argument('--topic', required=True, metavar='TOPIC',
                   help='AccelStamped or Imu topic, e.g. /floor/accel')
    m.add_argument('--field', default=DEFAULT_FIELD, metavar='FIELD',
                   help=f'axis to evaluate (default {DEFAULT_FIELD}, fore-and-aft)')
    m.add_argument('--weighting', default=None, metavar='NAME',
                   help='weighting (default: the one ISO 2631-1 gives the axis of --field at '
                        '--location: Wd for x/y, Wk for z on the seat)')
    m.add_argument('--location', default='seat', choices=LOCATIONS,
                   help='where the axis was measured (default seat)')
    _add_rate_options(m)
    m.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    m.set_defaults(func=run_metrics, option_for=OPTION_FOR)

    e = sub.add_parser(
        'evaluate', help='ISO 2631-1 evaluation of every axis: a_w, MTVV, VDV, a_v, A(8), '
                         'MSDV, band spectra',
        description='Whole-body vibration evaluation of ISO 2631-1:1997 on the x, y, z axes of '
                    'AccelStamped or sensor_msgs/Imu topics: per axis the weighting and factor '
                    'of the location and purpose, a_w, peak, crest factor, MTVV, VDV and the '
                    'clause 6.3.3 ratios; a_v; A(8) and daily VDV of the dominant axis against '
                    'directive 2002/44/EC and the Annex B caution zone; MSDV; one-third-octave '
                    'spectra, running rms and VDV growth. The exposure defaults to the record '
                    'duration and is always printed.')
    e.add_argument('--bag', required=True, metavar='PATH', help='rosbag2 directory or .mcap')
    e.add_argument('--topic', required=True, action='append', metavar='TOPIC',
                   help='AccelStamped or Imu topic (x, y, z evaluated); repeat for several')
    e.add_argument('--location', action='append', choices=LOCATIONS, metavar='LOCATION',
                   help='seat, back or feet: once for all topics or once per topic in order '
                        '(default seat)')
    e.add_argument('--purpose', default=None, metavar='P1,P2',
                   help='health, comfort, motion_sickness (comma-separated; default every '
                        'purpose ISO 2631-1 rules for the location)')
    e.add_argument('--exposure', default=None, metavar='DURATION',
                   help='daily exposure behind A(8), daily VDV and MSDV, with its unit: 6h, '
                        '30min, 90s (default: the record duration)')
    _add_rate_options(e)
    e.add_argument('--report', default=None, metavar='DIR',
                   help='write PNG figures (bands, running rms, VDV growth), evaluation.json '
                        'and summary.txt to DIR')
    e.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    e.set_defaults(func=run_evaluate, option_for=OPTION_FOR)


def _add_rate_options(parser) -> None:
    parser.add_argument('--resample', type=float, default=None, metavar='HZ',
                        help='resample the record to HZ first (scipy.signal.resample_poly); '
                             'without it a record below 200 Hz is evaluated over the band its '
                             'rate supports, and the output says so')


def _no_subcommand(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 1


def run_weighting(args) -> int:
    """Print the weighting factors; exit code 0."""
    import numpy as np

    from seat_twin.cli._common import parse_float_list, print_json
    from seat_twin.errors import ParameterError
    from seat_twin.iso2631.weighting import analog_response, digital_response, weighting_parameters

    params = weighting_parameters(args.kind)
    freqs = np.asarray(parse_float_list(args.freqs, '--freqs'))
    if np.any(~np.isfinite(freqs)) or np.any(freqs < 0):
        raise ParameterError(f'--freqs: expected finite frequencies >= 0 Hz, got {args.freqs!r}')
    analog = np.abs(analog_response(params.name, freqs))
    result = {'kind': params.name, 'freq_hz': freqs, 'analog': analog}
    if args.fs is not None:
        if np.any(freqs > args.fs / 2):
            raise ParameterError(f'--freqs: {freqs.max():g} Hz is above the Nyquist frequency '
                                 f'{args.fs / 2:g} Hz of --fs {args.fs:g}')
        result['digital'] = np.abs(digital_response(params.name, freqs, args.fs))
    if args.json:
        print_json(result)
        return 0
    head = f'{"f [Hz]":>10} {"analog":>12}' + (f' {"digital":>12}' if args.fs else '')
    print(f'{params.name} weighting factors (ISO 2631-1 Annex A)'
          + (f', digital at fs = {args.fs:g} Hz' if args.fs else ''))
    print(head)
    for i, f in enumerate(freqs):
        line = f'{f:10.4g} {analog[i]:12.5g}'
        if args.fs is not None:
            line += f' {result["digital"][i]:12.5g}'
        print(line)
    return 0


def check_time_base(series, fs_hz: float) -> None:
    """Raise :class:`SignalError` if the header stamps of ``series`` have gaps.

    A gap is an interval longer than 1.5 sample periods: the evaluation assumes uniform
    sampling, so a record with gaps would be evaluated as if the gaps were not there.
    """
    import numpy as np

    from seat_twin.errors import SignalError

    d = np.diff(series.t_ns) * 1e-9
    gaps = np.flatnonzero(d > 1.5 / fs_hz)
    if gaps.size:
        i = int(gaps[np.argmax(d[gaps])])
        total = float(np.sum(d[gaps] - 1.0 / fs_hz))
        raise SignalError(
            f'{series.path}: topic {series.topic!r}: {gaps.size} time gap(s) in the header '
            f'stamps (longer than 1.5 sample periods at {fs_hz:.6g} Hz), {total:.3g} s missing '
            f'in all; the largest is {d[i]:.3g} s after t = '
            f'{(series.t_ns[i] - series.t_ns[0]) * 1e-9:.6g} s. ISO 2631 evaluation needs '
            'uniformly sampled data: evaluate the parts between the gaps separately',
            quantity='record')


def _jitter_warning(series, fs: float) -> None:
    import numpy as np

    period_ns = np.diff(series.t_ns)
    jitter = float(np.max(np.abs(period_ns - 1e9 / fs))) * 1e-9 * fs if period_ns.size else 0.0
    if jitter > 0.01:
        log.warning('%s: topic %s: sample intervals vary by up to %.1f %% of 1/fs = %.6g s; '
                    'the evaluation assumes uniform sampling at %.6g Hz',
                    series.path, series.topic, 100 * jitter, 1 / fs, fs)


def resample(values, fs_hz: float, target_hz: float):
    """Resample ``values`` from ``fs_hz`` to ``target_hz`` with ``scipy.signal.resample_poly``.

    The ratio is the fraction target / fs with denominator at most 1000; returns (values,
    the rate actually reached).
    """
    from fractions import Fraction

    import numpy as np
    from scipy import signal

    from seat_twin.errors import ParameterError

    if not (target_hz > 0):
        raise ParameterError(f'resample rate {target_hz!r} Hz: expected a positive rate',
                             quantity='fs_hz')
    ratio = Fraction(float(target_hz) / float(fs_hz)).limit_denominator(1000)
    out = signal.resample_poly(np.asarray(values, dtype=np.float64), ratio.numerator,
                               ratio.denominator)
    return out, float(fs_hz) * ratio.numerator / ratio.denominator


def read_channel(bag: str, topic: str, field: str):
    """Read one channel with :func:`seat_twin.bags.io.read_series` and check it is usable.

    Returns
    -------
    (values m/s^2, fs_hz, series)

    Raises
    ------
    BagError
        Bag/topic/field problems (lists the topics present).
    SignalError
        Empty, NaN samples, stamps not increasing or with gaps, no sample rate.
    """
    import math

    from seat_twin.bags.io import read_series
    from seat_twin.errors import SignalError

    series = read_series(bag, topic, field)
    series.validate(min_samples=2)
    fs = series.fs_hz   # the one estimator (seat_twin.bags.rate)
    if not math.isfinite(fs):
        raise SignalError(f'{bag}: topic {topic!r}: cannot tell the sample rate from the header '
                          'stamps')
    check_time_base(series, fs)
    _jitter_warning(series, fs)
    return series.values, fs, series


def _weighting_of(args, field: str):
    """(weighting name, k or None, how it was chosen) for ``iso metrics`` / ``seat``."""
    from seat_twin.iso2631.axes import axis_of_field, weighting_for_axis
    from seat_twin.iso2631.weighting import weighting_parameters

    if args.weighting:
        return weighting_parameters(args.weighting).name, None, 'named (--weighting)'
    axis = axis_of_field(field)
    if axis is None:
        from seat_twin.errors import ParameterError
        raise ParameterError(f'field {field!r} is not a linear acceleration axis, so no '
                             'ISO 2631-1 weighting follows from it: name one with --weighting')
    rule = weighting_for_axis(axis, args.location)
    purpose = 'health' if args.location == 'seat' else 'comfort'
    return rule.weighting, rule.k, (f'ISO 2631-1 {rule.clause} for {axis} at the '
                                    f'{args.location} ({purpose})')


def _prepare(values, fs, args, what: str):
    """Resample on request; return (values, fs, notes)."""
    notes = []
    if args.resample:
        values, fs_new = resample(values, fs, args.resample)
        notes.append(f'{what}: resampled from {fs:.6g} Hz to {fs_new:.6g} Hz '
                     '(scipy.signal.resample_poly); nothing above the original Nyquist '
                     f'{fs / 2:.6g} Hz was recorded')
        fs = fs_new
    return values, fs, notes


def run_metrics(args) -> int:
    """Print a_w, MTVV, VDV, crest factor of one channel; exit code 0."""
    from seat_twin.cli._common import print_json
    from seat_twin.iso2631.evaluator import WeightedChannel, check_record_length

    values, fs, series = read_channel(args.bag, args.topic, args.field)
    weighting, k, how = _weighting_of(args, series.field)
    values, fs, notes = _prepare(values, fs, args, args.topic)
    check_record_length(values.size, fs, weighting, f'{args.bag}: topic {args.topic!r}')
    ch = WeightedChannel(weighting, fs, low_rate=True)
    ch.process(values)
    res = ch.stats()
    if res.low_rate:
        notes.append(f'{args.topic}: {fs:.6g} Hz holds nothing above {fs / 2:.6g} Hz: '
                     f'{weighting} evaluated over {res.band_lo_hz:g}-{res.band_hi_hz:.3g} Hz '
                     'only, not ISO 2631-1\'s 0.5-80 Hz (pass --resample to resample first: '
                     'it adds no content)')
    for n in notes:
        log.warning('%s', n)
    out = {'aw': res.aw, 'mtvv': res.mtvv, 'vdv': res.vdv, 'crest_factor': res.crest_factor,
           'duration_s': res.duration_s, 'fs_hz': res.fs_hz, 'weighting': weighting,
           'k': k, 'weighting_source': how, 'band_hz': [res.band_lo_hz, res.band_hi_hz],
           'notes': notes}
    if res.additional_method_required:
        log.warning('%s %s: MTVV/aw = %.2f (limit 1.5), VDV/(aw T^1/4) = %.2f (limit 1.75): '
                    'ISO 2631-1 6.3.3 asks for the additional method (MTVV or VDV) to be '
                    'reported', args.topic, series.field, res.mtvv_ratio, res.vdv_ratio)
    if args.json:
        print_json(out)
        return 0
    kk = '' if k is None else f', k = {k:g}'
    print(f'{args.topic} {series.field}, {weighting}-weighted ({how}{kk}), '
          f'{res.duration_s:.3f} s at {res.fs_hz:.6g} Hz, band {res.band_lo_hz:g}-'
          f'{res.band_hi_hz:.3g} Hz')
    print(f'  aw           {res.aw:.5g} m/s^2' + ('' if k is None else
                                                  f'   (k aw = {k * res.aw:.5g} m/s^2)'))
    print(f'  MTVV         {res.mtvv:.5g} m/s^2   (MTVV/aw = {res.mtvv_ratio:.3g}, limit 1.5)')
    print(f'  VDV          {res.vdv:.5g} m/s^1.75 (VDV/(aw T^1/4) = {res.vdv_ratio:.3g}, '
          'limit 1.75)')
    print(f'  crest factor {res.crest_factor:.4g}')
    for n in notes:
        print(f'  note: {n}')
    return 0


# ------------------------------------------------------------------ iso evaluate
def parse_duration_s(text: str) -> float:
    """Parse ``'6h'``, ``'30min'``, ``'90s'``, ``'1.5 h'`` into seconds.

    Raises
    ------
    ParameterError
        No unit, unknown unit, not a positive finite number.
    """
    import math
    import re

    from seat_twin.errors import ParameterError

    m = re.fullmatch(r'\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*([a-zA-Z]*)\s*', str(text))
    units = {'h': 3600.0, 'hour': 3600.0, 'hours': 3600.0, 'min': 60.0, 'minutes': 60.0,
             's': 1.0, 'sec': 1.0, 'seconds': 1.0}
    if not m or not m.group(2):
        raise ParameterError(f'exposure {text!r}: expected a duration with its unit, e.g. 6h, '
                             '30min or 90s', quantity='exposure')
    unit = m.group(2).lower()
    if unit not in units:
        raise ParameterError(f'exposure {text!r}: unknown unit {m.group(2)!r}; expected h, min '
                             'or s', quantity='exposure')
    value = float(m.group(1)) * units[unit]
    if not math.isfinite(value) or value <= 0 or value > 24 * 3600.0:
        raise ParameterError(f'exposure {text!r}: expected a daily exposure > 0 and <= 24 h',
                             quantity='exposure')
    return value


def read_axes(bag: str, topic: str):
    """Read x, y, z of an AccelStamped or Imu topic; check the time base.

    Returns
    -------
    (dict axis -> values m/s^2, fs_hz, the x Series)
    """
    import math

    from seat_twin.bags.io import read_many
    from seat_twin.errors import SignalError

    series = read_many(bag, [(topic, f'accel.linear.{a}') for a in 'xyz'])
    for s in series:
        s.validate(min_samples=2)
    fs = series[0].fs_hz
    if not math.isfinite(fs):
        raise SignalError(f'{bag}: topic {topic!r}: cannot tell the sample rate from the header '
                          'stamps')
    check_time_base(series[0], fs)
    _jitter_warning(series[0], fs)
    return {a: s.values for a, s in zip('xyz', series, strict=True)}, fs, series[0]


def evaluate_topic(bag: str, topic: str, location: str, purposes, exposure_s, resample_hz,
                   *, bands: bool = True, history: bool = True) -> dict:
    """Whole evaluation of one topic: the dict printed by ``iso evaluate --json``.

    Returns
    -------
    dict
        ``topic``, ``msgtype`` and :meth:`VibrationResult.as_dict` keys, plus ``bands``
        (axis -> band spectrum of the axis's first weighting) and ``history`` (label ->
        ``t_s``, ``running_rms``, ``vdv``), and internal ``_spectra`` / ``_histories`` for
        figures.
    """
    from seat_twin.iso2631.bands import third_octave_spectrum
    from seat_twin.iso2631.evaluator import VibrationEvaluator, check_record_length

    data, fs, series = read_axes(bag, topic)
    notes = []
    if resample_hz:
        fs0 = fs
        for a in list(data):
            data[a], fs = resample(data[a], fs0, resample_hz)
        notes.append(f'resampled from {fs0:.6g} Hz to {fs:.6g} Hz (scipy.signal.resample_poly)'
                     f'; nothing above the original Nyquist {fs0 / 2:.6g} Hz was recorded')
    n = data['x'].size
    what = f'{bag}: topic {topic!r}'
    wanted = purposes
    if wanted is None and n / fs < 10.0:
        # motion sickness (Wf, 0.1-0.5 Hz) needs 10 s; left out with a note unless asked
        from seat_twin.iso2631.axes import PURPOSES
        wanted = [p for p in PURPOSES if p != 'motion_sickness']
        notes.append(f'motion_sickness: the record ({n / fs:.3g} s) is shorter than the 10 s '
                     'Wf (0.1-0.5 Hz) needs; not evaluated')
    ev = VibrationEvaluator(fs, location=location, purposes=wanted, low_rate=True,
                            history_period_s=HISTORY_PERIOD_S if history else None)
    for w in sorted({w for (_a, w) in ev.channels}):
        check_record_length(n, fs, w, what)
    ev.update(data)
    res = ev.result(exposure_s)
    out = {'topic': topic, 'msgtype': series.msgtype}
    out.update(res.as_dict())
    out['notes'] = notes + out['notes']
    spectra, histories = {}, {}
    first = next(iter(res.purposes.values()))
    if bands:
        for a, r in first.axes.items():
            top = r.stats.band_hi_hz if r.weighting != 'Wf' else 80.0
            spectra[a] = third_octave_spectrum(data[a], fs, r.weighting, hi_hz=min(80.0, top))
        out['bands'] = {a: sp.as_dict() for a, sp in spectra.items()}
        skipped = sorted({f for sp in spectra.values() for f in sp.skipped_hz})
        if skipped:
            out['notes'].append(f'bands: {len(skipped)} band(s) not reported (record too short '
                                f'for them, or too close to Nyquist): {skipped} Hz')
    if history:
        for (a, w), ch in ev.channels.items():
            histories[f'{a} {w}'] = ch.history()
        out['history'] = histories
    out['_spectra'], out['_histories'] = spectra, histories
    return out


def _flag(ratio: float, limit: float) -> str:
    import math

    if not math.isfinite(ratio):
        return ' (nan: aw = 0)'
    return f' > {limit:g}: report it (6.3.3)' if ratio > limit else ''


def format_topic(res: dict) -> str:
    """Readable summary of one evaluated topic."""
    from seat_twin.iso2631.evaluator import duration_text

    lines = [f'{res["topic"]} ({res["msgtype"]}), {res["location"]}: {res["duration_s"]:.4g} s '
             f'at {res["fs_hz"]:.6g} Hz; exposure T = {duration_text(res["exposure_s"])} '
             f'({res["exposure_source"]})']
    titles = {'health': 'health (ISO 2631-1 clause 7)', 'comfort': 'comfort (clause 8)',
              'motion_sickness': 'motion sickness (clause 9)'}
    for p in ('health', 'comfort', 'motion_sickness'):
        if p not in res:
            continue
        r = res[p]
        lines.append(f'{titles[p]}:')
        lines.append(f'  {"axis":<5}{"weight.":<8}{"k":>5}{"aw":>9}{"k aw":>9}{"peak":>9}'
                     f'{"crest":>7}{"MTVV":>9}{"MTVV/aw":>9}{"VDV":>9}{"VDV/aw T^1/4":>14}')
        for a, x in r['axes'].items():
            lines.append(f'  {a:<5}{x["weighting"]:<8}{x["k"]:>5g} {x["aw"]:>8.4g}'
                         f' {x["k_aw"]:>8.4g} {x["peak"]:>8.4g} {x["crest_factor"]:>6.3g}'
                         f' {x["mtvv"]:>8.4g} {x["mtvv_ratio"]:>8.3g} {x["vdv"]:>8.4g}'
                         f' {x["vdv_ratio"]:>13.3g}'
                         + _flag(x['mtvv_ratio'], 1.5).replace('report it', 'report MTVV')
                         + _flag(x['vdv_ratio'], 1.75).replace('report it', 'report VDV'))
        if p != 'motion_sickness':
            lines.append(f'  a_v {r["av"]:.4g} m/s^2 (sqrt of sum (k aw)^2); dominant axis '
                         f'{r["dominant_axis"]}   [aw, peak, MTVV m/s^2; VDV m/s^1.75]')
        if p == 'health':
            d, g = r['directive'], r['health_guidance']
            verdict = lambda above_a, above_l, a, lim: (  # noqa: E731
                f'ABOVE the limit value {lim:g}' if above_l else
                f'above the action value {a:g}' if above_a else f'below the action value {a:g}')
            lines.append(f'  A(8) {r["a8"]:.4g} m/s^2 (axis {r["a8_axis"]}, k aw sqrt(T / 8 h), '
                         f'T = {duration_text(res["exposure_s"])}): '
                         + verdict(d['a8_above_action'], d['a8_above_limit'], d['a8_action'],
                                   d['a8_limit']) + ' (2002/44/EC)')
            lines.append(f'  daily VDV {r["daily_vdv"]:.4g} m/s^1.75 (axis {r["daily_vdv_axis"]},'
                         f' k VDV (T / T_meas)^1/4): '
                         + verdict(d['vdv_above_action'], d['vdv_above_limit'],
                                   d['vdv_action'], d['vdv_limit']))
            lines.append(f'  health guidance caution zone (Annex B): A(8) {g["a8_zone"]} '
                         f'0.43-0.87 m/s^2; VDV {g["vdv_zone"]} 8.5-17 m/s^1.75')
        if p == 'motion_sickness':
            lines.append(f'  MSDV_z {r["msdv"]:.4g} m/s^1.5 over the record, '
                         f'{r["msdv_exposure"]:.4g} m/s^1.5 over T (aw T^1/2)')
    for n in res['notes']:
        lines.append(f'note: {n}')
    return '\n'.join(lines)


def write_report(results: list, out_dir: str) -> list:
    """Write PNG figures, ``evaluation.json`` and ``summary.txt``; return the files written."""
    from pathlib import Path

    from seat_twin.iso2631.plot import plot_bands, plot_histories
    from seat_twin.jsonio import dumps

    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    files = []
    for res in results:
        stem = res['topic'].strip('/').replace('/', '_') or 'topic'
        title = f'{res["topic"]} at the {res["location"]}, {res["duration_s"]:.4g} s'
        if res['_spectra']:
            files.append(plot_bands(res['_spectra'], f'{title}: one-third-octave band rms',
                                    d / f'{stem}_bands.png'))
        if res['_histories']:
            mtvv = {}
            for p in ('health', 'comfort', 'motion_sickness'):
                for a, x in res.get(p, {}).get('axes', {}).items():
                    mtvv[f'{a} {x["weighting"]}'] = x['mtvv']
            files.append(plot_histories(res['_histories'], 'running_rms',
                                        'running rms, tau 1 s [m/s²]',
                                        f'{title}: running rms (dashed: MTVV)',
                                        d / f'{stem}_running_rms.png', marks=mtvv))
            files.append(plot_histories(res['_histories'], 'vdv', 'VDV so far [m/s^1.75]',
                                        f'{title}: VDV growth', d / f'{stem}_vdv.png'))
    public = {'topics': [{k: v for k, v in r.items() if not k.startswith('_')}
                         for r in results], 'units': UNITS}
    (d / 'evaluation.json').write_text(dumps(public, indent=1, sort_keys=False) + '\n')
    files.append(d / 'evaluation.json')
    (d / 'summary.txt').write_text('\n\n'.join(format_topic(r) for r in results) + '\n')
    files.append(d / 'summary.txt')
    return files


def run_evaluate(args) -> int:
    """Evaluate every axis of each topic; print the summary or JSON; exit code 0."""
    import sys

    from seat_twin.cli._common import print_json
    from seat_twin.errors import ParameterError

    locations = args.location or ['seat']
    if len(locations) not in (1, len(args.topic)):
        raise ParameterError(f'--location given {len(locations)} times for {len(args.topic)} '
                             'topics: give it once (all topics) or once per topic')
    if len(locations) == 1:
        locations = locations * len(args.topic)
    purposes = None
    if args.purpose:
        purposes = [p.strip().lower() for p in args.purpose.split(',') if p.strip()]
    exposure = parse_duration_s(args.exposure) if args.exposure else None
    results = []
    for i, (topic, loc) in enumerate(zip(args.topic, locations, strict=True)):
        print(f'seat-twin iso evaluate: {i + 1}/{len(args.topic)} {topic} ({loc})',
              file=sys.stderr)
        results.append(evaluate_topic(args.bag, topic, loc, purposes, exposure,
                                      args.resample, bands=True,
                                      history=bool(args.json or args.report)))
    if args.json:                      # the text summary prints its notes itself
        for r in results:
            for n in r['notes']:
                log.warning('%s: %s', r['topic'], n)
    if args.report:
        files = write_report(results, args.report)
        print(f'seat-twin iso evaluate: wrote {len(files)} files to {args.report}',
              file=sys.stderr)
    if args.json:
        print_json({'bag': str(args.bag),
                    'topics': [{k: v for k, v in r.items() if not k.startswith('_')}
                               for r in results], 'units': UNITS})
        return 0
    print('\n\n'.join(format_topic(r) for r in results))
    return 0
