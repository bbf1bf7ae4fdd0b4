"""Tests of the report's scene renderer on scenes whose picture is known from the camera model."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from arms_cell.config.cell import load_cell_params
from arms_cell.report.scene_render import ArmPose, Box, Camera, Mesh, SceneView, render, tube_triangles
from arms_cell.resources import resolve_data_file

CAMERA = Camera(eye=(0.8, -0.6, 0.9), target=(0.3, 0.2, 0.3), fov=50.0, width=320, height=240)
RED = (0.9, 0.15, 0.1, 1.0)
TRIANGLE = np.array([[[0.25, 0.15, 0.3], [0.45, 0.2, 0.3], [0.3, 0.35, 0.4]]])  # m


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


def test_triangles_are_seen_from_both_sides() -> None:
    below = Camera(eye=(0.35, 0.2, -0.5), target=(0.35, 0.25, 0.3), up=(0.0, 1.0, 0.0), width=160, height=120)
    for camera in (CAMERA, below):
        assert len(coloured(render(SceneView(meshes=(Mesh(TRIANGLE, RED),)), camera), RED)) > 100


def test_box_hides_what_is_behind_it() -> None:
    grey = (0.5, 0.5, 0.5, 1.0)
    box = Box((0.35, 0.25, 0.35), (0.2, 0.2, 0.2), grey)  # encloses the triangle
    image = render(SceneView(meshes=(Mesh(TRIANGLE, RED),), boxes=(box,)), CAMERA)
    assert len(coloured(image, RED)) == 0 and len(coloured(image, grey)) > 1000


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


def test_arm_follows_its_joints_and_base() -> None:
    params = load_cell_params().arm("cutting_arm")
    urdf = resolve_data_file(params.urdf, "urdf").read_text()
    q = {f"joint_{j}": value for j, value in enumerate(params.initial_posture, 1)}

    def picture(joints: dict[str, float], base: tuple[float, ...]) -> np.ndarray:
        return render(SceneView(arms=(ArmPose(urdf, base, (0.0, 0.0, 0.0), joints),)), CAMERA)

    posture = picture(q, (0.0, 0.0, 0.0))
    assert (posture < 250).any()  # the arm is in view
    np.testing.assert_array_equal(posture, picture(q, (0.0, 0.0, 0.0)))
    assert not np.array_equal(posture, picture({**q, "joint_1": q["joint_1"] + 0.3}, (0.0, 0.0, 0.0)))
    assert not np.array_equal(posture, picture(q, (0.0, 0.05, 0.0)))
