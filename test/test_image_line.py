"""Tests of the guide line extracted from rendered images of a known valley (TinyRenderer)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from arms_cell.vision.guide_line import GuideLineSampling, GuideLineUnavailable
from arms_cell.interfaces.appearance import APONEUROSIS_RGBA, MUSCLE_RGBA
from arms_cell.vision.image_line import MIN_BIN_WIDTH, aponeurosis_mask, guide_line_from_image
from arms_cell.model.camera import PinholeCamera
from rendering import render

CAMERA = PinholeCamera(width=320, height=240, fov_y=60.0, near=0.05, far=2.0)
TABLE_RGBA = (0.8, 0.8, 0.8, 1.0)
ORANGE_RGBA = (1.0, 0.5, 0.0, 1.0)  # the arms' URDF material lwr_orange
SAMPLING = GuideLineSampling(samples=40, min_points=5)


def bins_over(line: np.ndarray) -> int:
    """The x bins the extraction uses over the line's span: the sampling's, at most one per MIN_BIN_WIDTH."""
    return min(SAMPLING.samples, int((line[-1, 0] - line[0, 0]) / MIN_BIN_WIDTH) + 1)


# The valley: the upper membrane along y = Y0 + C (x - X0)² at z = Z_TOP for x ≤ X_CUT (its
# links beyond X_CUT are cut), a deeper one along the same curve shifted by DEEP_SHIFT in y at
# z = Z_DEEP over the whole x range; both HALF_WIDTH wide either side of their curves.
X0, Y0, C = 0.01, 0.0, 2.0
X_MIN, X_MAX, X_CUT = -0.08, 0.08, 0.03
Z_TOP, Z_DEEP, DEEP_SHIFT = 0.30, 0.285, 0.025
HALF_WIDTH = 0.004
#: The camera 0.35 m above the upper membrane, looking down: optical z = -z, optical x = +x.
ROTATION = np.diag([1.0, -1.0, -1.0])
POSITION = np.array([0.0, 0.005, Z_TOP + 0.35])


def curve(x: np.ndarray) -> np.ndarray:
    return Y0 + C * (x - X0) ** 2


@pytest.fixture(scope="module")
def client() -> Iterator[BulletClient]:
    bullet = BulletClient(connection_mode=pybullet.DIRECT)
    yield bullet
    bullet.disconnect()


def add_box(client: BulletClient, low: tuple[float, float, float], high: tuple[float, float, float],
            rgba: tuple[float, ...]) -> None:
    low_, high_ = np.array(low), np.array(high)
    shape = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=((high_ - low_) / 2).tolist(), rgbaColor=list(rgba))
    client.createMultiBody(0.0, -1, shape, basePosition=((high_ + low_) / 2).tolist())


def add_band(client: BulletClient, x_lo: float, x_hi: float, shift: float, z: float) -> None:
    """A horizontal strip of membrane quads at height z along y = curve(x) + shift."""
    add_band_of_width(client, x_lo, x_hi, z, HALF_WIDTH, shift)


def add_band_of_width(client: BulletClient, x_lo: float, x_hi: float, z: float, half_width: float,
                      shift: float = 0.0) -> None:
    """A horizontal strip of membrane quads at height z along y = curve(x) + shift, half_width
    either side of it."""
    x = np.linspace(x_lo, x_hi, 41)
    y = curve(x) + shift
    left = np.column_stack([x, y - half_width, np.full_like(x, z)])
    right = np.column_stack([x, y + half_width, np.full_like(x, z)])
    vertices = np.concatenate([left, right])
    n = len(x)
    quads = [[i, i + 1, n + i + 1, i, n + i + 1, n + i] for i in range(n - 1)]
    front = np.array(quads).reshape(-1, 3)
    indices = np.concatenate([front, front[:, ::-1]]).ravel()  # both windings: no back-face culling
    shape = client.createVisualShape(pybullet.GEOM_MESH, vertices=vertices.tolist(), indices=indices.tolist(),
                                     rgbaColor=list(APONEUROSIS_RGBA))
    client.createMultiBody(0.0, -1, shape)


def add_surroundings(client: BulletClient) -> None:
    """The table under the meat, the two muscles either side of the valley, an arm's orange link."""
    add_box(client, (-0.4, -0.4, 0.20), (0.4, 0.4, 0.22), TABLE_RGBA)
    add_box(client, (-0.12, -0.10, 0.22), (0.12, -0.012, Z_TOP + 0.01), MUSCLE_RGBA)
    add_box(client, (-0.12, 0.05, 0.22), (0.12, 0.14, Z_TOP + 0.01), MUSCLE_RGBA)
    add_box(client, (0.16, -0.15, 0.22), (0.22, -0.05, 0.33), ORANGE_RGBA)


@pytest.fixture(scope="module")
def valley(client: BulletClient) -> tuple[np.ndarray, np.ndarray]:
    """rgb and metric depth of the valley."""
    client.resetSimulation()
    add_surroundings(client)
    add_band(client, X_MIN, X_CUT, 0.0, Z_TOP)
    add_band(client, X_MIN, X_MAX, DEEP_SHIFT, Z_DEEP)
    rgb, depth_buffer, _ = render(client, CAMERA, ROTATION, POSITION)
    return rgb, CAMERA.metric_depth(depth_buffer)


def bin_width(line: np.ndarray) -> float:
    return float(np.min(np.diff(line[:, 0])))


def test_line_is_the_top_of_the_membrane(valley: tuple[np.ndarray, np.ndarray]) -> None:
    line = guide_line_from_image(*valley, CAMERA, ROTATION, POSITION, SAMPLING)
    assert line.shape[1] == 3 and len(line) >= 0.9 * bins_over(line)
    assert np.all(np.diff(line[:, 0]) > 0)
    assert line[0, 0] >= X_MIN - 0.002 and line[-1, 0] <= X_MAX + 0.002
    clear = np.abs(line[:, 0] - X_CUT) > bin_width(line)  # away from where the upper links end
    top, deep = clear & (line[:, 0] < X_CUT), clear & (line[:, 0] > X_CUT)
    assert top.sum() >= 20 and deep.sum() >= 8
    y_error = np.where(line[:, 0] < X_CUT, line[:, 1] - curve(line[:, 0]),
                       line[:, 1] - curve(line[:, 0]) - DEEP_SHIFT)[clear]
    assert np.max(np.abs(y_error)) < 1.5e-3 and np.sqrt(np.mean(y_error**2)) < 0.7e-3
    np.testing.assert_allclose(line[top, 2], Z_TOP, atol=1e-4)
    np.testing.assert_allclose(line[deep, 2], Z_DEEP, atol=1e-4)


def test_ceiling_below_the_upper_membrane_reads_the_deeper_one(valley: tuple[np.ndarray, np.ndarray]) -> None:
    line = guide_line_from_image(*valley, CAMERA, ROTATION, POSITION, SAMPLING, ceiling=Z_DEEP + 0.005)
    assert len(line) >= 0.9 * bins_over(line) and np.all(np.diff(line[:, 0]) > 0)
    y_error = line[:, 1] - curve(line[:, 0]) - DEEP_SHIFT
    assert np.max(np.abs(y_error)) < 1.5e-3 and np.sqrt(np.mean(y_error**2)) < 0.7e-3
    np.testing.assert_allclose(line[:, 2], Z_DEEP, atol=1e-4)
    with pytest.raises(GuideLineUnavailable) as raised:
        guide_line_from_image(*valley, CAMERA, ROTATION, POSITION, SAMPLING, ceiling=Z_DEEP - 0.01)
    assert (raised.value.found, raised.value.needed) == (0, SAMPLING.min_points)


def test_stray_pixels_make_no_points_and_the_result_is_deterministic(
        valley: tuple[np.ndarray, np.ndarray]) -> None:
    rgb, depth = valley[0].copy(), valley[1]
    membrane = (np.array(APONEUROSIS_RGBA[:3]) * 230).astype(np.uint8)
    strays = [(20, 300), (200, 10), (100, 40), (180, 250)]  # (row, column): table, muscles, arm
    for row, column in strays:
        assert not aponeurosis_mask(rgb)[row, column]
        rgb[row, column] = membrane
    assert aponeurosis_mask(rgb)[tuple(np.transpose(strays))].all()
    line = guide_line_from_image(rgb, depth, CAMERA, ROTATION, POSITION, SAMPLING)
    assert line[0, 0] >= X_MIN - bin_width(line) and line[-1, 0] <= X_MAX + bin_width(line)
    clear = np.abs(line[:, 0] - X_CUT) > bin_width(line)
    expected = curve(line[:, 0]) + np.where(line[:, 0] < X_CUT, 0.0, DEEP_SHIFT)
    assert np.max(np.abs(line[clear, 1] - expected[clear])) < 1.5e-3
    np.testing.assert_array_equal(line, guide_line_from_image(rgb, depth, CAMERA, ROTATION, POSITION, SAMPLING))


def test_no_membrane_pixels_on_table_arm_muscles_or_background(client: BulletClient) -> None:
    client.resetSimulation()
    add_surroundings(client)
    for centre, rgba in [((-0.05, 0.0, 0.33), MUSCLE_RGBA), ((0.05, 0.0, 0.33), ORANGE_RGBA),
                         ((0.0, -0.12, 0.33), TABLE_RGBA)]:  # spheres: every shading of each colour
        shape = client.createVisualShape(pybullet.GEOM_SPHERE, radius=0.04, rgbaColor=list(rgba))
        client.createMultiBody(0.0, -1, shape, basePosition=list(centre))
    rgb, depth_buffer, seg = render(client, CAMERA, ROTATION, POSITION + [0.0, 0.0, 0.2])
    assert (seg < 0).any()  # some background in view
    assert not aponeurosis_mask(rgb).any()
    with pytest.raises(GuideLineUnavailable, match=r"0 found, 5 needed") as raised:
        guide_line_from_image(rgb, CAMERA.metric_depth(depth_buffer), CAMERA, ROTATION, POSITION + [0.0, 0.0, 0.2],
                              SAMPLING)
    assert (raised.value.found, raised.value.needed) == (0, SAMPLING.min_points)


def test_a_short_stretch_of_membrane_still_gives_a_line_of_wider_bins(valley) -> None:
    """Only 3 cm of the band seen (the rest hidden, as under the cutting arm's wrist at a
    passage's end): 40 samples over it would be bins of under a pixel with fewer than
    MIN_BIN_PIXELS each; bins of MIN_BIN_WIDTH still give the line there."""
    rgb, depth = valley[0].copy(), valley[1]
    world_x = POSITION[0] + (np.arange(CAMERA.width) - CAMERA.cx) * (POSITION[2] - Z_TOP) / CAMERA.fx
    rgb[:, np.abs(world_x) > 0.015] = (128, 128, 128)  # grey: not membrane
    line = guide_line_from_image(rgb, depth, CAMERA, ROTATION, POSITION, SAMPLING)
    assert SAMPLING.min_points <= len(line) <= int(0.03 / MIN_BIN_WIDTH) + 1
    assert line[-1, 0] - line[0, 0] < 0.031
    np.testing.assert_allclose(line[:, 1], curve(line[:, 0]), atol=1e-3)  # the upper band's curve


def test_the_line_reaches_the_ends_of_a_thin_membrane(client: BulletClient) -> None:
    """A membrane seen about a pixel wide (as a deep level at the bottom of an opened valley):
    the bins of the end samples, reaching one spacing inward, hold as many pixels as the others,
    so the line starts and ends where the membrane seen does. (Bounded half-way to the next
    sample they would hold half as many, too few, and the line would start a spacing inside the
    object, and the passage, end_margin before the line, over a muscle's end.) The end points
    are on the membrane's curve within half its change over the spacing inward and half a pixel."""
    client.resetSimulation()
    add_box(client, (-0.4, -0.4, 0.20), (0.4, 0.4, 0.22), TABLE_RGBA)
    add_band_of_width(client, X_MIN, X_MAX, Z_TOP, 0.001)  # 2 mm wide: a pixel at 0.35 m
    rgb, depth_buffer, _ = render(client, CAMERA, ROTATION, POSITION)
    line = guide_line_from_image(rgb, CAMERA.metric_depth(depth_buffer), CAMERA, ROTATION, POSITION, SAMPLING)
    pixel = (POSITION[2] - Z_TOP) / CAMERA.fx
    spacing = bin_width(line)
    assert spacing > 2.0 * pixel  # the ends' half bins: under two pixel columns of a one-pixel band
    assert line[0, 0] < X_MIN + pixel and line[-1, 0] > X_MAX - pixel
    for end, inward in ((0, 1), (-1, -1)):
        change = abs(curve(line[end, 0] + inward * spacing) - curve(line[end, 0]))
        assert abs(line[end, 1] - curve(line[end, 0])) < 0.5 * (change + pixel)
    np.testing.assert_allclose(line[:, 1], curve(line[:, 0]), atol=1.5e-3)
    np.testing.assert_allclose(line[:, 2], Z_TOP, atol=1e-4)
