"""PyBullet's own FEM soft bodies as the tissue (``tissue.backend: pybullet``).

Each muscle is a Neo-Hookean soft body in PyBullet's deformable world, loaded from the
tetrahedral mesh of the same grid as the lattice (:mod:`arms_cell.sim.tet_mesh`), so node i
is node i in both backends and everything above the tissue (camera, cutting, ground truth)
is unchanged. Counts given as 0 are chosen as for the lattice; explicit ones are taken as
given (the lattice's elongation bound does not concern tetrahedra). PyBullet integrates the
elasticity; what it cannot do directly goes by these routes (each behaviour measured with
pybullet 3.2.7):

- Per-node forces: ``applyExternalForce`` on a soft-body node is ignored, so every free node
  is anchored to a small rigid *carrier* (a box of half size ``contact_radius``) and the
  node's forces (aponeurosis links, the pulling grip, the drag −α m v) are applied to it.
- Node masses: PyBullet gives every node of a body the same mass (measured), so the soft
  body gets only a small equal share and each carrier the rest of the node's lumped lattice
  mass ρ a_x a_y a_z / 8 per cell: node + carrier weigh and resist exactly as in the lattice.
- The table: an anchored node no longer takes part in PyBullet's soft contact (measured: it
  sinks through the table at about 0.1 mm/s), so the carriers rest on the table as rigid
  boxes with Coulomb friction μ (rigid contact friction is the product of the two bodies'
  lateral frictions; the table gets 1). Their large rotational inertia keeps them flat. The
  carriers collide with the table only. At PyBullet's default contact ERP (0.2) the carriers
  sank into the table by 0.4 mm and kept sinking; ``contact_erp`` 0.9 holds them (measured).
  This contact is one-sided: unlike the lattice's bottom face (two-sided, see
  :mod:`arms_cell.sim.tissue_model`), a carrier can lift off the table, as PyBullet offers no
  planar joint for a body and the net elastic force on a node, which a hold-down force would
  need, stays inside its solver.
- Node velocities cannot be read: v_{k+1} = (x_{k+1} − x_k)/h, the velocity of PyBullet's
  implicit step x_{k+1} = x_k + h v_{k+1}.
- Muscle A's outer face is anchored to the world.

The links, grip, drag and muscle B's restraint (``tissue.restraint``) are explicit forces from
the state at the start of each period, as the lattice's coupling is (the lattice applies them
at every substep; here a period is one step).

Material, matched to the lattice (Lamé λ = μ = 2E/5, ν = 1/4). PyBullet's stable Neo-Hookean
energy linearises to Lamé μ_L = ¾ μ_NH and λ_L = λ_NH − ⅚ μ_L, so μ_NH = 4/3 μ_L and
λ_NH = λ_L + ⅚ μ_L. Its damping stress d (μ_NH (L + Lᵀ) + λ_NH tr L I), L the velocity
gradient, equals the lattice's c = β k in shear for d = ¾ β (its bulk part is then 11/8 of
the lattice's). A Neo-Hookean rest shape cannot be preloaded by gravity, so with
``gravity_preload`` the object settles for ``pybullet.settle_time`` s before t = 0.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from arms_cell.config.tissue import TissueParams
from arms_cell.errors import ConfigError
from arms_cell.sim._kernels import restraint_forces, spring_forces_numpy
from arms_cell.sim.bullet import BulletClient, pybullet
from arms_cell.sim.lattice import SHEAR_PER_YOUNG, resolve_mesh
from arms_cell.sim.tet_mesh import grid_mesh, write_vtk
from arms_cell.sim.tissue_model import TissueDivergedError, TissueModel, as_vector3

NEO_HOOKEAN_SHEAR = 4.0 / 3.0  # μ_NH / μ_L
NEO_HOOKEAN_BULK_SHIFT = 5.0 / 6.0  # (λ_NH − λ_L) / μ_L
NEO_HOOKEAN_DAMPING = 0.75  # d / β that matches the lattice's shear damping
SOFT_NODE_SHARE = 0.5  # the soft body's node mass, as a fraction of the lightest lumped node mass
TABLE_GROUP, CARRIER_GROUP = 0b100, 0b010  # collision bits: carriers touch the table and nothing else
CARRIER_INERTIA = 1.0  # kg m², per axis: keeps the carriers from tipping or rolling


def deformable_world(dt: float, gravity: float, table_height: float) -> tuple[BulletClient, int]:
    """A DIRECT PyBullet client in the deformable world with a table box (top at ``table_height``)."""
    client = BulletClient(connection_mode=pybullet.DIRECT)
    client.resetSimulation(pybullet.RESET_USE_DEFORMABLE_WORLD)
    client.setGravity(0.0, 0.0, -gravity)
    client.setTimeStep(dt)
    half = [1.0, 1.0, 0.05]
    shape = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
    table = client.createMultiBody(0.0, shape, -1, basePosition=[0.0, 0.0, table_height - half[2]])
    return client, table


def load_soft_body(client: BulletClient, grid: np.ndarray, node_mass: float, young_modulus: float,
                   stiffness_damping: float, friction: float, margin: float) -> int:
    """A Neo-Hookean soft body of the Kuhn mesh of ``grid`` with the lattice's material (module doc).

    Every node gets ``node_mass`` (kg); ``young_modulus`` in Pa (ν = 1/4), ``stiffness_damping``
    β in s, ``friction`` and ``margin`` (m) for PyBullet's soft contact. Returns the body id.
    """
    mu = SHEAR_PER_YOUNG * young_modulus
    lam = mu  # Lamé λ = μ of the lattice (ν = 1/4)
    points, tetrahedra = grid_mesh(grid)
    with tempfile.TemporaryDirectory(prefix="arms_cell_mesh_") as folder:
        path = write_vtk(Path(folder) / "muscle.vtk", points, tetrahedra)
        try:
            return client.loadSoftBody(
                str(path), mass=node_mass * len(points), useNeoHookean=1,
                NeoHookeanMu=NEO_HOOKEAN_SHEAR * mu, NeoHookeanLambda=lam + NEO_HOOKEAN_BULK_SHIFT * mu,
                NeoHookeanDamping=NEO_HOOKEAN_DAMPING * stiffness_damping, frictionCoeff=friction,
                collisionMargin=margin, useSelfCollision=0, useFaceContact=0)
        except pybullet.error as error:
            raise ConfigError("tissue.backend", "pybullet",
                              f"a PyBullet world reset with RESET_USE_DEFORMABLE_WORLD ({error})") from None


class CarriedSoftBody:
    """One Neo-Hookean soft body of a structured grid whose free nodes ride rigid carriers.

    ``node_mass`` (N,) kg is what each node weighs in all (soft node + carrier; see the module
    doc); ``fixed`` (N,) nodes are anchored to the world and carry nothing.
    """

    def __init__(self, client: BulletClient, grid: np.ndarray, node_mass: np.ndarray, fixed: np.ndarray,
                 young_modulus: float, stiffness_damping: float, friction: float, contact_radius: float) -> None:
        self.client = client
        points = grid.reshape(-1, 3)
        self.free = np.flatnonzero(~fixed)
        soft_mass = SOFT_NODE_SHARE * float(node_mass[self.free].min())
        self.body = load_soft_body(client, grid, soft_mass, young_modulus, stiffness_damping, friction,
                                   contact_radius)
        for node in np.flatnonzero(fixed):
            client.createSoftBodyAnchor(self.body, int(node), -1, -1)
        shape = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[contact_radius] * 3)
        self.carriers = []
        for node in self.free.tolist():
            carrier = client.createMultiBody(float(node_mass[node]) - soft_mass, shape, -1,
                                             basePosition=points[node].tolist())
            client.changeDynamics(carrier, -1, lateralFriction=friction, localInertiaDiagonal=[CARRIER_INERTIA] * 3,
                                  linearDamping=0.0, angularDamping=0.0)
            client.setCollisionFilterGroupMask(carrier, -1, CARRIER_GROUP, TABLE_GROUP)
            client.createSoftBodyAnchor(self.body, node, carrier, -1)
            self.carriers.append(carrier)

    def positions(self) -> np.ndarray:
        """(N, 3) node positions, m (world)."""
        mesh = self.client.getMeshData(self.body, -1, flags=pybullet.MESH_DATA_SIMULATION_MESH)[1]
        return np.asarray(mesh, dtype=float)

    def apply(self, force: np.ndarray, positions: np.ndarray) -> None:
        """Apply (N, 3) node forces (N) for the next world step, through the carriers."""
        apply = self.client.applyExternalForce
        for node, carrier in zip(self.free.tolist(), self.carriers):
            apply(carrier, -1, force[node].tolist(), positions[node].tolist(), pybullet.WORLD_FRAME)


class BulletTissue(TissueModel):
    """Both muscles as PyBullet Neo-Hookean soft bodies; the rest as in :class:`TissueModel`.

    With ``client`` (a world reset with ``RESET_USE_DEFORMABLE_WORLD``, time step ``dt``,
    gravity ``tissue.gravity``) and its ``table`` body, the caller steps the world and calls
    :meth:`world_stepped` after each step; without them the tissue builds its own world
    (:func:`deformable_world`) and :meth:`step` steps it.
    """

    holds_to_the_table_plane = False  # no planar constraint for soft-body nodes (module docstring)

    def __init__(self, params: TissueParams | None = None, dt: float = 1e-3,
                 client: BulletClient | None = None, table: int | None = None) -> None:
        p = params if params is not None else TissueParams.default()
        super().__init__(p, resolve_mesh(p.geometry, p.mesh, check_springs=False))
        self._dt = float(dt)
        self._owns_world = client is None
        if client is None:
            client, table = deformable_world(self._dt, p.gravity, p.geometry.table_height)
        self.client = client
        client.setPhysicsEngineParameter(contactERP=p.pybullet.contact_erp)
        client.changeDynamics(table, -1, lateralFriction=1.0)
        client.setCollisionFilterGroupMask(table, -1, TABLE_GROUP, -1)
        self._muscles = [
            CarriedSoftBody(client, grid, self._mass[nodes.ravel()], self._fixed[nodes.ravel()],
                            p.material.young_modulus, p.material.stiffness_damping, p.table_friction,
                            p.pybullet.contact_radius)
            for grid, nodes in zip(self._grids, (self._index["A"], self._index["B"]))]
        self._split = self._index["B"].min()
        if p.material.gravity_preload and p.gravity > 0.0:
            # B's restraint is off while the object settles and then holds it where it settled:
            # its rest (the nominal geometry is no equilibrium of the Neo-Hookean bodies under gravity)
            tied = self._restraint_nodes, self._restraint_stiffness, self._restraint_damping
            self._restraint_nodes, self._restraint_stiffness, self._restraint_damping = (
                np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0))
            self._restraint_anchor = np.zeros((0, 3))
            for _ in range(round(p.pybullet.settle_time / self._dt)):
                self.step(self._dt)
                if not self._owns_world:
                    client.stepSimulation()
                    self.world_stepped()
            self.time = 0.0
            self._restraint_nodes, self._restraint_stiffness, self._restraint_damping = tied
            self._restraint_anchor = np.ascontiguousarray(self._x[self._restraint_nodes])
        self.attach(p.attachment.point)

    def _read_positions(self) -> np.ndarray:
        return np.concatenate([muscle.positions() for muscle in self._muscles])

    # ------------------------------------------------------------------ API

    def step(self, dt: float, tool_pos: Any = None, tool_vel: Any = None) -> np.ndarray:
        """Apply this period's link, grip, restraint and drag forces (from the current state) to the carriers.

        Returns the force (N) the tool exerts on the object. In its own world the world is
        stepped here; in a shared one the caller steps it and then calls :meth:`world_stepped`.
        """
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and abs(dt - self._dt) <= 1e-12):
            raise ValueError(f"dt must be the world's time step {self._dt} s, got {dt!r}")
        x, v = self._x, self._v
        force = np.empty_like(x)
        spring_forces_numpy(x, v, self._link_nodes[:, 0], self._link_nodes[:, 1], self._link_stiffness,
                            self._link_damping, self._link_rest_length, self._intact, force, self._link_tension)
        force -= self.params.material.mass_damping * self._mass[:, None] * v
        tied = self._restraint_nodes
        force[tied, :2] += restraint_forces(x[tied], v[tied], self._restraint_anchor, self._restraint_stiffness,
                                            self._restraint_damping, self.params.restraint.slack)
        tool_force = np.zeros(3)
        if tool_pos is not None:
            position = as_vector3(tool_pos, "tool_pos")
            velocity = as_vector3(tool_vel, "tool_vel") if tool_vel is not None else np.zeros(3)
            nodes = self._attach_nodes
            grip = (self._attach_stiffness[:, None] * (position + self._attach_offset - x[nodes])
                    + self._attach_damping[:, None] * (velocity - v[nodes]))
            force[nodes] += grip
            tool_force = grip.sum(axis=0)
        for muscle, part in zip(self._muscles, (slice(None, self._split), slice(self._split, None))):
            muscle.apply(force[part], x[part])
        if self._owns_world:
            self.client.stepSimulation()
            self.world_stepped()
        return tool_force

    def substeps(self, dt: float) -> int:
        """1: each period is one PyBullet world step."""
        return 1

    def integration_note(self, dt: float) -> str:
        """The mesh and PyBullet's implicit step, one per period."""
        return (f"pybullet {self.mesh}: Neo-Hookean FEM soft bodies, one implicit PyBullet step of "
                f"{self._dt * 1e3:.3g} ms per period; links, grip and drag applied once per period")

    def world_stepped(self) -> None:
        """Read the nodes back after a world step: x from PyBullet, v by finite difference."""
        x = self._read_positions()
        if not np.isfinite(x).all():
            raise TissueDivergedError(f"PyBullet soft bodies diverged at t = {self.time + self._dt:.6g} s")
        self._v = (x - self._x) / self._dt
        self._x = x
        self.time += self._dt
        self._break_overloaded_links()
