"""The cell in one process: scene, camera, both controllers and the supervisor, in lockstep.

Each control period k (t_k = k dt), with the timing of :mod:`arms_cell.cell.timing` that the
node graph realises with messages:

1. both controllers answer the state at t_k, using the supervisor's decision of period
   k - SUPERVISOR_DELAY and the last guide line usable at k (camera latency);
2. the supervisor answers the state at t_k (knife position, intact links, that guide line);
3. the camera takes an image from the intact links at t_k when one is due, at the depth of
   the passage of the decision used in step 1 (the top of the surface before the first); with
   ``vision.source: camera`` the scene renders the eye-in-hand camera's colour and depth
   images at t_k instead, and the line is extracted from them with the camera's pose from the
   camera arm's kinematics (whose controller also answers the state at t_k in step 1);
4. the figures of the run take their sample at t_k;
5. the scene advances to t_{k+1} under the torques answering the state of step k - d
   (d = ``sim.command_delay``: those of step 1 when d = 0; the hold while k < d); its cut and
   damage events carry the passage of the decision those torques used (the one the knife
   executes).

The supervisor's decision travels as the float64 vector of
:mod:`arms_cell.supervisor.segment_codec` here too, so both runners plan the same motion.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from arms_cell.cell.metrics import CameraLineFigures, RunFigures, RunTotals, StepSample, make_summary
from arms_cell.cell.periods import Frame, Period, PeriodObserver
from arms_cell.cell.tasks import CameraArmTask, CuttingArmTask, PullingArmTask, hold_torques
from arms_cell.cell.timing import Decisions, GuideLineInbox, StepHistory, camera_schedule, command_source, end_of_run
from arms_cell.config.cell import ARM_NAMES, CAMERA_ARM, CellParams
from arms_cell.sim.scene import Scene
from arms_cell.supervisor.passages import Supervisor, knife_reach
from arms_cell.supervisor.segment_codec import SupervisorTick, TickDecoder, encode_decision
from arms_cell.vision.camera import Camera


class TickChannel:
    """The supervisor's decision at each step, through the wire format the graph uses."""

    def __init__(self) -> None:
        self._decode = TickDecoder()

    def send(self, step: int, supervisor: Supervisor) -> SupervisorTick:
        return self._decode(encode_decision(step, supervisor))


class InProcessCell:
    """The whole cell in this process; :meth:`run` returns the summary. An :attr:`observer`, if
    set, is told of every period (:class:`~arms_cell.cell.periods.PeriodObserver`)."""

    def __init__(self, params: CellParams, gui: bool = False) -> None:
        self.params = params
        self.observer: PeriodObserver | None = None
        self.scene = Scene(params, gui=gui)
        self.dt = self.scene.dt
        self.camera = Camera(params.camera)
        q_cut = np.asarray(params.cutting_arm.initial_posture)
        q_pull = np.asarray(params.pulling_arm.initial_posture)
        self.cutting = CuttingArmTask(self.scene.models["cutting_arm"], params.cutting_controller, q_cut,
                                      params.correction_returns, params.correction_at_knife)
        self.pulling = PullingArmTask(self.scene.models["pulling_arm"], params.pulling_controller, q_pull)
        self.camera_arm = (CameraArmTask(self.scene.models["camera_arm"], params.camera_controller,
                                         np.asarray(params.camera_arm.initial_posture))
                           if CAMERA_ARM in self.scene.arm_names else None)
        knife = self.scene.reading("cutting_arm")
        self.supervisor = Supervisor(params.supervisor, knife.tool_position, knife.tool_rotation,
                                     reach_check=knife_reach(self.scene.models["cutting_arm"]),
                                     retreat_to_start=params.retreat_to_start,
                                     span_widest=params.span_widest)
        self.ticks = TickChannel()
        self.decisions = Decisions(self.ticks.send(-1, self.supervisor))
        self.schedule = camera_schedule(params)
        self.lines = GuideLineInbox(self.schedule)
        self.delay = params.sim.command_delay
        self.answers: StepHistory[dict[str, np.ndarray]] = StepHistory(keep=self.delay + 1)
        self.figures = RunFigures(self.scene.tissue.n_links, steady_speed=params.run.steady_speed,
                                  max_travel=params.pulling_controller.max_travel)
        self.line_figures = CameraLineFigures() if self.camera_arm is not None else None

    def step(self) -> StepSample:
        scene, k, t = self.scene, self.scene.step_index, self.scene.time
        cut, pull = scene.reading("cutting_arm"), scene.reading("pulling_arm")
        decision = self.decisions.used_at(k)
        line, line_stamp = self.lines.line_for(k)
        cutting = self.cutting.command(t, cut.q, cut.v, decision, line, line_stamp)
        pulling = self.pulling.command(pull.q, pull.v, scene.wrench, decision)
        torques = {"cutting_arm": cutting.output.torque, "pulling_arm": pulling.torque}
        if self.camera_arm is not None:
            eye = scene.reading("camera_arm")
            torques["camera_arm"] = self.camera_arm.command(t, eye.q, eye.v, decision).torque
        self.supervisor.update(t, cut.tool_position, scene.tissue.n_intact, line, line_stamp)
        tick = self.ticks.send(k, self.supervisor)
        self.decisions.add(tick)
        frame = self.capture(t, decision) if self.schedule.due(k) else None
        if frame is not None:
            self.lines.add(k, frame.line)
        if self.observer is not None:
            self.observer.period(self, Period(k, decision, torques, cutting, frame))
        valley = scene.valley_reading()
        sample = StepSample(
            t, tick, None if valley is None else valley.error, float(scene.wrench[:3] @ self.pulling.direction),
            float(pull.tool_position[1]), float(np.linalg.norm(pull.tool_twist[:3])),
            self.pulling.travel(pull.tool_position), scene.tissue.n_intact, float(cut.tool_position[2]),
            None if valley is None else valley.clearance,
        )
        self.figures.add(sample)
        self.answers.add(k, torques)
        source = command_source(k, self.delay)
        applied = (hold_torques(scene, self.params.lockstep.hold_damping) if source is None
                    else self.answers.get(source))
        scene.step(applied, self.decisions.used_at(k - self.delay).passage)
        return sample

    def capture(self, t: float, decision: SupervisorTick) -> Frame:
        """The camera's frame of the current state, its line at the depth of ``decision``'s
        passage: from the intact links' nodes, or from the rendered images and the camera's pose
        by forward kinematics of the camera arm's joints (what the vision node computes from
        /camera_arm/joint_states), measured against the true top line."""
        scene, ceiling = self.scene, decision.viewing_depth
        nodes = scene.tissue.link_node_cloud()
        if self.camera_arm is None:
            return Frame(self.camera.capture_links(t, nodes, ceiling, decision.cut_depth))
        rgb, depth = scene.render_camera()
        eye = scene.reading(CAMERA_ARM)  # its tool pose is the forward kinematics of its joints
        line = self.camera.capture_image(t, rgb, depth, eye.tool_rotation, eye.tool_position, ceiling)
        self.line_figures.add(decision.passage, line, self.camera.true_line(nodes, ceiling))
        return Frame(line, (rgb, depth))

    @property
    def finished(self) -> bool:
        """The run ends at the first state whose decision in use says the run is over, or at
        ``run.max_sim_time`` (:func:`arms_cell.cell.timing.end_of_run`, as in the graph)."""
        k = self.scene.step_index
        return end_of_run(k, self.decisions.used_at(k), self.params)

    def run(self) -> dict[str, Any]:
        """Run to the end (separated, failed, or out of time) and return the summary."""
        start = time.perf_counter()
        while not self.finished:
            self.step()
        wall = time.perf_counter() - start
        return self.summary(wall)

    def summary(self, wall_time: float) -> dict[str, Any]:
        tissue, supervisor = self.scene.tissue, self.supervisor
        totals = RunTotals(
            links_total=tissue.n_links, links_cut=len(tissue.cut_events), links_broken=len(tissue.break_events),
            links_intact=tissue.n_intact, muscle_damage=tissue.damage.count(),
            muscle_damage_max_depth_m=tissue.damage.max_depth,
            torque_clamps={arm: self.scene.arms[arm].guard.clamp_count for arm in ARM_NAMES},
            joint_limit_crossings={arm: self.scene.limit_crossings[arm] for arm in ARM_NAMES},
        )
        return make_summary(self.params, self.figures, totals, supervisor.phase, supervisor.failure,
                            self.scene.step_index, wall_time, self.line_figures)
