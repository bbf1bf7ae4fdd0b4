"""Real-time factor of the node graph (six processes, lockstep, bag recording) next to the
in-process runner's, on the same configuration and the same stretch of simulated time, and
where the time goes: for the in-process runner, per control period, the scene's step, each
control law, the supervisor, the camera, the true valley and the figures; for the
graph, per process and per period, the wall time of its lean loop (arms_cell.nodes.base.LeanLoop)
waiting for messages, taking them, computing, publishing and serving its services and
timers, their sum (busy), the CPU time of the whole process with its DDS threads, and the CPU
time of the loop's thread taking, computing and publishing, from the counters each node logs at
exit. Busy above CPU is time the process was ready but preempted (two cores, six processes
and whatever else runs); compute CPU above the in-process runner's figure for the same part
is the same code running slower beside the other processes (cold caches after each switch). A second graph run without the
3D viewer topics (/tf and the meat markers, ``sim.tf_period=0 sim.meat_markers=false``) prices
what they cost.

    python benchmarks/bench_graph.py [--sim-time 4] [--domain 90] [--set NAME=VALUE ...] [--out DIR]

Run after `make setup` in a shell opened with `. ./env.sh`.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

from arms_cell.cell.runner import InProcessCell
from arms_cell.config import load_cell_params
from arms_cell.launch import cell_nodes
from arms_cell.nodes.base import ACTIVITIES, logged_counters


def timed_parts(cell: InProcessCell) -> dict[str, float]:
    """Wrap the parts of the in-process period in timers (their results untouched); the
    seconds spent in each, filled in as the cell runs."""
    spent: dict[str, float] = {}
    parts = {"scene step": (cell.scene, "step"), "cutting law": (cell.cutting, "command"),
             "pulling law": (cell.pulling, "command"), "supervisor": (cell.supervisor, "update"),
             "camera": (cell.camera, "capture_links"), "true valley": (cell.scene, "valley_reading"),
             "figures": (cell.figures, "add")}
    if cell.camera_arm is not None:  # vision.source camera
        parts |= {"camera arm law": (cell.camera_arm, "command"), "rendering": (cell.scene, "render_camera"),
                  "image line": (cell.camera, "capture_image")}
    for name, (owner, method) in parts.items():
        spent[name] = 0.0

        def timed(*args, _call=getattr(owner, method), _name=name, **kwargs):
            start = time.perf_counter()
            try:
                return _call(*args, **kwargs)
            finally:
                spent[_name] += time.perf_counter() - start

        setattr(owner, method, timed)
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


#: The 3D viewer topics off: what the second graph run leaves out.
WITHOUT_VIEWERS = ["sim.tf_period=0", "sim.meat_markers=false"]


def run_graph(run: Path, assignments: list[str], domain: int) -> dict:
    """The launcher's summary of experiment 2 on the node graph with these parameters."""
    sets = [arg for assignment in assignments for arg in ("--set", assignment)]
    subprocess.run(["cell", "--experiment", "2", "--out", str(run), *sets, "--domain", str(domain)],
                   check=False, capture_output=True, text=True)
    return json.loads((run / "summary.json").read_text())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-time", type=float, default=4.0, help="simulated seconds to run")
    parser.add_argument("--domain", type=int, default=90)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a parameter for both runs")
    parser.add_argument("--out", type=Path, help="keep the graph's run here (default: a temporary directory)")
    args = parser.parse_args()
    assignments = [f"run.max_sim_time={args.sim_time}", *args.set]
    with tempfile.TemporaryDirectory() as tmp:
        run = args.out or Path(tmp) / "run"
        cell = InProcessCell(load_cell_params(assignments=assignments, experiment=2))
        spent = timed_parts(cell)
        start = time.perf_counter()
        alone = cell.run()
        alone_wall = time.perf_counter() - start
        alone_factor, steps = alone["sim_time_s"] / alone_wall, cell.scene.step_index
        graph = run_graph(run, assignments, args.domain)
        unseen = run_graph(Path(tmp) / "without_viewers", [*assignments, *WITHOUT_VIEWERS], args.domain)
        periods = int(round(graph["sim_time_s"] / cell.dt))
        print(f"simulated {alone['sim_time_s']:.2f} s of experiment 2 (1 kHz control); load average "
              f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
        print(f"in-process runner:          x{alone_factor:.2f} real time; ms per period: "
              + ", ".join(f"{name} {1e3 * t / steps:.3f}" for name, t in spent.items())
              + f", the rest {1e3 * (alone_wall - sum(spent.values())) / steps:.3f}")
        stepping = graph["stepping_real_time_factor"]
        print(f"node graph (6 processes, lockstep, bag): x{stepping:.2f} real time while stepping "
              f"(x{graph['real_time_factor']:.2f} over the launcher's {graph['wall_time_s']:.1f} s with start-up and stop)")
        print(f"graph / in-process: {stepping / alone_factor:.2f}")
        print(f"the same graph without /tf and the meat markers: x{unseen['stepping_real_time_factor']:.2f} "
              f"real time while stepping (the viewer topics cost "
              f"{1 - stepping / unseen['stepping_real_time_factor']:.0%} of it)")
        print(f"graph: {1 / stepping:.3f} ms of wall time per 1 ms period; each node's lean loop (ms per period):")
        print("\n".join(breakdown(run, periods, cell_nodes(cell.params))))


if __name__ == "__main__":
    main()
