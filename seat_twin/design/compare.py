"""Time-domain comparison of suspension designs on a recorded ride (§5.2, Fig. 13).

Each design (Ks [N/m], Cs [N·s/m], stroke [m]) replaces the suspension of a
:class:`~seat_twin.model.params.TwinParams` (friction, end-stop buffers, body and posture kept);
the nonlinear twin (:func:`seat_twin.graph.chain.simulate_record`: stick–slip friction, end
stops) is driven by the recorded floor acceleration and the paper's SEAT factors are computed
with the ISO 2631-1 Wd / Wc weightings:

    SEAT1    = a_wd(lower body) / a_wd(seat base)
    SEAT2    = sqrt((1.4 a_wd(lower body))² + (0.8 a_wc(upper body))²)
               / sqrt((1.4 a_wd(base))² + (0.8 a_wc(base))²)
    SEAT_vdv = VDV_wd(lower body) / VDV_wd(base)

The seat base is the floor (the suspension's fixed part). Also reported per design: end-stop
hits (number of entries into buffer contact, either side), the time spent in contact, and the
peak |travel|. The paper finds SEAT of the proposed design "approximately one half" of the
original (Fig. 13); :data:`PAPER_SEAT_RATIO` holds that 0.5 for side-by-side reporting.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Callable, Sequence

import numpy as np

from seat_twin.errors import ParameterError, SignalError
from seat_twin.model.params import BACKREST_POSTURES, TwinParams

#: Fig. 13: SEAT(proposed) / SEAT(original) ≈ one half.
PAPER_SEAT_RATIO = 0.5


@dataclass(frozen=True)
class SuspensionDesign:
    """A suspension design: stiffness Ks [N/m], damping Cs [N·s/m], stroke each side [m]."""

    ks: float
    cs: float
    stroke: float

    def __post_init__(self):
        for name, val, low_ok in (('stiffness', self.ks, True), ('damping', self.cs, True),
                                  ('stroke', self.stroke, False)):
            if not isinstance(val, (int, float)) or not math.isfinite(val) or val < 0 or \
                    (val == 0 and not low_ok):
                need = '>= 0' if low_ok else '> 0'
                raise ParameterError(f'suspension design: {name} must be finite and {need}, '
                                     f'got {val!r}', quantity='design')
        from seat_twin.design.units import check_stroke

        try:
            check_stroke(self.stroke, 'suspension design: stroke')
        except ParameterError as exc:
            raise ParameterError(str(exc), quantity='design') from None

    @property
    def label(self) -> str:
        """``"10000:600:0.013"`` (the ``--design`` spelling)."""
        return f'{self.ks:g}:{self.cs:g}:{self.stroke:g}'

    def apply(self, params: TwinParams, posture: str | None = None) -> TwinParams:
        """``params`` with this suspension (and ``posture.backrest`` if given)."""
        flat = {'suspension.stiffness': self.ks, 'suspension.damping': self.cs,
                'suspension.stroke': self.stroke}
        if posture is not None:
            flat['posture.backrest'] = posture
        return params.replace(**flat)


def parse_design(text: str) -> SuspensionDesign:
    """Parse ``"KS:CS:STROKE"``, e.g. ``"3400:600:20mm"`` or ``"3400:600:0.020"``.

    Ks in N/m, Cs in N·s/m, the stroke a length with an optional unit (mm, cm, m; a bare number
    is metres, :mod:`seat_twin.design.units`) within 1-200 mm.
    """
    from seat_twin.design.units import parse_length

    parts = str(text).split(':')
    try:
        if len(parts) != 3:
            raise ValueError
        ks, cs = (float(v) for v in parts[:2])
        stroke = parse_length(parts[2], 'stroke')
    except (ValueError, ParameterError):
        raise ParameterError(f'suspension design: expected KS:CS:STROKE (N/m, N.s/m, a length '
                             f'such as 20mm or 0.02 m), e.g. 10000:600:13mm, got {text!r}',
                             quantity='design') from None
    try:
        return SuspensionDesign(ks, cs, stroke)
    except ParameterError as exc:
        raise ParameterError(f'{exc} (in {text!r})', quantity='design') from None


@dataclass(frozen=True)
class DesignRun:
    """Result of one design on the ride.

    Attributes
    ----------
    label : design spelling ``KS:CS:STROKE``.
    ks, cs, stroke : N/m, N·s/m, m.
    posture : backrest posture simulated.
    seat1, seat2, seat_vdv : SEAT factors [1] (see module doc).
    end_stop_hits : number of entries into end-stop contact (either side).
    end_stop_time_s : time in contact with a buffer [s].
    peak_travel_m : max |travel| [m] (may exceed ``stroke`` while compressing a buffer).
    lower_body_aw_wd, upper_body_aw_wc, base_aw_wd, base_aw_wc : weighted rms [m/s²].
    duration_s, fs_hz : s, Hz.
    """

    label: str
    ks: float
    cs: float
    stroke: float
    posture: str
    seat1: float
    seat2: float
    seat_vdv: float
    end_stop_hits: int
    end_stop_time_s: float
    peak_travel_m: float
    lower_body_aw_wd: float
    upper_body_aw_wc: float
    base_aw_wd: float
    base_aw_wc: float
    duration_s: float
    fs_hz: float

    def as_dict(self) -> dict:
        """Return the run as a dict of its attributes, for JSON.

        The SEAT keys are spelt ``SEAT1``, ``SEAT2``, ``SEAT_vdv`` (:data:`JSON_KEYS`), as in
        every JSON of the project.
        """
        d = asdict(self)
        return {JSON_KEYS.get(k, k): v for k, v in d.items()}


#: attribute -> JSON key of the SEAT factors (one spelling across the project's JSON)
JSON_KEYS = {'seat1': 'SEAT1', 'seat2': 'SEAT2', 'seat_vdv': 'SEAT_vdv'}


def count_entries(contact) -> int:
    """Count the entries into end-stop contact.

    An entry is a sample where ``contact != 0`` and the previous sample was not in contact on
    the same side (a first sample in contact counts).
    """
    c = np.asarray(contact).astype(np.int8)
    if c.size == 0:
        return 0
    prev = np.concatenate([[0], c[:-1]])
    return int(np.count_nonzero((c != 0) & (c != prev)))


def run_design(params: TwinParams, floor_accel, fs_hz: float, design: SuspensionDesign, *,
               posture: str | None = None,
               progress: Callable[[int], None] | None = None) -> DesignRun:
    """Simulate one design on a ride with the nonlinear twin and compute its SEAT factors.

    The run is :func:`seat_twin.graph.chain.simulate_record` — the offline twin that
    ``seat-twin simulate`` and the live graph use (input guard, stepper, ISO 2631 evaluation).

    Parameters
    ----------
    params : TwinParams
        Twin whose suspension is replaced by ``design``.
    floor_accel : array_like of float, shape (N,)
        Floor acceleration, fore-and-aft [m/s²], sampled at ``fs_hz``.
    fs_hz : float
        Sample rate [Hz].
    design : SuspensionDesign
        Ks, Cs and stroke.
    posture : str, optional
        ``posture.backrest`` of the run (default: that of ``params``).
    progress : callable, optional
        Called with the number of samples just simulated.

    Returns
    -------
    DesignRun
    """
    from seat_twin.graph.chain import simulate_record

    a = _check_accel(floor_accel, fs_hz)
    q = design.apply(params, posture)
    run = simulate_record(q, a, float(fs_hz), progress=progress)
    out, ev = run.output, run.evaluator.summary()
    contact = np.asarray(out.end_stop_contact)
    return DesignRun(
        label=design.label, ks=design.ks, cs=design.cs, stroke=design.stroke,
        posture=q.posture_backrest, seat1=ev['SEAT1'], seat2=ev['SEAT2'],
        seat_vdv=ev['SEAT_vdv'], end_stop_hits=count_entries(contact),
        end_stop_time_s=float(np.count_nonzero(contact)) / float(fs_hz),
        peak_travel_m=float(np.max(np.abs(out.travel))) if len(out) else 0.0,
        lower_body_aw_wd=ev['seat']['aw_wd'], upper_body_aw_wc=ev['back']['aw_wc'],
        base_aw_wd=ev['base']['aw_wd'], base_aw_wc=ev['base']['aw_wc'],
        duration_s=ev['duration_s'], fs_hz=float(fs_hz))


def compare_designs(params: TwinParams, floor_accel, fs_hz: float,
                    designs: Sequence[SuspensionDesign], *, posture: str | None = None,
                    progress: Callable[[int], None] | None = None) -> list[DesignRun]:
    """Run every design on the same ride (:func:`run_design`); the first is the reference."""
    if not designs:
        raise ParameterError('suspension designs: give at least one design KS:CS:STROKE',
                             quantity='design')
    if posture is not None and posture not in BACKREST_POSTURES:
        raise ParameterError(f'backrest posture must be one of {list(BACKREST_POSTURES)}, got '
                             f'{posture!r}', quantity='posture')
    return [run_design(params, floor_accel, fs_hz, d, posture=posture, progress=progress)
            for d in designs]


def seat_ratios(runs: Sequence[DesignRun]) -> list[dict]:
    """SEAT ratios of every design to the first, beside the paper's "about one half"."""
    if not runs:
        return []
    ref = runs[0]
    out = []
    for r in runs[1:]:
        out.append({'design': r.label, 'reference': ref.label,
                    'SEAT1_ratio': _div(r.seat1, ref.seat1),
                    'SEAT2_ratio': _div(r.seat2, ref.seat2),
                    'SEAT_vdv_ratio': _div(r.seat_vdv, ref.seat_vdv),
                    'paper_ratio': PAPER_SEAT_RATIO,
                    'paper_statement': 'the optimized suspension leads to a SEAT value which is '
                                       'approximately one half the value calculated for the '
                                       'existing suspension (§5.2, Fig. 13)'})
    return out


def _div(a: float, b: float) -> float:
    return a / b if (b and math.isfinite(b)) else math.nan


def _check_accel(floor_accel, fs_hz: float) -> np.ndarray:
    a = np.asarray(floor_accel, dtype=float)
    if a.ndim != 1 or a.size == 0:
        raise SignalError(f'floor acceleration must be a non-empty 1-D array, got shape {a.shape}')
    if not np.all(np.isfinite(a)):
        i = int(np.flatnonzero(~np.isfinite(a))[0])
        raise SignalError(f'floor acceleration has non-finite samples (first at {i})')
    if not (isinstance(fs_hz, (int, float, np.floating)) and math.isfinite(fs_hz) and fs_hz > 0):
        raise ParameterError(f'fs_hz must be finite and > 0 Hz, got {fs_hz!r}')
    return a


__all__ = ['PAPER_SEAT_RATIO', 'SuspensionDesign', 'parse_design', 'DesignRun', 'run_design',
           'compare_designs', 'seat_ratios', 'count_entries']
