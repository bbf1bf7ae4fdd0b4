"""The cutting arm: Cartesian computed torque (eqs. 15-17) with online visual correction (18)-(19).

w_x = x_ddot^d + K_d Delta x_dot + K_p Delta x - J_dot q_dot                     (15)

The online correction shifts the desired y by Delta y = y_g - y_c (19). ``y_c`` is read as the
planned y^d at the knife's current x, and y_g as the guide line seen at that x, so that
the corrected set point y*^d = y^d + Delta y puts the knife on the guide line (reading y_c as
the knife's own y would only halve the error at steady state). Only the line's points at the
knife's level (within ``correction_level_band``) count. The geometric camera's line of the level
cut (:func:`arms_cell.vision.guide_line.level_line`) shows the valley on both sides of the cutting
front, and is read at the knife; the camera's image line ends at the front (the images see the
top of the intact links, and behind the front that is the next level), and is read
``correction_lookahead`` ahead of the knife, where it is the intact valley. Either is read at the
line's nearest point within ``correction_lookahead`` where it does not reach there (the passage's
ends).
Each line is carried forward from its image's stamp toward the current time (at most
``correction_horizon``), with Delta y's rate and acceleration fed forward
(:class:`PredictiveCorrection`); Delta y starts from the latest line at the cut's start, and
where the line is lost (``correction_lost``) it is held or returns to the plan.
With ``correction_shape``, the offset measured ahead is carried back to the knife by the valley's
shape seen in the earlier lines (:class:`ValleyShape`): the valley's offset from the plan changes
along x, by as much over the lookahead as the correction itself corrects.
The law (15)-(17) alone (:class:`CartesianComputedTorque`) is also the camera arm's pose task.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from arms_cell.config.control import CuttingControllerParams, PoseTaskParams
from arms_cell.control.cartesian import CartesianTarget, TorqueOutput, joint_torque, pose_error, twist_error
from arms_cell.model.robot import ArmModel, ArmState


class PredictiveCorrection:
    """Δy of eq. (19) carried forward from the camera lines' stamps to the current time.

    Each new line j, stamped t_j (its image's time), gives one measurement
    δ_j = y_g,j(x_j) − y^d(x_j) at the measuring point x_j when the line arrives. Over the measurements
    of the last ``window`` seconds a polynomial in τ = t_j − t (degree min(2, n − 1) for n
    measurements) is fitted by least squares,

        δ(τ) ≈ c0 + c1 τ + c2 τ²,

    and at the current time t (τ = 0) the correction is Δy = c0 with its rate Δẏ = c1 (m/s)
    and acceleration Δÿ = 2 c2 (m/s²), which go into the set point's velocity and acceleration
    as feed-forward. The camera's latency and frame period are thus compensated: a valley
    moving at constant speed (δ linear in t) or constant acceleration is followed with zero
    lag. The prediction reaches at most ``horizon`` (s) past the newest image: where no line
    covers the knife any more (the passage's end), Δy holds the value Δy_h it has there and the
    feed-forward stops, rather than extrapolating the fit. With ``return_time`` T > 0, a line
    lost for longer (age a = t − t_n > horizon + T) is taken as knowing nothing of the valley
    any more, and Δy returns to the plan, Δy = Δy_h exp(−(a − horizon − T) / T).
    |Δy| ≤ ``bound`` (m); when the bound binds, the feed-forward is dropped.

    The fit changes only with the measurements: it is made once per line, as
    δ ≈ b0 + b1 u + b2 u² in u = t_j − t_n (t_n the newest stamp), and shifted to the time of
    each prediction, e = min(t, t_n + horizon) − t_n: c0 = b0 + b1 e + b2 e², c1 = b1 + 2 b2 e,
    c2 = b2 (the same least-squares polynomial, expanded about another time).
    """

    def __init__(self, window: float, horizon: float, bound: float, return_time: float = 0.0) -> None:
        self.window = window
        self.horizon = horizon
        self.bound = bound
        self.return_time = return_time
        self._stamps: list[float] = []
        self._deltas: list[float] = []
        self._fit = (0.0, 0.0, 0.0)  # (b0, b1, b2): m, m/s, m/s²

    def reset(self) -> None:
        """Forget every measurement (between passages)."""
        self._stamps.clear()
        self._deltas.clear()

    @property
    def last_stamp(self) -> float:
        """Stamp of the newest measurement (s; −inf before any)."""
        return self._stamps[-1] if self._stamps else -np.inf

    def measure(self, stamp: float, delta: float) -> None:
        """Add δ (m) of the line stamped ``stamp`` (s; ignored unless newer than the last)."""
        if stamp <= self.last_stamp:
            return
        self._stamps.append(float(stamp))
        self._deltas.append(float(delta))
        while self._stamps[0] < stamp - self.window:
            del self._stamps[0], self._deltas[0]
        u = np.asarray(self._stamps) - self._stamps[-1]
        degree = min(2, u.size - 1)
        coeffs = np.polynomial.polynomial.polyfit(u, self._deltas, degree) if degree > 0 else [self._deltas[0]]
        b = [0.0, 0.0, 0.0]
        b[:len(coeffs)] = (float(c) for c in coeffs)
        self._fit = (b[0], b[1], b[2])

    def predict(self, t: float) -> tuple[float, float, float]:
        """(Δy, Δẏ, Δÿ) at time ``t`` (s): m, m/s, m/s²; zeros before any measurement."""
        if not self._stamps:
            return 0.0, 0.0, 0.0
        age = t - self.last_stamp
        e = min(age, self.horizon)
        b0, b1, b2 = self._fit
        delta = b0 + (b1 + b2 * e) * e
        if e < age or abs(delta) > self.bound:
            held = min(max(delta, -self.bound), self.bound)
            lost = age - self.horizon - self.return_time
            if self.return_time > 0.0 and lost > 0.0:
                return held * np.exp(-lost / self.return_time), 0.0, 0.0
            return held, 0.0, 0.0
        return delta, b1 + 2.0 * b2 * e, 2.0 * b2


def guide_y_at(guide_line: np.ndarray, x: float, z: float | None = None, band: float = np.inf,
               reach: float = 0.0) -> tuple[float, float] | None:
    """(x_seen, y) of the guide line (points ordered by x, (M, 3)) nearest ``x`` (m): x itself
    inside the line's span, else the span's nearer end if within ``reach`` (m); None otherwise.

    With ``z`` (m), only the points within ``band`` (m) of that height count: where the top of
    the seen surface drops below the knife's level (links just cut behind the knife, the end
    columns of a deformed object), the line there is another level's, whose y differs by the
    surface's lean and the valley's opening, so it must not steer the knife.
    """
    if z is not None:
        guide_line = guide_line[np.abs(guide_line[:, 2] - z) <= band]
    if guide_line.shape[0] < 2:
        return None
    xs = guide_line[:, 0]
    x_seen = float(np.clip(x, xs[0], xs[-1]))
    if abs(x_seen - x) > reach:
        return None
    return x_seen, float(np.interp(x_seen, xs, guide_line[:, 1]))


class ValleyShape:
    """The valley's offset from the planned line between two x, from the lines seen earlier.

    A line j (stamped t_j, measured at x_j: the knife's x when it came, or ``correction_lookahead``
    ahead of it) still saw, ahead of x_j, the valley where the knife is now. With
    δ_j(x) = y_g,j(x) − y^d(x) the offset of line j from the plan (its points at the knife's level),
    the shape between the point measured now x_m and the knife's x_k is

        s = mean_j [δ_j(x_k) − δ_j(x_m)]

    over the lines whose measuring point had not passed x_k (direction · (x_k − x_j) ≥ 0), the
    newest of them and those up to ``window`` (s) older. δ(x_m) + s is then the offset at x_k,
    the valley's shape taken from the earlier lines and its motion since from the latest one.
    """

    def __init__(self, window: float) -> None:
        self.window = window
        self._lines: list[tuple[float, float, np.ndarray]] = []  # (t_j s, x_j m, the line's level points)

    def reset(self) -> None:
        """Forget every line (between passages)."""
        self._lines.clear()

    def add(self, stamp: float, x_measured: float, level_line: np.ndarray) -> None:
        """Keep line ``level_line`` ((M, 3) m, ordered by x, at the knife's level), measured at x (m)."""
        self._lines.append((float(stamp), float(x_measured), level_line))

    def between(self, x_knife: float, x_measured: float, direction: float,
                planned_y_at: Callable[[float], float], reach: float) -> float | None:
        """s (m) from x_m = ``x_measured`` to x_k = ``x_knife``; None if no line saw both (x_m
        read up to ``reach`` (m) beyond a line's end, as the correction reads it)."""
        earlier = [(stamp, line) for stamp, x_j, line in self._lines if direction * (x_knife - x_j) >= 0.0]
        if not earlier:
            return None
        oldest = earlier[-1][0] - self.window
        shapes = []
        for stamp, line in earlier:
            at_knife = guide_y_at(line, x_knife) if stamp >= oldest else None
            at_measured = guide_y_at(line, x_measured, reach=reach) if at_knife is not None else None
            if at_measured is not None:
                shapes.append((at_knife[1] - planned_y_at(at_knife[0])) - (at_measured[1] - planned_y_at(at_measured[0])))
        return float(np.mean(shapes)) if shapes else None


class CartesianComputedTorque:
    """Eqs. (15)-(17) on a tool pose target, with torque limits (the cutting and camera arms)."""

    def __init__(self, model: ArmModel, params: PoseTaskParams, q_rest: np.ndarray) -> None:
        self.model = model
        self.params = params
        self.q_rest = np.asarray(q_rest, dtype=float)
        self.kp, self.kd = params.kp, params.kd  # diagonal K_p (1/s^2), K_d (1/s) of eq. (15)
        self.saturation_count = 0

    def torque(self, q: np.ndarray, v: np.ndarray, target: CartesianTarget, state: ArmState | None = None) -> TorqueOutput:
        """tau tracking ``target`` from (q, q_dot)."""
        state = state if state is not None else self.model.state(q, v)
        w_x = (
            np.concatenate([target.acceleration, target.alpha])
            + self.kd * twist_error(target, state)
            + self.kp * pose_error(target, state)
            - state.jdot_qdot
        )
        out = joint_torque(state, q, v, w_x, self.params, self.q_rest, self.model.limits.effort)
        self.saturation_count += int(out.saturated)
        return out


class ComputedTorqueController(CartesianComputedTorque):
    """Eqs. (15)-(17) for the cutting arm, with torque limits and the online correction."""

    params: CuttingControllerParams

    def __init__(self, model: ArmModel, params: CuttingControllerParams, q_rest: np.ndarray,
                 returns_when_lost: bool = False, reads_at_knife: bool = False) -> None:
        """``returns_when_lost``: Δy returns to the plan where the line is lost, else it is held;
        ``reads_at_knife``: the line is read at the knife (it shows the valley on both sides of
        the cutting front), else ``correction_lookahead`` ahead of it."""
        super().__init__(model, params, q_rest)
        self.reads_at_knife = reads_at_knife
        self.correction = PredictiveCorrection(params.correction_window, params.correction_horizon, params.max_correction,
                                               params.correction_return_time if returns_when_lost else 0.0)
        self.shape = ValleyShape(params.correction_window)

    def reset_correction(self) -> None:
        """Forget the lines of the passage (outside the cut)."""
        self.correction.reset()
        self.shape.reset()

    def reading_x(self, x_knife: float, direction: float) -> float:
        """x (m) at which a new line is read: the knife's x ``x_knife`` (``reads_at_knife``), or
        ``correction_lookahead`` ahead of it along the travel (``direction``)."""
        return x_knife + (0.0 if self.reads_at_knife else direction * self.params.correction_lookahead)

    def knife_x_following(self, target: CartesianTarget, state: ArmState, age: float, direction: float) -> float:
        """x_k = x + |ẋ^d| (K_d/K_p + age) along the travel (m): where the knife will be when it
        follows a change of its set point made now from a line ``age`` (s) old; the position loop
        trails a ramp of its set point by K_d/K_p, the steady lag of (15)."""
        params = self.params
        loop_lag = params.kd_position / params.kp_position if params.kp_position > 0.0 else 0.0
        return float(state.position[0]) + direction * abs(float(target.velocity[0])) * (loop_lag + age)

    def corrected(
        self,
        target: CartesianTarget,
        state: ArmState,
        guide_line: np.ndarray | None,
        stamp: float,
        planned_y_at: Callable[[float], float],
        t: float,
        direction: float = 1.0,
    ) -> CartesianTarget:
        """Eq. (18): y*^d = y^d + Δy, ẏ*^d = ẏ^d + Δẏ, ÿ*^d = ÿ^d + Δÿ at time ``t`` (s), Δ from
        :class:`PredictiveCorrection`; a line (stamped ``stamp``, s) not seen before is measured at
        the knife's x (``reads_at_knife``) or ``correction_lookahead`` ahead of it in x
        (``direction``: the sign of its travel), or at the nearest point of its level within that
        distance (the passage's ends).

        With ``correction_shape`` the measurement is carried to the knife by :class:`ValleyShape`,
        at the x the knife will have when it follows it (:meth:`knife_x_following`, the line being
        t − stamp old)."""
        if not self.params.online_correction:
            return target
        if guide_line is not None and stamp > self.correction.last_stamp:
            params = self.params
            lookahead, knife_z = params.correction_lookahead, float(target.position[2])
            level_line = guide_line[np.abs(guide_line[:, 2] - knife_z) <= params.correction_level_band]
            seen = guide_y_at(level_line, self.reading_x(float(state.position[0]), direction), reach=lookahead)
            if seen is not None:
                x_seen, y_guide = seen
                delta = y_guide - planned_y_at(x_seen)
                if params.correction_shape:
                    x_knife = self.knife_x_following(target, state, t - stamp, direction)
                    shape = self.shape.between(x_knife, x_seen, direction, planned_y_at, lookahead)
                    self.shape.add(stamp, x_seen, level_line)
                    delta += 0.0 if shape is None else shape
                self.correction.measure(stamp, delta)
        delta, rate, acceleration = self.correction.predict(t)
        position, velocity, accel = target.position.copy(), target.velocity.copy(), target.acceleration.copy()
        position[1] += delta
        velocity[1] += rate
        accel[1] += acceleration
        return replace(target, position=position, velocity=velocity, acceleration=accel)
