"""``seat-twin bag``: make, inspect, export and import recordings.

- ``seat-twin bag make NAME|all [--seed S] [--out DIR] [--force]`` rebuilds the synthesised
  bags of ``bags/`` exactly (``seat_twin.bags.synth``).
- ``seat-twin bag info PATH [--json]``: topics, types, counts, rates, duration, gaps and the
  bag's custom metadata; any rosbag2 (sqlite3 / MCAP), bare ``.mcap`` or ROS 1 ``.bag``.
- ``seat-twin bag export PATH --topic T --csv OUT [--field F ...]``: CSV of ``stamp_ns``,
  ``t_s`` (from the first sample) and the fields (SI units).
- ``seat-twin bag import CSV OUT [--time-col C] [--cols X[,Y,Z]] [--time-unit s|ms|us|ns]
  [--start-ns N] [--topic T] [--type TYPE] [--meta K=V ...]``: a CSV of time and
  acceleration (x fore-and-aft, + forward, m/s^2) becomes a rosbag2 MCAP bag.

Only argument handling here; the work is in ``seat_twin.bags``.
"""
from __future__ import annotations

import argparse
import logging

log = logging.getLogger('seat_twin.cli.bag')


def register(subparsers) -> None:
    p = subparsers.add_parser('bag', help='make, inspect, export and import bags',
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest='bag_command', metavar='BAG_COMMAND')
    p.set_defaults(func=lambda args: (p.print_help(), 1)[1])

    mk = sub.add_parser('make', help='rebuild synthesised bags (bags/)')
    mk.add_argument('name', help="recipe name or 'all' (see 'seat-twin bag make list')")
    mk.add_argument('--seed', type=int, default=None, help='seed (default: each bag\'s own)')
    mk.add_argument('--out', default=None, help='output directory (default: the bundled bags/)')
    mk.add_argument('--force', action='store_true', help='replace existing bags')
    mk.add_argument('--json', action='store_true', help='print one JSON object')
    mk.set_defaults(func=_make)

    info = sub.add_parser('info', help='summarise a bag')
    info.add_argument('path')
    info.add_argument('--json', action='store_true', help='print one JSON object')
    info.add_argument('--gap-factor', type=float, default=2.0,
                      help='a gap is an interval > FACTOR x the median interval (default 2)')
    info.set_defaults(func=_info)

    ex = sub.add_parser('export', help='export a topic to CSV')
    ex.add_argument('path')
    ex.add_argument('--topic', required=True)
    ex.add_argument('--csv', required=True, help='output CSV file')
    ex.add_argument('--field', action='append', default=None,
                    help='field to export (repeatable; default accel.linear.x)')
    ex.add_argument('--json', action='store_true', help='print a JSON summary')
    ex.set_defaults(func=_export)

    im = sub.add_parser('import', help='turn a CSV of time and acceleration into a bag')
    im.add_argument('csv')
    im.add_argument('out', help='rosbag2 directory to create')
    im.add_argument('--time-col', default='0', help='time column: header name or index (0)')
    im.add_argument('--cols', default=None,
                    help='x[,y,z] value columns: names or indices (default: next 1-3 columns)')
    im.add_argument('--time-unit', choices=('s', 'ms', 'us', 'ns'), default='s')
    im.add_argument('--start-ns', type=int, default=0,
                    help='added to every stamp (ns), e.g. the epoch time of t = 0')
    im.add_argument('--topic', default='/floor/accel')
    im.add_argument('--type', default='geometry_msgs/msg/AccelStamped',
                    help='AccelStamped, Imu, Vector3Stamped or WrenchStamped')
    im.add_argument('--frame-id', default='floor')
    im.add_argument('--meta', action='append', default=[], metavar='K=V',
                    help='custom metadata stored in the bag (repeatable)')
    im.add_argument('--json', action='store_true', help='print a JSON summary')
    im.set_defaults(func=_import)


def _make(args) -> int:
    from seat_twin.bags import synth
    from seat_twin.cli._common import print_json
    from seat_twin.resources import bags_dir

    if args.name == 'list':
        for name, r in synth.RECIPES.items():
            print(f'{name:28s} seed {synth.default_seed(name):5d}  {r.summary}')
        return 0
    names = list(synth.RECIPES) if args.name == 'all' else [args.name]
    unknown = [n for n in names if n not in synth.RECIPES]
    if unknown:
        raise ValueError(f'bag make: unknown recipe {unknown[0]!r}; expected one of '
                         f'{list(synth.RECIPES)} or all')
    out = args.out or str(bags_dir())
    made = []
    for name in names:
        path = synth.make_bag(name, out, seed=args.seed, overwrite=args.force)
        size = sum(f.stat().st_size for f in path.iterdir())
        log.info('wrote %s (%d bytes)', path, size)
        made.append({'name': name, 'path': str(path), 'bytes': size})
        if not args.json:
            print(f'{path}  {size / 1e6:.2f} MB')
    if args.json:
        print_json({'bags': made})
    return 0


def _info(args) -> int:
    from seat_twin.bags.io import bag_info
    from seat_twin.cli._common import print_json

    info = bag_info(args.path, gap_factor=args.gap_factor)
    if args.json:
        print_json(info)
        return 0
    print(f"bag:      {info['path']}")
    print(f"storage:  {info['storage']}")
    print(f"duration: {info['duration_s']:.3f} s   messages: {info['message_count']}")
    print(f"start:    {info['start_ns']} ns   end: {info['end_ns']} ns")
    print(f"{'topic':32s} {'type':36s} {'count':>8s} {'rate Hz':>9s} {'dur s':>9s} "
          f"{'gaps':>5s} {'max gap s':>10s}")
    for t in info['topics']:
        print(f"{t['topic']:32s} {t['type']:36s} {t['count']:8d} {t['rate_hz']:9.3f} "
              f"{t['duration_s']:9.3f} {t['gaps']:5d} {t['max_gap_s']:10.4f}")
    meta = info['metadata']
    if meta:
        print('metadata:')
        for k, v in meta.items():
            print(f'  {k}: {v}')
    return 0


def _export(args) -> int:
    import numpy as np

    from seat_twin.bags.io import read_many
    from seat_twin.cli._common import print_json

    fields = args.field or ['accel.linear.x']
    series = read_many(args.path, [(args.topic, f) for f in fields])
    s0 = series[0]
    for s in series:
        for p in s.problems():
            log.warning('%s %s: %s (exported as recorded)', args.topic, s.field, p)
    header = ','.join(['stamp_ns', 't_s'] + [s.field for s in series])
    with open(args.csv, 'w', encoding='utf-8') as fh:
        fh.write(header + '\n')
        cols = np.column_stack([s.values for s in series]) if len(s0) else np.zeros((0, 1))
        for k in range(len(s0)):
            vals = ','.join(repr(float(v)) for v in cols[k])
            fh.write(f'{int(s0.t_ns[k])},{s0.t_s[k]:.9f},{vals}\n')
    summary = {'csv': args.csv, 'topic': args.topic, 'fields': [s.field for s in series],
               'rows': len(s0), 'fs_hz': s0.fs_hz}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {args.csv}: {len(s0)} rows of {', '.join(summary['fields'])}")
    return 0


def _column(spec: str, header: list[str] | None, what: str) -> int:
    spec = spec.strip()
    if spec.lstrip('-').isdigit():
        return int(spec)
    if header and spec in header:
        return header.index(spec)
    raise ValueError(f'bag import: {what} column {spec!r} not found; header is {header}')


def _import(args) -> int:
    import csv

    import numpy as np

    from seat_twin.bags.io import normalize_msgtype, write_bag
    from seat_twin.cli._common import print_json
    from seat_twin.errors import SignalError

    with open(args.csv, newline='', encoding='utf-8') as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith('#')]
    if not rows:
        raise SignalError(f'bag import: {args.csv} holds no rows')
    try:
        [float(v) for v in rows[0]]
        header = None
    except ValueError:
        header, rows = [h.strip() for h in rows[0]], rows[1:]
    tcol = _column(args.time_col, header, 'time')
    if args.cols:
        vcols = [_column(c, header, 'value') for c in args.cols.split(',')]
    else:
        ncol = len(rows[0]) if rows else 0
        vcols = [c for c in range(ncol) if c != tcol][:3]
    if not 1 <= len(vcols) <= 3:
        raise ValueError(f'bag import: expected 1 to 3 value columns, got {vcols}')
    data = np.empty((len(rows), 1 + len(vcols)))
    for i, r in enumerate(rows):
        try:
            data[i] = [float(r[c]) for c in [tcol] + vcols]
        except (ValueError, IndexError) as exc:
            line = i + (2 if header else 1)
            raise SignalError(f'bag import: {args.csv} line {line}: expected numbers in columns '
                              f'{[tcol] + vcols}, got {r}') from exc
    bad = np.flatnonzero(~np.isfinite(data).all(axis=1))
    if bad.size:
        line = int(bad[0]) + (2 if header else 1)
        raise SignalError(f'bag import: {args.csv}: {bad.size} row(s) with non-finite values, '
                          f'first on line {line}')
    scale = {'s': 1e9, 'ms': 1e6, 'us': 1e3, 'ns': 1.0}[args.time_unit]
    t_ns = np.round(data[:, 0] * scale).astype(np.int64) + args.start_ns
    d = np.diff(t_ns)
    if np.any(d <= 0):
        i = int(np.flatnonzero(d <= 0)[0]) + 1
        line = i + (2 if header else 1)
        raise SignalError(f'bag import: {args.csv} line {line}: time must strictly increase, '
                          f'got {data[i, 0]} after {data[i - 1, 0]} {args.time_unit}')
    vals = np.zeros((len(rows), 3))
    vals[:, :len(vcols)] = data[:, 1:]
    meta = {'imported_from': args.csv, 'time_unit': args.time_unit,
            'columns': [header[c] if header else str(c) for c in [tcol] + vcols]}
    for kv in args.meta:
        if '=' not in kv:
            raise ValueError(f'bag import: --meta expects K=V, got {kv!r}')
        k, v = kv.split('=', 1)
        meta[k] = v
    mt = normalize_msgtype(args.type)
    write_bag(args.out, {args.topic: (mt, t_ns, vals)}, meta, frame_id=args.frame_id)
    summary = {'bag': args.out, 'topic': args.topic, 'type': mt, 'messages': int(t_ns.size)}
    if args.json:
        print_json(summary)
    else:
        print(f'wrote {args.out}: {t_ns.size} {mt} messages on {args.topic}')
    return 0
