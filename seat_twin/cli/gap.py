"""``seat-twin gap``: sim-to-real gap diagnosis of a rig bag, and its validation.

``seat-twin gap --bag PATH [--params FILE] [-p NAME=VALUE] [--holdout 0.3] [--topic-map twin]
[--map CH=TOPIC] [--thresholds FILE] [--max-effects 3] [--report DIR] [--json] [--threads N]``
    where the twin disagrees with the rig, which unmodelled effects explain it (attributed
    one after the other), how far the held-out gap shrinks. Summary on stdout (on stderr
    with ``--json``, which prints one JSON object on stdout). Thin shell over
    :func:`seat_twin.gap.diagnose.diagnose`.

``seat-twin gap validate --trials N --seed S [--effects 1|2] [--randomise SIGMA]
[--mass-uncertainty F] [--out-of-library] [--workers N | --scheduler ADDRESS] [--json]``
    synthetic rig bags with withheld effects (:mod:`seat_twin.gap.truth`), scored.
    ``--calibrate --out FILE`` runs drift-only null trials instead and writes the decision
    thresholds there; ``--replace-shipped`` (with at least 30 trials per σ) replaces the
    package's own file.
"""
from __future__ import annotations

import sys

from seat_twin.campaign import DEFAULT_WORKERS
from seat_twin.cli._common import add_params_options, params_from_args

#: core quantity -> command-line option (for error messages)
OPTION_FOR = {'holdout': '--holdout', 'thresholds': '--thresholds', 'map': '--map',
              'topic_map': '--topic-map', 'max_effects': '--max-effects',
              'workers': '--workers', 'threads': '--threads'}


def register(subparsers) -> None:
    """Add the ``gap`` subcommand (and ``gap validate``)."""
    p = subparsers.add_parser(
        'gap', help='sim-to-real gap diagnosis of a rig bag (where, which effects, how far)',
        description='Diagnose the gap between a rig recording and the twin: gap per channel, '
                    'band, time segment, excitation level and sub-system; a library of named '
                    'unmodelled effects fitted on the training part, ranked on the held-out '
                    'part and attributed one after the other; the held-out gap before/after. '
                    'Rig topics: /rig/floor_accel (required), /rig/seat_frame_accel, '
                    '/rig/seat_accel, /rig/backrest_accel, /rig/suspension_travel, '
                    '/rig/seat_pan_force, /rig/backrest_force; bags of "seat-twin simulate '
                    '--out" with --topic-map twin.')
    p.add_argument('--bag', metavar='PATH', help='rig bag (rosbag2 directory, .mcap)')
    add_params_options(p)   # the nominal twin: --params FILE, -p NAME=VALUE
    p.add_argument('--holdout', type=float, default=0.3, metavar='FRACTION',
                   help='fraction at the end of the record kept for scoring (default 0.3)')
    p.add_argument('--topic-map', default='rig', metavar='PRESET',
                   help='where the channels are read from: "rig" (/rig/..., default) or '
                        '"twin" (/excitation and /twin/... as written by seat-twin simulate '
                        '--out)')
    p.add_argument('--map', action='append', default=[], metavar='CHANNEL=TOPIC[#FIELD]',
                   help='read one channel (floor, floor_z, seat_frame_accel, seat_accel, '
                        'backrest_accel, travel, seat_pan_force, backrest_force) from another '
                        'topic; repeatable')
    p.add_argument('--thresholds', metavar='FILE', default=None,
                   help='decision thresholds (JSON of gap validate --calibrate --out); '
                        'default: the shipped seat_twin/gap/data/thresholds.json')
    p.add_argument('--max-effects', type=int, default=3, metavar='N',
                   help='attribute at most N effects one after the other (default 3)')
    p.add_argument('--report', metavar='DIR', default=None,
                   help='write figures, summary.txt and diagnosis.json there')
    p.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    p.add_argument('--no-recalibrate', action='store_true',
                   help='do not re-calibrate the nuisance set (suspension/body stiffness and '
                        'damping) before testing the effects')
    p.add_argument('--threads', type=int, default=DEFAULT_WORKERS, metavar='N',
                   help='fit and score the candidates on N threads (default: the cores, '
                        f'{DEFAULT_WORKERS} here); the answer does not depend on it')
    p.add_argument('--no-progress', action='store_true', help='no progress bar')
    p.set_defaults(func=run, option_for=OPTION_FOR)
    sub = p.add_subparsers(dest='gap_command', metavar='{validate}')
    v = sub.add_parser('validate', help='check the diagnosis on synthetic bags with '
                                        'withheld effects',
                       description='Generate rig bags from a truth model with random effects '
                                   '(or none in about a fifth of the trials) at random '
                                   'strength, on random windows of the bundled floor '
                                   'recordings, with drift of the rig parameters, sensor noise '
                                   'and acquisition faults; diagnose each from the bag and the '
                                   'nominal parameters only; score.')
    v.add_argument('--trials', type=int, default=50, metavar='N')
    v.add_argument('--seed', type=int, default=0, metavar='S')
    v.add_argument('--duration', type=float, default=90.0, metavar='SECONDS',
                   help='record length per trial (default 90 s)')
    v.add_argument('--p-none', type=float, default=0.2, metavar='P',
                   help='probability of a drift-only trial (default 0.2; 1 = drift only)')
    v.add_argument('--effects', type=int, default=1, choices=(1, 2), metavar='K',
                   help='library effects per effect trial: 1 (default) or 2')
    v.add_argument('--randomise', type=float, nargs='+', default=None, metavar='SIGMA',
                   help="σ of the log-normal draw of the rig's stiffness/damping around the "
                        'nominal (default 0.1; with --calibrate several, default 0.1 0.2)')
    v.add_argument('--mass-uncertainty', type=float, default=None, metavar='FRACTION',
                   help="the rig's masses drawn within ± this fraction of the configured ones "
                        '(default 0; with --calibrate 0.05)')
    v.add_argument('--out-of-library', action='store_true',
                   help='every trial carries one effect family outside the library (dead '
                        'band, hardening spring, stiction, intermittent backrest contact, '
                        'saturating damper)')
    v.add_argument('--workers', type=int, default=2, metavar='N',
                   help='local Dask cluster of N worker processes (default 2; 0 = serial in '
                        'this process)')
    v.add_argument('--scheduler', metavar='ADDRESS', default=None,
                   help='use an existing Dask scheduler (e.g. tcp://10.0.0.5:8786) instead')
    v.add_argument('--no-recalibrate', action='store_true',
                   help='diagnose without re-calibrating the nuisance set')
    v.add_argument('--thresholds', metavar='FILE', default=None,
                   help='thresholds the diagnoser uses (default: the shipped file)')
    v.add_argument('--calibrate', action='store_true',
                   help='run drift-only null trials and write the decision thresholds to '
                        '--out')
    v.add_argument('--out', metavar='FILE', default=None,
                   help='with --calibrate: the thresholds file to write')
    v.add_argument('--replace-shipped', action='store_true',
                   help='with --calibrate: replace the shipped seat_twin/gap/data/'
                        'thresholds.json (needs --trials >= 30)')
    v.add_argument('--results', metavar='FILE', default=None,
                   help='write every trial as JSON lines there')
    v.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    v.add_argument('--no-progress', action='store_true', help='no progress bar')
    v.set_defaults(func=run_validate, option_for=OPTION_FOR)


def _map_overrides(items: list[str]) -> dict[str, str]:
    from seat_twin.errors import ParameterError

    out = {}
    for item in items:
        ch, sep, topic = item.partition('=')
        if not sep or not ch or not topic:
            raise ParameterError(f'--map {item!r}: expected CHANNEL=TOPIC (e.g. '
                                 f'seat_accel=/imu/seat)')
        out[ch.strip()] = topic.strip()
    return out


def run(args) -> int:
    """Diagnose one rig bag."""
    from seat_twin.cli._common import print_json
    from seat_twin.errors import ParameterError
    from seat_twin.gap.diagnose import diagnose, load_thresholds
    from seat_twin.gap.report import summary, write_report
    from seat_twin.gap.rig import load_rig_bag, topic_map

    if not args.bag:
        raise ParameterError('seat-twin gap needs --bag PATH (a rig bag), or the sub-command '
                             '"validate"')
    nominal = params_from_args(args)
    topics = topic_map(args.topic_map, _map_overrides(args.map))
    thr = load_thresholds(not args.no_recalibrate, args.thresholds)
    record = load_rig_bag(args.bag, topics)
    d = diagnose(record, nominal, holdout=args.holdout, progress=not args.no_progress,
                 recalibrate=not args.no_recalibrate, thresholds=thr,
                 max_effects=args.max_effects, threads=args.threads)
    text = summary(d)
    if args.report:
        files = write_report(d, record, args.report)
        text += '\nreport: ' + ', '.join(str(f) for f in files)
    if args.json:
        print(text, file=sys.stderr)
        print_json(d.to_json())
    else:
        print(text)
    return 0


def _pct(x: float) -> str:
    return 'n/a (no such trial)' if x != x else f'{x:.1%}'


def _rate_text(s: dict, key: str) -> str:
    """Format a campaign rate with its count and 95 % interval (28/30 -> 78.7 %-98.2 %)."""
    x = s[key]
    if x != x:
        return _pct(x)
    k, n = s['counts'][key]
    lo, hi = s['intervals_95'][key]
    return f'{x:.1%} ({k}/{n}; 95 % interval {lo:.1%}-{hi:.1%})'


def _validation_text(s: dict) -> str:
    from seat_twin.gap.validate import VERDICT_COLUMNS

    L = [f"gap validate: {s['trials']} trials (seed {s['seed']}, {s['duration_s']:.0f} s each; "
         f"{s['single_trials']} with one effect, {s['double_trials']} with two, "
         f"{s['null_trials']} drift only, {s['ool_trials']} out of library; rig stiffness/"
         f"damping randomised sigma {s['randomise']}, masses +-{s['mass_uncertainty']:.0%}, "
         f"re-calibration {'on' if s['recalibrate'] else 'off'}; thresholds "
         f"{s['thresholds_file']})"]
    if s['single_trials']:
        L.append(f"  single effect: culprit {_rate_text(s, 'culprit_accuracy')} "
                 f"(target >= 95 %), set (nothing extra) "
                 f"{_rate_text(s, 'single_set_accuracy')}")
    if s['double_trials']:
        L.append(f"  two effects: set accuracy {_rate_text(s, 'set_accuracy')} "
                 f"(target >= 80 %), first culprit "
                 f"{_rate_text(s, 'first_culprit_accuracy')} (target >= 90 %)")
    if s['null_trials']:
        L.append(f"  drift only: false alarms {_rate_text(s, 'false_alarm_rate')} (target "
                 f"<= 5 % at sigma 0.1, <= 10 % at 0.2); unexplained "
                 f"{_rate_text(s, 'none_unexplained_rate')}")
    if s['ool_trials']:
        L.append(f"  out of library: unexplained or flagged partial "
                 f"{_rate_text(s, 'ool_flagged_rate')} (target >= 80 %), unexplained "
                 f"{_rate_text(s, 'ool_unexplained_rate')}")
    if s['single_trials'] + s['double_trials']:
        L.append(f"  caveats (effect trials): right set flagged partial "
                 f"{_rate_text(s, 'right_set_partial_rate')}; wrong set flagged partial or "
                 f"unexplained {_rate_text(s, 'wrong_set_flagged_rate')}; true effects "
                 f"left unnamed that were listed as blind spots "
                 f"{_rate_text(s, 'unnamed_blind_spot_rate')}; effects credited by the "
                 f"mass test that are true effects {_rate_text(s, 'mass_credit_right_rate')}")
        L.append(f"  median held-out gap reduction (effect trials) "
                 f"{_pct(s['median_heldout_reduction'])} (target >= 80 %)")
    L.append(f"  median diagnosis time {s['median_diagnose_s']:.1f} s (max "
             f"{s['max_diagnose_s']:.1f} s)")
    if s['confusion']:
        L += ['', '  confusion of the first culprit (rows truth, columns verdict):']
        cols = [c for c in VERDICT_COLUMNS if any(c in r for r in s['confusion'].values())]
        L.append('  ' + ' ' * 18 + ' '.join(f'{c[:8]:>8s}' for c in cols))
        for t, row in s['confusion'].items():
            L.append(f'  {t:18s}' + ' '.join(f'{row.get(c, 0):8d}' for c in cols))
    if s['misses']:
        L.append('  misses: ' + '; '.join(
            f"#{m['index']} {'+'.join(m['truth_effects']) or m['truth']} -> {m['verdict']} "
            f"{'+'.join(m['culprits'])}{' (partial)' if m['partial'] else ''}"
            for m in s['misses']))
    return '\n'.join(L)


def run_validate(args) -> int:
    """Validate (or calibrate) the diagnosis on synthetic trials."""
    import json

    from seat_twin.cli._common import print_json
    from seat_twin.errors import ParameterError
    from seat_twin.gap.diagnose import THRESHOLDS_FILE, store_thresholds
    from seat_twin.gap.validate import MIN_SHIPPED_TRIALS, calibrate, validate
    from seat_twin.jsonio import dumps

    if args.trials < 1:
        raise ParameterError(f'--trials must be >= 1, got {args.trials}')
    if args.workers < 0:
        raise ParameterError(f'--workers must be >= 0, got {args.workers}')
    if args.calibrate:
        if args.out and args.replace_shipped:
            raise ParameterError('--calibrate: give either --out FILE or --replace-shipped, '
                                 'not both')
        if not args.out and not args.replace_shipped:
            raise ParameterError('--calibrate needs --out FILE (where to write the '
                                 'thresholds); the shipped file is replaced only with '
                                 '--replace-shipped')
        if args.replace_shipped and args.trials < MIN_SHIPPED_TRIALS:
            raise ParameterError(f'--replace-shipped needs --trials >= {MIN_SHIPPED_TRIALS} '
                                 f'per sigma (got {args.trials}): thresholds from fewer null '
                                 f'trials are too uncertain to ship; write them elsewhere '
                                 f'with --out FILE')
        out = THRESHOLDS_FILE if args.replace_shipped else args.out
        r = calibrate(args.trials, args.seed, duration_s=args.duration,
                      randomise=tuple(args.randomise or (0.1, 0.2)),
                      mass_uncertainty=(0.05 if args.mass_uncertainty is None
                                        else args.mass_uncertainty),
                      workers=args.workers, scheduler=args.scheduler,
                      progress=not args.no_progress, recalibrate=not args.no_recalibrate)
        store_thresholds(r['thresholds'], not args.no_recalibrate, out)
        text = f'thresholds written to {out}:\n' + json.dumps(r['thresholds'], indent=1)
        res = r['results']
        obj = {**r['thresholds'], 'file': str(out)}
    else:
        if args.out or args.replace_shipped:
            raise ParameterError('--out and --replace-shipped belong to --calibrate')
        if args.randomise and len(args.randomise) > 1:
            raise ParameterError('--randomise takes one sigma for a validation (several only '
                                 'with --calibrate)')
        s = validate(args.trials, args.seed, duration_s=args.duration, p_none=args.p_none,
                     n_effects=args.effects,
                     randomise=args.randomise[0] if args.randomise else 0.1,
                     mass_uncertainty=args.mass_uncertainty or 0.0,
                     out_of_library=args.out_of_library, workers=args.workers,
                     scheduler=args.scheduler, progress=not args.no_progress,
                     thresholds_file=args.thresholds, recalibrate=not args.no_recalibrate)
        text = _validation_text(s)
        res = s['results']
        obj = {k: v for k, v in s.items() if k != 'results'}
    if args.results:
        with open(args.results, 'w') as fh:
            for r in res:
                fh.write(dumps(r) + '\n')
    if args.json:
        print(text, file=sys.stderr)
        print_json(obj)
    else:
        print(text)
    return 0
