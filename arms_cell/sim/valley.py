"""The true guide line, from the simulator's ground truth (for measuring, never for control).

The valley at height z is the midline between the two muscles' faces: the midpoints of the
aponeurosis links of the level nearest z. A cut link's midpoint is taken as it was when the
knife cut it (the scene keeps it), so the opening behind the knife does not move the line
the knife is judged against.
"""

from __future__ import annotations

import numpy as np


def true_guide_line(link_midpoints: np.ndarray, link_rest_z: np.ndarray, z: float) -> np.ndarray:
    """The midpoints (M, 3), ordered by x, of the links whose rest height is nearest ``z``."""
    level = np.isclose(link_rest_z, link_rest_z[np.argmin(np.abs(link_rest_z - z))])
    midpoints = link_midpoints[level]
    return midpoints[np.argsort(midpoints[:, 0])]


def xy_error_to_line(line: np.ndarray, point: np.ndarray) -> float | None:
    """Signed xy distance (m) from ``point`` to the polyline ``line`` (ordered by x):
    (y - y_line(x)) cos(atan(slope)); None when x lies outside the line."""
    xs, ys = line[:, 0], line[:, 1]
    x = float(point[0])
    if line.shape[0] < 2 or x < xs[0] or x > xs[-1]:
        return None
    segment = min(int(np.searchsorted(xs, x, side="right")) - 1, xs.size - 2)
    slope = (ys[segment + 1] - ys[segment]) / (xs[segment + 1] - xs[segment])
    y_line = ys[segment] + slope * (x - xs[segment])
    return float((point[1] - y_line) / np.sqrt(1.0 + slope * slope))
