"""``report``: figures and tables of recorded runs, from their bags alone (no ROS graph).

    report BAG_DIR [BAG_DIR ...] --out DIR

Writes DIR/report.md with the x-y plot of each passage (paper Figs. 7/8), the pulling force and
pulling-frame position (Fig. 9), the links cut over time and the summary tables; with several
bags (e.g. experiments 1 and 2), one column per bag. Problems (a bag that cannot be read, a
missing topic, a truncated file) are printed on stderr and listed in the report; exits 0 when
something was reported, 1 when nothing could be.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

from arms_cell.config.cli import help_text
from arms_cell.errors import ArmsCellError
from arms_cell.report.data import Run, load_run
from arms_cell.report.document import write_report

EXIT_OK, EXIT_NOTHING = 0, 1


def label_runs(runs: list[Run]) -> None:
    """Name each run by its experiment, adding its bag's path where two share one."""
    repeated = Counter(run.experiment for run in runs)
    for run in runs:
        run.label = f"experiment {run.experiment}"
        if repeated[run.experiment] > 1:
            run.label += f" ({run.bag.parent.name}/{run.bag.name})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="report", **help_text(__doc__))
    parser.add_argument("bags", nargs="+", type=Path, metavar="BAG_DIR", help="rosbag2 directory of a run")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder (report.md and PNGs)")
    args = parser.parse_args(argv)
    runs = []
    for bag in args.bags:
        try:
            run = load_run(bag)
        except ArmsCellError as exc:
            print(f"report: error: {exc}: nothing reported for this bag", file=sys.stderr)
            continue
        for problem in run.problems:
            print(f"report: warning: {problem}", file=sys.stderr)
        if run.empty:
            print(f"report: error: {bag}: nothing to report from this bag", file=sys.stderr)
        else:
            runs.append(run)
    if not runs:
        print("report: error: no bag could be reported; nothing written", file=sys.stderr)
        return EXIT_NOTHING
    label_runs(runs)
    print(f"report: {write_report(runs, args.out)}")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
