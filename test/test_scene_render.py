"""Tests of the report's scene pictures: the renderer on scenes whose picture is known from the
camera model, and the scene parts (arms, knife, links) drawn where and as they claim."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pybullet
import pytest

from arms_cell.config.cell import load_cell_params
from arms_cell.model.arms import load_arm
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
from arms_cell.report.scenes import (
    ARM_RGBA,
    BLADE_RGBA,
    BLADE_WIDTH,
    CELL_CAMERA,
    CUT_NAMESPACE,
    CUT_RGBA,
    INTACT_RGBA,
    LEGEND_PX,
    LINE_LIST,
    STUB,
    TITLE_PX,
    Snapshot,
    arm_view,
    cameras,
    link_view,
    picture,
)

CAMERA = Camera(eye=(0.8, -0.6, 0.9), target=(0.3, 0.2, 0.3), fov=50.0, width=320, height=240)
RED = (0.9, 0.15, 0.1, 1.0)
TRIANGLE = np.array([[[0.25, 0.15, 0.3], [0.45, 0.2, 0.3], [0.3, 0.35, 0.4]]])  # m
PARAMS = load_cell_params()
CENTRE = (0.40, 0.20, 0.31)  # m, the meat's centre at rest (defaults)


def coloured(image: np.ndarray, rgba: tuple[float, ...]) -> np.ndarray:
    """(column, row) centres (px) of the pixels of any shade of ``rgba``'s colour."""
    rgb = np.asarray(rgba[:3])
    pixels = image.astype(float)
    cosine = pixels @ rgb / (np.linalg.norm(pixels, axis=2) * np.linalg.norm(rgb) + 1e-9)
    return np.argwhere(cosine > 0.99)[:, ::-1] + 0.5


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of the cross product of 2-D vectors."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def distance_outside(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """How far (px) each point lies outside the 2-D triangle ``corners`` (0 inside)."""
    outside = np.zeros(len(points))
    orientation = np.sign(cross(corners[1] - corners[0], corners[2] - corners[0]))
    for a, b in ((0, 1), (1, 2), (2, 0)):
        edge = corners[b] - corners[a]
        signed = orientation * cross(edge, points - corners[a]) / np.linalg.norm(edge)
        outside = np.maximum(outside, -signed)
    return outside


def distance_to_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How far (px) each 2-D point lies from the segment ab."""
    along = np.clip((points - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return np.linalg.norm(points - (a + along[:, None] * (b - a)), axis=1)


def link_markers(ends: np.ndarray, cut: np.ndarray) -> list[SimpleNamespace]:
    """/sim/link_markers as the sim publishes them: a LINE_LIST of the intact links and one of
    the cut ones (ns cut_links), from (L, 2, 3) ends (m) and which are cut."""
    def marker(ns: str, rows: np.ndarray) -> SimpleNamespace:
        points = [SimpleNamespace(x=p[0], y=p[1], z=p[2]) for p in ends[rows].reshape(-1, 3)]
        return SimpleNamespace(ns=ns, type=LINE_LIST, points=points)

    return [marker("intact_links", ~cut), marker(CUT_NAMESPACE, cut)]


def snapshot(view: SceneView, knife: tuple[np.ndarray, np.ndarray] | None = None) -> Snapshot:
    return Snapshot(1, "end", 0.0, view, (), CENTRE, knife)


def test_camera_is_opengl_look_at_and_perspective() -> None:
    view = np.array(pybullet.computeViewMatrix(CAMERA.eye, CAMERA.target, CAMERA.up)).reshape(4, 4).T
    projection = np.array(pybullet.computeProjectionMatrixFOV(
        CAMERA.fov, CAMERA.width / CAMERA.height, CAMERA.near, CAMERA.far)).reshape(4, 4).T
    np.testing.assert_allclose(CAMERA.view_matrix(), view, atol=1e-6)
    np.testing.assert_allclose(CAMERA.projection_matrix(), projection, atol=1e-6)
    np.testing.assert_allclose(CAMERA.pixels(np.array([CAMERA.target])), [[160.0, 120.0]], atol=1e-9)
    above = CAMERA.pixels(np.array([CAMERA.target]) + [0.0, 0.0, 0.05])
    assert above[0, 1] < 120.0  # up in the world is up in the picture


def test_triangle_appears_where_the_camera_model_says() -> None:
    image = render(SceneView(meshes=(Mesh(TRIANGLE, RED),)), CAMERA)
    assert image.shape == (CAMERA.height, CAMERA.width, 3) and image.dtype == np.uint8
    corners = CAMERA.pixels(TRIANGLE[0])
    found = coloured(image, RED)
    area = abs(cross(corners[1] - corners[0], corners[2] - corners[0])) / 2.0
    assert len(found) == pytest.approx(area, rel=0.1)
    assert distance_outside(found, corners).max() < 1.0
    background = np.ones(image.shape[:2], dtype=bool)
    background[tuple(np.floor(found[:, ::-1]).astype(int).T)] = False
    assert np.all(image[background] == 255)  # white where nothing is


def test_triangles_are_seen_from_both_sides_and_shaded_by_their_slope() -> None:
    below = Camera(eye=(0.35, 0.2, -0.5), target=(0.35, 0.25, 0.3), up=(0.0, 1.0, 0.0), width=160, height=120)
    for camera in (CAMERA, below):
        assert len(coloured(render(SceneView(meshes=(Mesh(TRIANGLE, RED),)), camera), RED)) > 100
    # Two faces of one colour at different slopes are told apart by their shade (flat normals).
    flat = np.array([[[0.2, 0.1, 0.3], [0.4, 0.1, 0.3], [0.4, 0.3, 0.3]]])
    steep = np.array([[[0.2, 0.1, 0.3], [0.4, 0.1, 0.3], [0.4, 0.1, 0.5]]])
    shades = [render(SceneView(meshes=(Mesh(t, RED),)), CAMERA) for t in (flat, steep)]
    means = [image[tuple(np.floor(coloured(image, RED)[:, ::-1]).astype(int).T)].mean() for image in shades]
    assert abs(means[0] - means[1]) > 10.0


def test_box_hides_what_is_behind_it() -> None:
    grey = (0.5, 0.5, 0.5, 1.0)
    box = Box((0.35, 0.25, 0.35), (0.2, 0.2, 0.2), grey)  # encloses the triangle
    image = render(SceneView(meshes=(Mesh(TRIANGLE, RED),), boxes=(box,)), CAMERA)
    assert len(coloured(image, RED)) == 0 and len(coloured(image, grey)) > 1000


def test_rods_and_balls_appear_where_the_camera_model_says() -> None:
    segment = np.array([[0.2, 0.1, 0.35], [0.45, 0.3, 0.3]])
    centre = np.array([0.3, 0.3, 0.45])
    image = render(SceneView(rods=(Rods(segment[None], 0.01, RED),),
                             balls=(Balls(centre[None], 0.02, (0.1, 0.2, 0.9, 1.0)),)), CAMERA)
    rod = coloured(image, RED)
    ends = CAMERA.pixels(segment)
    assert len(rod) > 200 and distance_to_segment(rod, *ends).max() < 10.0
    assert np.linalg.norm(rod - ends[0], axis=1).min() < 3.0 and np.linalg.norm(rod - ends[1], axis=1).min() < 3.0
    ball = coloured(image, (0.1, 0.2, 0.9))
    assert len(ball) > 40 and np.linalg.norm(ball - CAMERA.pixels(centre), axis=1).max() < 10.0


def test_tube_triangles_surround_each_segment() -> None:
    segments = np.array([[[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]], [[0.2, 0.1, 0.3], [0.2, 0.13, 0.34]],
                         [[0.5, 0.5, 0.5], [0.5, 0.5, 0.5]]])  # the last has no length: left out
    radius = 0.002
    triangles = tube_triangles(segments, radius)
    assert triangles.shape == (16, 3, 3)
    for segment, tube in zip(segments[:2], triangles.reshape(2, 8, 3, 3)):
        axis = (segment[1] - segment[0]) / np.linalg.norm(segment[1] - segment[0])
        relative = tube.reshape(-1, 3) - segment[0]
        along = relative @ axis
        np.testing.assert_allclose(np.linalg.norm(relative - np.outer(along, axis), axis=1), radius)
        assert set(np.round(along / np.linalg.norm(segment[1] - segment[0]), 9)) == {0.0, 1.0}


def test_slab_triangles_are_a_plate_around_its_outline() -> None:
    outline = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.1], [0.02, 0.0, 0.1], [0.02, 0.0, 0.03]])
    triangles = slab_triangles(outline, 0.002)
    assert triangles.shape == (4 * 4 - 4, 3, 3)  # two faces of 2 triangles, a rim of 2 per side
    np.testing.assert_allclose(np.unique(np.round(triangles[..., 1], 12)), [-0.001, 0.001])
    np.testing.assert_allclose(np.sort(np.unique(triangles[..., [0, 2]].reshape(-1, 2), axis=0), axis=0),
                               np.sort(np.unique(outline[:, [0, 2]], axis=0), axis=0))


def test_combined_keeps_everything_of_each_view() -> None:
    a = SceneView(meshes=(Mesh(TRIANGLE, RED),), boxes=(Box((0, 0, 0), (1, 1, 1), RED),))
    b = SceneView(rods=(Rods(np.zeros((1, 2, 3)), 0.01, RED),), balls=(Balls(np.zeros((1, 3)), 0.01, RED),))
    both = combined(a, b)
    assert (both.meshes, both.boxes, both.rods, both.balls) == (a.meshes, a.boxes, b.rods, b.balls)


def test_arm_is_its_chain_from_the_model_and_the_knife_a_blade_at_the_tip() -> None:
    model = load_arm(PARAMS.arm("cutting_arm"))
    q = np.array(PARAMS.arm("cutting_arm").initial_posture)
    view, chain = arm_view(model, q, knife=True)
    rotation, tip = model.tool_pose(q)
    points = model.link_points(q)
    # Shoulder (at the base), elbow, wrist, tool point: the distinct joint origins of Table I, in order.
    assert len(chain) == 4 and all(np.isclose(chain, p).all(axis=1).any() for p in points)
    np.testing.assert_allclose(chain[[0, -1]], [model.base.translation, tip])
    for camera in cameras(snapshot(view, (tip, rotation))):
        image = render(view, camera)
        blade = coloured(image, BLADE_RGBA)
        flange, point, back = camera.pixels(np.array([chain[-2], tip, chain[-2] + BLADE_WIDTH * rotation[:, 0]]))
        assert len(blade) > 50
        assert np.linalg.norm(blade - point, axis=1).min() < 4.0  # the blade reaches the projected tip
        width = distance_to_segment(back[None], flange, point)[0]  # its back, as far from the knife's axis
        assert distance_to_segment(blade, flange, point).max() < width + 3.0  # it lies along the knife
        arm = coloured(image, ARM_RGBA)
        elbow = camera.pixels(chain[1])[0]
        if 0 <= elbow[0] < camera.width and 0 <= elbow[1] < camera.height:
            assert np.linalg.norm(arm - elbow, axis=1).min() < 25.0  # a link reaches the elbow's ball
    # The pulling arm carries no knife: nothing of the blade's colour.
    other, _ = arm_view(load_arm(PARAMS.arm("pulling_arm")), np.array(PARAMS.arm("pulling_arm").initial_posture),
                        knife=False)
    assert len(coloured(render(other, CELL_CAMERA), BLADE_RGBA)) == 0


def test_cut_links_are_stubs_at_their_nodes_and_intact_links_whole() -> None:
    x = np.linspace(0.34, 0.46, 5)
    ends = np.stack([np.column_stack([x, np.full(5, 0.19), np.full(5, 0.35)]),
                     np.column_stack([x, np.full(5, 0.23), np.full(5, 0.35)])], axis=1)  # 4 cm across
    camera = Camera(eye=(0.40, 0.21, 0.60), target=(0.40, 0.21, 0.35), up=(1.0, 0.0, 0.0), fov=40.0,
                    width=400, height=300)  # from straight above
    none_cut = np.zeros(5, dtype=bool)
    view, counts = link_view(link_markers(ends, none_cut))
    image = render(view, camera)
    assert counts == (5, 0) and len(coloured(image, CUT_RGBA)) == 0 and len(coloured(image, INTACT_RGBA)) > 100
    cut = np.array([False, True, False, True, False])
    view, counts = link_view(link_markers(ends, cut))
    image = render(view, camera)
    assert counts == (3, 2)
    stubs = coloured(image, CUT_RGBA)
    assert len(stubs) > 40
    for a, b in ends[cut]:
        near, far = camera.pixels(np.array([a, a + STUB * (b - a)]))
        assert np.linalg.norm(stubs - near, axis=1).min() < 3.0 and np.linalg.norm(stubs - far, axis=1).min() < 3.0
        middle = camera.pixels((a + b) / 2.0)[0]
        assert np.linalg.norm(stubs - middle, axis=1).min() > 5.0  # a cut link has a gap in its middle
    intact = coloured(image, INTACT_RGBA)
    for a, b in ends[~cut]:
        assert np.linalg.norm(intact - camera.pixels((a + b) / 2.0), axis=1).min() < 2.0  # whole


def test_picture_places_each_view_as_rendered_under_its_title() -> None:
    model = load_arm(PARAMS.arm("cutting_arm"))
    q = np.array(PARAMS.arm("cutting_arm").initial_posture)
    view, _ = arm_view(model, q, knife=True)
    rotation, tip = model.tool_pose(q)
    shot = snapshot(view, (tip, rotation))
    fig = picture(shot, "a title")
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3]
    views = cameras(shot)
    assert image.shape == (TITLE_PX + CELL_CAMERA.height + LEGEND_PX, sum(c.width for c in views), 3)
    left = 0
    for camera in views:
        placed = image[TITLE_PX:TITLE_PX + camera.height, left:left + camera.width]
        np.testing.assert_array_equal(placed, render(view, camera))
        left += camera.width
    assert (image[:TITLE_PX] < 128).any() and (image[-LEGEND_PX:] < 128).any()  # the title, the legend
