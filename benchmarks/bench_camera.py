"""What the eye-in-hand camera (``vision.source: camera``) costs: per frame, the rendering of
the colour and depth images (PyBullet's TinyRenderer, in the sim) and the extraction of the
line (in the vision); per simulated second, the real-time factor of the in-process runner and
of the node graph (seven processes, lockstep, bag) with the camera, next to the geometric mode's
on the same stretch of experiment 2, and the bag's size per simulated second.

    python benchmarks/bench_camera.py [--sim-time 4] [--domain 91] [--set NAME=VALUE ...]

Run after `make setup` in a shell opened with `. ./env.sh`.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from bench_graph import run_graph

from arms_cell.cell.runner import InProcessCell
from arms_cell.config import load_cell_params

CAMERA = ["vision.source=camera"]


def frame_costs(assignments: list[str], frames: int = 20) -> tuple[float, float]:
    """Median seconds to render one frame, and to extract its line, at the cell's start."""
    params = load_cell_params(assignments=[*assignments, *CAMERA])
    cell = InProcessCell(params)
    scene, camera = cell.scene, cell.camera
    reading = scene.reading("camera_arm")
    render, extract = [], []
    for _ in range(frames):
        start = time.perf_counter()
        rgb, depth = scene.render_camera()
        render.append(time.perf_counter() - start)
        start = time.perf_counter()
        camera.capture_image(0.0, rgb, depth, reading.tool_rotation, reading.tool_position, None)
        extract.append(time.perf_counter() - start)
    scene.close()
    return statistics.median(render), statistics.median(extract)


def in_process_factor(assignments: list[str]) -> float:
    """Real-time factor of the in-process runner of experiment 2 with these parameters."""
    cell = InProcessCell(load_cell_params(assignments=assignments, experiment=2))
    start = time.perf_counter()
    summary = cell.run()
    return summary["sim_time_s"] / (time.perf_counter() - start)


def bag_megabytes(run: Path) -> float:
    return sum(f.stat().st_size for f in (run / "bag").iterdir()) / 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-time", type=float, default=4.0, help="simulated seconds to run")
    parser.add_argument("--domain", type=int, default=91)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a parameter for every run")
    args = parser.parse_args()
    base = [f"run.max_sim_time={args.sim_time}", *args.set]
    params = load_cell_params(assignments=[*base, *CAMERA])
    render, extract = frame_costs(args.set)
    rate = params.camera.rate_hz
    print(f"camera {params.camera.width} x {params.camera.height} px at {rate:g} Hz; load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    print(f"per frame: rendering {1e3 * render:.1f} ms, line extraction {1e3 * extract:.2f} ms "
          f"({rate * (render + extract):.2f} s of CPU per simulated second)")
    geometric, seen = in_process_factor(base), in_process_factor([*base, *CAMERA])
    print(f"in-process runner: x{geometric:.2f} real time geometric, x{seen:.2f} with the camera "
          f"({seen / geometric:.2f} of it)")
    with tempfile.TemporaryDirectory() as tmp:
        runs = {name: Path(tmp) / name for name in ("geometric", "camera")}
        graph = {"geometric": run_graph(runs["geometric"], base, args.domain),
                 "camera": run_graph(runs["camera"], [*base, *CAMERA], args.domain)}
        factors = {name: summary["stepping_real_time_factor"] for name, summary in graph.items()}
        sizes = {name: bag_megabytes(run) / graph[name]["sim_time_s"] for name, run in runs.items()}
    print(f"node graph: x{factors['geometric']:.3f} real time while stepping geometric (6 nodes), "
          f"x{factors['camera']:.3f} with the camera (7 nodes; {factors['camera'] / factors['geometric']:.2f} of it)")
    print(f"bag: {sizes['geometric']:.1f} MB per simulated second geometric, {sizes['camera']:.1f} MB with the images")


if __name__ == "__main__":
    main()
