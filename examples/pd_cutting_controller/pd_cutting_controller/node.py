#!/usr/bin/env python3
"""A cutting controller of your own: Cartesian PD with gravity and Coriolis compensation.

It takes the role ``cutting_controller`` of the arms_cell graph, written only against the
contract of docs/roles.md, the topic table of docs/graph.md and the messages of
arms_cell_interfaces (no code of arms_cell is imported). Each control period it answers the
cutting arm's joint state of step k (stamp t_k) with the torques

    tau = J^T [Kp e_p + Dp (v_d - v) ; Ko e_o + Do (omega_d - omega)] + n(q, q_dot) - d_q q_dot
          + (I - J^T Lambda J A^-1) (k_n (q_r - q) - d_n q_dot)                            (N m)

e_p = p_d - p (m), e_o = log3(R_d R^T) (rad, world axes), [v; omega] = J q_dot (m/s, rad/s)
with J the 6x7 Jacobian of the knife's tool frame in world-aligned axes at the tool point,
n = C(q, q_dot) q_dot + g(q) (g alone without Coriolis compensation) and d_q a joint damping.
Kp, Dp are scalars; Ko, Do are diagonal in the knife's own axes, R diag(k, k, k_h) R^T: about
the blade's heading (its z axis) the arm's inertia is two orders of magnitude below that of a
tilt (joint 7 and the knife alone), so the heading has gains of its own. The last term holds
the arm's self-motion (7 joints for a 6-D task) near the posture q_r of the first joint state:
a joint spring-damper projected into the task's null space, dynamically consistent (A the
joint-space inertia, Lambda = (J A^-1 J^T)^-1: it gives the knife no acceleration). Without
it the self-motion drifts until joint 1 reaches its limit.

The set point (p_d, R_d, v_d, omega_d) is the KnifeMotion of the supervisor's decision of
step k - 2, sampled at t_k; before the first decision the knife holds the pose of the first
joint state.

Run it in a cell:  cell --experiment 2 --out out/pd --node cutting_controller='python3 node.py'
"""

from __future__ import annotations

import math
import signal
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
import rclpy
from arms_cell_interfaces.msg import KnifeMotion, SupervisorDecision
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

ARM = "cutting_arm"
#: The lockstep topics: reliable, transient-local, keep-last 1000 (docs/roles.md, "Start-up").
LOCKSTEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: The latched topics (/tf_static, the robot descriptions): reliable, transient-local, depth 1.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: The controllers use the supervisor's decision of step k - 2 (docs/roles.md, "The timing rule").
DECISION_DELAY = 2
#: The knife's orientation before a passage's heading is applied: its z axis points down.
R_INIT = np.diag([-1.0, 1.0, -1.0])


class RefusedConfiguration(ValueError):
    """The run's description or joint states do not fit the node: it exits 2 (docs/roles.md)."""


@dataclass(frozen=True)
class SetPoint:
    """The knife's desired pose and twist: position (m), rotation (world from tool), linear
    velocity (m/s) and angular velocity (rad/s), all in world axes."""

    position: np.ndarray
    rotation: np.ndarray
    velocity: np.ndarray
    omega: np.ndarray


def quintic(t: float, duration: float) -> tuple[float, float]:
    """Normalised progress s(t) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / T clamped to [0, 1],
    and its rate ds/dt (1/s): the quintic at rest (zero rate and acceleration) at both ends."""
    tau = min(max(t / duration, 0.0), 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2), 30.0 * tau**2 * (1.0 - tau) ** 2 / duration


def hold(position: np.ndarray, rotation: np.ndarray) -> Callable[[float], SetPoint]:
    """The knife held at rest at a pose."""
    still = SetPoint(position, rotation, np.zeros(3), np.zeros(3))
    return lambda t: still


def straight_move(motion: KnifeMotion) -> Callable[[float], SetPoint]:
    """KIND_MOVE: p(t) = p0 + s (p1 - p0) and R(t) = exp3(s phi) R0, phi = log3(R1 R0^T) (the
    shortest arc, world axes), with s the quintic progress over [t0, t0 + duration]."""
    p0 = np.array([motion.start.x, motion.start.y, motion.start.z])
    p1 = np.array([motion.end.x, motion.end.y, motion.end.z])
    r0 = np.array(motion.start_rotation, dtype=float).reshape(3, 3)
    phi = pin.log3(np.array(motion.end_rotation, dtype=float).reshape(3, 3) @ r0.T)
    t0, duration = motion.t0, motion.duration

    def sample(t: float) -> SetPoint:
        s, s_dot = quintic(t - t0, duration)
        return SetPoint(p0 + s * (p1 - p0), pin.exp3(s * phi) @ r0, s_dot * (p1 - p0), s_dot * phi)

    return sample


class Passage:
    """KIND_PASSAGE: the knife along y = a0 + a1 x + a2 x^2 at z = knife_height from x_start to
    x_end, its arc length from x_start following the quintic, L s(t) (L the passage's length).

    Arc length: S(x) = d * integral of sigma = sqrt(1 + y'^2) from x_start to x (16-point
    Gauss-Legendre, d = sign(x_end - x_start)); x(S) inverts it by Newton's method (d dS/dx =
    sigma >= 1, so the root is unique). Velocity: x_dot = d L s_dot / sigma, y_dot = y' x_dot,
    z_dot = 0. Heading theta = atan(y'): R_d = R_INIT Rz(-theta), whose x axis (-cos theta, -sin theta, 0)
    is tangent to the line (towards decreasing x), whose z axis points down; omega = (0, 0,
    theta_dot), theta_dot = y'' x_dot / sigma^2.
    """

    NODES, WEIGHTS = np.polynomial.legendre.leggauss(16)

    def __init__(self, motion: KnifeMotion) -> None:
        self.a0, self.a1, self.a2 = (float(a) for a in motion.line_coefficients)
        self.x_start, self.x_end, self.z = motion.x_start, motion.x_end, motion.knife_height
        self.t0, self.duration = motion.t0, motion.duration
        self.direction = math.copysign(1.0, self.x_end - self.x_start)
        self.length = self.arc_length(self.x_end)

    def slope(self, x: float) -> float:
        """y'(x) = a1 + 2 a2 x."""
        return self.a1 + 2.0 * self.a2 * x

    def arc_length(self, x: float) -> float:
        """S(x), the length of the line from x_start to x (m), counted positive in the direction
        of travel."""
        half = 0.5 * (x - self.x_start)
        xs = self.x_start + half * (self.NODES + 1.0)
        return self.direction * half * float(self.WEIGHTS @ np.sqrt(1.0 + (self.a1 + 2.0 * self.a2 * xs) ** 2))

    def x_at(self, length: float) -> float:
        """x (m) where S(x) = length, for 0 <= length <= L."""
        x = self.x_start + self.direction * length / math.hypot(1.0, self.slope(self.x_start))
        for _ in range(20):
            step = (self.arc_length(x) - length) / math.hypot(1.0, self.slope(x))
            x -= self.direction * step
            if abs(step) < 1e-13:
                break
        lo, hi = sorted((self.x_start, self.x_end))
        return min(max(x, lo), hi)

    def __call__(self, t: float) -> SetPoint:
        s, s_dot = quintic(t - self.t0, self.duration)
        x = self.x_at(s * self.length)
        slope = self.slope(x)
        sigma_sq = 1.0 + slope * slope
        x_dot = self.direction * self.length * s_dot / math.sqrt(sigma_sq)
        theta = math.atan(slope)
        c, sn = math.cos(theta), math.sin(theta)
        rotation = R_INIT @ np.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, 1.0]])
        y = self.a0 + (self.a1 + self.a2 * x) * x
        return SetPoint(np.array([x, y, self.z]), rotation, np.array([x_dot, slope * x_dot, 0.0]),
                        np.array([0.0, 0.0, 2.0 * self.a2 * x_dot / sigma_sq]))


def motion_of(motion: KnifeMotion) -> Callable[[float], SetPoint]:
    """The set point of a KnifeMotion as a function of sim time t (s)."""
    if motion.kind == KnifeMotion.KIND_PASSAGE:
        return Passage(motion)
    if motion.kind == KnifeMotion.KIND_MOVE:
        return straight_move(motion)
    raise ValueError(f"unknown KnifeMotion kind {motion.kind}")


def motion_key(motion: KnifeMotion) -> tuple[float, ...]:
    """Every number of a KnifeMotion: a motion is rebuilt only when one of them changes."""
    return (motion.kind, motion.t0, motion.duration, motion.start.x, motion.start.y, motion.start.z,
            motion.end.x, motion.end.y, motion.end.z, *motion.start_rotation, *motion.end_rotation,
            *motion.line_coefficients, motion.x_start, motion.x_end, motion.knife_height)


@dataclass(frozen=True)
class Gains:
    """Kp (N/m), Dp (N s/m); Ko (N m/rad), Do (N m s/rad) about the knife's x and y axes
    (tilt) and about its z axis (heading); d_q (N m s/rad); k_n (N m/rad), d_n (N m s/rad) of
    the null-space posture; whether C(q, q_dot) q_dot is compensated."""

    kp_position: float
    kd_position: float
    kp_orientation: float
    kd_orientation: float
    kp_heading: float
    kd_heading: float
    joint_damping: float
    null_stiffness: float
    null_damping: float
    coriolis: bool


class ArmModel:
    """The cutting arm from its robot description, placed at its base pose in the world."""

    def __init__(self, urdf: str, base: pin.SE3, tool_frame: str, gravity: float) -> None:
        """urdf: the description's XML; base: world -> the URDF's root link; tool_frame: the
        knife's frame in the description; gravity (m/s^2) along world -z."""
        self.model = pin.buildModelFromXML(urdf)
        for joint in range(1, self.model.njoints):  # pinocchio places the root's joints in the universe
            if self.model.parents[joint] == 0:
                self.model.jointPlacements[joint] = base * self.model.jointPlacements[joint]
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -gravity]), np.zeros(3))
        if not self.model.existFrame(tool_frame):
            raise RefusedConfiguration(f"the robot description has no frame {tool_frame!r}")
        self.tool = self.model.getFrameId(tool_frame)
        self.data = self.model.createData()
        self.joint_names = list(self.model.names)[1:]

    def pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p (m), R) of the tool frame in the world at q (rad)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        placement = self.data.oMf[self.tool]
        return placement.translation.copy(), placement.rotation.copy()

    def torque(self, q: np.ndarray, v: np.ndarray, target: SetPoint, posture: np.ndarray,
               gains: Gains) -> np.ndarray:
        """The law of this module's docstring at (q (rad), q_dot (rad/s)) with q_r = ``posture``
        (rad), N m."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jacobian = pin.getFrameJacobian(model, data, self.tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        placement = data.oMf[self.tool]
        twist = jacobian @ v
        rotation = placement.rotation
        e_o = rotation.T @ pin.log3(target.rotation @ rotation.T)  # in the knife's axes
        e_w = rotation.T @ (target.omega - twist[3:])
        tilt, heading = np.array([1.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
        moment = rotation @ ((gains.kp_orientation * tilt + gains.kp_heading * heading) * e_o
                             + (gains.kd_orientation * tilt + gains.kd_heading * heading) * e_w)
        force = gains.kp_position * (target.position - placement.translation) \
            + gains.kd_position * (target.velocity - twist[:3])
        wrench = np.concatenate([force, moment])
        compensation = pin.nonLinearEffects(model, data, q, v) if gains.coriolis else \
            pin.computeGeneralizedGravity(model, data, q)
        inertia = pin.crba(model, data, q)
        inertia = np.triu(inertia) + np.triu(inertia, 1).T  # crba fills the upper triangle
        posture_torque = gains.null_stiffness * (posture - q) - gains.null_damping * v
        mobility = jacobian @ np.linalg.solve(inertia, np.column_stack([jacobian.T, posture_torque]))
        null_torque = posture_torque - jacobian.T @ np.linalg.solve(mobility[:, :6], mobility[:, 6])
        return jacobian.T @ wrench + compensation - gains.joint_damping * v + null_torque


def stamp_ns(msg: Any) -> int:
    """A message's header stamp in ns."""
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class PdCuttingController(Node):
    """The node: stores each input, and answers every state whose inputs are in, in step order."""

    def __init__(self) -> None:
        super().__init__("pd_cutting_controller")  # the launcher's -r __node:=cutting_controller names it
        self.dt_ns = round(self.declare_parameter("sim.control_period", 0.001).value * 1e9)
        self.gravity = float(self.declare_parameter("sim.gravity", 9.81).value)
        self.tool_frame = f"{ARM}/{self.declare_parameter(f'{ARM}.tool_frame', 'knife_tip').value}"
        self.gains = Gains(
            self.gain("kp_position", 15000.0, "position stiffness Kp, N/m", 1e6),
            self.gain("kd_position", 200.0, "position damping Dp, N s/m", 1e5),
            self.gain("kp_orientation", 100.0, "tilt stiffness (about the knife's x, y axes), N m/rad", 1e5),
            self.gain("kd_orientation", 1.0, "tilt damping, N m s/rad", 1e4),
            self.gain("kp_heading", 30.0, "heading stiffness (about the knife's z axis), N m/rad", 1e4),
            self.gain("kd_heading", 0.15, "heading damping, N m s/rad", 1e2),
            self.gain("joint_damping", 0.1, "joint damping d_q, N m s/rad", 1e3),
            self.gain("null_stiffness", 10.0, "null-space posture stiffness k_n, N m/rad", 1e4),
            self.gain("null_damping", 2.0, "null-space posture damping d_n, N m s/rad", 1e3),
            bool(self.declare_parameter("pd.coriolis", True, ParameterDescriptor(
                description="compensate C(q, q_dot) q_dot besides g(q)")).value))
        self.urdf: str | None = None
        self.base: pin.SE3 | None = None
        self.arm: ArmModel | None = None
        self.order: list[int] | None = None  # the model's joints' indices in the joint state
        self.states: dict[int, JointState] = {}
        self.decisions: dict[int, KnifeMotion] = {}
        self.next_step = 0
        self.initial: Callable[[float], SetPoint] | None = None
        self.posture: np.ndarray | None = None  # q_r, the first joint state's (rad)
        self.motion: Callable[[float], SetPoint] | None = None
        self.key: tuple[float, ...] | None = None

        self.command = self.create_publisher(JointState, f"/{ARM}/effort_command", LOCKSTEP_QOS)
        self.create_subscription(JointState, f"/{ARM}/joint_states", self.on_state, LOCKSTEP_QOS)
        self.create_subscription(SupervisorDecision, "/supervisor/segment", self.on_decision, LOCKSTEP_QOS)
        self.create_subscription(String, f"/{ARM}/robot_description", self.on_description, LATCHED_QOS)
        self.create_subscription(TFMessage, "/tf_static", self.on_tf_static, LATCHED_QOS)

    def gain(self, name: str, default: float, description: str, upper: float) -> float:
        """Declare ``pd.<name>``, a number in [0, upper]; its value."""
        descriptor = ParameterDescriptor(description=description, floating_point_range=[
            FloatingPointRange(from_value=0.0, to_value=upper)])
        return float(self.declare_parameter(f"pd.{name}", default, descriptor).value)

    def on_state(self, msg: JointState) -> None:
        self.states[stamp_ns(msg) // self.dt_ns] = msg
        self.answer()

    def on_decision(self, msg: SupervisorDecision) -> None:
        self.decisions[stamp_ns(msg) // self.dt_ns] = msg.motion
        self.answer()

    def on_description(self, msg: String) -> None:
        self.urdf = msg.data
        self.answer()

    def on_tf_static(self, msg: TFMessage) -> None:
        for transform in msg.transforms:
            if transform.header.frame_id == "world" and transform.child_frame_id == f"{ARM}/link_0":
                r, t = transform.transform.rotation, transform.transform.translation
                self.base = pin.SE3(pin.Quaternion(r.w, r.x, r.y, r.z).toRotationMatrix(), np.array([t.x, t.y, t.z]))
        self.answer()

    def answer(self) -> None:
        """Answer every pending state, in step order, whose model and decision are in."""
        if self.arm is None:
            if self.urdf is None or self.base is None:
                return
            self.arm = ArmModel(self.urdf, self.base, self.tool_frame, self.gravity)
            self.get_logger().info(f"model of {len(self.arm.joint_names)} joints from /{ARM}/robot_description, "
                                   f"tool frame {self.tool_frame}; gains {self.gains}")
        while self.next_step in self.states:
            k = self.next_step
            if k >= DECISION_DELAY and k - DECISION_DELAY not in self.decisions:
                return
            msg = self.states.pop(k)
            if self.order is None:
                self.order = self.joint_order(msg)
            q = np.array(msg.position)[self.order]
            v = np.array(msg.velocity)[self.order]
            if self.initial is None:
                self.initial, self.posture = hold(*self.arm.pose(q)), q
            target = self.set_point(k)(k * self.dt_ns * 1e-9)
            torque = self.arm.torque(q, v, target, self.posture, self.gains)
            self.command.publish(JointState(header=msg.header, effort=torque.tolist()))
            self.next_step = k + 1

    def joint_order(self, msg: JointState) -> list[int]:
        """Where each of the model's joints is in the joint states (by name; in order without names)."""
        names = list(msg.name) or self.arm.joint_names
        if missing := sorted(set(self.arm.joint_names) - set(names)):
            raise RefusedConfiguration(f"/{ARM}/joint_states lacks the description's joints {missing}")
        return [names.index(name) for name in self.arm.joint_names]

    def set_point(self, step: int) -> Callable[[float], SetPoint]:
        """The motion the answer to state ``step`` follows: the decision of step - 2's (the
        initial hold before there is one)."""
        if step < DECISION_DELAY:
            return self.initial
        motion = self.decisions.pop(step - DECISION_DELAY)
        key = motion_key(motion)
        if key != self.key:
            self.motion, self.key = motion_of(motion), key
        return self.motion


def main(args: list[str] | None = None) -> None:
    """Spin until SIGINT, SIGTERM (rclpy's handlers) or SIGHUP, then exit 0; exit 2 on a
    configuration that does not fit."""
    signal.signal(signal.SIGHUP, signal.default_int_handler)  # SIGHUP as Ctrl-C
    rclpy.init(args=sys.argv if args is None else args)
    code = 0
    try:
        node = PdCuttingController()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RefusedConfiguration as exc:
        print(f"cutting_controller: error: {exc}", file=sys.stderr, flush=True)
        code = 2
    except RuntimeError:
        if rclpy.ok():  # a real failure, not a publish racing the shutdown
            raise
    finally:
        rclpy.try_shutdown()
    sys.exit(code)


if __name__ == "__main__":
    main()
