"""Cost of one control period of the whole scene, and of the whole cell in one process.

Scene: both LWRs in PyBullet under (gravity-compensating) joint torques, the tissue with the
pulling coupling, and the knife tested against every intact link, for several tissue
resolutions. Cell: the in-process runner of experiment 2 (scene + camera + both controllers
+ supervisor) at the default resolution. Prints median costs and real-time factors.

    python benchmarks/bench_scene.py [--periods 3000]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from arms_cell.cell.runner import InProcessCell
from arms_cell.config import CellParams, load_cell_params
from arms_cell.sim.scene import Scene

MESHES = [(13, 5, 4), (16, 6, 5), (19, 7, 6)]  # nodes per muscle (x, y, z); 16x6x5 is the default


def bench_scene(mesh: tuple[int, int, int], periods: int) -> tuple[int, float]:
    """The scene on this mesh (the substep is chosen for it); nodes and median s per period."""
    params = load_cell_params(assignments=[f"tissue.mesh.nodes_{axis}={n}" for axis, n in zip("xyz", mesh)])
    scene = Scene(params)
    torques = {arm: model.gravity(scene.reading(arm).q) for arm, model in scene.models.items()}
    costs = []
    for _ in range(periods):
        start = time.perf_counter()
        scene.step(torques, passage=0)
        costs.append(time.perf_counter() - start)
    nodes = scene.tissue.n_nodes
    scene.close()
    return nodes, statistics.median(costs[periods // 10:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=3000)
    args = parser.parse_args()
    params = CellParams()
    period = params.dt
    print(f"scene alone (arms + tissue + cutting), control period {period * 1e3:g} ms, median of {args.periods}")
    print(f"{'mesh':>10} {'nodes':>6} {'ms/period':>10} {'real-time x':>12}")
    for mesh in MESHES:
        nodes, cost = bench_scene(mesh, args.periods)
        print(f"{'x'.join(map(str, mesh)):>10} {nodes:6d} {cost * 1e3:10.3f} {period / cost:12.2f}")
    cell = InProcessCell(params)
    for _ in range(500):  # past the start-up
        cell.step()
    start = time.perf_counter()
    for _ in range(args.periods):
        cell.step()
    wall = time.perf_counter() - start
    print(f"in-process cell (experiment 2, default mesh): {wall / args.periods * 1e3:.3f} ms/period, "
          f"real-time x{args.periods * period / wall:.2f}")


if __name__ == "__main__":
    np.seterr(all="raise")
    main()
