"""The sim's ground truth of each period, and its wire format on /sim/ground_truth.

On the wire it is a std_msgs/Float64MultiArray whose layout label is :data:`LAYOUT_LABEL`
and whose data are the fields of :class:`GroundTruth` in order, a position taking three
values (x, y, z). Later layouts may append values; readers take the columns they know.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

LAYOUT_LABEL = "arms_cell/ground_truth/v1"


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

    def encode(self) -> list[float]:
        """The wire vector (floats, positions flattened)."""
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
        """The ground truth of a wire vector (at least :data:`WIDTH` values)."""
        if len(data) < WIDTH:
            raise ValueError(f"ground truth vector has {len(data)} values, {WIDTH} needed ({LAYOUT_LABEL})")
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


#: Where each field lies in the wire vector: an index, or a slice for a position.
COLUMNS: dict[str, int | slice] = _columns()
#: Values in a vector of this layout.
WIDTH = max(c.stop if isinstance(c, slice) else c + 1 for c in COLUMNS.values())
