"""Pictures of the cell from given poses: PyBullet's software renderer (DIRECT mode,
ER_TINY_RENDERER: no display, no GPU, nothing simulated) looking at arms loaded from their
URDF, boxes and meshes of triangles.

Conventions: world frame, metres, radians. An image is (rows, columns, 3) uint8 RGB, row 0 at
the top; a pixel coordinate is (column, row) from the image's top-left corner.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

#: PyBullet's limit of vertices in one mesh shape; a mesh is split into shapes below it.
TRIANGLES_PER_SHAPE = 40_000


@dataclass(frozen=True)
class Camera:
    """A pinhole camera at ``eye`` looking at ``target`` (m, world), ``up`` towards the top of
    the image, with a vertical field of view ``fov`` (deg), an image of ``width`` x ``height``
    px, and clipping planes ``near`` and ``far`` (m from the eye)."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov: float = 45.0
    width: int = 640
    height: int = 480
    near: float = 0.05
    far: float = 10.0

    def view_matrix(self) -> np.ndarray:
        """World to camera coordinates (OpenGL: the camera looks along its -z, y up), 4x4."""
        eye, target = np.asarray(self.eye, dtype=float), np.asarray(self.target, dtype=float)
        forward = (target - eye) / np.linalg.norm(target - eye)
        side = np.cross(forward, self.up)
        side /= np.linalg.norm(side)
        up = np.cross(side, forward)
        view = np.eye(4)
        view[:3, :3] = [side, up, -forward]
        view[:3, 3] = -view[:3, :3] @ eye
        return view

    def projection_matrix(self) -> np.ndarray:
        """Camera to clip coordinates (OpenGL perspective), 4x4."""
        focal = 1.0 / math.tan(math.radians(self.fov) / 2.0)
        near, far = self.near, self.far
        return np.array([[focal * self.height / self.width, 0.0, 0.0, 0.0],
                         [0.0, focal, 0.0, 0.0],
                         [0.0, 0.0, (far + near) / (near - far), 2.0 * far * near / (near - far)],
                         [0.0, 0.0, -1.0, 0.0]])

    def pixels(self, points: np.ndarray) -> np.ndarray:
        """Where world points (N, 3), m, appear: (N, 2) column, row, px."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        clip = self.projection_matrix() @ self.view_matrix() @ np.column_stack([points, np.ones(len(points))]).T
        ndc = clip[:2] / clip[3]
        return np.column_stack([(ndc[0] + 1.0) / 2.0 * self.width, (1.0 - ndc[1]) / 2.0 * self.height])


@dataclass(frozen=True)
class ArmPose:
    """An arm to draw: its URDF (the text), its base pose and its joint positions."""

    urdf: str
    base_position: tuple[float, ...]  # m, world
    base_rpy: tuple[float, ...]  # rad, roll-pitch-yaw of the base in the world
    joints: dict[str, float]  # rad, by joint name; joints not named stay at 0


@dataclass(frozen=True)
class Mesh:
    """Triangles of one colour, drawn from both sides."""

    triangles: np.ndarray  # (T, 3, 3) vertices, m, world
    rgba: tuple[float, float, float, float]  # in [0, 1]


@dataclass(frozen=True)
class Box:
    """An axis-aligned box (the table)."""

    centre: tuple[float, float, float]  # m, world
    half_extents: tuple[float, float, float]  # m
    rgba: tuple[float, float, float, float]  # in [0, 1]


@dataclass(frozen=True)
class SceneView:
    """Everything one picture shows."""

    arms: tuple[ArmPose, ...] = ()
    meshes: tuple[Mesh, ...] = ()
    boxes: tuple[Box, ...] = ()


def tube_triangles(segments: np.ndarray, radius: float) -> np.ndarray:
    """The sides of a square prism of half-width ``radius`` (m) around each segment
    ((S, 2, 3) ends, m; segments of zero length are left out): (8 S, 3, 3) vertices, m."""
    segments = np.asarray(segments, dtype=float).reshape(-1, 2, 3)
    axis = segments[:, 1] - segments[:, 0]
    length = np.linalg.norm(axis, axis=1)
    segments, axis = segments[length > 0], axis[length > 0] / length[length > 0, None]
    helper = np.eye(3)[np.argmin(np.abs(axis), axis=1)]  # the world axis least along the segment
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(axis, u)
    offsets = radius * np.stack([u, w, -u, -w], axis=1)  # (S, 4, 3) around the axis
    start, end = segments[:, :1] + offsets, segments[:, 1:] + offsets
    nxt = np.roll(np.arange(4), -1)
    first = np.stack([start, start[:, nxt], end[:, nxt]], axis=2)
    second = np.stack([start, end[:, nxt], end], axis=2)
    return np.concatenate([first, second], axis=1).reshape(-1, 3, 3)


def render(scene: SceneView, camera: Camera) -> np.ndarray:
    """The scene as ``camera`` sees it: (camera.height, camera.width, 3) uint8 RGB on white."""
    client = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        with tempfile.TemporaryDirectory() as directory:
            for i, arm in enumerate(scene.arms):
                _add_arm(client, arm, Path(directory) / f"arm_{i}.urdf")
        for box in scene.boxes:
            shape = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=box.half_extents, rgbaColor=box.rgba)
            client.createMultiBody(0.0, -1, shape, basePosition=box.centre)
        for mesh in scene.meshes:
            for first in range(0, len(mesh.triangles), TRIANGLES_PER_SHAPE):
                _add_triangles(client, mesh.triangles[first:first + TRIANGLES_PER_SHAPE], mesh.rgba)
        _, _, rgba, _, _ = client.getCameraImage(
            camera.width, camera.height, viewMatrix=camera.view_matrix().T.ravel().tolist(),
            projectionMatrix=camera.projection_matrix().T.ravel().tolist(), renderer=pybullet.ER_TINY_RENDERER)
    finally:
        client.disconnect()
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (camera.height, camera.width, 4))[..., :3].copy()


def _add_arm(client: BulletClient, arm: ArmPose, path: Path) -> None:
    """Load the arm's URDF (written to ``path``) at its base pose and set its joints."""
    path.write_text(arm.urdf)
    body = client.loadURDF(str(path), basePosition=list(arm.base_position),
                           baseOrientation=pybullet.getQuaternionFromEuler(list(arm.base_rpy)), useFixedBase=True)
    for joint in range(client.getNumJoints(body)):
        name = client.getJointInfo(body, joint)[1].decode()
        if name in arm.joints:
            client.resetJointState(body, joint, arm.joints[name])


def _add_triangles(client: BulletClient, triangles: np.ndarray, rgba: tuple[float, ...]) -> None:
    """One visual shape of the triangles, each with both windings (the renderer culls back faces)."""
    front = np.arange(3 * len(triangles)).reshape(-1, 3)
    indices = np.concatenate([front, front[:, ::-1]]).ravel()
    shape = client.createVisualShape(pybullet.GEOM_MESH, vertices=triangles.reshape(-1, 3).tolist(),
                                     indices=indices.tolist(), rgbaColor=list(rgba))
    client.createMultiBody(0.0, -1, shape)
