"""``seat-twin seat``: the paper's SEAT factors (section 5.2) of a recording.

``seat-twin seat --bag PATH --base-topic T --seat-topic T [--back-topic T] [--field F]
[--weighting NAME] [--json]``: SEAT1, SEAT2 (with a back topic) and the VDV-based SEAT, with
the weighted rms they come from. The weighting follows the axis of ``--field`` (Wd for x and y,
Wk for z on the seat; Wc / Wd / Wd on the backrest, ISO 2631-1 7.2.3 and 8.2.2.2) unless
``--weighting`` names the seat one; the output says which weightings and factors it used.
Thin shell over :func:`seat_twin.iso2631.seat.seat_factors_for_axis`.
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
                   help=f'axis of every topic (default {DEFAULT_FIELD}, fore-and-aft); the '
                        'weightings follow it (Wd x/y, Wk z; backrest Wc x, Wd y/z)')
    p.add_argument('--weighting', default=None, metavar='NAME',
                   help='weighting of the seat and base terms instead of the axis\'s')
    p.add_argument('--resample', type=float, default=None, metavar='HZ',
                   help='resample the records to HZ first (scipy.signal.resample_poly); '
                        'without it a record below 200 Hz is evaluated over the band its '
                        'rate supports, and the output says so')
    p.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    p.set_defaults(func=run, option_for={'fs_hz': '--resample', 'record': '--bag'})


def _common_time_base(bag: str, series: dict):
    """Values of each series on their common header stamps; SignalError if they differ a lot."""
    import numpy as np

    from seat_twin.bags.rate import fit_rate  # the one estimator (robust fit on the index)
    from seat_twin.errors import SignalError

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
    from seat_twin.cli.iso import check_time_base, resample
    from seat_twin.errors import ParameterError
    from seat_twin.iso2631.axes import axis_of_field
    from seat_twin.iso2631.evaluator import check_record_length
    from seat_twin.iso2631.seat import seat_factors_for_axis

    topics = {'base': args.base_topic, 'seat': args.seat_topic}
    if args.back_topic:
        topics['back'] = args.back_topic
    read = read_many(args.bag, [(t, args.field) for t in topics.values()])
    series = {k: s.validate(min_samples=2) for k, s in zip(topics, read, strict=True)}
    axis = axis_of_field(series['seat'].field)
    if axis is None:
        raise ParameterError(f'--field {args.field!r} is not a linear acceleration axis (x, y '
                             'or z): SEAT compares accelerations')
    values, fs = _common_time_base(args.bag, series)
    for s in series.values():
        check_time_base(s, fs)
    notes = []
    if args.resample:
        fs0 = fs
        for k in list(values):
            values[k], fs = resample(values[k], fs0, args.resample)
        notes.append(f'resampled from {fs0:.6g} Hz to {fs:.6g} Hz (scipy.signal.resample_poly)'
                     f'; nothing above the original Nyquist {fs0 / 2:.6g} Hz was recorded')
    res = seat_factors_for_axis(values['base'], values['seat'], fs, back=values.get('back'),
                                axis=axis, seat_weighting=args.weighting, low_rate=True)
    for w in {res.seat_weighting, res.back_weighting} - {''}:
        check_record_length(values['base'].size, fs, w, f'{args.bag}: SEAT topics')
    if res.band_hi_hz < 80.0:
        notes.append(f'the records ({fs:.6g} Hz) hold nothing above {fs / 2:.6g} Hz: weighted '
                     f'over 0.5-{res.band_hi_hz:.3g} Hz only, not ISO 2631-1\'s 0.5-80 Hz')
    sw, bw = res.seat_weighting.lower(), res.back_weighting.lower()
    source = ('named (--weighting)' if args.weighting else
              f'follows axis {axis} (ISO 2631-1 7.2.3 seat, 8.2.2.2 backrest)')
    out = {'SEAT1': res.SEAT1}
    if 'back' in values:
        out['SEAT2'] = res.SEAT2
    out['SEAT_vdv'] = res.SEAT_vdv
    out['base'] = {f'aw_{sw}': res.base_aw_seat_w}
    if 'back' in values and bw != sw:
        out['base'][f'aw_{bw}'] = res.base_aw_back_w
    out['seat'] = {f'aw_{sw}': res.seat_aw}
    if 'back' in values:
        out['back'] = {f'aw_{bw}': res.back_aw}
    out['axis'] = axis
    out['weighting'] = {'seat': res.seat_weighting, 'seat_k': res.seat_k,
                        'back': res.back_weighting or None,
                        'back_k': res.back_k if 'back' in values else None, 'source': source}
    out['duration_s'] = res.duration_s
    out['fs_hz'] = fs
    out['notes'] = notes
    for n in notes:
        log.warning('%s', n)
    if args.json:
        print_json(out)
        return 0
    print(f'SEAT factors, {res.duration_s:.3f} s at {fs:.6g} Hz ({series["seat"].field}); '
          f'weighting {source}: seat and base {res.seat_weighting} (k {res.seat_k:g})'
          + (f', back {res.back_weighting} (k {res.back_k:g})' if 'back' in values else ''))
    print(f'  SEAT1    {res.SEAT1:.4f}   (a_w{sw} seat {res.seat_aw:.4g} / base '
          f'{res.base_aw_seat_w:.4g} m/s^2)')
    if 'back' in values:
        print(f'  SEAT2    {res.SEAT2:.4f}   (a_w{bw} back {res.back_aw:.4g}, base '
              f'{res.base_aw_back_w:.4g} m/s^2)')
    print(f'  SEAT_vdv {res.SEAT_vdv:.4f}   (VDV_w{sw} seat {res.seat_vdv:.4g} / base '
          f'{res.base_vdv:.4g} m/s^1.75)')
    for n in notes:
        print(f'  note: {n}')
    return 0
