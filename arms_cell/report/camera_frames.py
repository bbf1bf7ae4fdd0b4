"""The eye-in-hand camera's view (``vision.source: camera``), from the bag alone: one recorded
colour frame per passage, from the middle of its cutting phase, with the guide line extracted
from it, in pixels.

The line (/vision/guide_line, world frame) carries the stamp of the image it came from; it is
projected into that image with the camera's intrinsics from the run's parameters and the
optical frame's pose from the camera arm's recorded joint positions of the same stamp.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from arms_cell.bag import read_bag
from arms_cell.interfaces import topics
from arms_cell.interfaces.arrays import pixels_of_image, points_of_path
from arms_cell.interfaces.stamps import NS_PER_S
from arms_cell.model.arms import load_arm
from arms_cell.model.camera import PinholeCamera
from arms_cell.report.data import Run

FRAME_TOPICS = (topics.COLOR_IMAGE.name, topics.GUIDE_LINE.name, topics.CAMERA_JOINTS.name)


def _stamp_ns(message: Any) -> int:
    stamp = message.header.stamp
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def camera_frames(run: Run) -> list[tuple[int, np.ndarray, np.ndarray | None, np.ndarray]]:
    """Per passage: (number, rgb (H, W, 3) uint8, the line's pixels (M, 2) or None if no line
    was seen, the line's world points (M, 3) or empty) of the frame nearest the middle of its
    cutting phase."""
    camera = PinholeCamera.from_params(run.params.camera)
    arm = load_arm(run.params.camera_arm)
    frames = []
    for passage in run.passages:
        middle = int(0.5 * (passage.t_start + passage.t_end) * NS_PER_S)
        window = int(NS_PER_S / run.params.camera.rate_hz)
        found: dict[str, dict[int, Any]] = {name: {} for name in FRAME_TOPICS}
        for message in read_bag(run.bag, FRAME_TOPICS, allow_truncated=True, start_ns=max(middle - window, 0),
                                end_ns=middle + window + 1):
            found[message.topic][_stamp_ns(message.message)] = message.message
        stamps = [s for s in found[topics.COLOR_IMAGE.name] if all(s in found[name] for name in FRAME_TOPICS)]
        if not stamps:
            continue
        stamp = min(stamps, key=lambda s: abs(s - middle))
        rgb = pixels_of_image(found[topics.COLOR_IMAGE.name][stamp])
        line = points_of_path(found[topics.GUIDE_LINE.name][stamp])
        rotation, position = arm.tool_pose(np.array(found[topics.CAMERA_JOINTS.name][stamp].position))
        pixels = None if line is None else camera.project(line, rotation, position)[0]
        line = np.empty((0, 3)) if line is None else line
        frames.append((passage.number, rgb, pixels, line))
    return frames
