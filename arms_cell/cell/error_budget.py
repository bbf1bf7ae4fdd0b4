"""Where the knife's error to the valley comes from, period by period (in-process runs).

At each period of a passage's cut (the knife at x_k, y_k; the valley's midline y_v(x) from
:mod:`arms_cell.sim.valley`; the planned line y^d(x); the correction Δy of eq. (19) in the set
point, 0 in experiment 1), the error splits exactly as

    y_k − y_v(x_k) = [y_k − (y^d(x_k) + Δy)]          tracking: the knife against its set point
                   + [y^d(x_k) + Δy − y_v(x_k)]       set point: where the set point is, at x_k

The set point's error is what the correction Δy misses of how far the valley has moved from
the planned line at the knife since the passage was planned (its *offset*):

    y^d(x_k) + Δy − y_v(x_k) = Δy − [y_v(x_k) − y^d(x_k)]     correction − offset

(in experiment 1, Δy = 0: the set point's error is the offset, the valley's own motion).
And, with the correction on, the set point's part splits again at the point the correction
measures, x_a = x_k + L along the travel (L = ``correction_lookahead`` with the camera's image
line, read ahead of the knife; L = 0 with the geometric line of the level cut, read at the knife):

    y^d(x_k) + Δy − y_v(x_k) = [(y_v − y^d)(x_a) − (y_v − y^d)(x_k)]   shape: the valley's offset
                                                                        from the plan is not the
                                                                        same at x_a as at x_k
                             + [Δy − (y_v − y^d)(x_a)]                 measurement: what Δy misses
                                                                        of the true offset at x_a
                                                                        (noise, the lines' age,
                                                                        the seen line's bias)

With ``correction_shape`` (the default) Δy already carries the shape back to the knife, so the
shape and measurement terms largely cancel: their sum, the set point's error, is what remains.
The seen line's own bias is reported beside them: y_g − y_v at the point of the latest line the
correction reads (within ``correction_level_band`` of the knife's level). All are differences in
y (m; the summary's tracking error is the distance, these divided by √(1 + slope²)), over the
periods of the cut phase where the valley is defined at x_k (and at x_a for the split).
``benchmarks/error_budget.py`` prints the table for any configuration.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from arms_cell.cell.periods import Period
from arms_cell.control.computed_torque import guide_y_at
from arms_cell.control.trajectory import PassageTrajectory
from arms_cell.sim.valley import midline_at
from arms_cell.supervisor.passages import Phase

if TYPE_CHECKING:
    from arms_cell.cell.runner import InProcessCell

#: The terms of the budget, in the order the table gives them.
TERMS = ("error", "tracking", "set_point", "correction", "offset", "shape", "measurement", "line_bias")


@dataclass(frozen=True)
class TermFigures:
    """One term over one passage (m)."""

    samples: int
    rms: float
    max_abs: float
    mean: float

    @classmethod
    def of(cls, values: list[float]) -> TermFigures:
        v = np.asarray(values, dtype=float)
        if v.size == 0:
            return cls(0, np.nan, np.nan, np.nan)
        return cls(int(v.size), float(np.sqrt(np.mean(v ** 2))), float(np.max(np.abs(v))), float(np.mean(v)))


class ErrorBudget:
    """A :class:`~arms_cell.cell.periods.PeriodObserver` that splits the knife's error (module
    docstring) at every period of every passage's cut."""

    def __init__(self) -> None:
        self._values: dict[int, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))

    def period(self, cell: InProcessCell, period: Period) -> None:
        decision = period.decision
        motion = decision.segment.motion
        if decision.phase is not Phase.CUT or not isinstance(motion, PassageTrajectory):
            return
        scene = cell.scene
        faces = scene.valley_faces() if scene.passage == decision.passage else None
        if faces is None:
            return
        x_k, y_k = float(period.cutting.position[0]), float(period.cutting.position[1])
        valley_k = midline_at(*faces, x_k)
        if valley_k is None:
            return
        target = period.cutting.target.position
        delta = float(target[1]) - motion.planned_y_at(float(target[0]))
        set_point = motion.planned_y_at(x_k) + delta
        terms = self._values[decision.passage]
        terms["error"].append(y_k - valley_k)
        terms["tracking"].append(y_k - set_point)
        terms["set_point"].append(set_point - valley_k)
        terms["correction"].append(delta)
        terms["offset"].append(valley_k - motion.planned_y_at(x_k))
        params = cell.params.cutting_controller
        if not params.online_correction:
            return
        lookahead = params.correction_lookahead
        x_a = cell.cutting.controller.reading_x(x_k, motion.direction)
        valley_a = midline_at(*faces, x_a)
        if valley_a is not None:
            offset_a = valley_a - motion.planned_y_at(x_a)
            terms["shape"].append(offset_a - (valley_k - motion.planned_y_at(x_k)))
            terms["measurement"].append(delta - offset_a)
        line, _ = cell.lines.line_for(period.step)
        if line is not None:
            seen = guide_y_at(line, x_a, float(target[2]), params.correction_level_band, lookahead)
            valley_seen = None if seen is None else midline_at(*faces, seen[0])
            if valley_seen is not None:
                terms["line_bias"].append(seen[1] - valley_seen)

    def figures(self) -> dict[int, dict[str, TermFigures]]:
        """Per passage (1-based), each term's figures (m)."""
        return {passage: {term: TermFigures.of(terms.get(term, [])) for term in TERMS}
                for passage, terms in sorted(self._values.items())}


def budget_table(figures: dict[int, dict[str, TermFigures]]) -> str:
    """The budget as a Markdown table: per passage, each term's RMS / max |·| / mean (mm)."""
    header = "| passage | " + " | ".join(f"{term} (mm)" for term in TERMS) + " |"
    lines = [header, "|" + " --- |" * (len(TERMS) + 1)]
    for passage, terms in figures.items():
        cells = [("–" if f.samples == 0 else f"{f.rms * 1e3:.2f} / {f.max_abs * 1e3:.2f} / {f.mean * 1e3:+.2f}")
                 for f in (terms[term] for term in TERMS)]
        lines.append(f"| {passage} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
