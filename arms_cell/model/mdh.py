"""The LWR description (MDH table, dynamics, limits, tools) read from ``config/lwr4.yaml``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from arms_cell.errors import ModelFileError
from arms_cell.resources import share_path

N_JOINTS = 7


def rot_x(angle: float) -> np.ndarray:
    """Rotation matrix about x by ``angle`` (rad)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


@dataclass(frozen=True)
class Tool:
    """A tool on joint 7: its frame name, offset r_7 (m) along z_7, and lumped mass (kg).

    A camera also names its body frame ``body_frame`` (REP 103 body: x forward along z_7,
    y left, z up) at the offset r_7, with the tool frame its optical frame at the same point
    (REP 103 optical: z forward, x right, y down), and the size of its body ``box`` (m, along
    the body frame's x, y, z; the box lies behind the optical centre, between it and the flange).
    """

    name: str
    urdf: str
    frame: str
    r7: float
    mass: float
    body_frame: str | None = None
    box: tuple[float, ...] | None = None


@dataclass(frozen=True)
class LinkInertia:
    """Mass (kg), centre of mass (m) and inertia about it (kg m^2), in MDH frame j."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class ArmDescription:
    """Everything needed to write the LWR URDF."""

    alpha: np.ndarray
    d: np.ndarray
    r: np.ndarray  # r_1..r_6; r_7 is the tool's offset
    links: tuple[LinkInertia, ...]
    position_limit: np.ndarray  # rad
    velocity_limit: np.ndarray  # rad/s
    effort_limit: np.ndarray  # N m
    joint_damping: float
    tools: dict[str, Tool]


def _array(doc: dict, key: str, path: Path, shape: tuple[int, ...]) -> np.ndarray:
    try:
        value = np.asarray(doc[key], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(str(path), f"'{key}' missing or not numeric") from exc
    if value.shape != shape:
        raise ModelFileError(str(path), f"'{key}' has shape {value.shape}, expected {shape}")
    return value


def load_description(path: str | Path | None = None) -> ArmDescription:
    """Read the arm description; standard-DH dynamics are moved into the MDH frames.

    Corke's standard-DH frame j is MDH frame j followed by Rot_x(alpha_{j+1}) (alpha_8 = 0)
    when every d_j = 0, as for the LWR. So c_mdh = R c_std and I_mdh = R I_std R^T.
    """
    path = Path(path) if path is not None else share_path("config", "lwr4.yaml")
    if not path.is_file():
        raise ModelFileError(str(path), "arm description not found")
    try:
        doc = yaml.safe_load(path.read_text())
        mdh, dyn, lim, tools = doc["mdh"], doc["dynamics_standard_dh"], doc["limits"], doc["tools"]
    except (yaml.YAMLError, KeyError, TypeError) as exc:
        raise ModelFileError(str(path), f"malformed arm description: {exc}") from exc
    alpha = _array(mdh, "alpha", path, (N_JOINTS,))
    d = _array(mdh, "d", path, (N_JOINTS,))
    if np.any(d != 0.0):
        raise ModelFileError(str(path), "the standard-DH to MDH inertia transfer assumes d = 0")
    r = _array(mdh, "r", path, (N_JOINTS - 1,))
    mass = _array(dyn, "mass", path, (N_JOINTS,))
    com = _array(dyn, "com", path, (N_JOINTS, 3))
    inertia = _array(dyn, "inertia_diagonal", path, (N_JOINTS, 3))
    alpha_next = np.append(alpha[1:], 0.0)
    links = []
    for j in range(N_JOINTS):
        rotation = rot_x(alpha_next[j])
        links.append(
            LinkInertia(
                mass=float(mass[j]),
                com=rotation @ com[j],
                inertia=rotation @ np.diag(inertia[j]) @ rotation.T,
            )
        )
    try:
        tool_map = {
            name: Tool(name, str(t["urdf"]), str(t["frame"]), float(t["r7"]), float(t["mass"]),
                       str(t["body_frame"]) if "body_frame" in t else None,
                       tuple(float(v) for v in t["box"]) if "box" in t else None)
            for name, t in tools.items()
        }
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(str(path), f"malformed tool entry: {exc}") from exc
    for name, tool in tool_map.items():
        if (tool.body_frame is None) != (tool.box is None) or (tool.box is not None and len(tool.box) != 3):
            raise ModelFileError(str(path), f"tool '{name}': a camera gives both body_frame and box [x, y, z]")
    return ArmDescription(
        alpha=alpha,
        d=d,
        r=r,
        links=tuple(links),
        position_limit=np.deg2rad(_array(lim, "position_deg", path, (N_JOINTS,))),
        velocity_limit=np.deg2rad(_array(lim, "velocity_deg_s", path, (N_JOINTS,))),
        effort_limit=_array(lim, "effort", path, (N_JOINTS,)),
        joint_damping=float(doc.get("joint_damping", 0.0)),
        tools=tool_map,
    )
