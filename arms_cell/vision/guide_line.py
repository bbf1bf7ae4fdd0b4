"""Guide line from the nodes of the intact aponeurosis links (§II-D of the paper).

The cutting surface is rebuilt as y = f(x, z) by linear interpolation over a Delaunay
triangulation of the nodes' (x, z) (scipy's equivalent of MATLAB's TriScatteredInterp), and
the guide line is read off it either at its maximum height or at a given depth z.
All coordinates are in the world frame, in metres.

The endgame: when the intact links' nodes span no area in (x, z) (all at one height, e.g. only
the table-level links are left, held on the table; or one or two links), there is no surface
to interpolate, but the nodes still lie on the cutting surface: :func:`cutting_surface` then
gives a :class:`CuttingCurve`, the polyline through them (a short straight piece through the
highest node if they share one x), and the guide line is read off it, so the last passages are
guided by the very links they must cut.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import LinearNDInterpolator
from scipy.spatial import Delaunay, QhullError

from arms_cell.errors import ArmsCellError

#: A triangulation needs at least three nodes not on one line.
MIN_SURFACE_NODES = 3


class GuideLineUnavailable(ArmsCellError):
    """Too few points to give a guide line (few intact links, or a depth off the surface).

    Attributes:
        found: how many points (or nodes) were available.
        needed: how many are required.
        reason: what was short.
    """

    def __init__(self, found: int, needed: int, reason: str) -> None:
        self.found = found
        self.needed = needed
        self.reason = reason
        super().__init__(f"guide line unavailable: {reason} ({found} found, {needed} needed)")


@dataclass(frozen=True)
class GuideLineSampling:
    """How a guide line is sampled along x (the cell's values are validated by
    :class:`arms_cell.config.camera.CameraParams`).

    Attributes:
        samples: number of x samples over the line's extent (both ends included), ≥ 2.
        spacing: if set, the largest spacing between samples (m); overrides ``samples``.
            The extent L is split into ceil(L / spacing) equal steps.
        min_points: fewest points a usable line has (≥ 3, a quadratic needs three; at most
            ``samples`` when ``spacing`` is unset).
        column_half_width: half width (m) of the x window in which the highest intact node
            gives the top of the surface at a sample; about half the links' x spacing or more.
        lone_link_half_width: half length in x (m) of the straight piece through a lone link (or
            links at one x, :class:`CuttingCurve`). One link gives the valley's place, not its
            direction, so the piece is flat in y; kept short, since a flat piece read a few mm
            from the link misses a curved valley by its slope times that distance.
    """

    samples: int = 50
    spacing: float | None = None
    min_points: int = 5
    column_half_width: float = 0.01
    lone_link_half_width: float = 0.002

    def x_samples(self, x_lo: float, x_hi: float) -> NDArray[np.float64]:
        """Increasing x samples covering [x_lo, x_hi], both ends included (m)."""
        if self.spacing is None:
            count = self.samples
        else:
            count = max(2, math.ceil((x_hi - x_lo) / self.spacing - 1e-9) + 1)
        return np.linspace(x_lo, x_hi, count)


class CuttingSurface:
    """The cutting surface y = f(x, z), piecewise linear over the Delaunay triangles of (x, z).

    f is defined on the convex hull of the nodes' (x, z); outside it is NaN (``y_at``), and the
    line extractors drop such samples rather than return them.
    """

    def __init__(self, nodes: ArrayLike) -> None:
        """Args: nodes: (N, 3) positions [x, y, z] (m, world) of the intact links' nodes."""
        points = np.asarray(nodes, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"nodes must have shape (N, 3), got {points.shape}")
        points = points[np.all(np.isfinite(points), axis=1)]
        if len(points) < MIN_SURFACE_NODES:
            raise GuideLineUnavailable(len(points), MIN_SURFACE_NODES, "too few intact link nodes")
        try:
            self._triangulation = Delaunay(points[:, [0, 2]])
        except QhullError as error:
            raise GuideLineUnavailable(
                len(points), MIN_SURFACE_NODES, f"intact link nodes span no area in (x, z): {error}"
            ) from None
        self._nodes = points
        self._interpolate_y = LinearNDInterpolator(self._triangulation, points[:, 1])
        self._hull_edge_ends = points[self._triangulation.convex_hull]  # (E, 2, 3)

    @property
    def nodes(self) -> NDArray[np.float64]:
        """The finite nodes the surface was built from, (N, 3) (m)."""
        return self._nodes

    def y_at(self, x: ArrayLike, z: ArrayLike) -> NDArray[np.float64]:
        """f(x, z) (m), broadcast over x and z; NaN outside the surface."""
        return np.asarray(self._interpolate_y(x, z), dtype=float)

    def top_line(self, sampling: GuideLineSampling, ceiling: float | None = None) -> NDArray[np.float64]:
        """The guide line at the surface's maximum height: the visual primitive of §II-D.

        At each x sample over the nodes' x extent, the top z is the highest intact node within
        ±column_half_width in x, kept inside the surface's convex hull at that x; the point is
        [x, f(x, z_top), z_top]. Where upper links are cut, the top drops there. With a
        ``ceiling`` (m) the top is taken no higher than it: the line at that depth wherever the
        surface reaches it, and the top where it is lower (where links were just cut).

        Returns: (M, 3) points ordered by increasing x, M ≥ sampling.min_points.
        Raises: GuideLineUnavailable if fewer than min_points samples lie on the surface.
        """
        x_nodes, z_nodes = self._nodes[:, 0], self._nodes[:, 2]
        x = sampling.x_samples(x_nodes.min(), x_nodes.max())
        in_column = np.abs(x_nodes[None, :] - x[:, None]) <= sampling.column_half_width
        z_column_top = np.where(in_column, z_nodes[None, :], -np.inf).max(axis=1)
        if ceiling is not None:
            z_column_top = np.minimum(z_column_top, float(ceiling))
        hull_bottom, hull_top = self._hull_crossings(_X, x)
        points = self._points_inside(x, z_column_top)
        points = np.where((z_column_top >= hull_top[:, 2])[:, None], hull_top, points)
        points = np.where((z_column_top <= hull_bottom[:, 2])[:, None], hull_bottom, points)
        points[~np.isfinite(z_column_top)] = np.nan  # no intact node in this column
        return _enough_points(points, sampling.min_points, "at the top")

    def line_at_depth(self, depth: float, sampling: GuideLineSampling) -> NDArray[np.float64]:
        """The guide line at height z = depth (m): [x, f(x, depth), depth] over the x extent of
        the surface at that height.

        Returns: (M, 3) points ordered by increasing x, M ≥ sampling.min_points.
        Raises: GuideLineUnavailable if the depth is off the surface or too few samples remain.
        """
        lowest, highest = self._hull_crossings(_Z, np.array([float(depth)]))
        left, right = lowest[0], highest[0]
        if not right[0] > left[0]:  # also False for NaN: the depth misses the surface
            z_nodes = self._nodes[:, 2]
            raise GuideLineUnavailable(
                0,
                sampling.min_points,
                f"depth z = {depth} m is off the surface "
                f"(z in [{z_nodes.min()}, {z_nodes.max()}] m)",
            )
        x = sampling.x_samples(left[0], right[0])
        points = self._points_inside(x, np.full_like(x, float(depth)))
        points[0], points[-1] = left, right
        return _enough_points(points, sampling.min_points, f"at depth z = {depth} m")

    def _points_inside(self, x: NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
        """[x, f(x, z), z] (m), NaN in y off the surface."""
        return np.column_stack([x, self.y_at(x, z), z])

    def _hull_crossings(
        self, axis: int, at: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Where the lines {p[axis] = a, a in at} cross the boundary of the surface.

        The surface is linear along each hull edge, so y there is the edge's linear
        interpolation: exact, with no point-in-triangle search that rounding could miss.

        Returns: the lowest and the highest crossing in the other coordinate (x <-> z), each
        (M, 3) [x, y, z] (m); rows of NaN where a line misses the surface.
        """
        other = _Z if axis == _X else _X
        start, end = self._hull_edge_ends[:, 0], self._hull_edge_ends[:, 1]  # (E, 3) each
        a0, a1 = start[None, :, axis], end[None, :, axis]
        level = at[:, None]
        crosses = (np.minimum(a0, a1) <= level) & (level <= np.maximum(a0, a1))
        slanted = a1 != a0
        fraction = np.where(slanted, (level - a0) / np.where(slanted, a1 - a0, 1.0), 0.0)
        meet = start[None] + fraction[..., None] * (end - start)[None]  # (M, E, 3)
        meet[..., axis] = level  # exactly on the line, not off it by rounding
        # A slanted edge meets the line once; an edge lying on the line offers both ends.
        first = np.where(slanted[..., None], meet, start[None])
        second = np.where(slanted[..., None], meet, end[None])
        candidates = np.concatenate([first, second], axis=1)
        crosses = np.concatenate([crosses, crosses], axis=1)
        rows = np.arange(len(at))
        across = candidates[..., other]
        lowest = candidates[rows, np.where(crosses, across, np.inf).argmin(axis=1)]
        highest = candidates[rows, np.where(crosses, across, -np.inf).argmax(axis=1)]
        missed = ~crosses.any(axis=1)
        lowest[missed] = np.nan
        highest[missed] = np.nan
        return lowest, highest


#: Coordinate indices.
_X, _Z = 0, 2


class CuttingCurve:
    """The cutting surface seen as a curve: the nodes (x, y, z) lie on one line in (x, z)
    (e.g. all at one height, or too few for a triangle), so y and z are taken piecewise linear
    in x through them; nodes sharing one x give the straight piece y = y_top, z = z_top over
    x_top ± lone_link_half_width through the highest of them."""

    def __init__(self, nodes: NDArray[np.float64]) -> None:
        """Args: nodes: (N, 3) finite positions (m, world), N ≥ 1."""
        order = np.argsort(nodes[:, 0], kind="stable")
        self._nodes = nodes[order]

    @property
    def nodes(self) -> NDArray[np.float64]:
        """The nodes the curve goes through, ordered by x, (N, 3) (m)."""
        return self._nodes

    def _sampled(self, sampling: GuideLineSampling) -> NDArray[np.float64]:
        nodes = self._nodes
        if np.ptp(nodes[:, 0]) == 0.0:
            top = nodes[np.argmax(nodes[:, 2])]
            x = sampling.x_samples(top[0] - sampling.lone_link_half_width, top[0] + sampling.lone_link_half_width)
            points = np.column_stack([x, np.full_like(x, top[1]), np.full_like(x, top[2])])
        else:
            x = sampling.x_samples(nodes[0, 0], nodes[-1, 0])
            points = np.column_stack([x, np.interp(x, nodes[:, 0], nodes[:, 1]), np.interp(x, nodes[:, 0], nodes[:, 2])])
        return _enough_points(points, sampling.min_points, "on the curve of the last links")

    def top_line(self, sampling: GuideLineSampling, ceiling: float | None = None) -> NDArray[np.float64]:
        """The curve sampled along x: it is its own top (``ceiling`` does not lower it: there is
        nothing below to read); same contract as :meth:`CuttingSurface.top_line`."""
        return self._sampled(sampling)

    def line_at_depth(self, depth: float, sampling: GuideLineSampling) -> NDArray[np.float64]:
        """The curve sampled along x if it passes through z = ``depth`` (m); else unavailable."""
        z = self._nodes[:, 2]
        if not z.min() <= depth <= z.max():
            raise GuideLineUnavailable(0, sampling.min_points,
                                       f"depth z = {depth} m is off the curve (z in [{z.min()}, {z.max()}] m)")
        return self._sampled(sampling)


def cutting_surface(nodes: ArrayLike) -> CuttingSurface | CuttingCurve:
    """The surface through the intact links' nodes ((N, 3), m), or the curve through them when
    they span no area in (x, z) (module docstring); GuideLineUnavailable if neither exists."""
    try:
        return CuttingSurface(nodes)
    except GuideLineUnavailable as error:
        points = np.asarray(nodes, dtype=float)
        points = points[np.all(np.isfinite(points), axis=1)]
        if len(points) == 0:
            raise error from None
        return CuttingCurve(points)


def _enough_points(points: NDArray[np.float64], min_points: int, where: str) -> NDArray[np.float64]:
    """The finite rows of points; GuideLineUnavailable if fewer than min_points."""
    defined = points[np.all(np.isfinite(points), axis=1)]
    if len(defined) < min_points:
        reason = f"too few guide-line points on the surface {where}"
        raise GuideLineUnavailable(len(defined), min_points, reason)
    return defined


def lateral_errors(line: ArrayLike, reference: ArrayLike, level_band: float = 0.005) -> NDArray[np.float64]:
    """|y_i − y_ref(x_i)| (m) at each point of ``line`` ((M, 3), m) within the x span of
    ``reference`` ((K, 3) ordered by x, K ≥ 2) and within ``level_band`` (m) of its height there,
    y_ref and z_ref linearly interpolated along x: how far across the valley a seen line is from
    the true one at the same level, point by point (where the two are at different levels, e.g.
    the reference's end column on a deformed corner, they are not the same line)."""
    line, reference = np.asarray(line, dtype=float).reshape(-1, 3), np.asarray(reference, dtype=float).reshape(-1, 3)
    line = line[(line[:, 0] >= reference[0, 0]) & (line[:, 0] <= reference[-1, 0])]
    same_level = np.abs(line[:, 2] - np.interp(line[:, 0], reference[:, 0], reference[:, 2])) <= level_band
    line = line[same_level]
    return np.abs(line[:, 1] - np.interp(line[:, 0], reference[:, 0], reference[:, 1]))


def intact_nodes(link_cloud: NDArray[np.float64]) -> NDArray[np.float64]:
    """(2 L_intact, 3) nodes of the intact links of a (2L, 4) cloud of node pairs [x, y, z,
    intact] (/sim/link_nodes: intact 1.0 for a link neither cut nor broken, else 0.0)."""
    if link_cloud.ndim != 2 or link_cloud.shape[1] != 4:
        raise GuideLineUnavailable(0, 3, f"link nodes must be (2L, 4) x, y, z, intact, got shape {link_cloud.shape}")
    return link_cloud[link_cloud[:, 3] > 0.5, :3]


def level_line(link_nodes: ArrayLike, depth: float, band: float, min_points: int) -> NDArray[np.float64]:
    """The valley's midline at the level being cut, from the links ((2L, 3) node pairs, m, as in
    :func:`link_pairs`) whose midpoints lie within ``band`` (m) of the passage's ``depth``,
    intact or not: ordered by x,

        y_v(x) = (y_A(x) + y_B(x)) / 2  (z likewise),

    y_A and y_B the polylines through the level's nodes on muscle A's face and on B's, sampled
    at every node's x where both faces are seen (the midline is piecewise linear between them).

    While a level is cut, the top of the intact surface ends at the cutting front (behind it,
    the next level's links are the highest intact ones); the cut links' nodes still lie on the
    two faces they joined, so the faces give the valley's midline behind the front too, at the
    same level: the line the knife is judged against (:mod:`arms_cell.sim.valley`). The faces are
    read at one x, not a link's two nodes: behind the front the faces shear along x as they
    open, and the midpoint of such a pair lies off the midline by the faces' slopes times that
    shear. GuideLineUnavailable if fewer than ``min_points`` links lie in the band, or the line
    has fewer points where both faces are seen.
    """
    pairs = link_pairs(link_nodes)
    seen = np.all(np.isfinite(pairs), axis=(1, 2)) & (np.abs(pairs[:, :, 2].mean(axis=1) - depth) <= band)
    level = pairs[seen]
    _enough_points(level[:, 0], min_points, f"within {band} m of z = {depth} m")
    face_a, face_b = (face[np.argsort(face[:, 0], kind="stable")] for face in (level[:, 0], level[:, 1]))
    lo, hi = max(face_a[0, 0], face_b[0, 0]), min(face_a[-1, 0], face_b[-1, 0])
    x = np.unique(np.clip(level[:, :, 0], lo, hi))
    y, z = (0.5 * (np.interp(x, face_a[:, 0], face_a[:, axis]) + np.interp(x, face_b[:, 0], face_b[:, axis]))
            for axis in (1, 2))
    return _enough_points(np.column_stack([x, y, z]), min_points, f"where both faces are seen at z = {depth} m")


def link_pairs(link_nodes: ArrayLike) -> NDArray[np.float64]:
    """(L, 2, 3) links given as node pairs (2L, 3): rows 2i and 2i+1 are link i's nodes on
    muscle A's face and on B's (/sim/link_nodes' order)."""
    nodes = np.asarray(link_nodes, dtype=float)
    if nodes.ndim != 2 or nodes.shape[1] != 3 or nodes.shape[0] % 2:
        raise GuideLineUnavailable(nodes.shape[0] // 2 if nodes.ndim == 2 else 0, 3,
                                   f"link nodes must be (2L, 3) pairs, got shape {nodes.shape}")
    return nodes.reshape(-1, 2, 3)


def link_midpoints(link_nodes: ArrayLike) -> NDArray[np.float64]:
    """Midpoints (L, 3) of links given as node pairs (2L, 3) (:func:`link_pairs`).

    The two nodes of a link sit on the two muscles' faces, a gap apart at the same (x, z);
    the cutting surface passes between them, so the surface is interpolated through the
    midpoints (interpolating both nodes would give two y values at one (x, z)).
    """
    return link_pairs(link_nodes).mean(axis=1)
