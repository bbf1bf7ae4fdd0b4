"""What every tissue backend shares: two muscles joined by the aponeurosis (§II-B), the grip, the knife.

:class:`TissueModel` holds the object's nodes, its aponeurosis links, the pulling tool's grip,
the knife and the read-outs; a backend integrates the muscles: the default mass-spring
lattice (:mod:`arms_cell.sim.lattice_tissue`) or PyBullet's soft bodies
(:mod:`arms_cell.sim.bullet_tissue`), as ``tissue.backend`` says. The nodes are those of the
muscles' grids (:mod:`arms_cell.sim.lattice`, which also lumps their masses).

Boundary conditions (§II-B: the object "is rigidly fixed at one side but can move in the plane
of the table"): muscle A's outer face is fixed; the bottom face of both muscles stays on the
table (two-sided contact: it neither lifts off nor sinks) and slides on it with Coulomb
friction μ (``table_friction``); every other node only may not go below the table.

Muscle B's restraint (``restraint``), standing for the rest of the carcass the pulled muscle
stays attached to: each node i of one face of B (its outer face y = outer_y_b, or its two ends
x = x_min, x_max) is tied to its rest position x̄_i in the table's plane by a slack tether,

    d_i = (x̄_i − x_i) in x and y (z is left to the table and gravity),
    f_i = k_i (|d_i| − s) d_i / |d_i| − c_i v_i  where |d_i| > s, else 0,
    k_i = K w_i, c_i = C w_i,

w_i the node's share of the face's area (a quarter of each quad around it), K = ``stiffness``
(N/m), C = ``damping`` (N s/m) and s = ``slack`` (m). With every link cut, a steady pull F thus
moves the tied face s + F / K. The default K = 12.5 kN/m takes the rest of the carcass for a
block of B's own tissue of B's outer face's section A = 0.30 × 0.08 m² and as deep as B is wide
(w ≈ 0.095 m): K ≈ E A / w = 50 kPa × 0.024 m² / 0.095 m, with C = β K, the muscles' own
spring damping; the slack s = 1 cm is the toe of connective tissue's stress-strain curve, over
which it gives way before it stiffens. Why B needs it: as the last links of passage 5 go, a
free B (K = 0, the paper's piece "free in the plane of the table" but for A's fixed side)
slides along the pull until the few links left, stretched centimetres across the gap, and the
table's friction balance it (about 10 cm off with three links left), and the valley runs away
from the knife (README, "Passage 5 and muscle B's restraint").

The aponeurosis is one link from node (i, k) of A's cutting face to node (i, k) of B's (every
``stride_x``-th along x and ``stride_z``-th along z), of rest length the gap. With A_s the area
of A's cutting face and L links, each link gets the share a = A_s / L of the surface: stiffness
``stiffness_per_area`` × a (N/m), damping ``damping_per_area`` × a (N s/m), and it breaks when
its tension exceeds ``break_stress`` × a.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from arms_cell.config.tissue import TissueParams
from arms_cell.errors import ArmsCellError, ConfigError
from arms_cell.sim._kernels import restraint_forces
from arms_cell.sim.cutting import BreakEvent, CutEvent, MuscleDamageDetector, links_cut_along
from arms_cell.sim.lattice import LatticeMesh, boundary_triangles, lumped_masses, muscle_grids


class TissueDivergedError(ArmsCellError, FloatingPointError):
    """The explicit integration produced non-finite values."""


class TissueModel(ABC):
    """What every tissue backend shares: the two muscles' nodes, the aponeurosis links, the
    grip of the pulling tool, the knife, the event logs and the read-outs.

    Nodes 0 … N_A−1 are muscle A's, the rest muscle B's (each in C order of its grid of
    ``mesh``, the node counts in use); link j joins ``link_nodes[j, 0]`` on A's cutting face to
    ``link_nodes[j, 1]`` on B's. A backend resolves the mesh and supplies :meth:`step`,
    :meth:`substeps` and :meth:`integration_note`; it keeps ``_x``/``_v`` current and writes
    each link's axial force into ``_link_tension``, and the links it must stop applying are
    those with ``_intact`` false.
    """

    #: Whether the backend can hold the bottom face in the table's plane (``table_contact``).
    holds_to_the_table_plane: ClassVar[bool] = True

    def __init__(self, params: TissueParams, mesh: LatticeMesh) -> None:
        self.params = params
        self.mesh = mesh
        p = params
        self._grids = muscle_grids(p.geometry, mesh)
        self._nominal = np.concatenate([grid.reshape(-1, 3) for grid in self._grids])
        self._mass = np.concatenate([lumped_masses(grid, p.material.density) for grid in self._grids])
        shape_a, shape_b = (grid.shape[:3] for grid in self._grids)
        n_a = int(np.prod(shape_a))
        self._index = {"A": np.arange(n_a).reshape(shape_a), "B": n_a + np.arange(self.n_nodes - n_a).reshape(shape_b)}
        self._fixed = np.zeros(self.n_nodes, dtype=bool)
        self._fixed[self._index["A"][:, 0, :].ravel()] = True
        self._on_table = np.zeros(self.n_nodes, dtype=np.bool_)  # held in the table's plane
        if p.table_contact == "two_sided" or (p.table_contact == "auto" and self.holds_to_the_table_plane):
            for muscle in ("A", "B"):
                self._on_table[self._index[muscle][:, :, 0].ravel()] = True
            self._on_table &= ~self._fixed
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
        self._restraint_nodes, self._restraint_stiffness, self._restraint_damping = self._restraint()
        self._restraint_anchor = np.ascontiguousarray(self._nominal[self._restraint_nodes])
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

    @abstractmethod
    def substeps(self, dt: float) -> int:
        """How many integration steps one period of ``dt`` s takes."""

    @abstractmethod
    def integration_note(self, dt: float) -> str:
        """One line for the log: the backend, its mesh and how it integrates a period of ``dt`` s."""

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
            raise ConfigError("tissue.attachment.point", point.tolist(),
                              f"within radius {self.params.attachment.radius} m of a muscle-B node "
                              f"(nearest is {distance.min():.4g} m away)")
        share = self._mass[gripped] / self._mass[gripped].sum()
        self._attach_nodes = gripped.astype(np.int64)
        self._attach_offset = np.ascontiguousarray(self._x[gripped] - point)
        self._attach_stiffness = self.params.attachment.stiffness * share
        self._attach_damping = self.params.attachment.damping * share
        self._attach_weight = share
        return self._attach_nodes.copy()

    def _restraint(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(nodes, k_i N/m, c_i N s/m) of B's restraint (module docstring); empty when K = C = 0."""
        r = self.params.restraint
        if r.stiffness == 0.0 and r.damping == 0.0:
            return np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0)
        grid = self._index["B"]
        faces = [grid[:, -1, :]] if r.face == "outer" else [grid[0, :, :], grid[-1, :, :]]
        nodes = np.concatenate([face.ravel() for face in faces]).astype(np.int64)
        area = np.concatenate([_node_areas(self._nominal[face]).ravel() for face in faces])
        share = area / area.sum()
        return nodes, r.stiffness * share, r.damping * share

    @property
    def restraint_nodes(self) -> np.ndarray:
        """Indices of the muscle-B nodes tied to their rest positions (empty without a restraint)."""
        return self._restraint_nodes.copy()

    def restraint_force(self) -> np.ndarray:
        """Total force (N, world; z = 0) the restraint's tethers exert on muscle B now (module docstring)."""
        nodes = self._restraint_nodes
        force = restraint_forces(self._x[nodes], self._v[nodes], self._restraint_anchor, self._restraint_stiffness,
                                 self._restraint_damping, self.params.restraint.slack).sum(axis=0)
        return np.array([force[0], force[1], 0.0]) if nodes.size else np.zeros(3)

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

    @property
    def on_table(self) -> np.ndarray:
        """(N,) bool: the free nodes of the bottom face, held on the table (two-sided contact)."""
        return self._on_table.copy()

    def muscle_nodes(self, muscle: str) -> np.ndarray:
        """Indices of muscle "A" or "B"'s nodes, shaped like its (nx, ny, nz) grid."""
        return self._index[muscle].copy()

    def face_positions(self, muscle: str) -> np.ndarray:
        """Current positions of a muscle's cutting-face nodes, (nodes_x, nodes_z, 3), m."""
        return self._x[self._faces[muscle][0]]

    def surface_triangles(self, muscle: str) -> np.ndarray:
        """(T, 3) node indices of muscle "A" or "B"'s outer surface (its grid's six faces, normals
        outward at rest); :attr:`positions` gives the current triangles."""
        return boundary_triangles(self._index[muscle])

    @property
    def link_nodes(self) -> np.ndarray:
        """(L, 2) node indices of each link: (node on A's face, node on B's face)."""
        return self._link_nodes.copy()

    @property
    def link_grid_shape(self) -> tuple[int, int]:
        """(columns along x, levels along z) of the links: link i is column i // levels, level
        i % levels (levels numbered upward)."""
        p = self.params.aponeurosis
        columns, levels = self._faces["A"][0].shape
        return len(range(0, columns, p.stride_x)), len(range(0, levels, p.stride_z))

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

    def link_node_cloud(self) -> np.ndarray:
        """(2 L, 4) [x, y, z (m), intact (1.0, else 0.0)] of both nodes of every link, in pairs
        (the geometric camera's raw input, /sim/link_nodes)."""
        intact = np.repeat(self._intact.astype(float), 2)
        return np.column_stack([self.link_endpoints().reshape(-1, 3), intact])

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


def _surface_area(face: np.ndarray) -> float:
    """Area (m²) of a structured (n, m, 3) surface of quads, each split into two triangles."""
    p00, p10, p01, p11 = face[:-1, :-1], face[1:, :-1], face[:-1, 1:], face[1:, 1:]
    return float(0.5 * (np.linalg.norm(np.cross(p10 - p00, p11 - p00), axis=-1).sum()
                        + np.linalg.norm(np.cross(p11 - p00, p01 - p00), axis=-1).sum()))


def _node_areas(face: np.ndarray) -> np.ndarray:
    """(n, m) area (m²) of a structured (n, m, 3) surface lumped to its nodes: a quarter of each
    quad (its two triangles' area) to each of its corners."""
    p00, p10, p01, p11 = face[:-1, :-1], face[1:, :-1], face[:-1, 1:], face[1:, 1:]
    quad = 0.5 * (np.linalg.norm(np.cross(p10 - p00, p11 - p00), axis=-1)
                  + np.linalg.norm(np.cross(p11 - p00, p01 - p00), axis=-1))
    nodes = np.zeros(face.shape[:2])
    for part in ((slice(None, -1), slice(None, -1)), (slice(1, None), slice(None, -1)),
                 (slice(None, -1), slice(1, None)), (slice(1, None), slice(1, None))):
        nodes[part] += 0.25 * quad
    return nodes


def as_vector3(value: Any, name: str) -> np.ndarray:
    """``value`` as 3 finite floats, or ValueError naming ``name``."""
    vector = np.asarray(value, dtype=float)
    if vector.shape != (3,) or not np.isfinite(vector).all():
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return vector
