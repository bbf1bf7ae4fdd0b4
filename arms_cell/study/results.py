"""A study's outputs on disk: one folder per run, its record, and the table of every run.

    DIR/runs/<key>/record.json    the run's factors, status, exit status, error and timing
    DIR/runs/<key>/summary.json   the cell's summary (graph runs: also bag/, logs/, params.yaml)
    DIR/results.csv               one row per finished run (:func:`row`)

A run is finished when its record exists: a rerun of the same SPEC into the same DIR skips
it. Records are written whole (a temporary file renamed), so an interruption leaves none
half-written.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
from pathlib import Path
from typing import Any

from arms_cell.study.outcome import RunStatus
from arms_cell.study.plan import RunPlan

RECORD, SUMMARY = "record.json", "summary.json"
MM = 1e3
#: Per-passage columns: (column suffix, summary key, scale).
PASSAGE_COLUMNS = (("links_cut", "links_cut", 1.0), ("rms_mm", "tracking_error_rms_m", MM),
                   ("max_mm", "tracking_error_max_m", MM), ("force_mean_n", "pulling_force_mean_n", 1.0),
                   ("force_std_n", "pulling_force_std_n", 1.0))
PASSAGE_COLUMN = re.compile(r"^p(\d+)_")
#: Whole-run columns: (column, summary key, scale).
RUN_COLUMNS = (("links_cut", "links_cut", 1.0), ("links_total", "links_total", 1.0),
               ("links_broken", "links_broken", 1.0), ("muscle_damage", "muscle_damage", 1.0),
               ("damage_max_depth_mm", "muscle_damage_max_depth_m", MM),
               ("force_steady_mean_n", "pulling_force_steady_mean_n", 1.0),
               ("force_steady_std_n", "pulling_force_steady_std_n", 1.0), ("sim_time_s", "sim_time_s", 1.0),
               ("wall_time_s", "wall_time_s", 1.0))


def run_dir(out: Path, key: str) -> Path:
    """The folder of run ``key``."""
    return out / "runs" / key


def _write_whole(path: Path, data: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(path.suffix + ".partial")
    partial.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(partial, path)


def save_result(out: Path, plan: RunPlan, result: dict) -> dict:
    """Write run ``plan``'s summary (if any) and its record; return the record."""
    folder = run_dir(out, plan.key)
    if result.get("summary") is not None:
        _write_whole(folder / SUMMARY, result["summary"])
    record = {"key": plan.key, "index": plan.index, "experiment": plan.experiment, "runner": plan.runner,
              "factors": plan.factors, **{k: v for k, v in result.items() if k != "summary"}}
    _write_whole(folder / RECORD, record)
    return record


def finished_records(out: Path, plans: list[RunPlan]) -> dict[str, dict]:
    """The records already in ``out`` of the runs of ``plans``, by key."""
    found = {}
    for plan in plans:
        path = run_dir(out, plan.key) / RECORD
        if path.is_file():
            found[plan.key] = json.loads(path.read_text())
    return found


def load_summary(out: Path, key: str) -> dict | None:
    """Run ``key``'s summary, or None when it has none (it failed)."""
    path = run_dir(out, key) / SUMMARY
    return json.loads(path.read_text()) if path.is_file() else None


def row(record: dict, summary: dict | None) -> dict[str, Any]:
    """One row of the table: key, factors, outcome, exit status, error's last line, the
    summary's metrics (whole run, then per passage ``p<k>_...``)."""
    status = RunStatus(record["status"])
    error = record.get("error") or ""
    result: dict[str, Any] = {"key": record["key"], "experiment": record["experiment"], "runner": record["runner"],
                              **record["factors"], "status": status.value, "failed": status.failed,
                              "exit_status": record.get("exit_status"),
                              "error": error.strip().splitlines()[-1] if error.strip() else ""}
    if summary is None:
        return result
    result.update(outcome=summary["outcome"], separated=summary["separated"])
    for column, key, scale in RUN_COLUMNS:
        result[column] = summary[key] * scale
    result["passages"] = len(summary["passages"])
    for passage in summary["passages"]:
        for suffix, key, scale in PASSAGE_COLUMNS:
            value = passage[key]
            result[f"p{passage['passage']}_{suffix}"] = None if value is None else value * scale
    return result


def table_columns(rows: list[dict[str, Any]]) -> list[str]:
    """Every column of ``rows``: the others in first-seen order, then the passage columns by passage."""
    columns: list[str] = []
    passages: set[int] = set()
    for r in rows:
        for column in r:
            match = PASSAGE_COLUMN.match(column)
            if match:
                passages.add(int(match.group(1)))
            elif column not in columns:
                columns.append(column)
    return columns + [f"p{k}_{suffix}" for k in sorted(passages) for suffix, _, _ in PASSAGE_COLUMNS]


def _cell(value: Any) -> Any:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return json.dumps(value) if isinstance(value, (list, dict)) else value


def write_table(rows: list[dict[str, Any]], path: Path) -> Path:
    """``rows`` as CSV (empty cells where a run has no value)."""
    columns = table_columns(rows)
    with open(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=columns, extrasaction="raise")
        writer.writeheader()
        for r in rows:
            writer.writerow({c: _cell(r.get(c)) for c in columns})
    return path
