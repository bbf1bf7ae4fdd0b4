"""The cell at the start and at the end of each passage's cutting phase, rebuilt from the bag
alone and drawn with :mod:`arms_cell.report.scene_render`.

At each instant the picture takes, of every topic below, the message logged nearest to it
within one marker period (``sim.marker_period``) either side: each arm at its recorded joint
positions (``/<arm>/joint_states``), loaded from the URDF its ``robot_description`` carries
(else the package's URDF the run's parameters name) at the base pose of the parameters; the
meat from ``/sim/meat_markers`` (one mesh per muscle from its triangles, in its colour); the
links from ``/sim/link_markers``; and the table from the parameters. Marker points are taken
as they are, in the world frame (the cell's markers have frame ``world`` and an identity pose).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.image import imsave

from arms_cell.bag import read_bag
from arms_cell.config.cell import CAMERA_ARM, CellParams
from arms_cell.interfaces import topics
from arms_cell.interfaces.stamps import NS_PER_S
from arms_cell.report.scene_render import ArmPose, Box, Camera, Mesh, SceneView, render, tube_triangles
from arms_cell.resources import resolve_data_file

MEAT_MARKERS = topics.MEAT_MARKERS.name
DESCRIPTIONS = {arm: topic.name for arm, topic in topics.ARM_DESCRIPTIONS.items()}
JOINT_STATES = {arm: topic.name for arm, topic in topics.ARM_JOINTS.items()}

#: The report's fixed view of the cell: from beyond the end of the cut (+x), a little above the
#: meat, looking back along the valley, so that the gap, the cut links and the knife in it show.
CAMERA = Camera(eye=(1.05, 0.25, 0.55), target=(0.33, 0.21, 0.30), fov=30.0, width=800, height=600)
#: With the eye-in-hand camera's arm standing beyond the end of the cut (vision.source camera),
#: the view is from beside it, on muscle B's side, higher, looking back along the valley.
SIDE_CAMERA = Camera(eye=(1.15, 0.55, 0.75), target=(0.33, 0.21, 0.30), fov=30.0, width=800, height=600)
TABLE_RGBA = (0.8, 0.8, 0.8, 1.0)  # as the sim draws it
LINK_RADIUS = 0.0015  # m, half-width of a link drawn from a LINE_LIST (about a pixel at CAMERA)
LINE_LIST, TRIANGLE_LIST = 5, 11  # visualization_msgs/msg/Marker types drawn
INSTANTS = ("start", "end")  # of the cutting phase


@dataclass(frozen=True)
class Snapshot:
    """What one picture shows: the cell near sim time ``t`` (s), the ``instant`` ("start" or
    "end") of passage ``passage``'s cutting phase, and what the bag has on its topics but not
    near then (e.g. "meat" in a truncated bag)."""

    passage: int
    instant: str
    t: float
    view: SceneView
    missing: tuple[str, ...]


@dataclass
class Scenes:
    """One run's pictures to draw, where each arm's URDF came from, and what no picture of the
    run shows because the bag lacks it (one sentence each)."""

    snapshots: list[Snapshot] = field(default_factory=list)
    arm_sources: dict[str, str] = field(default_factory=dict)
    not_shown: list[str] = field(default_factory=list)
    camera: Camera = CAMERA  # the view the pictures are rendered from


def load_scenes(bag: Path, params: CellParams, instants: Iterable[tuple[int, str, float]],
                counts: dict[str, int]) -> Scenes:
    """The snapshots at each (passage, instant, t s) of a bag whose topics have ``counts`` messages."""
    present = {name for name, count in counts.items() if count > 0}
    scenes = Scenes(camera=SIDE_CAMERA if CAMERA_ARM in params.arm_names else CAMERA)
    urdfs = _urdfs(bag, params, present, scenes)
    drawn = {arm: JOINT_STATES[arm] for arm in urdfs if JOINT_STATES[arm] in present}
    for name, what in ((MEAT_MARKERS, "meat"), (topics.LINK_MARKERS.name, "links"),
                       *((JOINT_STATES[arm], arm) for arm in params.arm_names)):
        if name not in present:
            older = " (the bag is older than the meat markers)" if name == MEAT_MARKERS else ""
            scenes.not_shown.append(f"no message on {name}{older}: the scene pictures show no {what}")
    markers = {name: what for name, what in ((MEAT_MARKERS, "meat"), (topics.LINK_MARKERS.name, "links"))
               if name in present}
    table = _table(params)
    window = round(params.sim.marker_period * NS_PER_S)
    for passage, instant, t in instants:
        nearest = _nearest(bag, [*markers, *drawn.values()], round(t * NS_PER_S), window)
        arms = []
        for arm, name in drawn.items():
            if name in nearest:
                arm_params = params.arm(arm)
                state = nearest[name]
                arms.append(ArmPose(urdfs[arm], arm_params.base_position, arm_params.base_rpy,
                                    dict(zip(state.name, map(float, state.position)))))
        meshes = [mesh for name in markers if name in nearest for mesh in marker_meshes(nearest[name].markers)]
        missing = tuple(what for name, what in [*markers.items(), *((n, arm) for arm, n in drawn.items())]
                        if name not in nearest)
        scenes.snapshots.append(Snapshot(passage, instant, t, SceneView(tuple(arms), tuple(meshes), (table,)),
                                         missing))
    return scenes


def marker_meshes(markers: Iterable[Any]) -> list[Mesh]:
    """A mesh of each TRIANGLE_LIST marker (its triangles) and LINE_LIST marker (a thin prism
    around each segment), in the marker's colour; markers of other types are not drawn."""
    meshes = []
    for marker in markers:
        points = np.array([[p.x, p.y, p.z] for p in marker.points], dtype=float).reshape(-1, 3)
        if marker.type == TRIANGLE_LIST:
            triangles = points[: len(points) // 3 * 3].reshape(-1, 3, 3)
        elif marker.type == LINE_LIST:
            triangles = tube_triangles(points[: len(points) // 2 * 2].reshape(-1, 2, 3), LINK_RADIUS)
        else:
            continue
        if len(triangles):
            color = marker.color
            meshes.append(Mesh(triangles, (color.r, color.g, color.b, color.a)))
    return meshes


def write_pictures(scenes: Scenes, out: Path, run_column: int) -> list[tuple[Snapshot, Path]]:
    """Render each snapshot from ``scenes.camera`` into ``out/scene_<run_column>_passage_<k>_<instant>.png``."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for snapshot in scenes.snapshots:
        path = out / f"scene_{run_column}_passage_{snapshot.passage}_{snapshot.instant}.png"
        imsave(path, render(snapshot.view, scenes.camera))
        written.append((snapshot, path))
    return written


def _urdfs(bag: Path, params: CellParams, present: set[str], scenes: Scenes) -> dict[str, str]:
    """Each arm's URDF text: the bag's robot_description, else the package's file the
    parameters name; where it came from goes to ``scenes``."""
    urdfs = {}
    described = [DESCRIPTIONS[arm] for arm in params.arm_names if DESCRIPTIONS[arm] in present]
    if described:
        for message in read_bag(bag, described, allow_truncated=True):
            urdfs.setdefault(next(arm for arm in params.arm_names if DESCRIPTIONS[arm] == message.topic),
                             message.message.data)
    for arm in params.arm_names:
        if arm in urdfs:
            scenes.arm_sources[arm] = f"the bag's {DESCRIPTIONS[arm]}"
            continue
        path = resolve_data_file(params.arm(arm).urdf, "urdf")
        try:
            urdfs[arm] = path.read_text()
        except OSError as error:
            scenes.not_shown.append(f"no {DESCRIPTIONS[arm]} in the bag and the URDF the parameters name is "
                                    f"unreadable ({error}): the scene pictures show no {arm}")
            continue
        scenes.arm_sources[arm] = f"{path}, the URDF the run's parameters name (no {DESCRIPTIONS[arm]} in the bag)"
    return urdfs


def _nearest(bag: Path, names: list[str], t_ns: int, window_ns: int) -> dict[str, Any]:
    """Per topic, the message logged nearest to ``t_ns`` within ``window_ns`` either side (ns)."""
    best: dict[str, tuple[int, Any]] = {}
    if names:
        for message in read_bag(bag, names, allow_truncated=True, start_ns=max(t_ns - window_ns, 0),
                                end_ns=t_ns + window_ns + 1):
            offset = abs(message.log_time_ns - t_ns)
            if message.topic not in best or offset < best[message.topic][0]:
                best[message.topic] = (offset, message.message)
    return {name: message for name, (_, message) in best.items()}


def _table(params: CellParams) -> Box:
    """The table box of the parameters."""
    centre, half = params.table_box
    return Box(centre, half, TABLE_RGBA)
