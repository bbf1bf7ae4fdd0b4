"""What both runners' commands (``experiment`` and ``cell``) write and print: the run's
parameter file, its summary.json and the summary's lines."""

from __future__ import annotations

import argparse
import json
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from arms_cell.config.cell import CellParams
from arms_cell.config.files import write_parameter_file
from arms_cell.errors import ArmsCellError

PARAMS_FILE = "params.yaml"
BAG_DIRECTORY = "bag"
SUMMARY_FILE = "summary.json"


def add_output_arguments(parser: argparse.ArgumentParser) -> None:
    """``--out DIR`` and ``--overwrite``, as both runners' commands take them."""
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder (created)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the run DIR already holds (its bag and summary); without it such a DIR is "
                             "refused")


#: The empty file :func:`claim_output` creates and removes to know that ``--out`` is writable.
WRITE_PROBE = ".arms_cell_write_probe"


def claim_output(out: Path, overwrite: bool) -> None:
    """Make ``out`` ready for a new run: refused (ArmsCellError naming what is there) if it holds
    an earlier run's bag or summary, unless ``overwrite``, which removes them (as ``ros2 bag
    record`` refuses an existing output). ArmsCellError too where nothing can be written (a
    read-only or full file system, a path through a file)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / WRITE_PROBE).touch()
        (out / WRITE_PROBE).unlink()
    except OSError as exc:
        raise ArmsCellError(f"--out {out}: the run's output cannot be written there ({exc})") from exc
    held = [path for path in (out / BAG_DIRECTORY, out / SUMMARY_FILE) if path.exists()]
    if held and not overwrite:
        raise ArmsCellError(f"{out} already holds a run ({', '.join(path.name for path in held)}): "
                            "give --overwrite to replace it, or another --out")
    for path in held:
        shutil.rmtree(path) if path.is_dir() else path.unlink()


def write_run_parameters(params: CellParams, out: Path, extra: Mapping[str, Any] | None = None,
                         header: str = "") -> Path:
    """DIR/params.yaml: every parameter of the run, the bag's directory and this file (which
    the bag keeps in its metadata), and ``extra`` values, for every node (``/**``)."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / PARAMS_FILE
    values = params.values()
    values.update(extra or {})
    values["recorder.output"] = str(out / BAG_DIRECTORY)
    values["recorder.params_file"] = str(path)
    return write_parameter_file(path, values, header=header or f"# Parameters of the run in {out}.\n")


def write_summary(summary: dict, out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / SUMMARY_FILE
    path.write_text(json.dumps(summary, indent=2) + "\n")
    return path


def print_summary(summary: dict) -> None:
    print(f"experiment {summary['experiment']}: {summary['outcome']}, "
          f"{summary['links_cut']}/{summary['links_total']} links cut, "
          f"muscle damage {summary['muscle_damage']}, "
          f"sim {summary['sim_time_s']:.1f} s in {summary['wall_time_s']:.1f} s "
          f"(x{summary['real_time_factor']:.2f} real time)")
    for p in summary["passages"]:
        print(f"  passage {p['passage']} z={p['depth_m']:.2f} m: {p['links_cut']:2d} links, "
              f"error rms {p['tracking_error_rms_m'] * 1e3:.2f} mm max {p['tracking_error_max_m'] * 1e3:.2f} mm, "
              f"force {p['pulling_force_mean_n']:.1f} +- {p['pulling_force_std_n']:.1f} N, "
              f"pull dy {p['pulling_y_displacement_m'] * 1e3:.1f} mm")
