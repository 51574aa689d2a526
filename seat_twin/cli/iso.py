"""``seat-twin iso``: ISO 2631-1 weightings and clause-6 metrics from the command line.

Thin shell over :mod:`seat_twin.iso2631`:

- ``seat-twin iso weighting --kind Wd --freqs 0.5,1,2 [--fs 500] [--json]``: weighting factors
  (linear magnitude) of the analogue definition and, with ``--fs``, of the digital filter;
- ``seat-twin iso metrics --bag PATH --topic T [--field accel.linear.x] --weighting Wd
  [--json]``: a_w, MTVV, VDV, crest factor of one recorded channel.
"""
from __future__ import annotations

import argparse
import logging

log = logging.getLogger('seat_twin.iso')

DEFAULT_FIELD = 'accel.linear.x'


def register(subparsers) -> None:
    """Add ``iso`` with its ``weighting`` and ``metrics`` subcommands."""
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
    m.add_argument('--weighting', default='Wd', metavar='NAME',
                   help='weighting (default Wd, x/y on the seat surface)')
    m.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    m.set_defaults(func=run_metrics)


def _no_subcommand(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 1


def run_weighting(args) -> int:
    """Print the weighting factors; exit code 0."""
    import numpy as np

    from seat_twin.cli._common import parse_float_list, print_json
    from seat_twin.errors import ParameterError
    from seat_twin.iso2631.weighting import (analog_response, digital_response,
                                             weighting_parameters)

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


def read_channel(bag: str, topic: str, field: str):
    """Read one channel with :func:`seat_twin.bags.io.read_series` and check it is usable.

    Returns:
        (values m/s^2, fs_hz, series).

    Raises:
        BagError: bag/topic/field problems (lists the topics present). SignalError: empty,
            NaN samples, stamps not increasing, no sample rate.
    """
    import numpy as np

    from seat_twin.bags.io import read_series
    from seat_twin.graph.rate import fit_rate   # the one estimator (robust fit on the index)

    series = read_series(bag, topic, field)
    series.validate(min_samples=2)
    fs = fit_rate(series.t_ns, f'{bag}: topic {topic!r}').fs_hz
    period_ns = np.diff(series.t_ns)
    jitter = float(np.max(np.abs(period_ns - 1e9 / fs))) * 1e-9 * fs
    if jitter > 0.01:
        log.warning('%s: topic %s: sample intervals vary by up to %.1f %% of 1/fs = %.6g s; '
                    'the evaluation assumes uniform sampling at %.6g Hz',
                    bag, topic, 100 * jitter, 1 / fs, fs)
    return series.values, fs, series


def run_metrics(args) -> int:
    """Print a_w, MTVV, VDV, crest factor of one channel; exit code 0."""
    from seat_twin.cli._common import print_json
    from seat_twin.iso2631.metrics import evaluate

    values, fs, series = read_channel(args.bag, args.topic, args.field)
    res = evaluate(values, fs, args.weighting)
    out = {'aw': res.aw, 'mtvv': res.mtvv, 'vdv': res.vdv, 'crest_factor': res.crest_factor,
           'duration_s': res.duration_s, 'fs_hz': res.fs_hz}
    if res.additional_method_required:
        log.warning('%s %s: MTVV/aw = %.2f (limit 1.5), VDV/(aw T^1/4) = %.2f (limit 1.75): '
                    'ISO 2631-1 6.3.3 asks for the additional method (MTVV or VDV) to be '
                    'reported', args.topic, series.field, res.mtvv_ratio, res.vdv_ratio)
    if args.json:
        print_json(out)
        return 0
    print(f'{args.topic} {series.field}, {res.weighting}-weighted, {res.duration_s:.3f} s at '
          f'{res.fs_hz:.6g} Hz')
    print(f'  aw           {res.aw:.5g} m/s^2')
    print(f'  MTVV         {res.mtvv:.5g} m/s^2   (MTVV/aw = {res.mtvv_ratio:.3g}, limit 1.5)')
    print(f'  VDV          {res.vdv:.5g} m/s^1.75 (VDV/(aw T^1/4) = {res.vdv_ratio:.3g}, '
          'limit 1.75)')
    print(f'  crest factor {res.crest_factor:.4g}')
    return 0
