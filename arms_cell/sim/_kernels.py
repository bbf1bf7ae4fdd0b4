"""Time stepping of the mass-spring-damper tissue: one numba kernel and its numpy twin.

Both functions advance the lattice by ``n_sub`` substeps of length ``h`` (s) with
semi-implicit (symplectic) Euler and return, in ``tool_force``, the force the tool exerts on
the object averaged over the substeps (N). Per substep:

1. forces: gravity m g, drag −α m v, springs and aponeurosis links along their axis
   f = k (l − l0) + c (v_b − v_a)·n  (tension > 0, n = (x_b − x_a)/l; inactive ones skipped),
   muscle B's restraint on its tied nodes, slack tethers to their rest positions x̄_i in the
   table's plane: with d_i = x̄_i − x_i (x and y only), k_i (|d_i| − s) d_i / |d_i| − c_i v_i
   where |d_i| > s, else nothing (none when there are no tied nodes), the tool coupling
   k_i (p_tool + r_i − x_i) + c_i (v_tool − v_i)
   on the attached nodes, with the tool moving at constant velocity over the period:
   p_tool(s h) = p_tool + v_tool s h;
2. v ← v + h f / m  (fixed nodes have 1/m = 0);
3. the table, by velocity projection, with Coulomb friction:
   - a node of the object's bottom face (``on_table``) stays on the table (two-sided
     contact, the object "can move in the plane of the table" but neither lifts off nor
     sinks): it gets Δv_n = (z_table − z)/h − v_z, so that it ends the substep at z_table;
   - any other node only may not go below it: Δv_n = (z_table − z − h v_z)/h when that is
     > 0, else 0;
   then friction removes up to μ |Δv_n| of its tangential speed (stick if less), i.e. a
   normal impulse m Δv_n (pressing or holding down) and a friction impulse ≤ μ m |Δv_n|;
4. x ← x + h v.

The numba kernel is the default (benchmarks/bench_tissue.py: about 10× faster); the numpy one is the
reference the tests compare it with.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _accumulate_springs(x, v, spring_a, spring_b, stiffness, damping, rest_length, active, force, tension):
    for e in range(spring_a.shape[0]):
        if not active[e]:
            tension[e] = 0.0
            continue
        a = spring_a[e]
        b = spring_b[e]
        dx = x[b, 0] - x[a, 0]
        dy = x[b, 1] - x[a, 1]
        dz = x[b, 2] - x[a, 2]
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        inv = 1.0 / length if length > 1e-12 else 0.0
        nx = dx * inv
        ny = dy * inv
        nz = dz * inv
        rate = (v[b, 0] - v[a, 0]) * nx + (v[b, 1] - v[a, 1]) * ny + (v[b, 2] - v[a, 2]) * nz
        t = stiffness[e] * (length - rest_length[e]) + damping[e] * rate
        tension[e] = t
        force[a, 0] += t * nx
        force[a, 1] += t * ny
        force[a, 2] += t * nz
        force[b, 0] -= t * nx
        force[b, 1] -= t * ny
        force[b, 2] -= t * nz


@njit(cache=True)
def spring_forces(x, v, spring_a, spring_b, stiffness, damping, rest_length, active, force, tension):
    """Overwrite ``force`` (N, 3) with the spring forces alone and ``tension`` (S,) with f."""
    force[:] = 0.0
    _accumulate_springs(x, v, spring_a, spring_b, stiffness, damping, rest_length, active, force, tension)


@njit(cache=True)
def advance(x, v, mass, inv_mass, gravity, drag, spring_a, spring_b, stiffness, damping, rest_length,
            active, tension, restraint_nodes, restraint_anchor, restraint_stiffness, restraint_damping,
            restraint_slack, attach_nodes, attach_offset, attach_stiffness, attach_damping,
            tool_pos, tool_vel, coupled, on_table, z_table, friction, h, n_sub, force, tool_force):
    """Advance (x, v) in place by ``n_sub`` substeps of ``h`` s (see the module docstring)."""
    n = x.shape[0]
    tool_force[:] = 0.0
    for s in range(n_sub):
        for i in range(n):
            force[i, 0] = -drag * mass[i] * v[i, 0]
            force[i, 1] = -drag * mass[i] * v[i, 1]
            force[i, 2] = -mass[i] * (gravity + drag * v[i, 2])
        _accumulate_springs(x, v, spring_a, spring_b, stiffness, damping, rest_length, active, force, tension)
        for m in range(restraint_nodes.shape[0]):
            i = restraint_nodes[m]
            dx = restraint_anchor[m, 0] - x[i, 0]
            dy = restraint_anchor[m, 1] - x[i, 1]
            distance = math.sqrt(dx * dx + dy * dy)
            if distance > restraint_slack:
                stretch = restraint_stiffness[m] * (distance - restraint_slack) / distance
                force[i, 0] += stretch * dx - restraint_damping[m] * v[i, 0]
                force[i, 1] += stretch * dy - restraint_damping[m] * v[i, 1]
        if coupled:
            elapsed = s * h
            for m in range(attach_nodes.shape[0]):
                i = attach_nodes[m]
                for c in range(3):
                    f = (attach_stiffness[m] * (tool_pos[c] + tool_vel[c] * elapsed + attach_offset[m, c] - x[i, c])
                         + attach_damping[m] * (tool_vel[c] - v[i, c]))
                    force[i, c] += f
                    tool_force[c] += f
        for i in range(n):
            w = inv_mass[i]
            if w == 0.0:
                continue
            v[i, 0] += h * w * force[i, 0]
            v[i, 1] += h * w * force[i, 1]
            v[i, 2] += h * w * force[i, 2]
            if on_table[i]:
                dvn = (z_table - x[i, 2]) / h - v[i, 2]
            else:
                dvn = max(0.0, (z_table - (x[i, 2] + h * v[i, 2])) / h)
            if dvn != 0.0:
                v[i, 2] += dvn
                speed = math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
                if speed > 0.0:
                    scale = max(0.0, 1.0 - friction * abs(dvn) / speed)
                    v[i, 0] *= scale
                    v[i, 1] *= scale
            x[i, 0] += h * v[i, 0]
            x[i, 1] += h * v[i, 1]
            x[i, 2] += h * v[i, 2]
    for c in range(3):
        tool_force[c] /= n_sub


def restraint_forces(x, v, anchor, stiffness, damping, slack):
    """(M, 2) forces (N) of the restraint's tethers on their nodes (module docstring), numpy."""
    d = anchor[:, :2] - x[:, :2]
    distance = np.hypot(d[:, 0], d[:, 1])
    taut = distance > slack
    stretch = np.where(taut, stiffness * (distance - slack) / np.where(taut, distance, 1.0), 0.0)
    return stretch[:, None] * d - np.where(taut, damping, 0.0)[:, None] * v[:, :2]


def spring_forces_numpy(x, v, spring_a, spring_b, stiffness, damping, rest_length, active, force, tension):
    """numpy twin of :func:`spring_forces`."""
    d = x[spring_b] - x[spring_a]
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    n = d * np.where(length > 1e-12, 1.0 / np.maximum(length, 1e-12), 0.0)[:, None]
    rate = np.einsum("ij,ij->i", v[spring_b] - v[spring_a], n)
    tension[:] = np.where(active, stiffness * (length - rest_length) + damping * rate, 0.0)
    f = tension[:, None] * n
    count = x.shape[0]
    for c in range(3):
        force[:, c] = np.bincount(spring_a, f[:, c], count) - np.bincount(spring_b, f[:, c], count)


def advance_numpy(x, v, mass, inv_mass, gravity, drag, spring_a, spring_b, stiffness, damping, rest_length,
                  active, tension, restraint_nodes, restraint_anchor, restraint_stiffness, restraint_damping,
                  restraint_slack, attach_nodes, attach_offset, attach_stiffness, attach_damping,
                  tool_pos, tool_vel, coupled, on_table, z_table, friction, h, n_sub, force, tool_force):
    """numpy twin of :func:`advance` (same arguments, same arithmetic)."""
    tool_force[:] = 0.0
    free = inv_mass > 0.0
    for s in range(n_sub):
        spring_forces_numpy(x, v, spring_a, spring_b, stiffness, damping, rest_length, active, force, tension)
        force -= drag * mass[:, None] * v
        force[:, 2] -= mass * gravity
        force[restraint_nodes, :2] += restraint_forces(x[restraint_nodes], v[restraint_nodes], restraint_anchor,
                                                       restraint_stiffness, restraint_damping, restraint_slack)
        if coupled:
            tool_now = tool_pos + tool_vel * (s * h)
            f = (attach_stiffness[:, None] * (tool_now + attach_offset - x[attach_nodes])
                 + attach_damping[:, None] * (tool_vel - v[attach_nodes]))
            force[attach_nodes] += f  # attached nodes are distinct
            tool_force += f.sum(axis=0)
        v += h * inv_mass[:, None] * force
        held = (z_table - x[:, 2]) / h - v[:, 2]
        above = np.maximum(0.0, (z_table - (x[:, 2] + h * v[:, 2])) / h)
        dvn = np.where(free, np.where(on_table, held, above), 0.0)
        v[:, 2] += dvn
        speed = np.hypot(v[:, 0], v[:, 1])
        scale = np.where(speed > 0.0,
                         np.maximum(0.0, 1.0 - friction * np.abs(dvn) / np.where(speed > 0.0, speed, 1.0)), 1.0)
        v[:, :2] *= scale[:, None]
        x += h * v
    tool_force /= n_sub
