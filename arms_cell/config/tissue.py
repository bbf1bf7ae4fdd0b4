"""Parameters of the deformable object: two muscles joined by the aponeurosis (§II-B).

The model that uses them is described in :mod:`arms_cell.sim.lattice_tissue`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from arms_cell.config.spec import ParamGroup, nested, param
from arms_cell.errors import ConfigError


@dataclass(frozen=True)
class GeometryParams(ParamGroup):
    """Where the muscles and the cutting surface are (world frame, m).

    The cutting surface is y_s(x, z) = surface_y + surface_curvature (x − surface_x)²
    + surface_lean (z_top − z): a parabola seen from above, leaning with depth.
    """

    table_height: float = param(0.27, "z of the table top (paper: 270 mm), m", -1.0, 3.0)
    height: float = param(0.08, "muscle height H (top at table_height + H), m", 0.005, 1.0)
    x_min: float = param(0.25, "muscle start along x, m", -3.0, 3.0)
    x_max: float = param(0.55, "muscle end along x, m", -3.0, 3.0)
    outer_y_a: float = param(0.10, "y of muscle A's fixed outer face, m", -3.0, 3.0)
    outer_y_b: float = param(0.30, "y of muscle B's free outer face, m", -3.0, 3.0)
    surface_y: float = param(0.20, "y_s at x = surface_x on the top, m", -3.0, 3.0)
    surface_x: float = param(0.40, "x of the vertex of the guide line, m", -3.0, 3.0)
    surface_curvature: float = param(1.0, "c in y_s, 1/m", -20.0, 20.0)
    surface_lean: float = param(-0.1, "dy_s per metre of depth, m/m", -2.0, 2.0)
    gap: float = param(0.004, "rest gap between the two faces (link length), m", 1e-4, 0.05)

    @property
    def top(self) -> float:
        """z of the muscles' top, m."""
        return self.table_height + self.height

    def surface_y_at(self, x: Any, z: Any) -> Any:
        """y_s(x, z) of the cutting surface (m), elementwise."""
        x = np.asarray(x, dtype=float)
        z = np.asarray(z, dtype=float)
        return (self.surface_y + self.surface_curvature * (x - self.surface_x) ** 2
                + self.surface_lean * (self.top - z))

    def check(self) -> None:
        if self.x_max <= self.x_min:
            raise ConfigError("x_max", self.x_max, f"> x_min = {self.x_min}")
        x = np.linspace(self.x_min, self.x_max, 64)
        for z in (self.table_height, self.top):
            face = self.surface_y_at(x, z)
            if np.min(face - 0.5 * self.gap) <= self.outer_y_a:
                raise ConfigError("outer_y_a", self.outer_y_a,
                                  f"< min y_s - gap/2 = {np.min(face - 0.5 * self.gap):.4g} m (muscle A too thin)")
            if np.max(face + 0.5 * self.gap) >= self.outer_y_b:
                raise ConfigError("outer_y_b", self.outer_y_b,
                                  f"> max y_s + gap/2 = {np.max(face + 0.5 * self.gap):.4g} m (muscle B too thin)")


@dataclass(frozen=True)
class MeshParams(ParamGroup):
    """Lattice resolution: nodes per muscle along each axis, 0 to choose them from the geometry.

    A count at 0 is round(L / spacing) + 1 for the muscles' extent L along that axis (along y,
    each muscle's mean width, for each muscle), refined where a cell is too elongated for
    positive springs (:func:`arms_cell.sim.lattice.resolve_mesh`): 16 x 6 x 5 at the defaults.
    """

    nodes_x: int = param(0, "nodes along x (0: from the geometry)", 0, 400)
    nodes_y: int = param(0, "nodes across each muscle (y; 0: from each muscle's mean width)", 0, 100)
    nodes_z: int = param(0, "nodes over the height (z; 0: from the geometry); 5 puts levels at the depths of "
                         "Table II", 0, 100)
    spacing: float = param(0.02, "target node spacing of the counts at 0, m", 1e-3, 1.0)

    def check(self) -> None:
        for name in ("nodes_x", "nodes_y", "nodes_z"):
            if getattr(self, name) == 1:
                raise ConfigError(name, 1, "0 (chosen from the geometry) or at least 2 nodes")


@dataclass(frozen=True)
class MaterialParams(ParamGroup):
    """Muscle material (both muscles); Poisson's ratio is 1/4, fixed by the lattice."""

    density: float = param(1050.0, "density rho, kg/m^3", 1.0, 1e5)
    young_modulus: float = param(5.0e4, "Young's modulus E (nu = 1/4), Pa", 10.0, 1e9)
    stiffness_damping: float = param(5.0e-4, "beta, spring damping c = beta k, s", 0.0, 1.0)
    mass_damping: float = param(20.0, "alpha, drag -alpha m v, 1/s", 0.0, 1e4)
    gravity_preload: bool = param(True, "start in equilibrium under gravity")


@dataclass(frozen=True)
class AponeurosisParams(ParamGroup):
    """The links across the cutting surface."""

    stiffness_per_area: float = param(2.0e6, "link stiffness per m^2 of surface, N/m^3", 0.0, 1e10)
    damping_per_area: float = param(2.0e3, "link damping per m^2 of surface, N s/m^3", 0.0, 1e8)
    break_stress: float = param(1.0e5, "tension per m^2 that breaks a link, Pa", 1.0, 1e12)
    stride_x: int = param(1, "a link at every n-th face node along x", 1, 400)
    stride_z: int = param(1, "a link at every n-th face node along z", 1, 100)


@dataclass(frozen=True)
class AttachmentParams(ParamGroup):
    """The pulling tool's grip on muscle B."""

    point: tuple[float, ...] = param([0.40, 0.28, 0.35], "pulling-tool attachment on muscle B, m", -3.0, 3.0, 3)
    radius: float = param(0.025, "muscle-B nodes within this distance are gripped, m", 1e-4, 0.5)
    stiffness: float = param(1.0e4, "tool-object coupling stiffness (total, split over the gripped nodes "
                             "by mass), N/m", 1.0, 1e8)
    damping: float = param(10.0, "tool-object coupling damping (total), N s/m", 0.0, 1e5)


@dataclass(frozen=True)
class RestraintParams(ParamGroup):
    """Muscle B's tie to the rest of the carcass: slack tethers from the nodes of one of its faces
    to their rest positions (see :mod:`arms_cell.sim.tissue_model`); stiffness 0: none."""

    stiffness: float = param(1.25e4, "total stiffness of the restraint, split over the face's nodes by their "
                             "share of its area, N/m (1.25e4: the rest of the carcass as a block of B's tissue as "
                             "wide as B, E A / w; 0: B is free in the plane of the table)", 0.0, 1e7)
    damping: float = param(6.25, "total damping of the restraint, split as the stiffness, N s/m (beta K = 5e-4 K: "
                           "the muscles' own spring damping)", 0.0, 1e5)
    slack: float = param(0.01, "how far a tied node moves in the table's plane before its tether pulls it back "
                         "(the toe of connective tissue's stress-strain curve), m", 0.0, 1.0)
    face: str = param("outer", "the face of muscle B that is tied: its outer face (y = outer_y_b) or its two "
                      "ends (x = x_min and x = x_max)", choices=("outer", "ends"))


@dataclass(frozen=True)
class CuttingParams(ParamGroup):
    """The knife's cutting conditions (3)-(6)."""

    tolerance: float = param(0.005, "d of conditions (4)-(6), m", 1e-5, 0.1)
    edge_allowance: float = param(0.001, "e of condition (3): tip height above a link that still cuts it, m",
                                  0.0, 0.02)
    damage_tolerance: float = param(0.002, "knife depth into a muscle counted as damage, m", 0.0, 0.1)


@dataclass(frozen=True)
class IntegrationParams(ParamGroup):
    """Time stepping of the lattice."""

    max_substep: float = param(5.0e-4, "longest explicit substep h, s (shortened to the stable step where "
                               "needed)", 1e-6, 0.01)
    kernel: str = param("numba", "lattice stepping kernel", choices=("numba", "numpy"))


@dataclass(frozen=True)
class BulletParams(ParamGroup):
    """PyBullet soft-body backend only (arms_cell/sim/bullet_tissue.py)."""

    contact_radius: float = param(1.0e-4, "half size of the rigid carrier of each node (nodes rest this far "
                                  "above the table), m", 1e-6, 0.01)
    contact_erp: float = param(0.9, "PyBullet's contactERP for the world (carriers on the table; at its "
                               "default 0.2 they sink into it)", 0.01, 1.0)
    settle_time: float = param(1.0, "settling under gravity before t = 0 (stands in for gravity_preload), s",
                               0.0, 10.0)


@dataclass(frozen=True)
class TissueParams(ParamGroup):
    """Every parameter of the tissue."""

    backend: str = param("lattice", "what integrates the muscles: the project's mass-spring lattice or "
                         "PyBullet's Neo-Hookean FEM soft bodies", choices=("lattice", "pybullet"))
    gravity: float = param(9.81, "gravity along -z, m/s^2", 0.0, 100.0)
    table_friction: float = param(0.3, "Coulomb friction coefficient mu with the table", 0.0, 10.0)
    table_contact: str = param("auto", "the muscles' bottom face on the table: held in its plane (two_sided, the "
                               "paper's object), only kept from going below it (one_sided), or auto: two_sided on the "
                               "lattice, one_sided on PyBullet's soft bodies (all they can do)",
                               choices=("auto", "two_sided", "one_sided"))
    geometry: GeometryParams = nested(GeometryParams)
    mesh: MeshParams = nested(MeshParams)
    material: MaterialParams = nested(MaterialParams)
    aponeurosis: AponeurosisParams = nested(AponeurosisParams)
    attachment: AttachmentParams = nested(AttachmentParams)
    restraint: RestraintParams = nested(RestraintParams)
    cutting: CuttingParams = nested(CuttingParams)
    integration: IntegrationParams = nested(IntegrationParams)
    pybullet: BulletParams = nested(BulletParams)

    def check(self) -> None:
        if self.backend == "pybullet" and self.table_contact == "two_sided":
            raise ConfigError("table_contact", self.table_contact,
                              "auto or one_sided with backend pybullet (its soft bodies have no planar constraint)")

    @classmethod
    def default(cls) -> TissueParams:
        """Every tissue parameter at its default."""
        return cls.from_values({}, "tissue")
