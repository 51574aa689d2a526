"""``seat-twin monitor``: live terminal view of a running graph, for shaker tests.

``seat-twin monitor [--period S] [--duration S] [--once] [--json]``

Follows ``/diagnostics`` (the ``seat``, ``twin`` and ``constraints`` nodes publish everything
there) and redraws a text view every ``--period`` seconds: SEAT1 / SEAT2 / SEAT_vdv of the twin
and of the rig side by side, overall aw and running rms, VDV, the A(8) projection against
directive 2002/44/EC (action value 0.5, limit value 1.15 m/s^2), the twin's input counters and
parameters, each §5.2 constraint with its verdict, and the end-stop hits.

The first lines say whether the graph is alive (:func:`liveness`): ``running``, ``STALE`` (the
input stopped: no sample for ``--stale`` s, or the twin says so), ``ended`` (the end of the bag,
or no node has answered for ``--ended-after`` s: the graph stopped) or ``waiting``; the input
topic, its data age and the samples received / integrated / evaluated / lost; and the age of
every node's heartbeat (``node: <name>`` status, 1 s), ``NOT RESPONDING`` after ``--hung`` s.

``--once`` prints one view as soon as a ``seat`` status arrived (waiting at most ``--duration``,
default 10 s; exit status 1 if nothing came); ``--duration S`` stops after S seconds;
``--json`` prints the collected statuses as one JSON object instead of the text view (with the
liveness under ``"liveness"``). ``--namespace NAME`` follows a graph started with
``launch --namespace NAME``.
"""
from __future__ import annotations

import math
import sys
import time


def register(subparsers) -> None:
    """Add the ``monitor`` subcommand."""
    p = subparsers.add_parser(
        'monitor', help='live terminal view of a running graph (SEAT, aw, VDV, A(8), constraints)',
        description='Live view of the twin graph from /diagnostics: SEAT of twin and rig, aw, '
                    'VDV, A(8) projection vs directive 2002/44/EC, constraint status, end-stop '
                    'hits.')
    p.add_argument('--period', type=float, default=1.0, metavar='S', help='refresh period (s)')
    p.add_argument('--duration', type=float, default=None, metavar='S',
                   help='stop after S seconds (with --once: wait at most S s, default 10)')
    p.add_argument('--once', action='store_true', help='print one view and exit')
    p.add_argument('--json', action='store_true', help='print the statuses as JSON')
    p.add_argument('--namespace', default=None, metavar='NAME',
                   help='graph started with seat-twin launch --namespace NAME')
    p.add_argument('--stale', type=float, default=1.0, metavar='S',
                   help='input STALE after S s without a new sample (default 1)')
    p.add_argument('--hung', type=float, default=5.0, metavar='S',
                   help='a node is NOT RESPONDING after S s without a heartbeat (default 5)')
    p.add_argument('--ended-after', type=float, default=3.0, metavar='S',
                   help='the graph has ended when no node answered for S s (default 3)')
    p.set_defaults(func=run)


def _f(vals: dict, key: str) -> float:
    try:
        return float(vals[key])
    except (KeyError, TypeError, ValueError):
        return math.nan


def _num(x: float, fmt: str = '.4f') -> str:
    return '   -   ' if not math.isfinite(x) else format(x, fmt)


def directive_verdict(a8: float) -> str:
    """Text verdict of an A(8) value against directive 2002/44/EC."""
    from seat_twin.iso2631.exposure import A8_ACTION_M_S2, A8_LIMIT_M_S2

    if not math.isfinite(a8):
        return '-'
    if a8 >= A8_LIMIT_M_S2:
        return f'ABOVE LIMIT {A8_LIMIT_M_S2}'
    if a8 >= A8_ACTION_M_S2:
        return f'above action {A8_ACTION_M_S2}'
    return f'below action {A8_ACTION_M_S2}'


def exposure_text(vals: dict) -> str:
    """Describe the exposure behind A(8) for people: ``'T = 36 s (the data so far)'``."""
    from seat_twin.iso2631.evaluator import duration_text

    t = _f(vals, 'exposure_s')
    if not math.isfinite(t):
        return 'T unknown'
    src = vals.get('exposure_source', '')
    how = 'configured' if src == 'stated' else 'the data so far'
    return f'T = {duration_text(t)} ({how})'


def _seat_axes_lines(source: str, v: dict) -> list[str]:
    """Per-axis seat values, a_v and A(8) with its axis and exposure (health, ISO 2631-1 7.2.3)."""
    rules = {'x': ('Wd', 1.4), 'y': ('Wd', 1.4), 'z': ('Wk', 1.0)}
    cells = []
    for a, (w, k) in rules.items():
        aw = _f(v, f'seat/{a}/aw')
        if not math.isfinite(aw) and f'seat/{a}/aw' not in v:
            continue
        cells.append(f'{a} ({w}, k {k:g}) aw {_num(aw, ".3f")} MTVV '
                     f'{_num(_f(v, f"seat/{a}/mtvv"), ".3f")} m/s^2, VDV '
                     f'{_num(_f(v, f"seat/{a}/vdv"), ".3f")} m/s^1.75')
    if not cells:
        return []
    a8 = _f(v, 'a8')
    axis = v.get('a8_axis') or '?'
    return [f'  {source} seat axes: ' + ' | '.join(cells),
            f'  {source} a_v {_num(_f(v, "av"), ".3f")} m/s^2; A(8) {_num(a8, ".3f")} m/s^2 '
            f'(axis {axis}, {exposure_text(v)}): {directive_verdict(a8)}']


def liveness(statuses: dict[str, dict], ages: dict[str, float], done: bool | None = None,
             input_age_s: float | None = None, stale_s: float = 1.0, hung_s: float = 5.0,
             ended_after_s: float = 3.0) -> dict:
    """Say whether the graph runs, from the statuses and how old they are.

    Parameters
    ----------
    statuses : dict
        Status name -> key/value strings (as :func:`render` takes them).
    ages : dict
        Status name -> seconds since it last arrived.
    done : bool or None
        The latched ``excitation/done`` (True: the bag was replayed to its end).
    input_age_s : float or None
        Seconds since the twin's ``samples_in`` last grew, seen by the monitor (used when the
        twin does not report ``data_age_s``).
    stale_s, hung_s, ended_after_s : float
        Thresholds [s]: input stale, node not responding, graph ended.

    Returns
    -------
    dict
        ``state`` (``waiting`` | ``running`` | ``STALE`` | ``ended``), ``input`` (topic,
        state, data age [s], samples), ``nodes`` (name -> heartbeat age [s], executor,
        responding).
    """
    beats = {n[len('node: '):]: a for n, a in ages.items() if n.startswith('node: ')}
    nodes = {n: {'heartbeat_age_s': round(a, 3), 'responding': a <= hung_s,
                 'executor': statuses.get(f'node: {n}', {}).get('executor')}
             for n, a in sorted(beats.items())}
    twin = statuses.get('twin: input', {})
    seat = statuses.get('seat: twin', {})
    n = lambda v: int(_f(twin, v)) if math.isfinite(_f(twin, v)) else None  # noqa: E731
    age = _f(twin, 'data_age_s')
    if math.isfinite(age):
        age += ages.get('twin: input', 0.0)   # the twin's figure, aged since it was sent
    elif input_age_s is not None:
        age = input_age_s
    twin_state = twin.get('input_state')
    inp = {'topic': twin.get('input_topic'), 'state': twin_state,
           'data_age_s': round(age, 3) if math.isfinite(age) else None,
           'samples_in': n('samples_in'),
           'samples_integrated': n('samples_integrated') if 'samples_integrated' in twin
           else n('samples_out'),
           'samples_evaluated': int(_f(seat, 'samples')) if math.isfinite(_f(seat, 'samples'))
           else None, 'samples_lost': n('samples_lost')}
    if not ages:
        state = 'waiting'
    elif (beats and min(beats.values()) > ended_after_s) or (
            not beats and min(ages.values()) > ended_after_s):
        state = 'ended'
    elif done is True or twin_state == 'ended':
        state = 'ended'
    elif twin_state in ('stale', 'dead') or (twin and math.isfinite(age) and age > stale_s
                                             and (inp['samples_in'] or 0) > 0):
        state = 'STALE'
    elif not twin or not (inp['samples_in'] or 0):
        state = 'waiting'
    else:
        state = 'running'
    return {'state': state, 'input': inp, 'nodes': nodes}


def render_liveness(live: dict) -> list[str]:
    """Return the text lines of :func:`liveness`."""
    inp = live['input']
    age = inp['data_age_s']
    parts = [f'graph: {live["state"]}']
    if inp['topic'] or inp['samples_in'] is not None:
        parts.append(f'input {inp["topic"] or "(twin)"} {inp["state"] or ""}'.rstrip()
                     + (f', data age {age:.2f} s' if age is not None else ''))
        parts.append(f'samples {inp["samples_in"]} in, {inp["samples_integrated"]} integrated, '
                     f'{inp["samples_evaluated"]} evaluated'
                     + (f', {inp["samples_lost"]} lost' if inp['samples_lost'] is not None
                        else ''))
    lines = ['   '.join(parts)]
    if live['nodes']:
        lines.append('nodes: ' + '  '.join(
            f'{name} {v["heartbeat_age_s"]:.1f} s'
            + (f' ({v["executor"]})' if v['executor'] else '')
            + ('' if v['responding'] else ' NOT RESPONDING')
            for name, v in live['nodes'].items()))
    return lines


def render(statuses: dict[str, dict], levels: dict[str, int] | None = None,
           messages: dict[str, str] | None = None, title: str = 'seat_twin monitor',
           live: dict | None = None) -> str:
    """Return the text view of the latest statuses (name -> {key: value strings}).

    ``live`` (the result of :func:`liveness`) is shown first when given.
    """
    levels = levels or {}
    messages = messages or {}
    out = [f'{title}   {time.strftime("%H:%M:%S")}']
    if live is not None:
        out += render_liveness(live)
    sources = sorted(n[len('seat: '):] for n in statuses if n.startswith('seat: '))
    out.append('')
    out.append(f'{"source":<8}{"samples":>9}{"SEAT1":>9}{"SEAT2":>9}{"SEAT_vdv":>9}'
               f'{"aw seat":>9}{"aw base":>9}{"rms seat":>9}{"VDV seat":>9}{"A(8)":>8}  '
               'directive 2002/44/EC')
    if not sources:
        out.append('  (no seat node status yet)')
    for s in sources:
        v = statuses[f'seat: {s}']
        a8 = _f(v, 'a8')
        out.append(f'{s:<8}{int(_f(v, "samples")) if math.isfinite(_f(v, "samples")) else 0:>9}'
                   f'{_num(_f(v, "SEAT1")):>9}{_num(_f(v, "SEAT2")):>9}'
                   f'{_num(_f(v, "SEAT_vdv")):>9}{_num(_f(v, "seat/aw_wd"), ".3f"):>9}'
                   f'{_num(_f(v, "base/aw_wd"), ".3f"):>9}{_num(_f(v, "seat/rms_wd"), ".3f"):>9}'
                   f'{_num(_f(v, "seat/vdv_wd"), ".3f"):>9}{_num(a8, ".3f"):>8}  '
                   f'{directive_verdict(a8)}')
    for s in sources:
        out.extend(_seat_axes_lines(s, statuses[f'seat: {s}']))
    out.append('  (aw, rms [m/s^2], VDV [m/s^1.75]: x Wd-weighted on the seat / lower body and '
               'the base; rms running, tau 1 s; A(8) = k aw sqrt(T / 8 h) of the dominant '
               'seat axis, T as shown)')
    twin = statuses.get('twin: input')
    if twin:
        out.append('')
        out.append(f'twin input: {twin.get("samples_in", 0)} samples in, '
                   f'{twin.get("samples_out", 0)} integrated at {twin.get("sample_rate_hz")} Hz; '
                   f'{twin.get("nonfinite", 0)} non-finite, {twin.get("gaps", 0)} gaps '
                   f'({_num(_f(twin, "gap_s"), ".2f")} s), {twin.get("backwards", 0)} backwards, '
                   f'{twin.get("restarts", 0)} restarts; {twin.get("msgs_in_per_s")} msg/s in, '
                   f'{twin.get("msgs_out_per_s")} msg/s out ({twin.get("transport")})')
    model = statuses.get('twin: model')
    if model:
        out.append(f'twin parameters: Ks {model.get("suspension.stiffness")} N/m, Cs '
                   f'{model.get("suspension.damping")} N.s/m, stroke '
                   f'{model.get("suspension.stroke")} m, backrest {model.get("posture.backrest")}'
                   f', locked {model.get("suspension.locked")} (version '
                   f'{model.get("param_version")})')
    cons = statuses.get('constraints: summary')
    if cons:
        out.append('')
        out.append(f'constraints (§5.2): {cons.get("verdict")}  at '
                   f'{_num(_f(cons, "frequency_hz"), ".3f")} Hz ({cons.get("frequency_source")}),'
                   f' {_num(_f(cons, "accel_rms"), ".3f")} m/s^2 rms '
                   f'({cons.get("accel_rms_source")}); end-stop hits '
                   f'{cons.get("end_stop_hits")} (fwd {cons.get("end_stop_hits_forward")}, back '
                   f'{cons.get("end_stop_hits_backward")})')
        for name in [n for n in statuses if n.startswith("constraints: (")]:  # as published
            v = statuses[name]
            out.append(f'  {name[len("constraints: "):]:<40} {_num(_f(v, "value"), ".4g"):>10} '
                       f'< {_num(_f(v, "limit"), ".4g"):<8} {v.get("unit", ""):<2} '
                       f'margin {_num(_f(v, "normalised_margin"), "+.3f")}  {v.get("verdict")}')
    return '\n'.join(out)


def run(args) -> int:
    """Follow ``/diagnostics`` and redraw the summary every ``--period`` s."""
    from seat_twin.cli._common import print_json
    from seat_twin.launch.launcher import normalise_namespace
    from seat_twin.launch.monitor import DiagnosticsWatcher
    from seat_twin.launch.signals import install_stop_signals, restore_signals

    # Ctrl-C / SIGTERM end it, also when it runs in the background of a script
    old_handlers = install_stop_signals()
    watcher = DiagnosticsWatcher(normalise_namespace(args.namespace))
    statuses, levels, messages = watcher.statuses, watcher.levels, watcher.messages
    tty = sys.stdout.isatty() and not args.json
    limit = args.duration if args.duration is not None else (10.0 if args.once else None)
    t0 = time.monotonic()
    next_draw = t0
    code = 0

    def live() -> dict:
        seen = watcher.samples_in_changed
        return liveness(statuses, watcher.ages(), watcher.done,
                        None if seen is None else time.monotonic() - seen, args.stale,
                        args.hung, args.ended_after)

    def as_json() -> dict:
        return {**statuses, 'liveness': live()}

    try:
        while True:
            watcher.spin_once(0.05)
            now = time.monotonic()
            have_seat = any(n.startswith('seat: ') for n in statuses)
            if args.once:
                if have_seat and now - t0 > 0.3:
                    watcher.spin_once(0.3)  # the other nodes' statuses of this round
                    break
                if limit is not None and now - t0 > limit:
                    code = 1
                    break
                continue
            if now >= next_draw:
                next_draw = now + args.period
                if args.json:
                    print_json(as_json())
                else:
                    text = render(statuses, levels, messages, live=live())
                    sys.stdout.write(('\x1b[H\x1b[2J' if tty else '\n') + text + '\n')
                    sys.stdout.flush()
            if limit is not None and now - t0 > limit:
                break
        if args.once:
            if args.json:
                print_json(as_json())
            else:
                print(render(statuses, levels, messages, live=live()))
            if code:
                print('seat-twin monitor: no seat node status received on /diagnostics within '
                      f'{limit:g} s (is the graph running on this ROS_DOMAIN_ID?)',
                      file=sys.stderr)
    except KeyboardInterrupt:
        pass
    finally:
        watcher.close()
        restore_signals(old_handlers)
    return code
