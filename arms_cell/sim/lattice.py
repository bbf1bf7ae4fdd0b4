"""The muscles' mass-spring lattices: node grids, the mesh resolution, and the calibration of E.

Geometry (world frame, m). Both muscles lie on the table (top at z_t = ``table_height``),
``height`` H high, over x ∈ [x_min, x_max]. They meet along the curved cutting surface

    y_s(x, z) = surface_y + surface_curvature (x − surface_x)² + surface_lean (z_top − z),

so the guide line seen from above (z = z_top) is a parabola, and the surface leans with depth.
Muscle A spans y ∈ [outer_y_a, y_s − gap/2], muscle B y ∈ [y_s + gap/2, outer_y_b]. Each is a
structured n_x × n_y × n_z grid of nodes: the same x and z levels in both (the aponeurosis
joins the two cutting faces node to node), n_y nodes evenly spaced between the faces of each
(x, z) column.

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

    q_α = a_α² (1/a_β² + 1/a_γ²) < 3   for every axis α of every cell.

Masses are lumped: each node gets ρ V / 8 from each of its cells.

Mesh resolution (:func:`resolve_mesh`). A node count given as 0 is chosen from the geometry
and the target ``spacing`` s: n = max(2, round(L / s) + 1), with L = x_max − x_min along x,
L = H along z and, along y, L = the muscle's mean width over x and z (each muscle gets its
own n_y; the mean of y_s over the x range is surface_y + c [(x_max − x_s)³ − (x_min − x_s)³]
/ (3 (x_max − x_min)) + lean H/2). At the default geometry and s = 20 mm this is 16 × 6 × 5
for both muscles. While a cell still breaks the bound, the count along its most elongated
axis α (max q_α ≥ 3) is raised by one (n_y of that muscle only), up to twice the first
choice's intervals. Each muscle has its own n_y because a curved surface makes the thick end
of one muscle and the thin end of the other too different for one n_y: at curvature 1.2 no
n_x × n_y × n_z shared by both keeps the bound (none up to 60 × 16 × 16; 16 × 6 × 5 comes
closest, q_x = 3.007), and the rule gives 17 × (7, 6) × 5. Counts given explicitly are used
as given; the lattice refuses those that break the bound, naming the counts that would work.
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
MUSCLES = ("A", "B")
AXES = "xyz"
_OTHER_AXES = {0: (1, 2), 1: (0, 2), 2: (0, 1)}
_COUNT_AXES = (0, 1, 1, 2)  # the axis of each count searched: n_x, n_y of A, n_y of B, n_z
_MAX_COUNTS = {spec.name: int(spec.high) for spec in MeshParams.specs("") if spec.name.startswith("nodes_")}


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


def boundary_triangles(index: np.ndarray) -> np.ndarray:
    """(T, 3) node indices of the triangles of a structured grid's six faces.

    ``index`` (nx, ny, nz) holds the node numbers of a grid whose positions increase with each
    index. Every quad (i, j), (i+1, j), (i+1, j+1), (i, j+1) of a face in its axes (b, c) is
    split into two triangles, wound so that their normals point out of the grid: the winding
    (b, c) has normal e_b × e_c = +e_a when (a, b, c) is cyclic, so it is reversed on the faces
    where that is inward. For (nx, ny, nz) nodes there are 4 [(nx−1)(ny−1) + (nx−1)(nz−1) +
    (ny−1)(nz−1)] triangles.
    """
    triangles = []
    for axis, (b, c) in _OTHER_AXES.items():
        cyclic = (axis, b, c) in ((0, 1, 2), (1, 2, 0), (2, 0, 1))
        for end, side in ((0, -1), (-1, +1)):
            face = np.take(index, end, axis=axis)  # (n_b, n_c), b < c
            q00, q10, q11, q01 = face[:-1, :-1], face[1:, :-1], face[1:, 1:], face[:-1, 1:]
            pair = np.concatenate([np.stack([q00, q10, q11], axis=-1).reshape(-1, 3),
                                   np.stack([q00, q11, q01], axis=-1).reshape(-1, 3)])
            triangles.append(pair if (side > 0) == cyclic else pair[:, [0, 2, 1]])
    return np.concatenate(triangles)


def build_lattice(grid: np.ndarray, young_modulus: float) -> Lattice:
    """Edge and face-diagonal springs of a structured (nx, ny, nz, 3) grid, calibrated to E (Pa, ν = 1/4).

    See the module docstring for the per-cell stiffnesses. Raises ValueError when a cell
    breaks the elongation bound q_α < 3 (:func:`resolve_mesh` chooses meshes that keep it).
    """
    index = np.arange(grid.shape[0] * grid.shape[1] * grid.shape[2]).reshape(grid.shape[:3])
    cell = cell_edges(grid)
    volume = cell[0] * cell[1] * cell[2]
    mu = SHEAR_PER_YOUNG * young_modulus
    node_a, node_b, stiffness = [], [], []
    for a, factor in enumerate(edge_factors(cell)):
        if factor.min() <= 0.0:
            raise ValueError(f"cells too long along {AXES[a]} for positive edge springs: max q_{AXES[a]} = "
                             f"{ELONGATION_BOUND - factor.min():.3g} >= 3")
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


@dataclass(frozen=True)
class LatticeMesh:
    """The node counts in use: muscle A has nodes_x × nodes_y[0] × nodes_z nodes, B nodes_y[1]."""

    nodes_x: int
    nodes_y: tuple[int, int]  # muscle A, muscle B
    nodes_z: int

    def shape(self, muscle: int) -> tuple[int, int, int]:
        """(nx, ny, nz) of muscle 0 (A) or 1 (B)."""
        return self.nodes_x, self.nodes_y[muscle], self.nodes_z

    def __str__(self) -> str:
        """"16 × 6 × 5", or "17 × (7, 6) × 5" when the muscles have their own n_y."""
        ny_a, ny_b = self.nodes_y
        return f"{self.nodes_x} × {ny_a if ny_a == ny_b else (ny_a, ny_b)} × {self.nodes_z}"


def muscle_grids(geometry: GeometryParams, mesh: LatticeMesh) -> tuple[np.ndarray, np.ndarray]:
    """Nominal node positions of muscles A and B, each (nodes_x, nodes_y, nodes_z, 3), m.

    Along y, index 0 of A is its outer face and index −1 its cutting face; index 0 of B is
    its cutting face and −1 its outer face. Both share the same x and z levels.
    """
    x = np.linspace(geometry.x_min, geometry.x_max, mesh.nodes_x)
    z = np.linspace(geometry.table_height, geometry.top, mesh.nodes_z)
    xx, zz = np.meshgrid(x, z, indexing="ij")
    face = geometry.surface_y_at(xx, zz)[:, None, :]
    s_a, s_b = (np.linspace(0.0, 1.0, n)[None, :, None] for n in mesh.nodes_y)
    y_a = geometry.outer_y_a + s_a * (face - 0.5 * geometry.gap - geometry.outer_y_a)
    y_b = face + 0.5 * geometry.gap + s_b * (geometry.outer_y_b - face - 0.5 * geometry.gap)
    return tuple(np.stack([np.broadcast_to(xx[:, None, :], y.shape), y, np.broadcast_to(zz[:, None, :], y.shape)],
                          axis=-1) for y in (y_a, y_b))


def mean_widths(geometry: GeometryParams) -> tuple[float, float]:
    """Mean y extent of muscles A and B over x and z (m), from the mean of y_s (module docstring)."""
    g = geometry
    length = g.x_max - g.x_min
    mean_square = ((g.x_max - g.surface_x) ** 3 - (g.x_min - g.surface_x) ** 3) / (3.0 * length)
    mean_face = g.surface_y + g.surface_curvature * mean_square + 0.5 * g.surface_lean * g.height
    return mean_face - 0.5 * g.gap - g.outer_y_a, g.outer_y_b - mean_face - 0.5 * g.gap


def worst_elongations(geometry: GeometryParams, mesh: LatticeMesh) -> np.ndarray:
    """(2, 3) max over the cells of q_α, per muscle (A, B) and axis (x, y, z)."""
    return np.array([[ELONGATION_BOUND - factor.min() for factor in edge_factors(cell_edges(grid))]
                     for grid in muscle_grids(geometry, mesh)])


def resolve_mesh(geometry: GeometryParams, mesh: MeshParams, check_springs: bool = True) -> LatticeMesh:
    """The node counts to use: those given, and those given as 0 chosen by the module docstring's rule.

    With ``check_springs`` (the lattice backend) a mesh whose cells break the elongation bound
    is refused: ConfigError naming ``tissue.mesh.nodes_<axis>``, saying for counts given
    explicitly which counts would work. PyBullet's tetrahedra need no bound: without
    ``check_springs`` explicit counts are taken as given.
    """
    candidate, q = _search(geometry, mesh)
    muscle, axis = np.unravel_index(np.argmax(q), q.shape)
    if q[muscle, axis] < ELONGATION_BOUND or not check_springs:
        return candidate
    name = f"nodes_{AXES[axis]}"
    value = getattr(mesh, name)
    b, c = (AXES[other] for other in _OTHER_AXES[axis])
    found = (f"cells no longer along {AXES[axis]} than a_{AXES[axis]}^2 (1/a_{b}^2 + 1/a_{c}^2) < 3 "
             f"(it reaches {q[muscle, axis]:.3g} in muscle {MUSCLES[muscle]} at {candidate})")
    if value == 0:
        raise ConfigError(f"tissue.mesh.{name}", value,
                          f"{found}: no mesh up to twice as fine as spacing {mesh.spacing:g} m keeps the bound "
                          "for this geometry; give the counts or another spacing")
    raise ConfigError(f"tissue.mesh.{name}", value, f"{found}; for this geometry: {_working_counts(geometry, mesh)}")


def _search(geometry: GeometryParams, mesh: MeshParams) -> tuple[LatticeMesh, np.ndarray]:
    """The counts of the rule (module docstring), and the (2, 3) worst q_α where the search stopped."""
    first = _counts_from_spacing(geometry, mesh.spacing)
    auto = [mesh.nodes_x == 0, mesh.nodes_y == 0, mesh.nodes_y == 0, mesh.nodes_z == 0]
    given = [mesh.nodes_x, mesh.nodes_y, mesh.nodes_y, mesh.nodes_z]
    counts = [n if chosen else value for n, chosen, value in zip(first, auto, given)]
    limits = [min(2 * n - 1, _MAX_COUNTS[f"nodes_{AXES[axis]}"]) for n, axis in zip(first, _COUNT_AXES)]
    while True:
        candidate = LatticeMesh(counts[0], (counts[1], counts[2]), counts[3])
        q = worst_elongations(geometry, candidate)
        muscle, axis = np.unravel_index(np.argmax(q), q.shape)
        slot = (0, 1 + muscle, 3)[axis]  # the count along that axis (n_y of that muscle)
        if q[muscle, axis] < ELONGATION_BOUND or not auto[slot] or counts[slot] >= limits[slot]:
            return candidate, q
        counts[slot] += 1


def _counts_from_spacing(geometry: GeometryParams, spacing: float) -> list[int]:
    """[n_x, n_y of A, n_y of B, n_z] = max(2, round(L / spacing) + 1) (module docstring)."""
    lengths = [geometry.x_max - geometry.x_min, *mean_widths(geometry), geometry.height]
    counts = [max(2, round(length / spacing) + 1) for length in lengths]
    for n, length, axis in zip(counts, lengths, _COUNT_AXES):
        most = _MAX_COUNTS[f"nodes_{AXES[axis]}"]
        if n > most:
            raise ConfigError("tissue.mesh.spacing", spacing, f"> {length / (most - 0.5):.3g} m for this "
                              f"geometry (at most {most} nodes along {AXES[axis]})")
    return counts


def _working_counts(geometry: GeometryParams, mesh: MeshParams) -> str:
    """The single changes of an explicit count (up to 3 times it) that keep the bound, and the all-0 choice."""
    counts = {"nodes_x": mesh.nodes_x, "nodes_y": mesh.nodes_y, "nodes_z": mesh.nodes_z}
    options = []
    for name, value in counts.items():
        if value == 0:
            continue
        working = [n for n in range(2, min(_MAX_COUNTS[name], 3 * value) + 1)
                   if _keeps_bound(geometry, MeshParams(**{**counts, name: n}, spacing=mesh.spacing))]
        if working:
            held = ", ".join(f"{other} = {n}" for other, n in counts.items() if other != name and n)
            options.append(f"{name} {_ranges(working)}" + (f" at {held}" if held else ""))
    text = "; or ".join(options)
    chosen, q = _search(geometry, MeshParams(0, 0, 0, mesh.spacing))
    if q.max() < ELONGATION_BOUND:
        own = ", each muscle its own nodes_y" if chosen.nodes_y[0] != chosen.nodes_y[1] else ""
        automatic = f"all three 0 (chosen from the geometry{own}: {chosen})"
        return f"{text}; or {automatic}" if options else f"no one count changed alone works, but {automatic} do"
    return text or "no mesh near these counts"


def _keeps_bound(geometry: GeometryParams, mesh: MeshParams) -> bool:
    return bool(_search(geometry, mesh)[1].max() < ELONGATION_BOUND)


def _ranges(values: list[int]) -> str:
    """[4, 5, 6, 9] -> "4 to 6 or 9"."""
    runs: list[list[int]] = []
    for v in values:
        if runs and v == runs[-1][-1] + 1:
            runs[-1].append(v)
        else:
            runs.append([v])
    return " or ".join(f"{run[0]} to {run[-1]}" if len(run) > 1 else f"{run[0]}" for run in runs)
