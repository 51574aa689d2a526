"""Suspension design by nonlinear time-domain optimisation: a Pareto front over load cases.

The paper designs Ks and Cs with the linear model at one frequency (§5.2) and leaves "the best
compromise between vibration attenuation, shock absorption and static strength" (§7) to
future work. This module searches that compromise with the nonlinear twin itself.

Design variables (:data:`VARIABLES`, bounds settable, a variable may be fixed): spring
stiffness Ks, damping Cs, slide friction coefficient, free stroke each side, end-stop buffer
stiffness and damping, damper asymmetry (``suspension.*`` parameters of the twin).

Every candidate is evaluated with :func:`seat_twin.graph.chain.simulate_record`, the offline
twin the graph uses (input guard, stick–slip stepper, ISO 2631-1 evaluator), on every load case
× posture × subject (:mod:`seat_twin.design.loadcases`). Criteria (all minimised):

``SEAT1``
    attenuation: SEAT1 = a_wd(lower body) / a_wd(floor) (§6, ISO 2631-1 Wd), averaged over the
    rides with the posture-mix weights, equal ride and subject weights.
``shock_SEAT_vdv``
    shock response: VDV_wd(lower body) / VDV_wd(floor) (ISO 2631-1 6.3.2: the VDV is the
    measure for shocks) averaged the same way over the shocks (absent when there is none).
``static_travel_m``
    static strength (§5.1): travel under a slowly applied fore-and-aft force (pedal or
    steering-wheel push, :class:`StaticLoad`), worst over postures and subjects, with the
    slide's break-out force: 0 while |F| ≤ F_f, (|F| − F_f)/Ks within the stroke, then the
    buffer in parallel (:func:`static_travel`).

Also reported for every evaluation: SEAT2, SEAT_vdv, end-stop hits, peak travel, peak and VDV
of the lower-body (seat) acceleration. Optionally (``hits_reference``) a design may not hit the
end stops more often than a reference design in any load case (feasibility first).

Method: scalarisation sweep with an archive. For each weight vector w of a fixed sweep
(:func:`sweep_weights`) :func:`scipy.optimize.differential_evolution` minimises the augmented
Chebyshev function ``max_i w_i f_i/f_i(original) + 0.05 Σ w_i f_i/f_i(original)`` (+ a penalty
per excess end-stop hit); its ``workers=`` is a map that evaluates a whole generation at once
through :func:`seat_twin.campaign.run_tasks` (design × load case × posture × subject runs are
independent; the recordings are scattered to the workers once). Every design evaluated enters
the archive; the Pareto front is its non-dominated set (constraint-domination: feasible designs
first). Sweeps after the first start from the archive's best designs for their weights. DE's
random numbers come from ``seed`` and its decisions from the objective values only, so a seed
gives the same front serially and on any cluster.

The recommended compromise is the front design, among those within the allowed static travel
and feasible, closest to the ideal point in objectives normalised over the front.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from seat_twin.design.loadcases import (
    DEFAULT_SUBJECTS,
    SUBJECTS_SOURCE,
    LoadCase,
    Record,
    Subject,
    parse_posture_mix,
    posture_flat,
    scale_subject,
)
from seat_twin.design.units import STROKE_RANGE_M
from seat_twin.errors import ParameterError
from seat_twin.model.params import PARAMETERS, TwinParams


@dataclass(frozen=True)
class Variable:
    """A design variable: short ``name``, twin parameter, unit, default bounds, meaning."""

    name: str
    param: str
    unit: str
    low: float
    high: float
    description: str

    @property
    def physical_range(self) -> tuple[float, float]:
        """Return the values the twin accepts.

        From :data:`~seat_twin.model.params.PARAMETERS`; the stroke within
        :data:`~seat_twin.design.units.STROKE_RANGE_M`.
        """
        if self.name == 'stroke':
            return STROKE_RANGE_M
        spec = PARAMETERS[self.param]
        return (spec.low if spec.low is not None else -math.inf,
                spec.high if spec.high is not None else math.inf)


#: The design variables and their default search bounds.
VARIABLES: tuple[Variable, ...] = (
    Variable('ks', 'suspension.stiffness', 'N/m', 500.0, 20000.0, 'spring stiffness Ks'),
    Variable('cs', 'suspension.damping', 'N.s/m', 0.0, 3000.0, 'damper coefficient Cs'),
    Variable('friction', 'suspension.friction_coefficient', '1', 0.0, 0.12,
             'slide friction coefficient (force = coefficient x g x load on the slide)'),
    Variable('stroke', 'suspension.stroke', 'm', 0.005, 0.040, 'free stroke each side'),
    Variable('end_stop_stiffness', 'suspension.end_stop_stiffness', 'N/m', 5000.0, 300000.0,
             'end-stop buffer stiffness'),
    Variable('end_stop_damping', 'suspension.end_stop_damping', 'N.s/m', 0.0, 3000.0,
             'end-stop buffer damping while in contact'),
    Variable('damping_asymmetry', 'suspension.damping_asymmetry', '1', -0.8, 0.8,
             'damper asymmetry a: Cs(1+a) moving forward, Cs(1-a) rearward'),
)
VARIABLE_BY_NAME = {v.name: v for v in VARIABLES}

#: The paper's proposed design as the issue states it: 3400 N/m, 600 N·s/m, friction 0.07,
#: ±13 mm (§5.2 proposes ±20 mm together with 3400/600; buffers as the original, §4.4).
PAPER_PROPOSAL = {'ks': 3400.0, 'cs': 600.0, 'friction': 0.07, 'stroke': 0.013}

#: Criteria, in order, with units.
OBJECTIVES = {'SEAT1': '1', 'shock_SEAT_vdv': '1', 'static_travel_m': 'm'}

#: Penalty of the scalarised function per end-stop hit above the reference's (DE only; the
#: front itself uses constraint-domination).
HIT_PENALTY = 0.2
CHEBYSHEV_AUGMENT = 0.05


# ----------------------------------------------------------------------------- bounds
@dataclass(frozen=True)
class Bounds:
    """Search bounds of every design variable: name -> (low, high), SI; low == high fixes it."""

    ranges: Mapping[str, tuple[float, float]]

    @classmethod
    def from_overrides(cls, overrides: Mapping[str, Any] | None = None) -> 'Bounds':
        """Build the default bounds with some replaced.

        E.g. ``{'stroke': (0.01, 0.03), 'friction': 0.07}`` (a number fixes the variable).

        Raises
        ------
        ParameterError
            Unknown variable, low > high, or a bound outside the twin's physical range.
        """
        ranges = {v.name: (v.low, v.high) for v in VARIABLES}
        for name, val in (overrides or {}).items():
            if name not in VARIABLE_BY_NAME:
                raise ParameterError(f'design variable {name!r} unknown; known: '
                                     f'{list(VARIABLE_BY_NAME)}', quantity='bounds')
            lo, hi = (val, val) if isinstance(val, (int, float)) else val
            lo, hi = float(lo), float(hi)
            var = VARIABLE_BY_NAME[name]
            plo, phi = var.physical_range
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise ParameterError(f'bounds of {name}: need finite low <= high, got {lo:g}:'
                                     f'{hi:g} {var.unit}', quantity='bounds')
            if lo < plo or hi > phi:
                raise ParameterError(f'bounds of {name} ({var.param}): {lo:g}:{hi:g} {var.unit} '
                                     f'leaves the physical range {plo:g}:{phi:g} {var.unit}',
                                     quantity='bounds')
            ranges[name] = (lo, hi)
        return cls(ranges)

    @property
    def free(self) -> tuple[str, ...]:
        """Names of the variables searched (low < high), in :data:`VARIABLES` order."""
        return tuple(v.name for v in VARIABLES if self.ranges[v.name][0] < self.ranges[v.name][1])

    def values(self, x: Sequence[float]) -> dict[str, float]:
        """Full design (every variable) from the vector ``x`` of the free ones."""
        out = {v.name: float(self.ranges[v.name][0]) for v in VARIABLES}
        out.update({n: float(val) for n, val in zip(self.free, x, strict=True)})
        return out

    def vector(self, values: Mapping[str, float]) -> np.ndarray:
        """Vector of the free variables of a design."""
        return np.array([float(values[n]) for n in self.free])

    def contains(self, values: Mapping[str, float]) -> bool:
        """Tell whether every variable of a design lies within its bounds."""
        return all(self.ranges[n][0] <= values[n] <= self.ranges[n][1] for n in self.ranges)

    def as_dict(self) -> dict:
        """Return the bounds as JSON-able dicts (low, high, unit, fixed)."""
        return {n: {'low': lo, 'high': hi, 'unit': VARIABLE_BY_NAME[n].unit,
                    'fixed': lo == hi} for n, (lo, hi) in self.ranges.items()}


def design_values(params: TwinParams, **changes: float) -> dict[str, float]:
    """Return the design variables of ``params`` (its suspension), ``changes`` applied."""
    flat = params.to_flat()
    out = {v.name: float(flat[v.param]) for v in VARIABLES}
    for k, val in changes.items():
        if k not in VARIABLE_BY_NAME:
            raise ParameterError(f'design variable {k!r} unknown', quantity='design')
        out[k] = float(val)
    return out


def design_label(values: Mapping[str, float]) -> str:
    """Spell a design shortly, e.g. ``Ks 3400 Cs 600 mu 0.070 stroke 13.0mm kb 38000 ...``."""
    return (f"Ks {values['ks']:.0f} Cs {values['cs']:.0f} mu {values['friction']:.3f} "
            f"stroke {1000 * values['stroke']:.1f}mm kb {values['end_stop_stiffness']:.0f} "
            f"cb {values['end_stop_damping']:.0f} asym {values['damping_asymmetry']:+.2f}")


def apply_design(params: TwinParams, values: Mapping[str, float]) -> TwinParams:
    """``params`` with the suspension of ``values`` (names of :data:`VARIABLES`)."""
    return params.replace(**{VARIABLE_BY_NAME[k].param: float(v) for k, v in values.items()})


# ----------------------------------------------------------------------------- statics
@dataclass(frozen=True)
class StaticLoad:
    """The static-strength load case of §5.1 (assumptions; the paper gives no numbers).

    Attributes
    ----------
    force_n : float
        Fore-and-aft force slowly applied to the seat by a pedal or steering-wheel push [N]
        (default 100 N: a firm push reaching the seat through the backrest or the pan).
    allowed_travel_m : float
        Travel under that force the driver accepts [m] (default 10 mm).
    """

    force_n: float = 100.0
    allowed_travel_m: float = 0.010

    def __post_init__(self):
        if not (math.isfinite(self.force_n) and 0 < self.force_n <= 5000):
            raise ParameterError(f'static force must be within 0-5000 N, got {self.force_n!r}',
                                 quantity='static_force')
        if not (math.isfinite(self.allowed_travel_m) and 0 < self.allowed_travel_m <= 0.2):
            raise ParameterError(f'allowed static travel must be within 0-200 mm, got '
                                 f'{self.allowed_travel_m!r} m', quantity='static_travel')


def static_travel(params: TwinParams, force_n: float) -> dict[str, float]:
    """Travel of the suspension under a slowly applied fore-and-aft force, from rest at centre.

    Static equilibrium of the mobile part with Coulomb friction (§4.4): the slide does not move
    while |F| ≤ F_f = coefficient × g × (M0 + body mass on the seat); beyond, the spring takes
    |F| − F_f; past the stroke the buffer (stiffness k_b) acts in parallel with the spring.

    Parameters
    ----------
    params : TwinParams
    force_n : float
        Force magnitude [N] (the suspension is symmetric in statics).

    Returns
    -------
    dict
        ``travel_m`` (inf if nothing resists), ``breakout_force_n`` F_f [N],
        ``in_end_stop`` (bool as 0/1).
    """
    f = abs(float(force_n))
    ff = params.friction_force
    ks, stroke, kb = (params.suspension_stiffness, params.suspension_stroke,
                      params.suspension_end_stop_stiffness)
    if params.suspension_locked or f <= ff:
        return {'travel_m': 0.0, 'breakout_force_n': ff, 'in_end_stop': 0}
    net = f - ff
    x = net / ks if ks > 0 else math.inf
    in_stop = x > stroke
    if in_stop:
        x = stroke + (net - ks * stroke) / (ks + kb) if ks + kb > 0 else math.inf
    return {'travel_m': float(x), 'breakout_force_n': ff, 'in_end_stop': int(in_stop)}


# ----------------------------------------------------------------------------- evaluation
def count_entries(contact) -> int:
    """Entries into end-stop contact (see :func:`seat_twin.design.compare.count_entries`)."""
    from seat_twin.design.compare import count_entries as _count

    return _count(contact)


def run_metrics(params: TwinParams, accel: np.ndarray, fs_hz: float) -> dict[str, float]:
    """Run the twin on one recording and return the criteria of the evaluation.

    The run is :func:`~seat_twin.graph.chain.simulate_record`, the graph's offline twin.

    Returns
    -------
    dict
        ``SEAT1``, ``SEAT2``, ``SEAT_vdv`` [1]; ``end_stop_hits`` (entries into buffer
        contact); ``peak_travel_m`` [m]; ``lower_body_peak_accel`` [m/s²] and
        ``lower_body_vdv_wd`` [m/s^1.75] (the twin's seat channel); ``floor_vdv_wd``;
        ``stuck_fraction`` (share of samples with the slide stuck).
    """
    from seat_twin.graph.chain import simulate_record

    run = simulate_record(params, accel, fs_hz)
    o, s = run.output, run.evaluator.summary()
    return {'SEAT1': float(s['SEAT1']), 'SEAT2': float(s['SEAT2']),
            'SEAT_vdv': float(s['SEAT_vdv']), 'end_stop_hits': count_entries(o.end_stop_contact),
            'peak_travel_m': float(np.max(np.abs(o.travel))),
            'lower_body_peak_accel': float(np.max(np.abs(o.lower_body_accel))),
            'lower_body_vdv_wd': float(s['seat']['vdv_wd']),
            'floor_vdv_wd': float(s['base']['vdv_wd']),
            'stuck_fraction': float(np.mean(o.stuck))}


def evaluate_chunk(chunk: Sequence[tuple[str, TwinParams]], *,
                   records: Mapping[str, tuple[np.ndarray, float]]) -> list[dict]:
    """Campaign task: run each (case name, parameters) of ``chunk`` on its recording.

    Parameters
    ----------
    chunk : sequence of (str, TwinParams)
    records : mapping
        Case name -> (floor acceleration (N,) [m/s²], sample rate [Hz]); scattered once.

    Returns
    -------
    list of dict
        :func:`run_metrics` of each evaluation, in order.
    """
    out = []
    for case, params in chunk:
        a, fs = records[case]
        out.append(run_metrics(params, a, fs))
    return out


@dataclass(frozen=True)
class Problem:
    """What the optimiser designs for.

    Attributes
    ----------
    params : TwinParams
        The original seat and the reference body (87 kg subject); designs replace its
        suspension, postures and subjects its posture and body.
    cases : tuple of LoadCase
    posture_mix : dict
        Posture -> weight (normalised).
    subjects : tuple of Subject
    bounds : Bounds
    static : StaticLoad
    hits_reference : {'original', 'paper'} or None
        When given, a feasible design hits the end stops no more often than this reference in
        every evaluation (load case × posture × subject).
    """

    params: TwinParams
    cases: tuple[LoadCase, ...]
    posture_mix: dict
    subjects: tuple[Subject, ...] = DEFAULT_SUBJECTS
    bounds: Bounds = field(default_factory=Bounds.from_overrides)
    static: StaticLoad = field(default_factory=StaticLoad)
    hits_reference: str | None = None

    def __post_init__(self):
        object.__setattr__(self, 'posture_mix', parse_posture_mix(self.posture_mix))
        if self.hits_reference not in (None, 'original', 'paper'):
            raise ParameterError(f"hits reference must be 'original', 'paper' or none, got "
                                 f'{self.hits_reference!r}', quantity='hits_reference')
        if not self.cases:
            raise ParameterError('no load case', quantity='rides')
        for p in self.posture_mix:         # fail early on a posture the model refuses
            self.params.replace(**posture_flat(p))

    @property
    def objectives(self) -> tuple[str, ...]:
        """Names of the criteria minimised (no shock criterion without a shock case)."""
        has_shock = any(c.kind == 'shock' for c in self.cases)
        return tuple(k for k in OBJECTIVES if has_shock or k != 'shock_SEAT_vdv')

    def evaluation_keys(self) -> list[tuple[str, str, str]]:
        """(case, posture, subject label) of every evaluation of one design, in a fixed order."""
        return [(c.name, p, s.label) for c in self.cases for p in self.posture_mix
                for s in self.subjects]

    def evaluation_params(self, values: Mapping[str, float]) -> list[tuple[str, TwinParams]]:
        """Return (case name, parameters) of every evaluation of a design.

        In the order of :meth:`evaluation_keys`.
        """
        design = apply_design(self.params, values)
        per = {}
        for p in self.posture_mix:
            for s in self.subjects:
                per[p, s.label] = scale_subject(design.replace(**posture_flat(p)), s.body_mass_kg)
        return [(c, per[p, s]) for c, p, s in self.evaluation_keys()]

    def static_strength(self, values: Mapping[str, float]) -> dict[str, float]:
        """Return the worst static travel over postures and subjects.

        :func:`static_travel` of each, with the lowest break-out force and the margin to the
        allowed travel.
        """
        design = apply_design(self.params, values)
        cases = []
        for p in self.posture_mix:
            for s in self.subjects:
                q = scale_subject(design.replace(**posture_flat(p)), s.body_mass_kg)
                cases.append(dict(static_travel(q, self.static.force_n), posture=p,
                                  subject=s.label))
        worst = dict(max(cases, key=lambda c: c['travel_m']))
        worst['breakout_force_n'] = min(c['breakout_force_n'] for c in cases)
        worst['force_n'] = self.static.force_n
        worst['allowed_travel_m'] = self.static.allowed_travel_m
        worst['margin_m'] = self.static.allowed_travel_m - worst['travel_m']
        return worst

    def describe(self) -> dict:
        """Return the problem as JSON-able dicts (load cases, postures, subjects, bounds)."""
        return {'load_cases': [{'name': c.name, 'kind': c.kind, 'source': c.source,
                                'weight': c.weight} for c in self.cases],
                'posture_mix': dict(self.posture_mix),
                'subjects': [{'label': s.label, 'body_mass_kg': s.body_mass_kg}
                             for s in self.subjects],
                'subjects_source': SUBJECTS_SOURCE,
                'bounds': self.bounds.as_dict(),
                'static_load': {'force_n': self.static.force_n,
                                'allowed_travel_m': self.static.allowed_travel_m,
                                'note': 'assumptions (the paper gives no numbers, §5.1)'},
                'hits_reference': self.hits_reference, 'objectives': dict(
                    (k, OBJECTIVES[k]) for k in self.objectives)}


@dataclass
class DesignResult:
    """Every criterion of one design.

    Attributes
    ----------
    values : dict
        Design variables (SI).
    evaluations : list of dict
        One per (case, posture, subject): keys of :func:`run_metrics` plus ``case``, ``kind``,
        ``posture``, ``subject``.
    objectives : dict
        ``SEAT1``, ``shock_SEAT_vdv`` (if shocks), ``static_travel_m``.
    aggregates : dict
        ``SEAT2`` (rides, same weights as SEAT1), end-stop hits on rides and on shocks (sums),
        ``peak_travel_m`` (max), ``shock_peak_accel`` (weighted mean of the lower-body peak).
    static : dict
        :meth:`Problem.static_strength`.
    """

    values: dict
    evaluations: list
    objectives: dict
    aggregates: dict
    static: dict
    excess_hits: int = 0

    @property
    def label(self) -> str:
        """Short spelling of the design (:func:`design_label`)."""
        return design_label(self.values)

    def hits(self) -> dict[tuple[str, str, str], int]:
        """Return end-stop hits by (case, posture, subject)."""
        return {(e['case'], e['posture'], e['subject']): e['end_stop_hits']
                for e in self.evaluations}

    def to_dict(self, *, with_evaluations: bool = True) -> dict:
        """Return the result as JSON-able dicts."""
        d = {'label': self.label, 'values': dict(self.values), 'objectives': dict(self.objectives),
             'aggregates': dict(self.aggregates), 'static': dict(self.static),
             'excess_hits': self.excess_hits, 'feasible': self.excess_hits == 0}
        if with_evaluations:
            d['evaluations'] = [dict(e) for e in self.evaluations]
        return d


def aggregate(problem: Problem, values: Mapping[str, float], metrics: Sequence[dict]
              ) -> DesignResult:
    """Combine the evaluations of one design into its criteria.

    Weights: posture mix × equal subjects × case weights, normalised within each kind.
    """
    kinds = {c.name: c for c in problem.cases}
    evals = []
    for (case, posture, subject), m in zip(problem.evaluation_keys(), metrics, strict=True):
        e = {'case': case, 'kind': kinds[case].kind, 'posture': posture, 'subject': subject}
        e.update(m)
        evals.append(e)

    def wmean(kind: str, key: str) -> float:
        num = den = 0.0
        for e in evals:
            if e['kind'] == kind:
                w = kinds[e['case']].weight * problem.posture_mix[e['posture']]
                num += w * e[key]
                den += w
        return num / den if den else math.nan

    static = problem.static_strength(values)
    obj = {'SEAT1': wmean('ride', 'SEAT1')}
    if 'shock_SEAT_vdv' in problem.objectives:
        obj['shock_SEAT_vdv'] = wmean('shock', 'SEAT_vdv')
    obj['static_travel_m'] = static['travel_m']
    agg = {'SEAT2': wmean('ride', 'SEAT2'),
           'ride_end_stop_hits': sum(e['end_stop_hits'] for e in evals if e['kind'] == 'ride'),
           'shock_end_stop_hits': sum(e['end_stop_hits'] for e in evals if e['kind'] == 'shock'),
           'peak_travel_m': max(e['peak_travel_m'] for e in evals)}
    if 'shock_SEAT_vdv' in problem.objectives:
        agg['shock_peak_accel'] = wmean('shock', 'lower_body_peak_accel')
    return DesignResult(dict(values), evals, obj, agg, static)


class Evaluator:
    """Evaluate designs of a :class:`Problem` and remember every result (the archive).

    The runs go through :func:`seat_twin.campaign.run_tasks`.

    Use as a context manager: it opens one Dask client (local cluster of ``workers`` processes,
    or ``scheduler``) for all generations and scatters the recordings to it once;
    ``workers=0`` runs serially in this process.

    Parameters
    ----------
    problem : Problem
    records : dict
        Case name -> :class:`~seat_twin.design.loadcases.Record`.
    workers : int, optional
        0 = serial; None = every core; N = a local cluster of N processes.
    scheduler : str, optional
        Address of an existing Dask scheduler.
    evaluations_per_task : int, optional
        Evaluations grouped into one task (default: all those of one design).
    client : distributed.Client, optional
        An open client to use (not closed on exit) instead of a new cluster.
    """

    def __init__(self, problem: Problem, records: Mapping[str, Record], *,
                 workers: int | None = None, scheduler: str | None = None,
                 evaluations_per_task: int | None = None, client: Any = None) -> None:
        missing = [c.name for c in problem.cases if c.name not in records]
        if missing:
            raise ParameterError(f'no recording for load case(s) {missing}', quantity='rides')
        self.problem = problem
        self.records = {c.name: (records[c.name].values, records[c.name].fs_hz)
                        for c in problem.cases}
        self.workers, self.scheduler = workers, scheduler
        n_eval = len(problem.evaluation_keys())
        self.per_task = (n_eval if evaluations_per_task is None
                         else max(1, int(evaluations_per_task)))
        self.archive: dict[tuple, DesignResult] = {}
        self.order: list[tuple] = []
        self.n_evaluations = 0
        self.eval_seconds = 0.0
        self._client = client
        self._own_client = client is None
        self._ctx = None
        self._shared = None

    @property
    def serial(self) -> bool:
        """True when the runs are made in this process."""
        return self.workers == 0 and not self.scheduler and not self._client

    def __enter__(self) -> 'Evaluator':
        if self.serial:
            self._shared = {'records': self.records}
        else:
            from seat_twin.campaign import dask_client

            if self._own_client:
                self._ctx = dask_client(self.workers, self.scheduler)
                self._client = self._ctx.__enter__()
            # one future for the whole dict: sent to every worker once, reused by every task
            # (hash=False: a unique key, so that a later search on the same client scattering
            # the same recordings cannot have them released under it)
            self._shared = {'records': self._client.scatter([self.records], broadcast=True,
                                                            hash=False)[0]}
        return self

    def __exit__(self, *exc) -> None:
        if self._ctx is not None:
            self._ctx.__exit__(*exc)
            self._ctx = self._client = None

    @staticmethod
    def key(values: Mapping[str, float]) -> tuple:
        """Archive key of a design (its variables, exactly)."""
        return tuple(float(values[v.name]) for v in VARIABLES)

    def evaluate(self, designs: Sequence[Mapping[str, float]]) -> list[DesignResult]:
        """Return the results of ``designs`` (each a dict of every variable).

        Designs not in the archive yet are run in one campaign and archived.
        """
        from seat_twin.campaign import run_tasks

        if self._shared is None:
            raise RuntimeError('Evaluator must be used as a context manager')
        todo, seen = [], set()
        for d in designs:
            k = self.key(d)
            if k not in self.archive and k not in seen:
                seen.add(k)
                todo.append(dict(d))
        if todo:
            tasks, owner = [], []
            for i, d in enumerate(todo):
                ev = self.problem.evaluation_params(d)
                for j in range(0, len(ev), self.per_task):
                    tasks.append(ev[j:j + self.per_task])
                    owner.append(i)
            t0 = time.perf_counter()
            results = run_tasks(evaluate_chunk, tasks, shared=self._shared, workers=0,
                                client=self._client)
            self.eval_seconds += time.perf_counter() - t0
            metrics: list[list] = [[] for _ in todo]
            for i, r in zip(owner, results, strict=True):
                metrics[i].extend(r)
            for d, m in zip(todo, metrics, strict=True):
                res = aggregate(self.problem, d, m)
                k = self.key(d)
                self.archive[k] = res
                self.order.append(k)
                self.n_evaluations += len(m)
        return [self.archive[self.key(d)] for d in designs]


# ----------------------------------------------------------------------------- front
def pareto_mask(F: np.ndarray) -> np.ndarray:
    """Non-dominated rows of ``F`` (n, m), all objectives minimised.

    Row i is dominated when some row j is ≤ in every objective and < in one.
    """
    F = np.asarray(F, dtype=float)
    if F.shape[0] == 0:
        return np.zeros(0, bool)
    le = np.all(F[:, None, :] <= F[None, :, :], axis=2)
    lt = np.any(F[:, None, :] < F[None, :, :], axis=2)
    dominated = np.any(le & lt, axis=0)
    return ~dominated


def sweep_weights(n_objectives: int, n: int) -> np.ndarray:
    """Return ``n`` weight vectors on the simplex.

    The centre first, then a Das–Dennis lattice (divisions 4) with zero weights raised to
    0.1, ordered by distance from the centre (ties by lattice order).

    Returns
    -------
    numpy.ndarray, shape (n, n_objectives)
    """
    if n < 1:
        raise ParameterError(f'sweeps must be >= 1, got {n}', quantity='sweeps')
    m = n_objectives
    pts = [np.full(m, 1.0 / m)]
    lattice = []

    def rec(prefix, left):
        if len(prefix) == m - 1:
            lattice.append(prefix + [left])
            return
        for k in range(left + 1):
            rec(prefix + [k], left - k)
    rec([], 4)
    lat = np.array(lattice, float) / 4.0
    lat = np.where(lat == 0, 0.1, lat)
    lat /= lat.sum(axis=1, keepdims=True)
    d = np.linalg.norm(lat - pts[0], axis=1)
    for i in np.argsort(d, kind='stable'):
        if not np.allclose(lat[i], pts[0]):
            pts.append(lat[i])
    pts = np.array(pts)
    if n > len(pts):
        raise ParameterError(f'sweeps: at most {len(pts)} weight vectors for {m} objectives',
                             quantity='sweeps')
    return pts[:n]


@dataclass
class OptimisationResult:
    """Outcome of :func:`optimise`; :meth:`to_dict` is the JSON report."""

    problem: Problem
    references: dict
    archive: list
    front: list
    recommended: DesignResult | None
    method: dict
    timing: dict
    history: list

    def to_dict(self) -> dict:
        """Return the JSON report (problem, references, front, recommended design, ...)."""
        from seat_twin.design.constraints import DesignConditions
        from seat_twin.design.diagram import evaluate_design

        prob = self.problem
        orig, paper = self.references['original'], self.references['paper']

        def ratios(r: DesignResult, ref: DesignResult) -> dict:
            return {k: (r.objectives[k] / ref.objectives[k] if ref.objectives[k] else math.nan)
                    for k in r.objectives}

        def paper_comparison(r: DesignResult) -> dict:
            hp, hr = paper.hits(), r.hits()
            worse = [{'case': k[0], 'posture': k[1], 'subject': k[2], 'hits': hr[k],
                      'paper_hits': hp[k]} for k in hr if hr[k] > hp[k]]
            seat1 = r.objectives['SEAT1'] / paper.objectives['SEAT1']
            static_ok = r.static['travel_m'] <= paper.static['travel_m'] + 1e-12
            return {'SEAT1_ratio': seat1, 'static_travel_no_worse': static_ok,
                    'hits_worse_than_paper': worse,
                    'beats_paper': bool(static_ok and not worse and seat1 <= 0.95)}

        def section_5_2(r: DesignResult) -> dict:
            d = evaluate_design(prob.params, r.values['ks'], r.values['cs'],
                                DesignConditions(stroke_m=r.values['stroke']))
            return {'feasible': d.feasible, 'worst_normalised_margin': d.worst_normalised_margin,
                    'predicted_SEAT1': d.predicted_seat1, 'violations': d.violations,
                    'conditions': 'linear model, 1.6 Hz, 1.1 m/s2 rms, stroke = the design\'s, '
                                  'backrest force < 100 N (reference only)'}

        def full(r: DesignResult, evals: bool = True) -> dict:
            d = r.to_dict(with_evaluations=evals)
            d['vs_original'] = ratios(r, orig)
            d['vs_paper'] = ratios(r, paper)
            d['paper_comparison'] = paper_comparison(r)
            d['section_5_2'] = section_5_2(r)
            return d

        front = [full(r) for r in self.front]
        beating = [i for i, d in enumerate(front) if d['paper_comparison']['beats_paper']]
        best = min(beating, key=lambda i: front[i]['objectives']['SEAT1']) if beating else None
        rec = None
        if self.recommended is not None:
            rec = full(self.recommended)
            rec['front_index'] = self.front.index(self.recommended)
            rec['margins'] = recommended_margins(self.recommended, orig, paper, prob)
        return {
            'problem': prob.describe(),
            'method': self.method,
            'references': {'original': full(orig), 'paper': full(paper),
                           'paper_note': 'the issue\'s statement of the proposal: 3400 N/m, '
                                         '600 N.s/m, friction 0.07, ±13 mm (§5.2 pairs 3400/600 '
                                         'with ±20 mm); buffers as the original'},
            'n_designs_evaluated': len(self.archive),
            'n_evaluations': sum(len(r.evaluations) for r in self.archive),
            'front': front,
            'recommended': rec,
            'front_beating_paper': beating,
            'best_beating_paper': best,
            'archive': [{'values': r.values, 'objectives': r.objectives,
                         'excess_hits': r.excess_hits} for r in self.archive],
            'history': self.history,
            'timing': self.timing,
        }


def recommended_margins(r: DesignResult, orig: DesignResult, paper: DesignResult,
                        prob: Problem) -> dict:
    """Return the margins of a design.

    Static travel to its allowed value, criteria to the original and the paper's proposal
    (relative: 1 − design/reference, > 0 = better), fewest end-stop hits spared against each
    reference over the evaluations (≥ 0 = never more hits).
    """
    def rel(ref: DesignResult) -> dict:
        return {k: (1.0 - r.objectives[k] / ref.objectives[k]) if ref.objectives[k] else math.nan
                for k in r.objectives}

    def hits_margin(ref: DesignResult) -> int:
        hr, hf = r.hits(), ref.hits()
        return min(hf[k] - hr[k] for k in hr)

    return {'static_travel_margin_m': r.static['margin_m'],
            'relative_to_original': rel(orig), 'relative_to_paper': rel(paper),
            'end_stop_hits_margin_vs_original': hits_margin(orig),
            'end_stop_hits_margin_vs_paper': hits_margin(paper)}


def choose_compromise(front: Sequence[DesignResult], objectives: Sequence[str],
                      allowed_travel_m: float) -> DesignResult | None:
    """Choose the recommended compromise on a front.

    The design closest (Euclidean) to the ideal point in objectives normalised over the front,
    among the feasible designs within the allowed static travel (or all feasible ones
    if none is, or the whole front if none is feasible).
    """
    if not front:
        return None
    pool = [r for r in front if r.excess_hits == 0] or list(front)
    within = [r for r in pool if r.static['travel_m'] <= allowed_travel_m]
    pool = within or pool
    F = np.array([[r.objectives[k] for k in objectives] for r in front])
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    G = np.array([[r.objectives[k] for k in objectives] for r in pool])
    d = np.linalg.norm((G - lo) / span, axis=1)
    return pool[int(np.argmin(d))]


def _excess_hits(r: DesignResult, ref: DesignResult | None) -> int:
    if ref is None:
        return 0
    hf = ref.hits()
    return int(sum(max(0, h - hf[k]) for k, h in r.hits().items()))


def optimise(problem: Problem, records: Mapping[str, Record], *, seed: int = 0,
             sweeps: int = 5, popsize: int = 3, generations: int = 5,
             workers: int | None = None, scheduler: str | None = None,
             evaluations_per_task: int | None = None,
             progress: Callable[[dict], None] | None = None) -> OptimisationResult:
    """Search the Pareto front of ``problem`` (method in the module docstring).

    Parameters
    ----------
    problem : Problem
    records : dict
        Case name -> Record (:func:`seat_twin.design.loadcases.load_records`).
    seed : int
        Seed of the differential evolution (sweep k uses ``seed + k``).
    sweeps : int
        Number of weight vectors (:func:`sweep_weights`).
    popsize : int
        DE population = ``popsize`` × number of free variables (at least 5).
    generations : int
        DE generations per sweep (``maxiter``).
    workers, scheduler, evaluations_per_task
        As :class:`Evaluator`.
    progress : callable, optional
        Called with a dict (sweep, generation, designs, evaluations, front size, elapsed s)
        after every generation.

    Returns
    -------
    OptimisationResult
    """
    from scipy.optimize import differential_evolution

    if generations < 0 or popsize < 1:
        raise ParameterError(f'generations must be >= 0 and popsize >= 1, got {generations}, '
                             f'{popsize}', quantity='generations')
    bounds = problem.bounds
    free = bounds.free
    objectives = problem.objectives
    weights = sweep_weights(len(objectives), sweeps)
    t_start = time.perf_counter()
    history: list[dict] = []
    with Evaluator(problem, records, workers=workers, scheduler=scheduler,
                   evaluations_per_task=evaluations_per_task) as ev:
        original = design_values(problem.params)
        paper = design_values(problem.params, **PAPER_PROPOSAL)
        orig_r, paper_r = ev.evaluate([original, paper])
        refs = {'original': orig_r, 'paper': paper_r}
        hits_ref = refs.get(problem.hits_reference) if problem.hits_reference else None
        scale = np.array([orig_r.objectives[k] if orig_r.objectives[k] > 0 else 1e-3
                          for k in objectives])
        if not free:
            raise ParameterError('every design variable is fixed: nothing to optimise',
                                 quantity='bounds')

        def scalar(r: DesignResult, w: np.ndarray) -> float:
            f = np.array([r.objectives[k] for k in objectives]) / scale
            g = float(np.max(w * f) + CHEBYSHEV_AUGMENT * np.sum(w * f))
            return g + HIT_PENALTY * _excess_hits(r, hits_ref)

        n_pop = max(5, popsize * len(free))
        de_bounds = [bounds.ranges[n] for n in free]
        for k, w in enumerate(weights):
            state = {'generation': 0}

            def fmap(func, xs, _w=w, _k=k, _state=state):
                xs = [np.asarray(x, float) for x in xs]
                ev.evaluate([bounds.values(x) for x in xs])
                history.append({'sweep': _k + 1, 'generation': _state['generation'],
                                'designs': len(ev.archive), 'evaluations': ev.n_evaluations,
                                'elapsed_s': time.perf_counter() - t_start})
                if progress is not None:
                    progress(dict(history[-1], sweeps=len(weights), generations=generations,
                                  front=int(_front_size(ev, objectives, hits_ref))))
                _state['generation'] += 1
                return [func(x) for x in xs]

            def objective(x, _w=w):
                return scalar(ev.evaluate([bounds.values(x)])[0], _w)

            init: Any = 'latinhypercube'
            if k > 0:
                inside = [ev.archive[key] for key in ev.order
                          if bounds.contains(ev.archive[key].values)]
                inside.sort(key=lambda r, _w=w: scalar(r, _w))
                pts = [bounds.vector(r.values) for r in inside[:n_pop]]
                if len(pts) >= n_pop:
                    init = np.array(pts)
            differential_evolution(objective, de_bounds, maxiter=generations, popsize=popsize,
                                   init=init, rng=int(seed) + k, polish=False, tol=0.0,
                                   updating='deferred', workers=fmap, mutation=(0.5, 1.0),
                                   recombination=0.7)
        # the front is searched within the bounds: references outside them stay references
        archive = [ev.archive[key] for key in ev.order if bounds.contains(ev.archive[key].values)]
        for r in archive:
            r.excess_hits = _excess_hits(r, hits_ref)
        front = pareto_front(archive, objectives)
        recommended = choose_compromise(front, objectives, problem.static.allowed_travel_m)
        timing = {'elapsed_s': time.perf_counter() - t_start, 'evaluation_s': ev.eval_seconds,
                  'evaluations': ev.n_evaluations, 'designs': len(ev.archive),
                  'workers': 'serial' if ev.serial else (scheduler or workers or 'all cores')}
    method = {'name': 'scalarisation sweep (augmented Chebyshev) x scipy differential_evolution, '
                      'archive of every evaluated design, constraint-domination front',
              'seed': int(seed), 'sweeps': len(weights), 'weights': weights.tolist(),
              'popsize_per_variable': popsize, 'population': n_pop, 'generations': generations,
              'free_variables': list(free), 'normalisation': 'objectives / original design',
              'hit_penalty': HIT_PENALTY, 'chebyshev_augment': CHEBYSHEV_AUGMENT,
              'twin': 'seat_twin.graph.chain.simulate_record (stick-slip stepper, ISO 2631-1)'}
    return OptimisationResult(problem, refs, archive, front, recommended, method, timing, history)


def pareto_front(results: Sequence[DesignResult], objectives: Sequence[str]
                 ) -> list[DesignResult]:
    """Return the constraint-domination front, sorted by SEAT1.

    The non-dominated feasible designs (``excess_hits`` 0), or, when none is feasible, the
    non-dominated ones among those with the fewest excess hits.
    """
    if not results:
        return []
    least = min(r.excess_hits for r in results)
    pool = [r for r in results if r.excess_hits == least]
    F = np.array([[r.objectives[k] for k in objectives] for r in pool])
    mask = pareto_mask(F)
    front = [r for r, m in zip(pool, mask, strict=True) if m]
    return sorted(front, key=lambda r: r.objectives['SEAT1'])


def _front_size(ev: Evaluator, objectives, hits_ref) -> int:
    rs = [r for r in ev.archive.values() if ev.problem.bounds.contains(r.values)]
    for r in rs:
        r.excess_hits = _excess_hits(r, hits_ref)
    return len(pareto_front(rs, objectives))


__all__ = ['VARIABLES', 'Variable', 'Bounds', 'PAPER_PROPOSAL', 'OBJECTIVES', 'StaticLoad',
           'static_travel', 'run_metrics', 'evaluate_chunk', 'Problem', 'DesignResult',
           'aggregate', 'Evaluator', 'pareto_mask', 'pareto_front', 'sweep_weights',
           'choose_compromise', 'recommended_margins', 'optimise', 'OptimisationResult',
           'design_values', 'design_label', 'apply_design']
