"""Parameters of the simulated camera (§II-D)."""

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

    def check(self) -> None:
        if self.min_points > self.samples:
            raise ConfigError("min_points", self.min_points, f"an integer <= camera.samples = {self.samples}")
