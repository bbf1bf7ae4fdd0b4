"""An arm's frames as ROS sees them: the /tf tree of its links and its robot description.

Each arm publishes its URDF's links under a prefix (``cutting_arm/link_0`` ...), as
``robot_state_publisher`` does with its ``frame_prefix``: the two arms come from the same
model and name their links alike, and frame names must be unique in one TF tree. The tree is

    world -> <arm>/link_0 (static: the base pose of the arm's parameters)
          -> <arm>/link_1 -> ... -> <arm>/link_7 -> <arm>/<tool frame>   (moving: /tf)

Each edge is the child's pose in its parent, T_parent_child = (T_world_parent)^-1 T_world_child,
from pinocchio's forward kinematics at q, so composing the edges from the world to the tool
gives the tool pose of :meth:`ArmModel.tool_pose` (to rounding).
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from arms_cell.model.robot import ArmModel

WORLD_FRAME = "world"


@dataclass(frozen=True)
class FrameTransform:
    """The pose of frame ``child`` in frame ``parent``: rotation (3x3) and translation (m)."""

    parent: str
    child: str
    rotation: np.ndarray
    translation: np.ndarray


class ArmFrames:
    """The frames of one arm's links and tool, named ``<prefix><URDF link name>``."""

    def __init__(self, model: ArmModel, prefix: str) -> None:
        self.model = model
        self.prefix = prefix
        self._data = model.model.createData()
        frames = model.model.frames
        self._bodies = [i for i, f in enumerate(frames) if f.type == pin.FrameType.BODY]
        # A body's parent frame is the joint that carries it, whose parent is the parent body.
        self._parents = {i: frames[frames[i].parentFrame].parentFrame for i in self._bodies}
        self._root = next(i for i in self._bodies if frames[i].parentJoint == 0 and frames[i].parentFrame == 0)

    def name(self, frame_id: int) -> str:
        return self.prefix + self.model.model.frames[frame_id].name

    @property
    def root(self) -> str:
        """The arm's base link frame (its URDF root link, prefixed)."""
        return self.name(self._root)

    @property
    def tool(self) -> str:
        return self.name(self.model.tool_id)

    def static(self) -> FrameTransform:
        """world -> base link: the base pose the model was placed at."""
        base = self.model.base
        return FrameTransform(WORLD_FRAME, self.root, base.rotation.copy(), base.translation.copy())

    def moving(self, q: np.ndarray) -> list[FrameTransform]:
        """Every link and tool frame in its parent link at joint positions ``q`` (rad), root first."""
        model, data = self.model.model, self._data
        pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
        # pinocchio folds the base pose into the first joint; the root link sits at the base.
        world_pose = {i: data.oMf[i] for i in self._bodies}
        world_pose[self._root] = self.model.base
        edges = []
        for child in self._bodies:
            if child == self._root:
                continue
            parent = self._parents[child]
            local = world_pose[parent].actInv(world_pose[child])
            edges.append(FrameTransform(self.name(parent), self.name(child), local.rotation.copy(),
                                        local.translation.copy()))
        return edges

    def description(self) -> str:
        """The arm's URDF with every link name (and every joint's parent and child) prefixed;
        joint names unchanged, as the arm's joint_states name them."""
        root = ElementTree.parse(self.model.urdf_path).getroot()
        for link in root.iter("link"):
            link.set("name", self.prefix + link.get("name", ""))
        for joint in root.iter("joint"):
            for end in ("parent", "child"):
                element = joint.find(end)
                if element is not None:
                    element.set("link", self.prefix + element.get("link", ""))
        return ElementTree.tostring(root, encoding="unicode", xml_declaration=True)


def compose(transforms: list[FrameTransform], target: str) -> tuple[np.ndarray, np.ndarray]:
    """The pose of ``target`` in the world from a set of edges (each child once): the
    product T_world_a T_a_b ... T_y_target along the chain of parents. Raises KeyError if
    the chain does not reach the world."""
    by_child = {t.child: t for t in transforms}
    rotation, translation = np.eye(3), np.zeros(3)
    frame = target
    while frame != WORLD_FRAME:
        edge = by_child[frame]
        rotation, translation = edge.rotation @ rotation, edge.rotation @ translation + edge.translation
        frame = edge.parent
    return rotation, translation
