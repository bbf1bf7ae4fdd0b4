"""The deformable object: two muscles joined by the aponeurosis (§II-B), as a mass-spring lattice.

:class:`TissueModel` is what every backend shares (nodes, links, grip, knife, read-outs);
:class:`Tissue` is the default backend described here, and
:mod:`arms_cell.sim.bullet_tissue` the PyBullet soft-body one (``tissue.backend``).

Geometry (world frame, m). Both muscles lie on the table (top at z_t = ``table_height``),
``height`` high, over x ∈ [x_min, x_max]. They meet along the curved cutting surface

    y_s(x, z) = surface_y + surface_curvature (x − surface_x)² + surface_lean (z_top − z),

so the guide line seen from above (z = z_top) is a parabola, and the surface leans with depth.
Muscle A spans y ∈ [outer_y_a, y_s − gap/2] and is fixed at its outer face; muscle B spans
y ∈ [y_s + gap/2, outer_y_b], is free and slides on the table with Coulomb friction.

Each muscle is a structured nx × ny × nz grid of nodes (y spacing uniform between the faces)
joined by springs along the cell edges and the two diagonals of every cell face; the
aponeurosis links join node (i, k) of A's cutting face to node (i, k) of B's.

Calibration, E -> springs. For a cell of edges a_x, a_y, a_z (volume V = a_x a_y a_z), and
μ = 2E/5, each cell contributes to

    each of its 4 edges along α:       k_α  = μ V (3 − a_α²/a_β² − a_α²/a_γ²) / (4 a_α²)
    each of its 4 face diagonals in αβ: k_αβ = μ V (a_α² + a_β²) / (4 a_α² a_β²)

(a spring shared by several cells sums their contributions). Under any uniform strain ε the
cell's spring energy then equals ½ V ε:C:ε with the isotropic C of Lamé constants λ = μ = 2E/5:
Young's modulus E and Poisson's ratio ν = λ / (2(λ + μ)) = 1/4. A central-force lattice obeys
the Cauchy relation λ = μ, so ν = 1/4 is fixed (it is not a parameter); for a cube of side a
every spring is k = 2Ea/5. The edge stiffness must stay positive, which bounds the cell's
elongation: a_α² (1/a_β² + 1/a_γ²) < 3 for every α (a mesh breaking it is rejected). Masses
are lumped: each node gets ρ V / 8 from each of its cells.

Gravity preload (``material.gravity_preload``): the nominal geometry is made an exact
equilibrium under gravity by shortening each muscle spring's rest length by its linear
elongation n·(u_b − u_a), u solving K u = f_gravity (table rollers under the bottom nodes,
A's outer face clamped). Without it the nominal geometry is stress-free and sags about
ρ g H² / (2E) (0.66 mm at the defaults) when released.

Damping: c = β k on every spring (``stiffness_damping`` β, s) and a drag −α m v on every node
(``mass_damping`` α, 1/s). Stability of the explicit step h (semi-implicit Euler) requires
h² ω² + 2 h γ < 4 (the scalar oscillator's exact bound, with c h/m < 2 as its damping part);
ω² and γ are bounded by Gershgorin, ω² ≤ 2 max_i Σk_i/m_i and γ ≤ α + 2 max_i Σc_i/m_i over
every spring, link and coupling at node i, and the construction refuses a substep that
breaks the bound.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, fields
from itertools import product
from typing import Any, ClassVar

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from arms_cell.errors import ArmsCellError, ConfigError
from arms_cell.config.tissue import GeometryParams, MeshParams, TissueParams
from arms_cell.sim import _kernels
from arms_cell.sim.cutting import BreakEvent, CutEvent, MuscleDamageDetector, links_cut_along

PREFIX = "tissue"
SHEAR_PER_YOUNG = 0.4  # μ / E of the lattice (λ = μ, ν = 1/4)

class TissueDivergedError(ArmsCellError, FloatingPointError):
    """The explicit integration produced non-finite values."""


# --------------------------------------------------------------------------- lattice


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


@dataclass(frozen=True)
class Lattice:
    """Springs and lumped masses of one muscle; node indices refer to ``grid.reshape(-1, 3)``."""

    node_a: np.ndarray  # (S,) int
    node_b: np.ndarray  # (S,) int
    stiffness: np.ndarray  # (S,) N/m
    node_mass: np.ndarray  # (N,) kg


_OTHER_AXES = {0: (1, 2), 1: (0, 2), 2: (0, 1)}


def cell_edges(grid: np.ndarray) -> list[np.ndarray]:
    """Mean edge lengths (a_x, a_y, a_z) of every cell of a structured (nx, ny, nz, 3) grid, m."""
    edge_length = [np.linalg.norm(grid[_part(axis_hi=(a,))] - grid[_part(axis_lo=(a,))], axis=-1) for a in range(3)]
    return [_cell_mean(edge_length[a], _OTHER_AXES[a]) for a in range(3)]


def lumped_masses(grid: np.ndarray, density: float) -> np.ndarray:
    """(N,) node masses, kg: each node gets ρ a_x a_y a_z / 8 from each of its cells."""
    cell = cell_edges(grid)
    volume = cell[0] * cell[1] * cell[2]
    return _spread(density * volume / 8.0, (0, 1, 2)).ravel()


def build_lattice(grid: np.ndarray, young_modulus: float, density: float) -> Lattice:
    """Edge and face-diagonal springs of a structured (nx, ny, nz, 3) grid, calibrated to E (ν = 1/4).

    See the module docstring for the per-cell stiffnesses. Raises ConfigError naming
    ``tissue.mesh.nodes_<axis>`` when a cell is too long along that axis for positive edges.
    """
    index = np.arange(grid.shape[0] * grid.shape[1] * grid.shape[2]).reshape(grid.shape[:3])
    others = _OTHER_AXES
    cell = cell_edges(grid)
    volume = cell[0] * cell[1] * cell[2]
    mu = SHEAR_PER_YOUNG * young_modulus
    node_a, node_b, stiffness = [], [], []
    for a in range(3):
        b, c = others[a]
        shape_factor = 3.0 - cell[a] ** 2 / cell[b] ** 2 - cell[a] ** 2 / cell[c] ** 2
        if shape_factor.min() <= 0.0:
            worst = np.unravel_index(np.argmin(shape_factor), shape_factor.shape)
            dims = ", ".join(f"{cell[i][worst] * 1e3:.1f}" for i in range(3))
            raise ConfigError(f"{PREFIX}.mesh.nodes_{'xyz'[a]}", int(grid.shape[a]),
                              f"cells no longer along {'xyz'[a]} than a_{'xyz'[a]}^2 (1/a_j^2 + 1/a_k^2) < 3 "
                              f"(worst cell {dims} mm)")
        node_a.append(index[_part(axis_lo=(a,))].ravel())
        node_b.append(index[_part(axis_hi=(a,))].ravel())
        stiffness.append(_spread(mu * volume * shape_factor / (4.0 * cell[a] ** 2), others[a]).ravel())
    for a, b in ((0, 1), (0, 2), (1, 2)):
        (c,) = {0, 1, 2} - {a, b}
        k_face = _spread(mu * volume * (cell[a] ** 2 + cell[b] ** 2) / (4.0 * cell[a] ** 2 * cell[b] ** 2), (c,))
        for lo, hi in ((_part(axis_lo=(a, b)), _part(axis_hi=(a, b))),
                       (_part(axis_lo=(b,), axis_hi=(a,)), _part(axis_lo=(a,), axis_hi=(b,)))):
            node_a.append(index[lo].ravel())
            node_b.append(index[hi].ravel())
            stiffness.append(k_face.ravel())
    return Lattice(np.concatenate(node_a), np.concatenate(node_b), np.concatenate(stiffness),
                   lumped_masses(grid, density))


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


# --------------------------------------------------------------------------- the object


class TissueModel(ABC):
    """What every tissue backend shares: the two muscles' nodes, the aponeurosis links, the
    grip of the pulling tool, the knife, the event logs and the read-outs.

    Nodes 0 … N_A−1 are muscle A's, the rest muscle B's (each in C order of its grid); link j
    joins ``link_nodes[j, 0]`` on A's cutting face to ``link_nodes[j, 1]`` on B's. A backend
    supplies the node masses and :meth:`step`; it keeps ``_x``/``_v`` current and writes each
    link's axial force into ``_link_tension``, and the links it must stop applying are those
    with ``_intact`` false.
    """

    def __init__(self, params: TissueParams, grids: tuple[np.ndarray, np.ndarray], node_mass: np.ndarray) -> None:
        self.params = params
        p = params
        grid_a, grid_b = grids
        shape = grid_a.shape[:3]
        n_a = int(np.prod(shape))
        self._nominal = np.concatenate([grid_a.reshape(-1, 3), grid_b.reshape(-1, 3)])
        self._mass = np.asarray(node_mass, dtype=float)
        self._index = {"A": np.arange(n_a).reshape(shape), "B": n_a + np.arange(n_a).reshape(shape)}
        self._fixed = np.zeros(self.n_nodes, dtype=bool)
        self._fixed[self._index["A"][:, 0, :].ravel()] = True
        self._faces = {"A": (self._index["A"][:, -1, :], -1), "B": (self._index["B"][:, 0, :], +1)}

        stride = (slice(None, None, p.aponeurosis.stride_x), slice(None, None, p.aponeurosis.stride_z))
        self._link_nodes = np.stack([self._faces["A"][0][stride].ravel(), self._faces["B"][0][stride].ravel()],
                                    axis=1).astype(np.int64)
        area_per_link = _surface_area(self._nominal[self._faces["A"][0]]) / len(self._link_nodes)
        self._break_force = p.aponeurosis.break_stress * area_per_link
        n_links = len(self._link_nodes)
        self._link_stiffness = np.full(n_links, p.aponeurosis.stiffness_per_area * area_per_link)  # N/m
        self._link_damping = np.full(n_links, p.aponeurosis.damping_per_area * area_per_link)  # N s/m
        ends = self._nominal[self._link_nodes]
        self._link_rest_length = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
        self._intact = np.ones(self.n_links, dtype=np.bool_)
        self._link_tension = np.zeros(self.n_links)
        self._x = self._nominal.copy()
        self._v = np.zeros_like(self._x)
        self.time = 0.0
        self._knife_previous: np.ndarray | None = None
        self.damage = MuscleDamageDetector(p.cutting.damage_tolerance)
        self.cut_events: list[CutEvent] = []
        self.break_events: list[BreakEvent] = []

    # ------------------------------------------------------------------ API

    @abstractmethod
    def step(self, dt: float, tool_pos: Any = None, tool_vel: Any = None) -> np.ndarray:
        """Advance by ``dt`` s; returns the force (N) the pulling tool exerts on the object.

        ``tool_pos``/``tool_vel`` (m, m/s, world) are the pulling tool's at the start of the
        period. Without ``tool_pos`` the object is free and the result is zero.
        """

    def integration_note(self, dt: float) -> str:
        """How the tissue is integrated over a control period of ``dt`` s, for the log."""
        return f"tissue: {type(self).__name__}"

    def world_stepped(self) -> None:
        """Called by the scene after each PyBullet step (for backends that PyBullet integrates)."""

    def attach(self, point: Any) -> np.ndarray:
        """Grip the muscle-B nodes within ``attachment.radius`` of ``point`` (m); returns their indices.

        Each gripped node i is tied to the tool point p by k_i (p + r_i − x_i) + c_i (v_p − v_i),
        r_i its offset from ``point`` when gripped, with k_i, c_i the totals split in proportion to
        the node masses (so the grip pulls its nodes as one rigid block).
        """
        point = np.asarray(point, dtype=float)
        nodes_b = self._index["B"].ravel()
        distance = np.linalg.norm(self._nominal[nodes_b] - point, axis=1)
        gripped = nodes_b[distance <= self.params.attachment.radius]
        if gripped.size == 0:
            raise ConfigError(f"{PREFIX}.attachment.point", point.tolist(),
                              f"within radius {self.params.attachment.radius} m of a muscle-B node "
                              f"(nearest is {distance.min():.4g} m away)")
        share = self._mass[gripped] / self._mass[gripped].sum()
        self._attach_nodes = gripped.astype(np.int64)
        self._attach_offset = np.ascontiguousarray(self._x[gripped] - point)
        self._attach_stiffness = self.params.attachment.stiffness * share
        self._attach_damping = self.params.attachment.damping * share
        self._attach_weight = share
        return self._attach_nodes.copy()

    def cut(self, knife_tip: Any, passage: int = -1) -> np.ndarray:
        """Apply the knife at ``knife_tip`` (m): cut links (swept from the previous tip), check damage.

        Returns the indices of the links cut now; they stop acting at once. Each cut is
        recorded in ``cut_events``; knife entries into a muscle in ``damage``.
        """
        tip = as_vector3(knife_tip, "knife_tip")
        start = tip if self._knife_previous is None else self._knife_previous
        ends = self.link_endpoints()
        cutting = self.params.cutting
        hit = links_cut_along(start, tip, ends[:, 0], ends[:, 1], cutting.tolerance, cutting.edge_allowance) & self._intact
        cut = np.flatnonzero(hit)
        position = (float(tip[0]), float(tip[1]), float(tip[2]))
        if cut.size:
            self.cut_events.extend(CutEvent(self.time, int(i), position, passage) for i in cut)
            self._sever(cut)
        self.damage.update(self.time, tip, passage,
                           {m: (self.face_positions(m), side) for m, (_, side) in self._faces.items()})
        self._knife_previous = tip
        return cut

    def lift_knife(self) -> None:
        """Forget the previous knife tip, so that the next cut() is not swept from it."""
        self._knife_previous = None

    # ------------------------------------------------------------------ read-outs

    @property
    def n_nodes(self) -> int:
        return self._nominal.shape[0]

    @property
    def n_links(self) -> int:
        return len(self._link_nodes)

    @property
    def n_intact(self) -> int:
        return int(self._intact.sum())

    @property
    def positions(self) -> np.ndarray:
        """Node positions (N, 3), m (a copy)."""
        return self._x.copy()

    @property
    def velocities(self) -> np.ndarray:
        """Node velocities (N, 3), m/s (a copy)."""
        return self._v.copy()

    @property
    def nominal_positions(self) -> np.ndarray:
        """Node positions at rest (N, 3), m (a copy)."""
        return self._nominal.copy()

    @property
    def masses(self) -> np.ndarray:
        """Node masses (N,), kg."""
        return self._mass.copy()

    @property
    def fixed(self) -> np.ndarray:
        """(N,) bool: the nodes held fixed (muscle A's outer face)."""
        return self._fixed.copy()

    def muscle_nodes(self, muscle: str) -> np.ndarray:
        """Indices of muscle "A" or "B"'s nodes, shaped like its (nx, ny, nz) grid."""
        return self._index[muscle].copy()

    def face_positions(self, muscle: str) -> np.ndarray:
        """Current positions of a muscle's cutting-face nodes, (nodes_x, nodes_z, 3), m."""
        return self._x[self._faces[muscle][0]]

    @property
    def link_nodes(self) -> np.ndarray:
        """(L, 2) node indices of each link: (node on A's face, node on B's face)."""
        return self._link_nodes.copy()

    @property
    def link_rest_length(self) -> np.ndarray:
        """(L,) rest length of each link (the faces' gap), m."""
        return self._link_rest_length.copy()

    def link_endpoints(self) -> np.ndarray:
        """(L, 2, 3) positions of the two nodes of every link, m."""
        return self._x[self._link_nodes]

    @property
    def intact(self) -> np.ndarray:
        """(L,) bool: links neither cut nor broken."""
        return self._intact.copy()

    def intact_link_nodes(self) -> np.ndarray:
        """(2 L_intact, 3) positions of the nodes of the intact links (the camera's raw input), m."""
        return self.link_endpoints()[self._intact].reshape(-1, 3)

    @property
    def link_tension(self) -> np.ndarray:
        """(L,) axial force of each link at the last (sub)step (N, > 0 stretched; 0 once severed)."""
        return self._link_tension.copy()

    @property
    def link_break_force(self) -> float:
        """Tension (N) beyond which a link breaks: break_stress × surface area per link."""
        return self._break_force

    @property
    def attachment_nodes(self) -> np.ndarray:
        """Indices of the gripped muscle-B nodes."""
        return self._attach_nodes.copy()

    def attachment_position(self) -> np.ndarray:
        """Where the grip is now: Σ w_i (x_i − r_i), mass weights w_i (m; the attach point when gripped)."""
        return self._attach_weight @ (self._x[self._attach_nodes] - self._attach_offset)

    # ------------------------------------------------------------------ internals

    def _sever(self, links: np.ndarray) -> None:
        self._intact[links] = False
        self._link_tension[links] = 0.0

    def _break_overloaded_links(self) -> None:
        over = np.flatnonzero(self._intact & (self._link_tension > self._break_force))
        if over.size == 0:
            return
        self.break_events.extend(BreakEvent(self.time, int(i), float(self._link_tension[i])) for i in over)
        self._sever(over)


class Tissue(TissueModel):
    """The default backend: both muscles as calibrated mass-spring lattices, stepped explicitly.

    Springs 0 … S−1 are the muscles', then come the L aponeurosis links; the links'
    ``_intact`` and ``_link_tension`` are views into the kernel's ``_active`` and ``_tension``.
    """

    def __init__(self, params: TissueParams | None = None) -> None:
        p = params if params is not None else TissueParams.default()
        grids = muscle_grids(p.geometry, p.mesh)
        lattices = [build_lattice(g, p.material.young_modulus, p.material.density) for g in grids]
        super().__init__(p, grids, np.concatenate([lat.node_mass for lat in lattices]))
        n_a = lattices[0].node_mass.size
        self._inv_mass = np.where(self._fixed, 0.0, 1.0 / self._mass)
        muscle_a = np.concatenate([lattices[0].node_a, lattices[1].node_a + n_a])
        muscle_b = np.concatenate([lattices[0].node_b, lattices[1].node_b + n_a])
        muscle_k = np.concatenate([lat.stiffness for lat in lattices])
        self.n_springs = muscle_k.size
        links = self._link_nodes
        self._spring_a = np.concatenate([muscle_a, links[:, 0]]).astype(np.int64)
        self._spring_b = np.concatenate([muscle_b, links[:, 1]]).astype(np.int64)
        self._stiffness = np.concatenate([muscle_k, self._link_stiffness])
        self._damping = np.concatenate([p.material.stiffness_damping * muscle_k, self._link_damping])
        self._rest_length = np.concatenate([self._muscle_rest_lengths(muscle_a, muscle_b, muscle_k),
                                            self._link_rest_length])
        self._active = np.ones(self._stiffness.size, dtype=np.bool_)
        self._tension = np.zeros(self._stiffness.size)
        self._intact = self._active[self.n_springs:]
        self._link_tension = self._tension[self.n_springs:]
        self._force = np.zeros((self.n_nodes, 3))
        self._tool_force = np.zeros(3)
        self._advance = _kernels.advance if p.integration.kernel == "numba" else _kernels.advance_numpy
        self.reset()
        self.attach(p.attachment.point)

    # ------------------------------------------------------------------ construction helpers

    def _muscle_rest_lengths(self, node_a: np.ndarray, node_b: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
        """Nominal lengths, shortened by the gravity elongation n·(u_b − u_a) when preloaded."""
        x = self._nominal
        d = x[node_b] - x[node_a]
        length = np.linalg.norm(d, axis=1)
        if not self.params.material.gravity_preload or self.params.gravity == 0.0:
            return length
        constrained = np.zeros((self.n_nodes, 3), dtype=bool)
        constrained[self._fixed] = True
        for muscle in ("A", "B"):
            constrained[self._index[muscle][:, :, 0].ravel(), 2] = True  # table rollers
        bottom_b = self._index["B"][:, :, 0]
        mid_y = bottom_b.shape[1] // 2
        constrained[bottom_b[bottom_b.shape[0] // 2, mid_y], :2] = True  # B's rigid in-plane motion
        constrained[bottom_b[0, mid_y], 1] = True
        load = np.zeros((self.n_nodes, 3))
        load[:, 2] = -self._mass * self.params.gravity
        u = static_displacement(x, node_a, node_b, stiffness, load, constrained)
        return length - np.einsum("ij,ij->i", d / length[:, None], u[node_b] - u[node_a])

    def _check_stability(self) -> None:
        """Refuse a max_substep beyond the Gershgorin bound h² ω² + 2 h γ < 4 (module docstring)."""
        h = self.params.integration.max_substep
        h_max = self.stable_substep
        if h >= h_max:
            raise ConfigError(f"{PREFIX}.integration.max_substep", h,
                              f"< {h_max:.3g} s for this mesh, material, aponeurosis and tool coupling")

    @property
    def stable_substep(self) -> float:
        """Largest h with h² ω²_max + 2 h γ_max < 4 for the current springs and coupling (s)."""
        def per_node(values: np.ndarray) -> np.ndarray:
            return (np.bincount(self._spring_a, values, self.n_nodes)
                    + np.bincount(self._spring_b, values, self.n_nodes))

        k_sum = per_node(self._stiffness)
        c_sum = per_node(self._damping)
        k_sum[self._attach_nodes] += self._attach_stiffness
        c_sum[self._attach_nodes] += self._attach_damping
        free = ~self._fixed
        omega2 = 2.0 * np.max(k_sum[free] / self._mass[free])
        gamma = self.params.material.mass_damping + 2.0 * np.max(c_sum[free] / self._mass[free])
        return (math.sqrt(gamma ** 2 + 4.0 * omega2) - gamma) / omega2

    # ------------------------------------------------------------------ API

    def attach(self, point: Any) -> np.ndarray:
        """As :meth:`TissueModel.attach`, refusing a grip too stiff for the explicit substep."""
        gripped = super().attach(point)
        self._check_stability()
        return gripped

    def step(self, dt: float, tool_pos: Any = None, tool_vel: Any = None) -> np.ndarray:
        """Advance by ``dt`` s (in substeps ≤ max_substep); returns the force on the object (N).

        ``tool_pos``/``tool_vel`` (m, m/s, world) are the pulling tool's at the start of the
        period; the tool is taken to move at that velocity during it. The result is the
        coupling force the tool exerts on the object, averaged over the period (the arm gets
        its opposite). Without ``tool_pos`` the object is free and the result is zero.
        Overloaded links break at the end of the step (recorded in ``break_events``).
        """
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a finite time > 0 s, got {dt!r}")
        n_sub = max(1, math.ceil(dt / self.params.integration.max_substep - 1e-9))
        coupled = tool_pos is not None
        position = as_vector3(tool_pos, "tool_pos") if coupled else np.zeros(3)
        velocity = as_vector3(tool_vel, "tool_vel") if coupled and tool_vel is not None else np.zeros(3)
        p = self.params
        self._advance(self._x, self._v, self._mass, self._inv_mass, p.gravity, p.material.mass_damping,
                      self._spring_a, self._spring_b, self._stiffness, self._damping, self._rest_length,
                      self._active, self._tension, self._attach_nodes, self._attach_offset,
                      self._attach_stiffness, self._attach_damping, position, velocity, coupled,
                      p.geometry.table_height, p.table_friction, dt / n_sub, n_sub, self._force, self._tool_force)
        self.time += dt
        if not (math.isfinite(self._tool_force.sum()) and math.isfinite(self._x.sum())):
            raise TissueDivergedError(f"tissue integration diverged at t = {self.time:.6g} s")
        self._break_overloaded_links()
        return self._tool_force.copy()

    def reset(self) -> None:
        """Back to the nominal geometry at rest, all links intact, logs cleared, t = 0 (grip kept)."""
        self._x = self._nominal.copy()
        self._v = np.zeros_like(self._x)
        self._active[:] = True
        self._tension[:] = 0.0
        self.time = 0.0
        self._knife_previous = None
        self.cut_events.clear()
        self.break_events.clear()
        self.damage.reset()


def _surface_area(face: np.ndarray) -> float:
    """Area (m²) of a structured (n, m, 3) surface of quads, each split into two triangles."""
    p00, p10, p01, p11 = face[:-1, :-1], face[1:, :-1], face[:-1, 1:], face[1:, 1:]
    return float(0.5 * (np.linalg.norm(np.cross(p10 - p00, p11 - p00), axis=-1).sum()
                        + np.linalg.norm(np.cross(p11 - p00, p01 - p00), axis=-1).sum()))


def as_vector3(value: Any, name: str) -> np.ndarray:
    """``value`` as 3 finite floats, or ValueError naming ``name``."""
    vector = np.asarray(value, dtype=float)
    if vector.shape != (3,) or not np.isfinite(vector).all():
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return vector
