"""The same N cells one after the other in this process, then on a local Ray with 2 workers;
and what Ray itself costs: its start-up, a task's round trip, and each run's overhead.

    python benchmarks/bench_sweep.py [--runs N (12)] [--sim-time S]

Prints the machine's load average before and after: on a shared 2-core machine other work
takes cores from both halves and lowers the speed-up.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from arms_cell.study.cluster import RayOptions, RaySession, run_plans
from arms_cell.study.execute import execute_run
from arms_cell.study.plan import plan_runs
from arms_cell.study.spec import parse_study

NOOP_TASKS = 40


def noop() -> None:
    """A task that does nothing: its round trip is Ray's scheduling cost."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=12,
                        help="cells in each half (12: each worker does 6, so its first run's import weighs little)")
    parser.add_argument("--sim-time", type=float, default=6.0, help="run.max_sim_time of each run, s")
    args = parser.parse_args()
    load_before = os.getloadavg()
    study = {"set": {"run.max_sim_time": args.sim_time}, "grid": {"camera.seed": list(range(args.runs))}}
    plans = plan_runs(parse_study(study, "bench", Path.cwd()))
    out = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    start = time.perf_counter()
    alone = [execute_run(plan, str(out / "seq" / plan.key), None) for plan in plans]
    sequential = time.perf_counter() - start
    assert all(r["status"] == "not separated" for r in alone), [r["error"] for r in alone]

    import ray

    start = time.perf_counter()
    with RaySession(RayOptions(workers=2)) as session:
        started = time.perf_counter() - start
        remote = ray.remote(num_cpus=1)(noop)
        ray.get(remote.remote())
        t = time.perf_counter()
        for _ in range(NOOP_TASKS):
            ray.get(remote.remote())
        round_trip = (time.perf_counter() - t) / NOOP_TASKS
        results: list[dict] = []
        t = time.perf_counter()
        assert run_plans(plans, out / "ray", session, 600.0, lambda plan, result: results.append(result))
        on_ray = time.perf_counter() - t
    total = time.perf_counter() - start
    assert all(r["status"] == "not separated" for r in results), [r["error"] for r in results]
    overhead = [r["driver_wall_time_s"] - r["run_wall_time_s"] for r in results]
    per_run = statistics.mean(r["run_wall_time_s"] for r in alone)
    load_after = os.getloadavg()
    print(f"{args.runs} runs of {args.sim_time:g} s simulated each (in-process runner)")
    print(f"  sequential, this process:   {sequential:7.1f} s  ({per_run:.1f} s a run)")
    print(f"  Ray, 2 workers (started):   {on_ray:7.1f} s  speed-up x{sequential / on_ray:.2f}")
    print(f"  Ray, 2 workers + start-up:  {total:7.1f} s  speed-up x{sequential / total:.2f}")
    print(f"Ray's own costs: start-up (ray.init) {started:.1f} s, shutdown {total - started - on_ray:.1f} s and "
          f"the round trip of a no-op task {round_trip * 1e3:.1f} ms;")
    print(f"  per run (submission to result minus the run itself, incl. the worker's first import): "
          f"mean {statistics.mean(overhead):.2f} s, max {max(overhead):.2f} s")
    print(f"load average (1, 5, 15 min): before {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f}, "
          f"after {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f}")


if __name__ == "__main__":
    main()
