"""Real-time factor of the node graph (six processes, lockstep, bag recording) next to the
in-process runner's, on the same configuration and the same stretch of simulated time.

    python benchmarks/bench_graph.py [--sim-time 4] [--domain 90]

Run after `make setup` in a shell opened with `. ./env.sh`.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import tempfile
import time
from pathlib import Path

from arms_cell.cell.runner import InProcessCell
from arms_cell.config import load_cell_params


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-time", type=float, default=4.0, help="simulated seconds to run")
    parser.add_argument("--domain", type=int, default=90)
    args = parser.parse_args()
    length = f"run.max_sim_time={args.sim_time}"
    with tempfile.TemporaryDirectory() as tmp:
        cell = InProcessCell(load_cell_params(assignments=[length], experiment=2))
        start = time.perf_counter()
        alone = cell.run()
        alone_wall = time.perf_counter() - start
        subprocess.run(["cell", "--experiment", "2", "--out", f"{tmp}/run", "--set", length,
                        "--domain", str(args.domain)], check=False, capture_output=True, text=True)
        graph = json.loads((Path(tmp) / "run" / "summary.json").read_text())
    print(f"simulated {alone['sim_time_s']:.2f} s of experiment 2 (1 kHz control)")
    print(f"in-process runner:          x{alone['sim_time_s'] / alone_wall:.2f} real time")
    stepping = graph["stepping_real_time_factor"]
    print(f"node graph (6 processes, lockstep, bag): x{stepping:.2f} real time while stepping "
          f"(x{graph['real_time_factor']:.2f} over the launcher's {graph['wall_time_s']:.1f} s with start-up and stop)")
    print(f"graph / in-process: {stepping / (alone['sim_time_s'] / alone_wall):.2f}")


if __name__ == "__main__":
    main()
