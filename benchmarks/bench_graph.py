"""Real-time factor of the node graph (six processes, lockstep, bag recording) next to the
in-process runner's, on the same configuration and the same stretch of simulated time, for
each configuration of :data:`CONFIGURATIONS` in one call: the default, and the one the docs
recommend for watching a run live (one of the robot's FRI cycles, the robot's one-period
command delay). For each it prints where the time goes: for the in-process runner, per
control period, the scene's step, each control law, the supervisor, the camera, the true
valley and the figures; for the graph, per process and per period, the wall time of its lean
loop (arms_cell.nodes.base.LeanLoop) waiting for messages, taking them, computing, publishing
and serving its services and timers, their sum (busy), the CPU time of the whole process with
its DDS threads, and the CPU time of the loop's thread taking, computing and publishing, from
the counters each node logs at exit. Busy above CPU is time the process was ready but
preempted (two cores, six processes and whatever else runs). Last, a model of the graph's
period on machines with more cores, from those per-node costs (:func:`period_model`).

    python benchmarks/bench_graph.py [--sim-time 4] [--domain 90] [--set NAME=VALUE ...]
        [--only default|live] [--json FILE]

Run after `make setup` in a shell opened with `. ./env.sh`.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from arms_cell.cell.runner import InProcessCell
from arms_cell.config import load_cell_params
from arms_cell.config.sim import LIVE_VIEWING
from arms_cell.launch import cell_nodes
from arms_cell.nodes.base import ACTIVITIES, logged_counters

#: The configurations measured, by name: parameters on top of the defaults (experiment 2).
CONFIGURATIONS = {
    "default": [],
    "live": list(LIVE_VIEWING),
}
#: The machines the period model extrapolates to (cores).
MODEL_CORES = (2, 4, 8, 16)


def instrument(owner: Any, name: str, label: str, costs: dict[str, float],
               clock: Callable[[], float] = time.perf_counter) -> None:
    """Replace ``owner.name`` (a bound method or function attribute) by a wrapper adding the
    ``clock`` seconds spent in it to ``costs[label]`` (its results untouched)."""
    inner: Callable[..., Any] = getattr(owner, name)
    costs.setdefault(label, 0.0)

    @functools.wraps(inner)
    def timed(*args: Any, **kwargs: Any) -> Any:
        start = clock()
        try:
            return inner(*args, **kwargs)
        finally:
            costs[label] += clock() - start

    setattr(owner, name, timed)


def timed_parts(cell: InProcessCell) -> dict[str, float]:
    """Wrap the parts of the in-process period in timers; the wall seconds spent in each,
    filled in as the cell runs."""
    spent: dict[str, float] = {}
    parts = {"scene step": (cell.scene, "step"), "cutting law": (cell.cutting, "command"),
             "pulling law": (cell.pulling, "command"), "supervisor": (cell.supervisor, "update"),
             "camera": (cell.camera, "capture_links"), "true valley": (cell.scene, "valley_reading"),
             "figures": (cell.figures, "add")}
    if cell.camera_arm is not None:  # vision.source camera
        parts |= {"camera arm law": (cell.camera_arm, "command"), "rendering": (cell.scene, "render_camera"),
                  "image line": (cell.camera, "capture_image")}
    for label, (owner, method) in parts.items():
        instrument(owner, method, label, spent)
    return spent


def breakdown(run: Path, periods: int, nodes: list[str]) -> list[str]:
    """One line per node: ms per control period of each activity, busy, CPU, wake-ups and messages."""
    lines = [f"{'node':<20}" + "".join(f"{a:>9}" for a in ACTIVITIES) + f"{'busy':>9}{'cpu':>9}{'wakes':>7}{'msgs':>6}"
             + f"{'take cpu':>10}{'compute cpu':>13}{'publish cpu':>13}"]
    total = cpu = 0.0
    for node in nodes:
        counters = logged_counters(run / "logs" / f"{node}.log")
        if counters is None:
            lines.append(f"{node:<20} (no counters in its log)")
            continue
        ms = {a: 1e3 * counters[a] / periods for a in ACTIVITIES}
        busy = sum(ms[a] for a in ACTIVITIES if a != "wait")
        node_cpu = 1e3 * counters["cpu"] / periods
        total, cpu = total + busy, cpu + node_cpu
        lines.append(f"{node:<20}" + "".join(f"{ms[a]:9.3f}" for a in ACTIVITIES) + f"{busy:9.3f}{node_cpu:9.3f}"
                     + f"{counters['wakes'] / periods:7.2f}{counters['messages'] / periods:6.1f}"
                     + f"{1e3 * counters['take_cpu'] / periods:10.3f}"
                     + "".join(f"{1e3 * counters[key] / periods:13.3f}" for key in ("compute_cpu", "publish_cpu")))
    lines.append(f"all nodes: busy {total:.3f} ms (wall, preemption included), CPU {cpu:.3f} ms per period "
                 f"(the machine has {os.cpu_count()} cores)")
    return lines


def node_costs(run: Path, periods: int, nodes: list[str]) -> dict[str, dict[str, float]]:
    """Each node's CPU per period (ms): the whole process's, and its loop thread's compute."""
    costs = {}
    for node in nodes:
        counters = logged_counters(run / "logs" / f"{node}.log")
        if counters is not None:
            costs[node] = {"cpu": 1e3 * counters["cpu"] / periods,
                           "chain": 1e3 * (counters["take_cpu"] + counters["compute_cpu"] + counters["publish_cpu"])
                           / periods}
    return costs


def period_model(costs: dict[str, dict[str, float]], delay: int, cores: int) -> float:
    """The graph's wall time per period (ms) on ``cores`` cores, if each process kept the CPU
    it needs here: the longer of (a) the total CPU over the cores and (b) the critical path.
    With a zero command delay the path is the chain sim -> cutting controller -> sim, the sum of
    their loops' CPU (take, compute, publish); with a one-period delay the two run side by
    side, so the path is the longer of the two. No process can go faster than its own CPU
    per period, so (c) the largest process bounds it too."""
    total = sum(c["cpu"] for c in costs.values())
    sim, cutting = costs["sim"]["chain"], costs["cutting_controller"]["chain"]
    path = sim + cutting if delay == 0 else max(sim, cutting)
    return max(total / cores, path, max(c["cpu"] for c in costs.values()))


def run_graph(run: Path, assignments: list[str], domain: int) -> dict:
    """The launcher's summary of experiment 2 on the node graph with these parameters."""
    sets = [arg for assignment in assignments for arg in ("--set", assignment)]
    subprocess.run(["cell", "--experiment", "2", "--out", str(run), *sets, "--domain", str(domain)],
                   check=False, capture_output=True, text=True)
    return json.loads((run / "summary.json").read_text())


def measure(name: str, assignments: list[str], domain: int, tmp: Path) -> dict:
    """Both runners on one configuration; prints its lines and returns its figures."""
    params = load_cell_params(assignments=assignments, experiment=2)
    cell = InProcessCell(params)
    spent = timed_parts(cell)
    start = time.perf_counter()
    alone = cell.run()
    alone_wall = time.perf_counter() - start
    alone_factor, steps = alone["sim_time_s"] / alone_wall, cell.scene.step_index
    run = tmp / name
    graph = run_graph(run, assignments, domain)
    periods = int(round(graph["sim_time_s"] / cell.dt))
    stepping = graph["stepping_real_time_factor"]
    nodes = cell_nodes(cell.params)
    costs = node_costs(run, periods, nodes)
    scene_step = 1e3 * spent["scene step"] / steps
    label = (f"{name} (sim.control_period={params.dt * 1e3:g} ms, sim.command_delay={params.sim.command_delay}"
             + "".join(f", {a}" for a in assignments if not a.startswith(("sim.control_period", "sim.command_delay")))
             + ")")
    print(f"== {label}: {alone['sim_time_s']:.2f} s of experiment 2; load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    print(f"  in-process runner: x{alone_factor:.2f} real time; ms per period: "
          + ", ".join(f"{part} {1e3 * t / steps:.3f}" for part, t in spent.items())
          + f", the rest {1e3 * (alone_wall - sum(spent.values())) / steps:.3f}")
    print(f"  node graph: x{stepping:.2f} real time while stepping (x{graph['real_time_factor']:.2f} over the "
          f"launcher's {graph['wall_time_s']:.1f} s with start-up and stop); graph / in-process "
          f"{stepping / alone_factor:.2f}")
    sim_cpu = costs.get("sim", {}).get("cpu", float("nan"))
    print(f"  sim process: {sim_cpu:.3f} ms of CPU per period, {sim_cpu / scene_step:.2f}x the in-process "
          f"scene step ({scene_step:.3f} ms)")
    print(f"  graph: {params.dt * 1e3 / stepping:.3f} ms of wall time per {params.dt * 1e3:g} ms period; "
          f"each node's lean loop (ms per period):")
    print("\n".join("  " + line for line in breakdown(run, periods, nodes)))
    model = {cores: period_model(costs, params.sim.command_delay, cores) for cores in MODEL_CORES} if costs else {}
    print("  period model (ms per period, real-time factor): " + ", ".join(
        f"{cores} cores {t:.2f} (x{params.dt * 1e3 / t:.2f})" for cores, t in model.items()))
    return {"name": name, "assignments": assignments, "control_period_s": params.dt,
            "command_delay": params.sim.command_delay, "in_process_rtf": alone_factor, "graph_rtf": stepping,
            "ratio": stepping / alone_factor, "scene_step_ms": scene_step, "node_cpu_ms": costs,
            "model_period_ms": {str(cores): t for cores, t in model.items()},
            "load_average": os.getloadavg()[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-time", type=float, default=4.0, help="simulated seconds to run")
    parser.add_argument("--domain", type=int, default=90)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a parameter for every run")
    parser.add_argument("--only", choices=tuple(CONFIGURATIONS), action="append", help="measure only these")
    parser.add_argument("--json", type=Path, help="append each configuration's figures to this JSON-lines file")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.only or CONFIGURATIONS:
            figures = measure(name, [f"run.max_sim_time={args.sim_time}", *CONFIGURATIONS[name], *args.set],
                              args.domain, Path(tmp))
            if args.json is not None:
                with args.json.open("a") as out:
                    out.write(json.dumps(figures) + "\n")


if __name__ == "__main__":
    main()
