"""The eye-in-hand camera's images of the cell: the tissue's flat-shaded meshes (flat_mesh,
membrane_strips) and Scene.render_camera, whose images show the membrane band where the true
top line is and give the depth of what the camera sees."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from arms_cell.config import CellParams, load_cell_params
from arms_cell.model.camera import PinholeCamera
from arms_cell.sim.camera_view import MEMBRANE_LIFT, flat_mesh, membrane_strips
from arms_cell.sim.scene import Scene
from arms_cell.vision.camera import Camera
from arms_cell.vision.guide_line import lateral_errors, link_midpoints


# --- flat_mesh --------------------------------------------------------------------------------

def test_flat_mesh_gives_three_vertices_per_triangle_with_its_unit_face_normal() -> None:
    triangles = np.random.default_rng(1).normal(size=(25, 3, 3))
    vertices, indices, normals = flat_mesh(triangles)
    assert len(vertices) == len(normals) == 75 and indices == list(range(75))
    vertices, normals = np.array(vertices), np.array(normals)
    np.testing.assert_array_equal(vertices, triangles.reshape(-1, 3))
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    expected = np.cross(b - a, c - a)
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    np.testing.assert_allclose(normals.reshape(25, 3, 3), np.repeat(expected[:, None], 3, axis=1), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)


def test_flat_mesh_winding_sets_the_normal_and_a_degenerate_triangle_gets_no_nan() -> None:
    up = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], dtype=float)
    _, _, normals = flat_mesh(np.concatenate([up, up[:, [0, 2, 1]], [[[0, 0, 0], [1, 1, 1], [2, 2, 2]]]]))
    np.testing.assert_array_equal(np.array(normals), [[0, 0, 1]] * 3 + [[0, 0, -1]] * 3 + [[0, 0, 0]] * 3)


# --- membrane_strips --------------------------------------------------------------------------

COLUMNS, LEVELS = 9, 4


def link_grid(seed: int = 2, jitter: float = 0.0) -> np.ndarray:
    """(columns, levels, 2, 3) link ends: uneven x columns, per level a straight pair of faces
    a (on A) and b = a + gap along +y at the level's height; ``jitter`` (m) moves every node."""
    rng = np.random.default_rng(seed)
    x = 0.25 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.01, 0.05, COLUMNS - 1))])
    z = np.linspace(0.35, 0.29, LEVELS)
    y_a = 0.19 + rng.uniform(-0.01, 0.01, LEVELS)
    gap = rng.uniform(0.002, 0.008, LEVELS)
    ends = np.empty((COLUMNS, LEVELS, 2, 3))
    ends[..., 0] = x[:, None, None]
    ends[:, :, 0, 1], ends[:, :, 1, 1] = y_a, y_a + gap
    ends[..., 2] = z[None, :, None]
    return ends + rng.uniform(-jitter, jitter, ends.shape)


def area(triangles: np.ndarray) -> np.ndarray:
    t = np.asarray(triangles)
    return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)


def canonical(triangles: np.ndarray) -> np.ndarray:
    """The triangles as a set: (T, 9) rows in lexicographic order."""
    rows = np.round(np.asarray(triangles).reshape(-1, 9), 12)
    return rows[np.lexsort(rows.T[::-1])]


def test_membrane_has_one_quad_per_intact_link_with_normals_up() -> None:
    ends = link_grid()
    intact = np.random.default_rng(3).random((COLUMNS, LEVELS)) < 0.7
    triangles = membrane_strips(ends, intact)
    n = int(intact.sum())
    assert triangles.shape == (2 * n, 3, 3)
    _, _, normals = flat_mesh(triangles)
    np.testing.assert_allclose(np.array(normals), [[0.0, 0.0, 1.0]] * 6 * n, atol=1e-12)
    # b on the -y side of a: the same quads face down
    flipped = ends[:, :, ::-1]
    _, _, down = flat_mesh(membrane_strips(flipped, intact))
    np.testing.assert_allclose(np.array(down), [[0.0, 0.0, -1.0]] * 6 * n, atol=1e-12)
    # the nodes moved a little (a deformed tissue): still facing up
    _, _, bent = flat_mesh(membrane_strips(link_grid(jitter=0.001), intact))
    assert np.array(bent)[:, 2].min() > 0.5


def test_membrane_quads_of_a_level_tile_its_x_span_exactly() -> None:
    ends = link_grid()
    triangles = membrane_strips(ends, np.ones((COLUMNS, LEVELS), dtype=bool), lift=0.0)
    quads = np.concatenate([triangles[: COLUMNS * LEVELS, None], triangles[COLUMNS * LEVELS:, None]], axis=1)
    quads = quads.reshape(COLUMNS, LEVELS, 2, 3, 3)  # link (i, k): its two triangles
    for k in range(LEVELS):
        a, b = ends[:, k, 0], ends[:, k, 1]
        gap = b[0, 1] - a[0, 1]
        level = quads[:, k].reshape(-1, 3, 3)
        np.testing.assert_allclose(level[..., 2], ends[0, k, 0, 2], atol=1e-15)  # flat, at the level
        # areas add up to the band between the first and the last link: no overlap, no gap
        assert area(level).sum() == pytest.approx((a[-1, 0] - a[0, 0]) * gap, rel=1e-12)
        # each link's x interval runs halfway to its neighbours (its own x at the ends), and
        # consecutive ones meet: the intervals partition [x_0, x_last]
        lo, hi = quads[:, k, ..., 0].reshape(COLUMNS, -1).min(axis=1), quads[:, k, ..., 0].reshape(COLUMNS, -1).max(axis=1)
        x = a[:, 0]
        np.testing.assert_allclose(lo, np.concatenate([[x[0]], 0.5 * (x[1:] + x[:-1])]), atol=1e-15)
        np.testing.assert_allclose(hi, np.concatenate([0.5 * (x[1:] + x[:-1]), [x[-1]]]), atol=1e-15)
        np.testing.assert_array_equal(lo[1:], hi[:-1])
        # and span the gap across: from A's face to B's
        y = quads[:, k, ..., 1]
        np.testing.assert_allclose(y.min(axis=(1, 2)), a[0, 1], atol=1e-15)
        np.testing.assert_allclose(y.max(axis=(1, 2)), b[0, 1], atol=1e-15)


@pytest.mark.parametrize("column, level", [(0, 0), (4, 1), (8, 3)])
def test_a_cut_link_leaves_a_hole_of_exactly_its_own_patch(column: int, level: int) -> None:
    ends = link_grid()
    full = membrane_strips(ends, np.ones((COLUMNS, LEVELS), dtype=bool))
    intact = np.ones((COLUMNS, LEVELS), dtype=bool)
    intact[column, level] = False
    holed = membrane_strips(ends, intact)
    assert len(holed) == len(full) - 2
    j = column * LEVELS + level  # row-major, as the grid's links
    patch = full[[j, COLUMNS * LEVELS + j]]
    np.testing.assert_array_equal(canonical(np.concatenate([holed, patch])), canonical(full))
    assert area(full).sum() - area(holed).sum() == pytest.approx(area(patch).sum(), rel=1e-12)
    # the neighbours keep their halves: the patch reaches halfway to them
    x = ends[:, level, 0, 0]
    lo = x[column] if column == 0 else 0.5 * (x[column - 1] + x[column])
    hi = x[column] if column == COLUMNS - 1 else 0.5 * (x[column] + x[column + 1])
    assert patch[..., 0].min() == pytest.approx(lo) and patch[..., 0].max() == pytest.approx(hi)


def test_membrane_is_lifted_along_z_only() -> None:
    ends = link_grid(jitter=0.001)
    intact = np.random.default_rng(4).random((COLUMNS, LEVELS)) < 0.6
    flat = membrane_strips(ends, intact, lift=0.0)
    np.testing.assert_allclose(membrane_strips(ends, intact), flat + [0.0, 0.0, MEMBRANE_LIFT], atol=1e-15)
    np.testing.assert_allclose(membrane_strips(ends, intact, lift=0.01), flat + [0.0, 0.0, 0.01], atol=1e-15)
    assert MEMBRANE_LIFT == pytest.approx(0.0005)
    # with no lift the quads' corners are the link ends or the midpoints between neighbours
    nodes = np.concatenate([ends, 0.5 * (ends[1:] + ends[:-1])]).reshape(-1, 3)
    distance = np.linalg.norm(flat.reshape(-1, 1, 3) - nodes[None], axis=2).min(axis=1)
    np.testing.assert_allclose(distance, 0.0, atol=1e-15)


def test_no_intact_link_gives_no_membrane() -> None:
    assert membrane_strips(link_grid(), np.zeros((COLUMNS, LEVELS), dtype=bool)).shape == (0, 3, 3)


# --- Scene.render_camera ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def camera_scene() -> Iterator[tuple[CellParams, Scene]]:
    params = load_cell_params(assignments=["vision.source=camera"])
    scene = Scene(params)
    yield params, scene
    scene.close()


@pytest.fixture(scope="module")
def images(camera_scene) -> tuple[np.ndarray, np.ndarray]:
    return camera_scene[1].render_camera()


def test_render_camera_gives_colour_and_depth_of_the_configured_size(camera_scene, images) -> None:
    params, scene = camera_scene
    rgb, depth = images
    h, w = params.camera.height, params.camera.width
    assert rgb.shape == (h, w, 3) and rgb.dtype == np.uint8 and rgb.flags.c_contiguous
    assert depth.shape == (h, w) and depth.dtype == np.float32
    seen = np.isfinite(depth)
    assert 0.5 < seen.mean() < 1.0  # the cell fills most of the view (measured 93 %), the far plane shows
    assert depth[seen].min() >= params.camera.near and depth[seen].max() <= params.camera.far
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 10  # not a blank image


def test_the_line_seen_in_the_images_is_the_true_top_line(camera_scene, images) -> None:
    params, scene = camera_scene
    rgb, depth = images
    camera = Camera(params.camera)
    tool = scene.reading("camera_arm")
    seen = camera.capture_image(scene.time, rgb, depth, tool.tool_rotation, tool.tool_position, None)
    truth = camera.true_line(scene.tissue.link_node_cloud(), None)
    assert seen is not None and truth is not None
    errors = lateral_errors(seen, truth)
    rms, worst = float(np.sqrt(np.mean(errors**2))), float(errors.max())
    assert rms < 0.001, rms  # measured 0.27 mm
    assert worst < 0.0025, worst  # measured 0.82 mm
    # the knife is at x = 0.22 m, off the meat: the line covers its x span 0.25..0.55 m
    knife_x = scene.reading("cutting_arm").tool_position[0]
    assert knife_x < 0.24, knife_x
    assert errors.size >= 0.9 * params.camera.samples  # measured 40 of 40 at the top level
    assert seen[:, 0].min() < 0.26 and seen[:, 0].max() > 0.54  # measured 0.250..0.550
    assert np.diff(seen[:, 0]).max() < 0.02  # no hole along it


def test_depth_at_the_visible_links_is_their_distance_along_the_optical_axis(camera_scene, images) -> None:
    params, scene = camera_scene
    _, depth = images
    tool = scene.reading("camera_arm")
    pinhole = PinholeCamera.from_params(params.camera)
    mids = link_midpoints(scene.tissue.link_node_cloud()[:, :3])  # every link intact
    uv, z = pinhole.project(mids, tool.tool_rotation, tool.tool_position)
    pixels = np.round(uv).astype(int)
    h, w = depth.shape
    assert ((pixels >= 0) & (pixels < [w, h])).all()  # the whole valley is in view
    rendered = depth[pixels[:, 1], pixels[:, 0]].astype(float)
    top = mids[:, 2] > mids[:, 2].max() - 1e-3  # the top level's links: the ones not under the membrane
    assert top.sum() >= 10
    # measured −0.30..−0.74 mm: the membrane is drawn 0.5 mm above the nodes, toward the camera
    np.testing.assert_allclose(rendered[top], z[top], atol=0.003)
    # the lower links are under the top membrane: what is seen there is nearer than they are
    assert (rendered[~top] < z[~top] - 0.005).all()


def test_the_cutting_arm_hides_the_line_it_is_over_and_no_more(camera_scene) -> None:
    """The knife held at the approach height over x = 0.40 m: the arm, reaching from −x, hides
    the valley up to just past the knife; what is seen beyond is still the true line."""
    from arms_cell.control.trajectory import R_INIT

    params, scene = camera_scene
    arm, model = scene.arms["cutting_arm"], scene.models["cutting_arm"]
    q0 = scene.reading("cutting_arm").q.copy()
    knife = np.array([0.40, 0.19, params.supervisor.approach_height])
    q = model.inverse_kinematics(R_INIT, knife, q0)
    np.testing.assert_allclose(model.tool_pose(q)[1], knife, atol=1e-6)
    arm.reset(q)
    try:
        rgb, depth = scene.render_camera()
    finally:
        arm.reset(q0)
    camera = Camera(params.camera)
    tool = scene.reading("camera_arm")
    seen = camera.capture_image(scene.time, rgb, depth, tool.tool_rotation, tool.tool_position, None)
    truth = camera.true_line(scene.tissue.link_node_cloud(), None)
    assert seen is not None
    assert seen[:, 0].min() > knife[0]  # measured 0.429 m: nothing claimed under the arm
    assert seen[:, 0].max() > 0.54  # the rest, to the meat's end (measured 0.550 m)
    errors = lateral_errors(seen, truth)
    assert errors.size == len(seen)
    assert np.sqrt(np.mean(errors**2)) < 0.001 and errors.max() < 0.0025  # measured 0.19, 0.47 mm


def test_a_geometric_cell_has_no_camera() -> None:
    scene = Scene(CellParams())
    try:
        assert "camera_arm" not in scene.arm_names
        assert scene.view is None
        with pytest.raises(RuntimeError, match="no camera"):
            scene.render_camera()
    finally:
        scene.close()
