"""The summary of a run recorded by the node graph, computed from its bag alone.

Each control period k the bag holds the supervisor's decision (/supervisor/segment, step k),
the sim's ground truth (/sim/ground_truth, step k: knife error, links, the pulling frame) and
the wrench (stamped t_k). They are joined by step into the same :class:`StepSample` the in-process runner
makes, and fed to the same :class:`RunFigures`: both runners' summaries come from one code.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from arms_cell.bag import BagError, read_bag
from arms_cell.cell.metrics import CameraLineFigures, RunFigures, RunTotals, StepSample, make_summary
from arms_cell.cell.timing import SUPERVISOR_DELAY
from arms_cell.config.cell import CellParams
from arms_cell.interfaces import topics
from arms_cell.interfaces.arrays import LINK_NODE_FIELDS, points_of_cloud, points_of_path
from arms_cell.interfaces.ground_truth import GroundTruth
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.model.arms import load_arm
from arms_cell.supervisor.segment_codec import SupervisorTick, TickDecoder, initial_tick, values_of_message
from arms_cell.vision.camera import Camera

NEEDED = [topics.SEGMENT.name, topics.GROUND_TRUTH.name, topics.WRENCH.name]


def _by_step(bag: Path, dt: float) -> tuple[dict[str, dict[int, Any]], dict[int, Any]]:
    streams: dict[str, dict[int, Any]] = {name: {} for name in NEEDED}
    states: dict[int, Any] = {}
    for message in read_bag(bag, NEEDED + [topics.SUPERVISOR_STATE.name], allow_truncated=True):
        msg = message.message
        step = step_of_stamp(msg.header.stamp, dt)
        if message.topic == topics.SUPERVISOR_STATE.name:
            states[step] = msg
        elif message.topic == topics.SEGMENT.name:
            streams[message.topic][step] = values_of_message(msg, dt)
        elif message.topic == topics.GROUND_TRUTH.name:
            streams[message.topic][step] = GroundTruth.of_message(msg, dt)
        else:
            streams[message.topic][step] = msg
    return streams, states


def samples(bag: Path, params: CellParams) -> tuple[list[StepSample], GroundTruth | None, Any]:
    """The run's samples in step order (steps present on every needed topic, before the last
    state: the in-process runner samples the states it steps from, not the one it ends at), the
    last ground truth, and the supervisor's last state message before the last state (None if
    the bag has none)."""
    dt = params.dt
    streams, states = _by_step(bag, dt)
    end = max(streams[topics.GROUND_TRUTH.name], default=0)
    last_state = states[max(k for k in states if k < end)] if any(k < end for k in states) else None
    steps = sorted(k for k in set.intersection(*(set(s) for s in streams.values())) if k < end)
    direction = params.pulling_controller.direction
    pulling_arm = params.pulling_arm
    _, reference = load_arm(pulling_arm).tool_pose(np.asarray(pulling_arm.initial_posture))
    out: list[StepSample] = []
    decode = TickDecoder()
    for k in steps:
        tick = decode(streams[topics.SEGMENT.name][k])
        truth = streams[topics.GROUND_TRUTH.name][k]
        wrench = streams[topics.WRENCH.name][k].wrench.force
        position = np.array(truth.pulling_position)
        out.append(StepSample(
            t=k * dt, tick=tick, guide_error=truth.guide_error_or_none,
            force_along_pull=float(np.array([wrench.x, wrench.y, wrench.z]) @ direction),
            pulling_y=float(position[1]), pulling_speed=truth.pulling_speed,
            pulling_travel=float((position - reference) @ direction), links_intact=truth.links_intact,
            knife_z=truth.knife_position[2], face_clearance=truth.face_clearance_or_none,
        ))
    truths = streams[topics.GROUND_TRUTH.name]
    return out, truths[max(truths)] if truths else None, last_state


def camera_line_figures(bag: Path, params: CellParams, end: int) -> CameraLineFigures:
    """The image lines (/vision/guide_line) against the true top lines of the intact links at
    the same steps (/sim/link_nodes) before the last state ``end``, at the ceiling of the
    decision used at each step (the supervisor's of SUPERVISOR_DELAY periods before), as the
    in-process runner measures them."""
    dt, decode = params.dt, TickDecoder()
    rotation, position = load_arm(params.cutting_arm).tool_pose(np.asarray(params.cutting_arm.initial_posture))
    initial = initial_tick(position, rotation)
    ticks: dict[int, SupervisorTick] = {}
    streams: dict[str, dict[int, Any]] = {topics.LINK_NODES.name: {}, topics.GUIDE_LINE.name: {}}
    for message in read_bag(bag, [topics.SEGMENT.name, *streams], allow_truncated=True):
        msg = message.message
        if message.topic == topics.SEGMENT.name:
            tick = decode(values_of_message(msg, dt))
            ticks[tick.step] = tick
        else:
            streams[message.topic][step_of_stamp(msg.header.stamp, dt)] = msg
    camera, figures = Camera(params.camera), CameraLineFigures()
    nodes, lines = streams.values()
    for step in sorted(k for k in set(nodes) & set(lines) if k < end):
        source = step - SUPERVISOR_DELAY
        decision = initial if source < 0 else ticks.get(source)
        if decision is None:
            continue
        figures.add(decision.passage, points_of_path(lines[step]),
                    camera.true_line(points_of_cloud(nodes[step], LINK_NODE_FIELDS), decision.viewing_depth))
    return figures


def summary_from_bag(bag: str | Path, params: CellParams, wall_time: float = math.nan) -> dict[str, Any]:
    """summary.json of a recorded run (``params``: the cell's resolved parameters)."""
    bag = Path(bag)
    run, truth, state = samples(bag, params)
    if truth is None or not run:
        raise BagError(bag, f"no complete control period on {NEEDED}")
    first_truth = run[0].links_intact
    figures = RunFigures(first_truth, steady_speed=params.run.steady_speed,
                         max_travel=params.pulling_controller.max_travel)
    for sample in run:
        figures.add(sample)
    totals = RunTotals(
        links_total=first_truth, links_cut=truth.links_cut, links_broken=truth.links_broken,
        links_intact=truth.links_intact, muscle_damage=truth.damage_events,
        muscle_damage_max_depth_m=truth.damage_max_depth,
        torque_clamps={"cutting_arm": truth.torque_clamps_cutting, "pulling_arm": truth.torque_clamps_pulling},
        joint_limit_crossings={"cutting_arm": truth.limit_crossings_cutting,
                               "pulling_arm": truth.limit_crossings_pulling},
    )
    # the phase of the supervisor's last decision before the last state, as the in-process
    # runner ends (every period's decision is in the bag; its state messages come on change)
    phase = run[-1].tick.phase
    values = {kv.key: kv.value for kv in state.status[0].values} if state is not None else {}
    lines = camera_line_figures(bag, params, truth.step) if params.vision.source == "camera" else None
    return make_summary(params, figures, totals, phase, values.get("failure", ""), truth.step, wall_time, lines)
