"""Pictures of the cell: PyBullet's software renderer (DIRECT mode, ER_TINY_RENDERER: no
display, no GPU, nothing simulated) looking at rods, balls, boxes and meshes of triangles.

Conventions: world frame, metres, radians. An image is (rows, columns, 3) uint8 RGB, row 0 at
the top; a pixel coordinate is (column, row) from the image's top-left corner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from arms_cell.sim.bullet import BulletClient, pybullet

#: A mesh is split into shapes of at most this many triangles: six vertices each (both
#: windings), below PyBullet's limit of vertices in one mesh shape.
TRIANGLES_PER_SHAPE = 20_000
#: The light: its direction (towards it, world) mostly from above, soft (much ambient light).
LIGHT = {"lightDirection": [-0.4, -0.6, 1.0], "lightAmbientCoeff": 0.55, "lightDiffuseCoeff": 0.5,
         "lightSpecularCoeff": 0.05, "shadow": 0}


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
class Mesh:
    """Triangles of one colour, drawn from both sides."""

    triangles: np.ndarray  # (T, 3, 3) vertices, m, world
    rgba: tuple[float, float, float, float]  # in [0, 1]


@dataclass(frozen=True)
class Rods:
    """Round rods (cylinders) of one radius and colour between the ends of each segment."""

    segments: np.ndarray  # (S, 2, 3) ends, m, world; segments of zero length are left out
    radius: float  # m
    rgba: tuple[float, float, float, float]  # in [0, 1]


@dataclass(frozen=True)
class Balls:
    """Spheres of one radius and colour."""

    centres: np.ndarray  # (N, 3), m, world
    radius: float  # m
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

    meshes: tuple[Mesh, ...] = ()
    rods: tuple[Rods, ...] = ()
    balls: tuple[Balls, ...] = ()
    boxes: tuple[Box, ...] = ()


def combined(*views: SceneView) -> SceneView:
    """One scene of everything the ``views`` show."""
    return SceneView(*(tuple(item for view in views for item in getattr(view, kind))
                       for kind in ("meshes", "rods", "balls", "boxes")))


def tube_triangles(segments: np.ndarray, radius: float) -> np.ndarray:
    """The sides of a square prism of half-width ``radius`` (m) around each segment
    ((S, 2, 3) ends, m; segments of zero length are left out): (8 S, 3, 3) vertices, m."""
    segments = np.asarray(segments, dtype=float).reshape(-1, 2, 3)
    axis = segments[:, 1] - segments[:, 0]
    length = np.linalg.norm(axis, axis=1)
    segments, axis = segments[length > 0], axis[length > 0] / length[length > 0, None]
    u, w = _normals(axis)
    offsets = radius * np.stack([u, w, -u, -w], axis=1)  # (S, 4, 3) around the axis
    start, end = segments[:, :1] + offsets, segments[:, 1:] + offsets
    nxt = np.roll(np.arange(4), -1)
    first = np.stack([start, start[:, nxt], end[:, nxt]], axis=2)
    second = np.stack([start, end[:, nxt], end], axis=2)
    return np.concatenate([first, second], axis=1).reshape(-1, 3, 3)


def slab_triangles(outline: np.ndarray, thickness: float) -> np.ndarray:
    """A flat plate of ``thickness`` (m) whose mid-plane is the planar convex polygon
    ``outline`` ((P, 3) corners in order, m): its two faces and its rim, (4 P - 4, 3, 3) vertices, m."""
    outline = np.asarray(outline, dtype=float)
    normal = np.cross(outline[1] - outline[0], outline[2] - outline[0])
    offset = thickness / 2.0 * normal / np.linalg.norm(normal)
    fan = np.arange(1, len(outline) - 1)
    faces = [np.stack([np.broadcast_to(side[0], (len(fan), 3)), side[fan], side[fan + 1]], axis=1)
             for side in (outline + offset, outline - offset)]
    nxt = np.roll(np.arange(len(outline)), -1)
    top, bottom = outline + offset, outline - offset
    rim = [np.stack([top, bottom, bottom[nxt]], axis=1), np.stack([top, bottom[nxt], top[nxt]], axis=1)]
    return np.concatenate([*faces, *rim])


def render(scene: SceneView, camera: Camera) -> np.ndarray:
    """The scene as ``camera`` sees it: (camera.height, camera.width, 3) uint8 RGB on white."""
    client = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        for box in scene.boxes:
            _add_shape(client, client.createVisualShape(pybullet.GEOM_BOX, halfExtents=box.half_extents,
                                                        rgbaColor=box.rgba), box.centre)
        for rods in scene.rods:
            _add_rods(client, rods)
        for balls in scene.balls:
            shape = client.createVisualShape(pybullet.GEOM_SPHERE, radius=balls.radius, rgbaColor=balls.rgba)
            for centre in np.asarray(balls.centres, dtype=float).reshape(-1, 3):
                _add_shape(client, shape, centre)
        for mesh in scene.meshes:
            for first in range(0, len(mesh.triangles), TRIANGLES_PER_SHAPE):
                _add_triangles(client, mesh.triangles[first:first + TRIANGLES_PER_SHAPE], mesh.rgba)
        _, _, rgba, _, _ = client.getCameraImage(
            camera.width, camera.height, viewMatrix=camera.view_matrix().T.ravel().tolist(),
            projectionMatrix=camera.projection_matrix().T.ravel().tolist(), renderer=pybullet.ER_TINY_RENDERER,
            **LIGHT)
    finally:
        client.disconnect()
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (camera.height, camera.width, 4))[..., :3].copy()


def _normals(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors square to each unit ``axis`` (S, 3) and to each other, (S, 3) each."""
    helper = np.eye(3)[np.argmin(np.abs(axis), axis=1)]  # the world axis least along the segment
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return u, np.cross(axis, u)


def _add_shape(client: BulletClient, shape: int, position: np.ndarray | tuple[float, ...],
               orientation: tuple[float, ...] = (0.0, 0.0, 0.0, 1.0)) -> None:
    """A body of the visual shape at the pose (nothing simulated: no mass, no collision shape)."""
    client.createMultiBody(0.0, -1, shape, basePosition=list(position), baseOrientation=list(orientation))


def _add_rods(client: BulletClient, rods: Rods) -> None:
    """A cylinder (PyBullet's are along their z) along each segment of non-zero length."""
    for start, end in np.asarray(rods.segments, dtype=float).reshape(-1, 2, 3):
        axis = end - start
        length = float(np.linalg.norm(axis))
        if length == 0.0:
            continue
        z = axis / length
        x, y = (v[0] for v in _normals(z[None]))
        orientation = pin.Quaternion(np.column_stack([x, y, z])).coeffs()  # x, y, z, w
        shape = client.createVisualShape(pybullet.GEOM_CYLINDER, radius=rods.radius, length=length,
                                         rgbaColor=rods.rgba)
        _add_shape(client, shape, (start + end) / 2.0, orientation)


def _add_triangles(client: BulletClient, triangles: np.ndarray, rgba: tuple[float, ...]) -> None:
    """One visual shape of the triangles, each twice: with both windings (the renderer culls back
    faces), each with its face's normal on that side (flat shading)."""
    triangles = np.asarray(triangles, dtype=float)
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    vertices = np.concatenate([triangles, triangles[:, ::-1]]).reshape(-1, 3)
    shape = client.createVisualShape(pybullet.GEOM_MESH, vertices=vertices.tolist(),
                                     indices=list(range(len(vertices))),
                                     normals=np.repeat(np.concatenate([normals, -normals]), 3, axis=0).tolist(),
                                     rgbaColor=list(rgba))
    client.createMultiBody(0.0, -1, shape)
