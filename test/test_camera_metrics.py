"""The camera's guide line measured against the truth (lateral errors, per-frame and per-passage
figures), and the images and intrinsics as they go over ROS (sensor_msgs/Image, CameraInfo)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from sensor_msgs.msg import Image

from arms_cell.cell.metrics import CameraLineFigures
from arms_cell.model.camera import PinholeCamera
from arms_cell.nodes import convert
from arms_cell.vision.guide_line import lateral_errors

# A reference top line: y = 0.2 + (x − 0.4)², z = 0.35, on 0.25..0.55 m (ordered by x).
X = np.linspace(0.25, 0.55, 31)
REFERENCE = np.column_stack([X, 0.2 + (X - 0.4) ** 2, np.full(31, 0.35)])


def on_reference(x: np.ndarray, dy: float = 0.0, dz: float = 0.0) -> np.ndarray:
    """Points at x on the reference's piecewise-linear interpolation, shifted by (dy, dz)."""
    return np.column_stack([x, np.interp(x, REFERENCE[:, 0], REFERENCE[:, 1]) + dy,
                            np.interp(x, REFERENCE[:, 0], REFERENCE[:, 2]) + dz])


# --- lateral_errors ---------------------------------------------------------------------------

def test_lateral_errors_are_zero_on_the_reference() -> None:
    rng = np.random.default_rng(3)
    x = np.sort(rng.uniform(0.25, 0.55, 50))
    errors = lateral_errors(on_reference(x), REFERENCE)
    assert errors.shape == (50,)
    np.testing.assert_allclose(errors, 0.0, atol=1e-15)
    np.testing.assert_allclose(lateral_errors(REFERENCE, REFERENCE), 0.0, atol=1e-15)


@pytest.mark.parametrize("dy", [0.002, -0.0035, 0.01])
def test_lateral_errors_of_a_shifted_line_are_the_shift(dy: float) -> None:
    x = np.sort(np.random.default_rng(4).uniform(0.25, 0.55, 40))
    errors = lateral_errors(on_reference(x, dy=dy, dz=0.004), REFERENCE)  # 4 mm off in z: still in the band
    assert errors.shape == (40,)
    np.testing.assert_allclose(errors, abs(dy), atol=1e-12)


def test_lateral_errors_interpolate_the_reference_between_its_points() -> None:
    reference = np.array([[0.0, 0.0, 0.3], [0.1, 0.01, 0.3], [0.2, 0.0, 0.32]])
    line = np.array([[0.05, 0.0, 0.3], [0.15, 0.0, 0.31]])
    np.testing.assert_allclose(lateral_errors(line, reference), [0.005, 0.005], atol=1e-15)


def test_lateral_errors_leave_out_points_off_the_reference_span_or_level() -> None:
    inside = on_reference(np.array([0.3, 0.4, 0.5]), dy=0.001)
    outside_x = on_reference(np.array([0.25, 0.55]), dy=0.003)
    outside_x[:, 0] += [-1e-6, 1e-6]  # just off the span's ends
    other_level = on_reference(np.array([0.32, 0.45]), dy=0.002, dz=-0.02)  # a lower level
    just_out = on_reference(np.array([0.35]), dy=0.002, dz=0.0051)  # |Δz| > the 5 mm band
    line = np.concatenate([outside_x[:1], inside[:1], other_level[:1], inside[1:2], just_out,
                           other_level[1:], inside[2:], outside_x[1:]])
    np.testing.assert_allclose(lateral_errors(line, REFERENCE), [0.001] * 3, atol=1e-12)
    # the band is a parameter: 25 mm takes the lower level's points in (and the 5.1 mm one)
    np.testing.assert_allclose(np.sort(lateral_errors(line, REFERENCE, level_band=0.025)),
                               [0.001] * 3 + [0.002] * 3, atol=1e-12)
    # the span's end points themselves count
    np.testing.assert_allclose(lateral_errors(REFERENCE[[0, -1]] + [0, 0.004, 0], REFERENCE), 0.004, atol=1e-12)
    assert lateral_errors(outside_x, REFERENCE).size == 0


# --- CameraLineFigures ------------------------------------------------------------------------

def test_camera_line_figures_of_a_synthetic_sequence() -> None:
    figures = CameraLineFigures()
    x = np.array([0.3, 0.4, 0.5])
    # passage 0: one frame with errors 1, 1, 4 mm: RMS √6 mm, max 4 mm
    seen = on_reference(x) + np.array([[0, 0.001, 0], [0, -0.001, 0], [0, 0.004, 0]])
    figures.add(0, seen, REFERENCE)
    figures.add(0, None, None)  # nothing to see: ignored
    figures.add(0, on_reference(x, dy=0.05), None)  # a line but no truth: ignored
    # passage 1: errors 2 mm everywhere, then none seen, then a line all outside the truth's span
    figures.add(1, on_reference(x, dy=0.002), REFERENCE)
    figures.add(1, None, REFERENCE)
    figures.add(1, on_reference(x) + [0.5, 0, 0], REFERENCE)
    # passage 2: errors 3 mm, and 0 mm
    figures.add(2, on_reference(x, dy=-0.003), REFERENCE)
    figures.add(2, on_reference(x), REFERENCE)

    assert figures.missed == {1: 2}
    assert sorted(figures.frames) == [0, 1, 2]
    np.testing.assert_allclose(figures.frames[0], [(math.sqrt(6e-6), 0.004)], atol=1e-12)
    np.testing.assert_allclose(figures.frames[1], [(0.002, 0.002)], atol=1e-12)
    np.testing.assert_allclose(figures.frames[2], [(0.003, 0.003), (0.0, 0.0)], atol=1e-12)

    summary = figures.summary()
    assert summary["frames"] == 4 and summary["frames_missed"] == 2
    assert summary["rms_mean_m"] == pytest.approx((math.sqrt(6e-6) + 0.002 + 0.003) / 4)
    assert summary["rms_max_m"] == pytest.approx(0.003)
    assert summary["max_m"] == pytest.approx(0.004)
    by_passage = {p["passage"]: p for p in summary["passages"]}
    assert [p["passage"] for p in summary["passages"]] == [0, 1, 2]
    assert by_passage[0] == pytest.approx({"passage": 0, "frames": 1, "frames_missed": 0, "rms_mean_m": math.sqrt(6e-6),
                                           "rms_max_m": math.sqrt(6e-6), "max_m": 0.004})
    assert by_passage[1] == pytest.approx({"passage": 1, "frames": 1, "frames_missed": 2, "rms_mean_m": 0.002,
                                           "rms_max_m": 0.002, "max_m": 0.002})
    assert by_passage[2] == pytest.approx({"passage": 2, "frames": 2, "frames_missed": 0, "rms_mean_m": 0.0015,
                                           "rms_max_m": 0.003, "max_m": 0.003})


def test_camera_line_figures_of_a_passage_with_every_frame_missed() -> None:
    figures = CameraLineFigures()
    figures.add(3, None, REFERENCE)
    figures.add(3, None, REFERENCE)
    summary = figures.summary()
    assert summary["frames"] == 0 and summary["frames_missed"] == 2
    assert summary["rms_mean_m"] is None and summary["rms_max_m"] is None and summary["max_m"] is None
    assert summary["passages"] == [{"passage": 3, "frames": 0, "frames_missed": 2, "rms_mean_m": None,
                                    "rms_max_m": None, "max_m": None}]
    assert CameraLineFigures().summary() == {"frames": 0, "frames_missed": 0, "rms_mean_m": None,
                                             "rms_max_m": None, "max_m": None, "passages": []}


# --- sensor_msgs/Image and CameraInfo ---------------------------------------------------------

STAMP = Time(sec=12, nanosec=345_000_000)
CAMERA = PinholeCamera(width=320, height=240, fov_y=60.0, near=0.05, far=2.0)


def test_rgb8_image_round_trip_is_exact() -> None:
    rgb = np.random.default_rng(11).integers(0, 256, (7, 5, 3), dtype=np.uint8)
    msg = convert.image(STAMP, "camera_optical", rgb)
    assert (msg.encoding, msg.height, msg.width, msg.step, msg.is_bigendian) == ("rgb8", 7, 5, 15, 0)
    assert msg.header.frame_id == "camera_optical" and msg.header.stamp == STAMP
    assert len(msg.data) == 7 * 5 * 3
    back = convert.pixels_of_image(msg)
    assert back.dtype == np.uint8 and back.shape == (7, 5, 3)
    np.testing.assert_array_equal(back, rgb)
    assert bytes(msg.data[:3]) == rgb[0, 0].tobytes()  # rows top to bottom, channels r, g, b


def test_32fc1_depth_round_trip_is_bit_exact_with_nans() -> None:
    rng = np.random.default_rng(12)
    depth = rng.uniform(0.05, 2.0, (6, 9)).astype(np.float32)
    depth[rng.random((6, 9)) < 0.3] = np.nan  # nothing seen there
    depth[0, 0] = np.nan
    msg = convert.image(STAMP, "camera_optical", depth)
    assert (msg.encoding, msg.height, msg.width, msg.step) == ("32FC1", 6, 9, 36)
    back = convert.pixels_of_image(msg)
    assert back.dtype == np.float32 and back.shape == (6, 9)
    np.testing.assert_array_equal(np.isnan(back), np.isnan(depth))
    np.testing.assert_array_equal(back.view(np.uint32), depth.view(np.uint32))  # bit for bit


def test_image_of_a_non_contiguous_array_is_its_pixels() -> None:
    rgb = np.random.default_rng(13).integers(0, 256, (8, 10, 4), dtype=np.uint8)[:, ::2, :3]  # as from RGBA
    np.testing.assert_array_equal(convert.pixels_of_image(convert.image(STAMP, "f", rgb)), rgb)


def test_camera_info_carries_the_intrinsics() -> None:
    info = convert.camera_info(STAMP, "camera_optical", CAMERA)
    assert info.header.frame_id == "camera_optical" and info.header.stamp == STAMP
    assert (info.width, info.height) == (320, 240)
    assert info.distortion_model == "plumb_bob"
    np.testing.assert_array_equal(info.d, np.zeros(5))
    f = 120.0 / math.tan(math.radians(30.0))  # (H/2) / tan(fov_y/2) = 207.85 px
    np.testing.assert_allclose(np.reshape(info.k, (3, 3)), [[f, 0, 160.0], [0, f, 119.0], [0, 0, 1]], rtol=1e-15)
    np.testing.assert_allclose(np.reshape(info.p, (3, 4)), [[f, 0, 160.0, 0], [0, f, 119.0, 0], [0, 0, 1, 0]],
                               rtol=1e-15)
    np.testing.assert_array_equal(np.reshape(info.r, (3, 3)), np.eye(3))
    np.testing.assert_array_equal(np.reshape(info.k, (3, 3)), CAMERA.K)


def good_image() -> Image:
    return convert.image(STAMP, "f", np.zeros((4, 6, 3), dtype=np.uint8))


def test_an_unknown_encoding_is_refused_by_name() -> None:
    msg = good_image()
    msg.encoding = "mono16"
    with pytest.raises(ValueError, match=r"'mono16'.*rgb8"):
        convert.pixels_of_image(msg)


@pytest.mark.parametrize("field, value", [("width", 5), ("height", 5), ("step", 20)])
def test_a_size_that_does_not_match_the_data_is_refused(field: str, value: int) -> None:
    msg = good_image()
    setattr(msg, field, value)
    with pytest.raises(ValueError, match=r"72 bytes for \d+ x \d+ rgb8"):
        convert.pixels_of_image(msg)


def test_data_shorter_than_the_size_is_refused() -> None:
    msg = convert.image(STAMP, "f", np.zeros((4, 6), dtype=np.float32))
    msg.data = msg.data[:-4]
    with pytest.raises(ValueError, match=r"92 bytes for 6 x 4 32FC1, step 24"):
        convert.pixels_of_image(msg)


# An array the camera does not produce is refused with a ValueError naming what is supported.
@pytest.mark.parametrize("pixels", [np.zeros((4, 6), dtype=np.uint16), np.zeros((4, 6, 3), dtype=np.float32),
                                    np.zeros((4, 6, 4), dtype=np.uint8), np.zeros(6, dtype=np.float32)],
                         ids=["mono16", "float-rgb", "rgba8", "one-dimensional"])
def test_an_unsupported_array_is_refused_with_a_value_error(pixels: np.ndarray) -> None:
    with pytest.raises(ValueError, match=r"rgb8.*32FC1"):
        convert.image(STAMP, "f", pixels)


def test_a_big_endian_depth_array_goes_out_little_endian_and_comes_back_equal() -> None:
    depth = np.arange(24, dtype=">f4").reshape(4, 6) / 7.0
    msg = convert.image(STAMP, "f", depth)
    assert msg.is_bigendian == 0 and msg.encoding == "32FC1"
    np.testing.assert_array_equal(convert.pixels_of_image(msg), depth.astype("<f4"))
