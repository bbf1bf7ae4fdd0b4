"""Studies on a local Ray with 2 CPUs: the sweep gives each cell's own summary, resumes without
running anything twice, records failed runs while the others finish, and stops on Ctrl-C
keeping what is finished. One Ray for the module (its start-up is most of the time)."""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import ray
import yaml

import arms_cell
from arms_cell.cell.runner import InProcessCell
from arms_cell.config.cell import load_cell_params
from arms_cell.study import cli
from arms_cell.study.cluster import RayOptions, RaySession, run_plans
from arms_cell.study.execute import execute_run
from arms_cell.study.plan import RunPlan, plan_runs
from arms_cell.study.results import finished_records, save_result
from arms_cell.study.spec import parse_study
from cell_config import cell_result
from waiting import wait_until

pytestmark = pytest.mark.slow
YOUNG, FORCE = "tissue.material.young_modulus", "pulling_controller.desired_force"
SHORT = {"run.max_sim_time": 0.3}


@pytest.fixture(scope="module")
def local_ray(tmp_path_factory) -> Iterator[None]:
    """A local Ray with 2 CPUs whose workers import this arms_cell and this test module."""
    roots = [str(Path(arms_cell.__file__).parents[1]), str(Path(__file__).parent)]
    os.environ["PYTHONPATH"] = os.pathsep.join([*roots, os.environ.get("PYTHONPATH", "")])
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="warning",
             _node_ip_address="127.0.0.1",
             _temp_dir=str(tmp_path_factory.mktemp("ray")))
    yield
    ray.shutdown()


def write_spec(path: Path, grid: dict) -> Path:
    path.write_text(yaml.safe_dump({"set": SHORT, "grid": grid}))
    return path


def test_a_2x2_sweep_on_two_workers_gives_each_cells_own_summary_and_resumes(local_ray, tmp_path, capsys) -> None:
    spec = write_spec(tmp_path / "s.yaml", {YOUNG: [4e4, 6e4], FORCE: [80, 120]})
    out = tmp_path / "out"
    start = time.perf_counter()
    assert cli.main([str(spec), "--out", str(out), "--workers", "2"]) == 0
    swept = time.perf_counter() - start
    records = {r["key"]: r for r in map(json.loads, map(Path.read_text, out.glob("runs/*/record.json")))}
    assert len(records) == 4 and {r["status"] for r in records.values()} == {"not separated"}
    assert len({r["pid"] for r in records.values()}) == 4  # every run in a fresh worker (PyBullet frees memory at exit only)
    for record in records.values():
        sets = [f"{name}={value}" for name, value in {**SHORT, **record["factors"]}.items()]
        alone = json.loads(json.dumps(InProcessCell(load_cell_params([], sets, experiment=2)).run()))
        swept_summary = json.loads((out / "runs" / record["key"] / "summary.json").read_text())
        assert cell_result(swept_summary) == cell_result(alone)
    assert len((out / "results.csv").read_text().splitlines()) == 5
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("runs/*/record.json")}
    capsys.readouterr()
    write_spec(spec, {YOUNG: [4e4, 6e4], FORCE: [80, 120, 160]})  # one level more: two new runs
    assert cli.main([str(spec), "--out", str(out), "--workers", "2"]) == 0
    assert "6 runs, 4 already finished" in capsys.readouterr().err
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps  # nothing ran twice
    assert len(list(out.glob("runs/*/record.json"))) == 6
    print(f"2x2 sweep on 2 workers: {swept:.1f} s")


def crashing(plan: RunPlan, run_dir: str, domain: int | None) -> dict:
    """The real run, except that desired_force 61 kills its worker, 62 raises, 63 hangs (at the
    default base)."""
    force = plan.values[FORCE]
    if force == 61:
        os._exit(1)
    if force == 62:
        raise RuntimeError("a crash in the run")
    if force == 63 and plan.values["pulling_arm.base_position"][1] == 0.4:
        time.sleep(600)
    return execute_run(plan, run_dir, domain)


def test_failed_runs_are_recorded_while_the_others_finish(local_ray, tmp_path) -> None:
    grid = {FORCE: [61, 62, 63, 100], "pulling_arm.base_position": [[0.0, 0.4, 0.0], [0.0, 0.5, 0.0]]}
    plans = plan_runs(parse_study({"set": SHORT, "grid": grid}, "s.yaml", tmp_path))
    out = tmp_path / "out"
    with RaySession(RayOptions(workers=2)) as session:
        assert run_plans(plans, out, session, 20.0, lambda plan, result: save_result(out, plan, result),
                         execute=crashing)
    records = finished_records(out, plans)
    status = {(r["factors"][FORCE], tuple(r["factors"]["pulling_arm.base_position"])): r for r in records.values()}
    assert len(status) == 8
    assert status[100, (0.0, 0.4, 0.0)]["status"] == "not separated"
    assert status[100, (0.0, 0.5, 0.0)]["status"] == "bad configuration"  # an invalid combination (preflight)
    assert "pulling_arm.base_position" in status[100, (0.0, 0.5, 0.0)]["error"]
    assert status[100, (0.0, 0.5, 0.0)]["exit_status"] == 2
    assert {status[61, p]["status"] for p in ((0.0, 0.4, 0.0), (0.0, 0.5, 0.0))} == {"error"}
    assert "a crash in the run" in status[62, (0.0, 0.4, 0.0)]["error"]
    assert status[63, (0.0, 0.4, 0.0)]["status"] == "timeout"
    assert status[63, (0.0, 0.5, 0.0)]["status"] == "bad configuration"


def sleepy(plan: RunPlan, run_dir: str, domain: int | None) -> dict:
    """The real run; desired_force 90 first sleeps for ten minutes."""
    if plan.values[FORCE] == 90:
        time.sleep(600)
    return execute_run(plan, run_dir, domain)


def inside(thread: threading.Thread, function: Callable) -> bool:
    """Whether ``thread`` is running ``function`` now (a frame of its code is on the thread's stack)."""
    frame = sys._current_frames().get(thread.ident)
    while frame is not None and frame.f_code is not function.__code__:
        frame = frame.f_back
    return frame is not None


def test_ctrl_c_stops_the_sweep_keeping_the_finished_runs(local_ray, tmp_path) -> None:
    plans = plan_runs(parse_study({"set": SHORT, "grid": {FORCE: [80, 90, 110]}}, "s.yaml", tmp_path))
    out = tmp_path / "out"
    interrupted: list[float] = []  # when Ctrl-C was sent

    def interrupt() -> None:
        """Ctrl-C once the sweep is back from reporting the second run (waiting for the sleeper)."""
        wait_until(lambda: not inside(threading.main_thread(), on_result), 60, "the sweep to leave on_result")
        interrupted.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    def on_result(plan: RunPlan, result: dict) -> None:
        save_result(out, plan, result)
        if len(finished_records(out, plans)) == 2:  # the two quick runs are done, the sleeper is not
            threading.Thread(target=interrupt, daemon=True).start()

    with RaySession(RayOptions(workers=2)) as session:
        assert not run_plans(plans, out, session, 600.0, on_result, execute=sleepy)
    # A hang detector, not a speed goal: the sleeper's worker is killed, not awaited (600 s);
    # stopping takes seconds, and a minute is beyond what any healthy machine needs.
    assert time.perf_counter() - interrupted[0] < 60.0
    assert {r["factors"][FORCE] for r in finished_records(out, plans).values()} == {80, 110}
    assert not (out / "runs" / plans[1].key).exists()


@pytest.mark.integration
def test_two_graph_runs_at_once_on_their_own_domains_agree_with_the_in_process_cell(local_ray, tmp_path) -> None:
    if sys.platform != "linux":
        pytest.skip("the graph runner is checked on Linux")
    spec = write_spec(tmp_path / "s.yaml", {FORCE: [80, 120]})
    out = tmp_path / "out"
    assert cli.main([str(spec), "--out", str(out), "--workers", "2", "--runner", "graph"]) == 0
    records = [json.loads(path.read_text()) for path in out.glob("runs/*/record.json")]
    assert sorted(record["factors"][FORCE] for record in records) == [80, 120]
    for record in records:
        folder = out / "runs" / record["key"]
        assert (folder / "summary.json").is_file(), f"{record['status']}: {record['error']}"
        graph = json.loads((folder / "summary.json").read_text())
        sets = [f"{name}={value}" for name, value in {**SHORT, **record["factors"]}.items()]
        alone = json.loads(json.dumps(InProcessCell(load_cell_params([], sets, experiment=2)).run()))
        # two graphs at once on two cores: the recorders lag, yet each bag ends with the sim's
        # final period, and the two graphs must not have heard each other
        assert graph["steps"] == graph["sim_steps"] == round(SHORT["run.max_sim_time"] / load_cell_params([]).dt)
        assert "rejected command" not in (folder / "logs" / "sim.log").read_text()
        assert cell_result(graph) == cell_result(alone)
