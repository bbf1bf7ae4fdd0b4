"""The user guide's figures, generated from committed run outputs so that they cannot drift.

    python -m arms_cell.study.docs_tables            # check: exit 1 if a docs page differs (a test does the same)
    python -m arms_cell.study.docs_tables --write    # rewrite the generated blocks of docs/*.md (`make docs`)
    python -m arms_cell.study.docs_tables --run [NAME ...]   # (re)run the docs' runs (`make docs-data`)
    python -m arms_cell.study.docs_tables --list     # the docs' runs, and which are stale

Every figure in docs/ comes from a file under docs/ and is written between a pair of markers
``<!-- generated: NAME ... -->`` / ``<!-- end: NAME -->`` by a function of this module:

- docs/data/runs/<name>/summary.json: the in-process runs of :data:`RUNS` (each as
  ``experiment --experiment E --set ...`` would run it), with run.json beside it (the run's
  experiment, ``--set``, fully resolved parameters, key and the source it ran from). A run
  whose parameters are no longer today's defaults with its ``--set`` is *stale*: the tables say
  so and name the parameters that differ. ``--run`` redoes runs (all, the stale ones with
  ``--stale``, or those named).
- docs/data/speed/bench_graph.jsonl: what ``benchmarks/bench_graph.py --json FILE`` writes, one
  JSON line per configuration measured, and ``# Measured <date> ...`` lines saying when and
  how; docs/data/benchmarks.yaml: the other benchmarks' figures as measured, each with its date
  and the command that measures it.
- docs/data/timings.yaml: how long set-up, a run and the tests take, as measured, with dates.
- a study's output folder (docs/data/study_small, docs/data/study_correction,
  docs/data/study_lost_line, docs/data/study_restraint, docs/data/study_pull_damping, docs/data/study_variations,
  docs/study_example): its results.csv and plan.json (and for the
  variations its runs' summaries), checked against what its SPEC plans today.
- a scorecard's output folder (docs/data/scorecard/<name>): its runs' summaries, re-planned from
  its score.json against config/scorecard.yaml.
- arms_cell/interfaces/roles.py: the roles of the graph (docs/roles.md), each topic's QoS as
  the nodes use it (arms_cell/interfaces/delivery.py).

The parameter and topic tables are :mod:`arms_cell.config.document`'s (``make config``);
``--write`` rewrites those too.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import re
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from arms_cell.cell.timing import SUPERVISOR_DELAY
from arms_cell.config.cell import NODE_GROUPS, load_cell_params
from arms_cell.config import document as config_document
from arms_cell.interfaces import roles
from arms_cell.interfaces.delivery import delivery_of
from arms_cell.interfaces.topics import ALL_TOPICS, ARM_COMMANDS, CLOCK, GUIDE_LINE, SEGMENT, Topic
from arms_cell.study.tables import MM, crossings, damage, fmt, links_per_passage, outcome, per_passage, pull_range
from arms_cell.study.tables import markdown_table as _table

DOCS, DATA = Path("docs"), Path("docs") / "data"
RUNS_DIR = DATA / "runs"
SPEED_DIR = DATA / "speed"
SUMMARY, RUN_RECORD = "summary.json", "run.json"


@dataclass(frozen=True)
class DocRun:
    """One run the docs quote: ``experiment --experiment {experiment} --set {sets...}``."""

    name: str
    experiment: int
    sets: tuple[str, ...] = ()
    label: str = ""  # how the tables name it (default: its --set)

    @property
    def title(self) -> str:
        return self.label or (" ".join(f"`{s}`" for s in self.sets) if self.sets else "none (defaults)")

    def command(self) -> str:
        sets = "".join(f" --set {s}" for s in self.sets)
        return f"experiment --experiment {self.experiment} --out docs/data/runs/{self.name}{sets}"


FREE_B = "tissue.restraint.stiffness=0"
#: The runs the docs quote, by name (docs/data/runs/<name>/).
RUNS: dict[str, DocRun] = {r.name: r for r in [
    DocRun("exp1", 1), DocRun("exp2", 2),
    DocRun("exp1_free_b", 1, (FREE_B,), "`tissue.restraint.stiffness=0` (B free)"),
    DocRun("exp2_free_b", 2, (FREE_B,), "`tissue.restraint.stiffness=0` (B free)"),
    DocRun("exp2_fit_all", 2, ("supervisor.fit_level_band=0",), "`supervisor.fit_level_band=0` (fit to every point)"),
    DocRun("exp1_fit_all", 1, ("supervisor.fit_level_band=0",), "`supervisor.fit_level_band=0` (fit to every point)"),
    DocRun("exp2_retreat_high", 2, ("supervisor.retreat_clearance=0.03",),
           "`supervisor.retreat_clearance=0.03` (retreat to the approach height)"),
    DocRun("exp2_delay0", 2, ("sim.command_delay=0",), "`sim.command_delay=0` (zero-delay co-simulation)"),
    DocRun("exp2_2ms", 2, ("sim.control_period=0.002",)),
    DocRun("exp2_5ms", 2, ("sim.control_period=0.005",)),
    DocRun("exp2_lost_return", 2, ("cutting_controller.correction_lost=return",),
           "`cutting_controller.correction_lost=return` (Δy returns to the plan where the line is lost)"),
    DocRun("camera_exp2", 2, ("vision.source=camera",)),
    DocRun("camera_exp1", 1, ("vision.source=camera",)),
    DocRun("camera_exp2_lost_hold", 2, ("vision.source=camera", "cutting_controller.correction_lost=hold")),
]}


# --- the runs -------------------------------------------------------------------------------

def resolved_values(run: DocRun) -> dict[str, Any]:
    """Every parameter of ``run`` as the cell resolves it today (defaults, its --set, the experiment)."""
    return load_cell_params(assignments=run.sets, experiment=run.experiment).values()


def run_key(run: DocRun) -> str:
    """The run's identity, the same hash a study (``sweep``) gives the same parameters."""
    from arms_cell.study.plan import run_key as study_key
    return study_key(resolved_values(run), run.experiment, "process")


def _source(root: Path) -> dict[str, Any]:
    """The commit the package runs from and the files of arms_cell/ changed from it (if a git checkout)."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, check=True).stdout
    try:
        commit = git("rev-parse", "HEAD").strip()
        changed = [line[3:] for line in git("status", "--porcelain", "--", "arms_cell").splitlines()]
    except (OSError, subprocess.CalledProcessError):
        return {"commit": None, "changed": None}
    return {"commit": commit, "changed": changed}


def execute(run: DocRun, root: Path, source: dict[str, Any]) -> dict:
    """Run ``run`` in this process (as ``experiment`` does) into root/docs/data/runs/<name>/."""
    from arms_cell.cell.preflight import check_cell
    from arms_cell.cell.runner import InProcessCell
    params = load_cell_params(assignments=run.sets, experiment=run.experiment)
    check_cell(params)
    summary = InProcessCell(params).run()
    summary["params_files"], summary["params_set"] = [], list(run.sets)
    folder = root / RUNS_DIR / run.name
    folder.mkdir(parents=True, exist_ok=True)
    (folder / SUMMARY).write_text(json.dumps(summary, indent=2) + "\n")
    record = {"name": run.name, "experiment": run.experiment, "set": list(run.sets), "command": run.command(),
              "key": run_key(run), "date": datetime.date.today().isoformat(), "source": source,
              "values": resolved_values(run)}
    (folder / RUN_RECORD).write_text(json.dumps(record, indent=1) + "\n")
    return summary


def load_run(root: Path, name: str) -> tuple[dict, dict]:
    """(summary, run record) of docs run ``name``; FileNotFoundError names the missing file."""
    folder = root / RUNS_DIR / name
    return json.loads((folder / SUMMARY).read_text()), json.loads((folder / RUN_RECORD).read_text())


def stale_parameters(run: DocRun, record: dict) -> list[str]:
    """The parameters whose value in the committed run differs from today's (``name (new)``: a
    parameter the run did not have; ``name (gone)``: one the cell no longer has)."""
    today, then = resolved_values(run), record.get("values", {})
    names = [n for n in today if n in then and today[n] != then[n]]
    names += [f"{n} (new)" for n in today if n not in then]
    names += [f"{n} (gone)" for n in then if n not in today]
    return names


# --- formatting -----------------------------------------------------------------------------

def _pull(p: dict) -> str:
    return f"{p['pulling_force_mean_n']:.1f} ± {p['pulling_force_std_n']:.1f}"


def _source_note(root: Path, names: Sequence[str]) -> str:
    """Which files the block comes from, when they ran, and whether they are stale (the runs
    grouped by the parameters in which they differ from today's)."""
    dates, commits, stale = set(), set(), {}
    for name in names:
        _, record = load_run(root, name)
        dates.add(record.get("date", "?"))
        commits.add(((record.get("source") or {}).get("commit") or "?")[:7])
        differ = stale_parameters(RUNS[name], record)
        if differ:
            shown = ", ".join(f"`{n}`" for n in differ[:4]) + (f" and {len(differ) - 4} more" if len(differ) > 4 else "")
            stale.setdefault(shown, []).append(name)
    where = (f"`{RUNS_DIR / names[0] / SUMMARY}`" if len(names) == 1 else
             f"`{RUNS_DIR}/NAME/{SUMMARY}`, NAME = {', '.join(names)}")
    note = (f"From {where}: in-process runs of {', '.join(sorted(dates))} at commit {', '.join(sorted(commits))}"
            f" (each folder's `{RUN_RECORD}` gives its command and every parameter).")
    if stale:
        groups = "; ".join(f"{', '.join(runs)} (in {shown})" for shown, runs in stale.items())
        note += (f" **Stale**: the parameters of these runs differ from today's: {groups}. "
                 "`make docs-data`, then `make docs`, brings them up to date.")
    return note


# --- the results of the runs ---------------------------------------------------------------

def results_defaults(root: Path) -> str:
    """Experiment 1 against experiment 2 at the defaults, per passage and for the whole run."""
    (one, _), (two, _) = load_run(root, "exp1"), load_run(root, "exp2")
    rows = []
    for p1, p2 in zip(one["passages"], two["passages"]):
        rows.append([f"{p1['passage']} ({p1['depth_m']:.2f} m)", f"{p1['links_cut']} / {p2['links_cut']}",
                     f"{fmt(p1['tracking_error_rms_m'], 2, MM)} / **{fmt(p2['tracking_error_rms_m'], 2, MM)}**",
                     f"{fmt(p1['tracking_error_max_m'], 2, MM)} / {fmt(p2['tracking_error_max_m'], 2, MM)}",
                     f"{fmt(p1['face_clearance_min_m'], 1, MM)} / {fmt(p2['face_clearance_min_m'], 1, MM)}",
                     _pull(p2), fmt(p2["pulling_y_displacement_m"], 1, MM)])
    passages = _table(["passage (depth)", "links cut, exp. 1 / 2", "RMS error, exp. 1 / 2 (mm)",
                       "max error, exp. 1 / 2 (mm)", "least face clearance, exp. 1 / 2 (mm)",
                       "pull, exp. 2 (N)", "pulling frame Δy, exp. 2 (mm)"], rows)
    whole = _table(["run", "outcome", "links cut", "muscle damage", "steady pull (N)", "joint-limit periods",
                    "sim time (s)"],
                   [[f"experiment {s['experiment']}", outcome(s), f"{s['links_cut']}/{s['links_total']}",
                     damage(s), f"{s['pulling_force_steady_mean_n']:.1f} ± {s['pulling_force_steady_std_n']:.1f}",
                     crossings(s), f"{s['sim_time_s']:.1f}"] for s in (one, two)])
    ratios = [p1["tracking_error_rms_m"] / p2["tracking_error_rms_m"]
              for p1, p2 in zip(one["passages"], two["passages"])]
    sentence = (f"Experiment 1's RMS error is {min(ratios):.1f}–{max(ratios):.1f} times experiment 2's on "
                f"the {len(ratios)} passages.")
    return "\n\n".join([passages, whole, sentence, _source_note(root, ["exp1", "exp2"])])


#: The other changes' rows, in order (the scorecard's cells are the variations study's, below).
VARIATIONS = ["exp2_free_b", "exp1_free_b", "exp2_fit_all", "exp1_fit_all", "exp2_retreat_high", "exp2_lost_return"]


def results_variations(root: Path) -> str:
    """Changes of the model and the supervisor, nothing retuned: one row per run of :data:`VARIATIONS`."""
    rows = []
    for name in VARIATIONS:
        s, _ = load_run(root, name)
        rows.append([RUNS[name].title, s["experiment"], outcome(s),
                     links_per_passage(s),
                     per_passage(s, "tracking_error_rms_m", 2, MM), per_passage(s, "tracking_error_max_m", 2, MM),
                     pull_range(s), damage(s), crossings(s)])
    table = _table(["change (`--set`)", "exp.", "outcome", "links cut per passage", "RMS per passage (mm)",
                    "max per passage (mm)", "pull, passage means (N)", "muscle damage", "joint-limit periods"], rows)
    return "\n\n".join([table, _source_note(root, VARIATIONS)])


#: The timing table's rows: the default (1 ms, FRI's one-period delay), zero delay, 2 and 5 ms.
TIMINGS = ["exp2", "exp2_delay0", "exp2_2ms", "exp2_5ms"]


def timing_results(root: Path) -> str:
    """Experiment 2 at each command delay and control period of :data:`TIMINGS`: the claims'
    figures per passage, and the in-process real-time factor of the run."""
    rows = []
    for name in TIMINGS:
        s, record = load_run(root, name)
        values = record["values"]
        rows.append([RUNS[name].title, f"{values['sim.control_period'] * MM:g} ms", values["sim.command_delay"],
                     outcome(s), links_per_passage(s),
                     per_passage(s, "tracking_error_rms_m", 2, MM), per_passage(s, "tracking_error_max_m", 2, MM),
                     pull_range(s), damage(s), f"×{s['real_time_factor']:.2f}"])
    table = _table(["change (`--set`)", "control period", "command delay (periods)", "outcome",
                    "links cut per passage", "RMS per passage (mm)", "max per passage (mm)",
                    "pull, passage means (N)", "muscle damage", "in process (run's own, `make docs-data` load)"], rows)
    return "\n\n".join([table, _source_note(root, TIMINGS)])


def camera_results(root: Path) -> str:
    """The eye-in-hand camera mode against the geometric one, per passage (experiment 2), with
    Δy held where the line is lost, and experiment 1 in camera mode."""
    camera, _ = load_run(root, "camera_exp2")
    geometric, _ = load_run(root, "exp2")
    camera_one, _ = load_run(root, "camera_exp1")
    camera_held, _ = load_run(root, "camera_exp2_lost_hold")
    lines = {p["passage"]: p for p in camera.get("camera_line_error", {}).get("passages", [])}
    passages = camera["passages"]
    header = ["passage", *[str(p["passage"]) for p in passages]]

    def rms_max(s: dict) -> list[str]:
        return [f"{fmt(p['tracking_error_rms_m'], 2, MM)} / {fmt(p['tracking_error_max_m'], 2, MM)}"
                for p in s["passages"]]

    rows = [["links cut, camera", *[p["links_cut"] for p in passages]],
            ["knife to true valley, camera: RMS / max (mm)", *rms_max(camera)],
            ["the same, geometric", *rms_max(geometric)[:len(passages)]],
            ["the same, camera, Δy held where the line is lost (`correction_lost=hold`)",
             *rms_max(camera_held)[:len(passages)]],
            ["the same, camera, experiment 1", *rms_max(camera_one)[:len(passages)]],
            ["image line vs true top line: per-frame RMS (mean) / max (mm)",
             *[f"{fmt(lines.get(p['passage'], {}).get('rms_mean_m'), 2, MM)} / "
               f"{fmt(lines.get(p['passage'], {}).get('max_m'), 2, MM)}" for p in passages]],
            ["frames with no line during the passage",
             *[f"{lines.get(p['passage'], {}).get('frames_missed', 0)} of "
               f"{lines.get(p['passage'], {}).get('frames', 0) + lines.get(p['passage'], {}).get('frames_missed', 0)}"
               for p in passages]]]
    whole = _table(["run", "outcome", "links cut", "muscle damage", "least face clearance (mm)", "pull, passage means (N)"],
                   [[f"camera, experiment {s['experiment']}", outcome(s), f"{s['links_cut']}/{s['links_total']}",
                     damage(s), fmt(min((p["face_clearance_min_m"] for p in s["passages"]
                                         if p["face_clearance_min_m"] is not None), default=None), 1, MM),
                     pull_range(s)] for s in (camera, camera_one)])
    return "\n\n".join([_table(header, rows), whole,
                        _source_note(root, ["camera_exp2", "exp2", "camera_exp2_lost_hold", "camera_exp1"])])


# --- measured figures: benchmarks and timings -------------------------------------------------

def measured_tables(root: Path, file: Path, sections: Sequence[str] = ()) -> str:
    """Sections of a YAML file of measured figures (all, or those named), each as a table with
    its date and command:

        section:
          measured: 2026-12-16              # when
          how: three runs, quiet machine    # the conditions
          command: python benchmarks/bench_x.py
          columns: [what, figure]
          rows: [[..., ...], ...]
    """
    data = yaml.safe_load((root / file).read_text())
    parts = []
    for name in sections or list(data):
        section = data[name]
        for row in section["rows"]:
            if len(row) != len(section["columns"]):
                raise ValueError(f"{file}: {name}: a row of {len(row)} cells under {len(section['columns'])} "
                                 f"columns (quote a cell that holds a comma): {row}")
        note = f"Measured {section['measured']}" if section.get("measured") else "As measured (dates per row)"
        if section.get("command"):
            note += f" with `{section['command']}`"
        if section.get("how"):
            note += f" ({section['how']})"
        parts.append(_table(section["columns"], section["rows"]) + f"\n\n{note}; from `{file.as_posix()}`.")
    return "\n\n".join(parts)


def measured(file: Path, *sections: str) -> Callable[[Path], str]:
    """The block of :func:`measured_tables` for these sections of ``file``."""
    return lambda root: measured_tables(root, file, sections)


def measured_lines(root: Path, path: Path) -> tuple[list[str], list[dict]]:
    """A file of measurements as JSON lines: its notes (``#`` lines, at least one ``# Measured
    <date> ...`` saying when and how) and its records."""
    lines = (root / path).read_text().splitlines()
    notes = [line[1:].strip() for line in lines if line.startswith("#")]
    if not any(note.startswith("Measured") for note in notes):
        raise ValueError(f"{path}: no '# Measured <date> ...' line saying when and how it was measured")
    return notes, [json.loads(line) for line in lines if line.strip() and not line.startswith("#")]


FAULTS = DATA / "faults.jsonl"


def fault_matrix(root: Path) -> str:
    """The fault matrix's rows as measured by test/test_fault_matrix.py (`make docs-faults`)."""
    notes, rows = measured_lines(root, FAULTS)
    body = [[f"`{r['node']}`", r["signal"], r["exit_code"], r["failure"],
             "— (the arms are the sim's)" if r["held_speed_rad_s"] is None else f"{r['held_speed_rad_s']:.1e}",
             f"{r['periods_in_bag']} / {'—' if r['sim_steps'] is None else r['sim_steps'] + 1}",
             "repaired" if r["repaired"] else "closed", f"{r['seconds_to_exit']:.1f}"] for r in rows]
    table = _table(["node", "signal", "exit", "failure (summary.json)", "arms held: max joint speed (rad/s)",
                    "periods in the bag / states the sim published", "bag", "s from the signal to the launcher's exit"],
                   body)
    return "\n\n".join([table, f"From `{FAULTS.as_posix()}`. " + " ".join(n for n in notes if n.startswith("Measured"))])


#: The keys of bench_graph.py's JSON lines (``--json FILE``) the speed block reads.
BENCH_GRAPH_KEYS = ("name", "control_period_s", "command_delay", "in_process_rtf", "graph_rtf", "ratio",
                    "node_cpu_ms")
BENCH_GRAPH = SPEED_DIR / "bench_graph.jsonl"


def bench_graph(root: Path) -> str:
    """The graph against the in-process runner, one row per measurement in bench_graph.py's
    JSON lines (``#`` lines are notes: at least one ``# Measured <date> ...``), and each
    node's CPU per period."""
    path = BENCH_GRAPH
    notes, runs = measured_lines(root, path)
    for number, run in enumerate(runs, 1):
        missing = [key for key in BENCH_GRAPH_KEYS if key not in run]
        if missing:
            raise ValueError(f"{path}: measurement {number} has no {missing} (bench_graph.py's --json output "
                             f"changed? update BENCH_GRAPH_KEYS and bench_graph in {__name__})")
    rows = [[run["name"], f"{run['control_period_s'] * MM:g} ms", run["command_delay"],
             f"×{run['in_process_rtf']:.2f}", f"×{run['graph_rtf']:.2f}", f"{run['ratio']:.2f}",
             f"{sum(n['cpu'] for n in run['node_cpu_ms'].values()):.2f}",
             "—" if run.get("load_average") is None else f"{run['load_average']:.2f}"] for run in runs]
    table = _table(["configuration", "control period", "command delay (periods)", "in process", "graph, while stepping",
                    "graph / in-process", "graph CPU per period, all processes (ms)", "load average"], rows)
    nodes = list(dict.fromkeys(node for run in runs for node in run["node_cpu_ms"]))
    per_node = _table(["node", *[f"{run['name']}: process CPU / loop chain CPU (ms per period)" for run in runs]],
                      [[f"`{node}`", *[(f"{run['node_cpu_ms'][node]['cpu']:.3f} / {run['node_cpu_ms'][node]['chain']:.3f}"
                                        if node in run["node_cpu_ms"] else "—") for run in runs]] for node in nodes])
    modelled = [run for run in runs if run.get("model_period_ms")]
    cores = list(dict.fromkeys(c for run in modelled for c in run["model_period_ms"]))
    model = _table(["configuration", *[f"{c} cores" for c in cores]],
                   [[run["name"], *[f"×{run['control_period_s'] * MM / run['model_period_ms'][c]:.2f}"
                                    if c in run["model_period_ms"] else "—" for c in cores]] for run in modelled])
    measured = " ".join(note for note in notes if note.startswith("Measured"))
    parts = [table, per_node]
    if modelled:
        parts += ["The graph's real-time factor these per-node costs give on more cores (`period_model` of "
                  "`benchmarks/bench_graph.py`: a period lasts the longest of the total CPU over the cores, the "
                  "critical path sim → cutting controller — their sum at zero delay, the longer of the two at a "
                  "one-period delay — and the busiest process):", model]
    return "\n\n".join([*parts, f"From `{path.as_posix()}`. {measured}"])


# --- studies ----------------------------------------------------------------------------------

def _study_rows(folder: Path) -> list[dict[str, str]]:
    with open(folder / "results.csv", newline="") as stream:
        return list(csv.DictReader(stream))


def _study_state(root: Path, folder: Path, spec_path: Path) -> str:
    """How many of the study's runs are those its SPEC plans today (same resolved parameters)."""
    from arms_cell.study.plan import plan_runs
    from arms_cell.study.spec import load_study
    planned = {p.key for p in plan_runs(load_study(root / spec_path))}
    done = {r["key"] for r in _study_rows(root / folder)}
    current = len(planned & done)
    note = f"{current} of the {len(planned)} runs `{spec_path.as_posix()}` plans today are in `{folder.as_posix()}`"
    if current < len(planned):
        note += (f" (**stale**: the others' parameters changed since; rerun with "
                 f"`sweep {spec_path.as_posix()} --out {folder.as_posix()}`, then `make docs`)")
    return note + "."


def _mm(value: str) -> str:
    return "—" if value == "" else f"{float(value):.2f}"


def study_table(folder: Path, spec_path: Path) -> Callable[[Path], str]:
    """A study's runs, one row each: its factors, outcome, RMS and max per passage, pull, damage."""
    def block(root: Path) -> str:
        rows = _study_rows(root / folder)
        fixed = {"key", "experiment", "runner", "status", "failed", "exit_status", "error", "outcome", "separated",
                 "links_cut", "links_total", "links_broken", "muscle_damage", "damage_max_depth_mm",
                 "force_steady_mean_n", "force_steady_std_n", "sim_time_s", "wall_time_s", "passages"}
        factors = [c for c in rows[0] if c not in fixed and not re.match(r"^p\d+_", c)] if rows else []
        passages = sorted({int(m.group(1)) for c in (rows[0] if rows else {}) if (m := re.match(r"^p(\d+)_", c))})
        body = []
        for r in rows:
            done = [k for k in passages if r.get(f"p{k}_rms_mm", "") != ""]
            body.append([*[r[f] for f in factors], f"{r['status']} ({r.get('passages', '')} passages)",
                         "/".join(_mm(r[f"p{k}_rms_mm"]) for k in done), "/".join(_mm(r[f"p{k}_max_mm"]) for k in done),
                         f"{float(r['force_steady_mean_n']):.1f} ± {float(r['force_steady_std_n']):.1f}"
                         if r.get("force_steady_mean_n") else "—",
                         r.get("muscle_damage", "").removesuffix(".0") or "—",
                         r.get("links_broken", "").removesuffix(".0") or "—"])
        table = _table([*[f"`{f}`" for f in factors], "status", "RMS per passage (mm)", "max per passage (mm)",
                        "steady pull (N)", "damage events", "links torn"], body)
        return "\n\n".join([table, f"From `{(folder / 'results.csv').as_posix()}`. "
                            + _study_state(root, folder, spec_path)])
    return block


# --- the variations -------------------------------------------------------------------------------

#: The study of the claims' variations: the scorecard's cells in both experiments and both sources.
VARIATIONS_STUDY, VARIATIONS_SPEC = DATA / "study_variations", Path("config") / "sweep_variations.yaml"
#: What the variations tables check: experiment 2's RMS and max error on every passage (m); how
#: many times experiment 1's RMS must be experiment 2's on every passage is each table's own.
CLAIM_RMS, CLAIM_MAX = 1e-3, 2e-3


def _study_summaries(folder: Path) -> dict[tuple[str, str, int], dict]:
    """The summaries of a study's finished runs by (cell, vision source, experiment)."""
    summaries = {}
    for row in _study_rows(folder):
        path = folder / "runs" / row["key"] / SUMMARY
        if path.is_file():
            summaries[(row["cell"], row["vision.source"], int(row["experiment"]))] = json.loads(path.read_text())
    return summaries


def variations_table(source: str, contrast: float) -> Callable[[Path], str]:
    """Experiment 2 and experiment 1 on each cell of :data:`VARIATIONS_SPEC` with the guide line
    from ``source``: per passage, experiment 2's RMS and max and experiment 1's RMS, their ratio,
    damage and pull; then how many cells meet each claim (experiment 1 ``contrast`` times worse)."""
    def block(root: Path) -> str:
        from arms_cell.study.spec import load_study
        cells = load_study(root / VARIATIONS_SPEC).cells
        summaries = _study_summaries(root / VARIATIONS_STUDY)
        rows, met = [], {"rms": 0, "max": 0, "damage": 0, "levels": 0, "contrast": 0}
        for name, values in cells.items():
            change = ", ".join(f"`{k}={v}`" for k, v in values.items()) or "(the defaults)"
            two, one = summaries.get((name, source, 2)), summaries.get((name, source, 1))
            if two is None or one is None:
                rows.append([f"`{name}`", change, "not run", *["—"] * 7])
                continue
            ratios = [p1["tracking_error_rms_m"] / p2["tracking_error_rms_m"]
                      for p1, p2 in zip(one["passages"], two["passages"])]
            met["rms"] += all(p["tracking_error_rms_m"] < CLAIM_RMS for p in two["passages"])
            met["max"] += all(p["tracking_error_max_m"] < CLAIM_MAX for p in two["passages"])
            met["damage"] += two["muscle_damage"] == 0 and one["muscle_damage"] == 0
            met["levels"] += all(run["outcome"] == "separated" and len({p["links_cut"] for p in run["passages"]}) == 1
                                 for run in (two, one))
            met["contrast"] += min(ratios) >= contrast
            rows.append([f"`{name}`", change, f"{outcome(two)} / {outcome(one)}", links_per_passage(two),
                         per_passage(two, "tracking_error_rms_m", 2, MM), per_passage(two, "tracking_error_max_m", 2, MM),
                         per_passage(one, "tracking_error_rms_m", 2, MM), f"{min(ratios):.1f}–{max(ratios):.1f}",
                         f"{damage(two)} / {damage(one)}", pull_range(two)])
        table = _table(["cell", "change (`--set`)", "outcome, exp. 2 / 1", "links cut per passage, exp. 2",
                        "RMS per passage, exp. 2 (mm)", "max per passage, exp. 2 (mm)", "RMS per passage, exp. 1 (mm)",
                        "exp. 1 ÷ exp. 2 (RMS)", "muscle damage, exp. 2 / 1", "pull, exp. 2 (N)"], rows)
        count = len(cells)
        claims = (f"Of the {count} cells, both experiments separate level by level (the same links in every "
                  f"passage) in {met['levels']}; experiment 2's RMS is under {CLAIM_RMS * MM:g} mm on every passage "
                  f"in {met['rms']} and its max under {CLAIM_MAX * MM:g} mm on every passage in {met['max']}; neither "
                  f"experiment damages a muscle in {met['damage']}; experiment 1's RMS is at least "
                  f"{contrast:g} times experiment 2's on every passage in {met['contrast']}.")
        return "\n\n".join([table, claims, f"From `{VARIATIONS_STUDY.as_posix()}` (`vision.source: {source}` rows). "
                             + _study_state(root, VARIATIONS_STUDY, VARIATIONS_SPEC)])
    return block


# --- the scorecard ------------------------------------------------------------------------------

def scorecard_cells(root: Path) -> str:
    """The standard set of cells: each cell's name and what it changes from the defaults."""
    from arms_cell.study.scorecard import SCORECARD_SPEC, standard_set
    spec = standard_set()
    rows = [[f"`{name}`", ", ".join(f"`{k}={v}`" for k, v in values.items()) or "(the defaults)"]
            for name, values in spec.cells.items()]
    return "\n\n".join([_table(["cell", "change (`--set`)"], rows),
                         f"From `config/{SCORECARD_SPEC}`: experiment {'/'.join(map(str, spec.experiments))}, "
                         f"each cell to its end (at most {spec.timeout_s:g} s of wall time)."])


def scorecard_table(folder: Path) -> Callable[[Path], str]:
    """A scorecard written by ``score`` into ``folder``: its rows, re-made from its runs' summaries."""
    def block(root: Path) -> str:
        from arms_cell.study.scorecard import CARD_COLUMNS, card_rows, planned_card
        spec, plans = planned_card(root / folder)
        rows = card_rows(root / folder, plans)
        done = sum(row[1] != "not run" for row in rows)
        written = json.loads((root / folder / "score.json").read_text())
        note = (f"From `{folder.as_posix()}` (`{written['command']}`, {written['runner']} runner): "
                f"{done} of the {len(plans)} cells the standard set plans today")
        if done < len(plans):
            note += " (**stale**: rerun the command, then `make docs`)"
        return "\n\n".join([_table(CARD_COLUMNS, rows), note + "."])
    return block


# --- the roles of the graph -------------------------------------------------------------------

def _only(source: str | None) -> str:
    """The ``vision.source`` a topic, answer or role needs ("" for either)."""
    return "" if source is None else f"`vision.source: {source}`"


def _inputs(role: roles.Role) -> dict[Topic, str]:
    """Which message of each input besides the states it answers a role's answer to state k uses
    (none for a role that answers nothing)."""
    if not role.answers:
        return {}
    used = {SEGMENT: f"the decision of step k − {SUPERVISOR_DELAY}",
            GUIDE_LINE: "the line of the last camera frame at least `camera.latency` old (none before the first)"}
    asked = {t for answer in role.answers for t in answer.asked}
    return {use.topic: used[use.topic] for use in role.subscribes if use.topic not in asked and use.topic != CLOCK}


def _waited() -> str:
    """What the sim waits for before it integrates period k: the per-period answers, by the step they answer."""
    steps = {**{command: "the answers to state k − d (d = `sim.command_delay`)" for command in ARM_COMMANDS.values()},
             SEGMENT: f"the decision of step k − {SUPERVISOR_DELAY}"}
    grouped: dict[str, list[str]] = {}
    for other in roles.ROLES:
        for answer in (a for a in other.answers if a.every is roles.Every.PERIOD):
            only = f", {_only(other.source)}" if other.source else ""
            grouped.setdefault(steps[answer.topic], []).append(f"`{other.name}` (`{answer.topic.name}`{only})")
    return ("Before it integrates period k (t_k → t_k+1) it waits for "
            + "; ".join(f"{step} of {', '.join(names)}" for step, names in grouped.items()) + ".")


def _readers(topic: Topic, role: roles.Role) -> str:
    """The other roles (the recorder aside) that read what ``role`` publishes on ``topic``:
    none means only viewers and the bag do, so a node of yours may leave it out."""
    names = [r.name for r in roles.ROLES if r not in (role, roles.role("recorder"))
             and any(use.topic == topic for use in r.subscribes)]
    return ", ".join(f"`{name}`" for name in names) or "viewers only (optional)"


def _role_table(role: roles.Role) -> str:
    """The topics a role subscribes and publishes: type, QoS, rate, the vision.source they need,
    and who reads what it publishes."""
    every = {t.name for t in ALL_TOPICS}
    rows = []
    for kind, uses in (("subscribes", role.subscribes), ("publishes", role.publishes)):
        if kind == "subscribes" and {use.topic.name for use in uses} == every:
            rows.append([kind, "every topic of `recorder.topics` (default: all of [graph.md](graph.md#topics))",
                         "each topic's own", "as its publishers offer, depth `recorder.qos_depth`", "", "", ""])
            continue
        rows += [[kind, f"`{use.topic.name}`", f"`{use.topic.msg_type}`", str(delivery_of(use.topic.name)),
                  use.topic.rate, _only(use.source), _readers(use.topic, role) if kind == "publishes" else ""]
                 for use in uses]
    return _table(["", "topic", "type", "QoS: reliability, durability, depth", "rate", "only with",
                   "read by (besides the recorder)"], rows)


def role_contracts(root: Path) -> str:
    """Each role of the graph (:mod:`arms_cell.interfaces.roles`): what it is for, when it runs,
    its parameter groups, what it answers and uses, its services, and its topics with type,
    QoS and rate."""
    parts = []
    for role in roles.ROLES:
        lines = [f"### `{role.name}`", "", role.purpose, ""]
        lines.append(f"- Runs: {'always' if role.source is None else 'only with ' + _only(role.source)}. "
                     f"Parameter groups: {', '.join(f'`{g}`' for g in NODE_GROUPS[role.name])}.")
        for answer in role.answers:
            asked = " and ".join(f"`{t.name}`" for t in answer.asked)
            lines.append(f"- Answers{' (' + _only(answer.source) + ')' if answer.source else ''}: each state k of "
                         f"{asked}, {answer.every.value}, with one `{answer.topic.name}` stamped t_k. "
                         + ("The sim waits for it." if answer.every is roles.Every.PERIOD else
                            "The sim does not wait for it; the roles that use it do."))
        lines += [f"- Uses with it: `{topic.name}`, {text}." for topic, text in _inputs(role).items()]
        if role is roles.SIM:
            lines.append(f"- {_waited()}")
        if role.serves:
            lines.append("- Serves: " + ", ".join(f"`{s.name}` (`{s.srv_type}`)" for s in role.serves) + ".")
        parts.append("\n".join(lines) + "\n\n" + _role_table(role))
    return "\n\n".join(parts)


# --- the pages --------------------------------------------------------------------------------

#: Every generated block: name -> function of the repository root giving its text.
BLOCKS: dict[str, Callable[[Path], str]] = {
    "results-defaults": results_defaults,
    "results-variations": results_variations,
    "variations-geometric": variations_table("geometric", contrast=1.5),
    "variations-camera": variations_table("camera", contrast=1.3),
    "camera-results": camera_results,
    "timing-results": timing_results,
    "camera-cost": measured(DATA / "benchmarks.yaml", "camera_cost"),
    "backends": measured(DATA / "benchmarks.yaml", "backends"),
    "speed": measured(DATA / "benchmarks.yaml", "speed"),
    "speed-graph": bench_graph,
    "ray": measured(DATA / "benchmarks.yaml", "ray"),
    "startup": measured(DATA / "benchmarks.yaml", "startup"),
    "orphaned-cell": measured(DATA / "benchmarks.yaml", "orphaned_cell"),
    "correction-bound": measured(DATA / "benchmarks.yaml", "correction_bound"),
    "timings": measured(DATA / "timings.yaml"),
    "fault-matrix": fault_matrix,
    "study-small": study_table(DATA / "study_small", Path("config") / "sweep_small.yaml"),
    "study-example": study_table(DOCS / "study_example", Path("config") / "sweep_example.yaml"),
    "study-correction": study_table(DATA / "study_correction", Path("config") / "sweep_correction.yaml"),
    "study-lost-line": study_table(DATA / "study_lost_line", Path("config") / "sweep_lost_line.yaml"),
    "study-restraint": study_table(DATA / "study_restraint", Path("config") / "sweep_restraint.yaml"),
    "study-pull-damping": study_table(DATA / "study_pull_damping", Path("config") / "sweep_pull_damping.yaml"),
    "role-contracts": role_contracts,
    "scorecard-cells": scorecard_cells,
    "scorecard-reference": scorecard_table(DATA / "scorecard" / "reference"),
    "scorecard-example": scorecard_table(DATA / "scorecard" / "pd_cutting_controller"),
}
BEGIN = re.compile(r"<!-- generated by `make docs`: ([a-z0-9-]+) \(arms_cell/study/docs_tables\.py\); do not edit -->")


def begin_marker(name: str) -> str:
    return f"<!-- generated by `make docs`: {name} (arms_cell/study/docs_tables.py); do not edit -->"


def end_marker(name: str) -> str:
    return f"<!-- end of {name} -->"


def with_blocks(text: str, root: Path, source: str = "page") -> str:
    """``text`` with every generated block (this module's, and config.document's tables) put
    between its markers; ValueError for a block with no end or an unknown name."""
    for match in reversed(list(BEGIN.finditer(text))):
        name = match.group(1)
        if name not in BLOCKS:
            raise ValueError(f"{source}: unknown generated block {name!r} (known: {', '.join(BLOCKS)})")
        end = text.find(end_marker(name), match.end())
        if end < 0:
            raise ValueError(f"{source}: block {name!r} has no {end_marker(name)!r}")
        text = text[:match.start()] + f"{begin_marker(name)}\n\n{BLOCKS[name](root)}\n\n" + text[end:]
    return config_document.with_sections(text)


def pages(root: Path) -> list[Path]:
    """The pages that may hold generated blocks: README.md and docs/*.md."""
    return [root / "README.md", *sorted((root / DOCS).glob("*.md"))]


def write_or_check(root: Path, write: bool) -> int:
    """Rewrite (``write``) or check every page's generated blocks; 1 when a checked page differs."""
    stale = []
    for page in pages(root):
        text = page.read_text()
        wanted = with_blocks(text, root, str(page.relative_to(root)))
        if wanted != text:
            stale.append(page)
            if write:
                page.write_text(wanted)
                print(f"wrote {page.relative_to(root)}")
    if not write:
        for page in stale:
            print(f"{page.relative_to(root)} is not what the data give: run `make docs`", file=sys.stderr)
    return 1 if stale and not write else 0


# --- command line ---------------------------------------------------------------------------

def run_runs(root: Path, names: Sequence[str], only_stale: bool, commit: str | None = None) -> int:
    """Run the named docs runs (all when none is named; with ``only_stale`` those missing or stale)."""
    unknown = [n for n in names if n not in RUNS]
    if unknown:
        print(f"docs_tables: no docs run {unknown}; known: {', '.join(RUNS)}", file=sys.stderr)
        return 2
    chosen = [RUNS[n] for n in names] if names else list(RUNS.values())
    if only_stale:
        chosen = [r for r in chosen if _is_stale(root, r)]
    # The package that runs is the one imported (a clean copy of a commit: say which with --commit).
    source = {"commit": commit, "changed": []} if commit else _source(Path(__file__).resolve().parents[2])
    for index, run in enumerate(chosen, 1):
        start = time.perf_counter()
        print(f"docs run {index}/{len(chosen)} {run.name}: {run.command()}", flush=True)
        summary = execute(run, root, source)
        print(f"  {summary['outcome']}, {summary['links_cut']}/{summary['links_total']} links, "
              f"{len(summary['passages'])} passages, {time.perf_counter() - start:.0f} s", flush=True)
    return 0


def _is_stale(root: Path, run: DocRun) -> bool:
    try:
        _, record = load_run(root, run.name)
    except FileNotFoundError:
        return True
    return bool(stale_parameters(run, record))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m arms_cell.study.docs_tables",
                                     description=__doc__.splitlines()[0])
    action = parser.add_mutually_exclusive_group()
    action.add_argument("--write", action="store_true", help="rewrite the generated blocks of docs/*.md")
    action.add_argument("--run", nargs="*", metavar="NAME", help="run these docs runs (none named: every one)")
    action.add_argument("--list", action="store_true", help="list the docs runs and whether each is stale")
    parser.add_argument("--stale", action="store_true", help="with --run: only the runs missing or stale")
    parser.add_argument("--commit", help="with --run: the commit the imported package is a clean copy of "
                        "(default: its git checkout's HEAD and changed files)")
    parser.add_argument("--root", type=Path, default=Path.cwd(), help="the repository (default: here)")
    args = parser.parse_args(argv)
    if args.run is not None:
        return run_runs(args.root, args.run, args.stale, args.commit)
    if args.list:
        for run in RUNS.values():
            state = "stale or missing" if _is_stale(args.root, run) else "current"
            print(f"{run.name:<20} {state:<17} {run.command()}")
        return 0
    return write_or_check(args.root, args.write)


if __name__ == "__main__":
    sys.exit(main())
