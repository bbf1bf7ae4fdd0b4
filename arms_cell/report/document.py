"""report.md: the figures (relative links) and the summary tables, one column per run."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from arms_cell.interfaces import topics
from arms_cell.report.data import Run
from arms_cell.report.figures import camera_frame_figure, force_position_figure, links_cut_figure, passage_figure
from arms_cell.report.scenes import (
    CELL_CAMERA,
    INSTANTS,
    MEAT_MARKERS,
    OVERVIEW_FILE,
    Snapshot,
    write_overview,
    write_pictures,
)

REPORT_FILE = "report.md"
MISSING = "-"

Row = tuple[str, Callable[[dict[str, Any]], str]]


def _number(value: float, digits: int, scale: float = 1.0) -> str:
    return "unknown" if not math.isfinite(value) else f"{value * scale:.{digits}f}"


#: Rows of the run table: label, text from a summary.json.
RUN_ROWS: list[Row] = [
    ("outcome", lambda s: s["outcome"] + (f" ({s['failure']})" if s["failure"] else "")),
    ("links cut / total", lambda s: f"{s['links_cut']} / {s['links_total']}"),
    ("links broken (torn, not cut)", lambda s: f"{s['links_broken']}"),
    ("muscle damage: events; deepest (mm)",
     lambda s: f"{s['muscle_damage']}; {_number(s['muscle_damage_max_depth_m'], 1, 1e3)}"),
    ("steady pulling force, mean ± std (N)",
     lambda s: f"{_number(s['pulling_force_steady_mean_n'], 1)} ± {_number(s['pulling_force_steady_std_n'], 1)}"),
    ("sim time (s)", lambda s: _number(s["sim_time_s"], 2)),
    ("wall time (s)", lambda s: _number(s["wall_time_s"], 1)),
    ("real-time factor", lambda s: _number(s["real_time_factor"], 3)),
]
#: Rows of each passage in the passage table: label, text from one entry of "passages".
PASSAGE_ROWS: list[Row] = [
    ("links cut", lambda p: f"{p['links_cut']}"),
    ("tracking error RMS / max (mm)",
     lambda p: f"{_number(p['tracking_error_rms_m'], 2, 1e3)} / {_number(p['tracking_error_max_m'], 2, 1e3)}"),
    ("pulling force mean ± std (N)",
     lambda p: f"{_number(p['pulling_force_mean_n'], 1)} ± {_number(p['pulling_force_std_n'], 1)}"),
    ("pulling frame y displacement (mm)", lambda p: _number(p["pulling_y_displacement_m"], 1, 1e3)),
    ("cutting phase (s)", lambda p: f"{p['t_start_s']:.2f} - {p['t_end_s']:.2f}"),
]


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])


def run_table(runs: list[Run]) -> str:
    """The run-level figures, one column per run."""
    rows = [[label] + [text(run.summary) if run.summary else MISSING for run in runs] for label, text in RUN_ROWS]
    return _table(["quantity"] + [run.label for run in runs], rows)


def passage_table(runs: list[Run]) -> str:
    """The per-passage figures (rows grouped by passage), one column per run."""
    by_run = [{p["passage"]: p for p in run.summary["passages"]} if run.summary else {} for run in runs]
    numbers = sorted(set().union(*by_run))
    rows = []
    for number in numbers:
        depth = next(p[number]["depth_m"] for p in by_run if number in p)
        for i, (label, text) in enumerate(PASSAGE_ROWS):
            head = f"{number} (z = {depth:.2f} m)" if i == 0 else ""
            rows.append([head, label] + [text(p[number]) if number in p else MISSING for p in by_run])
    return _table(["passage", "quantity"] + [run.label for run in runs], rows)


def write_report(runs: list[Run], out: Path) -> Path:
    """Draw the figures into ``out`` and write ``out/report.md``; returns its path."""
    out.mkdir(parents=True, exist_ok=True)
    numbers = sorted({p.number for run in runs for p in run.passages})
    passages = [(passage_figure(runs, n, out / f"xy_passage_{n}.png"), f"knife path, passage {n}") for n in numbers]
    force = force_position_figure(runs, out / "force_position.png")
    links = links_cut_figure(runs, out / "links_cut.png")
    text = ["# Meat-cutting cell: run report", "", "Bags:", ""]
    text += [f"- **{run.label}**: `{run.bag}` (parameters: {run.params_source})" for run in runs]
    if problems := [problem for run in runs for problem in run.problems]:
        text += ["", "## Problems met", ""] + [f"- {problem}" for problem in problems]
    text += ["", "## Summary", ""]
    if any(run.summary for run in runs):
        text += [run_table(runs), "", "### Per passage", "",
                 "Tracking error: distance in the x-y plane from the knife tip to the true valley (the "
                 "midline of the current faces of the passage's level, from the simulation: "
                 "arms_cell/sim/valley.py), during the cutting phase while a link holds. "
                 "Pulling force: the measured wrench along the pulling direction.", "", passage_table(runs)]
    else:
        text.append("No summary could be computed (see Problems met).")
    text += ["", "## Knife path in the x-y plane (paper Figs. 7 and 8)", "",
             "Experiment 1 follows the trajectory interpolated from the guide line seen at the end of each "
             "passage's descent; experiment 2 corrects it online from the camera (the paper's Fig. 8: the knife closer "
             "to the current guide line)."]
    text += _images(passages)
    text += ["", "## Pulling force and pulling-frame position (paper Fig. 9)"]
    text += _images([(force, "pulling force and pulling-frame y")])
    text += ["", "## Links cut over time"] + _images([(links, "links cut over time")])
    text += ["", "## The cell at the start and end of each cutting phase", ""] + scene_section(runs, out)
    seen = [(camera_frame_figure(run, out / f"camera_frames_{column}.png"), f"{run.label}: camera frames")
            for column, run in enumerate(runs, 1) if run.params.vision.source == "camera"]
    if seen:
        text += ["", "## The eye-in-hand camera's view", "",
                 f"A frame of {topics.COLOR_IMAGE.name} at the middle of each passage's cut, with the guide line "
                 f"extracted from it ({topics.GUIDE_LINE.name}, same stamp) projected back into it."]
        text += _images(seen)
    path = out / REPORT_FILE
    path.write_text("\n".join(text) + "\n")
    return path


def _images(figures: list[tuple[Path | None, str]]) -> list[str]:
    """Markdown image links (path, alt text) of the figures drawn, or why none was."""
    drawn = [(path, alt) for path, alt in figures if path is not None]
    if not drawn:
        return ["", "Not drawn: the bags lack the topics it needs (see Problems met)."]
    return [line for path, alt in drawn for line in ("", f"![{alt}]({path.name})")]


def scene_section(runs: list[Run], out: Path) -> list[str]:
    """Render each run's snapshots into ``out`` and lay them out: a row per passage, a start and
    an end column per run; and the overview, from the last run that has pictures."""
    cells: dict[tuple[int, int, str], str] = {}
    last: list[tuple[Snapshot, Path]] = []
    for column, run in enumerate(runs, 1):
        written = write_pictures(run.scenes, out, column, run.label)
        last = written or last
        for snapshot, path in written:
            lacks = f" (not in the bag near then: {', '.join(snapshot.missing)})" if snapshot.missing else ""
            alt = f"{run.label}, passage {snapshot.passage}, {snapshot.instant} of the cut"
            cells[column, snapshot.passage, snapshot.instant] = (f"![{alt}]({path.name})<br>"
                                                                 f"t = {snapshot.t:.2f} s{lacks}")
    if not cells:
        return ["Not drawn: no passage is known (see Problems met)."]
    overview = write_overview(last, out)
    text = ["Rendered from the bag alone with PyBullet's software renderer (two views of "
            f"{CELL_CAMERA.width} x {CELL_CAMERA.height} px side by side: the whole cell from a fixed camera at "
            f"{list(CELL_CAMERA.eye)} m, and the valley from a camera that follows the knife, behind its tip, above "
            "it and on muscle B's side), at the first and last period of each passage's cutting phase: the arms "
            "at the joint positions recorded then, placed by their models' forward kinematics (a thin rod per "
            "link, a ball per joint, the knife as a blade), the muscles from their surfaces on "
            f"{MEAT_MARKERS}, the aponeurosis links from {topics.LINK_MARKERS.name} (intact: green; cut: a yellow "
            "stub at each node), the table and the floor; a legend under each picture."]
    if overview is not None:
        text[0] += f" {OVERVIEW_FILE} is the picture at the end of the middle passage of the last run."
    text += ["", "The arms' models:", ""]
    text += [f"- {run.label}, {arm}: {source}" for run in runs for arm, source in run.scenes.arm_sources.items()]
    if lacking := [f"- {run.label}: {sentence}" for run in runs for sentence in run.scenes.not_shown]:
        text += ["", "Not shown:", ""] + lacking
    header = ["passage"] + [f"{run.label}, {instant}" for run in runs for instant in INSTANTS]
    numbers = sorted({number for _, number, _ in cells})
    rows = [[f"{number}"] + [cells.get((column, number, instant), MISSING)
                             for column in range(1, len(runs) + 1) for instant in INSTANTS] for number in numbers]
    return text + ["", _table(header, rows)]
