"""Guide line from the eye-in-hand camera's images (§II-D): the top of the visible aponeurosis.

The membrane between the two muscles is segmented by colour, its pixels are back-projected
with the metric depth, and the line is read off them as the geometric mode reads it off the
intact links' nodes (:meth:`arms_cell.vision.guide_line.CuttingSurface.top_line`): at each x
sample, the top of the membrane, no higher than the passage's depth when one is given.

Colour model (what the segmentation assumes): the scene is rendered by PyBullet's TinyRenderer
under its default lighting, which scales a surface's colour by one shading factor (about 0.6
to 1.0, no specular highlight, no tinted light, no anti-aliasing), so the ratios g/r and b/r of
a surface's pixels are those of its rgba colour. The membrane is APONEUROSIS_RGBA
(:mod:`arms_cell.interfaces.appearance`, what the sim's renderer draws), g/r = 0.97, b/r = 0.79;
the other colours in view are far from it: the muscles (MUSCLE_RGBA, g/r = b/r =
0.21), the table and TinyRenderer's white background (grey, g/r = b/r = 1), the arms' URDF
material lwr_orange (1.0, 0.5, 0.0: b/r = 0). Pixels darker than MIN_RED (whose ratios
quantisation blurs) are not membrane.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arms_cell.interfaces.appearance import APONEUROSIS_RGBA
from arms_cell.model.camera import PinholeCamera
from arms_cell.vision.guide_line import GuideLineSampling, GuideLineUnavailable

#: Largest difference of a pixel's g/r and b/r from the membrane's to count as membrane.
RATIO_TOLERANCE = 0.06
#: Darkest red channel (of 255) of a membrane pixel.
MIN_RED = 48
#: Points above the ceiling by more than this (m) are left out: less than half the 2 cm between the
#: passages' levels, more than the rise of the pulled muscle's side of a level's band (3-4 mm).
CEILING_TOLERANCE = 0.008
#: A bin's top: the MIN_BIN_PIXELS-th highest of its points; kept: those within TOP_BAND (m) below it.
TOP_BAND = 0.004
#: Fewest membrane pixels a bin needs to give a point (fewer: stray pixels, no point).
MIN_BIN_PIXELS = 4
#: Narrowest x bin (m, about three pixels at the camera's distance): where only a short stretch of
#: the membrane is seen (the end of a passage, under the cutting arm's wrist), the sampling's
#: count of x samples over it would leave bins of a pixel, each too few pixels to give a point.
MIN_BIN_WIDTH = 0.005


def aponeurosis_mask(rgb: ArrayLike) -> NDArray[np.bool_]:
    """Membrane pixels (H, W) of an (H, W, 3) uint8 image: red ≥ MIN_RED and both g/r and b/r
    within RATIO_TOLERANCE of APONEUROSIS_RGBA's (module docstring)."""
    image = np.asarray(rgb)
    red = image[..., 0].astype(np.float32)
    green = image[..., 1].astype(np.float32)
    blue = image[..., 2].astype(np.float32)
    r0, g0, b0 = APONEUROSIS_RGBA[:3]
    # |g/r − g0/r0| ≤ tol  <=>  |g − (g0/r0) r| ≤ tol r (r > 0): no division.
    tolerance = RATIO_TOLERANCE * red
    return ((red >= MIN_RED) & (np.abs(green - (g0 / r0) * red) <= tolerance)
            & (np.abs(blue - (b0 / r0) * red) <= tolerance))


def guide_line_from_image(rgb: ArrayLike, depth: ArrayLike, camera: PinholeCamera, rotation: ArrayLike,
                          position: ArrayLike, sampling: GuideLineSampling,
                          ceiling: float | None = None) -> NDArray[np.float64]:
    """The guide line (world frame, m) seen in one image.

    Args:
        rgb: (H, W, 3) uint8 colour image.
        depth: (H, W) metric depth along the optical axis (m), NaN where nothing was hit
            (:meth:`PinholeCamera.metric_depth`).
        camera, rotation, position: the camera and the pose of its optical frame in the world.
        sampling: the x samples (fewer where the membrane seen spans less than MIN_BIN_WIDTH per
            sample); a bin of x centred on each (boundaries half-way between samples), except at
            the two ends, whose bins reach one spacing inward (:func:`_full_end_bins`).
        ceiling: the passage's depth z (m): points higher than ceiling + CEILING_TOLERANCE are
            left out, so the line is the top of the membrane no higher than it.

    The membrane pixels with a depth are back-projected; the x samples cover their x extent, so
    that, like the geometric line over the intact links, the line ends where the membrane seen
    ends (a passage starts end_margin before it, off the muscles' ends). In
    each bin the top is the MIN_BIN_PIXELS-th highest z (a few stray pixels cannot raise it),
    the points within TOP_BAND below it are the top of the membrane, and the bin's point is
    (x sample, mean y, mean z) of those (the mean over a band a few pixels wide, seen at a slant,
    resolves y below a pixel; a median stays on one row). Bins of fewer than MIN_BIN_PIXELS points
    give none.

    Returns: (M, 3) points ordered by increasing x, M ≥ sampling.min_points.
    Raises: GuideLineUnavailable if fewer than sampling.min_points bins give a point.
    """
    metric = np.asarray(depth, dtype=np.float64)
    rows, columns = np.nonzero(aponeurosis_mask(rgb) & np.isfinite(metric))
    points = camera.back_project(columns, rows, metric[rows, columns], rotation, position)
    where = "in the image"
    if ceiling is not None:
        points = points[points[:, 2] <= ceiling + CEILING_TOLERANCE]
        where = f"no higher than z = {ceiling} m"
    if len(points) < MIN_BIN_PIXELS:
        raise GuideLineUnavailable(0, sampling.min_points,
                                   f"{len(points)} aponeurosis pixels {where}: no guide-line point")
    x_lo, x_hi = points[:, 0].min(), points[:, 0].max()
    x_samples = sampling.x_samples(x_lo, x_hi)
    widest = max(sampling.min_points, int((x_hi - x_lo) / MIN_BIN_WIDTH) + 1)
    if len(x_samples) > widest:  # a short stretch seen: fewer, wider bins, each still a few pixels
        x_samples = np.linspace(x_lo, x_hi, widest)
    bins = np.searchsorted((x_samples[1:] + x_samples[:-1]) / 2.0, points[:, 0], side="right")
    bins, points = _full_end_bins(x_samples, bins, points)
    order = np.lexsort((points[:, 2], bins))  # by bin, then by increasing z
    bins, points = bins[order], points[order]
    starts = np.searchsorted(bins, np.arange(len(x_samples)), side="left")
    ends = np.searchsorted(bins, np.arange(len(x_samples)), side="right")
    full = ends - starts >= MIN_BIN_PIXELS
    top = np.full(len(x_samples), np.inf)
    top[full] = points[ends[full] - MIN_BIN_PIXELS, 2]
    kept = points[:, 2] >= top[bins] - TOP_BAND
    bins, points = bins[kept], points[kept]
    found = np.unique(bins)
    if len(found) < sampling.min_points:
        raise GuideLineUnavailable(len(found), sampling.min_points,
                                   f"too few x bins with {MIN_BIN_PIXELS} aponeurosis pixels {where}")
    return np.column_stack([x_samples[found], _bin_means(bins, points[:, 1]), _bin_means(bins, points[:, 2])])


def _bin_means(bins: NDArray[np.intp], values: NDArray[np.float64]) -> NDArray[np.float64]:
    """The mean of ``values`` in each bin present, bins in increasing order."""
    present, index = np.unique(bins, return_inverse=True)
    return np.bincount(index, weights=values, minlength=len(present)) / np.bincount(index, minlength=len(present))


def _full_end_bins(x_samples: NDArray[np.float64], bins: NDArray[np.intp],
                   points: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """The bins of the two end samples made as wide as their neighbours', reaching inward.

    Bounded half-way to the next sample, the bin of an end sample (x_lo or x_hi, the ends of
    the membrane seen) holds only its inward half: about half the pixels of the others, so it
    falls short of MIN_BIN_PIXELS where the membrane is seen a pixel or two wide, and the line
    would start a sample spacing inside the object (and a passage, starting end_margin before
    the line, over a muscle's end instead of beyond it). Here the points within one spacing of
    each end also count for the end's bin (they stay in their own bin too): the end bins span
    [x_lo, x_lo + s) and (x_hi - s, x_hi], s the spacing to the neighbouring sample. An end
    point stays at its end sample; its y, the mean over the spacing inward, is off the membrane
    there by about half the valley's change in y over s (a fraction of a millimetre).

    Returns: (bins, points) with those points repeated, assigned to the end bins.
    """
    count = len(x_samples)
    if count < 3:  # two samples: each bin already reaches the other sample
        return bins, points
    x = points[:, 0]
    first = (bins == 1) & (x < x_samples[1])  # within s of x_lo
    last = (bins == count - 2) & (x > x_samples[-2])  # within s of x_hi
    extra = np.concatenate([np.zeros(np.count_nonzero(first), dtype=bins.dtype),
                            np.full(np.count_nonzero(last), count - 1, dtype=bins.dtype)])
    return np.concatenate([bins, extra]), np.concatenate([points, points[first], points[last]])
