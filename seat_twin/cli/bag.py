"""``seat-twin bag``: make, inspect, export, import and repair recordings.

- ``seat-twin bag make NAME|all|list [--seed S] [--out DIR] [--force]`` rebuilds the
  synthesised bags of ``bags/`` exactly (``seat_twin.bags.synth``);
  ``seat-twin bag make rig [--duration S] [--rate HZ] [--effect NAME] [--seed S] [--name N]``
  makes a rig bag (every ``/rig/*`` channel) from the gap truth model
  (:mod:`seat_twin.gap.truth`) with one withheld effect, stated in its metadata; with the
  defaults it rebuilds the bundled ``bags/rig_example``.
- ``seat-twin bag info PATH | --bag PATH [--json] [--gap-factor F]``: what ``ros2 bag info``
  shows (files, size, storage id, duration, start/end, message count, per-topic type / count /
  serialization format) plus the sample rate and gaps from header stamps, the bag's custom
  metadata and any warning about the bag (cut file recovered, metadata.yaml inconsistent);
  any rosbag2 (sqlite3 / MCAP), bare ``.mcap`` or ROS 1 ``.bag``.
- ``seat-twin bag export PATH | --bag PATH --topic T --csv OUT [--field F ...]
  [--resample HZ]``: CSV of ``stamp_ns``, ``t_s`` (from the first sample) and the fields (SI
  units); ``--resample`` resamples to HZ (``scipy.signal.resample_poly``) first, and the CSV
  starts with ``#`` lines saying so. The graph's block topics (``/twin/block``, what
  ``launch --record`` keeps) export their channels (``--field`` = channel names).
- ``seat-twin bag import CSV OUT [--time-col C] [--cols X[,Y,Z]] [--time-unit s|ms|us|ns]
  [--start-ns N] [--topic T] [--type TYPE] [--meta K=V ...]``: a CSV of time and
  acceleration (x fore-and-aft, + forward, m/s^2) becomes a rosbag2 MCAP bag.
- ``seat-twin bag repair PATH OUT``: a consistent copy of a damaged bag (every message that
  can be read, a metadata.yaml that matches it); the original is not modified.

Only argument handling here; the work is in ``seat_twin.bags`` (and ``seat_twin.gap.truth`` for
rig bags).
"""
from __future__ import annotations

import argparse
import logging

log = logging.getLogger('seat_twin.cli.bag')

#: The bundled rig bag: ``seat-twin bag make rig`` with these defaults rebuilds it exactly.
RIG_DEFAULTS = {'name': 'rig_example', 'duration': 60.0, 'rate': 250.0,
                'effect': 'slide_friction', 'seed': 2025}
#: Quanta of the rig bags (far below the truth model's sensor noise; binary steps compress).
RIG_QUANTA = {'floor': 2.0 ** -16, 'seat_frame_accel': 2.0 ** -16, 'seat_accel': 2.0 ** -16,
              'backrest_accel': 2.0 ** -16, 'travel': 2.0 ** -24, 'seat_pan_force': 2.0 ** -10,
              'backrest_force': 2.0 ** -10}


def _add_bag_path(p: argparse.ArgumentParser, what: str = 'bag') -> None:
    """Add the positional PATH and the ``--bag PATH`` form of every bag-reading command."""
    p.add_argument('path', nargs='?', default=None, metavar='PATH',
                   help=f'{what}: rosbag2 directory, .mcap file or ROS 1 .bag')
    p.add_argument('--bag', default=None, metavar='PATH', help='same as PATH')


def _bag_path(args) -> str:
    """Return the bag of ``PATH`` / ``--bag`` (one of them, or both equal)."""
    pos, opt = getattr(args, 'path', None), getattr(args, 'bag', None)
    if pos and opt and pos != opt:
        raise ValueError(f'two bags given: PATH {pos!r} and --bag {opt!r}; give one')
    path = pos or opt
    if not path:
        raise ValueError('no bag given: pass PATH or --bag PATH')
    return path


def register(subparsers) -> None:
    """Add the ``bag`` subcommand and its sub-commands."""
    p = subparsers.add_parser('bag', help='make, inspect, export, import and repair bags',
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest='bag_command', metavar='BAG_COMMAND')
    p.set_defaults(func=lambda args: (p.print_help(), 1)[1])

    mk = sub.add_parser('make', help='rebuild synthesised bags (bags/), or make a rig bag',
                        description='Rebuild a synthesised bag of bags/ (NAME, all, list), or '
                                    'make a rig bag with a withheld effect (rig).')
    mk.add_argument('name', help="recipe name, 'all', 'list' or 'rig' "
                                 "(see 'seat-twin bag make list')")
    mk.add_argument('--seed', type=int, default=None,
                    help="seed (default: each bag's own; rig: %d)" % RIG_DEFAULTS['seed'])
    mk.add_argument('--out', default=None, help='output directory (default: the bundled bags/)')
    mk.add_argument('--force', action='store_true', help='replace existing bags')
    mk.add_argument('--json', action='store_true', help='print one JSON object')
    rig = mk.add_argument_group('rig (seat-twin bag make rig)')
    rig.add_argument('--duration', type=float, default=None, metavar='SECONDS',
                     help='record length, s (default %g)' % RIG_DEFAULTS['duration'])
    rig.add_argument('--rate', type=float, default=None, metavar='HZ',
                     help='sample rate: 250 or 500 Hz (default %g)' % RIG_DEFAULTS['rate'])
    rig.add_argument('--effect', default=None,
                     help="withheld effect(s) of the truth model, comma-separated, or 'none' "
                          "(default %s; 'seat-twin bag make list' lists them)"
                          % RIG_DEFAULTS['effect'])
    rig.add_argument('--out-of-library', default=None, metavar='FAMILY',
                     help='an effect family outside the gap library instead (spring_dead_band, '
                          'hardening_spring, stiction, intermittent_backrest, '
                          'saturating_damper)')
    rig.add_argument('--randomise', type=float, default=None, metavar='SIGMA',
                     help="σ of the log-normal drift of the rig's stiffnesses and dampings "
                          '(default 0: the nominal rig)')
    rig.add_argument('--mass-uncertainty', type=float, default=None, metavar='FRACTION',
                     help="the rig's masses within ± this fraction of the nominal (default 0)")
    rig.add_argument('--imperfections', action='store_true', default=None,
                     help='add acquisition faults: stamp jitter, DC offsets, 16-bit ADC, an '
                          'anti-alias filter on one channel, one or two channels missing'),
    rig.add_argument('--name', dest='rig_name', default=None,
                     help='bag directory name (default %s)' % RIG_DEFAULTS['name'])
    mk.set_defaults(func=_make, option_for={'duration': '--duration', 'fs': '--rate',
                                            'effect': '--effect',
                                            'out_of_library': '--out-of-library',
                                            'randomise': '--randomise',
                                            'mass_uncertainty': '--mass-uncertainty'})

    info = sub.add_parser('info', help='summarise a bag (as ros2 bag info, plus header-stamp '
                                       'rates and gaps)')
    _add_bag_path(info)
    info.add_argument('--json', action='store_true', help='print one JSON object')
    info.add_argument('--gap-factor', type=float, default=2.0,
                      help='a gap is an interval > FACTOR sample periods (default 2)')
    info.set_defaults(func=_info, option_for={'gap_factor': '--gap-factor'})

    ex = sub.add_parser('export', help='export a topic to CSV (optionally resampled)')
    _add_bag_path(ex)
    ex.add_argument('--topic', required=True)
    ex.add_argument('--csv', required=True, help='output CSV file')
    ex.add_argument('--field', action='append', default=None,
                    help='field to export (repeatable; default accel.linear.x); of a block '
                         'topic (/twin/block, /excitation/block): channel names, default all')
    ex.add_argument('--resample', type=float, default=None, metavar='HZ',
                    help='resample to HZ first (scipy.signal.resample_poly; needs uniform '
                         'stamps); e.g. a 50 Hz IMU to 500 Hz for a tool that needs a rate')
    ex.add_argument('--json', action='store_true', help='print a JSON summary')
    ex.set_defaults(func=_export, option_for={'resample': '--resample'})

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

    rp = sub.add_parser('repair', help='write a consistent copy of a damaged bag',
                        description='Copy every message that can be read from a bag (an MCAP '
                                    'file cut short, a metadata.yaml that disagrees with its '
                                    'MCAP, a missing metadata.yaml) into a new rosbag2 '
                                    'directory whose metadata.yaml matches it. The original '
                                    'is not modified.')
    _add_bag_path(rp, 'damaged bag')
    rp.add_argument('out', nargs='?', default=None, help='new rosbag2 directory')
    rp.add_argument('--out', dest='out_opt', default=None, metavar='OUT', help='same as OUT')
    rp.add_argument('--json', action='store_true', help='print a JSON summary')
    rp.set_defaults(func=_repair)


def _make(args) -> int:
    from seat_twin.bags import synth
    from seat_twin.cli._common import print_json
    from seat_twin.resources import bags_dir

    rig_opts = [o for o in ('duration', 'rate', 'effect', 'rig_name', 'out_of_library',
                            'randomise', 'mass_uncertainty', 'imperfections')
                if getattr(args, o) is not None]
    if args.name == 'list':
        from seat_twin.gap.truth import TRUTH_EFFECTS
        for name, r in synth.RECIPES.items():
            print(f'{name:28s} seed {synth.default_seed(name):5d}  {r.summary}')
        d = RIG_DEFAULTS
        print(f"{'rig':28s} seed {d['seed']:5d}  rig bag ({d['name']}): {d['duration']:g} s at "
              f"{d['rate']:g} Hz, every /rig/* channel, withheld effect {d['effect']}; "
              f"effects: none, {', '.join(TRUTH_EFFECTS)}")
        return 0
    if args.name != 'rig' and rig_opts:
        opt = '--name' if rig_opts[0] == 'rig_name' else '--' + rig_opts[0].replace('_', '-')
        raise ValueError(f"bag make {args.name}: {opt} is an option of "
                         "'seat-twin bag make rig' only")
    names = list(synth.RECIPES) + ['rig'] if args.name == 'all' else [args.name]
    unknown = [n for n in names if n not in synth.RECIPES and n != 'rig']
    if unknown:
        raise ValueError(f'bag make: unknown recipe {unknown[0]!r}; expected one of '
                         f'{list(synth.RECIPES)}, rig, all or list')
    out = args.out or str(bags_dir())
    made = []
    for name in names:
        if name == 'rig':
            path = make_rig_bag(out, name=args.rig_name,
                                duration_s=args.duration, fs_hz=args.rate, effect=args.effect,
                                seed=args.seed, overwrite=args.force,
                                out_of_library=args.out_of_library,
                                randomise=args.randomise or 0.0,
                                mass_uncertainty=args.mass_uncertainty or 0.0,
                                imperfections=bool(args.imperfections))
        else:
            path = synth.make_bag(name, out, seed=args.seed, overwrite=args.force)
        size = sum(f.stat().st_size for f in path.iterdir())
        log.info('wrote %s (%d bytes)', path, size)
        made.append({'name': path.name, 'path': str(path), 'bytes': size})
        if not args.json:
            print(f'{path}  {size / 2**20:.2f} MiB')
    if args.json:
        print_json({'bags': made})
    return 0


def make_rig_bag(out_dir, *, name: str | None = None, duration_s: float | None = None,
                 fs_hz: float | None = None, effect: str | None = None,
                 seed: int | None = None, overwrite: bool = False,
                 out_of_library: str | None = None, randomise: float = 0.0,
                 mass_uncertainty: float = 0.0, imperfections: bool = False):
    """Make a rig bag with withheld effects from the gap truth model.

    :func:`seat_twin.gap.truth.make_trial` draws the excitation (windows of the bundled floor
    recordings of ``bags/``, whatever ``out_dir`` is), the effect's strength and the sensor
    noise from ``seed``; the nominal twin is the default parameter set. Values are quantised
    (:data:`RIG_QUANTA`, or the truth model's 16-bit ADC with ``imperfections``) and written
    with :func:`seat_twin.gap.rig.write_rig_bag`; the metadata states the effects, their
    strengths, the rig's drift and the acquisition faults: it is the withheld truth.

    Parameters
    ----------
    out_dir : str or Path
        Directory the bag directory is created in.
    name : str, optional
        Bag directory name (default ``rig_example``).
    duration_s : float, optional
        Record length [s] (default 60; at least the gap diagnosis' 20 s).
    fs_hz : float, optional
        250 or 500 Hz (the truth model's rates; default 250).
    effect : str, optional
        One of :data:`seat_twin.gap.truth.TRUTH_EFFECTS`, several comma-separated, or
        ``'none'`` (default ``slide_friction``).
    seed : int, optional
        Seed of ``numpy.random.default_rng`` (default 2019).
    overwrite : bool
        Replace an existing bag directory.
    out_of_library : str, optional
        One family of :data:`seat_twin.gap.truth.OUT_OF_LIBRARY` instead of library effects.
    randomise : float
        σ of the log-normal drift of the rig's stiffnesses and dampings.
    mass_uncertainty : float
        The rig's masses drawn within ± this fraction.
    imperfections : bool
        Acquisition faults (stamp jitter, offsets, 16-bit ADC, anti-alias phase, channels
        missing).

    Returns
    -------
    Path
        The bag directory.

    Raises
    ------
    ParameterError
        Unknown effect, rate not 250/500 Hz, duration out of range (names the quantity).
    BagError
        The bag exists and ``overwrite`` is False.
    """
    import shutil
    from pathlib import Path

    import numpy as np

    from seat_twin.errors import BagError, ParameterError
    from seat_twin.gap import truth
    from seat_twin.gap.rig import CHANNELS, FLOOR_TOPIC, MIN_DURATION_S, RigRecord, write_rig_bag
    from seat_twin.model.params import TwinParams

    d = RIG_DEFAULTS
    name = name or d['name']
    duration_s = float(d['duration'] if duration_s is None else duration_s)
    fs_hz = float(d['rate'] if fs_hz is None else fs_hz)
    effect = d['effect'] if effect is None else effect
    seed = int(d['seed'] if seed is None else seed)
    effects = [e.strip() for e in str(effect).split(',') if e.strip()]
    bad = [e for e in effects if e not in truth.TRUTH_EFFECTS + ('none',)]
    if bad or not effects or ('none' in effects and len(effects) > 1):
        raise ParameterError(f'rig bag: unknown effect {bad[0] if bad else effect!r}; expected '
                             f'none or one or more of {", ".join(truth.TRUTH_EFFECTS)}',
                             quantity='effect')
    if out_of_library is not None and out_of_library not in truth.OUT_OF_LIBRARY:
        raise ParameterError(f'rig bag: unknown out-of-library family {out_of_library!r}; '
                             f'expected one of {", ".join(truth.OUT_OF_LIBRARY)}',
                             quantity='out_of_library')
    for key, val in (('randomise', randomise), ('mass_uncertainty', mass_uncertainty)):
        if not 0.0 <= val <= 0.5:
            raise ParameterError(f'rig bag: {key} {val:g}; expected 0-0.5', quantity=key)
    if fs_hz not in (truth.FS_HZ, truth.FS_HZ / 2):
        raise ParameterError(f'rig bag: sample rate {fs_hz:g} Hz; the truth model runs at '
                             f'{truth.FS_HZ / 2:g} or {truth.FS_HZ:g} Hz', quantity='fs')
    if not MIN_DURATION_S <= duration_s <= 900.0:
        raise ParameterError(f'rig bag: duration {duration_s:g} s; expected '
                             f'{MIN_DURATION_S:g}-900 s (the gap diagnosis needs at least '
                             f'{MIN_DURATION_S:g} s)', quantity='duration')
    path = Path(out_dir) / name
    if path.exists():
        if not overwrite:
            raise BagError(f'{path} exists; pass --force to replace it')
        shutil.rmtree(path)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    nominal = TwinParams()
    extra = dict(randomise=randomise, mass_uncertainty=mass_uncertainty,
                 out_of_library=out_of_library, imperfections=imperfections)
    if len(effects) > 1:
        extra['effects'] = effects
    else:
        extra['effect'] = effects[0]
    trial = truth.make_trial(np.random.default_rng(seed), nominal, duration_s=duration_s,
                             fs_hz=fs_hz, **extra)
    r = trial.record

    def q(key, v):
        if imperfections:       # the truth model's ADC already quantised the channels
            return np.asarray(v)
        return np.round(np.asarray(v) / RIG_QUANTA[key]) * RIG_QUANTA[key]

    rec = RigRecord(r.fs_hz, q('floor', r.floor_x),
                    None if r.floor_z is None else q('floor', r.floor_z),
                    {c: q(c, v) for c, v in r.channels.items()}, r.t0_ns, str(path))
    cmd = (f'seat-twin bag make rig --effect {",".join(effects)} --duration {duration_s:g} '
           f'--rate {fs_hz:g} --seed {seed}' + ('' if name == d['name'] else f' --name {name}')
           + (f' --out-of-library {out_of_library}' if out_of_library else '')
           + (f' --randomise {randomise:g}' if randomise else '')
           + (f' --mass-uncertainty {mass_uncertainty:g}' if mass_uncertainty else '')
           + (' --imperfections' if imperfections else ''))
    meta = {
        'synthesised': True,
        'not_measured': 'a synthetic rig recording made by the gap truth model; not a test',
        'recipe': 'rig', 'command': cmd, 'seed': seed,
        'generator': 'seat_twin.gap.truth.make_trial + seat_twin.gap.rig.write_rig_bag',
        'withheld_effect': ','.join(effects),
        'out_of_library': out_of_library,
        'rig_drift': {'randomise_sigma': randomise, 'mass_uncertainty': mass_uncertainty},
        'acquisition_faults': trial.info.get('imperfections', {}) if imperfections else 'none',
        'effect_parameters': truth.truth_label(trial.truth),
        'clean_gap_nmse': trial.info.get('clean_gap'),
        'nominal_parameters': 'the twin defaults (config/twin_default.yaml): diagnose with '
                              'seat-twin gap --bag PATH and no --params',
        'excitation_windows': [{'bag': w[0], 'start_s': w[1], 'gain': w[2]}
                               for w in trial.info.get('windows', [])],
        'sensor_noise': (f'white Gaussian: {truth.NOISE_FRACTION:g} x each channel rms + '
                         f'{truth.ABS_NOISE} (absolute, channel units); floor '
                         f'{truth.FLOOR_NOISE_FRACTION:g} x its rms'),
        'fs_hz': fs_hz, 'duration_s': rec.n / fs_hz, 'samples': rec.n,
        'topics': {FLOOR_TOPIC: 'accel.linear.x (input, m/s^2), accel.linear.z (m/s^2)',
                   **{CHANNELS[c][0]: f'{CHANNELS[c][1]} = twin {CHANNELS[c][2]} '
                                      f'[{CHANNELS[c][3]}]' for c in rec.channels}},
        'quanta': {k: v for k, v in RIG_QUANTA.items()},
        'sign_convention': 'x fore-and-aft, positive forward; forces of the seat on the body',
    }
    write_rig_bag(path, rec, meta, t_ns=trial.info.get('t_ns') if imperfections else None)
    return path


def _fmt_bytes(n: int) -> str:
    for unit, scale in (('GiB', 2**30), ('MiB', 2**20), ('KiB', 2**10)):
        if n >= scale:
            return f'{n / scale:.1f} {unit}'
    return f'{n} B'


def _fmt_ns(ns: int) -> str:
    sec, frac = divmod(int(ns), 1_000_000_000)
    return f'{sec}.{frac:09d}'


def _fmt_value(v) -> str:
    import json
    text = v if isinstance(v, str) else json.dumps(v)
    return text if len(text) <= 400 else text[:397] + '...'


def _info(args) -> int:
    from seat_twin.bags.io import bag_info
    from seat_twin.cli._common import print_json

    info = bag_info(_bag_path(args), gap_factor=args.gap_factor)
    if args.json:
        print_json(info)
        return 0
    w = 19
    files = info['files']
    lines = [f"{'Files:':{w}s}{files[0]['name'] if files else '-'}"]
    lines += [' ' * w + f['name'] for f in files[1:]]
    lines += [
        f"{'Bag size:':{w}s}{_fmt_bytes(info['bytes'])}",
        f"{'Storage id:':{w}s}{info['storage']}",
        f"{'ROS Distro:':{w}s}{info['ros_distro'] or '-'}",
        f"{'Duration:':{w}s}{info['duration_s']:.9f} s",
        f"{'Start:':{w}s}{info['start_utc']} ({_fmt_ns(info['start_ns'])} s)",
        f"{'End:':{w}s}{info['end_utc']} ({_fmt_ns(info['end_ns'])} s)",
        f"{'Messages:':{w}s}{info['message_count']}",
    ]
    for k, t in enumerate(info['topics']):
        head = 'Topic information:' if k == 0 else ''
        lines.append(f"{head:{w}s}Topic: {t['topic']} | Type: {t['type']} | Count: "
                     f"{t['count']} | Serialization Format: {t['serialization_format']}")
    if not info['topics']:
        lines.append(f"{'Topic information:':{w}s}(none)")
    lines.append('')
    lines.append(f'Sample rate and gaps from header stamps (rate: least-squares fit of stamp on '
                 f'sample index; gap = interval > {args.gap_factor:g} periods):')
    tw = max([len(t['topic']) for t in info['topics']] + [5])
    lines.append(f"  {'topic':{tw}s} {'rate [Hz]':>10s} {'span [s]':>10s} {'gaps':>5s} "
                 f"{'max interval [s]':>16s} {'backwards':>9s} {'repeated':>8s}")
    for t in info['topics']:
        src = '' if t['stamp_source'] == 'header' else '  (no header: log times)'
        if t['count'] < 2:
            lines.append(f"  {t['topic']:{tw}s} {'n/a':>10s} {'n/a':>10s} {'':5s} "
                         f"{'':16s} {'':9s} {'':8s}  ({t['count']} message(s): no interval)")
            continue
        lines.append(f"  {t['topic']:{tw}s} {t['rate_hz']:10.3f} {t['duration_s']:10.3f} "
                     f"{t['gaps']:5d} {t['max_gap_s']:16.4f} {t['backwards']:9d} "
                     f"{t['repeated']:8d}{src}")
        if t['gaps']:
            lines.append(f"  {'':{tw}s} first gap {t['first_gap_at_s']:.3f} s after the "
                         f"first stamp")
    if info['notes']:
        lines.append('')
        lines.append('WARNING:')
        lines += [f'  {n}' for n in info['notes']]
    meta = info['metadata']
    if meta:
        lines.append('')
        lines.append('Custom data (metadata.yaml):')
        lines += [f'  {k}: {_fmt_value(v)}' for k, v in meta.items()]
    print('\n'.join(lines))
    return 0


def _export(args) -> int:
    import numpy as np

    from seat_twin.bags.io import read_many, resample
    from seat_twin.cli._common import print_json

    path = _bag_path(args)
    series = _block_series(path, args.topic, args.field)
    if series is None:
        fields = args.field or ['accel.linear.x']
        series = read_many(path, [(args.topic, f) for f in fields])
    s0 = series[0]
    comments = [f'# {n}' for n in s0.notes]
    summary = {'csv': args.csv, 'bag': path, 'topic': args.topic,
               'fields': [s.field for s in series], 'rows': len(s0), 'fs_hz': s0.fs_hz,
               'notes': list(s0.notes), 'resampled': None}
    if args.resample is not None:
        t_ns, vals, rs = resample(series, args.resample)
        summary.update(rows=int(t_ns.size), fs_hz=rs['fs_out_hz'], resampled=rs)
        note = (f"resampled from {rs['fs_in_hz']:g} Hz to {rs['fs_out_hz']:g} Hz by "
                f"{rs['method']}; no content above {rs['band_limit_hz']:g} Hz")
        comments.append(f'# {note}')
        log.warning('%s %s: %s', path, args.topic, note)
        t0 = int(t_ns[0]) if t_ns.size else 0
        t_s = (t_ns - t0) * 1e-9
    else:
        for s in series:
            for p in s.problems():
                log.warning('%s %s: %s (exported as recorded)', args.topic, s.field, p)
        t_ns, vals, t_s = s0.t_ns, [s.values for s in series], s0.t_s
    header = ','.join(['stamp_ns', 't_s'] + [s.field for s in series])
    with open(args.csv, 'w', encoding='utf-8') as fh:
        for c in comments:
            fh.write(c + '\n')
        fh.write(header + '\n')
        cols = np.column_stack(vals) if len(t_ns) else np.zeros((0, 1))
        for k in range(len(t_ns)):
            row = ','.join(repr(float(v)) for v in cols[k])
            fh.write(f'{int(t_ns[k])},{t_s[k]:.9f},{row}\n')
    if args.json:
        print_json(summary)
    else:
        rate = f", {summary['fs_hz']:.6g} Hz" if summary['fs_hz'] == summary['fs_hz'] else ''
        print(f"wrote {args.csv}: {summary['rows']} rows of {', '.join(summary['fields'])}"
              f"{rate}" + (' (resampled, see the # lines)' if args.resample else ''))
    return 0


BLOCK_TYPE = 'std_msgs/msg/Float64MultiArray'


def _block_series(path, topic, fields):
    """Series of a block topic (``seat_twin.graph.blocks``), or None for another type.

    The graph's block topics (``/twin/block``, ``/excitation/block``; what ``launch --record``
    keeps) carry N samples of named channels per message; ``--field`` names channels
    (default: all of them).
    """
    from seat_twin.bags.io import Series
    from seat_twin.bags.storage import open_bag
    from seat_twin.errors import BagError

    reader, check = open_bag(path)
    try:
        types = {c.msgtype for c in reader.connections if c.topic == topic}
    finally:
        reader.close()
    if types != {BLOCK_TYPE}:
        return None
    from seat_twin.graph.recording import read_blocks

    block = read_blocks(path, topic)
    names = list(fields or block.channels)
    missing = [f for f in names if f not in block.channels]
    if missing:
        raise BagError(f'bag {path!r} block topic {topic!r} has no channel {missing[0]!r}; '
                       f'channels: {list(block.channels)}')
    return [Series(t_ns=block.stamp_ns, values=block.channels[f], topic=topic,
                   msgtype=BLOCK_TYPE, field=f, path=str(path), notes=list(check.notes))
            for f in names]


def _repair(args) -> int:
    from seat_twin.bags.storage import repair_bag
    from seat_twin.cli._common import print_json

    if args.bag and args.path and not args.out:
        args.path, args.out = None, args.path   # 'repair --bag PATH OUT'
    path = _bag_path(args)
    out = args.out or args.out_opt
    if args.out and args.out_opt and args.out != args.out_opt:
        raise ValueError(f'two outputs given: OUT {args.out!r} and --out {args.out_opt!r}')
    if not out:
        raise ValueError('bag repair: no output given: seat-twin bag repair PATH OUT')
    res = repair_bag(path, out)
    if args.json:
        print_json(res)
    else:
        print(f"wrote {res['bag']}: {res['messages']} messages ("
              + ', '.join(f'{t} {n}' for t, n in res['topics'].items()) + ')')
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
