"""``seat-twin design``: the Ks–Cs design diagram of §5.2 (Fig. 12) from the linear model.

Thin shell over :mod:`seat_twin.design`: parses options, evaluates the grid and the requested
designs, prints a summary (or one JSON object with ``--json``) and draws ``--plot``.
``seat-twin design optimise`` (:mod:`seat_twin.cli.design_optimise`) searches the nonlinear
Pareto front. Lengths (``--stroke``) take a unit: ``20mm``, ``2cm``, ``0.02m`` (bare = m).
"""
from __future__ import annotations

import logging

from seat_twin.cli._common import add_params_options, params_from_args

log = logging.getLogger('seat_twin.design')


def _design_point(text: str, option: str = '--evaluate') -> tuple[float, float]:
    from seat_twin.errors import ParameterError

    parts = text.split(':')
    try:
        ks, cs = (float(v) for v in parts)
    except ValueError:
        raise ParameterError(f'{option}: expected KS:CS in N/m and N.s/m, got {text!r}') from None
    if not (ks >= 0 and cs >= 0) or ks != ks or cs != cs or abs(ks) == float('inf') \
            or abs(cs) == float('inf'):
        raise ParameterError(f'{option}: stiffness and damping must be finite and >= 0, '
                             f'got {text!r}')
    return ks, cs


def register(subparsers) -> None:
    """Add the ``design`` command (and its ``optimise`` subcommand)."""
    p = subparsers.add_parser(
        'design', help='§5.2 Ks–Cs design diagram: feasible region, binding constraints, '
                       'proposed design',
        description='Evaluate the four constraints of §5.2 (lower/upper-body transmissibility '
                    '< 1, travel amplitude < stroke, backrest force amplitude < force-max) for '
                    'every posture on a Ks x Cs grid at a stationary sinusoid, and propose a '
                    'design. Linear model (no friction, no end stops), as in the paper.')
    p.add_argument('--freq', type=float, default=1.6, metavar='HZ',
                   help='frequency of the sinusoid [Hz] (default 1.6, §5.1)')
    p.add_argument('--accel-rms', type=float, default=1.1, metavar='M_S2',
                   help='rms floor acceleration [m/s^2]; amplitude = sqrt(2) x rms (default '
                        '1.1, Table 1 at 10 km/h)')
    p.add_argument('--stroke', default='20mm', metavar='LENGTH',
                   help='suspension stroke each side, limit of constraint 3: a length with a '
                        'unit (20mm, 2cm, 0.02m; a bare number is metres), 1-200 mm (default '
                        '20mm, the paper\'s ±20 mm; suspension.stroke of --params/-p is not '
                        'used here)')
    p.add_argument('--force-max', type=float, default=100.0, metavar='N',
                   help='backrest force limit [N] of constraint 4 (default 100)')
    p.add_argument('--ks', default='500:20000:100', metavar='START:STOP:STEP',
                   help='stiffness grid [N/m] (default 500:20000:100)')
    p.add_argument('--cs', default='0:3000:25', metavar='START:STOP:STEP',
                   help='damping grid [N.s/m] (default 0:3000:25)')
    p.add_argument('--postures', default='off,lumbar,whole', metavar='LIST',
                   help='backrest postures, comma-separated (default off,lumbar,whole)')
    p.add_argument('--seat1-posture', default='off', metavar='P',
                   help='posture whose |T1| at --freq predicts SEAT1 (default off)')
    p.add_argument('--evaluate', action='append', default=[], metavar='KS:CS',
                   help='evaluate a design exactly, e.g. --evaluate 10000:600 (repeatable)')
    p.add_argument('--plot', metavar='PNG', help='write the design diagram to this image')
    p.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    add_params_options(p)
    sub = p.add_subparsers(dest='design_command', metavar='[optimise]', required=False,
                           help='optional: "optimise" searches the nonlinear Pareto front '
                                '(seat-twin design optimise --help); without it, the §5.2 '
                                'diagram')
    from seat_twin.cli import design_optimise

    design_optimise.register(sub)
    p.set_defaults(func=run, option_for={
        'freq_hz': '--freq', 'accel_rms': '--accel-rms', 'stroke_m': '--stroke',
        'stroke': '--stroke',
        'force_max_n': '--force-max', 'ks': '--ks', 'cs': '--cs', 'grid': '--ks/--cs',
        'postures': '--postures', 'design': '--evaluate'})


def run(args) -> int:
    """Run ``seat-twin design`` (the §5.2 diagram)."""
    from seat_twin.cli._common import print_json
    from seat_twin.design.constraints import DesignConditions
    from seat_twin.design.diagram import (
        design_diagram,
        diagram_report,
        evaluate_design,
        parse_range,
    )
    from seat_twin.errors import ParameterError
    from seat_twin.model.params import BACKREST_POSTURES

    params = params_from_args(args)
    postures = tuple(s.strip() for s in args.postures.split(',') if s.strip())
    from seat_twin.design.units import parse_stroke

    cond = DesignConditions(freq_hz=args.freq, accel_rms=args.accel_rms,
                            stroke_m=parse_stroke(args.stroke, 'stroke'),
                            force_max_n=args.force_max, postures=postures)
    if args.seat1_posture not in BACKREST_POSTURES:
        raise ParameterError(f'--seat1-posture: must be one of {list(BACKREST_POSTURES)}, got '
                             f'{args.seat1_posture!r}')
    ks = parse_range(args.ks, 'ks')
    cs = parse_range(args.cs, 'cs')
    points = [_design_point(t) for t in args.evaluate]
    log.info('evaluating %d x %d grid, %d postures', ks.size, cs.size, len(postures))
    diag = design_diagram(params, ks, cs, cond, seat1_posture=args.seat1_posture)
    evaluated = [evaluate_design(params, k, c, cond, seat1_posture=args.seat1_posture)
                 for k, c in points]
    report = diagram_report(diag, evaluated)
    if args.plot:
        from seat_twin.design.plot import plot_design_diagram
        out = plot_design_diagram(diag, args.plot, evaluated)
        report['plot'] = str(out)
        log.info('wrote %s', out)
    if args.json:
        print_json(report)
    else:
        _print_summary(report)
    return 0


def _fmt_design(d: dict) -> str:
    worst = d['worst_normalised_margin']
    return (f"Ks = {d['ks']:g} N/m, Cs = {d['cs']:g} N.s/m: worst normalised margin "
            f"{worst:+.3f}, predicted SEAT1 {d['predicted_SEAT1']:.3f}"
            + (' (on the grid border: the optimum may lie outside the searched range)'
               if d.get('on_grid_border') else ''))


def _print_summary(r: dict) -> None:
    c = r['conditions']
    print(f"design diagram at {c['freq_hz']:g} Hz, {c['accel_rms']:g} m/s^2 rms "
          f"(amplitude {c['accel_amplitude']:.3f} m/s^2), stroke ±{1000 * c['stroke_m']:g} mm, "
          f"backrest force < {c['force_max_n']:g} N, postures {','.join(c['postures'])}")
    print(f"feasible fraction: {r['feasible_fraction']:.4f} ({r['feasible_cells']} cells of "
          f"{r['grid']['ks'][2]} x {r['grid']['cs'][2]})")
    if r['proposed']:
        print('proposed (largest worst-case margin): ' + _fmt_design(r['proposed']))
        print('proposed (lowest predicted SEAT1):    ' + _fmt_design(r['proposed_min_SEAT1']))
    else:
        print('no feasible design on the grid')
        if r['closest_to_feasible']:
            print('closest to feasible: ' + _fmt_design(r['closest_to_feasible']))
    if r['binding']:
        print('binding constraints (boundary of the feasible region):')
        for b in r['binding']:
            letter = f" = paper's line {b['paper_line']}" if b['paper_line'] else ''
            print(f"  ({b['constraint']}) {b['posture']}: {b['edge_cells']} edge crossings{letter}")
    for e in r['evaluated']:
        state = 'feasible' if e['feasible'] else 'VIOLATES ' + ', '.join(
            f"({v['constraint']}) {v['posture']} {v['value']:.4g} >= {v['limit']:g}"
            for v in e['violations'])
        print(f"evaluated Ks = {e['ks']:g}, Cs = {e['cs']:g}: {state}; worst normalised margin "
              f"{e['worst_normalised_margin']:+.3f}")
    if r.get('plot'):
        print(f"diagram: {r['plot']}")
