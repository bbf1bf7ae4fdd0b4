"""Where the node graph's start-up goes: from `cell` to the sim's first state, per node, on an
idle machine and with a CPU hog on every core, in the same call.

For each run (a cell of `--sim-time` s of simulated time) it prints, per node, the seconds from
its process's start to its set-up done (imports, parameters, models: what the node logs as
"graph up: X s from the process's start ..."), the seconds it then waited for the graph
(discovery and ``lockstep.start_grace``), and when it was up, counted from the launcher's start;
then when the sim published its first state. Last, the import time of each node's module
(``python -X importtime``: the packages that cost most), idle.

    python benchmarks/bench_startup.py [--repeats 2] [--sim-time 0.1] [--domain 88]

Run after `make setup` in a shell opened with `. ./env.sh`.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from arms_cell.config import load_cell_params
from arms_cell.launch import cell_nodes

#: A node's log line with its wall-clock stamp (rclpy's format) and the figures of "graph up".
GRAPH_UP = re.compile(r"\[(\d+\.\d+)\] \[[\w.]+\]: graph up: ([\d.]+) s from the process's start to the node's "
                      r"set-up, then ([\d.]+) s waiting for the graph")
FIRST_STATE = re.compile(r"\[(\d+\.\d+)\] \[sim\]: all nodes up .*starting at t = 0")
#: The module each node's executable imports.
MODULES = {"sim": "arms_cell.nodes.sim", "vision": "arms_cell.nodes.vision",
           "cutting_controller": "arms_cell.nodes.controllers", "pulling_controller": "arms_cell.nodes.controllers",
           "supervisor": "arms_cell.nodes.supervisor", "recorder": "arms_cell.nodes.recorder"}
HOG = "while True: pass"


def one_run(out: Path, sim_time: float, domain: int) -> dict[str, tuple[float, float, float]]:
    """Per node: (set-up s, waited s, up at s after the launcher's start); 'first state' too."""
    start = time.time()
    subprocess.run(["cell", "--out", str(out), "--domain", str(domain), "--set", f"run.max_sim_time={sim_time}"],
                   capture_output=True, text=True, timeout=600, check=False)
    figures = {}
    for log in (out / "logs").glob("*.log"):
        text = log.read_text(errors="replace")
        if match := GRAPH_UP.search(text):
            figures[log.stem] = (float(match[2]), float(match[3]), float(match[1]) - start)
        if match := FIRST_STATE.search(text):
            figures["first state"] = (float("nan"), float("nan"), float(match[1]) - start)
    return figures


def import_costs(module: str, top: int = 6) -> list[tuple[str, float]]:
    """The packages a fresh interpreter spends most on when importing ``module``: the time of
    each package's own modules (its submodules too, wherever they are first imported), in
    seconds."""
    result = subprocess.run([sys.executable, "-X", "importtime", "-c", f"import {module}"],
                            capture_output=True, text=True, check=True)
    costs: dict[str, float] = {}
    for line in result.stderr.splitlines():
        match = re.match(r"import time:\s+(\d+) \|\s+\d+ \| *(\S+)$", line)
        if match:
            package = match[2].split(".")[0]
            costs[package] = costs.get(package, 0.0) + int(match[1]) / 1e6
    return sorted(costs.items(), key=lambda item: -item[1])[:top]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--sim-time", type=float, default=0.1)
    parser.add_argument("--domain", type=int, default=88)
    args = parser.parse_args()
    nodes = [*cell_nodes(load_cell_params()), "first state"]
    for load in ("idle", "CPU hog on every core"):
        hogs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(os.cpu_count() or 2)] \
            if load != "idle" else []
        try:
            runs = []
            for _ in range(args.repeats):
                with tempfile.TemporaryDirectory() as folder:
                    runs.append(one_run(Path(folder) / "run", args.sim_time, args.domain))
        finally:
            for hog in hogs:
                hog.kill()
                hog.wait()
        print(f"\n{load}: {args.repeats} runs; per node: set-up s / waited for the graph s / up at s (since `cell`)")
        for node in nodes:
            cells = ["-" if node not in run else
                     f"{run[node][2]:6.2f}" if node == "first state" else
                     f"{run[node][0]:5.2f} / {run[node][1]:5.2f} / {run[node][2]:6.2f}"
                     for run in runs]
            print(f"  {node:20s} " + "   |   ".join(cells))
    print("\nimport time of each node's module (s, by package: the self time of its modules), idle:")
    for node, module in MODULES.items():
        costs = import_costs(module)
        print(f"  {node:20s} " + ", ".join(f"{name} {seconds:.2f}" for name, seconds in costs))


if __name__ == "__main__":
    main()
