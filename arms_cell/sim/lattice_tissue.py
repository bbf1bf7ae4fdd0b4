"""The default tissue backend: both muscles as calibrated mass-spring lattices, stepped explicitly.

The springs are those of :mod:`arms_cell.sim.lattice` (Young's modulus E, ν = 1/4), on the
grids of the mesh it resolves; the aponeurosis links, grip and knife are
:class:`~arms_cell.sim.tissue_model.TissueModel`'s. :mod:`arms_cell.sim._kernels` steps them.

Gravity preload (``material.gravity_preload``): the nominal geometry is made an exact
equilibrium under gravity by shortening each muscle spring's rest length by its linear
elongation n·(u_b − u_a), u solving K u = f_gravity (table rollers under the bottom nodes,
A's outer face clamped). Without it the nominal geometry is stress-free and sags about
ρ g H² / (2E) (0.66 mm at the defaults) when released.

Damping: c = β k on every spring (``stiffness_damping`` β, s) and a drag −α m v on every node
(``mass_damping`` α, 1/s).

Substeps. The explicit step h (semi-implicit Euler) is stable when h² ω² + 2 h γ < 4 (the
scalar oscillator's exact bound, with c h/m < 2 as its damping part); ω² and γ are bounded by
Gershgorin, ω² ≤ 2 max_i Σk_i/m_i and γ ≤ α + 2 max_i Σc_i/m_i over every spring, link,
restraint and grip coupling at node i, which gives the stable step h_s = (√(γ² + 4ω²) − γ) / ω². A period
dt is integrated in n substeps, n the smallest integer with

    dt / n ≤ integration.max_substep   and   dt / n ≤ 0.9 h_s,

so a stiffer material, fewer and stiffer links or a stiffer grip take more substeps rather
than being refused. At h = h_s a mode at the bounds' ω and γ would have an amplification
factor of modulus 1 (it would ring without decaying); the 10 % margin keeps it decaying and
covers the geometric stiffness T/l of stretched springs, which the bound (from the axial k
alone) leaves out. At the defaults h_s = 0.58 ms, 0.9 h_s = 0.52 ms, and max_substep = 0.5 ms
decides: 2 substeps per 1 ms period.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from arms_cell.config.tissue import TissueParams
from arms_cell.sim import _kernels
from arms_cell.sim.lattice import build_lattice, resolve_mesh, static_displacement
from arms_cell.sim.tissue_model import TissueDivergedError, TissueModel, as_vector3

STABILITY_MARGIN = 0.9  # substeps are at most this fraction of the stable step h_s


class LatticeTissue(TissueModel):
    """Both muscles as calibrated mass-spring lattices, stepped explicitly (module docstring).

    Springs 0 … S−1 are the muscles', then come the L aponeurosis links; the links'
    ``_intact`` and ``_link_tension`` are views into the kernel's ``_active`` and ``_tension``.
    """

    def __init__(self, params: TissueParams | None = None) -> None:
        p = params if params is not None else TissueParams.default()
        super().__init__(p, resolve_mesh(p.geometry, p.mesh))
        lattices = [build_lattice(grid, p.material.young_modulus) for grid in self._grids]
        n_a = self._index["A"].size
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

    def _gershgorin_step(self) -> float:
        """Largest h with h² ω²_max + 2 h γ_max < 4 for the current springs and grip (s)."""
        def per_node(values: np.ndarray) -> np.ndarray:
            return (np.bincount(self._spring_a, values, self.n_nodes)
                    + np.bincount(self._spring_b, values, self.n_nodes))

        k_sum = per_node(self._stiffness)
        c_sum = per_node(self._damping)
        k_sum[self._attach_nodes] += self._attach_stiffness
        c_sum[self._attach_nodes] += self._attach_damping
        k_sum[self._restraint_nodes] += self._restraint_stiffness
        c_sum[self._restraint_nodes] += self._restraint_damping
        free = ~self._fixed
        omega2 = 2.0 * np.max(k_sum[free] / self._mass[free])
        gamma = self.params.material.mass_damping + 2.0 * np.max(c_sum[free] / self._mass[free])
        return (math.sqrt(gamma ** 2 + 4.0 * omega2) - gamma) / omega2

    # ------------------------------------------------------------------ API

    @property
    def stable_substep(self) -> float:
        """The stable step h_s of the springs, links and grip (s; module docstring)."""
        return self._stable_substep

    def substeps(self, dt: float) -> int:
        """n = the fewest substeps of ``dt`` s with dt/n ≤ max_substep and ≤ 0.9 h_s (module docstring)."""
        longest = min(self.params.integration.max_substep, STABILITY_MARGIN * self._stable_substep)
        return max(1, math.ceil(dt / longest - 1e-9))

    def integration_note(self, dt: float) -> str:
        """E.g. "lattice 16 × 6 × 5: 2 substeps of 0.5 ms per 1 ms period (max_substep 0.5 ms, stable
        below 0.58 ms)"."""
        n = self.substeps(dt)
        return (f"lattice {self.mesh}: {n} substep{'s' if n > 1 else ''} of {dt / n * 1e3:.3g} ms per "
                f"{dt * 1e3:.3g} ms period (max_substep {self.params.integration.max_substep * 1e3:.3g} ms, "
                f"stable below {self._stable_substep * 1e3:.2g} ms)")

    def attach(self, point: Any) -> np.ndarray:
        """As :meth:`TissueModel.attach`; the grip's stiffness enters the stable step."""
        gripped = super().attach(point)
        self._stable_substep = self._gershgorin_step()
        return gripped

    def step(self, dt: float, tool_pos: Any = None, tool_vel: Any = None) -> np.ndarray:
        """Advance by ``dt`` s in :meth:`substeps` substeps; returns the force on the object (N).

        ``tool_pos``/``tool_vel`` (m, m/s, world) are the pulling tool's at the start of the
        period; the tool is taken to move at that velocity during it. The result is the
        coupling force the tool exerts on the object, averaged over the period (the arm gets
        its opposite). Without ``tool_pos`` the object is free and the result is zero.
        Overloaded links break at the end of the step (recorded in ``break_events``).
        """
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a finite time > 0 s, got {dt!r}")
        n_sub = self.substeps(dt)
        coupled = tool_pos is not None
        p = self.params
        self._advance(
            x=self._x, v=self._v, mass=self._mass, inv_mass=self._inv_mass,
            gravity=p.gravity, drag=p.material.mass_damping,
            spring_a=self._spring_a, spring_b=self._spring_b, stiffness=self._stiffness, damping=self._damping,
            rest_length=self._rest_length, active=self._active, tension=self._tension,
            restraint_nodes=self._restraint_nodes, restraint_anchor=self._restraint_anchor,
            restraint_stiffness=self._restraint_stiffness, restraint_damping=self._restraint_damping,
            restraint_slack=p.restraint.slack,
            attach_nodes=self._attach_nodes, attach_offset=self._attach_offset,
            attach_stiffness=self._attach_stiffness, attach_damping=self._attach_damping,
            tool_pos=as_vector3(tool_pos, "tool_pos") if coupled else np.zeros(3),
            tool_vel=as_vector3(tool_vel, "tool_vel") if coupled and tool_vel is not None else np.zeros(3),
            coupled=coupled, on_table=self._on_table, z_table=p.geometry.table_height, friction=p.table_friction,
            h=dt / n_sub, n_sub=n_sub, force=self._force, tool_force=self._tool_force)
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
