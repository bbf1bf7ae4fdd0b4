"""The muscles' mass-spring lattices: node grids and the calibration of E.

Geometry (world frame, m). Both muscles lie on the table (top at z_t = ``table_height``),
``height`` H high, over x ∈ [x_min, x_max]. They meet along the curved cutting surface

    y_s(x, z) = surface_y + surface_curvature (x − surface_x)² + surface_lean (z_top − z),

so the guide line seen from above (z = z_top) is a parabola, and the surface leans with depth.
Muscle A spans y ∈ [outer_y_a, y_s − gap/2], muscle B y ∈ [y_s + gap/2, outer_y_b]. Each is a
structured nx × ny × nz grid of nodes (the ``mesh`` counts), the same x and z levels in both
(the aponeurosis joins the two cutting faces node to node), ny nodes evenly spaced between the
faces of each (x, z) column.

Calibration, E -> springs. Nodes are joined by springs along the cell edges and the two
diagonals of every cell face. For a cell of edges a_x, a_y, a_z (volume V = a_x a_y a_z), and
μ = 2E/5, each cell contributes to

    each of its 4 edges along α:       k_α  = μ V (3 − a_α²/a_β² − a_α²/a_γ²) / (4 a_α²)
    each of its 4 face diagonals in αβ: k_αβ = μ V (a_α² + a_β²) / (4 a_α² a_β²)

(a spring shared by several cells sums their contributions). Under any uniform strain ε the
cell's spring energy then equals ½ V ε:C:ε with the isotropic C of Lamé constants λ = μ = 2E/5:
Young's modulus E and Poisson's ratio ν = λ / (2(λ + μ)) = 1/4. A central-force lattice obeys
the Cauchy relation λ = μ, so ν = 1/4 is fixed (it is not a parameter); for a cube of side a
every spring is k = 2Ea/5. The edge stiffness must stay positive, which bounds the cell's
elongation:

    q_α = a_α² (1/a_β² + 1/a_γ²) < 3   for every axis α of every cell

(a mesh breaking it is refused). Masses are lumped: each node gets ρ V / 8 from each of its cells.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from arms_cell.config.tissue import GeometryParams, MeshParams
from arms_cell.errors import ConfigError

SHEAR_PER_YOUNG = 0.4  # μ / E of the lattice (λ = μ, ν = 1/4)
ELONGATION_BOUND = 3.0  # q_α must stay below it (positive edge springs)
_OTHER_AXES = {0: (1, 2), 1: (0, 2), 2: (0, 1)}


# --------------------------------------------------------------------------- grid helpers


def _part(axis_lo: tuple[int, ...] = (), axis_hi: tuple[int, ...] = ()) -> tuple[slice, ...]:
    """Index of a 3D grid dropping its last node along ``axis_lo`` and its first along ``axis_hi``."""
    return tuple(slice(None, -1) if a in axis_lo else slice(1, None) if a in axis_hi else slice(None)
                 for a in range(3))


def _corner_parts(axes: tuple[int, ...]) -> list[tuple[slice, ...]]:
    """The 2^len(axes) shifted parts of a grid along ``axes`` (cell corners, edges or faces)."""
    return [_part(tuple(a for a, s in zip(axes, shift) if s == 0), tuple(a for a, s in zip(axes, shift) if s == 1))
            for shift in product((0, 1), repeat=len(axes))]


def _spread(cell_values: np.ndarray, axes: tuple[int, ...]) -> np.ndarray:
    """Sum each cell's value into the 2^len(axes) entities around it (grid one larger along axes)."""
    shape = list(cell_values.shape)
    for a in axes:
        shape[a] += 1
    out = np.zeros(shape)
    for part in _corner_parts(axes):
        out[part] += cell_values
    return out


def _cell_mean(values: np.ndarray, axes: tuple[int, ...]) -> np.ndarray:
    """Mean, over each cell, of the 2^len(axes) entities around it (inverse shape of _spread)."""
    parts = _corner_parts(axes)
    return sum(values[part] for part in parts) / len(parts)


# --------------------------------------------------------------------------- springs and masses


@dataclass(frozen=True)
class Lattice:
    """Springs of one muscle; node indices refer to ``grid.reshape(-1, 3)``."""

    node_a: np.ndarray  # (S,) int
    node_b: np.ndarray  # (S,) int
    stiffness: np.ndarray  # (S,) N/m


def cell_edges(grid: np.ndarray) -> list[np.ndarray]:
    """Mean edge lengths (a_x, a_y, a_z) of every cell of a structured (nx, ny, nz, 3) grid, m."""
    edge_length = [np.linalg.norm(grid[_part(axis_hi=(a,))] - grid[_part(axis_lo=(a,))], axis=-1) for a in range(3)]
    return [_cell_mean(edge_length[a], _OTHER_AXES[a]) for a in range(3)]


def edge_factors(cell: list[np.ndarray]) -> list[np.ndarray]:
    """k_α's factor 3 − a_α²/a_β² − a_α²/a_γ² = 3 − q_α of every cell, for α = x, y, z (> 0 in the bound)."""
    return [ELONGATION_BOUND - cell[a] ** 2 / cell[b] ** 2 - cell[a] ** 2 / cell[c] ** 2
            for a, (b, c) in _OTHER_AXES.items()]


def lumped_masses(grid: np.ndarray, density: float) -> np.ndarray:
    """(N,) node masses, kg: each node gets ρ a_x a_y a_z / 8 from each of its cells."""
    cell = cell_edges(grid)
    volume = cell[0] * cell[1] * cell[2]
    return _spread(density * volume / 8.0, (0, 1, 2)).ravel()


def build_lattice(grid: np.ndarray, young_modulus: float) -> Lattice:
    """Edge and face-diagonal springs of a structured (nx, ny, nz, 3) grid, calibrated to E (Pa, ν = 1/4).

    See the module docstring for the per-cell stiffnesses. Raises ConfigError naming
    ``tissue.mesh.nodes_<axis>`` when a cell is too long along that axis for positive edges.
    """
    index = np.arange(grid.shape[0] * grid.shape[1] * grid.shape[2]).reshape(grid.shape[:3])
    cell = cell_edges(grid)
    volume = cell[0] * cell[1] * cell[2]
    mu = SHEAR_PER_YOUNG * young_modulus
    node_a, node_b, stiffness = [], [], []
    for a, factor in enumerate(edge_factors(cell)):
        if factor.min() <= 0.0:
            worst = np.unravel_index(np.argmin(factor), factor.shape)
            dims = ", ".join(f"{cell[i][worst] * 1e3:.1f}" for i in range(3))
            raise ConfigError(f"tissue.mesh.nodes_{'xyz'[a]}", int(grid.shape[a]),
                              f"cells no longer along {'xyz'[a]} than a_{'xyz'[a]}^2 (1/a_j^2 + 1/a_k^2) < 3 "
                              f"(worst cell {dims} mm)")
        node_a.append(index[_part(axis_lo=(a,))].ravel())
        node_b.append(index[_part(axis_hi=(a,))].ravel())
        stiffness.append(_spread(mu * volume * factor / (4.0 * cell[a] ** 2), _OTHER_AXES[a]).ravel())
    for a, b in ((0, 1), (0, 2), (1, 2)):
        (c,) = {0, 1, 2} - {a, b}
        k_face = _spread(mu * volume * (cell[a] ** 2 + cell[b] ** 2) / (4.0 * cell[a] ** 2 * cell[b] ** 2), (c,))
        for lo, hi in ((_part(axis_lo=(a, b)), _part(axis_hi=(a, b))),
                       (_part(axis_lo=(b,), axis_hi=(a,)), _part(axis_lo=(a,), axis_hi=(b,)))):
            node_a.append(index[lo].ravel())
            node_b.append(index[hi].ravel())
            stiffness.append(k_face.ravel())
    return Lattice(np.concatenate(node_a), np.concatenate(node_b), np.concatenate(stiffness))


def stiffness_matrix(x: np.ndarray, node_a: np.ndarray, node_b: np.ndarray,
                     stiffness: np.ndarray) -> scipy.sparse.csr_matrix:
    """Linear stiffness K (3N × 3N, N/m) of unstressed springs at positions x: Σ k n nᵀ per pair block."""
    d = x[node_b] - x[node_a]
    n = d / np.linalg.norm(d, axis=1)[:, None]
    block = stiffness[:, None, None] * n[:, :, None] * n[:, None, :]
    dof_a = 3 * node_a[:, None] + np.arange(3)
    dof_b = 3 * node_b[:, None] + np.arange(3)
    rows, cols, vals = [], [], []
    for r, c, sign in ((dof_a, dof_a, 1.0), (dof_b, dof_b, 1.0), (dof_a, dof_b, -1.0), (dof_b, dof_a, -1.0)):
        rows.append(np.repeat(r, 3, axis=1).ravel())
        cols.append(np.tile(c, (1, 3)).ravel())
        vals.append(sign * block.ravel())
    size = 3 * x.shape[0]
    return scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                   shape=(size, size))


def static_displacement(x: np.ndarray, node_a: np.ndarray, node_b: np.ndarray, stiffness: np.ndarray,
                        load: np.ndarray, constrained: np.ndarray) -> np.ndarray:
    """Solve K u = load (N, 3) on the unconstrained DOFs (``constrained`` (N, 3) bool, u = 0 there)."""
    k = stiffness_matrix(x, node_a, node_b, stiffness)
    free = ~constrained.ravel()
    u = np.zeros(3 * x.shape[0])
    u[free] = scipy.sparse.linalg.spsolve(k[free][:, free].tocsc(), load.ravel()[free])
    return u.reshape(-1, 3)


# --------------------------------------------------------------------------- the muscles' grids


def muscle_grids(geometry: GeometryParams, mesh: MeshParams) -> tuple[np.ndarray, np.ndarray]:
    """Nominal node positions of muscles A and B, each (nodes_x, nodes_y, nodes_z, 3), m.

    Along y, index 0 of A is its outer face and index −1 its cutting face; index 0 of B is
    its cutting face and −1 its outer face. Both share the same x and z levels.
    """
    x = np.linspace(geometry.x_min, geometry.x_max, mesh.nodes_x)
    z = np.linspace(geometry.table_height, geometry.top, mesh.nodes_z)
    xx, zz = np.meshgrid(x, z, indexing="ij")
    face = geometry.surface_y_at(xx, zz)[:, None, :]
    s = np.linspace(0.0, 1.0, mesh.nodes_y)[None, :, None]
    y_a = geometry.outer_y_a + s * (face - 0.5 * geometry.gap - geometry.outer_y_a)
    y_b = face + 0.5 * geometry.gap + s * (geometry.outer_y_b - face - 0.5 * geometry.gap)
    shape = (mesh.nodes_x, mesh.nodes_y, mesh.nodes_z)
    return tuple(np.stack([np.broadcast_to(xx[:, None, :], shape), y, np.broadcast_to(zz[:, None, :], shape)],
                          axis=-1) for y in (y_a, y_b))
