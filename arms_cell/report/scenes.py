"""The cell at the start and at the end of each passage's cutting phase, rebuilt from the bag
alone and drawn with :mod:`arms_cell.report.scene_render`.

At each instant the picture takes, of every topic below, the message logged nearest to it
within one marker period (``sim.marker_period``) either side: each arm at its recorded joint
positions (``/<arm>/joint_states``), placed by the forward kinematics of its model
(:class:`arms_cell.model.robot.ArmModel`, from the URDF its ``robot_description`` carries, else
the package's URDF the run's parameters name, at the base pose of the parameters); the meat
from ``/sim/meat_markers`` (one mesh per muscle from its triangles, in its colour); the links
from ``/sim/link_markers``; and the table from the parameters, on a floor at z = 0. Marker
points are taken as they are, in the world frame (the cell's markers have frame ``world`` and
an identity pose).

An arm is drawn as its kinematic chain: a thin rod along each link (shoulder to elbow to
wrist), a ball at each of those joints, its base as a disc (on a pedestal when the base is
above the floor), and its tool: the cutting arm's knife as a blade, a thin plate from the
flange to the tip in the plane of the tool's x and z axes, its straight edge on the knife's
axis and facing the direction of the cut (-x of the tool frame, eq. (12)); another arm's tool
as a dark rod. An intact link is a green rod between its two nodes; a cut (or torn) link is a
yellow stub at each of its nodes, a third of the way towards the other.

Each picture shows two views side by side under a title, with a legend below: the whole cell
from a fixed camera, and the valley around the knife from a camera that follows it, behind
the tip (against the direction of the cut), above it and on muscle B's side.
"""

from __future__ import annotations

import shutil
import tempfile
import xml.etree.ElementTree as ElementTree
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from arms_cell.bag import read_bag
from arms_cell.config.cell import ARM_NAMES, CellParams
from arms_cell.errors import ModelFileError
from arms_cell.interfaces import topics
from arms_cell.interfaces.stamps import NS_PER_S
from arms_cell.model.robot import ArmModel
from arms_cell.report.scene_render import (
    Balls,
    Box,
    Camera,
    Mesh,
    Rods,
    SceneView,
    combined,
    render,
    slab_triangles,
    tube_triangles,
)
from arms_cell.resources import resolve_data_file

MEAT_MARKERS = topics.MEAT_MARKERS.name
LINK_MARKERS = topics.LINK_MARKERS.name
DESCRIPTIONS = {arm: topic.name for arm, topic in topics.ARM_DESCRIPTIONS.items()}
JOINT_STATES = {arm: topic.name for arm, topic in topics.ARM_JOINTS.items()}
CUTTING_ARM = ARM_NAMES[0]
INSTANTS = ("start", "end")  # of the cutting phase
OVERVIEW_FILE = "overview.png"

#: The whole cell, from in front of the table on muscle A's side, above it.
CELL_CAMERA = Camera(eye=(1.00, -0.70, 0.85), target=(0.30, 0.19, 0.33), fov=33.0, width=720, height=540)
#: The valley view's eye from the knife tip (m): behind it, on muscle B's side, above it; its
#: target from the tip towards the meat's centre, this fraction of the way along the cut; its
#: field of view (deg).
VALLEY_EYE = (0.15, 0.09, 0.28)  # behind, aside, above
VALLEY_LEAD, VALLEY_FOV = 0.3, 40.0
VIEW_NAMES = ("the cell", "the valley around the knife, from above and behind")

FLOOR_RGBA = (0.94, 0.94, 0.94, 1.0)
TABLE_RGBA = (0.80, 0.80, 0.80, 1.0)  # as the sim draws it
ARM_RGBA = (0.60, 0.62, 0.65, 1.0)  # links
JOINT_RGBA = (0.33, 0.34, 0.37, 1.0)  # joints, bases, tools other than the knife
BLADE_RGBA = (0.10, 0.35, 0.95, 1.0)
INTACT_RGBA = (0.05, 0.70, 0.15, 1.0)
CUT_RGBA = (1.00, 0.82, 0.00, 1.0)
FLOOR_HALF = (1.0, 1.0, 0.005)  # m, the floor's half extents, its top at z = 0 under the table's centre
ARM_RADIUS, JOINT_RADIUS, BASE_RADIUS, PEDESTAL_RADIUS = 0.010, 0.018, 0.06, 0.045  # m
BASE_HEIGHT = 0.03  # m, the base disc, below the base frame
TOOL_RADIUS = 0.008  # m, the rod of a tool other than the knife
BLADE_WIDTH, BLADE_THICKNESS = 0.025, 0.002  # m
BLADE_POINT = 0.35  # of the blade's length, from the tip: where its back reaches full width
LINK_RADIUS = 0.0015  # m, half-width of a link
STUB = 1.0 / 3.0  # of a cut link's length, at each of its nodes
LINE_LIST, TRIANGLE_LIST = 5, 11  # visualization_msgs/msg/Marker types drawn
CUT_NAMESPACE = "cut_links"  # the ns of the cut links' marker on /sim/link_markers
MUSCLES = {"A": "muscle A (outer face fixed)", "B": "muscle B (pulled)"}  # by marker id 0, 1
TITLE_PX, LEGEND_PX, DPI = 56, 60, 100  # bands above and below the views


@dataclass(frozen=True)
class Snapshot:
    """What one picture shows: the cell near sim time ``t`` (s), the ``instant`` ("start" or
    "end") of passage ``passage``'s cutting phase, and what the bag has on its topics but not
    near then (e.g. "meat" in a truncated bag). ``knife`` is the drawn knife's tip (m, world)
    and tool rotation, None without the cutting arm; ``links`` how many links are drawn intact
    and cut, None without link markers; ``muscles`` the colour of each muscle drawn; ``elbows``
    each drawn arm's elbow (m, world), where the cell view names it; ``centre`` (m, world) the
    meat's centre at rest, where the valley view looks when no knife is drawn."""

    passage: int
    instant: str
    t: float
    view: SceneView
    missing: tuple[str, ...]
    centre: tuple[float, float, float]
    knife: tuple[np.ndarray, np.ndarray] | None = None
    links: tuple[int, int] | None = None
    muscles: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)
    elbows: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class Scenes:
    """One run's pictures to draw, where each arm's model came from, and what no picture of the
    run shows because the bag lacks it (one sentence each)."""

    snapshots: list[Snapshot] = field(default_factory=list)
    arm_sources: dict[str, str] = field(default_factory=dict)
    not_shown: list[str] = field(default_factory=list)


def load_scenes(bag: Path, params: CellParams, instants: Iterable[tuple[int, str, float]],
                counts: dict[str, int]) -> Scenes:
    """The snapshots at each (passage, instant, t s) of a bag whose topics have ``counts`` messages."""
    present = {name for name, count in counts.items() if count > 0}
    meat = params.tissue.geometry
    centre = ((meat.x_min + meat.x_max) / 2.0, (meat.outer_y_a + meat.outer_y_b) / 2.0,
              meat.table_height + meat.height / 2.0)
    scenes = Scenes()
    models = _models(bag, params, present, scenes)
    for name, what in ((MEAT_MARKERS, "meat"), (LINK_MARKERS, "links"),
                       *((JOINT_STATES[arm], arm) for arm in params.arm_names)):
        if name not in present:
            older = " (the bag is older than the meat markers)" if name == MEAT_MARKERS else ""
            scenes.not_shown.append(f"no message on {name}{older}: the scene pictures show no {what}")
    wanted = {name: what for name, what in ((MEAT_MARKERS, "meat"), (LINK_MARKERS, "links"),
                                            *((JOINT_STATES[arm], arm) for arm in models)) if name in present}
    table_centre, table_half = params.table_box
    fixed = (Box(table_centre, table_half, TABLE_RGBA),
             Box((table_centre[0], table_centre[1], -FLOOR_HALF[2]), FLOOR_HALF, FLOOR_RGBA))
    window = round(params.sim.marker_period * NS_PER_S)
    for passage, instant, t in instants:
        nearest = _nearest(bag, list(wanted), round(t * NS_PER_S), window)
        parts = [SceneView(boxes=fixed)]
        knife, elbows = None, {}
        for arm, model in models.items():
            if (state := nearest.get(JOINT_STATES[arm])) is not None:
                positions = dict(zip(state.name, map(float, state.position)))
                q = np.array([positions.get(joint, 0.0) for joint in model.joint_names])
                drawn, chain = arm_view(model, q, knife=arm == CUTTING_ARM)
                parts.append(drawn)
                elbows[arm] = chain[1]
                if arm == CUTTING_ARM:
                    rotation, tip = model.tool_pose(q)
                    knife = (tip, rotation)
        muscles = meat_meshes(nearest[MEAT_MARKERS].markers) if MEAT_MARKERS in nearest else {}
        parts.append(SceneView(meshes=tuple(muscles.values())))
        links = None
        if LINK_MARKERS in nearest:
            drawn, links = link_view(nearest[LINK_MARKERS].markers)
            parts.append(drawn)
        missing = tuple(what for name, what in wanted.items() if name not in nearest)
        scenes.snapshots.append(Snapshot(passage, instant, t, combined(*parts), missing, centre, knife, links,
                                         {muscle: mesh.rgba for muscle, mesh in muscles.items()}, elbows))
    return scenes


def arm_view(model: ArmModel, q: np.ndarray, knife: bool) -> tuple[SceneView, np.ndarray]:
    """An arm at joint positions ``q`` (rad): its chain from the model's forward kinematics
    (a rod per link, a ball per joint, the base disc and, above the floor, a pedestal) and its
    tool (the knife's blade if ``knife``, else a rod); and the chain's distinct points (m,
    world): shoulder, elbow, wrist, tool point."""
    points = model.link_points(q)
    chain = points[np.append(True, np.linalg.norm(np.diff(points, axis=0), axis=1) > 0.0)]  # shoulder ... tool
    base, up = model.base.translation, model.base.rotation[:, 2]
    below = base - BASE_HEIGHT * up
    rods = [Rods(np.stack([chain[:-2], chain[1:-1]], axis=1), ARM_RADIUS, ARM_RGBA),
            Rods(np.array([[below, base]]), BASE_RADIUS, JOINT_RGBA)]
    if below[2] > 0.0:
        rods.append(Rods(np.array([[[below[0], below[1], 0.0], below]]), PEDESTAL_RADIUS, JOINT_RGBA))
    meshes: tuple[Mesh, ...] = ()
    if knife:
        meshes = (Mesh(blade_triangles(chain[-2], chain[-1], model.tool_pose(q)[0][:, 0]), BLADE_RGBA),)
    else:
        rods.append(Rods(np.array([chain[-2:]]), TOOL_RADIUS, JOINT_RGBA))
    return SceneView(meshes=meshes, rods=tuple(rods), balls=(Balls(chain[:-1], JOINT_RADIUS, JOINT_RGBA),)), chain


def blade_triangles(flange: np.ndarray, tip: np.ndarray, tool_x: np.ndarray) -> np.ndarray:
    """The knife's blade from the flange to the tip (m, world): a plate in the plane of the
    knife's axis and the tool's x axis, its straight edge on the axis, its back on +x of the
    tool (behind the edge in the direction of the cut), its point at the tip."""
    back = BLADE_WIDTH * np.asarray(tool_x, dtype=float)
    outline = np.array([tip, flange, flange + back, tip + BLADE_POINT * (flange - tip) + back])
    return slab_triangles(outline, BLADE_THICKNESS)


def meat_meshes(markers: Iterable[Any]) -> dict[str, Mesh]:
    """Each muscle's mesh (its marker's triangles, in its colour) by name, from the TRIANGLE_LIST
    markers of /sim/meat_markers (id 0 muscle A, 1 muscle B)."""
    meshes = {}
    for marker in markers:
        if marker.type == TRIANGLE_LIST and 0 <= marker.id < len(MUSCLES):
            points = _points(marker)
            triangles = points[: len(points) // 3 * 3].reshape(-1, 3, 3)
            if len(triangles):
                color = marker.color
                meshes[list(MUSCLES)[marker.id]] = Mesh(triangles, (color.r, color.g, color.b, color.a))
    return meshes


def link_view(markers: Iterable[Any]) -> tuple[SceneView, tuple[int, int]]:
    """The links of the LINE_LIST markers of /sim/link_markers: the intact ones as rods between
    their nodes, the cut ones (ns ``cut_links``) as a stub at each node; and how many of each."""
    meshes, counts = [], [0, 0]
    for marker in markers:
        if marker.type != LINE_LIST:
            continue
        points = _points(marker)
        ends = points[: len(points) // 2 * 2].reshape(-1, 2, 3)
        cut = marker.ns == CUT_NAMESPACE
        counts[cut] += len(ends)
        if cut:
            towards = STUB * (ends[:, 1] - ends[:, 0])
            ends = np.concatenate([np.stack([ends[:, 0], ends[:, 0] + towards], axis=1),
                                   np.stack([ends[:, 1], ends[:, 1] - towards], axis=1)])
        if len(triangles := tube_triangles(ends, LINK_RADIUS)):
            meshes.append(Mesh(triangles, CUT_RGBA if cut else INTACT_RGBA))
    return SceneView(meshes=tuple(meshes)), (counts[0], counts[1])


def cameras(snapshot: Snapshot) -> tuple[Camera, Camera]:
    """The snapshot's two views: the whole cell, and the valley around the knife (around the
    meat's centre, looking along +x, when no knife is drawn)."""
    up = np.array([0.0, 0.0, 1.0])
    if snapshot.knife is None:
        focus, behind = np.asarray(snapshot.centre, dtype=float), np.array([-1.0, 0.0, 0.0])
    else:
        focus, rotation = snapshot.knife
        behind = rotation[:, 0] - (rotation[:, 0] @ up) * up  # +x of the tool, against the cut, level
        behind /= np.linalg.norm(behind)
    back, side, above = VALLEY_EYE
    eye = focus + back * behind + side * np.cross(behind, up) + above * up  # cross: B's side of a cut along +x
    target = focus + VALLEY_LEAD * ((np.asarray(snapshot.centre) - focus) @ behind) * behind
    valley = Camera(eye=tuple(eye), target=tuple(target), fov=VALLEY_FOV, width=CELL_CAMERA.width,
                    height=CELL_CAMERA.height)
    return CELL_CAMERA, valley


def picture(snapshot: Snapshot, title: str) -> Figure:
    """The snapshot's two views side by side (placed pixel for pixel as rendered), ``title`` and
    each view's name above them, a legend below."""
    views = cameras(snapshot)
    width, height = sum(camera.width for camera in views), max(camera.height for camera in views)
    total = TITLE_PX + height + LEGEND_PX
    fig = Figure(figsize=(width / DPI, total / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    fig.text(0.5, 1.0 - 6 / total, title, ha="center", va="top", fontsize=13)
    left = 0
    for camera, name in zip(views, VIEW_NAMES):
        fig.figimage(render(snapshot.view, camera), xo=left, yo=LEGEND_PX, origin="upper")
        fig.text((left + camera.width / 2) / width, (LEGEND_PX + height + 4) / total, name, ha="center",
                 va="bottom", fontsize=11, color="0.25")
        if camera is CELL_CAMERA and snapshot.elbows:
            for arm, (column, row) in zip(snapshot.elbows, camera.pixels(np.array([*snapshot.elbows.values()]))):
                fig.text((left + column) / width, (LEGEND_PX + height - row + 14) / total, arm.replace("_", " "),
                         ha="center", va="bottom", fontsize=10, color="0.15")
        left += camera.width
    fig.legend(handles=legend_handles(snapshot), loc="lower center", ncol=4, frameon=False, fontsize=10,
               bbox_to_anchor=(0.5, 0.0))
    return fig


def legend_handles(snapshot: Snapshot) -> list[Any]:
    """A legend entry for each kind of thing the snapshot draws."""
    handles: list[Any] = [Patch(color=rgba[:3], label=MUSCLES[muscle]) for muscle, rgba in snapshot.muscles.items()]
    if snapshot.links is not None:
        intact, cut = snapshot.links
        handles += [Line2D([], [], color=INTACT_RGBA[:3], lw=3, label=f"links intact ({intact})"),
                    Line2D([], [], color=CUT_RGBA[:3], lw=3, ls=(0, (1.5, 1)),
                           label=f"links cut, a stub at each node ({cut})")]
    if snapshot.elbows:
        handles.append(Line2D([], [], color=ARM_RGBA[:3], lw=3, marker="o", ms=8, markerfacecolor=JOINT_RGBA[:3],
                              markeredgecolor=JOINT_RGBA[:3], label="arm: links and joints, recorded joint positions"))
    if snapshot.knife is not None:
        handles.append(Patch(color=BLADE_RGBA[:3], label="knife blade (the tool point is its tip)"))
    return handles + [Patch(color=TABLE_RGBA[:3], label="table")]


def write_pictures(scenes: Scenes, out: Path, run_column: int, label: str) -> list[tuple[Snapshot, Path]]:
    """Draw each snapshot into ``out/scene_<run_column>_passage_<k>_<instant>.png``, titled with
    the run's ``label``."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for snapshot in scenes.snapshots:
        path = out / f"scene_{run_column}_passage_{snapshot.passage}_{snapshot.instant}.png"
        title = f"{label}: passage {snapshot.passage}, {snapshot.instant} of the cut (t = {snapshot.t:.2f} s)"
        picture(snapshot, title).savefig(path, dpi=DPI)
        written.append((snapshot, path))
    return written


def write_overview(written: list[tuple[Snapshot, Path]], out: Path) -> Path | None:
    """``out/overview.png``: a copy of the picture at the end of the middle passage's cut
    among ``written`` (the one of lower number of an even count), None if none is at an end."""
    ends = sorted((snapshot.passage, path) for snapshot, path in written if snapshot.instant == INSTANTS[-1])
    if not ends:
        return None
    return Path(shutil.copyfile(ends[(len(ends) - 1) // 2][1], out / OVERVIEW_FILE))


def _points(marker: Any) -> np.ndarray:
    """A marker's points, (M, 3) m."""
    return np.array([[p.x, p.y, p.z] for p in marker.points], dtype=float).reshape(-1, 3)


def _models(bag: Path, params: CellParams, present: set[str], scenes: Scenes) -> dict[str, ArmModel]:
    """Each arm's model: from the bag's robot_description, else from the package's URDF the
    parameters name; where it came from (or why there is none) goes to ``scenes``."""
    texts = {}
    described = [DESCRIPTIONS[arm] for arm in params.arm_names if DESCRIPTIONS[arm] in present]
    if described:
        for message in read_bag(bag, described, allow_truncated=True):
            texts.setdefault(next(arm for arm in params.arm_names if DESCRIPTIONS[arm] == message.topic),
                             message.message.data)
    models = {}
    for arm in params.arm_names:
        arm_params = params.arm(arm)
        try:
            if arm in texts:
                with tempfile.TemporaryDirectory() as directory:
                    path = Path(directory) / f"{arm}.urdf"
                    path.write_text(texts[arm])
                    models[arm] = ArmModel(path, _link_named(texts[arm], arm_params.tool_frame),
                                           arm_params.base_position, arm_params.base_rpy)
                scenes.arm_sources[arm] = f"the bag's {DESCRIPTIONS[arm]}"
            else:
                path = resolve_data_file(arm_params.urdf, "urdf")
                models[arm] = ArmModel(path, arm_params.tool_frame, arm_params.base_position, arm_params.base_rpy)
                scenes.arm_sources[arm] = (f"{path}, the URDF the run's parameters name "
                                           f"(no {DESCRIPTIONS[arm]} in the bag)")
        except ModelFileError as error:
            where = "the bag's" if arm in texts else f"no {DESCRIPTIONS[arm]} in the bag and the package's"
            scenes.not_shown.append(f"{where} URDF gives no model ({error}): the scene pictures show no {arm}")
    return models


def _link_named(urdf: str, frame: str) -> str:
    """The link of the URDF text named ``frame`` or ``<prefix>/<frame>`` (a robot_description
    prefixes its link names with the arm's), else ``frame``."""
    names = [link.get("name", "") for link in ElementTree.fromstring(urdf).iter("link")]
    return next((name for name in names if name == frame or name.endswith("/" + frame)), frame)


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
