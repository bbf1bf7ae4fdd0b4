"""Simulated camera: reports the guide line at a fixed rate, either read off the links' nodes
with seeded Gaussian noise (the paper's equivalent visual primitive: the top of the intact links'
surface; during a cut, the line of the level being cut, :func:`level_line`) or extracted from
the eye-in-hand camera's colour and depth images (:mod:`arms_cell.vision.image_line`)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arms_cell.config.camera import CameraParams
from arms_cell.model.camera import PinholeCamera
from arms_cell.vision.guide_line import (GuideLineSampling, GuideLineUnavailable, cutting_surface, intact_nodes,
                                         level_line, link_midpoints)
from arms_cell.vision.image_line import guide_line_from_image


def frame_index(t: float, rate_hz: float) -> int:
    """Index of the camera frame containing sim time t (s): floor(t rate) with slack."""
    return math.floor(t * rate_hz + _FRAME_SLACK)


#: Slack (in frames) when deciding which frame a sim time falls in, so that t = k / rate
#: computed in floating point counts as frame k.
_FRAME_SLACK = 1e-9


class Camera:
    """Gives the guide line (top of the surface, or at a depth) with noise, at ``rate_hz``.

    Frame k is the image due at sim time k / rate_hz; ``image_due(t)`` tells whether the frame
    containing t has not been captured yet.
    """

    def __init__(self, params: CameraParams, sampling: GuideLineSampling | None = None) -> None:
        """``sampling`` defaults to the parameters' (``samples``, ``min_points``,
        ``column_half_width``, ``lone_link_half_width``)."""
        self.params = params
        self.sampling = sampling if sampling is not None else GuideLineSampling(
            samples=params.samples, min_points=params.min_points, column_half_width=params.column_half_width,
            lone_link_half_width=params.lone_link_half_width)
        self._noise = np.random.default_rng(params.seed)
        self._last_frame: int | None = None
        self.pinhole = PinholeCamera.from_params(params)

    def image_due(self, t: float) -> bool:
        """True if no image was captured yet in the frame period containing sim time t (s)."""
        return self._last_frame is None or self._frame_index(t) > self._last_frame

    def capture(
        self, t: float, nodes: ArrayLike, depth: float | None = None, ceiling: float | None = None
    ) -> NDArray[np.float64]:
        """The guide line seen at sim time t (s) from the intact links' nodes ((N, 3), m, world).

        depth None: the line at the top of the surface (the visual primitive), no higher than
        ``ceiling`` if given (see CuttingSurface.top_line); otherwise the line at z = depth (m).
        Noise N(0, noise_sigma²) is added to every coordinate, then the
        points are ordered by increasing x.

        Returns: (M, 3) points (m, world), M ≥ min_points.
        Raises: GuideLineUnavailable when too few points remain (the frame still counts as taken).
        """
        self._last_frame = self._frame_index(t)
        surface = cutting_surface(nodes)
        sampling = self.sampling
        if depth is None:
            line = surface.top_line(sampling, ceiling)
        else:
            line = surface.line_at_depth(depth, sampling)
        return self._seen(line)

    def _seen(self, line: NDArray[np.float64]) -> NDArray[np.float64]:
        """``line`` with N(0, noise_sigma²) on every coordinate, ordered by increasing x."""
        noisy = line + self._noise.normal(0.0, self.params.noise_sigma, size=line.shape)
        return noisy[np.argsort(noisy[:, 0], kind="stable")]

    def capture_links(self, t: float, link_cloud: ArrayLike, ceiling: float | None,
                      cut_depth: float | None = None) -> NDArray[np.float64] | None:
        """The line seen at sim time t (s) from every link's nodes with their state ((2L, 4) x, y,
        z, intact: /sim/link_nodes): the top line of the intact links (no higher than
        ``ceiling``), or, while the passage at ``cut_depth`` (m) is cut, that level's line
        (:func:`level_line`, the top line where the level shows too few links); None when no line
        can be seen (too few links left)."""
        cloud = np.asarray(link_cloud, dtype=float)
        try:
            intact = intact_nodes(cloud)  # checks the (2L, 4) layout for either line
            if cut_depth is not None:
                try:
                    line = level_line(cloud[:, :3], cut_depth, self.params.cut_level_band,
                                      self.sampling.min_points)
                    self._last_frame = self._frame_index(t)
                    return self._seen(line)
                except GuideLineUnavailable:
                    pass  # too few links at the level: the top line
            return self.capture(t, link_midpoints(intact), ceiling=ceiling)
        except GuideLineUnavailable:
            return None

    def true_line(self, link_cloud: ArrayLike, ceiling: float | None) -> NDArray[np.float64] | None:
        """The noise-free top line (no higher than ``ceiling``) of the intact links of ``link_cloud``
        ((2L, 4) as in :meth:`capture_links`): the truth an image line is measured against; None
        when there is none."""
        try:
            return cutting_surface(link_midpoints(intact_nodes(np.asarray(link_cloud, dtype=float)))).top_line(
                self.sampling, ceiling)
        except GuideLineUnavailable:
            return None

    def capture_image(self, t: float, rgb: np.ndarray, depth: np.ndarray, rotation: np.ndarray,
                      position: np.ndarray, ceiling: float | None) -> NDArray[np.float64] | None:
        """The top line (no higher than ``ceiling``) extracted from a colour (H, W, 3) uint8 and
        depth (H, W) float32 (m) image taken at sim time t (s) from the optical frame at
        (rotation, position) in the world; None when no line can be seen. The image itself is
        the noise (pixels, occlusion): none is added."""
        self._last_frame = self._frame_index(t)
        try:
            return guide_line_from_image(rgb, depth, self.pinhole, rotation, position, self.sampling, ceiling)
        except GuideLineUnavailable:
            return None

    def _frame_index(self, t: float) -> int:
        return frame_index(t, self.params.rate_hz)
