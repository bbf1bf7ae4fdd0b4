"""How well the online correction could do with better sight of the valley: in-process runs of
experiment 2 in which each new line's measurement is replaced by another sight of the valley's
offset from the plan, taken where the knife will be when it follows it (as
``correction_shape`` takes it); everything else (the fit over ``correction_window``, the hold,
the knife's loop) is the cell's. Two sights:

- *the true valley at the knife*: y_v(x_k) − y^d(x_k) (:mod:`arms_cell.sim.valley`, the tracking
  error's own reference), read when each line arrives: no camera latency, no noise, a bound;
- *the level's links seen*: the midpoints of the links at the knife's level (within
  ``correction_level_band`` of its height), intact or cut (a cut link's midpoint is the midline
  of the faces it joined), as they were at the frame's state, with the camera's noise
  ``noise_sigma`` on each coordinate, interpolated along x: what a geometric source that also
  saw the opened valley behind the cutting front would give, with the frames' latency.

The gap between these runs and the cell's own is what better sight could still win; what remains
is the lines' rate, latency and the knife's tracking.

    .venv/bin/python benchmarks/correction_bound.py [--params-file FILE] [--set NAME=VALUE ...]

Prints the three runs, RMS and max per passage (mm). Ground truth steers the knife here only:
the package's controllers never read it.
"""

from __future__ import annotations

import argparse
from typing import Callable

import numpy as np

from arms_cell.cell.periods import Frame
from arms_cell.cell.runner import InProcessCell
from arms_cell.config.cli import add_parameter_arguments, parameters_of
from arms_cell.control.cartesian import CartesianTarget
from arms_cell.model.robot import ArmState
from arms_cell.sim.valley import midline_at
from arms_cell.study.tables import MM, per_passage
from arms_cell.supervisor.segment_codec import SupervisorTick
from arms_cell.vision.guide_line import link_midpoints

#: Sight of the valley at the knife's following x for a line stamped ``stamp`` (s), or None.
Sight = Callable[[CartesianTarget, float, float], float | None]


def measure_by(cell: InProcessCell, sight: Sight) -> None:
    """Make the cutting controller measure each new line's δ by ``sight`` where it has one."""
    controller = cell.cutting.controller
    corrected = controller.corrected

    def with_sight(target: CartesianTarget, state: ArmState, guide_line: np.ndarray | None, stamp: float,
                   planned_y_at: Callable[[float], float], t: float, direction: float = 1.0) -> CartesianTarget:
        if guide_line is not None and stamp > controller.correction.last_stamp:
            x_knife = controller.knife_x_following(target, state, t - stamp, direction)
            valley = sight(target, stamp, x_knife)
            if valley is not None:
                controller.correction.measure(stamp, valley - planned_y_at(x_knife))
                guide_line = None  # measured: the controller only predicts from it
        return corrected(target, state, guide_line, stamp, planned_y_at, t, direction)

    controller.corrected = with_sight


def true_valley(cell: InProcessCell) -> Sight:
    """y_v at the knife's following x, from the faces as they are when the line arrives."""
    def sight(target: CartesianTarget, stamp: float, x_knife: float) -> float | None:
        faces = cell.scene.valley_faces()
        return None if faces is None else midline_at(*faces, x_knife)
    return sight


def level_links_seen(cell: InProcessCell) -> Sight:
    """The level's link midpoints (intact or cut) of the frame stamped ``stamp``, noisy, at x_k."""
    camera, band = cell.params.camera, cell.params.cutting_controller.correction_level_band
    noise = np.random.default_rng(camera.seed + 1)  # its own draws: the cell's line keeps its noise
    seen: dict[int, np.ndarray] = {}
    capture = cell.capture

    def capture_with_links(t: float, decision: SupervisorTick) -> Frame:
        midpoints = link_midpoints(cell.scene.tissue.link_endpoints().reshape(-1, 3))
        seen[cell.scene.step_index] = midpoints + noise.normal(0.0, camera.noise_sigma, size=midpoints.shape)
        return capture(t, decision)

    def sight(target: CartesianTarget, stamp: float, x_knife: float) -> float | None:
        midpoints = seen.get(round(stamp / cell.dt))
        if midpoints is None:
            return None
        level = midpoints[np.abs(midpoints[:, 2] - float(target.position[2])) <= band]
        level = level[np.argsort(level[:, 0], kind="stable")]
        if level.shape[0] < 2 or not level[0, 0] <= x_knife <= level[-1, 0]:
            return None
        return float(np.interp(x_knife, level[:, 0], level[:, 1]))

    cell.capture = capture_with_links
    return sight


def figures(summary: dict) -> str:
    rms, peak = (per_passage(summary, key, scale=MM) for key in ("tracking_error_rms_m", "tracking_error_max_m"))
    return f"{summary['outcome']}, RMS {rms} mm, max {peak} mm, muscle damage {summary['muscle_damage']}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_parameter_arguments(parser)
    args = parser.parse_args()
    params = parameters_of(args, 2, node_name="experiment")
    cell = " ".join(args.assignments)
    print(f"the cell's correction {cell}: {figures(InProcessCell(params).run())}", flush=True)
    for name, sight in (("the true valley at the knife", true_valley), ("the level's links seen", level_links_seen)):
        run = InProcessCell(params)
        measure_by(run, sight(run))
        print(f"{name} {cell}: {figures(run.run())}", flush=True)


if __name__ == "__main__":
    main()
