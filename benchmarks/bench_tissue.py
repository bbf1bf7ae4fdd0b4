"""Cost of one 1 ms control period of the tissue, with the pulling coupling and the knife active.

Each period: ``LatticeTissue.step`` (all substeps, the tool coupling pulling B) and ``.cut``
(every link tested by conditions (3)–(6), swept, plus the muscle-damage check) with the
knife moving along the guide line at z = 0.33 m. Prints the median cost per period for
several resolutions and both stepping kernels, the tissue's real-time factor, and the scene's
estimated one with the PyBullet arms (about 0.05 ms per period, DESIGN.md).

    .venv/bin/python benchmarks/bench_tissue.py [--periods 2000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from arms_cell.config.files import flatten
from arms_cell.config.tissue import TissueParams
from arms_cell.sim.lattice_tissue import LatticeTissue

PERIOD = 1e-3  # s
ARMS_COST = 0.05e-3  # s per period, PyBullet with the two arms (measured, DESIGN.md)
MESHES = [(13, 5, 4), (16, 6, 5), (19, 7, 6), (22, 8, 7)]  # nodes per muscle (x, y, z)


def make_tissue(mesh: tuple[int, int, int], backend: str) -> LatticeTissue:
    """A tissue at this resolution whose substeps only stability limits (max_substep = the period)."""
    groups = {"mesh": dict(zip(("nodes_x", "nodes_y", "nodes_z"), mesh)),
              "integration": {"kernel": backend, "max_substep": PERIOD}}
    return LatticeTissue(TissueParams.from_values(flatten(groups, "tissue."), "tissue"))


def time_periods(tissue: LatticeTissue, periods: int) -> tuple[float, float]:
    """Median wall time (s) of step() and of cut() per period."""
    geometry = tissue.params.geometry
    tool = np.array(tissue.params.attachment.point)
    tool_velocity = np.array([0.0, 0.01, 0.0])  # m/s: the pull opens the valley slowly
    step_times, cut_times = [], []
    for i in range(periods):
        x = geometry.x_min + (geometry.x_max - geometry.x_min) * i / periods
        t0 = time.perf_counter()
        tissue.step(PERIOD, tool + tool_velocity * i * PERIOD, tool_velocity)
        t1 = time.perf_counter()
        tissue.cut([x, geometry.surface_y_at(x, 0.33), 0.3295], passage=1)
        t2 = time.perf_counter()
        step_times.append(t1 - t0)
        cut_times.append(t2 - t1)
    return float(np.median(step_times)), float(np.median(cut_times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=2000, help="periods timed per case (numba)")
    args = parser.parse_args()
    print(f"{'mesh':>12} {'nodes':>6} {'springs':>7} {'links':>5} {'sub':>3} {'kernel':>6} "
          f"{'step ms':>8} {'cut ms':>7} {'total ms':>8} {'tissue RTF':>10} {'scene RTF':>9}")
    for mesh in MESHES:
        for backend, periods in (("numba", args.periods), ("numpy", max(50, args.periods // 10))):
            tissue = make_tissue(mesh, backend)
            tissue.step(PERIOD)  # compile / warm up
            step, cut = time_periods(tissue, periods)
            total = step + cut
            substeps = tissue.substeps(PERIOD)
            print(f"{'x'.join(map(str, mesh)):>12} {tissue.n_nodes:>6} {tissue.n_springs:>7} {tissue.n_links:>5} "
                  f"{substeps:>3} {backend:>6} {step * 1e3:>8.3f} {cut * 1e3:>7.3f} {total * 1e3:>8.3f} "
                  f"{PERIOD / total:>10.2f} {PERIOD / (total + ARMS_COST):>9.2f}")


if __name__ == "__main__":
    main()
