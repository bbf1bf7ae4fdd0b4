"""Cutting trajectory of one passage (§III-B of the paper, equations (7)–(14)).

The guide line is fitted by a quadratic y = a2 x² + a1 x + a0 (7) in the world xy plane; the
knife runs along it at the passage depth z, its arc length s(t) following a quintic that
meets (9)–(11), and its heading follows the curve's tangent (12)–(14).
Units: metres, seconds, radians; vectors in the world frame.

Corrections to the paper (DESIGN.md): (8) is the arc length, with the square under the root;
(13) is θ = atan(dy/dx), the heading, not the slope itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from arms_cell.errors import ArmsCellError, ConfigError

#: Knife orientation before a passage (12): the knife's z axis points down (−z world).
R_INIT = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])

#: Below this change of slope over an interval the closed form of (8) loses digits to
#: cancellation; Simpson's rule is then exact to rounding (its error ~ L·(Δslope)⁴ / 2880).
_SMALL_SLOPE_CHANGE = 1e-3


class TrajectoryError(ArmsCellError, ValueError):
    """The guide line cannot give a trajectory (too few points, or all at one x)."""


def fit_quadratic(points: ArrayLike) -> NDArray[np.float64]:
    """Least-squares fit of y = a2 x² + a1 x + a0 (7) to guide-line points.

    Args: points: (M, 2) or (M, 3) rows [x, y, ...] (m), M ≥ 3 with at least 3 distinct x.
    Returns: coefficients [a0, a1, a2] (lowest degree first, numpy.polynomial order).
    """
    xy = np.asarray(points, dtype=float)
    if xy.ndim != 2 or xy.shape[1] < 2:
        raise TrajectoryError(f"guide-line points must have shape (M, 2) or (M, 3), got {xy.shape}")
    x, y = xy[:, 0], xy[:, 1]
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise TrajectoryError("guide-line points must be finite")
    if len(np.unique(x)) < 3:
        raise TrajectoryError(f"a quadratic needs 3 distinct x, got {len(np.unique(x))}")
    return P.polyfit(x, y, 2)


def arc_length(coeffs: ArrayLike, x_from: float, x_to: float) -> float:
    """Signed arc length (8) of y = a2 x² + a1 x + a0 from x_from to x_to (m).

    D = ∫ sqrt(1 + y'²) dx. With u = y' = 2 a2 x + a1 (du = 2 a2 dx),
    D = [u sqrt(1 + u²) + asinh(u)] / (4 a2) between u(x_from) and u(x_to).
    """
    _, a1, a2 = _quadratic(coeffs)
    u_from, u_to = 2 * a2 * x_from + a1, 2 * a2 * x_to + a1
    if abs(u_to - u_from) < _SMALL_SLOPE_CHANGE:
        u_mid = 0.5 * (u_from + u_to)
        mean_speed = (math.hypot(1, u_from) + 4 * math.hypot(1, u_mid) + math.hypot(1, u_to)) / 6
        return mean_speed * (x_to - x_from)
    return (_length_primitive(u_to) - _length_primitive(u_from)) / (4 * a2)


def _length_primitive(u: float) -> float:
    """u sqrt(1 + u²) + asinh(u): 4 a2 times a primitive of sqrt(1 + y'²) in x."""
    return u * math.hypot(1, u) + math.asinh(u)


@dataclass(frozen=True)
class QuinticTiming:
    """Arc length s(t) = D (10τ³ − 15τ⁴ + 6τ⁵), τ = t / T clamped to [0, 1]: the quintic
    with s(0) = 0, s(T) = D (9) and zero velocity (10) and acceleration (11) at both ends."""

    length: float
    duration: float

    def __call__(self, t: float) -> tuple[float, float, float]:
        """(s, ṡ, s̈) at time t (m, m/s, m/s²); at rest before 0 and after T."""
        tau = min(max(t / self.duration, 0.0), 1.0)
        D, T = self.length, self.duration
        s = D * tau**3 * (10 - 15 * tau + 6 * tau**2)
        s_dot = D / T * 30 * tau**2 * (1 - tau) ** 2
        s_ddot = D / T**2 * 60 * tau * (1 - tau) * (1 - 2 * tau)
        return s, s_dot, s_ddot


@dataclass(frozen=True)
class TrajectoryPoint:
    """Desired knife state at time t (world frame).

    Attributes: t (s); s: arc length travelled (m); position, velocity, acceleration (3,)
    (m, m/s, m/s²); rotation R^d (3, 3); omega, alpha (3,): angular velocity (rad/s) and
    acceleration (rad/s²), with dR/dt = [omega]x R.
    """

    t: float
    s: float
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    rotation: NDArray[np.float64]
    omega: NDArray[np.float64]
    alpha: NDArray[np.float64]


class PassageTrajectory:
    """The knife's desired motion over one passage along y = a2 x² + a1 x + a0 at z = depth.

    The knife goes from x_start to x_end (either direction) in ``duration`` seconds; x(s) inverts
    the arc length (8). Orientation (14): R^d = R_init Rz(−θ), θ = atan(y'(x)). Its x axis is
    then −(cos θ, sin θ, 0): tangent to the curve, pointing towards decreasing x (whatever the
    direction of travel); its y axis (−sin θ, cos θ, 0) is the in-plane normal; its z axis −z.
    Since R_init maps the z axis to −z, Rz(−θ) turns the knife by +θ about world z:
    omega = (0, 0, θ̇), alpha = (0, 0, θ̈).
    """

    def __init__(
        self, coeffs: ArrayLike, x_start: float, x_end: float, depth: float, duration: float
    ) -> None:
        """Args: coeffs [a0, a1, a2]; x_start, x_end: ends of the passage (m), distinct;
        depth: passage height z (m); duration T > 0 (s)."""
        self._coeffs = _quadratic(coeffs)
        self._x_start, self._x_end = _finite("x_start", x_start), _finite("x_end", x_end)
        if self._x_start == self._x_end:
            raise ConfigError("x_end", x_end, f"different from x_start = {x_start}")
        self._depth = _finite("depth", depth)
        self._direction = math.copysign(1.0, self._x_end - self._x_start)
        self._slope_coeffs = P.polyder(self._coeffs)
        self._length = abs(arc_length(self._coeffs, self._x_start, self._x_end))
        self._timing = QuinticTiming(self._length, _positive("duration", duration))

    @classmethod
    def with_mean_speed(
        cls, coeffs: ArrayLike, x_start: float, x_end: float, depth: float, mean_speed: float
    ) -> PassageTrajectory:
        """The passage timed by its mean speed along the curve (m/s): T = D / mean_speed."""
        x_from, x_to = _finite("x_start", x_start), _finite("x_end", x_end)
        length = abs(arc_length(_quadratic(coeffs), x_from, x_to))
        return cls(coeffs, x_start, x_end, depth, length / _positive("mean_speed", mean_speed))

    @property
    def coeffs(self) -> NDArray[np.float64]:
        """[a0, a1, a2] of the planned curve (7)."""
        return self._coeffs.copy()

    @property
    def duration(self) -> float:
        """T (s)."""
        return self._timing.duration

    @property
    def length(self) -> float:
        """D, the curve's length between the ends (m)."""
        return self._length

    @property
    def direction(self) -> float:
        """d = ±1, the sign of x_end − x_start (the knife's travel in x)."""
        return self._direction

    @property
    def depth(self) -> float:
        """Passage height z^d (m)."""
        return self._depth

    @property
    def start(self) -> NDArray[np.float64]:
        """Start position [x_start, y^d(x_start), depth] (m)."""
        return self._position(self._x_start)

    @property
    def end(self) -> NDArray[np.float64]:
        """End position [x_end, y^d(x_end), depth] (m)."""
        return self._position(self._x_end)

    def planned_y_at(self, x: float) -> float:
        """The planned y^d at x (m), from (7) (extrapolated beyond the ends).

        The online correction (18)–(19) uses it as y_c: Δy = y_g − y^d(x_knife), so that the
        corrected set point y*^d = y^d + Δy equals the guide line seen at the knife's x.
        """
        return float(P.polyval(x, self._coeffs))

    def x_at_arc_length(self, s: float) -> float:
        """x (m) where the arc length from x_start reaches s ∈ [0, D] (m).

        D(x_start, x) is monotone in x (its derivative is sqrt(1 + y'²) ≥ 1), so the root of
        D(x_start, x) = s is unique and bracketed by the passage's ends.
        """
        if s <= 0.0:
            return self._x_start
        if s >= self._length:
            return self._x_end

        def shortfall(x: float) -> float:
            return self._direction * arc_length(self._coeffs, self._x_start, x) - s

        x_lo, x_hi = sorted((self._x_start, self._x_end))
        return brentq(shortfall, x_lo, x_hi, xtol=1e-15)

    def sample(self, t: float) -> TrajectoryPoint:
        """Desired state at time t (s), t clamped to [0, T].

        With σ = sqrt(1 + y'²) and d = ±1 the direction of travel in x (ds/dx = d σ):
          ẋ = d ṡ / σ,  ẍ = d s̈ / σ − ẋ² y' y'' / σ²,  ẏ = y' ẋ,  ÿ = y'' ẋ² + y' ẍ,  ż = z̈ = 0;
          θ = atan y',  θ̇ = y'' ẋ / σ²,  θ̈ = y'' (ẍ σ² − 2 y' y'' ẋ²) / σ⁴  (y''' = 0).
        """
        t = min(max(t, 0.0), self.duration)
        s, s_dot, s_ddot = self._timing(t)
        x = self.x_at_arc_length(s)
        slope = float(P.polyval(x, self._slope_coeffs))
        slope_rate = 2.0 * self._coeffs[2]  # y'' = dy'/dx, constant for a quadratic
        sigma_squared = 1.0 + slope**2
        sigma = math.sqrt(sigma_squared)
        x_dot = self._direction * s_dot / sigma
        x_ddot = self._direction * s_ddot / sigma - x_dot**2 * slope * slope_rate / sigma_squared
        y_dot = slope * x_dot
        y_ddot = slope_rate * x_dot**2 + slope * x_ddot
        theta = math.atan(slope)
        theta_dot = slope_rate * x_dot / sigma_squared
        theta_ddot = slope_rate * (
            x_ddot / sigma_squared - 2 * slope * slope_rate * x_dot**2 / sigma_squared**2
        )
        return TrajectoryPoint(
            t=t,
            s=s,
            position=self._position(x),
            velocity=np.array([x_dot, y_dot, 0.0]),
            acceleration=np.array([x_ddot, y_ddot, 0.0]),
            rotation=knife_rotation(theta),
            omega=np.array([0.0, 0.0, theta_dot]),
            alpha=np.array([0.0, 0.0, theta_ddot]),
        )

    def _position(self, x: float) -> NDArray[np.float64]:
        return np.array([x, self.planned_y_at(x), self._depth])


def knife_rotation(theta: float) -> NDArray[np.float64]:
    """R^d = R_init Rz(−θ) (14) for the heading θ (rad)."""
    c, s = math.cos(theta), math.sin(theta)
    rz_minus_theta = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return R_INIT @ rz_minus_theta


def _quadratic(coeffs: ArrayLike) -> NDArray[np.float64]:
    try:
        values = np.asarray(coeffs, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("coeffs", coeffs, "3 finite numbers [a0, a1, a2]") from None
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise ConfigError("coeffs", coeffs, "3 finite numbers [a0, a1, a2]")
    return values


def _finite(name: str, value: float) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, value, "a finite number") from None
    if not math.isfinite(number):
        raise ConfigError(name, value, "a finite number")
    return number


def _positive(name: str, value: float) -> float:
    number = _finite(name, value)
    if number <= 0.0:
        raise ConfigError(name, value, "a finite number > 0")
    return number
