"""Pinhole model of the eye-in-hand camera, matched to PyBullet's TinyRenderer (ER_TINY_RENDERER).

Frames: the camera's pose is that of its OPTICAL frame in the world (REP 103: z forward, x right,
y down), given as ``rotation`` R (3, 3), whose columns are the optical axes in world coordinates,
and ``position`` p (3,) (m). A world point P has optical coordinates q = Rᵀ (P − p).

Pixels: ROS / OpenCV convention, u the column (rightwards), v the row (downwards), the centre of
pixel (u, v) at integer coordinates. The projection of q (q_z > 0) is

    u = c_x + f_x q_x / q_z,    v = c_y + f_y q_y / q_z,    f_x = f_y = (H / 2) / tan(fov_y / 2).

Where TinyRenderer puts the optical axis (measured on rendered images, see test_pinhole.py): it
rasterises at integer viewport coordinates, x_vp = W/2 (1 + ndc_x), y_vp = H/2 (1 + ndc_y) (y_vp
upwards, no half-pixel offset), and returns rows top to bottom, row = H − 1 − y_vp. With the
symmetric frustum of :meth:`PinholeCamera.projection_matrix` (the same as pybullet's
computeProjectionMatrixFOV) the principal point is therefore c_x = W/2, c_y = H/2 − 1; in general
c_x = W/2 (1 − P[0,2]), c_y = H/2 (1 + P[1,2]) − 1 for the frustum's off-centre terms P[0,2], P[1,2].

Depth: the depth buffer d ∈ [0, 1] is OpenGL's, d = (ndc_z + 1)/2 with
ndc_z = (f + n)/(f − n) − 2 f n / ((f − n) z), so z = f n / (f − d (f − n)) along the optical
axis (n, f the near and far planes, m); d = 1 is the far plane, where nothing was hit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arms_cell.config.camera import CameraParams

#: OpenGL camera axes (x right, y up, z backwards) in the optical frame (x right, y down, z forwards).
_OPTICAL_TO_GL = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class PinholeCamera:
    """A distortion-free pinhole camera of square pixels.

    Attributes:
        width, height: image size W, H (pixels).
        fov_y: vertical field of view (deg).
        near, far: clipping distances n < f of the rendering (m).
    """

    width: int
    height: int
    fov_y: float
    near: float
    far: float

    @classmethod
    def from_params(cls, params: CameraParams) -> PinholeCamera:
        """The camera of the cell's ``camera`` parameters (width, height, fov_y, near, far)."""
        return cls(int(params.width), int(params.height), float(params.fov_y), float(params.near), float(params.far))

    @property
    def fy(self) -> float:
        """Vertical focal length (pixels): (H / 2) / tan(fov_y / 2)."""
        return self.height / 2.0 / math.tan(math.radians(self.fov_y) / 2.0)

    @property
    def fx(self) -> float:
        """Horizontal focal length (pixels): fy (square pixels)."""
        return self.fy

    @property
    def cx(self) -> float:
        """Principal point's column (pixels): W / 2 under TinyRenderer (module docstring)."""
        return self.width / 2.0

    @property
    def cy(self) -> float:
        """Principal point's row (pixels): H / 2 − 1 under TinyRenderer (module docstring)."""
        return self.height / 2.0 - 1.0

    @property
    def K(self) -> NDArray[np.float64]:
        """Intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (CameraInfo.k)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def P(self) -> NDArray[np.float64]:
        """Projection matrix [K | 0] of a monocular camera (CameraInfo.p)."""
        return np.hstack([self.K, np.zeros((3, 1))])

    def projection_matrix(self) -> list[float]:
        """The OpenGL projection (16 floats, column-major) for getCameraImage(projectionMatrix=...).

        [[2fx/W, 0, 1 − 2cx/W, 0], [0, 2fy/H, 2(cy + 1)/H − 1, 0],
         [0, 0, −(f + n)/(f − n), −2fn/(f − n)], [0, 0, −1, 0]]: the inverse of the principal
        point's relation in the module docstring, so that the rendered image has K's intrinsics.
        """
        w, h, n, f = self.width, self.height, self.near, self.far
        matrix = np.array([
            [2.0 * self.fx / w, 0.0, 1.0 - 2.0 * self.cx / w, 0.0],
            [0.0, 2.0 * self.fy / h, 2.0 * (self.cy + 1.0) / h - 1.0, 0.0],
            [0.0, 0.0, -(f + n) / (f - n), -2.0 * f * n / (f - n)],
            [0.0, 0.0, -1.0, 0.0],
        ])
        return matrix.T.ravel().tolist()

    def view_matrix(self, rotation: ArrayLike, position: ArrayLike) -> list[float]:
        """The OpenGL view matrix (16 floats, column-major) for getCameraImage(viewMatrix=...).

        With G = diag(1, −1, −1) (optical to OpenGL camera axes): [[G Rᵀ, −G Rᵀ p], [0, 1]],
        for the optical frame's pose (R, p) in the world.
        """
        to_camera = _OPTICAL_TO_GL @ np.asarray(rotation, dtype=float).T
        view = np.eye(4)
        view[:3, :3] = to_camera
        view[:3, 3] = -to_camera @ np.asarray(position, dtype=float)
        return view.T.ravel().tolist()

    def metric_depth(self, depth_buffer: ArrayLike) -> NDArray[np.float32]:
        """Depth along the optical z axis (m), (H, W) float32, from PyBullet's depth buffer (H, W)
        in [0, 1]: z = f n / (f − d (f − n)); NaN where d ≥ 1 (the far plane: nothing hit)."""
        d = np.asarray(depth_buffer, dtype=np.float64)
        n, f = self.near, self.far
        with np.errstate(divide="ignore"):
            z = f * n / (f - d * (f - n))
        return np.where(d < 1.0, z, np.nan).astype(np.float32)

    def back_project(self, u: ArrayLike, v: ArrayLike, depth: ArrayLike, rotation: ArrayLike,
                     position: ArrayLike) -> NDArray[np.float64]:
        """World points (N, 3) (m) of pixels (u column, v row; centres at integers) at optical
        depths z (m): q = ((u − cx) z / fx, (v − cy) z / fy, z), P = R q + p."""
        z = np.asarray(depth, dtype=float).ravel()
        x = (np.asarray(u, dtype=float).ravel() - self.cx) * z / self.fx
        y = (np.asarray(v, dtype=float).ravel() - self.cy) * z / self.fy
        optical = np.column_stack([x, y, z])
        return optical @ np.asarray(rotation, dtype=float).T + np.asarray(position, dtype=float)

    def project(self, points: ArrayLike, rotation: ArrayLike,
                position: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Pixels (N, 2) [u, v] and optical depths (N,) (m) of world points (N, 3) (m):
        q = Rᵀ (P − p), u = cx + fx q_x / q_z, v = cy + fy q_y / q_z, depth q_z."""
        world = np.asarray(points, dtype=float).reshape(-1, 3)
        optical = (world - np.asarray(position, dtype=float)) @ np.asarray(rotation, dtype=float)
        z = optical[:, 2]
        uv = np.column_stack([self.cx + self.fx * optical[:, 0] / z, self.cy + self.fy * optical[:, 1] / z])
        return uv, z

    def camera_info_arrays(self) -> dict[str, object]:
        """The fields of a sensor_msgs/CameraInfo: width, height, distortion_model ("plumb_bob"),
        d (5 zeros), k (9, row-major K), r (9, identity), p (12, row-major P)."""
        return {
            "width": self.width,
            "height": self.height,
            "distortion_model": "plumb_bob",
            "d": [0.0] * 5,
            "k": self.K.ravel().tolist(),
            "r": np.eye(3).ravel().tolist(),
            "p": self.P.ravel().tolist(),
        }
