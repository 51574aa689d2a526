"""``seat-twin seat``: the paper's SEAT factors (section 5.2) of a recording.

``seat-twin seat --bag PATH --base-topic T --seat-topic T [--back-topic T] [--json]``: SEAT1,
SEAT2 (with a back topic) and the VDV-based SEAT, with the weighted rms they come from. Thin
shell over :func:`seat_twin.iso2631.seat.seat_factors`.
"""
from __future__ import annotations

import logging

log = logging.getLogger('seat_twin.seat')

DEFAULT_FIELD = 'accel.linear.x'


def register(subparsers) -> None:
    """Add the ``seat`` subcommand."""
    p = subparsers.add_parser(
        'seat', help='SEAT1 / SEAT2 / VDV-based SEAT of a recording (paper section 5.2)',
        description='SEAT factors of the paper: SEAT1 = a_wd(seat)/a_wd(base); SEAT2 = '
                    'sqrt((1.4 a_wd(seat))^2 + (0.8 a_wc(back))^2) / sqrt((1.4 a_wd(base))^2 '
                    '+ (0.8 a_wc(base))^2); SEAT_vdv = VDV_wd(seat)/VDV_wd(base). All topics '
                    'must share one time base (same header stamps).')
    p.add_argument('--bag', required=True, metavar='PATH', help='rosbag2 directory or .mcap')
    p.add_argument('--base-topic', required=True, metavar='TOPIC',
                   help='seat base / floor acceleration (AccelStamped or Imu)')
    p.add_argument('--seat-topic', required=True, metavar='TOPIC',
                   help='seat surface / lower body acceleration')
    p.add_argument('--back-topic', default=None, metavar='TOPIC',
                   help='backrest / upper body acceleration (enables SEAT2)')
    p.add_argument('--field', default=DEFAULT_FIELD, metavar='FIELD',
                   help=f'axis of every topic (default {DEFAULT_FIELD}, fore-and-aft)')
    p.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    p.set_defaults(func=run)


def _common_time_base(bag: str, series: dict):
    """Values of each series on their common header stamps; SignalError if they differ a lot."""
    import numpy as np

    from seat_twin.errors import SignalError
    from seat_twin.graph.rate import fit_rate   # the one estimator (robust fit on the index)

    names = list(series)
    first = series[names[0]]
    if all(np.array_equal(first.t_ns, s.t_ns) for s in series.values()):
        common = first.t_ns
        values = {k: s.values for k, s in series.items()}
    else:
        common = first.t_ns
        for s in list(series.values())[1:]:
            common = np.intersect1d(common, s.t_ns, assume_unique=True)
        shortest = min(len(s) for s in series.values())
        if common.size < max(2, int(0.9 * shortest)):
            desc = ', '.join(f'{k} {s.topic!r}: {len(s)} samples from {s.t_ns[0]} ns'
                             for k, s in series.items())
            raise SignalError(f'{bag}: the SEAT topics do not share a time base ({desc}; '
                              f'{common.size} stamps in common); expected equal header stamps')
        log.warning('%s: SEAT topics have different stamps; using the %d stamps they share',
                    bag, common.size)
        values = {}
        for k, s in series.items():
            _, idx, _ = np.intersect1d(s.t_ns, common, assume_unique=True, return_indices=True)
            values[k] = s.values[idx]
    fs = fit_rate(common, f'{bag}: SEAT topics').fs_hz
    return values, fs


def run(args) -> int:
    """Print the SEAT factors; exit code 0."""
    from seat_twin.bags.io import read_many
    from seat_twin.cli._common import print_json
    from seat_twin.iso2631.seat import seat_factors

    topics = {'base': args.base_topic, 'seat': args.seat_topic}
    if args.back_topic:
        topics['back'] = args.back_topic
    read = read_many(args.bag, [(t, args.field) for t in topics.values()])
    series = {k: s.validate(min_samples=2) for k, s in zip(topics, read)}
    values, fs = _common_time_base(args.bag, series)
    res = seat_factors(values['base'], values['seat'], fs, back=values.get('back'))
    out = {'SEAT1': res.SEAT1}
    if 'back' in values:
        out['SEAT2'] = res.SEAT2
    out['SEAT_vdv'] = res.SEAT_vdv
    out['base'] = {'aw_wd': res.base_aw_wd, 'aw_wc': res.base_aw_wc}
    out['seat'] = {'aw_wd': res.seat_aw_wd}
    if 'back' in values:
        out['back'] = {'aw_wc': res.back_aw_wc}
    if args.json:
        print_json(out)
        return 0
    print(f'SEAT factors, {res.duration_s:.3f} s at {fs:.6g} Hz ({args.field})')
    print(f'  SEAT1    {res.SEAT1:.4f}   (a_wd seat {res.seat_aw_wd:.4g} / base '
          f'{res.base_aw_wd:.4g} m/s^2)')
    if 'back' in values:
        print(f'  SEAT2    {res.SEAT2:.4f}   (a_wc back {res.back_aw_wc:.4g}, base '
              f'{res.base_aw_wc:.4g} m/s^2)')
    print(f'  SEAT_vdv {res.SEAT_vdv:.4f}   (VDV_wd seat {res.seat_vdv_wd:.4g} / base '
          f'{res.base_vdv_wd:.4g} m/s^1.75)')
    return 0
