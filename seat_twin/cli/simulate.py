"""``seat-twin simulate``: the twin offline, as fast as possible, on a recorded excitation.

``seat-twin simulate --bag PATH [--topic /floor/accel] [--params FILE] [-p name=value ...]
[--out OUT] [--json]``

A shell over :func:`seat_twin.graph.chain.simulate_series`: the same pieces as the live graph,
in one process and without ROS — the input policy of the ``twin`` node (the one input guard:
NaN samples held, gaps counted, stamps going backwards dropped, restarts reset the stepper),
its sample-rate estimate (:mod:`seat_twin.bags.rate`, the same schedule as live), the
stepper and the ``seat`` node's evaluation (base = excitation, seat = lower body, back = upper
body). The record is read as recorded (not cleaned): the guard decides, as in the graph.
The twin node settings of ``--params`` that matter offline are used as the node uses them:
``nan_policy``, ``sample_rate_hz``, ``gap_factor``, ``restart_s``, ``reset_on_restart``,
``loss_from_stamps``.

The JSON has the keys of ``seat-twin seat --json``: ``SEAT1``, ``SEAT2``, ``SEAT_vdv``,
``base: {aw_wd, aw_wc}``, ``seat: {aw_wd}``, ``back: {aw_wc}``, and those of the twin's input
diagnostics: ``samples_in``, ``samples_integrated``, ``samples_lost`` (numbers), ``fs_hz``,
``fs_source`` (``declared`` | ``estimated``), ``fs_updates``, ``duration_s`` and ``input``
(every counter of the input guard: ``nonfinite``, ``held``, ``skipped``, ``gaps``, ``gap_s``,
``max_gap_s``, ``missing``, ``lost``, ``backwards``, ``restarts``, ``no_rate``, …). A SEAT value
that cannot be computed (no excitation in the band) is ``null`` in JSON and says why on screen.
A record too short for the evaluation (under 2 s) is an error naming the minimum.

``--out OUT`` writes the outputs as a bag (rosbag2, MCAP) with the graph's topic names:
``/excitation`` (AccelStamped, the samples integrated), ``/twin/seat_frame_accel``,
``/twin/lower_body_accel``, ``/twin/upper_body_accel`` (AccelStamped),
``/twin/suspension_travel`` (Vector3Stamped, x = m), ``/twin/seat_pan_force``,
``/twin/backrest_force`` (WrenchStamped, force.x N).
"""
from __future__ import annotations

import logging

from seat_twin.cli._common import add_params_options

log = logging.getLogger('seat_twin.simulate')

DEFAULT_TOPIC = '/floor/accel'
DEFAULT_FIELD = 'accel.linear.x'


def register(subparsers) -> None:
    """Add the ``simulate`` subcommand."""
    p = subparsers.add_parser(
        'simulate', help='run the twin offline on a bag (same code as the graph) and report SEAT',
        description='Run the nonlinear twin offline, as fast as possible, on the floor '
                    'acceleration of a bag, with the twin node\'s input policy and the seat '
                    'node\'s ISO 2631 evaluation. Prints SEAT1, SEAT2, SEAT_vdv and the weighted '
                    'rms (same JSON keys as seat-twin seat).')
    p.add_argument('--bag', required=True, metavar='PATH', help='rosbag2 directory or .mcap')
    p.add_argument('--topic', default=DEFAULT_TOPIC, metavar='TOPIC',
                   help=f'excitation topic (AccelStamped or Imu; default {DEFAULT_TOPIC})')
    p.add_argument('--field', default=DEFAULT_FIELD, metavar='FIELD',
                   help=f'excitation axis (default {DEFAULT_FIELD}, fore-and-aft)')
    add_params_options(p)
    p.add_argument('--nan-policy', default=None, choices=('hold', 'skip'),
                   help='non-finite excitation samples: hold the last value (default, as the '
                        'twin node) or skip them; default: the nan_policy setting of --params, '
                        'else hold')
    p.add_argument('--out', default=None, metavar='OUT', help='write the outputs to this bag')
    p.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    p.set_defaults(func=run, option_for={'record': '--bag', 'params': '--params / -p',
                                         'sample_rate_hz': '--params (sample_rate_hz)'})


#: twin node settings that mean something offline (the rest are logged as not used)
OFFLINE_SETTINGS = ('nan_policy', 'sample_rate_hz', 'gap_factor', 'restart_s',
                    'reset_on_restart', 'loss_from_stamps')


def load_params(args):
    """Twin parameters of ``--params`` / ``-p`` and the offline input policy.

    Returns
    -------
    params : TwinParams
    policy : dict
        Keyword arguments of :func:`seat_twin.graph.chain.simulate_series` from the twin node
        settings (as the node): ``nan_policy`` (``--nan-policy``, else the setting, else
        ``hold``), ``fs_hz`` (``sample_rate_hz`` when > 0, else None: estimated from the
        stamps), ``gap_factor``, ``restart_s``, ``reset_on_restart``, ``loss_from_stamps``.
    """
    from seat_twin.cli._common import report_unused_settings, twin_parameters_from_args

    loaded = twin_parameters_from_args(args)
    report_unused_settings(loaded, OFFLINE_SETTINGS)
    st = loaded.settings
    fs = st.get('sample_rate_hz') or None
    policy = {'nan_policy': args.nan_policy or st.get('nan_policy', 'hold'),
              'fs_hz': float(fs) if fs else None}
    for name in ('gap_factor', 'restart_s'):
        if name in st:
            policy[name] = float(st[name])
    for name in ('reset_on_restart', 'loss_from_stamps'):
        if name in st:
            policy[name] = bool(st[name])
    return loaded.params, policy


def _ratio(value: float, base: float, what: str) -> str:
    """Format a SEAT value for the screen, or say why there is none (never a bare nan)."""
    import math

    if math.isfinite(value):
        return f'{value:.4f}'
    if base == 0.0:
        return f'undefined (the floor {what} is 0: no excitation in the band)'
    return 'undefined'


def run(args) -> int:
    """Simulate and print the SEAT summary; exit code 0."""
    import time

    from seat_twin.bags.io import read_series
    from seat_twin.cli._common import print_json
    from seat_twin.graph.chain import simulate_series

    params, policy = load_params(args)
    series = read_series(args.bag, args.topic, args.field)
    t0 = time.perf_counter()
    twin_run = simulate_series(params, series.t_ns, series.values,
                               what=f'{args.bag}: topic {args.topic!r}', **policy)
    elapsed = time.perf_counter() - t0
    g = twin_run.counters
    info = twin_run.input_summary()
    n = info['samples_integrated']
    log.info('simulated %d samples (%.1f s of data at %.9g Hz, %s) in %.3f s; guard: %s', n,
             info['duration_s'], twin_run.fs_hz, twin_run.fs_source, elapsed, g.as_dict())
    if args.out:
        twin_run.write_bag(args.out, {'producer': 'seat-twin simulate',
                                      'source_bag': str(args.bag)})
    out = {**twin_run.seat_summary(), **info}
    if args.json:
        print_json(out)
        return 0
    print(f'twin offline: {n} samples integrated of {g.samples_in} received, '
          f'{info["duration_s"]:.3f} s at {twin_run.fs_hz:.9g} Hz ({twin_run.fs_source}'
          f'{", refined %d times" % info["fs_updates"] if info["fs_updates"] else ""}), '
          f'{elapsed:.2f} s of CPU, suspension.stiffness {params.suspension_stiffness:g} N/m')
    print(f'  input: {g.nonfinite} non-finite ({policy["nan_policy"]}), {g.gaps} gaps '
          f'({g.gap_s:.3f} s, {g.missing} samples missing), {g.backwards} backwards, '
          f'{g.restarts} restarts, {g.lost} lost')
    print(f'  SEAT1    {_ratio(out["SEAT1"], out["base"]["aw_wd"], "a_wd")}   (a_wd seat '
          f'{out["seat"]["aw_wd"]:.4g} / base {out["base"]["aw_wd"]:.4g} m/s^2)')
    print(f'  SEAT2    {_ratio(out["SEAT2"], out["base"]["aw_wc"], "a_wc")}   (a_wc back '
          f'{out["back"]["aw_wc"]:.4g}, base {out["base"]["aw_wc"]:.4g} m/s^2)')
    print(f'  SEAT_vdv {_ratio(out["SEAT_vdv"], out["base"]["aw_wd"], "a_wd")}')
    if args.out:
        print(f'  outputs written to {args.out}')
    return 0
