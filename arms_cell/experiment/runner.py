"""The cell in one process: scene, camera, both controllers and the supervisor, in lockstep.

Each control period k (t_k = k dt), with the timing of :mod:`arms_cell.timing` that the
node graph realises with messages:

1. both controllers answer the state at t_k, using the supervisor's decision of period
   k - SUPERVISOR_DELAY and the last guide line usable at k (camera latency);
2. the supervisor answers the state at t_k (knife position, intact links, that guide line);
3. the camera takes an image from the intact links at t_k when one is due, at the depth of
   the passage of the decision used in step 1 (the top of the surface before the first);
4. the figures of the run take their sample at t_k;
5. the scene advances to t_{k+1} under the torques of step 1.

The supervisor's decision travels as the float64 vector of
:mod:`arms_cell.supervisor.segment_codec` here too, so both runners plan the same motion.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arms_cell.config.tissue import TissueParams
from arms_cell.control.computed_torque import CUTTING_SPECS
from arms_cell.control.impedance import PULLING_SPECS
from arms_cell.control.tasks import CuttingArmTask, PullingArmTask
from arms_cell.experiment.preflight import check_cell
from arms_cell.experiment.metrics import RunFigures, RunTotals, StepSample, make_summary
from arms_cell.model.arms import ARM_SPECS
from arms_cell.params import ParamSpec, read_parameter_file, resolve
from arms_cell.sim.scene import SCENE_SPECS, Scene
from arms_cell.supervisor.passages import SUPERVISOR_SPECS, Supervisor, knife_reach
from arms_cell.supervisor.segment_codec import SupervisorTick, TickDecoder, encode
from arms_cell.bag.recording import RECORDER_SPECS
from arms_cell.timing import LOCKSTEP_SPECS, Decisions, GuideLineInbox, camera_schedule
from arms_cell.vision.camera import CAMERA_SPECS, Camera, camera_params

RUN_SPECS: list[ParamSpec] = [
    ParamSpec("run.max_sim_time", 90.0, "stop the run after this much simulated time, s", 0.1, 3600.0),
    ParamSpec("run.steady_speed", 0.01, "the pull is steady while the pulling tool is slower than this "
              "(and off its travel stop), m/s",
              0.0, 1.0),
]

#: Every parameter of the cell (the groups of config/cell.yaml).
CELL_SPECS: list[ParamSpec] = (
    ARM_SPECS + SCENE_SPECS + CAMERA_SPECS + CUTTING_SPECS + PULLING_SPECS + SUPERVISOR_SPECS
    + TissueParams.specs("tissue") + RUN_SPECS + LOCKSTEP_SPECS + RECORDER_SPECS
)


def load_cell_parameters(path: str | Path, experiment: int, node_name: str = "experiment") -> dict[str, Any]:
    """All cell parameters from a ROS 2 parameter file, validated; ``experiment`` 1 or 2 sets
    the online correction off or on (paper §IV)."""
    params = resolve(CELL_SPECS, read_parameter_file(path, node_name), str(path))
    params["cutting_controller.online_correction"] = experiment == 2
    check_cell(params, str(path))
    return params


class TickChannel:
    """The supervisor's decision at each step, through the wire format the graph uses."""

    def __init__(self) -> None:
        self._decode = TickDecoder()

    def send(self, step: int, supervisor: Supervisor) -> SupervisorTick:
        passage = supervisor.passage_index
        depth = supervisor.depth_of(passage) if passage > 0 else 0.0
        return self._decode(encode(step, supervisor.phase, passage, depth, supervisor.segment))


class InProcessCell:
    """The whole cell in this process; :meth:`run` returns the summary."""

    def __init__(self, params: Mapping[str, Any], gui: bool = False) -> None:
        self.params = dict(params)
        self.scene = Scene(self.params, TissueParams.from_values(self.params, "tissue"), gui=gui)
        self.dt = self.scene.dt
        self.camera = Camera(camera_params(self.params))
        q_cut = np.asarray(self.params["cutting_arm.initial_posture"])
        q_pull = np.asarray(self.params["pulling_arm.initial_posture"])
        self.cutting = CuttingArmTask(self.scene.models["cutting_arm"], self.params, q_cut, self.dt)
        self.pulling = PullingArmTask(self.scene.models["pulling_arm"], self.params, q_pull)
        knife = self.scene.reading("cutting_arm")
        self.supervisor = Supervisor(self.params, knife.tool_position, knife.tool_rotation,
                                     reach_check=knife_reach(self.scene.models["cutting_arm"]))
        self.ticks = TickChannel()
        self.decisions = Decisions(self.ticks.send(-1, self.supervisor))
        self.schedule = camera_schedule(self.params)
        self.lines = GuideLineInbox(self.schedule)
        self.figures = RunFigures(self.scene.tissue.n_links, steady_speed=self.params["run.steady_speed"],
                                  max_travel=self.params["pulling_controller.max_travel"])

    def step(self) -> StepSample:
        scene, k, t = self.scene, self.scene.step_index, self.scene.time
        cut, pull = scene.reading("cutting_arm"), scene.reading("pulling_arm")
        decision = self.decisions.used_at(k)
        line, line_stamp = self.lines.line_for(k)
        cutting = self.cutting.command(t, cut.q, cut.v, decision, line)
        pulling = self.pulling.command(pull.q, pull.v, scene.wrench, decision)
        self.supervisor.update(t, cut.tool_position, scene.tissue.n_intact, line, line_stamp)
        tick = self.ticks.send(k, self.supervisor)
        self.decisions.add(tick)
        if self.schedule.due(k):
            self.lines.add(k, self.camera.capture_links(t, scene.tissue.intact_link_nodes(), decision.viewing_depth))
        sample = StepSample(
            t, tick, scene.true_guide_error(), float(scene.wrench[:3] @ self.pulling.direction),
            float(pull.tool_position[1]), float(np.linalg.norm(pull.tool_twist[:3])),
            self.pulling.travel(pull.tool_position), scene.tissue.n_intact, float(cut.tool_position[2]),
        )
        self.figures.add(sample)
        scene.passage = tick.passage
        scene.step(cutting.output.torque, pulling.torque)
        return sample

    def run(self) -> dict[str, Any]:
        """Run to the end (separated, failed, or out of time) and return the summary."""
        max_steps = int(round(self.params["run.max_sim_time"] / self.dt))
        start = time.perf_counter()
        while not self.supervisor.finished and self.scene.step_index < max_steps:
            self.step()
        wall = time.perf_counter() - start
        return self.summary(wall)

    def summary(self, wall_time: float) -> dict[str, Any]:
        tissue, supervisor = self.scene.tissue, self.supervisor
        totals = RunTotals(
            links_total=tissue.n_links, links_cut=len(tissue.cut_events), links_broken=len(tissue.break_events),
            links_intact=tissue.n_intact, muscle_damage=tissue.damage.count(),
            muscle_damage_max_depth_m=tissue.damage.max_depth,
            torque_clamps={arm: a.guard.clamp_count for arm, a in self.scene.arms.items()},
            joint_limit_crossings=dict(self.scene.limit_crossings),
        )
        outcome = supervisor.phase.value if supervisor.finished else "timeout"
        return make_summary(self.params, self.figures, totals, outcome, supervisor.failure,
                            self.scene.step_index, self.dt, wall_time)
