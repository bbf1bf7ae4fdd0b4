"""The sim's ground truth of each period (/sim/ground_truth), and its flat row.

On the wire it is an arms_cell_interfaces/msg/GroundTruth: the fields of :class:`GroundTruth`
by name, the step as the header's stamp, the positions as geometry_msgs/Point
(:meth:`GroundTruth.of_message` reads one). For tables of many periods (the report) a ground
truth is also a flat float row: its fields in order, a position taking three values (x, y, z);
:data:`COLUMNS` says where each lies.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from typing import Any

import numpy as np

from arms_cell.interfaces.stamps import step_of_stamp


@dataclass(frozen=True)
class GroundTruth:
    """What the simulator knows at the state of one step (for measuring, never for control)."""

    step: int
    guide_error: float  # m, the knife's signed xy distance to the true valley; NaN off the object
    links_intact: int
    pulling_speed: float  # m/s, of the pulling tool
    damage_events: int  # knife entries into a muscle so far
    links_cut: int
    links_broken: int
    torque_clamps_cutting: int  # commands with a joint clamped to its torque limit, cutting arm
    torque_clamps_pulling: int
    damage_max_depth: float  # m
    knife_position: tuple[float, float, float]  # m, world
    pulling_position: tuple[float, float, float]  # m, world: the pulling frame
    limit_crossings_cutting: int  # periods with a joint beyond its limit, cutting arm
    limit_crossings_pulling: int
    face_clearance: float = math.nan  # m, knife to the nearer face where the valley is wider than 2d; else NaN

    @classmethod
    def of_message(cls, msg: Any, dt: float) -> GroundTruth:
        """The ground truth of a GroundTruth message (rclpy's, or one a bag reader decoded: any
        object with its fields); the step is its stamp's."""
        kwargs: dict[str, Any] = {"step": step_of_stamp(msg.header.stamp, dt)}
        for f in dataclasses.fields(cls)[1:]:
            value = getattr(msg, f.name)
            kwargs[f.name] = (value.x, value.y, value.z) if f.name in _VECTORS else value
        return cls(**kwargs)

    def encode(self) -> list[float]:
        """The flat row (floats, positions flattened)."""
        data: list[float] = []
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in _VECTORS:
                data.extend(float(v) for v in value)
            else:
                data.append(float(value))
        return data

    @classmethod
    def decode(cls, data: list[float] | np.ndarray) -> GroundTruth:
        """The ground truth of a flat row (at least :data:`WIDTH` values)."""
        if len(data) < WIDTH:
            raise ValueError(f"ground truth row has {len(data)} values, {WIDTH} needed")
        kwargs = {}
        for f in dataclasses.fields(cls):
            column = COLUMNS[f.name]
            if f.name in _VECTORS:
                kwargs[f.name] = tuple(float(v) for v in data[column])
            elif f.type == "int":
                kwargs[f.name] = int(data[column])
            else:
                kwargs[f.name] = float(data[column])
        return cls(**kwargs)

    @property
    def guide_error_or_none(self) -> float | None:
        """The guide error, None off the object."""
        return None if math.isnan(self.guide_error) else self.guide_error

    @property
    def face_clearance_or_none(self) -> float | None:
        """The face clearance, None where the valley is narrow or off the object."""
        return None if math.isnan(self.face_clearance) else self.face_clearance


_VECTORS = {"knife_position", "pulling_position"}


def _columns() -> dict[str, int | slice]:
    columns: dict[str, int | slice] = {}
    index = 0
    for f in dataclasses.fields(GroundTruth):
        if f.name in _VECTORS:
            columns[f.name] = slice(index, index + 3)
            index += 3
        else:
            columns[f.name] = index
            index += 1
    return columns


#: Where each field lies in the flat row: an index, or a slice for a position.
COLUMNS: dict[str, int | slice] = _columns()
#: Values in a vector of this layout.
WIDTH = max(c.stop if isinstance(c, slice) else c + 1 for c in COLUMNS.values())
