"""Tests of the pinhole model against images rendered by PyBullet's TinyRenderer (DIRECT mode)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from arms_cell.config.camera import CameraParams
from arms_cell.model.camera import PinholeCamera
from rendering import render

CAMERA = PinholeCamera(width=160, height=120, fov_y=60.0, near=0.05, far=2.0)
SPHERE_RADIUS = 0.01  # m: ~85 pixels at 0.4 m in the 320 x 240 image
CAMERA_320 = PinholeCamera(width=320, height=240, fov_y=60.0, near=0.05, far=2.0)


def look_at(eye: np.ndarray, target: np.ndarray, down_hint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pose (R, p) of an optical frame at ``eye`` whose z axis points at ``target`` and whose
    y axis (image down) is as close to ``down_hint`` as it can be."""
    z = (target - eye) / np.linalg.norm(target - eye)
    y = down_hint - (down_hint @ z) * z
    y /= np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z]), eye


#: A tilted pose: the camera 0.4 m from the scene, seeing it obliquely.
POSE = look_at(np.array([0.1, -0.15, 0.45]), np.array([0.02, 0.03, 0.05]), np.array([0.3, -1.0, 0.1]))


@pytest.fixture(scope="module")
def client() -> Iterator[BulletClient]:
    bullet = BulletClient(connection_mode=pybullet.DIRECT)
    yield bullet
    bullet.disconnect()


def add_spheres(client: BulletClient, centres: np.ndarray, radius: float = SPHERE_RADIUS) -> list[int]:
    """A fresh scene of spheres of ``radius`` (m) at ``centres`` (N, 3) (m); their body ids."""
    client.resetSimulation()
    shape = client.createVisualShape(pybullet.GEOM_SPHERE, radius=radius, rgbaColor=[0.6, 0.1, 0.1, 1])
    return [client.createMultiBody(0.0, -1, shape, basePosition=list(c)) for c in centres]


def test_back_project_inverts_project() -> None:
    rng = np.random.default_rng(3)
    rotation, position = POSE
    points = position + rotation @ np.array([0.0, 0.0, 0.5]) + rng.uniform(-0.2, 0.2, (200, 3))
    uv, depth = CAMERA.project(points, rotation, position)
    assert np.all(depth > 0)
    np.testing.assert_allclose(CAMERA.back_project(uv[:, 0], uv[:, 1], depth, rotation, position), points,
                               rtol=0, atol=1e-9)


def test_intrinsics_agree_with_the_opengl_projection() -> None:
    projection = np.reshape(CAMERA.projection_matrix(), (4, 4)).T  # column-major
    rng = np.random.default_rng(4)
    optical = np.column_stack([rng.uniform(-0.3, 0.3, (50, 2)), rng.uniform(0.1, 1.5, 50)])
    clip = projection @ np.column_stack([optical @ np.diag([1.0, -1.0, -1.0]), np.ones(50)]).T
    ndc = clip[:3] / clip[3]
    # TinyRenderer: column = W/2 (1 + ndc_x), row = H - 1 - H/2 (1 + ndc_y).
    pixels = np.column_stack([CAMERA.width / 2 * (1 + ndc[0]), CAMERA.height - 1 - CAMERA.height / 2 * (1 + ndc[1])])
    np.testing.assert_allclose(pixels, (CAMERA.K @ optical.T).T[:, :2] / optical[:, 2:], atol=1e-9)
    np.testing.assert_allclose(CAMERA.P, np.hstack([CAMERA.K, np.zeros((3, 1))]))
    pybullet_projection = pybullet.computeProjectionMatrixFOV(60.0, 160 / 120, 0.05, 2.0)
    np.testing.assert_allclose(CAMERA.projection_matrix(), pybullet_projection, atol=1e-6)


def test_from_params_and_camera_info() -> None:
    camera = PinholeCamera.from_params(CameraParams())
    assert (camera.width, camera.height, camera.fov_y, camera.near, camera.far) == (320, 240, 60.0, 0.05, 2.0)
    info = camera.camera_info_arrays()
    assert info["distortion_model"] == "plumb_bob" and info["d"] == [0.0] * 5
    assert (info["width"], info["height"]) == (320, 240)
    np.testing.assert_allclose(info["k"], [camera.fx, 0, 160.0, 0, camera.fy, 119.0, 0, 0, 1])
    np.testing.assert_allclose(info["r"], np.eye(3).ravel())
    np.testing.assert_allclose(np.reshape(info["p"], (3, 4)), camera.P)
    np.testing.assert_allclose(camera.fy, 120.0 / np.tan(np.radians(30.0)))


def test_rendered_spheres_are_where_project_puts_them(client: BulletClient) -> None:
    rotation, position = POSE
    centres = np.array([[0.02, 0.03, 0.05], [0.12, 0.05, 0.02], [-0.06, 0.1, 0.08], [0.05, -0.06, 0.0],
                        [-0.08, -0.02, 0.1]])
    bodies = add_spheres(client, centres)
    _, depth_buffer, seg = render(client, CAMERA_320, rotation, position)
    depth = CAMERA_320.metric_depth(depth_buffer)
    uv, _ = CAMERA_320.project(centres, rotation, position)
    for body, centre, (u, v) in zip(bodies, centres, uv):
        rows, columns = np.nonzero(seg == body)
        assert len(rows) > 50
        assert abs(columns.mean() - u) < 0.5 and abs(rows.mean() - v) < 0.5
        # Depth at the nearest pixel: where its ray first meets the sphere (optical z); the
        # renderer's sphere is a polyhedron inside it, about 0.5 mm deeper at this radius.
        pu, pv = int(round(u)), int(round(v))
        ray = np.array([(pu - CAMERA_320.cx) / CAMERA_320.fx, (pv - CAMERA_320.cy) / CAMERA_320.fy, 1.0])
        c = rotation.T @ (centre - position)
        b, a = ray @ c, ray @ ray
        z_near = (b - np.sqrt(b * b - a * (c @ c - SPHERE_RADIUS**2))) / a
        assert abs(depth[pv, pu] - z_near) < 1e-3
    assert np.all(np.isnan(depth[seg < 0])) and np.all(np.isfinite(depth[seg >= 0]))
    assert depth.dtype == np.float32


def test_optical_frame_axes_in_the_image(client: BulletClient) -> None:
    rotation, position = POSE
    optical = np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 1.0], [0.0, 0.1, 1.0]])
    centres = position + optical @ rotation.T
    bodies = add_spheres(client, centres, radius=0.03)
    _, _, seg = render(client, CAMERA_320, rotation, position)
    centroids = []
    for body in bodies:
        rows, columns = np.nonzero(seg == body)
        centroids.append([columns.mean(), rows.mean()])
    on_axis, right, down = np.array(centroids)
    np.testing.assert_allclose(on_axis, [CAMERA_320.cx, CAMERA_320.cy], atol=0.5)
    assert right[0] > on_axis[0] + 10 and abs(right[1] - on_axis[1]) < 0.5  # +x: to the right
    assert down[1] > on_axis[1] + 10 and abs(down[0] - on_axis[0]) < 0.5  # +y: lower rows


@pytest.mark.parametrize("size", [(160, 120), (161, 121)])
@pytest.mark.parametrize("distance", [0.1, 0.35, 1.2])
def test_principal_point_and_depth_of_a_fronto_parallel_square(client: BulletClient, size: tuple[int, int],
                                                               distance: float) -> None:
    """A thin square facing the camera, centred on the optical axis: its pixels are symmetric
    about the principal point, for even and odd image sizes (the half-pixel convention), and
    its metric depth is its distance."""
    camera = PinholeCamera(size[0], size[1], 60.0, 0.05, 2.0)
    client.resetSimulation()
    half = distance * 20.25 / camera.fx  # 20.25 px: edges clear of pixel centres
    shape = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=[half, half, 1e-5], rgbaColor=[1, 1, 1, 1])
    body = client.createMultiBody(0.0, -1, shape, basePosition=[0.0, 0.0, 0.0])
    rotation = np.diag([1.0, -1.0, -1.0])  # looking down, image x = world x
    _, depth_buffer, seg = render(client, camera, rotation, np.array([0.0, 0.0, distance]))
    rows, columns = np.nonzero(seg == body)
    reach = 20.0 if size[0] % 2 == 0 else 19.5  # the pixel centres within 20.25 px of the axis
    assert (columns.min() - camera.cx, columns.max() - camera.cx) == (-reach, reach)
    assert (rows.min() - camera.cy, rows.max() - camera.cy) == (-reach, reach)
    np.testing.assert_allclose(camera.metric_depth(depth_buffer)[rows, columns], distance - 1e-5, rtol=0,
                               atol=2e-5 * distance**2 / 0.1)  # float32 depth buffer
