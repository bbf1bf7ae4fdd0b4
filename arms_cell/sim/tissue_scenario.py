"""One short cutting scenario on a tissue alone, to compare the backends on the same task.

The pulling tool holds the set force with an admittance law v = g (F_set − F) (no arm), the
object is pulled for ``pull_time``, then a knife sweeps the top layer of links along x at
``cut_speed``, following the current guide line (the intact top links' midpoints, as a
perfect camera sees them) just below the top, and the pull goes on for ``hold_time``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from arms_cell.sim.tissue_model import TissueModel


@dataclass(frozen=True)
class ScenarioFigures:
    """What the scenario measured (SI units)."""

    step_cost_s: float  # wall time per period, the tissue's step (and world step) only
    dt: float  # s, the period
    guide_line_drift_m: float  # mean |Δy| of a top link's midpoint from t = 0 to its cut
    valley_opening_m: float  # mean (y_B − y_A − rest length) over the top links at the end
    grip_displacement_m: float  # y travel of the grip from t = 0 to the end
    pulling_force_n: float  # y force of the grip at the end
    links_cut: int
    links_broken: int
    top_links: int

    @property
    def real_time_factor(self) -> float:
        """Simulated time over wall time."""
        return self.dt / self.step_cost_s


def run_cutting_scenario(tissue: TissueModel, dt: float = 1e-3, force_set: float = 100.0,
                         pull_time: float = 0.4, cut_speed: float = 0.5, hold_time: float = 0.2,
                         admittance: float = 1e-2) -> ScenarioFigures:
    """Pull, cut the top links, hold (module doc); ``force_set`` in N along +y, ``admittance`` in m/(N s)."""
    geometry = tissue.params.geometry
    top = np.flatnonzero(np.isclose(tissue.nominal_positions[tissue.link_nodes[:, 0], 2], geometry.top))
    order = top[np.argsort(tissue.nominal_positions[tissue.link_nodes[top, 0], 0])]
    rest_mid = tissue.link_endpoints()[order].mean(axis=1)
    drift_at_cut = np.full(order.size, np.nan)
    target = np.array([0.0, force_set, 0.0])
    tool = tissue.attachment_position()
    start = tool.copy()
    velocity = np.zeros(3)
    force = np.zeros(3)
    x_start, x_end = geometry.x_min - 0.01, geometry.x_max + 0.01
    cut_steps = round((x_end - x_start) / (cut_speed * dt))
    phases = [("pull", round(pull_time / dt)), ("cut", cut_steps), ("hold", round(hold_time / dt))]
    tissue.lift_knife()
    wall = 0.0
    for phase, steps in phases:
        for k in range(steps):
            began = time.perf_counter()
            force = tissue.step(dt, tool, velocity)
            wall += time.perf_counter() - began
            velocity = admittance * (target - force)
            tool = tool + velocity * dt
            if phase != "cut":
                continue
            mid = tissue.link_endpoints()[order].mean(axis=1)
            intact = tissue.intact[order]
            knife_x = x_start + (k + 1) * cut_speed * dt
            line = mid[intact] if intact.any() else mid
            knife = [knife_x, float(np.interp(knife_x, line[:, 0], line[:, 1])), geometry.top - 5e-4]
            newly = np.isin(order, tissue.cut(knife))
            drift_at_cut[newly] = np.abs(mid[newly, 1] - rest_mid[newly, 1])
    ends = tissue.link_endpoints()[order]
    opening = ends[:, 1, 1] - ends[:, 0, 1] - tissue.link_rest_length[order]
    steps_total = sum(steps for _, steps in phases)
    return ScenarioFigures(
        step_cost_s=wall / steps_total, dt=dt,
        guide_line_drift_m=float(np.nanmean(drift_at_cut)) if np.isfinite(drift_at_cut).any() else float("nan"),
        valley_opening_m=float(opening.mean()), grip_displacement_m=float(tissue.attachment_position()[1] - start[1]),
        pulling_force_n=float(force[1]), links_cut=len(tissue.cut_events), links_broken=len(tissue.break_events),
        top_links=int(order.size))
