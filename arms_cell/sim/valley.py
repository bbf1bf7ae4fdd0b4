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

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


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

    ``link_levels`` (L,) int is each link's row of the lattice (0, 1, …), ``link_heights`` (L,)
    its current height (m). Ties go to the lower row.
    """
    levels = np.asarray(link_levels, dtype=np.int64)
    at_start = np.asarray(at_start, dtype=np.bool_)
    level = _nearest_level(levels, np.asarray(link_heights, dtype=float), at_start, float(depth))
    return at_start & (levels == level)


@njit(cache=True)
def _nearest_level(link_levels: np.ndarray, link_heights: np.ndarray, at_start: np.ndarray, depth: float) -> int:
    """The row whose links intact at the start have the mean height nearest ``depth`` (−1: none)."""
    n_levels = link_levels.max() + 1 if link_levels.size else 0
    sums, counts = np.zeros(n_levels), np.zeros(n_levels, dtype=np.int64)
    for j in range(link_levels.size):
        if at_start[j]:
            sums[link_levels[j]] += link_heights[j]
            counts[link_levels[j]] += 1
    best, best_gap = -1, math.inf
    for level in range(n_levels):
        if counts[level] > 0:
            gap = abs(sums[level] / counts[level] - depth)
            if gap < best_gap:
                best, best_gap = level, gap
    return best


@njit(cache=True)
def _polyline_at(points: np.ndarray, x: float) -> tuple[bool, float, float]:
    """(defined, y, dy/dx) of the xy polyline through ``points`` (M, ≥2), in x order, at ``x``;
    not defined outside its span."""
    order = np.argsort(points[:, 0], kind="mergesort")
    xs, ys = points[order, 0], points[order, 1]
    if xs.size < 2 or x < xs[0] or x > xs[-1]:
        return False, 0.0, 0.0
    segment = min(np.searchsorted(xs, x, side="right") - 1, xs.size - 2)
    slope = (ys[segment + 1] - ys[segment]) / (xs[segment + 1] - xs[segment])
    return True, ys[segment] + slope * (x - xs[segment]), slope


@njit(cache=True)
def _valley_at(face_a: np.ndarray, face_b: np.ndarray, x: float, y: float,
               wide_gap: float) -> tuple[bool, float, float, float]:
    """(defined, e, gap, c) of :func:`read_valley` (c NaN where the gap is not wider than 2d)."""
    on_a, y_a, slope_a = _polyline_at(face_a, x)
    on_b, y_b, slope_b = _polyline_at(face_b, x)
    if not (on_a and on_b):
        return False, 0.0, 0.0, 0.0
    slope = 0.5 * (slope_a + slope_b)
    scale = 1.0 / math.sqrt(1.0 + slope * slope)
    gap = y_b - y_a
    clearance = min(y - y_a, y_b - y) * scale if gap > wide_gap else math.nan
    return True, (y - 0.5 * (y_a + y_b)) * scale, gap, clearance


def read_valley(face_a: np.ndarray, face_b: np.ndarray, knife: np.ndarray, wide_gap: float) -> ValleyReading | None:
    """The knife at ``knife`` (m) against the valley between the face nodes ``face_a`` and
    ``face_b`` ((M, 3) each, m, any order) of one level (module docstring; ``wide_gap`` = 2d, m)."""
    defined, error, gap, clearance = _valley_at(np.asarray(face_a, dtype=float), np.asarray(face_b, dtype=float),
                                                float(knife[0]), float(knife[1]), float(wide_gap))
    if not defined:
        return None
    return ValleyReading(error, gap, None if math.isnan(clearance) else clearance)


def midline_at(face_a: np.ndarray, face_b: np.ndarray, x: float) -> float | None:
    """y_v(x) of the module docstring (m): the midline of the faces' nodes ((M, 3) each, m, any
    order) at ``x`` (m); None outside either face's span."""
    on_a, y_a, _ = _polyline_at(np.asarray(face_a, dtype=float), float(x))
    on_b, y_b, _ = _polyline_at(np.asarray(face_b, dtype=float), float(x))
    return 0.5 * (y_a + y_b) if on_a and on_b else None
