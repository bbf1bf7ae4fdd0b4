"""The arms' /tf tree and robot descriptions, and the muscles' surface triangles (no ROS graph)."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree

import numpy as np
import pinocchio as pin
import pytest

from arms_cell.config.cell import ARM_NAMES, CellParams
from arms_cell.model.arms import load_arm
from arms_cell.model.frames import WORLD_FRAME, ArmFrames, FrameTransform, compose
from arms_cell.sim.lattice import boundary_triangles
from arms_cell.sim.lattice_tissue import LatticeTissue

PARAMS = CellParams()


@pytest.fixture(scope="module", params=ARM_NAMES)
def arm_frames(request) -> ArmFrames:
    return ArmFrames(load_arm(PARAMS.arm(request.param)), f"{request.param}/")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_composing_the_tree_from_the_world_gives_the_tool_pose(arm_frames: ArmFrames, seed: int) -> None:
    model = arm_frames.model
    q = np.random.default_rng(seed).uniform(model.limits.lower, model.limits.upper)
    edges = [arm_frames.static(), *arm_frames.moving(q)]
    rotation, position = compose(edges, arm_frames.tool)
    expected_rotation, expected_position = model.tool_pose(q)
    np.testing.assert_allclose(rotation, expected_rotation, atol=1e-12)
    np.testing.assert_allclose(position, expected_position, atol=1e-12)


def test_every_edge_is_a_rigid_motion_and_each_frame_has_one_parent(arm_frames: ArmFrames) -> None:
    edges = [arm_frames.static(), *arm_frames.moving(np.zeros(7))]
    children = [e.child for e in edges]
    assert len(children) == len(set(children)) == 9  # link_0 .. link_7 and the tool
    assert edges[0].parent == WORLD_FRAME and edges[0].child == arm_frames.root
    for edge in edges:
        np.testing.assert_allclose(edge.rotation @ edge.rotation.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(edge.rotation) == pytest.approx(1.0)
        assert edge.parent in {WORLD_FRAME, *children}


def test_a_joint_turns_only_the_frames_beyond_it(arm_frames: ArmFrames) -> None:
    """Each edge is the child in its parent: moving joint 4 changes only link_3 -> link_4."""
    q = np.zeros(7)
    before = {e.child: e for e in arm_frames.moving(q)}
    q[3] = 0.7
    after = {e.child: e for e in arm_frames.moving(q)}
    changed = [c for c in before if not np.allclose(before[c].rotation, after[c].rotation)]
    assert changed == [f"{arm_frames.prefix}link_4"]
    angle = np.arccos((np.trace(before[changed[0]].rotation.T @ after[changed[0]].rotation) - 1) / 2)
    assert angle == pytest.approx(0.7)


def test_the_description_is_the_arms_urdf_with_prefixed_links(arm_frames: ArmFrames) -> None:
    text = arm_frames.description()
    described = pin.buildModelFromXML(text)
    model = arm_frames.model
    assert [described.names[i] for i in range(1, described.njoints)] == model.joint_names
    root = ElementTree.fromstring(text)
    links = [link.get("name") for link in root.iter("link")]
    assert links and all(name.startswith(arm_frames.prefix) for name in links)
    tree_frames = {arm_frames.root} | {e.child for e in arm_frames.moving(np.zeros(7))}
    assert set(links) == tree_frames  # every link of the description has its frame on /tf
    assert len(list(root.iter("visual"))) >= 8  # viewers see every link
    q = np.linspace(-0.5, 0.5, 7)
    data = described.createData()
    pin.framesForwardKinematics(described, data, q)
    tool = data.oMf[described.getFrameId(arm_frames.tool)]
    base = model.base
    np.testing.assert_allclose((base * tool).translation, model.tool_pose(q)[1], atol=1e-12)


def test_compose_names_a_frame_off_the_tree() -> None:
    edge = FrameTransform(WORLD_FRAME, "a", np.eye(3), np.zeros(3))
    with pytest.raises(KeyError):
        compose([edge], "b")


@pytest.mark.parametrize("shape", [(2, 2, 2), (4, 3, 5), (16, 6, 5)])
def test_boundary_triangles_cover_the_six_faces_with_outward_normals(shape: tuple[int, int, int]) -> None:
    nx, ny, nz = shape
    index = np.arange(nx * ny * nz).reshape(shape)
    grid = np.stack(np.meshgrid(*(np.linspace(0, 1, n) * (1 + a) for a, n in enumerate(shape)), indexing="ij"),
                    axis=-1).reshape(-1, 3)
    grid += np.random.default_rng(3).normal(0.0, 0.01, grid.shape)  # a perturbed box
    triangles = boundary_triangles(index)
    assert len(triangles) == 4 * ((nx - 1) * (ny - 1) + (nx - 1) * (nz - 1) + (ny - 1) * (nz - 1))
    corners = grid[triangles]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    outward = np.einsum("ij,ij->i", normals, corners.mean(axis=1) - grid.mean(axis=0))
    assert (outward > 0).all()
    # a closed surface: the area vectors sum to zero, and every edge is shared by two triangles
    np.testing.assert_allclose(normals.sum(axis=0), 0.0, atol=1e-12)
    edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    assert (np.unique(edges, axis=0, return_counts=True)[1] == 2).all()
    interior = set(index[1:-1, 1:-1, 1:-1].ravel().tolist())
    assert not interior & set(triangles.ravel().tolist())


def test_a_muscles_surface_follows_its_nodes() -> None:
    tissue = LatticeTissue(PARAMS.tissue)
    for muscle in ("A", "B"):
        triangles = tissue.surface_triangles(muscle)
        nodes = tissue.muscle_nodes(muscle)
        assert set(triangles.ravel().tolist()) <= set(nodes.ravel().tolist())
        corners = tissue.positions[triangles].reshape(-1, 3)
        all_nodes = tissue.positions[nodes.ravel()]
        np.testing.assert_array_equal(corners.min(axis=0), all_nodes.min(axis=0))
        np.testing.assert_array_equal(corners.max(axis=0), all_nodes.max(axis=0))
