"""The PyBullet soft-body backend: its mesh, its material against the closed form, rest, and
agreement with the default lattice on the same cutting scenario."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from arms_cell.config.files import flatten
from arms_cell.config.tissue import TissueParams
from arms_cell.errors import ConfigError
from arms_cell.sim.bullet_tissue import BulletTissue, CarriedSoftBody, deformable_world, load_soft_body
from arms_cell.sim.lattice import LatticeMesh, lumped_masses
from arms_cell.sim.lattice_tissue import LatticeTissue
from arms_cell.sim.tet_mesh import consistent_face_loads, face_triangles, grid_mesh, kuhn_tetrahedra, write_vtk
from arms_cell.sim.tissue_scenario import run_cutting_scenario

DT = 1e-3
COARSE = {"mesh": {"nodes_x": 8, "nodes_y": 4, "nodes_z": 3}, "attachment": {"radius": 0.04}}


def tissue_params(groups: dict) -> TissueParams:
    """The tissue's parameters from groups nested as under ``tissue:`` (the rest at defaults)."""
    return TissueParams.from_values(flatten(groups, "tissue."), "tissue")


def box_grid(counts: tuple[int, int, int], spacing: np.ndarray, origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    axes = [np.arange(n) * h for n, h in zip(counts, spacing)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1) + np.asarray(origin)


# ---------------------------------------------------------------- the mesh


def test_kuhn_mesh_fills_each_cell_and_is_conforming() -> None:
    """6 positive tetrahedra per cell, total volume = the box's; every inner face shared by two."""
    counts, spacing = (4, 3, 5), np.array([0.02, 0.03, 0.015])
    grid = box_grid(counts, spacing)
    points, tetrahedra = grid_mesh(grid)
    assert len(tetrahedra) == 6 * 3 * 2 * 4
    p = points[tetrahedra]
    volume = np.linalg.det(np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]], axis=-1)) / 6.0
    assert volume.min() > 0.0
    assert volume.sum() == pytest.approx(np.prod(spacing * (np.array(counts) - 1)), rel=1e-12)
    faces = np.sort(np.concatenate([tetrahedra[:, [0, 1, 2]], tetrahedra[:, [0, 1, 3]],
                                    tetrahedra[:, [0, 2, 3]], tetrahedra[:, [1, 2, 3]]]), axis=1)
    _, uses = np.unique(faces, axis=0, return_counts=True)
    boundary_quads = 2 * (3 * 2 + 3 * 4 + 2 * 4)
    assert set(uses) == {1, 2} and (uses == 1).sum() == 2 * boundary_quads
    assert kuhn_tetrahedra(counts).max() == np.prod(counts) - 1


def test_consistent_face_loads_sum_to_traction_times_area() -> None:
    grid = box_grid((3, 4, 3), np.array([0.02, 0.02, 0.03]))
    points, tetrahedra = grid_mesh(grid)
    on_face = np.isclose(points[:, 1], points[:, 1].max())
    loads = consistent_face_loads(points, face_triangles(tetrahedra, on_face), np.array([0.0, 500.0, 0.0]))
    assert loads[:, 1].sum() == pytest.approx(500.0 * 0.04 * 0.06, rel=1e-12)
    assert np.all(loads[~on_face] == 0.0)


def test_pybullet_keeps_the_node_order_of_the_vtk_file(tmp_path: Path) -> None:
    points, tetrahedra = grid_mesh(box_grid((3, 3, 2), np.array([0.02, 0.025, 0.03]), origin=(0.1, 0.2, 0.5)))
    client, _ = deformable_world(DT, 0.0, -1.0)
    body = client.loadSoftBody(str(write_vtk(tmp_path / "block.vtk", points, tetrahedra)), mass=1.0,
                               useNeoHookean=1, NeoHookeanMu=1e4, NeoHookeanLambda=1e4)
    loaded = np.array(client.getMeshData(body, -1, flags=pybullet.MESH_DATA_SIMULATION_MESH)[1])
    client.disconnect()
    assert np.array_equal(loaded, points)


# ---------------------------------------------------------------- material


@pytest.mark.slow
def test_pybullet_block_in_uniaxial_tension_obeys_hooke() -> None:
    """The lattice's static load test on PyBullet: F/δ = E A / L and lateral strain −ν ε, ν = 1/4.

    The same block (non-cubic cells) is pulled at both ends by the consistent loads of a
    uniform 250 Pa traction, in zero gravity, through the backend's carriers, with a node drag
    −α m v (α = 50/s) to settle it. Linear tetrahedra hold the uniform state exactly, so what
    remains is the Neo-Hookean energy's nonlinearity at 0.5 % strain and the settling:
    tolerance 2 %.
    """
    young, stress, drag = 5e4, 250.0, 50.0
    spacing, counts = np.array([0.020, 0.022, 0.018]), (4, 6, 4)
    grid = box_grid(counts, spacing, origin=(0.0, 0.0, 1.0))
    points, tetrahedra = grid_mesh(grid)
    mass = lumped_masses(grid, 1000.0)
    client, _ = deformable_world(DT, 0.0, -1.0)
    block = CarriedSoftBody(client, grid, mass, np.zeros(len(points), dtype=bool), young, 5e-4, 0.0, 1e-4)
    loads = np.zeros_like(points)
    for side, sign in ((points[:, 1].min(), -1.0), (points[:, 1].max(), 1.0)):
        on_face = np.isclose(points[:, 1], side)
        loads += consistent_face_loads(points, face_triangles(tetrahedra, on_face), np.array([0.0, sign * stress, 0.0]))
    x, v = points.copy(), np.zeros_like(points)
    for _ in range(1500):
        block.apply(loads - drag * mass[:, None] * v, x)
        client.stepSimulation()
        x_new = block.positions()
        x, v = x_new, (x_new - x) / DT
    client.disconnect()
    u = x - points
    size = spacing * (np.array(counts) - 1)
    index = np.arange(len(points)).reshape(counts)
    strain = (u[index[:, -1, :], 1].mean() - u[index[:, 0, :], 1].mean()) / size[1]
    assert stress / strain == pytest.approx(young, rel=0.02)
    lateral = (u[index[-1], 0].mean() - u[index[0], 0].mean()) / size[0]
    assert lateral / strain == pytest.approx(-0.25, rel=0.02)
    assert np.abs(v).max() < 1e-4  # settled


# ---------------------------------------------------------------- the object at rest


@pytest.fixture(scope="module")
def coarse() -> BulletTissue:
    return BulletTissue(tissue_params(COARSE))


@pytest.mark.slow
def test_settled_object_stays_at_rest_under_its_grip(coarse: BulletTissue) -> None:
    """After settling (1 s, then 0.25 s gripped): < 10 µm drift over 0.3 s, nodes slower than
    0.1 mm/s, grip force < 0.1 N. The lattice holds 1 µm over 10 s; here the carriers' friction
    contacts creep at the µm level for a while (measured: 5.5 µm, the last slips about 1.2 s
    after release).

    The settled sag of muscle B's top is ρ g H² / (2E) within 35 %: the closed form is a free
    column, the mesh is two cells high with B tied to A and sitting on rigid carriers.
    """
    tissue = coarse
    point = np.array(tissue.params.attachment.point)
    for _ in range(250):
        tissue.step(DT, point, np.zeros(3))
    start = tissue.positions
    for _ in range(300):
        force = tissue.step(DT, point, np.zeros(3))
    assert np.abs(tissue.positions - start).max() < 1e-5
    assert np.abs(tissue.velocities).max() < 1e-4
    assert np.linalg.norm(force) < 0.1
    assert tissue.n_intact == tissue.n_links and not tissue.break_events
    p = tissue.params
    top = tissue.muscle_nodes("B")[:, :, -1].ravel()
    sag = (tissue.nominal_positions[top, 2] - start[top, 2]).mean()
    expected = p.material.density * p.gravity * p.geometry.height ** 2 / (2.0 * p.material.young_modulus)
    assert sag == pytest.approx(expected, rel=0.35)
    bottom = tissue.muscle_nodes("B")[:, :, 0].ravel()
    assert start[bottom, 2].min() > p.geometry.table_height - 1e-4  # on the table, not in it


def test_coarse_counts_are_taken_as_given_and_stepped_once_per_period(coarse: BulletTissue) -> None:
    """8 × 4 × 3 cells are too elongated for the lattice's springs, not for PyBullet's tetrahedra."""
    assert coarse.mesh == LatticeMesh(8, (4, 4), 3) and coarse.substeps(DT) == 1
    assert coarse.integration_note(DT).startswith("pybullet 8 × 4 × 3: ")
    with pytest.raises(ConfigError, match="tissue.mesh.nodes_x"):
        LatticeTissue(tissue_params(COARSE))


@pytest.mark.slow
def test_bad_step_input_is_refused(coarse: BulletTissue) -> None:
    with pytest.raises(ValueError, match="time step"):
        coarse.step(2e-3)
    with pytest.raises(ValueError, match="tool_pos"):
        coarse.step(DT, [0.4, float("nan"), 0.35])


def test_a_world_that_is_not_deformable_is_refused() -> None:
    client = BulletClient(connection_mode=pybullet.DIRECT)  # the ordinary rigid world
    grid = box_grid((2, 2, 2), np.array([0.02, 0.02, 0.02]))
    with pytest.raises(ConfigError, match="RESET_USE_DEFORMABLE_WORLD"):
        load_soft_body(client, grid, 1e-3, 5e4, 0.0, 0.3, 1e-4)
    client.disconnect()


# ---------------------------------------------------------------- agreement with the lattice


@pytest.mark.slow
def test_same_scenario_agrees_with_the_lattice() -> None:
    """Pull at 100 N, cut the top links, hold: both backends on the 13 × 5 × 4 mesh, the bottom
    only kept from going below the table (PyBullet's soft bodies cannot be held in its plane).

    Bounds: guide-line drift and valley opening within 25 %, grip travel within 40 %, the
    same links cut and none broken. They are the size of the discretisation error itself:
    the lattice alone changes by 2 % (drift), 24 % (opening) and 35 % (grip travel) between
    this mesh and the default 16 × 6 × 5 (benchmarks/bench_backends.py); the backends
    differed by 11 %, 1 % and 22 % when measured.
    """
    mesh = {"mesh": {"nodes_x": 13, "nodes_y": 5, "nodes_z": 4}, "table_contact": "one_sided"}  # what PyBullet does
    lattice = run_cutting_scenario(LatticeTissue(tissue_params(mesh)))
    soft = run_cutting_scenario(BulletTissue(tissue_params({**mesh, "pybullet": {"settle_time": 0.3}})))
    assert soft.guide_line_drift_m == pytest.approx(lattice.guide_line_drift_m, rel=0.25)
    assert soft.valley_opening_m == pytest.approx(lattice.valley_opening_m, rel=0.25)
    assert soft.grip_displacement_m == pytest.approx(lattice.grip_displacement_m, rel=0.40)
    assert soft.links_cut == lattice.links_cut == lattice.top_links
    assert soft.links_broken == lattice.links_broken == 0
    assert soft.pulling_force_n == pytest.approx(100.0, abs=1.0)
