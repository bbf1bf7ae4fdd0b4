"""How well the online correction could do with perfect sight: one in-process run of experiment 2
in which each new line's measurement is replaced by the true valley's offset from the plan at
the knife, y_v(x_k) − y^d(x_k) (:mod:`arms_cell.sim.valley`, the tracking error's own reference),
taken where the knife will be when it follows it (as ``correction_shape`` takes it), read when
each line arrives (no camera latency, no noise); everything else (the fit over
``correction_window``, the hold, the knife's loop) is the cell's. The gap between this run and
the cell's own is what better sight of the valley could still win; what remains in this run is
the lines' rate and the knife's tracking.

    .venv/bin/python benchmarks/correction_bound.py [--params-file FILE] [--set NAME=VALUE ...]

Prints the cell's own run and the bound, RMS and max per passage (mm). Ground truth steers the
knife here only: the package's controllers never read it.
"""

from __future__ import annotations

import argparse
from typing import Callable

import numpy as np

from arms_cell.cell.runner import InProcessCell
from arms_cell.config.cli import add_parameter_arguments, parameters_of
from arms_cell.control.cartesian import CartesianTarget
from arms_cell.model.robot import ArmState
from arms_cell.sim.valley import midline_at
from arms_cell.study.tables import MM, per_passage


def measure_true_valley(cell: InProcessCell) -> None:
    """Make the cutting controller measure the true valley at the knife at each new line."""
    controller = cell.cutting.controller
    corrected = controller.corrected

    def with_true_valley(target: CartesianTarget, state: ArmState, guide_line: np.ndarray | None, stamp: float,
                         planned_y_at: Callable[[float], float], t: float, direction: float = 1.0) -> CartesianTarget:
        if guide_line is not None and stamp > controller.correction.last_stamp:
            x_knife = controller.knife_x_following(target, state, t - stamp, direction)
            faces = cell.scene.valley_faces()
            valley = None if faces is None else midline_at(*faces, x_knife)
            if valley is not None:
                controller.correction.measure(stamp, valley - planned_y_at(x_knife))
                guide_line = None  # measured: the controller only predicts from it
        return corrected(target, state, guide_line, stamp, planned_y_at, t, direction)

    controller.corrected = with_true_valley


def figures(summary: dict) -> str:
    rms, peak = (per_passage(summary, key, scale=MM) for key in ("tracking_error_rms_m", "tracking_error_max_m"))
    return f"{summary['outcome']}, RMS {rms} mm, max {peak} mm, muscle damage {summary['muscle_damage']}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_parameter_arguments(parser)
    args = parser.parse_args()
    params = parameters_of(args, 2, node_name="experiment")
    print(f"the cell's correction {' '.join(args.assignments)}: {figures(InProcessCell(params).run())}")
    bound = InProcessCell(params)
    measure_true_valley(bound)
    print(f"the true valley at the knife {' '.join(args.assignments)}: {figures(bound.run())}")


if __name__ == "__main__":
    main()
