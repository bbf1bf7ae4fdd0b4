"""Tetrahedral meshes of the structured muscle grids, for PyBullet's FEM soft bodies.

Each hexahedral cell of an (nx, ny, nz) grid is split into the 6 tetrahedra of its Kuhn
(Freudenthal) triangulation: for every permutation (a, b, c) of the axes, the path
v000 → +e_a → +e_b → +e_c = v111 along the cell's main diagonal. Every cell uses the same
diagonal, so neighbouring cells share their face triangles and the mesh is conforming.
Nodes keep the grid's C order, so node i of the soft body is node i of the lattice.
Linear tetrahedra represent any uniform strain exactly, which is what lets the static load
test hold on this mesh as it does on the lattice.
"""

from __future__ import annotations

from itertools import permutations
from pathlib import Path

import numpy as np

_UNIT = np.eye(3, dtype=int)


def kuhn_tetrahedra(shape: tuple[int, int, int]) -> np.ndarray:
    """(6 (nx−1)(ny−1)(nz−1), 4) node indices (C order of ``shape``) of the Kuhn tetrahedra."""
    index = np.arange(int(np.prod(shape))).reshape(shape)
    origin = np.stack(np.meshgrid(*(np.arange(n - 1) for n in shape), indexing="ij"), axis=-1).reshape(-1, 3)
    tetrahedra = []
    for axes in permutations(range(3)):
        corners = [np.zeros(3, dtype=int)]
        for axis in axes:
            corners.append(corners[-1] + _UNIT[axis])
        tetrahedra.append(np.stack([index[tuple((origin + c).T)] for c in corners], axis=1))
    return np.concatenate(tetrahedra)


def oriented(points: np.ndarray, tetrahedra: np.ndarray) -> np.ndarray:
    """The tetrahedra reordered so that each has a positive signed volume."""
    signed = signed_volumes(points, tetrahedra)
    if np.any(signed == 0.0):
        raise ValueError("degenerate tetrahedron (zero volume) in the mesh")
    flipped = tetrahedra.copy()
    negative = signed < 0.0
    flipped[negative, 2], flipped[negative, 3] = tetrahedra[negative, 3], tetrahedra[negative, 2]
    return flipped


def signed_volumes(points: np.ndarray, tetrahedra: np.ndarray) -> np.ndarray:
    """(T,) signed volumes det[x1 − x0, x2 − x0, x3 − x0] / 6, m³."""
    p = points[tetrahedra]
    return np.linalg.det(np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]], axis=-1)) / 6.0


def grid_mesh(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(points (N, 3), positively oriented tetrahedra (T, 4)) of a structured (nx, ny, nz, 3) grid."""
    points = grid.reshape(-1, 3)
    return points, oriented(points, kuhn_tetrahedra(grid.shape[:3]))


def face_triangles(tetrahedra: np.ndarray, on_face: np.ndarray) -> np.ndarray:
    """(F, 3) triangles of the tetrahedra whose three nodes all satisfy ``on_face`` (a node mask)."""
    triangles = np.concatenate([tetrahedra[:, [0, 1, 2]], tetrahedra[:, [0, 1, 3]],
                                tetrahedra[:, [0, 2, 3]], tetrahedra[:, [1, 2, 3]]])
    return np.unique(np.sort(triangles[on_face[triangles].all(axis=1)], axis=1), axis=0)


def consistent_face_loads(points: np.ndarray, triangles: np.ndarray, traction: np.ndarray) -> np.ndarray:
    """(N, 3) nodal forces (N) of a uniform ``traction`` (Pa) on linear triangles: area / 3 per vertex."""
    p = points[triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    loads = np.zeros_like(points)
    np.add.at(loads, triangles.ravel(), np.repeat(area / 3.0, 3)[:, None] * traction)
    return loads


def write_vtk(path: Path, points: np.ndarray, tetrahedra: np.ndarray) -> Path:
    """Write a legacy-ASCII VTK unstructured grid of tetrahedra (cell type 10), the format
    PyBullet's ``loadSoftBody`` reads; returns ``path``."""
    lines = ["# vtk DataFile Version 2.0", "arms_cell muscle", "ASCII", "DATASET UNSTRUCTURED_GRID",
             f"POINTS {len(points)} double"]
    lines += [f"{x:.17g} {y:.17g} {z:.17g}" for x, y, z in points]
    lines.append(f"CELLS {len(tetrahedra)} {5 * len(tetrahedra)}")
    lines += [f"4 {a} {b} {c} {d}" for a, b, c, d in tetrahedra]
    lines.append(f"CELL_TYPES {len(tetrahedra)}")
    lines += ["10"] * len(tetrahedra)
    path.write_text("\n".join(lines) + "\n")
    return path
