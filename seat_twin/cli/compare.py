"""``seat-twin compare``: SEAT factors of suspension designs on a recorded ride (Fig. 13).

Thin shell over :mod:`seat_twin.design.compare`: reads the floor acceleration from a bag, runs
the nonlinear twin once per ``--design KS:CS:STROKE`` (progress bar on stderr for long runs),
prints SEAT1, SEAT2, SEAT_vdv, end-stop hits and peak travel per design and the ratio of each
design to the first beside the paper's "about one half"; ``--plot`` draws the bar chart.
"""
from __future__ import annotations

import logging
import sys

from seat_twin.cli._common import add_params_options, params_from_args

log = logging.getLogger('seat_twin.compare')

DEFAULT_BAG = 'niae_ride_10kmh'
DEFAULT_DESIGNS = ('10000:600:13mm', '3400:600:20mm')


def register(subparsers) -> None:
    """Add the ``compare`` command."""
    p = subparsers.add_parser(
        'compare', help='time-domain SEAT comparison of suspension designs on a recorded ride',
        description='Run the nonlinear twin (friction, end stops) on a recorded floor '
                    'acceleration for each design and report SEAT1, SEAT2, SEAT_vdv, end-stop '
                    'hits and peak travel (Fig. 13). The first design is the reference of the '
                    'ratios.')
    p.add_argument('--bag', metavar='PATH',
                   help=f'recording with the floor acceleration (default: bags/{DEFAULT_BAG})')
    p.add_argument('--topic', default='/floor/accel', help='floor acceleration topic '
                   '(default /floor/accel)')
    p.add_argument('--field', default='accel.linear.x',
                   help='message field, fore-and-aft (default accel.linear.x)')
    p.add_argument('--design', action='append', default=[], metavar='KS:CS:STROKE',
                   help='suspension design: Ks in N/m, Cs in N.s/m, the stroke each side a '
                        'length with a unit (13mm, 1.3cm, 0.013m; a bare number is metres), '
                        '1-200 mm (repeatable; default '
                        + ' and '.join(DEFAULT_DESIGNS) + ': the original and the paper\'s '
                        'proposed design)')
    p.add_argument('--posture', default=None, metavar='P',
                   help='backrest posture off | lumbar | whole (default: posture.backrest of '
                        'the parameters, off)')
    p.add_argument('--duration', type=float, default=None, metavar='S',
                   help='use only the first S seconds of the recording')
    p.add_argument('--plot', metavar='PNG', help='write the SEAT bar chart (Fig. 13) here')
    p.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    p.add_argument('--no-progress', action='store_true', help='no progress bar')
    add_params_options(p)
    p.set_defaults(func=run, option_for={'design': '--design', 'posture': '--posture'})


def run(args) -> int:
    """Run ``seat-twin compare``."""
    import numpy as np

    from seat_twin.bags.io import read_series
    from seat_twin.cli._common import print_json
    from seat_twin.design.compare import compare_designs, parse_design, seat_ratios
    from seat_twin.errors import ParameterError, SignalError
    from seat_twin.resources import bags_dir

    params = params_from_args(args)
    designs = [parse_design(t) for t in (args.design or DEFAULT_DESIGNS)]
    bag = args.bag or str(bags_dir() / DEFAULT_BAG)
    series = read_series(bag, args.topic, args.field)
    problems = series.problems()
    if problems:
        raise SignalError(f'{bag} {args.topic}: ' + '; '.join(problems))
    fs = series.fs_hz
    accel = series.values
    if args.duration is not None:
        if not args.duration > 0:
            raise ParameterError(f'--duration must be > 0 s, got {args.duration}')
        accel = accel[:max(1, int(round(args.duration * fs)))]
    log.info('%s %s: %d samples at %.1f Hz (%.1f s), %d design(s)', bag, args.topic,
             accel.size, fs, accel.size / fs, len(designs))

    from tqdm import tqdm
    with tqdm(total=accel.size * len(designs), unit='sample', unit_scale=True, file=sys.stderr,
              desc='compare', delay=1.0, disable=True if args.no_progress else None,
              leave=False) as bar:
        runs = compare_designs(params, accel, fs, designs, posture=args.posture,
                               progress=bar.update)
    report = {
        'bag': bag, 'topic': args.topic, 'field': args.field, 'fs_hz': fs,
        'duration_s': accel.size / fs, 'floor_rms_m_s2': float(np.sqrt(np.mean(accel ** 2))),
        'designs': [r.as_dict() for r in runs],
        'ratios': seat_ratios(runs),
    }
    if args.plot:
        from seat_twin.design.plot import plot_seat_bars
        report['plot'] = str(plot_seat_bars(runs, args.plot))
    if args.json:
        print_json(report)
    else:
        _print_summary(report)
    return 0


def _print_summary(r: dict) -> None:
    print(f"{r['bag']} {r['topic']}: {r['duration_s']:.1f} s at {r['fs_hz']:g} Hz, floor rms "
          f"{r['floor_rms_m_s2']:.3f} m/s^2")
    print(f"{'design KS:CS:STROKE':<22} {'posture':<7} {'SEAT1':>6} {'SEAT2':>6} {'SEATvdv':>7} "
          f"{'hits':>5} {'peak mm':>8}")
    for d in r['designs']:
        print(f"{d['label']:<22} {d['posture']:<7} {d['SEAT1']:6.3f} {d['SEAT2']:6.3f} "
              f"{d['SEAT_vdv']:7.3f} {d['end_stop_hits']:5d} {1000 * d['peak_travel_m']:8.1f}")
    for q in r['ratios']:
        print(f"ratio {q['design']} / {q['reference']}: SEAT1 {q['SEAT1_ratio']:.2f}, SEAT2 "
              f"{q['SEAT2_ratio']:.2f}, SEAT_vdv {q['SEAT_vdv_ratio']:.2f}  "
              f"(paper, Fig. 13: about {q['paper_ratio']:g})")
    if r.get('plot'):
        print(f"bar chart: {r['plot']}")
