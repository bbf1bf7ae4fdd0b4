"""The true valley, from the simulator's ground truth (for measuring, never for control).

Definition (one, used for every figure of tracking error). During passage k at depth z_k,
let 𝓛_k be the aponeurosis links that were intact when the passage began, and among them
take the level (the links of one row of the lattice along x) whose *current* mean height is
nearest z_k. Each of its links j has a node a_j on muscle A's cutting face and b_j on B's,
at their current positions (cut or not: a cut link's nodes are where the faces are now).
Ordered by x, the a_j and the b_j are two polylines in the xy plane,

    y_A(x) (A's face) and y_B(x) (B's face), piecewise linear between the nodes,

and at the knife's current x the valley is their midline

    y_v(x) = (y_A(x) + y_B(x)) / 2,   slope s = (y_A'(x) + y_B'(x)) / 2.

The knife at (x, y) is judged by its signed xy distance to that midline (> 0 toward B)

    e = (y − y_v(x)) / √(1 + s²)

and, where the valley has opened wider than g = 2d (d the cutting tolerance of (4)-(6)) so
that being off the midline does not mean being in a muscle, also by its clearance to the
nearer face,

    c = min(y − y_A(x), y_B(x) − y) / √(1 + s²)   (< 0: the knife is inside a muscle).

Both are undefined (None) where x is outside either face's span of nodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ValleyReading:
    """The knife against the true valley at its x (m)."""

    error: float  # e: signed xy distance to the midline, > 0 toward muscle B
    gap: float  # y_B(x) − y_A(x)
    clearance: float | None  # c: distance to the nearer face where gap > 2d, else None


def level_of_passage(link_levels: np.ndarray, link_heights: np.ndarray, at_start: np.ndarray,
                     depth: float) -> np.ndarray:
    """(L,) bool: the links of the level nearest ``depth`` (m) by current mean height, among
    those intact at the passage's start (``at_start``); all False if none was intact.

    ``link_levels`` (L,) int is each link's row of the lattice, ``link_heights`` (L,) its
    current height (m).
    """
    levels = np.unique(link_levels[at_start])
    if levels.size == 0:
        return np.zeros_like(at_start)
    heights = np.array([link_heights[at_start & (link_levels == level)].mean() for level in levels])
    return at_start & (link_levels == levels[np.argmin(np.abs(heights - depth))])


def _polyline_at(points: np.ndarray, x: float) -> tuple[float, float] | None:
    """(y, dy/dx) of the xy polyline through ``points`` (M, ≥2) sorted by x at ``x``; None outside."""
    points = points[np.argsort(points[:, 0])]
    xs, ys = points[:, 0], points[:, 1]
    if xs.size < 2 or x < xs[0] or x > xs[-1]:
        return None
    segment = min(int(np.searchsorted(xs, x, side="right")) - 1, xs.size - 2)
    slope = (ys[segment + 1] - ys[segment]) / (xs[segment + 1] - xs[segment])
    return float(ys[segment] + slope * (x - xs[segment])), float(slope)


def read_valley(face_a: np.ndarray, face_b: np.ndarray, knife: np.ndarray, wide_gap: float) -> ValleyReading | None:
    """The knife at ``knife`` (m) against the valley between the face nodes ``face_a`` and
    ``face_b`` ((M, 3) each, m, any order) of one level (module docstring; ``wide_gap`` = 2d, m)."""
    x, y = float(knife[0]), float(knife[1])
    on_a, on_b = _polyline_at(face_a, x), _polyline_at(face_b, x)
    if on_a is None or on_b is None:
        return None
    (y_a, slope_a), (y_b, slope_b) = on_a, on_b
    slope = 0.5 * (slope_a + slope_b)
    scale = 1.0 / np.sqrt(1.0 + slope * slope)
    gap = y_b - y_a
    clearance = float(min(y - y_a, y_b - y) * scale) if gap > wide_gap else None
    return ValleyReading(float((y - 0.5 * (y_a + y_b)) * scale), float(gap), clearance)
