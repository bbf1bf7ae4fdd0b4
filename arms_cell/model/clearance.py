"""How far apart two arms' links are: each link a capsule about the segment between consecutive
points of its chain (joint origins, tool point; :meth:`ArmModel.link_points`), of the joint
housings' radius."""

from __future__ import annotations

import numpy as np


def segment_distances(a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray) -> np.ndarray:
    """Shortest distances (m) between segments [a0, a1] and [b0, b1], broadcast over leading axes.

    The closest points a0 + s u, b0 + t w minimise |r + s u - t w|², r = a0 - b0, over [0, 1]²:
    s from the unconstrained optimum clamped, t from s, then s again from the clamped t
    (Ericson, Real-Time Collision Detection, 5.1.9); a zero-length segment is a point.
    """
    u, w, r = a1 - a0, b1 - b0, a0 - b0
    uu, ww, uw = (u * u).sum(-1), (w * w).sum(-1), (u * w).sum(-1)
    ur, wr = (u * r).sum(-1), (w * r).sum(-1)
    tiny = 1e-18
    denominator = uu * ww - uw**2
    s = np.where(denominator > tiny, np.clip((uw * wr - ww * ur) / np.maximum(denominator, tiny), 0.0, 1.0), 0.0)
    t = np.where(ww > tiny, np.clip((uw * s + wr) / np.maximum(ww, tiny), 0.0, 1.0), 0.0)
    s = np.where(uu > tiny, np.clip((uw * t - ur) / np.maximum(uu, tiny), 0.0, 1.0), 0.0)
    gap = r + s[..., None] * u - t[..., None] * w
    return np.sqrt((gap * gap).sum(-1))


def link_clearance(points_a: np.ndarray, points_b: np.ndarray, radius: float) -> float:
    """The smallest gap (m; negative: overlap) between the capsules of radius ``radius`` (m) about
    the links of chain A (points (N, 3)) and those of chain B ((M, 3))."""
    a0, a1 = points_a[:-1, None, :], points_a[1:, None, :]
    b0, b1 = points_b[None, :-1, :], points_b[None, 1:, :]
    return float(segment_distances(a0, a1, b0, b1).min() - 2.0 * radius)
