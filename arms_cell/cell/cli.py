"""``experiment``: run the paper's experiment 1 or 2 in one process and write its summary.

    experiment --experiment {1,2} --out DIR [--params-file FILE ...] [--set NAME=VALUE ...] [--gui]

Writes DIR/summary.json (see README, "Outputs"); exits 0 when the muscles were separated,
1 when the run ended without separation, 2 on a bad configuration.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from arms_cell.cell.preflight import check_cell
from arms_cell.cell.runner import InProcessCell
from arms_cell.config.cli import add_parameter_arguments, parameters_of
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode


def write_summary(summary: dict, out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / "summary.json"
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="experiment", description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", type=int, choices=(1, 2), default=2,
                        help="1: guide line fixed at each passage's start; 2: online visual correction")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    add_parameter_arguments(parser)
    parser.add_argument("--gui", action="store_true", help="show the PyBullet window")
    args = parser.parse_args(argv)
    try:
        params = parameters_of(args, args.experiment, node_name="experiment")
        check_cell(params)
        cell = InProcessCell(params, gui=args.gui or params.sim.gui)
    except ArmsCellError as exc:
        print(f"experiment: error: {exc}", file=sys.stderr)
        return ExitCode.BAD_CONFIGURATION
    print(f"experiment: {cell.scene.integration_note}")
    summary = cell.run()
    summary["params_files"] = list(args.params_file)
    summary["params_set"] = list(args.assignments)
    written = write_summary(summary, args.out)
    print_summary(summary)
    print(f"summary: {written}")
    return ExitCode.SEPARATED if summary["separated"] else ExitCode.NOT_SEPARATED


if __name__ == "__main__":
    sys.exit(main())
