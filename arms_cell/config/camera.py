"""Parameters of the simulated camera (§II-D) and of where the guide line comes from."""

from __future__ import annotations

from dataclasses import dataclass

from arms_cell.config.spec import ParamGroup, param
from arms_cell.errors import ConfigError


@dataclass(frozen=True)
class CameraParams(ParamGroup):
    """The camera: its rate and latency (the cell's timing), its noise, how the line is sampled."""

    noise_sigma: float = param(0.0002, "Gaussian noise on each coordinate of each point, m", 0.0, 0.05)
    rate_hz: float = param(30.0, "image rate, Hz", 0.1, 1000.0)
    latency: float = param(0.01, "time from an image to its guide line being usable, s", 0.0, 1.0)
    seed: int = param(7, "seed of the noise generator", 0, 2**31 - 1)
    samples: int = param(40, "points per guide line (x samples over the line's extent, ends included)", 2, 10000)
    min_points: int = param(5, "fewer points than this: no guide line (a quadratic needs 3)", 3, 10000)
    column_half_width: float = param(0.012, "x half-width of a column when finding the top of the surface, m",
                                     1e-4, 0.1)
    lone_link_half_width: float = param(0.002, "x half-length of the straight piece the guide line is through a "
                                        "lone link (or links at one x), m: one link gives the valley's place, not "
                                        "its direction, so the piece is flat in y and short (read 1 cm from the link, "
                                        "it missed the curved valley's offset by its slope there)", 1e-4, 0.1)
    cut_level_band: float = param(0.005, "while a passage is cut, the geometric line is the midline between "
                                  "the two faces' nodes of the links, intact or cut, whose midpoints lie within this "
                                  "height of its depth (the level cut, on both sides of the cutting front), m", 1e-4, 0.1)
    width: int = param(320, "image width (vision.source camera), pixels", 16, 4096)
    height: int = param(240, "image height (vision.source camera), pixels", 16, 4096)
    fov_y: float = param(60.0, "vertical field of view (vision.source camera), deg", 5.0, 150.0)
    near: float = param(0.05, "near clipping distance of the rendering (vision.source camera), m", 1e-3, 10.0)
    far: float = param(2.0, "far clipping distance of the rendering (vision.source camera), m", 0.01, 100.0)

    def check(self) -> None:
        if self.min_points > self.samples:
            raise ConfigError("min_points", self.min_points, f"an integer <= camera.samples = {self.samples}")
        if self.far <= self.near:
            raise ConfigError("far", self.far, f"a distance > camera.near = {self.near} m")


@dataclass(frozen=True)
class VisionParams(ParamGroup):
    """Where the guide line comes from."""

    source: str = param("geometric", "geometric: read off the intact links' nodes (the paper's equivalent visual "
                        "primitive); camera: extracted from the images of the eye-in-hand camera on camera_arm",
                        choices=("geometric", "camera"))
