"""Tests of the guide-line reconstruction (§II-D) and the simulated camera."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import Delaunay

from arms_cell.errors import ConfigError
from arms_cell.config.camera import CameraParams
from arms_cell.vision.camera import Camera
from arms_cell.vision.guide_line import (CuttingCurve, CuttingSurface, GuideLineSampling, GuideLineUnavailable, cutting_surface,
                                         intact_nodes, level_line)

GRID_STEP = 0.01  # m, spacing of the synthetic link nodes in x and z
X_NODES = np.linspace(0.25, 0.55, 31)
Z_NODES = np.linspace(0.27, 0.35, 9)
# Linear interpolation of f on a triangle: I f − f = ½ Σ λ_i (p_i − p)ᵀ H (p_i − p) with the only
# second derivative f_xx = 2, i.e. Σ λ_i (x_i − x)² ≤ w² / 4 for a triangle of x-extent w.
# On the grid w = GRID_STEP, so the reconstructed y is within GRID_STEP² / 4 = 2.5e-5 m.
GRID_TOLERANCE = GRID_STEP**2 / 4 * (1 + 1e-9)


def surface_y(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The known cutting surface y = f(x, z) (m)."""
    return 0.2 + (x - 0.4) ** 2 + 0.1 * (0.35 - z)


def grid_nodes() -> np.ndarray:
    x, z = np.meshgrid(X_NODES, Z_NODES)
    return np.column_stack([x.ravel(), surface_y(x, z).ravel(), z.ravel()])


def test_top_line_on_a_full_surface_is_the_top_curve() -> None:
    line = CuttingSurface(grid_nodes()).top_line(GuideLineSampling(samples=61))
    assert line.shape == (61, 3)
    assert np.all(np.diff(line[:, 0]) > 0)
    np.testing.assert_allclose(line[[0, -1], 0], [0.25, 0.55])
    np.testing.assert_allclose(line[:, 2], 0.35, atol=1e-15)
    np.testing.assert_allclose(line[:, 1], surface_y(line[:, 0], 0.35), rtol=0, atol=GRID_TOLERANCE)


@pytest.mark.parametrize("depth", [0.31, 0.305, 0.27, 0.35])
def test_line_at_depth_matches_the_surface(depth: float) -> None:
    line = CuttingSurface(grid_nodes()).line_at_depth(depth, GuideLineSampling(samples=47))
    assert line.shape == (47, 3)
    assert np.all(np.diff(line[:, 0]) > 0)
    np.testing.assert_allclose(line[[0, -1], 0], [0.25, 0.55])
    np.testing.assert_array_equal(line[:, 2], depth)
    expected = surface_y(line[:, 0], depth)
    np.testing.assert_allclose(line[:, 1], expected, rtol=0, atol=GRID_TOLERANCE)


def test_line_at_depth_on_scattered_nodes_within_interpolation_bound() -> None:
    rng = np.random.default_rng(3)
    nodes = grid_nodes()
    nodes[:, [0, 2]] += rng.uniform(-0.003, 0.003, (len(nodes), 2))
    nodes[:, 1] = surface_y(nodes[:, 0], nodes[:, 2])
    depth = 0.31
    line = CuttingSurface(nodes).line_at_depth(depth, GuideLineSampling(samples=80))
    assert len(line) == 80 and np.all(np.isfinite(line))
    # Bound as above, with w the widest x-extent of the triangles that cross z = depth.
    triangles = Delaunay(nodes[:, [0, 2]]).simplices
    z_corners, x_corners = nodes[triangles, 2], nodes[triangles, 0]
    crossing = (z_corners.min(axis=1) <= depth) & (depth <= z_corners.max(axis=1))
    bound = np.ptp(x_corners[crossing], axis=1).max() ** 2 / 4
    assert bound < 1e-4
    np.testing.assert_allclose(line[:, 1], surface_y(line[:, 0], depth), rtol=0, atol=bound)


def test_top_line_drops_where_upper_links_are_cut() -> None:
    nodes = grid_nodes()
    cut = (nodes[:, 0] > 0.345) & (nodes[:, 0] < 0.455) & (nodes[:, 2] > 0.315)
    sampling = GuideLineSampling(samples=61, column_half_width=0.006)
    line = CuttingSurface(nodes[~cut]).top_line(sampling)
    x, y, z = line.T
    in_cut = (x > 0.355) & (x < 0.445)
    outside = (x < 0.335) | (x > 0.465)
    assert in_cut.sum() > 10 and outside.sum() > 20
    np.testing.assert_allclose(z[in_cut], 0.31, atol=1e-15)
    np.testing.assert_allclose(y[in_cut], surface_y(x[in_cut], 0.31), rtol=0, atol=GRID_TOLERANCE)
    np.testing.assert_allclose(z[outside], 0.35, atol=1e-15)
    np.testing.assert_allclose(y[outside], surface_y(x[outside], 0.35), rtol=0, atol=GRID_TOLERANCE)


def test_spacing_sets_the_sample_step() -> None:
    line = CuttingSurface(grid_nodes()).top_line(GuideLineSampling(spacing=0.007))
    steps = np.diff(line[:, 0])
    assert np.all(steps <= 0.007) and len(line) == 44  # ceil(0.3 / 0.007) = 43 steps
    np.testing.assert_allclose(steps, steps[0])


def test_too_few_nodes() -> None:
    with pytest.raises(GuideLineUnavailable) as error:
        CuttingSurface(grid_nodes()[:2])
    assert (error.value.found, error.value.needed) == (2, 3)


def test_nodes_on_one_line_give_no_surface() -> None:
    nodes = grid_nodes()
    with pytest.raises(GuideLineUnavailable):
        CuttingSurface(nodes[nodes[:, 2] == nodes[0, 2]])


def test_the_last_links_at_one_height_give_their_curve_as_the_guide_line() -> None:
    """The endgame: only the table-level links are left, all at z = 0.27: no surface, but the
    guide line is the curve through them (linear interpolation of a parabola, as on the grid)."""
    nodes = grid_nodes()
    last = nodes[nodes[:, 2] == 0.27]
    curve = cutting_surface(last)
    assert isinstance(curve, CuttingCurve)
    line = curve.top_line(GuideLineSampling(samples=61), ceiling=0.27)
    assert line[0, 0] == pytest.approx(0.25) and line[-1, 0] == pytest.approx(0.55)
    assert np.all(line[:, 2] == 0.27)
    assert np.abs(line[:, 1] - surface_y(line[:, 0], 0.27)).max() <= GRID_TOLERANCE
    np.testing.assert_array_equal(curve.line_at_depth(0.27, GuideLineSampling(samples=61)), line)
    with pytest.raises(GuideLineUnavailable):
        curve.line_at_depth(0.29, GuideLineSampling())
    assert isinstance(cutting_surface(nodes), CuttingSurface)
    # a lone link: a short flat piece through it, its half length the lone link's, not a column's
    one = cutting_surface(last[10:11]).top_line(GuideLineSampling(samples=9, column_half_width=0.01,
                                                                  lone_link_half_width=0.002))
    np.testing.assert_allclose(one[[0, -1], 0], last[10, 0] + np.array([-0.002, 0.002]))
    assert np.all(one[:, 1] == last[10, 1]) and np.all(one[:, 2] == 0.27)
    column = nodes[nodes[:, 0] == X_NODES[3]]  # one column of links: the piece through its top
    assert np.all(cutting_surface(column).top_line(GuideLineSampling())[:, 2] == 0.35)
    with pytest.raises(GuideLineUnavailable):
        cutting_surface(np.full((2, 3), np.nan))


def test_non_finite_nodes_are_ignored() -> None:
    nodes = grid_nodes()
    nodes[5] = np.nan
    line = CuttingSurface(nodes).top_line(GuideLineSampling())
    assert np.all(np.isfinite(line))


def test_depth_off_the_surface() -> None:
    surface = CuttingSurface(grid_nodes())
    for depth in (0.40, 0.20):
        with pytest.raises(GuideLineUnavailable) as error:
            surface.line_at_depth(depth, GuideLineSampling())
        assert error.value.found == 0 and error.value.needed == 5


def test_too_few_points_on_the_line() -> None:
    # Three columns of links only; with samples every 0.05 m, three samples find intact nodes.
    x, z = np.meshgrid([0.25, 0.40, 0.55], Z_NODES)
    nodes = np.column_stack([x.ravel(), surface_y(x, z).ravel(), z.ravel()])
    with pytest.raises(GuideLineUnavailable) as error:
        CuttingSurface(nodes).top_line(GuideLineSampling(samples=7, min_points=5))
    assert (error.value.found, error.value.needed) == (3, 5)


def test_camera_noise_is_deterministic_with_a_seed() -> None:
    nodes = grid_nodes()
    params = CameraParams(noise_sigma=0.002, seed=42)
    first = Camera(params).capture(0.0, nodes)
    again = Camera(params).capture(0.0, nodes)
    other = Camera(CameraParams(noise_sigma=0.002, seed=43)).capture(0.0, nodes)
    np.testing.assert_array_equal(first, again)
    assert not np.allclose(first, other)
    assert np.all(np.diff(first[:, 0]) >= 0)


def test_camera_noise_has_the_configured_sigma() -> None:
    # Sample step 1.5 mm ≫ sigma = 0.1 mm, so the noise does not reorder the points.
    nodes = grid_nodes()
    sampling = GuideLineSampling(samples=201)
    exact = CuttingSurface(nodes).line_at_depth(0.31, sampling)
    camera = Camera(CameraParams(noise_sigma=1e-4, seed=1), sampling)
    seen = camera.capture(0.0, nodes, depth=0.31)
    residual = (seen - exact).ravel()
    # 603 draws: the sample std is within ~3 % of sigma (one standard error); allow 15 %.
    assert abs(residual.std() - 1e-4) < 0.15e-4
    assert abs(residual.mean()) < 4 * 1e-4 / np.sqrt(residual.size)  # 4 standard errors of the mean


def test_camera_without_noise_reports_the_exact_line() -> None:
    nodes = grid_nodes()
    exact = CuttingSurface(nodes).top_line(GuideLineSampling())
    np.testing.assert_array_equal(Camera(CameraParams(noise_sigma=0.0), GuideLineSampling()).capture(0.0, nodes), exact)


def test_camera_rate() -> None:
    camera = Camera(CameraParams(rate_hz=10.0))
    assert camera.image_due(0.0)
    camera.capture(0.0, grid_nodes())
    assert not camera.image_due(0.05)
    assert not camera.image_due(0.0999)
    assert camera.image_due(0.1)
    camera.capture(0.1 * 3, grid_nodes())  # 0.30000000000000004 s
    assert not camera.image_due(0.39)
    assert camera.image_due(0.4)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("noise_sigma", -0.001),
        ("noise_sigma", float("nan")),
        ("rate_hz", 0.0),
        ("rate_hz", True),
        ("seed", -1),
        ("seed", 1.5),
        ("samples", 1),
        ("min_points", 2),
        ("min_points", 100),
        ("column_half_width", -0.01),
        ("lone_link_half_width", 0.0),
    ],
)
def test_bad_camera_params_name_the_parameter(key: str, value: object) -> None:
    with pytest.raises(ConfigError) as error:
        CameraParams.from_values({f"camera.{key}": value}, "camera", "config/vision.yaml")
    assert error.value.name == f"camera.{key}"
    assert error.value.value is value
    assert error.value.source == "config/vision.yaml"


def link_cloud(cut: np.ndarray) -> np.ndarray:
    """(2L, 4) x, y, z, intact of links at the grid nodes, each as two nodes 2 mm either side of
    the surface in y (``cut``: (L,) bool, the links cut)."""
    mids = grid_nodes()
    pairs = np.stack([mids - [0.0, 0.002, 0.0], mids + [0.0, 0.002, 0.0]], axis=1).reshape(-1, 3)
    return np.column_stack([pairs, np.repeat((~cut).astype(float), 2)])


def test_during_a_cut_the_line_is_the_levels_links_on_both_sides_of_the_front() -> None:
    mids = grid_nodes()
    front = 0.40  # the level z = 0.31 is cut up to here; the levels above it are cut everywhere
    cut = (mids[:, 2] > 0.315) | ((np.abs(mids[:, 2] - 0.31) < 1e-9) & (mids[:, 0] < front))
    camera = Camera(CameraParams(noise_sigma=0.0))
    line = camera.capture_links(0.0, link_cloud(cut), ceiling=0.31, cut_depth=0.31)
    level = mids[np.abs(mids[:, 2] - 0.31) < 1e-9]
    np.testing.assert_allclose(line, level[np.argsort(level[:, 0])], atol=1e-15)  # cut and intact alike
    assert line[0, 0] < front < line[-1, 0]
    # outside the cut, the top of the intact links: behind the front that is the level below
    top = camera.capture_links(0.0, link_cloud(cut), ceiling=0.31)
    behind = top[top[:, 0] < front - 0.02]  # beyond a column half-width (12 mm) from the front
    assert behind.size and np.all(behind[:, 2] < 0.31 - 0.005)


def test_the_level_line_reads_both_faces_at_one_x_where_they_shear_apart() -> None:
    """Behind the front the faces open and shear along x: link i's node on A's face sits at
    x_i + 1 cm and its node on B's at x_i − 1 cm, on faces sloping by ±0.6. The line is their
    midline at each x (exact here: both faces are straight), not the pairs' midpoints, which
    lie 0.6 × 1 cm = 6 mm off it."""
    x = np.linspace(0.30, 0.50, 11)
    face_a = lambda x: 0.20 + 0.6 * (x - 0.40)  # noqa: E731 (m)
    face_b = lambda x: 0.24 - 0.6 * (x - 0.40)  # noqa: E731
    a = np.column_stack([x + 0.01, face_a(x + 0.01), np.full_like(x, 0.31)])
    b = np.column_stack([x - 0.01, face_b(x - 0.01), np.full_like(x, 0.31)])
    line = level_line(np.stack([a, b], axis=1).reshape(-1, 3), 0.31, 0.005, 5)
    np.testing.assert_allclose(line[:, 1], 0.5 * (face_a(line[:, 0]) + face_b(line[:, 0])), atol=1e-15)
    np.testing.assert_allclose(line[[0, -1], 0], [0.31, 0.49])  # where both faces are seen
    np.testing.assert_allclose(line[:, 2], 0.31)
    assert np.all(np.diff(line[:, 0]) > 0)
    lost = np.array([[0.40, np.nan, 0.31], [0.40, 0.22, 0.31]])  # a link with a node not seen
    with_lost = level_line(np.vstack([np.stack([a, b], axis=1).reshape(-1, 3), lost]), 0.31, 0.005, 5)
    np.testing.assert_array_equal(with_lost, line)
    apart = np.stack([a[:5] + [0.05, 0.0, 0.0], b[:5] - [0.05, 0.0, 0.0]], axis=1).reshape(-1, 3)
    with pytest.raises(GuideLineUnavailable, match="where both faces are seen at z = 0.31 m"):
        level_line(apart, 0.31, 0.005, 5)  # five links, but A's face and B's never at one x
    pair_midpoints = 0.5 * (a + b)
    off = pair_midpoints[:, 1] - 0.5 * (face_a(pair_midpoints[:, 0]) + face_b(pair_midpoints[:, 0]))
    np.testing.assert_allclose(off, 0.006)


def test_a_level_with_too_few_links_gives_the_top_line_and_a_bad_cloud_is_named() -> None:
    cut = np.zeros(len(grid_nodes()), dtype=bool)
    camera = Camera(CameraParams(noise_sigma=0.0, cut_level_band=1e-4))
    between_levels = camera.capture_links(0.0, link_cloud(cut), ceiling=0.305, cut_depth=0.305)
    np.testing.assert_allclose(between_levels[:, 2], 0.305, atol=1e-12)  # the top line, at the ceiling
    assert len(between_levels) == CameraParams().samples
    with pytest.raises(GuideLineUnavailable, match=r"\(2L, 4\) x, y, z, intact, got shape \(10, 3\)"):
        intact_nodes(np.zeros((10, 3)))
    assert camera.capture_links(0.0, np.zeros((10, 3)), 0.31, cut_depth=0.31) is None  # in a cut too
    with pytest.raises(GuideLineUnavailable, match="within 0.001 m of z = 0.305 m"):
        level_line(link_cloud(cut)[:, :3], 0.305, 0.001, 5)
    with pytest.raises(GuideLineUnavailable, match=r"\(2L, 3\) pairs, got shape \(279, 3\)"):
        level_line(grid_nodes(), 0.31, 0.005, 5)  # midpoints, not node pairs
