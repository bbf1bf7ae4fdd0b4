"""What each node of the cell publishes, message by message: one definition for the nodes, which
publish it, and for the in-process runner's bag (:mod:`arms_cell.nodes.in_process_bag`), which
writes it. Each returns ``(topic name, message)`` pairs in the order the node publishes them,
built from the cores' values by :mod:`arms_cell.nodes.convert`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from visualization_msgs.msg import Marker

from arms_cell.bag.cdr import serialize
from arms_cell.cell.tasks import CuttingCommand
from arms_cell.cell.timing import camera_schedule
from arms_cell.config.cell import CellParams
from arms_cell.interfaces import topics
from arms_cell.interfaces.arrays import LINK_NODE_FIELDS
from arms_cell.model.frames import WORLD_FRAME, ArmFrames, FrameTransform
from arms_cell.nodes import convert
from arms_cell.supervisor.passages import Phase, Supervisor
from arms_cell.supervisor.segment_codec import SupervisorTick, decision_of

if TYPE_CHECKING:  # the scene (PyBullet) is the sim's alone: the other nodes do not import it
    from arms_cell.sim.scene import Scene

#: A message and the topic it goes to.
Publication = tuple[str, Any]
#: The topics whose messages hold arrays rclpy cannot convert (:func:`arms_cell.nodes.convert.marker`'s
#: ``points_as_array``): a node publishes them as their CDR bytes (:func:`wire`).
AS_CDR = frozenset({topics.MEAT_MARKERS.name})


def wire(name: str, message: Any) -> Any:
    """What a node hands rclpy's ``publish`` for ``message`` on topic ``name``: the message, or
    for the topics of :data:`AS_CDR` its CDR bytes (the same bytes rclpy would send)."""
    return serialize(message) if name in AS_CDR else message
#: The eye-in-hand camera's colour (H, W, 3) uint8 and depth (H, W) float32 images of a state.
Images = tuple[np.ndarray, np.ndarray]

TABLE_FRAME = "table"
TOOL_POSE_PERIOD = 0.01  # s of sim time between tool poses (100 Hz)
TRACKING_ERROR_PERIOD = 0.01  # s of sim time between tracking errors (100 Hz)
PATH_COLOUR = (1.0, 0.85, 0.1, 1.0)  # the knife's planned path, in viewers
PATH_WIDTH = 0.002  # m
LINE_COLOUR = (0.1, 0.5, 1.0, 1.0)  # the guide line seen, in viewers
LINE_WIDTH = 0.002  # m
STATE_PERIOD = 0.5  # s of sim time between the supervisor's state reports


def every(period: float, dt: float) -> int:
    """Steps of ``dt`` s between messages of a ``period`` s (at least 1)."""
    return max(1, int(round(period / dt)))


class SimPublications:
    """The sim's messages: the fixed frames once (:meth:`fixed`), then those of each state
    (:meth:`state`): joint states, wrench and ground truth every period, the camera's input when
    a frame is due, /clock, tool poses, /tf, markers and status at their rates, and the tissue's
    events since the previous state."""

    def __init__(self, params: CellParams, scene: Scene) -> None:
        self.params = params
        self.dt = scene.dt
        self.schedule = camera_schedule(params)
        self.arm_names = scene.arm_names
        self.names = {arm: scene.models[arm].joint_names for arm in self.arm_names}
        self.frames = {arm: ArmFrames(scene.models[arm], f"{arm}/") for arm in self.arm_names}
        self.camera = scene.view.camera if scene.view is not None else None  # the renderer's pinhole
        self.optical_frame = (f"camera_arm/{scene.models['camera_arm'].tool_frame}" if self.camera is not None
                              else "")
        self.surfaces = {m: scene.tissue.surface_triangles(m) for m in ("A", "B")}  # fixed topology
        self.pose_every = every(TOOL_POSE_PERIOD, self.dt)
        self.clock_every = every(params.sim.clock_period, self.dt)
        self.marker_every = every(params.sim.marker_period, self.dt)
        self.tf_every = every(params.sim.tf_period, self.dt) if params.sim.tf_period > 0 else None
        self.reset(scene.step_index)

    @property
    def topics(self) -> list[topics.Topic]:
        """Every topic the sim publishes on."""
        per_arm = [table[arm] for table in (topics.ARM_JOINTS, topics.ARM_TOOL_POSES, topics.ARM_DESCRIPTIONS)
                   for arm in self.arm_names]
        images = [topics.COLOR_IMAGE, topics.DEPTH_IMAGE, topics.CAMERA_INFO] if self.camera is not None else []
        return [topics.CLOCK, *per_arm, topics.WRENCH, topics.GROUND_TRUTH, topics.SIM_EVENTS, topics.LINK_NODES,
                *images, topics.LINK_MARKERS, topics.SIM_STATUS, topics.MEAT_MARKERS, topics.TF, topics.TF_STATIC]

    def reset(self, step: int) -> None:
        """The next steps with tool poses, /tf and markers are ``step``; no event shown yet."""
        self.next_marker_step = self.next_pose_step = self.next_tf_step = step
        self.events_shown = (0, 0, 0)

    def fixed(self) -> list[Publication]:
        """Once, latched: /tf_static (world -> table top centre, world -> each arm's base) and
        each arm's robot description."""
        table = FrameTransform(WORLD_FRAME, TABLE_FRAME, np.eye(3),  # the table's top centre
                               np.array([*self.params.sim.table_center_xy, self.params.tissue.geometry.table_height]))
        edges = [table] + [self.frames[arm].static() for arm in self.arm_names]
        return [(topics.TF_STATIC.name, convert.tf_message(convert.stamp_of_step(0, self.dt), edges))] + [
            (topics.ARM_DESCRIPTIONS[arm].name, String(data=self.frames[arm].description())) for arm in self.arm_names]

    def state(self, scene: Scene, render: Callable[[], Images],
              status: Callable[[Time], DiagnosticArray]) -> Iterator[Publication]:
        """The messages of the current state, what the controllers wait on first (joint states,
        wrench), then the ground truth, the camera's input when a frame is due (the images from
        ``render``), then what only viewers and the recorder read (``status``: /sim/status)."""
        k = scene.step_index
        stamp = convert.stamp_of_step(k, self.dt)
        readings = {arm: scene.reading(arm) for arm in self.arm_names}
        for arm, reading in readings.items():
            yield topics.ARM_JOINTS[arm].name, convert.joint_state(stamp, self.names[arm], reading.q, reading.v,
                                                                   scene.applied_torque[arm])
        yield topics.WRENCH.name, convert.wrench_stamped(stamp, scene.wrench)
        yield topics.GROUND_TRUTH.name, convert.ground_truth(stamp, scene.ground_truth())
        if self.schedule.due(k):
            yield topics.LINK_NODES.name, convert.point_cloud(stamp, scene.tissue.link_node_cloud(), LINK_NODE_FIELDS)
            if self.camera is not None:
                rgb, depth = render()
                yield topics.COLOR_IMAGE.name, convert.image(stamp, self.optical_frame, rgb)
                yield topics.DEPTH_IMAGE.name, convert.image(stamp, self.optical_frame, depth)
                yield topics.CAMERA_INFO.name, convert.camera_info(stamp, self.optical_frame, self.camera)
        if k % self.clock_every == 0:
            yield topics.CLOCK.name, Clock(clock=stamp)
        if k >= self.next_pose_step:
            self.next_pose_step = k + self.pose_every
            for arm, reading in readings.items():
                yield topics.ARM_TOOL_POSES[arm].name, convert.pose_stamped(stamp, reading.tool_rotation,
                                                                            reading.tool_position)
        if self.tf_every is not None and k >= self.next_tf_step:
            self.next_tf_step = k + self.tf_every
            yield topics.TF.name, convert.tf_message(
                stamp, [edge for arm, reading in readings.items() for edge in self.frames[arm].moving(reading.q)])
        yield from self.events(scene, stamp)
        if k >= self.next_marker_step:
            self.next_marker_step = k + self.marker_every
            tissue = scene.tissue
            yield topics.LINK_MARKERS.name, convert.link_markers(stamp, tissue.link_endpoints(), tissue.intact)
            if self.params.sim.meat_markers:
                x = tissue.positions
                yield topics.MEAT_MARKERS.name, convert.meat_markers(
                    stamp, {muscle: x[triangles] for muscle, triangles in self.surfaces.items()})
            yield topics.SIM_STATUS.name, status(stamp)

    def events(self, scene: Scene, stamp: Time) -> list[Publication]:
        """The cut, break and damage events logged since the last state, one status each."""
        tissue = scene.tissue
        logs = (tissue.cut_events, tissue.break_events, tissue.damage.events)
        shown = self.events_shown
        if all(len(log) == n for log, n in zip(logs, shown)):
            return []
        cuts, breaks, damage = (log[n:] for log, n in zip(logs, shown))
        self.events_shown = tuple(len(log) for log in logs)
        return [(topics.SIM_EVENTS.name,
                 convert.diagnostic_array(stamp, convert.event_statuses(cuts, breaks, damage)))]


def sim_status(scene: Scene, stamp: Time, rejected: int, wall_time: float,
               message: str = "running") -> DiagnosticArray:
    """/sim/status: the run's counters, ``rejected`` commands so far, and the real-time factor
    over ``wall_time`` s since the first state; ``message`` is "running", or
    ``topics.RUN_ENDED`` once the run is over."""
    tissue = scene.tissue
    values = {
        "step": scene.step_index, "sim_time_s": f"{scene.time:.3f}",
        "links_intact": tissue.n_intact, "links_total": tissue.n_links,
        "muscle_damage": tissue.damage.count(), "rejected_commands": rejected,
        "torque_clamps_cutting_arm": scene.arms["cutting_arm"].guard.clamp_count,
        "torque_clamps_pulling_arm": scene.arms["pulling_arm"].guard.clamp_count,
        "real_time_factor": f"{scene.time / max(wall_time, 1e-9):.3f}",
    }
    return convert.diagnostic_array(stamp, [convert.diagnostic_status("arms_cell/sim", message, values)])


def effort_command(stamp: Time, torque: np.ndarray) -> Any:
    """An arm's answer to the state stamped ``stamp``: its joint torques (N m), no names."""
    return convert.joint_state(stamp, [], effort=torque)


class CuttingPublications:
    """What the cutting controller publishes besides its command: the knife's tracking error
    every TRACKING_ERROR_PERIOD, and its planned motion whenever the segment it follows changes."""

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.error_every = every(TRACKING_ERROR_PERIOD, dt)
        self.shown_segment: tuple | None = None

    def answer(self, step: int, command: CuttingCommand, tick: SupervisorTick) -> list[Publication]:
        """The messages of the answer to the state of ``step``, computed with decision ``tick``."""
        stamp = convert.stamp_of_step(step, self.dt)
        out = []
        if step % self.error_every == 0:
            out.append((topics.TRACKING_ERROR.name,
                        convert.vector3_stamped(stamp, command.target.position - command.position)))
        key = (tick.segment.t0, tick.phase)
        if key != self.shown_segment:
            self.shown_segment = key
            motion = tick.segment
            planned = np.array([motion.sample(s).position for s in np.linspace(motion.t0, motion.t_end, 50)])
            out += [(topics.DESIRED_PATH.name, convert.path(stamp, planned)),
                    (topics.DESIRED_PATH_MARKER.name, convert.marker(stamp, "desired_path", 0, Marker.LINE_STRIP,
                                                                     planned, PATH_COLOUR, width=PATH_WIDTH))]
        return out


def guide_line(step: int, dt: float, line: np.ndarray | None) -> list[Publication]:
    """The vision's messages for the frame of ``step``: the line seen ((M, 3) m, None: none
    seen, an empty path and a deleted marker) as a path and as a line strip."""
    stamp = convert.stamp_of_step(step, dt)
    return [(topics.GUIDE_LINE.name, convert.path(stamp, line)),
            (topics.GUIDE_LINE_MARKER.name, convert.marker(stamp, "guide_line", 0, Marker.LINE_STRIP, line,
                                                           LINE_COLOUR, width=LINE_WIDTH))]


class SupervisorPublications:
    """The supervisor's messages: its decision every period, its state on every change of phase
    or passage and every STATE_PERIOD s of sim time."""

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.reported: tuple | None = None
        self.next_report = 0.0

    def decision(self, step: int, supervisor: Supervisor, links_intact: int) -> list[Publication]:
        """The messages after ``supervisor`` was updated with the state of ``step``."""
        out = [(topics.SEGMENT.name,
                convert.supervisor_decision(convert.stamp_of_step(step, self.dt), decision_of(step, supervisor)))]
        t = step * self.dt
        passage = supervisor.passage_index
        key = (supervisor.phase, passage)
        if key == self.reported and t < self.next_report:
            return out
        self.reported, self.next_report = key, t + STATE_PERIOD
        level = DiagnosticStatus.ERROR if supervisor.phase is Phase.FAILED else DiagnosticStatus.OK
        values = {"step": step, "sim_time_s": f"{t:.3f}", "phase": supervisor.phase.value, "passage": passage,
                  "depth_m": supervisor.depth_of(passage) if passage > 0 else 0.0, "links_intact": links_intact,
                  "failure": supervisor.failure}
        status = convert.diagnostic_status("arms_cell/supervisor", supervisor.phase.value, values, level)
        return out + [(topics.SUPERVISOR_STATE.name,
                       convert.diagnostic_array(convert.stamp_of_step(step, self.dt), [status]))]
