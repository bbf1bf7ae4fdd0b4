"""Cost of one control period of the in-process cell, broken down, and its real-time factor.

For each control period (1, 2 and 5 ms by default) the in-process runner of experiment 2 runs
to ``--start`` s of sim time (the first passage's cut begins at about 1.1 s), and then over
``--duration`` s of sim time it is measured twice:

* plain: wall time and this thread's CPU time per period, and the real-time factors
  dt / wall and dt / CPU (on a shared machine the CPU figure is the steadier one: it is what
  the cell would run at with a core to itself);
* broken down: the same window again with each part of the period timed (CPU time) through
  wrappers around the runner's own calls: the scene's step (and, inside it, the tissue's step,
  the knife's cut test, the arms' torques, PyBullet's step and the arms' read-back), each
  controller, the supervisor (its update and the decision's encoding), the camera, the
  metrics (the true valley and the figures' sample); "runner" is the rest of
  :meth:`InProcessCell.step`. The wrappers add about a microsecond each.

    python benchmarks/bench_period.py [--periods-ms 1 2 5] [--start 1.0] [--duration 3.0] [--repeat 1]
"""

from __future__ import annotations

import argparse
import functools
import time
from collections import defaultdict

from arms_cell.cell.runner import InProcessCell
from arms_cell.config import load_cell_params
from bench_graph import instrument

Costs = dict[str, float]


def make_cell(period: float) -> InProcessCell:
    """Experiment 2 at the defaults but for the control period (s)."""
    return InProcessCell(load_cell_params(assignments=[f"sim.control_period={period}"], experiment=2))


def run_until(cell: InProcessCell, t_end: float) -> int:
    """Step the cell until sim time ``t_end`` (s) or its end; returns the number of periods."""
    steps = 0
    while cell.scene.time < t_end - 1e-9 and not cell.finished:
        cell.step()
        steps += 1
    return steps


def plain(period: float, start: float, duration: float) -> tuple[float, float]:
    """(wall s, CPU s) per period over the window."""
    cell = make_cell(period)
    run_until(cell, start)
    wall, cpu = time.perf_counter(), time.thread_time()
    steps = run_until(cell, start + duration)
    wall, cpu = time.perf_counter() - wall, time.thread_time() - cpu
    cell.scene.close()
    return wall / steps, cpu / steps


def broken_down(period: float, start: float, duration: float) -> tuple[Costs, Costs]:
    """(top-level parts, parts of the scene's step): CPU s per period over the window."""
    cell = make_cell(period)
    run_until(cell, start)
    top: Costs = defaultdict(float)
    inner: Costs = defaultdict(float)
    scene = cell.scene
    timed = functools.partial(instrument, clock=time.thread_time)  # CPU seconds
    timed(scene.tissue, "step", "tissue step", inner)
    timed(scene.tissue, "cut", "knife cut test", inner)
    timed(scene, "_read", "arms read-back", inner)
    timed(scene.client, "stepSimulation", "pybullet step", inner)
    for arm in scene.arms.values():
        timed(arm, "apply_torque", "arms torques", inner)
    timed(scene, "step", "scene step", top)
    timed(cell.cutting, "command", "cutting controller", top)
    timed(cell.pulling, "command", "pulling controller", top)
    if cell.camera_arm is not None:
        timed(cell.camera_arm, "command", "camera controller", top)
    timed(cell.supervisor, "update", "supervisor", top)
    timed(cell.ticks, "send", "supervisor", top)
    timed(cell, "capture", "camera", top)
    timed(scene, "valley_reading", "metrics", top)
    timed(cell.figures, "add", "metrics", top)
    cpu = time.thread_time()
    steps = run_until(cell, start + duration)
    cpu = time.thread_time() - cpu
    scene.close()
    top["runner"] = cpu - sum(top.values())
    inner["scene, rest"] = top["scene step"] - sum(inner.values())
    return ({k: v / steps for k, v in top.items()}, {k: v / steps for k, v in inner.items()})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods-ms", type=float, nargs="+", default=[1.0, 2.0, 5.0])
    parser.add_argument("--start", type=float, default=1.0, help="sim time (s) before the window")
    parser.add_argument("--duration", type=float, default=3.0, help="sim time (s) measured")
    parser.add_argument("--repeat", type=int, default=1, help="plain measurements per period")
    args = parser.parse_args()
    print(f"in-process cell, experiment 2, window {args.start:g}-{args.start + args.duration:g} s of sim time")
    for period_ms in args.periods_ms:
        period = period_ms * 1e-3
        print(f"\ncontrol period {period_ms:g} ms")
        for _ in range(args.repeat):
            wall, cpu = plain(period, args.start, args.duration)
            print(f"  {wall * 1e3:7.3f} ms wall, {cpu * 1e3:7.3f} ms CPU per period: "
                  f"real-time x{period / wall:.2f} (wall), x{period / cpu:.2f} (CPU)")
        top, inner = broken_down(period, args.start, args.duration)
        total = sum(top.values())
        print(f"  breakdown, CPU per period (instrumented, total {total * 1e3:.3f} ms):")
        for label, cost in sorted(top.items(), key=lambda item: -item[1]):
            print(f"    {label:<22} {cost * 1e6:8.1f} us  {cost / total:6.1%}")
            if label == "scene step":
                for part, part_cost in sorted(inner.items(), key=lambda item: -item[1]):
                    print(f"      {part:<20} {part_cost * 1e6:8.1f} us  {part_cost / total:6.1%}")


if __name__ == "__main__":
    main()
