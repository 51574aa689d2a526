"""``seat`` node: rolling ISO 2631 evaluation (SEAT, aw, running rms, VDV, every seat axis, A(8)).

A thin shell over :class:`seat_twin.graph.evaluation.SourceEvaluator` (the same object
``seat-twin simulate`` uses), one per *source*. The twin's prediction and a rig's measurement
can be evaluated side by side in one run (``sources: [twin, rig]``).

Parameters
----------
    ``sources`` (string array, read-only, default ``['twin']``): names of the sources. For each
    source ``S``:

    - ``S.transport``: ``block`` (one Float64MultiArray in the :mod:`seat_twin.graph.blocks`
      format carries all channels) or ``sample`` (three AccelStamped topics, ``accel.linear.x``,
      aligned by header stamp). Default: ``block`` for ``twin``, ``sample`` otherwise.
    - ``S.block_topic`` (default ``twin/block``; the ``twin`` source subscribes transient_local
      to get the blocks sent before its subscription matched), ``S.base_channel`` (``floor_accel``),
      ``S.seat_channel`` (``lower_body_accel``), ``S.back_channel`` (``upper_body_accel``;
      ``''`` = no back channel, SEAT2 is nan): block transport.
    - ``S.base_topic``, ``S.seat_topic``, ``S.back_topic`` (defaults ``/rig/floor_accel``,
      ``/rig/seat_accel``, ``/rig/backrest_accel``; ``''`` = no back): sample transport.
    - ``S.sample_rate_hz`` (0 = estimate from the stamps).
    - ``S.seat_axes``: seat axes evaluated (``x``, ``xz``, ``xyz``, ...). Default ``xyz`` for
      the sample transport (AccelStamped carries x, y, z), ``x`` for blocks; with blocks, y and
      z come from ``S.seat_y_channel`` / ``S.seat_z_channel``.

    The channel defaults follow the paper's SEAT: ``seat`` is the lower body / seat surface,
    ``back`` the upper body / backrest, ``base`` the floor (:mod:`seat_twin.iso2631.seat`).
    ``tau_s`` (1.0 s, running rms), ``exposure_hours`` (daily exposure behind A(8); 0, the
    default, = the duration evaluated so far; the value used is published as ``exposure_s``),
    ``publish_period_s`` (0.1 s wall: values are published at most this often, and only when
    new samples arrived), ``diagnostics_period_s`` (1.0 s heartbeat), ``sync_tolerance_s``
    (sample transport: stamps closer than this are the same sample; default 0.2 ms).

Publishes (std_msgs/Float64, under ``seat/S/``)
    ``SEAT1``, ``SEAT2``, ``SEAT_vdv``; ``base/aw_wd``, ``base/aw_wc``, ``seat/aw_wd``,
    ``back/aw_wc`` (overall weighted rms since start, m/s^2); ``…/rms_*`` (running rms, τ),
    ``…/vdv_*`` (m/s^1.75), ``…/mtvv_*``; per seat axis A (x, y, z as configured)
    ``seat/A/aw``, ``seat/A/mtvv`` (m/s^2), ``seat/A/vdv`` (m/s^1.75), weighted Wd (x, y) or Wk
    (z); ``av`` (vibration total value sqrt(sum (k a_w)^2), k = 1.4, 1.4, 1, m/s^2); ``a8``
    (A(8) of the dominant axis, k a_w sqrt(T / 8 h), m/s^2) and ``exposure_s`` (the T used, s).
    The diagnostics also carry ``a8_axis`` and ``exposure_source``.
    ``/diagnostics`` (DiagnosticArray): status ``seat: S`` with every value (floats written
    exactly), samples, dropped samples and message rates.

Subscribes
    per source: ``S.block_topic`` or the three ``S.*_topic`` AccelStamped topics.

Services
    ``seat/reset`` (std_srvs/Trigger): all sources start again from zero.
"""
from __future__ import annotations

import collections
import math
import sys

import numpy as np
from rclpy.node import Node

from seat_twin.bags.rate import fit_rate
from seat_twin.errors import SeatTwinError
from seat_twin.graph.blocks import unpack
from seat_twin.graph.evaluation import SourceEvaluator
from seat_twin.nodes import _common as C

RIG_TOPICS = {'base': '/rig/floor_accel', 'seat': '/rig/seat_accel',
              'back': '/rig/backrest_accel'}
TWIN_CHANNELS = {'base': 'floor_accel', 'seat': 'lower_body_accel', 'back': 'upper_body_accel'}
FS_PROBE = 16


class _Source:
    """State of one evaluated source."""

    def __init__(self, name: str, with_back: bool, fs_hz: float, tau_s: float,
                 exposure_s: float, seat_axes: tuple[str, ...] = ('x',)) -> None:
        self.name = name
        self.with_back = with_back
        self.seat_axes = seat_axes
        self.fs_hz = fs_hz or None
        self.tau_s = tau_s
        self.exposure_s = exposure_s
        self.evaluator: SourceEvaluator | None = None
        self._probe: list[tuple[np.ndarray, dict]] = []
        self.msgs_in = 0
        self.samples = 0
        self.nonfinite = 0
        self.backwards = 0
        self.unmatched = 0
        self.bad_msgs = 0
        self.last_stamp: int | None = None
        self.dirty = False
        self.last_error = ''
        self._last_finite = {'base': 0.0, 'seat': 0.0, 'back': 0.0, 'seat_y': 0.0,
                             'seat_z': 0.0}
        self.pubs: dict[str, object] = {}

    def feed(self, stamp_ns: np.ndarray, chans: dict[str, np.ndarray]) -> None:
        """Feed aligned samples (NaN replaced by the last finite value and counted)."""
        if stamp_ns.size == 0:
            return
        if self.last_stamp is not None and stamp_ns[0] <= self.last_stamp:
            self.backwards += 1  # counted once per message (restart / reorder); still evaluated
        self.last_stamp = int(stamp_ns[-1])
        for k, x in chans.items():
            bad = ~np.isfinite(x)
            if bad.any():
                self.nonfinite += int(bad.sum())
                x = x.copy()
                last = self._last_finite[k]
                for i in range(x.size):
                    if bad[i]:
                        x[i] = last
                    else:
                        last = x[i]
                chans[k] = x
            fin = x[np.isfinite(x)]
            if fin.size:
                self._last_finite[k] = float(fin[-1])
        if self.evaluator is None:
            self._probe.append((stamp_ns, chans))
            st = np.concatenate([s for s, _ in self._probe])
            if not self.fs_hz:
                if st.size < FS_PROBE:
                    return
                try:   # the one estimator (bags.rate): robust fit of stamp on index
                    self.fs_hz = fit_rate(st, f'seat source {self.name}').fs_hz
                except SeatTwinError:
                    return
            self.evaluator = SourceEvaluator(self.fs_hz, with_back=self.with_back,
                                             tau_s=self.tau_s, exposure_s=self.exposure_s,
                                             seat_axes=self.seat_axes)
            probe, self._probe = self._probe, []
            for s, c in probe:
                self._update(s, c)
            return
        self._update(stamp_ns, chans)

    def _update(self, stamp_ns, chans) -> None:
        self.evaluator.update(chans['base'], chans['seat'],
                              chans.get('back') if self.with_back else None,
                              seat_y=chans.get('seat_y'), seat_z=chans.get('seat_z'))
        self.samples += int(stamp_ns.size)
        self.dirty = True


class _Aligner:
    """Aligns three per-sample streams by header stamp (FIFO per channel)."""

    def __init__(self, keys, tolerance_ns: int) -> None:
        self.keys = list(keys)
        self.q = {k: collections.deque() for k in self.keys}
        self.tol = tolerance_ns
        self.unmatched = 0

    def push(self, key: str, t_ns: int, value: float):
        self.q[key].append((t_ns, value))
        out_t, out = [], {k: [] for k in self.keys}
        while all(self.q[k] for k in self.keys):
            heads = [self.q[k][0][0] for k in self.keys]
            lo, hi = min(heads), max(heads)
            if hi - lo <= self.tol:
                out_t.append(heads[0])
                for k in self.keys:
                    out[k].append(self.q[k].popleft()[1])
            else:  # the oldest head has no partner: drop it
                k = self.keys[heads.index(lo)]
                self.q[k].popleft()
                self.unmatched += 1
        for k in self.keys:  # bound memory if one channel never arrives
            while len(self.q[k]) > 10000:
                self.q[k].popleft()
                self.unmatched += 1
        return out_t, out


class SeatNode(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('seat', **kwargs)
        from rcl_interfaces.msg import ParameterDescriptor
        from rclpy.parameter import Parameter

        p = lambda *a, **k: C.node_param(self, *a, **k)  # noqa: E731
        names = self.declare_parameter(
            'sources', ['twin'], ParameterDescriptor(
                description='names of the evaluated sources (e.g. [twin, rig])',
                read_only=True, type=Parameter.Type.STRING_ARRAY.value)).value
        self.tau_s = p('tau_s', 1.0, 'running rms integration time [s] (ISO 2631-1 6.3.1)',
                       low=0.01, high=100.0)
        exposure_h = p('exposure_hours', 0.0, 'daily exposure behind A(8) [h]; 0 = the '
                       'duration evaluated so far', low=0.0, high=24.0)
        self.publish_period_s = p('publish_period_s', 0.1, 'values are published at most this '
                                  'often [s wall]', low=0.001, high=60.0)
        diag_period = p('diagnostics_period_s', 1.0, 'diagnostics heartbeat [s wall]',
                        low=0.01, high=3600.0)
        tol_s = p('sync_tolerance_s', 0.0002, 'sample transport: stamps closer than this [s] '
                  'are one sample', low=0.0, high=1.0)
        if not names or len(set(names)) != len(names):
            raise SeatTwinError(f'seat: parameter sources must be distinct names, got {names}')

        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import AccelStamped
        from std_msgs.msg import Float64, Float64MultiArray
        from std_srvs.srv import Trigger

        self._Float64 = Float64
        self.count = C.MessageCounter()
        self.sources: dict[str, _Source] = {}
        self._aligners: dict[str, _Aligner] = {}
        for name in names:
            is_twin = name == 'twin'
            transport = p(f'{name}.transport', 'block' if is_twin else 'sample',
                          f'{name}: block | sample', choices=('block', 'sample'))
            fs = p(f'{name}.sample_rate_hz', 0.0, f'{name}: sample rate [Hz] (0 = from stamps)',
                   low=0.0, high=1e6)
            axes_text = p(f'{name}.seat_axes', 'x' if transport == 'block' else 'xyz',
                          f'{name}: seat axes evaluated (x, xz, xyz ...; x is required)')
            seat_axes = tuple(a for a in 'xyz' if a in axes_text)
            if 'x' not in seat_axes or set(axes_text) - set('xyz'):
                raise SeatTwinError(f'seat: parameter {name}.seat_axes must be letters of '
                                    f'xyz including x, got {axes_text!r}')
            if transport == 'block':
                topic = p(f'{name}.block_topic', 'twin/block' if is_twin else f'{name}/block',
                          f'{name}: block topic (seat_twin.graph.blocks format)')
                chans = {k: p(f'{name}.{k}_channel', TWIN_CHANNELS[k],
                              f'{name}: block channel of the {k} acceleration'
                              + (" ('' = none, no SEAT2)" if k == 'back' else ''))
                         for k in ('base', 'seat', 'back')}
                for a in seat_axes[1:]:
                    chans[f'seat_{a}'] = p(f'{name}.seat_{a}_channel', '',
                                           f'{name}: block channel of the seat {a} acceleration')
                    if not chans[f'seat_{a}']:
                        raise SeatTwinError(f'seat: {name}.seat_axes has {a} but parameter '
                                            f'{name}.seat_{a}_channel is empty')
                src = _Source(name, bool(chans['back']), fs, self.tau_s, exposure_h * 3600.0,
                              seat_axes)
                self.create_subscription(
                    Float64MultiArray, topic,
                    lambda msg, s=src, c=chans, t=topic: self._on_block(s, c, t, msg),
                    C.TWIN_BLOCK_QOS if is_twin else C.BLOCK_QOS)
                where = f'{topic} [{chans["base"]}, {chans["seat"]}, {chans["back"] or "-"}]'
            else:
                topics = {k: p(f'{name}.{k}_topic', RIG_TOPICS[k],
                               f'{name}: AccelStamped topic of the {k} acceleration'
                               + (" ('' = none, no SEAT2)" if k == 'back' else ''))
                          for k in ('base', 'seat', 'back')}
                keys = [k for k in ('base', 'seat', 'back') if topics[k]]
                src = _Source(name, 'back' in keys, fs, self.tau_s, exposure_h * 3600.0,
                              seat_axes)
                self._aligners[name] = _Aligner(keys, int(tol_s * 1e9))
                for k in keys:
                    holder = {}
                    holder['sub'] = self.create_subscription(
                        AccelStamped, topics[k],
                        lambda msg, s=src, key=k, h=holder: self._on_sample(s, key, msg, h['sub']),
                        C.DATA_QOS)
                where = ', '.join(f'{k}={topics[k]}' for k in keys)
            self.sources[name] = src
            per_axis = tuple(f'seat/{a}/{m}' for a in seat_axes for m in ('aw', 'mtvv', 'vdv'))
            for q in ('SEAT1', 'SEAT2', 'SEAT_vdv', 'a8', 'av', 'exposure_s', 'base/aw_wd',
                      'base/aw_wc', 'seat/aw_wd', 'back/aw_wc', 'base/rms_wd', 'base/rms_wc',
                      'seat/rms_wd', 'back/rms_wc', 'base/vdv_wd', 'seat/vdv_wd', 'back/vdv_wc',
                      'seat/mtvv_wd') + per_axis:
                if q.startswith('back/') and not src.with_back:
                    continue
                src.pubs[q] = self.create_publisher(Float64, f'seat/{name}/{q}', C.RESULT_QOS)
            self.get_logger().info(f'source {name!r}: {transport} transport, {where}')
        self.diag_pub = self.create_publisher(DiagnosticArray, 'diagnostics', C.RESULT_QOS)
        self.create_service(Trigger, 'seat/reset', self._on_reset)
        # import scipy and design the filters now, not on the first data (start-up cost)
        SourceEvaluator(500.0, with_back=True).update(np.zeros(4), np.zeros(4), np.zeros(4))
        steady = C.steady_clock()
        self.create_timer(self.publish_period_s, self._publish_values, clock=steady)
        self.create_timer(diag_period, self._publish_diagnostics, clock=steady)

    # ------------------------------------------------------------------ input
    def _on_block(self, src: _Source, chans: dict, topic: str, msg) -> None:
        self.count.msgs_in += 1
        src.msgs_in += 1
        try:
            blk = unpack(msg)
            data = {}
            for k in chans:
                if not chans[k]:
                    continue
                if chans[k] not in blk.channels:
                    raise ValueError(f'no channel {chans[k]!r} (parameter {src.name}.{k}_channel);'
                                     f' channels: {list(blk.channels)}')
                data[k] = blk.channels[chans[k]]
            src.feed(blk.stamp_ns, data)
        except (ValueError, SeatTwinError) as exc:
            src.bad_msgs += 1
            src.last_error = f'{topic}: {exc}'
            self.get_logger().error(src.last_error, throttle_duration_sec=5.0)

    def _on_sample(self, src: _Source, key: str, msg, sub) -> None:
        msgs = [msg] + C.take_queued(sub, 2000)   # the burst queued behind it, one callback
        self.count.msgs_in += len(msgs)
        src.msgs_in += len(msgs)
        al = self._aligners[src.name]
        out_t: list[int] = []
        out_v: dict[str, list[float]] = {k: [] for k in al.keys}
        for m in msgs:
            lin = m.accel.linear
            value = (lin.x, lin.y, lin.z) if key == 'seat' and len(src.seat_axes) > 1 else lin.x
            t, vals = al.push(key, C.stamp_ns(m.header), value)
            out_t += t
            for k, v in vals.items():
                out_v[k] += v
        src.unmatched = al.unmatched
        if out_t:
            chans = {k: np.asarray(v, dtype=np.float64) for k, v in out_v.items()}
            if chans['seat'].ndim == 2:       # (n, 3): seat x, y, z of AccelStamped
                xyz = chans.pop('seat')
                chans['seat'] = xyz[:, 0].copy()
                for i, a in ((1, 'y'), (2, 'z')):
                    if a in src.seat_axes:
                        chans[f'seat_{a}'] = xyz[:, i].copy()
            try:
                src.feed(np.asarray(out_t, dtype=np.int64), chans)
            except (ValueError, SeatTwinError) as exc:
                src.bad_msgs += 1
                src.last_error = f'{src.name}: {exc}'
                self.get_logger().error(src.last_error, throttle_duration_sec=5.0)

    # ------------------------------------------------------------------ output
    def _publish_values(self) -> None:
        any_new = False
        for src in self.sources.values():
            if not src.dirty or src.evaluator is None:
                continue
            src.dirty = False
            any_new = True
            vals = src.evaluator.values()
            for q, pub in src.pubs.items():
                pub.publish(self._Float64(data=float(vals.get(q, math.nan))))
                self.count.msgs_out += 1
        if any_new:
            self._publish_diagnostics()

    def diagnostics_statuses(self) -> list:
        """One DiagnosticStatus per source with every current value and counter."""
        self.count.update_rates()
        out = []
        for src in self.sources.values():
            vals = {'samples': src.samples, 'fs_hz': float(src.fs_hz or math.nan),
                    'msgs_in': src.msgs_in, 'nonfinite': src.nonfinite,
                    'backwards': src.backwards, 'unmatched': src.unmatched,
                    'bad_msgs': src.bad_msgs, 'last_stamp_ns': src.last_stamp
                    if src.last_stamp is not None else -1}
            if src.evaluator is not None:
                vals.update(src.evaluator.values())
                vals['a8_axis'] = src.evaluator.dominant_axis()
                vals['exposure_source'] = ('stated' if src.evaluator.exposure_s is not None
                                           else 'duration so far')
                vals['seat_axes'] = ''.join(src.seat_axes)
            vals.update({f'node.{k}': v for k, v in self.count.as_dict().items()})
            level = 0 if not (src.bad_msgs or src.nonfinite or src.unmatched) else 1
            msg = src.last_error or ('OK' if src.evaluator is not None else 'waiting for data')
            out.append(C.status(f'seat: {src.name}', self.get_fully_qualified_name(), vals,
                                level, msg))
        return out

    def _publish_diagnostics(self) -> None:
        self.diag_pub.publish(C.diagnostic_array(self, self.diagnostics_statuses()))

    def _on_reset(self, request, response):
        for src in self.sources.values():
            if src.evaluator is not None:
                src.evaluator.reset()
            src.samples = 0
            src.dirty = True
        response.success = True
        response.message = f'reset {list(self.sources)}'
        self.get_logger().info(response.message)
        return response

    def close(self) -> None:
        """Publish the last values and diagnostics (called before the node is destroyed)."""
        self._publish_values()
        self._publish_diagnostics()


def main(args=None) -> int:
    """Run the ``seat`` node until shut down; returns the exit code."""
    return C.run_node(SeatNode, args)


if __name__ == '__main__':
    sys.exit(main())
