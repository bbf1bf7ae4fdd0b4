"""The eye-in-hand camera in the real node graph: seven processes over DDS, the images in the bag.

One short launcher run (experiment 2, ``vision.source: camera``, 1.5 s of sim time: the first
lines, the approach and the start of the first cut) is shared by the tests of this module; it
runs on its own ROS domain.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from arms_cell.bag import read_bag, topic_counts
from arms_cell.cell.runner import InProcessCell
from arms_cell.config import load_cell_params
from arms_cell.interfaces import topics
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.model.camera import PinholeCamera
from cell_config import QUICK_MOVES, cell_result, overlay

pytestmark = pytest.mark.integration

DOMAIN = 86
CAMERA_RUN = {**QUICK_MOVES, "vision.source": "camera", "run.max_sim_time": 1.5}
OPTICAL_FRAME = "camera_arm/camera_color_optical_frame"


@pytest.fixture(scope="module")
def camera_run(tmp_path_factory) -> tuple[Path, Path, subprocess.CompletedProcess]:
    base = tmp_path_factory.mktemp("camera_graph")
    config = overlay(base, CAMERA_RUN)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    result = subprocess.run(["cell", "--out", str(base / "run"), "--experiment", "2", "--params-file", str(config),
                             "--domain", str(DOMAIN)], capture_output=True, text=True, timeout=600, env=env)
    return base / "run", config, result


def test_the_camera_cell_runs_its_seven_nodes_to_the_time_limit(camera_run) -> None:
    out, _, result = camera_run
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]  # not separated in 1.5 s
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "stopped at max_sim_time" and summary["links_cut"] > 0
    assert (out / "logs" / "camera_controller.log").exists()
    assert summary["camera_line_error"]["frames"] > 0


def test_graph_and_in_process_runner_agree_to_the_last_digit_with_the_camera(camera_run) -> None:
    """The rendered images, their line and the camera arm's torques are the same in both runners."""
    out, config, _ = camera_run
    graph = json.loads((out / "summary.json").read_text())
    alone = json.loads(json.dumps(InProcessCell(load_cell_params([config], experiment=2)).run()))
    assert cell_result(graph) == cell_result(alone)


def test_the_bag_holds_every_image_with_its_intrinsics_and_its_line(camera_run) -> None:
    out, config, _ = camera_run
    params = load_cell_params([config])
    bag, camera = out / "bag", PinholeCamera.from_params(params.camera)
    counts = topic_counts(bag)
    frames = counts[topics.LINK_NODES.name]  # the sim's frame steps (the truth the line is measured against)
    assert frames > 40  # 30 Hz over 1.5 s
    for topic in (topics.COLOR_IMAGE, topics.DEPTH_IMAGE, topics.CAMERA_INFO, topics.GUIDE_LINE):
        assert counts[topic.name] == frames, topic.name
    assert counts[topics.CAMERA_JOINTS.name] == counts[topics.CUTTING_JOINTS.name]
    stamps: dict[str, list[int]] = {}
    for message in read_bag(bag, [topics.COLOR_IMAGE.name, topics.DEPTH_IMAGE.name, topics.CAMERA_INFO.name,
                                  topics.GUIDE_LINE.name]):
        msg = message.message
        stamps.setdefault(message.topic, []).append(step_of_stamp(msg.header.stamp, params.dt))
        if message.topic == topics.GUIDE_LINE.name:
            continue
        assert msg.header.frame_id == OPTICAL_FRAME and (msg.width, msg.height) == (camera.width, camera.height)
        if message.topic == topics.COLOR_IMAGE.name:
            assert msg.encoding == "rgb8" and len(msg.data) == 3 * camera.width * camera.height
        elif message.topic == topics.DEPTH_IMAGE.name:
            assert msg.encoding == "32FC1"
            depth = np.frombuffer(bytes(msg.data), dtype="<f4")
            seen = depth[np.isfinite(depth)]
            assert seen.size and params.camera.near <= seen.min() and seen.max() <= params.camera.far
        else:
            np.testing.assert_array_equal(np.reshape(msg.k, (3, 3)), camera.K)
            assert msg.distortion_model == "plumb_bob"
    # each line carries the stamp of the image it came from
    assert len(set(map(tuple, stamps.values()))) == 1


def test_the_camera_arm_is_described_and_framed(camera_run) -> None:
    out, _, _ = camera_run
    bag = out / "bag"
    description = next(read_bag(bag, topics.CAMERA_DESCRIPTION.name)).message.data
    assert 'link name="camera_arm/camera_color_optical_frame"' in description
    static = next(read_bag(bag, topics.TF_STATIC.name)).message
    assert "camera_arm/link_0" in {t.child_frame_id for t in static.transforms}
    moving = next(read_bag(bag, topics.TF.name)).message
    assert OPTICAL_FRAME in {t.child_frame_id for t in moving.transforms}


def test_the_report_draws_the_camera_frame_with_its_line(camera_run, tmp_path) -> None:
    """The report's camera figure, from the bag alone: the recorded frame of the middle of the
    cut, its line projected back into it with the recorded camera pose."""
    from arms_cell.report.camera_frames import camera_frames
    from arms_cell.report.cli import main as report_main
    from arms_cell.report.data import load_run

    out, _, _ = camera_run
    assert report_main([str(out / "bag"), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "camera_frames_1.png").stat().st_size > 0
    assert "camera_frames_1.png" in (tmp_path / "report.md").read_text()
    ((number, rgb, pixels, line),) = camera_frames(load_run(out / "bag"))
    assert number == 1 and rgb.shape == (240, 320, 3) and len(line) >= 5
    inside = (pixels[:, 0] >= 0) & (pixels[:, 0] < 320) & (pixels[:, 1] >= 0) & (pixels[:, 1] < 240)
    assert inside.all()
