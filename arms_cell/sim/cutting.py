"""The knife: cutting of aponeurosis links (§II-C, eqs. (3)–(6)) and muscle-damage detection.

A link a = (a1, a2), a_i = [x_i, y_i, z_i], is cut by the knife tip p_c = [x_c, y_c, z_c] when

(3)    z_c ≤ min(z1, z2) + e                              (the knife comes from +z)
(4)(5) x_c, y_c inside the xy bounding box of a1a2, grown by d on every side
(6)    |(y2 − y1)(x2 − x_c) − (y2 − y_c)(x2 − x1)| / |a2 − a1|_xy < d

(6) is the paper's test with its slip corrected (y_c for y_k, the absolute value) and
normalised by the segment's xy length, so that it is the xy distance (m) from the tip to the
line a1a2 and d is a distance in metres. The box is grown by d because a link that runs
straight across the valley has min(x) = max(x): without the margin (4) could never hold. A
link that is a point in xy (a1 above a2) is cut anywhere in its grown box (a square of
half-side d around the point). ``e`` (the edge allowance, 0 in the paper) lets a tip that is
up to e above a link's lower node still sever it: the aponeurosis has a thickness, and the
deepest links lie on the table, which the knife must not go below.

The knife moves in discrete steps. So that a fast knife cannot jump over a link, the test is
applied along the path of the tip during the step, sampled every d/2 or less (3D distance,
current tip included, previous one excluded: it was tested at the previous step). Every
sample is a position the knife really passed, so the swept test adds no false cut; it can
miss only a path whose chord through a link's acceptance region (the strip of half-width d
around the segment, clipped by the grown box) is shorter than d/2, i.e. a graze of a corner.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numba import njit


def links_cut_at(tip: np.ndarray, a1: np.ndarray, a2: np.ndarray, tolerance: float,
                 edge_allowance: float = 0.0) -> np.ndarray:
    """Conditions (3)–(6) for every link; ``tip`` (..., 3), ``a1``/``a2`` (L, 3) -> bool (..., L).

    (6) is evaluated squared, cross² < d² |a2 − a1|²_xy, which needs no division.
    """
    tips = np.asarray(tip, dtype=float)
    a1, a2 = np.asarray(a1, dtype=float), np.asarray(a2, dtype=float)
    hit = _cut_at_tips(tips.reshape(-1, 3), a1, a2, float(tolerance), float(edge_allowance))
    return hit.reshape(*tips.shape[:-1], a1.shape[0])


def links_cut_along(start: np.ndarray, end: np.ndarray, a1: np.ndarray, a2: np.ndarray,
                    tolerance: float, edge_allowance: float = 0.0) -> np.ndarray:
    """Links cut while the tip moved from ``start`` to ``end`` (swept test, see module doc) -> bool (L,).

    The samples are start + (k / n) (end − start), k = 1 … n, n = max(1, ceil(|end − start| / (d/2))).
    """
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    return _cut_along(start, end, np.asarray(a1, dtype=float), np.asarray(a2, dtype=float), float(tolerance),
                      float(edge_allowance))


@njit(cache=True)
def _cut(px: float, py: float, pz: float, a1: np.ndarray, a2: np.ndarray, j: int, tolerance: float,
         edge_allowance: float) -> bool:
    """Conditions (3)–(6) for the tip (px, py, pz) and link j."""
    x1, y1, z1, x2, y2, z2 = a1[j, 0], a1[j, 1], a1[j, 2], a2[j, 0], a2[j, 1], a2[j, 2]
    if not (pz <= min(z1, z2) + edge_allowance
            and min(x1, x2) - tolerance <= px <= max(x1, x2) + tolerance
            and min(y1, y2) - tolerance <= py <= max(y1, y2) + tolerance):
        return False
    sx, sy = x2 - x1, y2 - y1
    cross = sx * (py - y1) - sy * (px - x1)
    return cross * cross < tolerance * tolerance * max(sx * sx + sy * sy, 1e-24)


@njit(cache=True)
def _cut_at_tips(tips: np.ndarray, a1: np.ndarray, a2: np.ndarray, tolerance: float,
                 edge_allowance: float) -> np.ndarray:
    hit = np.zeros((tips.shape[0], a1.shape[0]), dtype=np.bool_)
    for i in range(tips.shape[0]):
        for j in range(a1.shape[0]):
            hit[i, j] = _cut(tips[i, 0], tips[i, 1], tips[i, 2], a1, a2, j, tolerance, edge_allowance)
    return hit


@njit(cache=True)
def _cut_along(start: np.ndarray, end: np.ndarray, a1: np.ndarray, a2: np.ndarray, tolerance: float,
               edge_allowance: float) -> np.ndarray:
    dx, dy, dz = end[0] - start[0], end[1] - start[1], end[2] - start[2]
    samples = max(1, math.ceil(math.sqrt(dx * dx + dy * dy + dz * dz) / (0.5 * tolerance)))
    hit = np.zeros(a1.shape[0], dtype=np.bool_)
    for k in range(1, samples + 1):
        if samples == 1:
            px, py, pz = end[0], end[1], end[2]
        else:
            f = k / samples
            px, py, pz = start[0] + f * dx, start[1] + f * dy, start[2] + f * dz
        for j in range(a1.shape[0]):
            if not hit[j] and _cut(px, py, pz, a1, a2, j, tolerance, edge_allowance):
                hit[j] = True
    return hit


@dataclass(frozen=True)
class CutEvent:
    """A link severed by the knife."""

    time: float  # s, tissue time of the cut
    link: int  # link index
    knife_position: tuple[float, float, float]  # m, world, the tip at the end of the step
    passage: int  # passage index given by the caller (-1 if none)


@dataclass(frozen=True)
class BreakEvent:
    """A link that failed because its tension exceeded its break force (not a knife cut)."""

    time: float  # s
    link: int
    tension: float  # N, the tension that broke it


@dataclass
class DamageEvent:
    """The knife inside a muscle by more than the tolerance: one event from entry to exit."""

    muscle: str  # "A" or "B"
    time: float  # s, entry
    passage: int
    entry_position: tuple[float, float, float]  # m, world
    max_depth: float  # m, deepest penetration beyond the face during the event
    exit_time: float | None = None  # s, None while still inside


def depth_beyond_face(tip: np.ndarray, face: np.ndarray, side: int) -> float:
    """How far (m) ``tip`` lies inside a muscle past its cutting-side face.

    ``face`` (nx, nz, 3) holds the current positions of the face nodes, x increasing along
    axis 0 and z along axis 1; ``side`` is −1 for a muscle lying at y < face (A), +1 for one
    at y > face (B). The face is interpolated linearly at the tip's x (between the two columns
    around it, each height level) and then at its z: depth = side · (y_c − y_face(x_c, z_c)).
    Returns −inf when the tip is not beside the muscle (outside its x extent, above its top or
    below its bottom at x_c). Only the cutting-side face is checked: the knife works in the
    valley, never past a muscle's outer face.
    """
    return _depth_beyond_face(np.asarray(tip, dtype=float), np.asarray(face, dtype=float), float(side))


@njit(cache=True)
def _depth_beyond_face(tip: np.ndarray, face: np.ndarray, side: float) -> float:
    xc, yc, zc = tip[0], tip[1], tip[2]
    nx, nz = face.shape[0], face.shape[1]
    columns = np.empty(nx)  # x of each column of the face: the mean of its nodes' x
    for i in range(nx):
        total = 0.0
        for k in range(nz):
            total += face[i, k, 0]
        columns[i] = total / nz
    if not columns[0] <= xc <= columns[-1]:
        return -math.inf
    i = min(max(np.searchsorted(columns, xc) - 1, 0), nx - 2)
    section_y, section_z = np.empty(nz), np.empty(nz)  # the face's section at x = x_c, per level
    for k in range(nz):
        x0, x1 = face[i, k, 0], face[i + 1, k, 0]
        width = x1 - x0  # a face dragged over the table can fold: keep the section between its columns
        t = min(max((xc - x0) / width, 0.0), 1.0) if width != 0.0 else 0.5
        section_y[k] = face[i, k, 1] + t * (face[i + 1, k, 1] - face[i, k, 1])
        section_z[k] = face[i, k, 2] + t * (face[i + 1, k, 2] - face[i, k, 2])
    if not section_z[0] <= zc <= section_z[-1]:
        return -math.inf
    return side * (yc - np.interp(zc, section_z, section_y))


class MuscleDamageDetector:
    """Counts entries of the knife into a muscle and tracks how deep it went.

    An event starts when the depth beyond a muscle's face exceeds ``tolerance`` and ends when
    it falls to half the tolerance or less (hysteresis, so a tip grazing the limit counts once).
    """

    def __init__(self, tolerance: float) -> None:
        self.tolerance = float(tolerance)
        self.events: list[DamageEvent] = []
        self._inside: dict[str, DamageEvent] = {}

    def update(self, time: float, tip: np.ndarray, passage: int,
               faces: Mapping[str, tuple[np.ndarray, int]]) -> dict[str, float]:
        """Check ``tip`` against each muscle's (face, side); returns the depth per muscle (m)."""
        depths = {}
        for muscle, (face, side) in faces.items():
            depth = depth_beyond_face(tip, face, side)
            depths[muscle] = depth
            event = self._inside.get(muscle)
            if event is None and depth > self.tolerance:
                event = DamageEvent(muscle, time, passage, tuple(float(c) for c in tip), depth)
                self.events.append(event)
                self._inside[muscle] = event
            elif event is not None and depth <= 0.5 * self.tolerance:
                event.exit_time = time
                del self._inside[muscle]
            elif event is not None:
                event.max_depth = max(event.max_depth, depth)
        return depths

    def count(self, muscle: str | None = None) -> int:
        """Number of damage events (of one muscle, or of both)."""
        return sum(1 for e in self.events if muscle is None or e.muscle == muscle)

    @property
    def max_depth(self) -> float:
        """Deepest penetration over all events (m), 0 if none."""
        return max((e.max_depth for e in self.events), default=0.0)

    def reset(self) -> None:
        """Forget every event."""
        self.events.clear()
        self._inside.clear()
