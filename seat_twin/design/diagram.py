"""The Ks–Cs design diagram of §5.2 / Fig. 12.

Its feasible region, the constraints that bound that region, and proposed designs.

A rectangular grid of suspension stiffness Ks [N/m] × damping Cs [N·s/m] is evaluated with
:func:`~seat_twin.design.constraints.evaluate_constraints` (one linear frequency-response call
per posture). From it:

- ``feasible`` — cells where all (constraint × posture) inequalities hold, and its fraction of the
  grid;
- ``binding`` — the (constraint, posture) pairs whose boundaries bound the feasible region: for
  every feasible cell and each of its (up to 4) grid neighbours that is infeasible, the pairs
  that hold in the cell and are violated in the neighbour cross between the two, i.e. their
  boundary line (margin 0) is a piece of the region's edge. Each pair is reported with the
  number of such edge crossings. The grid's own border is not a constraint and is not counted
  (``on_grid_border`` tells when the region touches it: it may extend beyond the searched range);
- two proposed designs among the feasible cells: ``max_margin`` — the largest worst-case
  normalised margin ``min over the twelve of (limit − value)/limit`` (the design farthest, in
  relative terms, from every boundary), and ``min_seat1`` — the lowest predicted SEAT1.

Predicted SEAT1 (choice documented in docs/design.md): at a stationary sinusoid of frequency f
the Wd weighting multiplies the lower-body and the seat-base accelerations by the same factor
|Wd(f)|, so SEAT1 = a_wd(lower body) / a_wd(seat base) = |T1(f)|, the lower-body
transmissibility of constraint 1 in the posture ``seat1_posture`` (default ``off``, the paper's
base model). No weighting filter is needed and the prediction is exact for the linear model at
the design frequency; a broadband ride is checked in the time domain by
:mod:`seat_twin.design.compare`.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from seat_twin.design.constraints import (
    ConstraintSet,
    DesignConditions,
    check_design_values,
    evaluate_constraints,
)
from seat_twin.errors import ParameterError
from seat_twin.model.params import TwinParams

#: Largest accepted grid (cells), to keep memory (≈ 1 kB per cell and posture) bounded.
MAX_GRID_CELLS = 4_000_000

#: The paper's letters for the lines bounding the region of Fig. 12.
PAPER_LINES = {(1, 'off'): 'a', (3, 'whole'): 'b', (3, 'off'): 'c'}


def grid_range(start: float, stop: float, step: float, quantity: str = 'range') -> np.ndarray:
    """``start, start+step, …, stop`` (inclusive within step/1e6), validated.

    Parameters
    ----------
    start, stop, step : float
        Grid limits and spacing (N/m for Ks, N·s/m for Cs).
    quantity : str
        Name of the grid in error messages (``'ks'``, ``'cs'``), also the error's ``quantity``.

    Returns
    -------
    numpy.ndarray
        The grid values.

    Raises
    ------
    ParameterError
        A negative start, non-finite values, step <= 0, stop < start (empty grid) or a grid
        larger than :data:`MAX_GRID_CELLS`.
    """
    def bad(msg: str) -> ParameterError:
        return ParameterError(f'{quantity} grid: {msg}', quantity=quantity)

    vals = (start, stop, step)
    if not all(isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v)
               for v in vals):
        raise bad(f'start, stop and step must be finite numbers, got {start!r}:{stop!r}:{step!r}')
    if start < 0:
        raise bad(f'start = {start} is negative; stiffness and damping must be >= 0')
    if stop < start:
        raise bad(f'empty grid, stop = {stop} < start = {start}')
    if step <= 0:
        raise bad(f'step must be > 0, got {step}')
    n = int(math.floor((stop - start) / step + 1e-6)) + 1
    if n > MAX_GRID_CELLS:
        raise bad(f'{n} points is too many (at most {MAX_GRID_CELLS})')
    return start + step * np.arange(n, dtype=float)


def parse_range(text: str, quantity: str) -> np.ndarray:
    """Parse ``"START:STOP:STEP"`` (or a single value ``"V"``) into a grid (:func:`grid_range`)."""
    parts = [s.strip() for s in str(text).split(':')]
    try:
        nums = [float(s) for s in parts]
    except ValueError:
        raise ParameterError(f'{quantity} grid: expected START:STOP:STEP numbers, got {text!r}',
                             quantity=quantity) from None
    if len(nums) == 1:
        return grid_range(nums[0], nums[0], 1.0, quantity)
    if len(nums) != 3:
        raise ParameterError(f'{quantity} grid: expected START:STOP:STEP (3 numbers), got '
                             f'{text!r}', quantity=quantity)
    return grid_range(*nums, quantity=quantity)


@dataclass(frozen=True)
class Design:
    """One suspension design evaluated against the constraints.

    ``margins`` is ``ConstraintSet.margins`` at the point; ``worst_normalised_margin`` the
    minimum over the inequalities [1] (> 0 ⇔ feasible); ``predicted_seat1`` = |T1| at the
    design frequency in ``seat1_posture``.
    """

    ks: float
    cs: float
    feasible: bool
    worst_normalised_margin: float
    predicted_seat1: float
    margins: dict
    violations: list
    criterion: str = ''
    on_grid_border: bool = False

    def to_dict(self) -> dict:
        """Return the design as a JSON-able dict.

        Keys ``ks`` [N/m], ``cs`` [N·s/m], ``feasible``, ``criterion``,
        ``worst_normalised_margin`` [1], ``predicted_SEAT1`` [1], ``on_grid_border``,
        ``margins`` (as :meth:`ConstraintSet.margins`) and ``violations`` (constraint, posture,
        value, limit of each violated inequality).
        """
        return {'ks': self.ks, 'cs': self.cs, 'feasible': self.feasible,
                'criterion': self.criterion,
                'worst_normalised_margin': self.worst_normalised_margin,
                'predicted_SEAT1': self.predicted_seat1, 'on_grid_border': self.on_grid_border,
                'margins': self.margins,
                'violations': [{k: v[k] for k in ('constraint', 'posture', 'value', 'limit')}
                               for v in self.violations]}


@dataclass(frozen=True)
class DesignDiagram:
    """Result of :func:`design_diagram` (arrays have shape ``(len(ks), len(cs))``)."""

    params: TwinParams
    conditions: DesignConditions
    ks: np.ndarray                  # (nk,) N/m
    cs: np.ndarray                  # (nc,) N·s/m
    constraints: ConstraintSet
    feasible: np.ndarray            # (nk, nc) bool
    worst_normalised_margin: np.ndarray   # (nk, nc)
    predicted_seat1: np.ndarray     # (nk, nc)
    seat1_posture: str
    binding: tuple[tuple[int, str, int], ...]   # (constraint, posture, n edge crossings)
    max_margin: Design | None
    min_seat1: Design | None

    @property
    def feasible_fraction(self) -> float:
        """Fraction of grid cells that satisfy every inequality [1]."""
        return float(self.feasible.mean())

    @property
    def region_on_grid_border(self) -> bool:
        """The feasible region touches the grid's border (it may continue outside)."""
        f = self.feasible
        return bool(f[0].any() or f[-1].any() or f[:, 0].any() or f[:, -1].any())

    def best_infeasible(self) -> Design | None:
        """With an empty region: the cell closest to feasibility (largest worst margin)."""
        if self.feasible.any():
            return None
        k = np.unravel_index(int(np.argmax(self.worst_normalised_margin)), self.feasible.shape)
        return self._design_at(k, 'closest to feasible (largest worst-case normalised margin)')

    def _design_at(self, index, criterion: str) -> Design:
        i, j = index
        border = i in (0, len(self.ks) - 1) or j in (0, len(self.cs) - 1)
        return Design(ks=float(self.ks[i]), cs=float(self.cs[j]),
                      feasible=bool(self.feasible[index]),
                      worst_normalised_margin=float(self.worst_normalised_margin[index]),
                      predicted_seat1=float(self.predicted_seat1[index]),
                      margins=self.constraints.margins(index),
                      violations=self.constraints.violations(index), criterion=criterion,
                      on_grid_border=bool(border and (len(self.ks) > 1 or len(self.cs) > 1)))


def binding_constraints(cset: ConstraintSet, feasible: np.ndarray
                        ) -> tuple[tuple[int, str, int], ...]:
    """Return the inequalities that bound the feasible region, most frequent first.

    Each is ``(constraint, posture, count)``: an inequality crossing between a feasible cell
    and an infeasible grid neighbour (4-neighbourhood), ``count`` such crossings; see the
    module doc.

    Raises
    ------
    ValueError
        ``feasible`` is not a 2-D (Ks x Cs) grid.
    """
    if feasible.ndim != 2:
        raise ValueError('binding_constraints needs a 2-D (Ks x Cs) grid')
    out = []
    for it in cset.items:
        sat = np.broadcast_to(it.satisfied, feasible.shape)
        n = 0
        for axis in (0, 1):
            a = [slice(None)] * 2
            b = [slice(None)] * 2
            a[axis], b[axis] = slice(None, -1), slice(1, None)
            a, b = tuple(a), tuple(b)
            # feasible cell next to a cell where this item is violated (so that cell is infeasible)
            n += int(np.count_nonzero(feasible[a] & ~sat[b]))
            n += int(np.count_nonzero(feasible[b] & ~sat[a]))
        if n:
            out.append((it.constraint, it.posture, n))
    out.sort(key=lambda t: (-t[2], t[0], t[1]))
    return tuple(out)


def design_diagram(params: TwinParams, ks, cs, conditions: DesignConditions | None = None, *,
                   seat1_posture: str = 'off') -> DesignDiagram:
    """Evaluate the §5.2 inequalities on the Ks × Cs grid and derive region and proposals.

    Parameters
    ----------
    params : model parameters (everything but Ks, Cs).
    ks : 1-D array, stiffness values [N/m], >= 0, non-empty.
    cs : 1-D array, damping values [N·s/m], >= 0, non-empty.
    conditions : frequency, amplitude, stroke, force limit, postures.
    seat1_posture : posture whose lower-body transmissibility predicts SEAT1.

    Returns
    -------
    DesignDiagram
    """
    ks, cs = check_design_values(ks, cs)
    if ks.ndim != 1 or cs.ndim != 1:
        raise ParameterError(f'ks and cs must be 1-D arrays, got shapes {ks.shape}, {cs.shape}')
    if ks.size * cs.size > MAX_GRID_CELLS:
        raise ParameterError(f'Ks x Cs grid: {ks.size} x {cs.size} cells is too many '
                             f'(at most {MAX_GRID_CELLS})', quantity='grid')
    cond = conditions or DesignConditions()
    cset = evaluate_constraints(params, ks[:, None], cs[None, :], cond)
    seat1 = _seat1_from(params, cset, cond, seat1_posture, ks[:, None], cs[None, :])
    feasible = cset.feasible
    worst = cset.worst_normalised_margin
    diag = DesignDiagram(params=params, conditions=cond, ks=ks, cs=cs, constraints=cset,
                         feasible=feasible, worst_normalised_margin=worst,
                         predicted_seat1=np.asarray(seat1), seat1_posture=seat1_posture,
                         binding=binding_constraints(cset, feasible), max_margin=None,
                         min_seat1=None)
    if feasible.any():
        k1 = np.unravel_index(int(np.argmax(np.where(feasible, worst, -np.inf))), feasible.shape)
        k2 = np.unravel_index(int(np.argmin(np.where(feasible, seat1, np.inf))), feasible.shape)
        diag = _replace(diag, max_margin=diag._design_at(
            k1, 'largest worst-case normalised margin'),
            min_seat1=diag._design_at(k2, f'lowest predicted SEAT1 (|T1| at {cond.freq_hz} Hz, '
                                          f'posture {seat1_posture})'))
    return diag


def _replace(d: DesignDiagram, **kw) -> DesignDiagram:
    return dataclasses.replace(d, **kw)


def _seat1_from(params, cset, cond, posture, ks, cs) -> np.ndarray:
    if posture in cond.postures:
        return np.asarray(cset.get(1, posture).value)
    return np.asarray(evaluate_constraints(
        params, ks, cs, DesignConditions(cond.freq_hz, cond.accel_rms, cond.stroke_m,
                                         cond.force_max_n, (posture,))).get(1, posture).value)


def evaluate_design(params: TwinParams, ks: float, cs: float,
                    conditions: DesignConditions | None = None, *,
                    seat1_posture: str = 'off') -> Design:
    """Evaluate one design (Ks [N/m], Cs [N·s/m]) exactly (not snapped to a grid)."""
    cond = conditions or DesignConditions()
    cset = evaluate_constraints(params, float(ks), float(cs), cond)
    seat1 = float(_seat1_from(params, cset, cond, seat1_posture, float(ks), float(cs)))
    return Design(ks=float(ks), cs=float(cs), feasible=bool(cset.feasible),
                  worst_normalised_margin=float(cset.worst_normalised_margin),
                  predicted_seat1=seat1, margins=cset.margins(()),
                  violations=cset.violations(()), criterion='evaluated')


def diagram_report(diag: DesignDiagram, evaluated: list[Design] = ()) -> dict:
    """Return the JSON-able summary of a diagram (keys of ``seat-twin design --json``)."""
    c = diag.conditions
    best = diag.max_margin
    return {
        'feasible_fraction': diag.feasible_fraction,
        'feasible_cells': int(diag.feasible.sum()),
        'grid': {'ks': [float(diag.ks[0]), float(diag.ks[-1]), int(diag.ks.size)],
                 'cs': [float(diag.cs[0]), float(diag.cs[-1]), int(diag.cs.size)]},
        'conditions': {'freq_hz': c.freq_hz, 'accel_rms': c.accel_rms,
                       'accel_amplitude': c.accel_amplitude,
                       'stroke_m': c.stroke_for(diag.params), 'force_max_n': c.force_max_n,
                       'postures': list(c.postures), 'seat1_posture': diag.seat1_posture},
        'proposed': None if best is None else best.to_dict(),
        'proposed_min_SEAT1': None if diag.min_seat1 is None else diag.min_seat1.to_dict(),
        'closest_to_feasible': None if diag.best_infeasible() is None
        else diag.best_infeasible().to_dict(),
        'region_on_grid_border': diag.region_on_grid_border,
        'evaluated': [e.to_dict() for e in evaluated],
        'binding': [{'constraint': c_, 'posture': p, 'edge_cells': n,
                     'paper_line': PAPER_LINES.get((c_, p))} for c_, p, n in diag.binding],
    }


__all__ = ['MAX_GRID_CELLS', 'PAPER_LINES', 'grid_range', 'parse_range', 'Design',
           'DesignDiagram', 'binding_constraints', 'design_diagram', 'evaluate_design',
           'diagram_report']
