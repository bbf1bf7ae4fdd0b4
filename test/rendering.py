"""Rendering with PyBullet's TinyRenderer for the camera tests (DIRECT mode, own client)."""

from __future__ import annotations

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from arms_cell.model.camera import PinholeCamera


def render(client: BulletClient, camera: PinholeCamera, rotation: np.ndarray,
           position: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """rgb (H, W, 3) uint8, depth buffer (H, W) in [0, 1] and segmentation (H, W) (body id,
    -1 for the background) of the client's scene, seen from the optical frame's pose."""
    _, _, rgba, depth, seg = client.getCameraImage(
        camera.width, camera.height, viewMatrix=camera.view_matrix(rotation, position),
        projectionMatrix=camera.projection_matrix(), renderer=pybullet.ER_TINY_RENDERER)
    shape = (camera.height, camera.width)
    return (np.reshape(np.asarray(rgba, dtype=np.uint8), (*shape, 4))[..., :3].copy(),
            np.reshape(np.asarray(depth, dtype=np.float64), shape), np.reshape(np.asarray(seg), shape))
