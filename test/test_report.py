"""Tests of the offline report: bags with known contents give the known figures, and bad input
(not a bag, missing topics, a truncated file) gives clear messages and whatever can be drawn."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, WrenchStamped
from matplotlib.image import imread
from nav_msgs.msg import Path as PathMsg
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from arms_cell.bag import BagWriter
from arms_cell.config.cell import ARM_NAMES, load_cell_params
from arms_cell.control.motion import LinearMove
from arms_cell.control.trajectory import R_INIT, PassageTrajectory
from arms_cell.interfaces import topics
from arms_cell.nodes import convert
from arms_cell.report import load_run
from arms_cell.report.cli import main
from arms_cell.interfaces.ground_truth import GroundTruth
from arms_cell.report.data import PARAMS_KEY
from arms_cell.report.scenes import (
    CELL_CAMERA,
    DESCRIPTIONS,
    JOINT_STATES,
    LEGEND_PX,
    MEAT_MARKERS,
    OVERVIEW_FILE,
    TITLE_PX,
)
from arms_cell.resources import resolve_data_file
from arms_cell.supervisor.passages import Phase, Segment
from arms_cell.supervisor.segment_codec import SupervisorTick, decode, encode

NS_PER_STEP = 1_000_000  # the default control period, 1 ms
COEFFS = (0.3, -0.4, 0.5)  # y = a0 + a1 x + a2 x^2 of both passages
X_START, X_END = 0.25, 0.55
LINKS = 80
CAMERA_EVERY = 33  # steps
#: (first step, last step, phase, passage, depth) of the synthetic run.
PLAN = [
    (0, 99, Phase.WAIT, 0, 0.0),
    (100, 299, Phase.CUT, 1, 0.35),
    (300, 349, Phase.RETREAT, 1, 0.35),
    (350, 549, Phase.CUT, 2, 0.33),
    (550, 599, Phase.DONE, 2, 0.33),
]
# Known figures per passage: errors (m) alternate over the cut; links go every 20 steps (from 15).
ERRORS = {1: (0.001, 0.003), 2: (-0.002, -0.002)}
LINKS_PER_EVENT = {1: 1, 2: 2}
FORCES = {1: (100.0, 100.0), 2: (90.0, 100.0)}  # N, alternating
EXPECTED = {  # passage: links cut, error RMS (mm), max (mm), force mean, std (N)
    1: (10, math.sqrt(5.0), 3.0, 100.0, 0.0),
    2: (20, 2.0, 2.0, 95.0, 5.0),
}
ALL_TOPICS = [topics.SEGMENT, topics.GROUND_TRUTH, topics.WRENCH, topics.GUIDE_LINE, topics.SUPERVISOR_STATE,
              topics.CUTTING_JOINTS, topics.PULLING_JOINTS, topics.LINK_MARKERS]
MARKERS_EVERY = 100  # steps: the sim's marker period, 0.1 s
# The scene: two muscles as boxes (x, y, z ranges, m) in colours no other thing of the picture has,
# the links between them, and the cutting arm's first joint swinging during passage 2's cut only.
MUSCLES = {"A": (((0.25, 0.55), (0.10, 0.198), (0.27, 0.35)), (0.1, 0.75, 0.75)),
           "B": (((0.25, 0.55), (0.202, 0.30), (0.27, 0.35)), (0.6, 0.1, 0.6))}
SWING = 0.5  # rad
DEFAULTS = load_cell_params()


def _phase_at(step: int) -> tuple[Phase, int, float]:
    return next((phase, passage, depth) for first, last, phase, passage, depth in PLAN if first <= step <= last)


def _y(x: np.ndarray | float) -> np.ndarray | float:
    a0, a1, a2 = COEFFS
    return a0 + a1 * x + a2 * x * x


def _stamp(step: int) -> Time:
    return Time(sec=0, nanosec=step * NS_PER_STEP)


def _segment(step: int, phase: Phase, passage: int, depth: float) -> SupervisorTick:
    if phase is Phase.CUT:
        motion = PassageTrajectory(COEFFS, X_START, X_END, depth - 0.001, 0.2)
    else:
        p = np.array([X_START, _y(X_START), 0.4])
        motion = LinearMove(p, p, R_INIT, R_INIT, 1e-3)
    t0 = next(first for first, _, ph, pa, _ in PLAN if ph is phase and pa == passage) * 1e-3
    return decode(encode(step, phase, passage, depth, Segment(phase, t0, motion, passage)))


def _messages(step: int, intact: int) -> list[tuple[str, object]]:
    """The messages of one control period (and the camera's when due)."""
    phase, passage, depth = _phase_at(step)
    cutting = phase is Phase.CUT
    k = step - next(first for first, _, ph, pa, _ in PLAN if ph is phase and pa == passage)
    error = ERRORS[passage][k % 2] if cutting else math.nan
    x = X_START + (X_END - X_START) * k / 199 if cutting else X_START
    knife = [x, _y(x) + (0.0 if math.isnan(error) else error), depth]
    truth = GroundTruth(step=step, guide_error=error, links_intact=intact, pulling_speed=0.0, damage_events=0,
                        links_cut=LINKS - intact, links_broken=0, torque_clamps_cutting=0, torque_clamps_pulling=0,
                        damage_max_depth=0.0, knife_position=tuple(knife), pulling_position=(0.5, 0.3 + 1e-5 * step, 0.3),
                        limit_crossings_cutting=0, limit_crossings_pulling=0)
    wrench = WrenchStamped()
    wrench.header.stamp = _stamp(step)
    wrench.wrench.force.y = FORCES[passage][k % 2] if cutting else 100.0
    out = [(topics.SEGMENT.name, convert.supervisor_decision(_stamp(step), _segment(step, phase, passage, depth))),
           (topics.GROUND_TRUTH.name, convert.ground_truth(_stamp(step), truth)),
           (topics.WRENCH.name, wrench)]
    if step % CAMERA_EVERY == 0:
        line = PathMsg()
        line.header.stamp, line.header.frame_id = _stamp(step), "world"
        for xi in np.linspace(X_START, X_END, 10):
            pose = PoseStamped()
            pose.pose.position.x, pose.pose.position.y = float(xi), float(_y(xi) + 1e-5 * step)
            line.poses.append(pose)
        out.append((topics.GUIDE_LINE.name, line))
    if step in (0, PLAN[-1][1]):
        values = [KeyValue(key="phase", value=phase.value), KeyValue(key="failure", value="")]
        out.append((topics.SUPERVISOR_STATE.name, DiagnosticArray(status=[DiagnosticStatus(values=values)])))
    out += [(JOINT_STATES[arm], JointState(name=[f"joint_{j}" for j in range(1, 8)], position=list(_q(arm, step))))
            for arm in ARM_NAMES]
    if step % MARKERS_EVERY == 0:
        out += [(MEAT_MARKERS, _meat_markers()), (topics.LINK_MARKERS.name, _link_markers())]
    return out


def _q(arm: str, step: int) -> np.ndarray:
    """Each arm at its initial posture, but the cutting arm's joint 1 swings during passage 2's cut."""
    q = np.array(DEFAULTS.arm(arm).initial_posture)
    if arm == "cutting_arm":
        q[0] += SWING * min(max((step - 350) / 199, 0.0), 1.0)
    return q


def box_triangles(x: tuple[float, float], y: tuple[float, float], z: tuple[float, float]) -> np.ndarray:
    """The 12 triangles of a box's faces, (12, 3, 3), m."""
    corner = np.array([[x[i], y[j], z[k]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return np.array([corner[list(t)] for a, b, c, d in faces for t in ((a, b, c), (a, c, d))])


def _marker(ns: str, kind: int, points: np.ndarray, rgb: tuple[float, float, float], id_: int = 0) -> Marker:
    marker = Marker(ns=ns, id=id_, type=kind, action=Marker.ADD, color=ColorRGBA(r=rgb[0], g=rgb[1], b=rgb[2], a=1.0))
    marker.header.frame_id, marker.pose.orientation.w = "world", 1.0
    marker.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in points.reshape(-1, 3)]
    return marker


def _meat_markers() -> MarkerArray:
    return MarkerArray(markers=[_marker("meat", Marker.TRIANGLE_LIST, box_triangles(*ranges), rgb, i)
                                for i, (ranges, rgb) in enumerate(MUSCLES.values())])


def _link_markers() -> MarkerArray:
    ends = np.array([[[x, 0.198, z], [x, 0.202, z]] for x in (0.3, 0.4, 0.5) for z in (0.31, 0.33)])
    return MarkerArray(markers=[_marker("intact_links", Marker.LINE_LIST, ends[:4], (0.1, 0.8, 0.1)),
                                _marker("cut_links", Marker.LINE_LIST, ends[4:], (0.9, 0.1, 0.1))])


def _description(arm: str) -> String:
    """The arm's URDF as the sim publishes it: link names prefixed with the arm's name."""
    text = resolve_data_file(DEFAULTS.arm(arm).urdf, "urdf").read_text()
    return String(data=re.sub(r'(<link name="|link=")', rf"\g<1>{arm}/", text))


def write_bag(directory: Path, experiment: int | None = 1, leave_out: tuple[str, ...] = (),
              chunk_size: int = 1 << 20, described: bool = False) -> Path:
    """A bag of the synthetic run; ``experiment`` None: without parameters in its metadata;
    ``described``: with the arms' robot_description."""
    custom = {} if experiment is None else {PARAMS_KEY: (
        "/**:\n  ros__parameters:\n    use_sim_time: true\n    cutting_controller:\n"
        f"      online_correction: {str(experiment == 2).lower()}\n")}
    intact = LINKS
    with BagWriter(directory, chunk_size=chunk_size, flush_period_s=None, custom_data=custom) as writer:
        for topic in ALL_TOPICS:
            if topic.name not in leave_out:
                writer.add_topic(topic.name, topic.msg_type)
        if MEAT_MARKERS not in leave_out:
            writer.add_topic(MEAT_MARKERS, "visualization_msgs/msg/MarkerArray")
        if described:
            for arm in ARM_NAMES:
                writer.add_topic(DESCRIPTIONS[arm], "std_msgs/msg/String")
                writer.write(DESCRIPTIONS[arm], serialize_message(_description(arm)), 0)
        for step in range(PLAN[-1][1] + 1):
            phase, passage, _ = _phase_at(step)
            if phase is Phase.CUT and step % 20 == 15:
                intact -= LINKS_PER_EVENT[passage]
            for topic, message in _messages(step, intact):
                if topic not in leave_out:
                    writer.write(topic, serialize_message(message), step * NS_PER_STEP)
    return directory


def _report(capsys: pytest.CaptureFixture[str], out: Path, *bags: Path) -> tuple[int, str, str]:
    code = main([*map(str, bags), "--out", str(out)])
    captured = capsys.readouterr()
    report = out / "report.md"
    return code, report.read_text() if report.exists() else "", captured.err


def assert_picture(path: Path) -> np.ndarray:
    """A PNG of some size that is not one flat colour."""
    assert path.is_file() and path.stat().st_size > 10_000, path
    image = imread(path)
    assert image[..., :3].std() > 0.05, f"{path} is nearly uniform"
    return image


def muscle_pixels(image: np.ndarray, rgb: tuple[float, float, float]) -> np.ndarray:
    """(rows, columns) of the pixels of a muscle's colour (any shade of it)."""
    rgb_array = np.asarray(rgb)
    pixels = image[..., :3]
    cosine = pixels @ rgb_array / (np.linalg.norm(pixels, axis=2) * np.linalg.norm(rgb_array) + 1e-9)
    return np.argwhere(cosine > 0.99)


def scene(out: Path, column: int, passage: int, instant: str) -> np.ndarray:
    """The two views of a scene picture of the report in ``out`` (its title and legend cut off),
    the picture checked to be of the layout's size."""
    image = assert_picture(out / f"scene_{column}_passage_{passage}_{instant}.png")
    assert image.shape[:2] == (TITLE_PX + CELL_CAMERA.height + LEGEND_PX, 2 * CELL_CAMERA.width)
    return image[TITLE_PX:TITLE_PX + CELL_CAMERA.height]


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    root = tmp_path_factory.mktemp("bags")
    return {e: write_bag(root / f"exp{e}" / "bag", e, described=e == 2) for e in (1, 2)}


def test_known_run_gives_known_figures(bags: dict[int, Path], tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    code, report, err = _report(capsys, tmp_path, bags[1])
    assert code == 0 and err == ""
    for number, (links, rms, worst, mean, std) in EXPECTED.items():
        assert f"| {number} (z = {PLAN[2 * number - 1][4]:.2f} m) | links cut | {links} |" in report
        assert f"| tracking error RMS / max (mm) | {rms:.2f} / {worst:.2f} |" in report
        assert f"| pulling force mean ± std (N) | {mean:.1f} ± {std:.1f} |" in report
    assert "| links cut / total | 30 / 80 |" in report
    assert "| experiment 1 |" in report.splitlines()[report.splitlines().index("## Summary") + 2]
    assert "| wall time (s) | unknown |" in report
    scenes = [f"scene_1_passage_{n}_{instant}.png" for n in (1, 2) for instant in ("start", "end")]
    for name in ("xy_passage_1.png", "xy_passage_2.png", "force_position.png", "links_cut.png", *scenes):
        assert f"]({name})" in report
        assert_picture(tmp_path / name)


def test_run_data_follow_the_bag(bags: dict[int, Path]) -> None:
    run = load_run(bags[1])
    assert run.experiment == 1 and PARAMS_KEY in run.params_source and run.problems == []
    first, second = run.passages
    assert (first.number, first.t_start, first.t_end) == (1, 0.1, pytest.approx(0.299))
    assert first.line_before_t == pytest.approx(0.099)  # the camera's last line before the cut
    assert len(first.lines_during) == 6  # steps 132, 165, ..., 297
    assert first.knife_xy.shape == (200, 2)
    np.testing.assert_allclose(first.planned_xy(5)[:, 1], _y(np.linspace(X_START, X_END, 5)))
    assert second.depth == 0.33 and run.links_cut[-1] == 30
    assert [passage["passage"] for passage in run.summary["passages"]] == list(EXPECTED)
    for passage in run.summary["passages"]:
        links, rms, worst, mean, std = EXPECTED[passage["passage"]]
        assert passage["links_cut"] == links
        assert passage["tracking_error_rms_m"] * 1e3 == pytest.approx(rms)
        assert passage["tracking_error_max_m"] * 1e3 == pytest.approx(worst)
        assert passage["pulling_force_mean_n"] == pytest.approx(mean)
        assert passage["pulling_force_std_n"] == pytest.approx(std, abs=1e-6)


def test_two_experiments_side_by_side(bags: dict[int, Path], tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    code, report, _ = _report(capsys, tmp_path / "both", bags[1], bags[2])
    assert code == 0
    assert "| quantity | experiment 1 | experiment 2 |" in report
    assert "| passage | quantity | experiment 1 | experiment 2 |" in report
    assert "| links cut / total | 30 / 80 | 30 / 80 |" in report
    _, _, _ = _report(capsys, tmp_path / "one", bags[2])
    for name in ("xy_passage_1.png", "force_position.png", "links_cut.png"):
        both, one = assert_picture(tmp_path / "both" / name), assert_picture(tmp_path / "one" / name)
        assert both.shape[1] == 2 * one.shape[1]  # one column per run


def test_scene_pictures_show_the_recorded_cell(bags: dict[int, Path], tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    code, report, err = _report(capsys, tmp_path, bags[1], bags[2])
    assert code == 0 and err == ""
    assert "- experiment 1, cutting_arm: " in report and "the URDF the run's parameters name" in report
    assert "- experiment 2, pulling_arm: the bag's /pulling_arm/robot_description" in report
    start = scene(tmp_path, 1, 1, "start")
    for ranges, rgb in MUSCLES.values():  # each muscle where the cell view puts its box, and only there
        corners = CELL_CAMERA.pixels(np.array([[x, y, z] for x in ranges[0] for y in ranges[1] for z in ranges[2]]))
        found = muscle_pixels(start[:, :CELL_CAMERA.width], rgb)[:, ::-1]  # (column, row)
        assert len(found) > 5000
        assert np.all(found >= corners.min(axis=0) - 1) and np.all(found <= corners.max(axis=0) + 1)
    # Nothing moves during passage 1's cut; the cutting arm swings during passage 2's.
    np.testing.assert_array_equal(start, scene(tmp_path, 1, 1, "end"))
    assert np.abs(scene(tmp_path, 1, 2, "start") - scene(tmp_path, 1, 2, "end")).max() > 0.5
    # The arms from the bag's robot_description (prefixed links) are the arms from the package's URDF.
    for passage, instant in ((1, "start"), (2, "end")):
        np.testing.assert_array_equal(scene(tmp_path, 1, passage, instant), scene(tmp_path, 2, passage, instant))
    # The overview: the last run's picture at the end of the middle passage (the first of two).
    assert (tmp_path / OVERVIEW_FILE).read_bytes() == (tmp_path / "scene_2_passage_1_end.png").read_bytes()


def test_bag_without_meat_markers_draws_the_cell_without_meat(tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    bag = write_bag(tmp_path / "bag", leave_out=(MEAT_MARKERS,))
    code, report, err = _report(capsys, tmp_path / "out", bag)
    assert code == 0
    message = (f"no message on {MEAT_MARKERS} (the bag is older than the meat markers): the scene pictures show "
               "no meat")
    assert message in err and message in report
    image = scene(tmp_path / "out", 1, 1, "start")
    assert all(len(muscle_pixels(image, rgb)) == 0 for _, rgb in MUSCLES.values())


def test_folder_that_is_not_a_bag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "empty").mkdir()
    code, report, err = _report(capsys, tmp_path / "out", tmp_path / "empty")
    assert code == 1 and report == ""
    assert "not a bag: no metadata.yaml and no .mcap file" in err and "nothing written" in err


def test_one_bad_bag_of_two_still_reports_the_other(bags: dict[int, Path], tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    code, report, err = _report(capsys, tmp_path, tmp_path / "missing", bags[2])
    assert code == 0 and "no such bag directory" in err
    assert "| quantity | experiment 2 |" in report


def test_bag_without_guide_line_draws_the_rest(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = write_bag(tmp_path / "bag", leave_out=(topics.GUIDE_LINE.name,))
    code, report, err = _report(capsys, tmp_path / "out", bag)
    assert code == 0
    message = f"no message on {topics.GUIDE_LINE.name}: the x-y plots are drawn without the camera lines"
    assert message in err and message in report
    assert_picture(tmp_path / "out" / "xy_passage_1.png")
    assert "| tracking error RMS / max (mm) | 2.24 / 3.00 |" in report


def test_bag_without_wrench_has_no_table_but_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = write_bag(tmp_path / "bag", leave_out=(topics.WRENCH.name,))
    code, report, err = _report(capsys, tmp_path / "out", bag)
    assert code == 0
    assert f"no message on {topics.WRENCH.name}: the force plot is omitted" in err
    assert "no summary table" in err and "No summary could be computed" in report
    assert_picture(tmp_path / "out" / "force_position.png")  # the pulling frame's y is still there


def test_bag_with_nothing_usable(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    used = (topics.SEGMENT.name, topics.GROUND_TRUTH.name, topics.WRENCH.name, topics.GUIDE_LINE.name)
    bag = write_bag(tmp_path / "bag", leave_out=used)
    code, report, err = _report(capsys, tmp_path / "out", bag)
    assert code == 1 and report == ""
    assert all(f"no message on {name}" in err for name in used)
    assert "nothing to report from this bag" in err


def test_truncated_bag_reports_what_was_recovered(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = write_bag(tmp_path / "bag", chunk_size=4096)
    mcap = bag / "bag_0.mcap"
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size * 6 // 10])
    code, report, err = _report(capsys, tmp_path / "out", bag)
    assert code == 0
    assert "truncated" in err and "messages recovered (up to sim time" in err
    assert "truncated" in report
    assert_picture(tmp_path / "out" / "links_cut.png")


def test_bag_without_parameters_falls_back_to_the_default(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    bag = write_bag(tmp_path / "run" / "bag", experiment=None)
    (tmp_path / "run" / "summary.json").write_text(json.dumps({"experiment": 2, "wall_time_s": 12.5}))
    code, report, err = _report(capsys, tmp_path / "out", bag)
    assert code == 0
    assert "using the package defaults, experiment 2 from" in err
    assert "| quantity | experiment 2 |" in report and "| wall time (s) | 12.5 |" in report


@pytest.mark.integration
def test_report_needs_no_ros_graph_nor_the_simulator() -> None:
    # pybullet is loaded, as the scene pictures' renderer only (arms_cell.report.scene_render, by
    # arms_cell.sim.bullet, which keeps pybullet's own lines off the output); nothing else of the sim.
    probe = ("import sys, arms_cell.report.cli; "
             "print(' '.join(m for m in sorted(sys.modules) if m in ('rclpy', 'numba') "
             "or m.startswith('arms_cell.sim.') and m != 'arms_cell.sim.bullet'))")
    loaded = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True).stdout
    assert loaded.strip() == "", f"the report loads {loaded.strip()}"
