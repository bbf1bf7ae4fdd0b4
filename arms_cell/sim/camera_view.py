"""Colour and depth images of the cell from the eye-in-hand camera, with PyBullet's headless
renderer (ER_TINY_RENDERER, CPU only).

PyBullet draws its own bodies (the arms, the table). The tissue is drawn for the camera as
visual-only mesh bodies rebuilt at each image from its current state, whichever backend
integrates it (both share the muscles' grid):

- each muscle's outer surface (:meth:`TissueModel.surface_triangles`), in beef red;
- the aponeurosis: every intact link as a patch of membrane from its node on A's face to its
  node on B's face, reaching halfway to the neighbouring links along x (:func:`membrane_strips`),
  lifted ``MEMBRANE_LIFT`` above the nodes so that it shows at the top surface instead of
  fighting with the muscles' faces. The valley is thus seen as real meat shows it: a light band
  at the top of the remaining links, as wide as the faces are apart.

Flat shading: every triangle gets its own three vertices with its face normal.
"""

from __future__ import annotations

import numpy as np

from arms_cell.interfaces.appearance import APONEUROSIS_RGBA, MUSCLE_RGBA
from arms_cell.model.camera import PinholeCamera
from arms_cell.sim.bullet import BulletClient, pybullet
from arms_cell.sim.tissue_model import TissueModel

#: Height of the drawn membrane above its links' nodes, m.
MEMBRANE_LIFT = 0.0005


def flat_mesh(triangles: np.ndarray) -> tuple[list[list[float]], list[int], list[list[float]]]:
    """(vertices, indices, normals) of triangles ((T, 3, 3) corners, m) for a PyBullet visual mesh:
    three vertices per triangle, each with the unit face normal (b − a) × (c − a) / |…|."""
    corners = np.asarray(triangles, dtype=float).reshape(-1, 3, 3)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, lengths, out=np.zeros_like(normals), where=lengths > 0.0)
    vertices = corners.reshape(-1, 3)
    return vertices.tolist(), list(range(len(vertices))), np.repeat(normals, 3, axis=0).tolist()


def membrane_strips(link_ends: np.ndarray, intact: np.ndarray, lift: float = MEMBRANE_LIFT) -> np.ndarray:
    """(2 L_intact, 3, 3) triangles of the membrane of the intact links: link (i, k) of the grid
    ((columns, levels, 2, 3) ends a on A's face, b on B's, m; ``intact`` (columns, levels)) is
    the quad between its nodes reaching halfway to its neighbours in x along both faces (to its
    own nodes at the muscles' ends), lifted by ``lift`` along z, wound so that its normal points
    up when b lies on the +y side of a. The intact links of a level thus join into one band."""
    ends = np.asarray(link_ends, dtype=float) + np.array([0.0, 0.0, lift])
    halfway = 0.5 * (ends[1:] + ends[:-1])  # (columns - 1, levels, 2, 3)
    before = np.concatenate([ends[:1], halfway])  # each link's edge towards -x
    after = np.concatenate([halfway, ends[-1:]])  # and towards +x
    keep = np.asarray(intact, dtype=bool)
    a0, b0 = before[keep][:, 0], before[keep][:, 1]
    a1, b1 = after[keep][:, 0], after[keep][:, 1]
    return np.concatenate([np.stack([a0, a1, b1], axis=1), np.stack([a0, b1, b0], axis=1)])


class CameraView:
    """Renders colour and depth images of the scene in ``client`` from an optical-frame pose."""

    def __init__(self, client: BulletClient, camera: PinholeCamera, tissue: TissueModel) -> None:
        self.client = client
        self.camera = camera
        self.tissue = tissue
        self._grid = (*tissue.link_grid_shape, 2, 3)
        self._surfaces = {muscle: tissue.surface_triangles(muscle) for muscle in ("A", "B")}
        self._projection = camera.projection_matrix()
        self._bodies: list[int] = []

    def _show_tissue(self) -> None:
        """Replace the tissue's mesh bodies by ones of its current state."""
        for body in self._bodies:
            self.client.removeBody(body)
        x = self.tissue.positions
        meshes = [(x[triangles], MUSCLE_RGBA) for triangles in self._surfaces.values()]
        intact = self.tissue.intact
        if intact.any():
            meshes.append((membrane_strips(self.tissue.link_endpoints().reshape(self._grid),
                                           intact.reshape(self._grid[:2])), APONEUROSIS_RGBA))
        self._bodies = []
        for triangles, colour in meshes:
            vertices, indices, normals = flat_mesh(triangles)
            shape = self.client.createVisualShape(pybullet.GEOM_MESH, vertices=vertices, indices=indices,
                                                  normals=normals, rgbaColor=list(colour))
            self._bodies.append(self.client.createMultiBody(baseMass=0.0, baseVisualShapeIndex=shape))

    def render(self, rotation: np.ndarray, position: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rgb (H, W, 3) uint8, depth (H, W) float32 m along the optical axis, NaN where nothing
        is seen) from the optical frame at (rotation, position) in the world (REP 103)."""
        self._show_tissue()
        camera = self.camera
        _, _, rgba, depth_buffer, _ = self.client.getCameraImage(
            camera.width, camera.height, viewMatrix=camera.view_matrix(rotation, position),
            projectionMatrix=self._projection, renderer=pybullet.ER_TINY_RENDERER,
            flags=pybullet.ER_NO_SEGMENTATION_MASK)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)[:, :, :3]
        depth = camera.metric_depth(np.asarray(depth_buffer, dtype=float).reshape(camera.height, camera.width))
        return np.ascontiguousarray(rgb), depth
