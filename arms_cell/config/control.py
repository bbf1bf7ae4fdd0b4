"""Parameters of the two arms' control laws (eqs. (15)-(20))."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arms_cell.config.spec import ParamGroup, param
from arms_cell.errors import ConfigError


@dataclass(frozen=True)
class RedundancyParams(ParamGroup):
    """Secondary task Z = -null_damping q_dot + null_stiffness (q_rest - q), projected by
    P = I - J+ J (eq. (16)), and the regularisation of J+."""

    null_damping: float = param(10.0, "null-space damping of the secondary task Z, 1/s", 0.0, 1e3)
    null_stiffness: float = param(0.0, "null-space pull toward the initial posture, 1/s^2", 0.0, 1e4)
    pinv_damping: float = param(1e-3, "damping of the pseudo-inverse J+ (in the units of J)", 0.0, 1.0)


@dataclass(frozen=True)
class PoseTaskParams(RedundancyParams):
    """Gains of the Cartesian computed torque (15)-(17) of a tool pose (critically damped by
    default: K_d = 2 sqrt(K_p))."""

    kp_position: float = param(900.0, "K_p, translation, 1/s^2", 0.0, 1e6)
    kd_position: float = param(60.0, "K_d, translation, 1/s", 0.0, 1e4)
    kp_orientation: float = param(400.0, "K_p, rotation, 1/s^2", 0.0, 1e6)
    kd_orientation: float = param(40.0, "K_d, rotation, 1/s", 0.0, 1e4)

    @property
    def kp(self) -> np.ndarray:
        """Diagonal K_p of eq. (15), [translation x3, rotation x3], 1/s^2."""
        return np.repeat([self.kp_position, self.kp_orientation], 3)

    @property
    def kd(self) -> np.ndarray:
        """Diagonal K_d of eq. (15), 1/s."""
        return np.repeat([self.kd_position, self.kd_orientation], 3)


@dataclass(frozen=True)
class CuttingControllerParams(PoseTaskParams):
    """Cartesian computed torque (15)-(17) and the online visual correction (18)-(19)."""

    online_correction: bool = param(True, "eqs. (18)-(19) on (experiment 2) or off (experiment 1)")
    correction_window: float = param(0.2, "Delta y is predicted from the camera lines of this last time window "
                                     "(least-squares quadratic in time), s", 0.0, 10.0)
    correction_horizon: float = param(0.0, "Delta y is predicted at most this long past the newest image, then "
                                      "held (0: the fit's value at the newest image, no feed-forward), s", 0.0, 1.0)
    correction_lost: str = param("auto", "when no line has come for correction_return_time past the horizon (the "
                                 "line lost, as the camera loses it near a passage's end), Delta y is held to the "
                                 "passage's end (hold) or returns to the plan with that time constant (return); "
                                 "auto: return with vision.source camera, else hold",
                                 choices=("auto", "hold", "return"))
    correction_return_time: float = param(0.05, "how long Delta y is held past the horizon before it returns, and "
                                          "the time constant of its return (correction_lost return), s", 1e-3, 10.0)
    max_correction: float = param(0.05, "bound on |Delta y|, m", 0.0, 0.5)
    correction_lookahead: float = param(0.02, "with vision.source camera, Delta y is measured this far ahead of "
                                        "the knife in x (the geometric line is read at the knife); with either, at "
                                        "the line's nearest point within this distance where the line does not "
                                        "reach there, m", 0.0, 0.2)
    correction_shape: bool = param(True, "Delta y adds the valley's shape between the measured point and the knife, "
                                   "from the lines of the last correction_window in which the knife's x was still "
                                   "ahead of the measured point (false: the offset measured ahead is applied as it "
                                   "is at the knife)")
    correction_level_band: float = param(0.005, "Delta y uses only guide-line points within this height of the "
                                         "knife's set point, m", 0.0, 0.1)


@dataclass(frozen=True)
class CameraControllerParams(PoseTaskParams):
    """The camera arm's pose task: the optical axis leaning ``view_tilt`` from straight down
    toward -x (image right along +x), aimed at a point ``lead`` ahead of the knife's set point
    in x at the height ``aim_height``, from the height ``camera_height``; the aim's x clamped
    to [aim_x_min, aim_x_max] and smoothed by a critically damped filter
    x_ddot = (a - x) / T^2 - 2 x_dot / T (T = ``smoothing_time``)."""

    null_stiffness: float = param(25.0, "null-space pull toward the initial posture, 1/s^2 (critically damped "
                                  "with null_damping 10 1/s: the posture does not drift over the passages)",
                                  0.0, 1e4)
    camera_height: float = param(0.70, "z of the optical centre in the world (0.35 m above the meat's top; "
                                 "fixed: the camera does not follow the knife's descents), m", -1.0, 3.0)
    aim_height: float = param(0.35, "z of the point the optical axis is aimed at (the meat's top), m", -1.0, 3.0)
    view_tilt: float = param(25.0, "the optical axis leans this far from straight down toward -x: the camera "
                             "looks back at the valley from beyond the aim, under the cutting arm's wrist (which "
                             "hides the valley around the knife from straight above), deg", 0.0, 60.0)
    lead: float = param(0.05, "the camera looks this far ahead of the knife along its travel in x, m", 0.0, 0.5)
    aim_x_min: float = param(0.34, "the aim's x is clamped to [aim_x_min, aim_x_max] (from 0.35 m over the top, "
                             "tilted 25 deg, the default image spans x -0.17..0.57 m at the top at aim_x_min: the "
                             "whole valley x 0.25..0.55 m stays in view), m", -3.0, 3.0)
    aim_x_max: float = param(0.42, "upper end of the aim's x (the camera then sees the meat to its end at x 0.55 m and keeps joint 4 10 deg from its limit), m", -3.0, 3.0)
    smoothing_time: float = param(0.15, "T of the aim's critically damped filter (a ramp at v lags 2 T v), s",
                                  1e-3, 10.0)

    def check(self) -> None:
        if self.aim_x_max < self.aim_x_min:
            raise ConfigError("aim_x_max", self.aim_x_max, f">= aim_x_min = {self.aim_x_min}")
        if self.camera_height <= self.aim_height:
            raise ConfigError("camera_height", self.camera_height, f"> aim_height = {self.aim_height} m")


@dataclass(frozen=True)
class PullingControllerParams(RedundancyParams):
    """Impedance control at a set force (20), with a travel stop along the pull."""

    desired_force: float = param(100.0, "pulling force |h^d|, N", 0.0, 300.0)
    force_direction: tuple[float, ...] = param([0.0, 1.0, 0.0], "pulling direction (world; normalised, non-zero)",
                                               -1.0, 1.0, 3)
    inertia: float = param(4.0, "desired inertia M (lambda = 1/M), kg", 0.01, 1e3)
    damping: float = param(250.0, "desired damping D, N s/m", 0.0, 1e5)
    stiffness: float = param(3000.0, "desired stiffness K across the pull, N/m", 0.0, 1e6)
    force_gain: float = param(1.0, "k_f, force error gain (dimensionless)", 0.0, 100.0)
    rotation_stiffness: float = param(200.0, "K for orientation, N m/rad", 0.0, 1e5)
    rotation_damping: float = param(20.0, "D for orientation, N m s/rad", 0.0, 1e4)
    rotation_inertia: float = param(0.2, "M for orientation, kg m^2", 1e-4, 1e3)
    max_travel: float = param(0.25, "safety travel limit along the pull before the stop spring (sized to the "
                              "workspace: a normal run stays well within it), m", 0.0, 1.0)
    travel_stiffness: float = param(5000.0, "stop-spring stiffness beyond max_travel, N/m", 0.0, 1e6)

    def check(self) -> None:
        if float(np.linalg.norm(self.force_direction)) < 1e-9:
            raise ConfigError("force_direction", list(self.force_direction), "a non-zero vector")

    @property
    def direction(self) -> np.ndarray:
        """The unit pulling direction (world)."""
        direction = np.asarray(self.force_direction, dtype=float)
        return direction / np.linalg.norm(direction)
