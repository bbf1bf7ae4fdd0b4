"""The tissue: parameters, mesh choice, calibration of E, substeps, rest, gravity, pulling, links,
determinism."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from arms_cell.config.cell import cell_params
from arms_cell.config.files import flatten, read_parameter_file
from arms_cell.config.tissue import MeshParams, TissueParams
from arms_cell.errors import ConfigError
from arms_cell.resources import share_path
from arms_cell.sim import _kernels
from arms_cell.sim.lattice import (
    ELONGATION_BOUND,
    LatticeMesh,
    build_lattice,
    resolve_mesh,
    static_displacement,
    stiffness_matrix,
    worst_elongations,
)
from arms_cell.sim.lattice_tissue import STABILITY_MARGIN, LatticeTissue

DT = 1e-3  # s, the cell's control period
PULL = np.array([0.0, 100.0, 0.0])  # N, the paper's pulling force
CONFIG = str(share_path("config", "cell.yaml"))
CURVED = {"geometry": {"surface_curvature": 1.2}}  # too curved for 16 x 6 x 5 cells


def params(**groups) -> TissueParams:
    """The tissue's parameters from groups nested as under ``tissue:`` (the rest at defaults)."""
    return TissueParams.from_values(flatten(groups, "tissue."), "tissue")


def pull(tissue: LatticeTissue, duration: float, gain: float = 1e-2) -> np.ndarray:
    """Hold the coupling force at PULL with an admittance tool, v = gain (F_set − F); last force."""
    position = np.array(tissue.params.attachment.point)
    velocity = np.zeros(3)
    force = np.zeros(3)
    for _ in range(round(duration / DT)):
        force = tissue.step(DT, position, velocity)
        velocity = gain * (PULL - force)
        position = position + velocity * DT
    return force


def cut_all_passages(tissue: LatticeTissue) -> None:
    """Five passages along the guide line at its depth, z = 0.35 … 0.27 (Table II), just below."""
    geometry = tissue.params.geometry
    for passage, z in enumerate(np.linspace(geometry.top, geometry.table_height, 5)):
        tissue.lift_knife()
        for x in np.linspace(geometry.x_min - 0.01, geometry.x_max + 0.01, 200):
            tissue.cut([x, geometry.surface_y_at(x, z), z - 5e-4], passage)


def mean_y_displacement(tissue: LatticeTissue, muscle: str) -> float:
    nodes = tissue.muscle_nodes(muscle).ravel()
    return float((tissue.positions[nodes, 1] - tissue.nominal_positions[nodes, 1]).mean())


@pytest.fixture(scope="module")
def pulled_intact() -> LatticeTissue:
    tissue = LatticeTissue()
    pull(tissue, 0.5)
    return tissue


# ---------------------------------------------------------------- parameters


def test_config_file_holds_the_defaults() -> None:
    flat = read_parameter_file(CONFIG, "sim")
    assert TissueParams.from_values(flat, "tissue", CONFIG) == TissueParams.default()


@pytest.mark.parametrize(
    "groups, name",
    [
        ({"material": {"young_modulus": -1.0}}, "tissue.material.young_modulus"),
        ({"material": {"young_modulus": "soft"}}, "tissue.material.young_modulus"),
        ({"material": {"youngs_modulus": 5e4}}, "tissue.material.youngs_modulus"),
        ({"material": 3.0}, "tissue.material"),
        ({"bogus": 1}, "tissue.bogus"),
        ({"mesh": {"nodes_x": 2.5}}, "tissue.mesh.nodes_x"),
        ({"mesh": {"nodes_y": 1}}, "tissue.mesh.nodes_y"),
        ({"mesh": {"spacing": 0.0}}, "tissue.mesh.spacing"),
        ({"integration": {"kernel": "cuda"}}, "tissue.integration.kernel"),
        ({"attachment": {"point": [0.4, 0.28]}}, "tissue.attachment.point"),
        ({"geometry": {"x_max": 0.2}}, "tissue.geometry.x_max"),
        ({"geometry": {"outer_y_b": 0.21}}, "tissue.geometry.outer_y_b"),
        ({"table_friction": float("nan")}, "tissue.table_friction"),
    ],
)
def test_bad_parameters_name_the_parameter(groups, name) -> None:
    flat = flatten(groups, "tissue.")
    with pytest.raises(ConfigError) as info:
        cell_params(flat, {key: "my.yaml" for key in flat})
    assert info.value.name == name and info.value.source == "my.yaml"
    assert name in str(info.value)


def test_a_grip_off_muscle_b_is_refused() -> None:
    with pytest.raises(ConfigError) as info:
        LatticeTissue(params(attachment={"point": [0.40, 0.28, 0.45]}))
    assert info.value.name == "tissue.attachment.point"


# ---------------------------------------------------------------- mesh


def test_default_mesh_is_chosen_from_the_geometry_as_16_6_5() -> None:
    """Counts at 0 (the defaults) give the mesh the explicit defaults gave, to the bit."""
    default = TissueParams.default()
    assert (default.mesh.nodes_x, default.mesh.nodes_y, default.mesh.nodes_z) == (0, 0, 0)
    assert resolve_mesh(default.geometry, default.mesh) == LatticeMesh(16, (6, 6), 5)
    automatic, explicit = LatticeTissue(), LatticeTissue(params(mesh={"nodes_x": 16, "nodes_y": 6, "nodes_z": 5}))
    assert automatic.mesh == explicit.mesh and str(automatic.mesh) == "16 × 6 × 5"
    assert np.array_equal(automatic.nominal_positions, explicit.nominal_positions)
    assert np.array_equal(automatic.masses, explicit.masses)
    assert np.array_equal(automatic._rest_length, explicit._rest_length)


def test_curved_surface_gets_a_mesh_with_positive_springs_and_steps_stably() -> None:
    """Curvature 1.2 breaks the bound at 16 × 6 × 5 (and at every n_x × n_y × n_z shared by both
    muscles up to 60 × 16 × 16); the chosen mesh refines x and gives muscle A one more node across."""
    tissue = LatticeTissue(params(**CURVED))
    assert tissue.mesh == LatticeMesh(17, (7, 6), 5)
    for muscle, nodes in enumerate((tissue.muscle_nodes("A"), tissue.muscle_nodes("B"))):
        assert nodes.shape == tissue.mesh.shape(muscle)
        assert build_lattice(tissue.nominal_positions[nodes], 5e4).stiffness.min() > 0.0
    assert tissue.n_links == 17 * 5
    force = pull(tissue, 0.2)
    assert np.isfinite(tissue.positions).all() and np.abs(tissue.velocities).max() < 0.1
    assert 90.0 < force[1] < 110.0


def test_chosen_meshes_keep_every_cell_within_the_bound() -> None:
    """Random surfaces and spacings: the chosen counts keep q_α < 3 in every cell of both muscles,
    or the geometry is refused by name; counts already within the bound are kept as given."""
    rng = np.random.default_rng(0)
    chosen_meshes = 0
    for _ in range(16):
        geometry = params(geometry={"surface_curvature": rng.uniform(-1.5, 1.5),
                                    "surface_lean": rng.uniform(-0.3, 0.3)}).geometry
        mesh = MeshParams(spacing=rng.uniform(0.015, 0.03))
        try:
            chosen = resolve_mesh(geometry, mesh)
        except ConfigError as error:
            assert error.name.startswith("tissue.mesh.nodes_") and "spacing" in error.allowed
            continue
        assert worst_elongations(geometry, chosen).max() < ELONGATION_BOUND
        if chosen.nodes_y[0] == chosen.nodes_y[1]:
            given = MeshParams(chosen.nodes_x, chosen.nodes_y[0], chosen.nodes_z)
            assert resolve_mesh(geometry, given) == chosen
        chosen_meshes += 1
    assert chosen_meshes >= 8


def advised_meshes(allowed: str, given: MeshParams) -> list[MeshParams]:
    """The meshes a refusal's advice names: both ends of each range of one count changed alone
    (the others held as it says, the rest 0), and the all-0 choice."""
    zero = {"nodes_x": 0, "nodes_y": 0, "nodes_z": 0}
    meshes = []
    for count, ranges, held in re.findall(r"(nodes_[xyz]) (\d+(?: to \d+)?(?: or \d+(?: to \d+)?)*)(?: at ([^;]*))?",
                                          allowed):
        kept = {key: int(value) for key, value in re.findall(r"(nodes_[xyz]) = (\d+)", held)}
        for n in sorted({int(end) for piece in ranges.split(" or ") for end in piece.split(" to ")}):
            meshes.append(dataclasses.replace(given, **{**zero, **kept, count: n}))
    if "all three 0" in allowed:
        meshes.append(dataclasses.replace(given, **zero))
    return meshes


@pytest.mark.parametrize(
    "groups, name, advice",
    [
        ({"mesh": {"nodes_x": 16, "nodes_y": 3, "nodes_z": 5}}, "tissue.mesh.nodes_y",
         "nodes_y 6 at nodes_x = 16, nodes_z = 5"),
        ({"mesh": {"nodes_x": 30, "nodes_y": 6, "nodes_z": 5}}, "tissue.mesh.nodes_y",
         "nodes_x 16 to 17 at nodes_y = 6, nodes_z = 5"),
        ({**CURVED, "mesh": {"nodes_x": 16, "nodes_y": 6, "nodes_z": 5}}, "tissue.mesh.nodes_x",
         "all three 0 (chosen from the geometry, each muscle its own nodes_y: 17 × (7, 6) × 5)"),
        ({**CURVED, "mesh": {"nodes_x": 16, "nodes_z": 5}}, "tissue.mesh.nodes_x", "nodes_x 17 at nodes_z = 5"),
    ],
)
def test_explicit_counts_that_break_the_bound_are_refused_with_counts_that_work(groups, name, advice) -> None:
    tissue_params = params(**groups)
    with pytest.raises(ConfigError) as info:
        LatticeTissue(tissue_params)
    assert info.value.name == name and advice in info.value.allowed
    advised = advised_meshes(info.value.allowed, tissue_params.mesh)
    assert advised, info.value.allowed  # the advice names meshes, and each of them works
    for mesh in advised:
        chosen = resolve_mesh(tissue_params.geometry, mesh)
        assert worst_elongations(tissue_params.geometry, chosen).max() < ELONGATION_BOUND, (mesh, chosen)
    stated = re.search(r"all three 0 \(chosen from the geometry[^:]*: (.+?)\)(?: do)?$", info.value.allowed)
    if stated:  # the counts the all-0 choice is said to give are those it gives
        automatic = MeshParams(0, 0, 0, tissue_params.mesh.spacing)
        assert str(resolve_mesh(tissue_params.geometry, automatic)) == stated.group(1)


# ---------------------------------------------------------------- calibration of E


def test_lattice_block_in_uniaxial_tension_obeys_hooke() -> None:
    """F/δ = E A / L and lateral strain −ν ε with ν = 1/4, on a block of non-cubic cells.

    Each cell's springs reproduce the isotropic C exactly under uniform strain, and a
    rectangular block with roller ends under uniform traction is in a uniform state, so the
    lattice must match the closed form to round-off (1e-9), not merely to a discretisation error.
    """
    young = 5e4
    spacing = np.array([0.020, 0.022, 0.018])
    counts = (6, 8, 5)
    axes = [np.arange(n) * h for n, h in zip(counts, spacing)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    lattice = build_lattice(grid, young)
    x = grid.reshape(-1, 3)
    index = np.arange(x.shape[0]).reshape(counts)
    size = spacing * (np.array(counts) - 1)
    stress = 1000.0  # Pa along y
    tributary = np.ones(counts[0]) * spacing[0], np.ones(counts[2]) * spacing[2]
    for t in tributary:
        t[[0, -1]] *= 0.5
    load = np.zeros_like(x)
    load[index[:, -1, :].ravel(), 1] = stress * np.outer(*tributary).ravel()
    constrained = np.zeros_like(x, dtype=bool)
    constrained[index[:, 0, :].ravel(), 1] = True  # roller end
    constrained[index[0, 0, 0], [0, 2]] = True  # no rigid motion
    constrained[index[-1, 0, 0], 2] = True
    constrained[index[0, 0, -1], 0] = True
    u = static_displacement(x, lattice.node_a, lattice.node_b, lattice.stiffness, load, constrained)
    strain = u[index[:, -1, :], 1].mean() / size[1]
    force = stress * size[0] * size[2]
    area = size[0] * size[2]
    assert force / (strain * size[1]) == pytest.approx(young * area / size[1], rel=1e-9)
    lateral = u[index[-1, :, :], 0].mean() / size[0]
    assert lateral / strain == pytest.approx(-0.25, rel=1e-9)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_kernel_spring_forces_are_minus_k_u(backend) -> None:
    """The integrator's spring forces linearise to −K u (so the static test speaks for the dynamics)."""
    tissue = LatticeTissue()
    lattice_a = tissue.muscle_nodes("A").size
    grid = tissue.nominal_positions[:lattice_a].reshape(*tissue.muscle_nodes("A").shape, 3)
    lattice = build_lattice(grid, 5e4)
    x0 = grid.reshape(-1, 3)
    rest = np.linalg.norm(x0[lattice.node_b] - x0[lattice.node_a], axis=1)
    u = 1e-7 * np.random.default_rng(0).standard_normal(x0.shape)
    force = np.zeros_like(x0)
    tension = np.zeros(rest.size)
    kernel = _kernels.spring_forces if backend == "numba" else _kernels.spring_forces_numpy
    kernel(x0 + u, np.zeros_like(x0), lattice.node_a, lattice.node_b, lattice.stiffness,
           np.zeros(rest.size), rest, np.ones(rest.size, dtype=bool), force, tension)
    expected = -(stiffness_matrix(x0, lattice.node_a, lattice.node_b, lattice.stiffness) @ u.ravel())
    assert np.abs(force.ravel() - expected).max() < 1e-5 * np.abs(expected).max()


def test_sag_under_own_weight_matches_column_closed_form() -> None:
    """Released without preload on a frictionless table, muscle B's top sinks ρ g H² / (2E).

    Tolerance 5 %: the closed form is a laterally free column; here the bottom nodes stay on
    the table, which restrains the slight bowing that Poisson's ratio gives the top, and the
    aponeurosis couples B to A (measured: −2 %).
    """
    tissue = LatticeTissue(params(material={"gravity_preload": False}, table_friction=0.0,
                                  restraint={"stiffness": 0.0, "damping": 0.0}))  # a laterally free column
    for _ in range(600):
        tissue.step(DT)
    top = tissue.muscle_nodes("B")[:, :, -1].ravel()
    sag = (tissue.nominal_positions[top, 2] - tissue.positions[top, 2]).mean()
    p = tissue.params
    expected = p.material.density * p.gravity * p.geometry.height ** 2 / (2.0 * p.material.young_modulus)
    assert sag == pytest.approx(expected, rel=0.05)
    assert np.abs(tissue.velocities).max() < 1e-3  # settled


# ---------------------------------------------------------------- substeps


def test_default_tissue_takes_two_substeps_per_period() -> None:
    tissue = LatticeTissue()
    assert tissue.substeps(DT) == 2
    assert tissue.integration_note(DT) == ("lattice 16 × 6 × 5: 2 substeps of 0.5 ms per 1 ms period "
                                           "(max_substep 0.5 ms, stable below 0.58 ms)")


@pytest.mark.parametrize(
    "groups",
    [
        {"material": {"young_modulus": 1e5}},
        {"aponeurosis": {"stride_x": 2}},  # half the links, each twice as stiff
        {"material": {"young_modulus": 1e5}, "aponeurosis": {"stride_x": 2}},
        {"attachment": {"stiffness": 1e6}},
    ],
)
def test_stiffer_tissue_takes_more_substeps_and_stays_stable(groups) -> None:
    """The substep is the longest dividing the period within max_substep and 0.9 of the stable
    step; the tissue then stays finite and bounded under a tool dragging muscle B at 20 mm/s."""
    tissue = LatticeTissue(params(**groups))
    n = tissue.substeps(DT)
    longest = min(tissue.params.integration.max_substep, STABILITY_MARGIN * tissue.stable_substep)
    assert n > 2 and DT / n <= longest < DT / (n - 1)
    assert tissue.integration_note(DT).startswith(f"lattice 16 × 6 × 5: {n} substeps of")
    start = np.array(tissue.params.attachment.point)
    velocity = np.array([0.0, 0.02, 0.0])
    for i in range(200):
        force = tissue.step(DT, start + velocity * i * DT, velocity)
    assert np.isfinite(tissue.positions).all() and np.abs(tissue.velocities).max() < 0.05
    assert np.abs(tissue.positions - tissue.nominal_positions).max() < 0.01
    assert 0.0 < force[1] < 50.0


# ---------------------------------------------------------------- rest, stability, pulling


def test_intact_object_at_rest_stays_put_for_ten_seconds() -> None:
    """Gravity preload makes the nominal geometry an equilibrium: drift < 1 µm over 10 s."""
    tissue = LatticeTissue()
    point = tissue.params.attachment.point
    for _ in range(10_000):
        force = tissue.step(DT, point, np.zeros(3))
    assert np.abs(tissue.positions - tissue.nominal_positions).max() < 1e-6
    assert np.abs(force).max() < 1e-6
    assert tissue.n_intact == tissue.n_links and not tissue.break_events


def test_hundred_newton_pull_is_stable_and_held_by_intact_links(pulled_intact: LatticeTissue) -> None:
    tissue = pulled_intact
    x = tissue.positions
    assert np.isfinite(x).all() and np.abs(tissue.velocities).max() < 0.05
    assert x[:, 2].min() >= tissue.params.geometry.table_height - 1e-9
    assert tissue.step(DT, tissue.attachment_position(), np.zeros(3))[1] > 0.0
    assert 0.0 < mean_y_displacement(tissue, "B") < 0.015  # m: links and muscles stretch a little
    assert not tissue.break_events
    assert tissue.link_tension.max() < tissue.link_break_force


def test_cutting_every_link_lets_the_unrestrained_muscle_go(pulled_intact: LatticeTissue) -> None:
    """The paper's piece (no restraint of B): once every link is cut only friction holds B."""
    tissue = LatticeTissue(params(restraint={"stiffness": 0.0, "damping": 0.0}))
    cut_all_passages(tissue)
    assert tissue.n_intact == 0 and len(tissue.cut_events) == tissue.n_links
    assert {e.passage for e in tissue.cut_events} == set(range(5))
    assert tissue.damage.count() == 0
    force = pull(tissue, 0.5)
    assert np.isfinite(tissue.positions).all() and 0.0 < force[1] < 110.0  # B slides off: only friction holds
    opened = mean_y_displacement(tissue, "B")
    assert opened > 0.03 and opened > 3.0 * mean_y_displacement(pulled_intact, "B")
    assert abs(mean_y_displacement(tissue, "A")) < 2e-3  # A stays: fixed, and nothing pulls it


def test_overloaded_links_break_and_are_logged_apart_from_cuts() -> None:
    tissue = LatticeTissue(params(aponeurosis={"break_stress": 2000.0}))  # 0.6 N per link
    pull(tissue, 0.2)
    assert tissue.break_events and not tissue.cut_events
    broken = {e.link for e in tissue.break_events}
    assert tissue.n_intact == tissue.n_links - len(broken)
    assert all(e.tension > tissue.link_break_force for e in tissue.break_events)
    assert np.all(tissue.link_tension[sorted(broken)] == 0.0)


# ---------------------------------------------------------------- determinism, backends, read-outs


def _scripted_run(backend: str, face: str = "outer", slack: float = 0.0) -> LatticeTissue:
    tissue = LatticeTissue(params(integration={"kernel": backend},
                                  restraint={"face": face, "stiffness": 1.25e4, "damping": 6.25, "slack": slack}))
    geometry = tissue.params.geometry
    position = np.array(tissue.params.attachment.point)
    velocity = np.array([0.0, 0.02, 0.0])
    for i in range(150):
        tissue.step(DT, position + velocity * i * DT, velocity)
        x = geometry.x_min + 0.002 * i
        tissue.cut([x, geometry.surface_y_at(x, 0.33), 0.3295], passage=1)
    return tissue


def test_runs_are_deterministic() -> None:
    first, second = _scripted_run("numba"), _scripted_run("numba")
    assert np.array_equal(first.positions, second.positions)
    assert np.array_equal(first.velocities, second.velocities)
    assert np.array_equal(first.intact, second.intact) and first.cut_events == second.cut_events


@pytest.mark.parametrize(("face", "slack"), [("outer", 0.0), ("ends", 0.0), ("outer", 0.003)])
def test_numba_and_numpy_backends_agree(face: str, slack: float) -> None:
    """Springs, links, B's restraint (on either face, taut or with slack), grip and table."""
    fast, reference = _scripted_run("numba", face, slack), _scripted_run("numpy", face, slack)
    assert fast.restraint_nodes.size > 0
    assert np.array_equal(fast.intact, reference.intact)
    assert np.allclose(fast.positions, reference.positions, rtol=0.0, atol=1e-12)
    assert np.allclose(fast.velocities, reference.velocities, rtol=0.0, atol=1e-9)


def test_read_outs_at_rest() -> None:
    tissue = LatticeTissue()
    p = tissue.params
    assert tissue.n_nodes == 2 * 16 * 6 * 5 and tissue.n_links == 16 * 5
    ends = tissue.link_endpoints()
    assert ends.shape == (tissue.n_links, 2, 3)
    assert np.allclose(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1), p.geometry.gap)
    assert np.allclose(ends.mean(axis=1)[:, 1], p.geometry.surface_y_at(ends[:, 0, 0], ends[:, 0, 2]))
    cloud = tissue.link_node_cloud()
    assert cloud.shape == (2 * tissue.n_links, 4) and np.all(cloud[:, 3] == 1.0)
    np.testing.assert_array_equal(cloud[:, :3], ends.reshape(-1, 3))
    assert np.allclose(tissue.attachment_position(), p.attachment.point)
    assert tissue.fixed.sum() == 16 * 5 and np.all(tissue.positions[tissue.fixed, 1] == p.geometry.outer_y_a)
    assert tissue.masses.sum() == pytest.approx(p.material.density * 0.3 * 0.08 * (0.2 - p.geometry.gap), rel=0.01)
    tissue.cut([0.41, p.geometry.surface_y_at(0.41, 0.35), 0.3495])  # a column of links
    intact = tissue.link_node_cloud()[:, 3]
    assert 0 < tissue.n_intact < tissue.n_links and intact.sum() == 2 * tissue.n_intact
    np.testing.assert_array_equal(intact.reshape(-1, 2), np.repeat(tissue.intact[:, None], 2, axis=1))
    tissue.step(DT)
    tissue.reset()
    assert tissue.n_intact == tissue.n_links and tissue.time == 0.0 and not tissue.cut_events
    assert np.array_equal(tissue.positions, tissue.nominal_positions)


def test_step_rejects_bad_input() -> None:
    tissue = LatticeTissue()
    with pytest.raises(ValueError, match="dt"):
        tissue.step(0.0)
    with pytest.raises(ValueError, match="tool_pos"):
        tissue.step(DT, [0.4, 0.28])


# ---------------------------------------------------------------- the table: two-sided contact with friction


def _pull_one_node(kernel, on_table: bool, pull_up: float, pull_side: float, friction: float = 0.3) -> np.ndarray:
    """One 0.1 kg node on the table pulled for 0.1 s (half a period) by a soft tool coupling (k = 100 N/m) whose
    stretch gives ``pull_up`` and ``pull_side`` N at the start; returns the node's position."""
    mass, k, z_table, h = 0.1, 100.0, 0.27, 5e-4
    x = np.array([[0.0, 0.0, z_table]])
    v = np.zeros((1, 3))
    tool = np.array([pull_side / k, 0.0, z_table + pull_up / k])
    none = np.zeros(0, dtype=np.int64)
    for _ in range(200):
        kernel(x=x, v=v, mass=np.array([mass]), inv_mass=np.array([1.0 / mass]), gravity=9.81, drag=0.0,
               spring_a=none, spring_b=none, stiffness=np.zeros(0), damping=np.zeros(0), rest_length=np.zeros(0),
               active=np.zeros(0, dtype=np.bool_), tension=np.zeros(0), restraint_nodes=none,
               restraint_anchor=np.zeros((0, 3)), restraint_stiffness=np.zeros(0), restraint_damping=np.zeros(0),
               restraint_slack=0.0,
               attach_nodes=np.zeros(1, dtype=np.int64),
               attach_offset=np.zeros((1, 3)), attach_stiffness=np.array([k]), attach_damping=np.array([0.0]),
               tool_pos=tool, tool_vel=np.zeros(3), coupled=True, on_table=np.array([on_table]), z_table=z_table,
               friction=friction, h=h, n_sub=1, force=np.zeros((1, 3)), tool_force=np.zeros(3))
    return x[0]


@pytest.mark.parametrize("kernel", [_kernels.advance, _kernels.advance_numpy], ids=["numba", "numpy"])
def test_bottom_node_stays_on_the_table_under_an_upward_pull_and_slides_with_coulomb_friction(kernel) -> None:
    """5 N up on a 0.98 N node: held on the table (normal force 4 N down), so friction holds
    up to μ 4.0 = 1.2 N sideways: 1 N sticks, 2 N slides; a node not on the bottom face lifts."""
    held = _pull_one_node(kernel, True, pull_up=5.0, pull_side=1.0)
    assert held[2] == pytest.approx(0.27, abs=1e-12) and abs(held[0]) < 1e-6
    sliding = _pull_one_node(kernel, True, pull_up=5.0, pull_side=2.0)
    assert sliding[2] == pytest.approx(0.27, abs=1e-12) and sliding[0] > 1e-3
    assert _pull_one_node(kernel, False, pull_up=5.0, pull_side=0.0)[2] > 0.27 + 1e-3


def test_only_the_free_bottom_nodes_are_held_on_the_table() -> None:
    tissue = LatticeTissue()
    bottom = np.isclose(tissue.nominal_positions[:, 2], tissue.params.geometry.table_height)
    assert np.array_equal(tissue.on_table, bottom & ~tissue.fixed)


def test_muscle_b_moves_little_under_the_pull_while_its_links_hold(pulled_intact: LatticeTissue) -> None:
    """With its links intact the 100 N pull moves B a little along the pull, hardly across it
    (x), and its bottom stays on the table."""
    tissue = pulled_intact
    nodes = tissue.muscle_nodes("B").ravel()
    drift = tissue.positions[nodes] - tissue.nominal_positions[nodes]
    assert abs(drift[:, 0].mean()) < 1e-3 and 0.0 < drift[:, 1].mean() < 0.015
    bottom = tissue.on_table[nodes]
    assert np.all(tissue.positions[nodes[bottom], 2] == tissue.params.geometry.table_height)


def _pulled_apart(stiffness: float, face: str = "outer", duration: float = 0.8,
                  slack: float = 0.0) -> tuple[LatticeTissue, np.ndarray]:
    """Every link cut, no table friction, then the 100 N pull held for ``duration`` s; (tissue, last force)."""
    restraint = {"stiffness": stiffness, "damping": 5e-4 * stiffness, "face": face, "slack": slack}
    tissue = LatticeTissue(params(restraint=restraint, table_friction=0.0))
    tissue._sever(np.arange(tissue.n_links))
    return tissue, pull(tissue, duration)


@pytest.mark.parametrize("face", ["outer", "ends"])
def test_the_restraint_holds_b_apart_from_a_by_f_over_k(face: str) -> None:
    """With every link cut, B's restraint alone takes the steady pull: its tied face moves by
    F / K (the displacement weighted by the nodes' shares of the stiffness), and the force it
    exerts balances the pull (no friction here)."""
    stiffness = 12500.0
    tissue, force = _pulled_apart(stiffness, face)
    assert force[1] == pytest.approx(100.0, abs=0.5)
    tied = tissue.restraint_nodes
    share = tissue._restraint_stiffness / stiffness
    assert share.sum() == pytest.approx(1.0) and np.all(share > 0.0)
    moved = share @ (tissue.positions[tied] - tissue.nominal_positions[tied])
    assert moved[1] == pytest.approx(100.0 / stiffness, rel=0.02)
    assert abs(moved[0]) < 0.1 * moved[1]
    assert tissue.restraint_force()[1] == pytest.approx(-force[1], rel=0.02)


def test_a_slack_restraint_holds_b_beyond_its_slack() -> None:
    """With slack s the tethers take the pull once stretched past it: the tied face's nodes end
    about s + F / K from their anchors (each tether's share of K and of F alike), and the
    restraint balances the pull."""
    stiffness, slack = 12500.0, 0.01
    tissue, force = _pulled_apart(stiffness, slack=slack, duration=1.2)
    assert force[1] == pytest.approx(100.0, abs=0.5)
    tied = tissue.restraint_nodes
    distance = np.linalg.norm((tissue.positions[tied] - tissue.nominal_positions[tied])[:, :2], axis=1)
    share = tissue._restraint_stiffness / stiffness
    assert share @ distance == pytest.approx(slack + 100.0 / stiffness, rel=0.05)
    assert tissue.restraint_force()[1] == pytest.approx(-force[1], rel=0.02)


def test_restraint_tethers_pull_only_when_stretched_past_their_slack() -> None:
    """f = k (|d| − s) d / |d| − c v for |d| > s, else 0 (d = anchor − x in the table's plane)."""
    anchor = np.zeros((3, 3))
    x = np.array([[0.0, -0.004, 0.3], [0.003, -0.004, 0.1], [-0.006, 0.008, 0.0]])  # |d| = 4, 5, 10 mm
    v = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 5.0], [0.0, 2.0, 0.0]])
    k, c = np.array([100.0, 200.0, 300.0]), np.array([1.0, 2.0, 3.0])
    force = _kernels.restraint_forces(x, v, anchor, k, c, slack=0.005)
    assert np.array_equal(force[:2], np.zeros((2, 2)))  # within the slack (the second just at it)
    expected = 300.0 * (0.010 - 0.005) * np.array([0.6, -0.8]) - 3.0 * np.array([0.0, 2.0])
    assert np.allclose(force[2], expected, rtol=0.0, atol=1e-12)
    taut = _kernels.restraint_forces(x, v, anchor, k, c, slack=0.0)  # no slack: k d − c v, the linear tie
    assert np.allclose(taut, k[:, None] * (anchor - x)[:, :2] - c[:, None] * v[:, :2], rtol=0.0, atol=1e-12)


def test_the_default_restraint_keeps_the_last_links_from_being_dragged_away() -> None:
    """Why B is restrained by default (passage 5): with three links left, a free B slides along
    the 100 N pull until those links, stretched centimetres across the gap, and the table's
    friction balance it (about 10 cm off); with the default restraint the tethers take the
    pull and B stays within slack + F / K of its rest, its last links nearly unloaded."""
    default = TissueParams.default().restraint
    assert default.stiffness > 0.0
    shifts = {}
    for free in (True, False):
        tissue = LatticeTissue(params(restraint={"stiffness": 0.0, "damping": 0.0} if free else {}))
        levels = tissue.link_grid_shape[1]
        last = np.arange(tissue.n_links)[::levels][6:9]  # three table-level links mid-length
        tissue._sever(np.setdiff1d(np.arange(tissue.n_links), last))
        force = pull(tissue, 1.0)
        assert not tissue.break_events and np.all(tissue.intact[last])
        shifts[free] = mean_y_displacement(tissue, "B")
        if not free:
            assert force[1] == pytest.approx(PULL[1], abs=0.5)
            assert np.all(tissue.link_tension[last] < 0.2 * tissue.link_break_force)
    assert shifts[True] > 0.07
    assert shifts[False] < default.slack + PULL[1] / default.stiffness + 0.01


def test_without_the_restraint_b_slides_away_once_its_links_are_cut() -> None:
    """What the restraint is for: with K = 0 the same pull on the freed B makes it slide on
    (here, frictionless, more than 5 cm in 0.3 s, and still going), where K = 12.5 kN/m holds
    it about F / K = 8 mm off."""
    free, _ = _pulled_apart(0.0, duration=0.3)
    assert free.restraint_nodes.size == 0 and np.all(free.restraint_force() == 0.0)
    assert mean_y_displacement(free, "B") > 0.05
    assert free.velocities[free.muscle_nodes("B").ravel(), 1].mean() > 0.1
    held, _ = _pulled_apart(12500.0, duration=0.3)
    assert mean_y_displacement(held, "B") < 0.015


def test_restraint_shares_are_the_tied_face_areas() -> None:
    """k_i = K w_i, w_i the node's quarter of each quad around it: the outer face's corner
    nodes get a quarter of an interior node's share, its edge nodes half."""
    tissue = LatticeTissue(params(restraint={"stiffness": 1000.0, "damping": 10.0}))
    grid = tissue.muscle_nodes("B")
    assert np.array_equal(tissue.restraint_nodes, grid[:, -1, :].ravel())
    k = tissue._restraint_stiffness.reshape(grid.shape[0], grid.shape[2])
    assert k.sum() == pytest.approx(1000.0) and tissue._restraint_damping.sum() == pytest.approx(10.0)
    assert k[0, 0] == pytest.approx(k[1, 1] / 4, rel=0.05) and k[0, 2] == pytest.approx(k[1, 2] / 2, rel=0.05)
    ends = LatticeTissue(params(restraint={"stiffness": 1000.0, "face": "ends"}))
    assert set(ends.restraint_nodes) == set(grid[0].ravel()) | set(grid[-1].ravel())

