"""Messages <-> numpy arrays, exact in float64 (the graph must reproduce the in-process run).

Reading a message's arrays (paths, clouds, images) is :mod:`arms_cell.interfaces.arrays`'s, shared
with the readers of bags; it is re-exported here for the nodes."""

from __future__ import annotations

from array import array

import numpy as np
import pinocchio as pin
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import (Point, Pose, PoseStamped, Quaternion, Transform, TransformStamped, Vector3,
                               Vector3Stamped, Wrench, WrenchStamped)
from nav_msgs.msg import Path
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2, PointField
from std_msgs.msg import ColorRGBA, Header
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from arms_cell_interfaces.msg import GroundTruth as GroundTruthMessage
from arms_cell_interfaces.msg import KnifeMotion, SupervisorDecision

from arms_cell.control.motion import LinearMove
from arms_cell.interfaces.arrays import (IMAGE_ENCODINGS, XYZ_FIELDS, pixels_of_image, points_of_cloud,  # noqa: F401
                                         points_of_path)
from arms_cell.interfaces.ground_truth import GroundTruth
from arms_cell.interfaces.stamps import NS_PER_S, ns_of_step
from arms_cell.model.camera import PinholeCamera
from arms_cell.model.frames import FrameTransform
from arms_cell.sim.cutting import BreakEvent, CutEvent, DamageEvent
from arms_cell.supervisor.segment_codec import MOVE, PASSAGE, PHASES, SupervisorTick

WORLD_FRAME = "world"


def stamp_of_step(step: int, dt: float) -> Time:
    """The sim time t_k = k dt as a ROS time (exact nanoseconds)."""
    ns = ns_of_step(step, dt)
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def header(stamp: Time, frame: str = WORLD_FRAME) -> Header:
    return Header(stamp=stamp, frame_id=frame)


def joint_state(stamp: Time, names: list[str], q=None, v=None, effort=None) -> JointState:
    msg = JointState(header=header(stamp, ""), name=list(names))
    if q is not None:
        msg.position = [float(x) for x in q]
    if v is not None:
        msg.velocity = [float(x) for x in v]
    if effort is not None:
        msg.effort = [float(x) for x in effort]
    return msg


def quaternion(rotation: np.ndarray) -> Quaternion:
    quat = pin.Quaternion(np.asarray(rotation, dtype=float))
    return Quaternion(x=quat.x, y=quat.y, z=quat.z, w=quat.w)


def vector3(v: np.ndarray) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def point(p: np.ndarray) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def pose_stamped(stamp: Time, rotation: np.ndarray, position: np.ndarray) -> PoseStamped:
    return PoseStamped(header=header(stamp), pose=Pose(position=point(position), orientation=quaternion(rotation)))


def tf_message(stamp: Time, transforms: list[FrameTransform]) -> TFMessage:
    """tf2_msgs/TFMessage of frame edges (each child's pose in its parent)."""
    return TFMessage(transforms=[
        TransformStamped(header=header(stamp, t.parent), child_frame_id=t.child,
                         transform=Transform(translation=vector3(t.translation), rotation=quaternion(t.rotation)))
        for t in transforms])


def wrench_stamped(stamp: Time, wrench: np.ndarray, frame: str = WORLD_FRAME) -> WrenchStamped:
    f, m = wrench[:3], wrench[3:]
    return WrenchStamped(
        header=header(stamp, frame),
        wrench=Wrench(force=vector3(f), torque=vector3(m)),
    )


def wrench_of(msg: WrenchStamped) -> np.ndarray:
    f, m = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z, m.x, m.y, m.z])


def vector3_stamped(stamp: Time, vector: np.ndarray) -> Vector3Stamped:
    return Vector3Stamped(header=header(stamp), vector=vector3(vector))


def path(stamp: Time, points: np.ndarray | None) -> Path:
    """A nav_msgs/Path through (M, 3) points (orientation identity); None gives an empty path."""
    msg = Path(header=header(stamp))
    for p in ([] if points is None else points):
        pose = PoseStamped(header=header(stamp))
        pose.pose.position = point(p)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def point_cloud(stamp: Time, points: np.ndarray, fields: tuple[str, ...] = XYZ_FIELDS) -> PointCloud2:
    """An unorganised cloud of (N, F) points, each of the F float64 ``fields`` (exact values)."""
    data = np.ascontiguousarray(points, dtype="<f8")
    layout = [PointField(name=name, offset=8 * i, datatype=PointField.FLOAT64, count=1) for i, name in enumerate(fields)]
    step = 8 * len(fields)
    return PointCloud2(header=header(stamp), height=1, width=data.shape[0], fields=layout, is_bigendian=False,
                       point_step=step, row_step=step * data.shape[0], data=data.tobytes(), is_dense=True)


def image(stamp: Time, frame: str, pixels: np.ndarray) -> Image:
    """A colour (H, W, 3) uint8 (rgb8) or depth (H, W) float32 (32FC1, m) image, rows top to
    bottom, little-endian. Raises ValueError for any other array."""
    channels = 1 if pixels.ndim == 2 else pixels.shape[-1]
    dtype = np.dtype(pixels.dtype.name)  # native byte order
    encoding = IMAGE_ENCODINGS.get((dtype, channels)) if pixels.ndim in (2, 3) else None
    if encoding is None:
        raise ValueError(f"image of shape {pixels.shape} and dtype {pixels.dtype}: expected (H, W, 3) uint8 (rgb8) "
                         "or (H, W) float32 (32FC1)")
    height, width = pixels.shape[:2]
    data = np.ascontiguousarray(pixels, dtype=dtype.newbyteorder("<"))
    return Image(header=header(stamp, frame), height=height, width=width, encoding=encoding, is_bigendian=0,
                 step=width * channels * dtype.itemsize, data=array("B", data.tobytes()))


def camera_info(stamp: Time, frame: str, camera: PinholeCamera) -> CameraInfo:
    """The camera's intrinsics as ROS camera drivers publish them (plumb_bob, no distortion)."""
    info = camera.camera_info_arrays()
    return CameraInfo(header=header(stamp, frame), height=info["height"], width=info["width"],
                      distortion_model=info["distortion_model"], d=list(info["d"]), k=list(info["k"]),
                      r=list(info["r"]), p=list(info["p"]))


def supervisor_decision(stamp: Time, tick: SupervisorTick) -> SupervisorDecision:
    """The supervisor's decision (the stamp: of the state it answers); every number as float64."""
    segment, motion = tick.segment, tick.segment.motion
    knife = KnifeMotion(t0=float(segment.t0), duration=float(motion.duration))
    if isinstance(motion, LinearMove):
        knife.kind = MOVE
        knife.start, knife.end = point(motion.p0), point(motion.p1)
        knife.start_rotation = [float(v) for v in motion.r0.reshape(-1)]
        knife.end_rotation = [float(v) for v in motion.r1.reshape(-1)]
    else:
        knife.kind = PASSAGE
        knife.line_coefficients = [float(v) for v in motion.coeffs]
        knife.x_start, knife.x_end = float(motion.start[0]), float(motion.end[0])
        knife.knife_height = float(motion.depth)
    return SupervisorDecision(header=header(stamp), phase=PHASES.index(tick.phase), passage=tick.passage,
                              depth=float(tick.depth), pulling=tick.pulling, motion=knife)


#: The ground truth's scalar fields, named alike in the message and in GroundTruth.
_TRUTH_SCALARS = tuple(name for name in GroundTruthMessage.get_fields_and_field_types()
                       if name not in ("header", "knife_position", "pulling_position"))


def ground_truth(stamp: Time, truth: GroundTruth) -> GroundTruthMessage:
    """The sim's ground truth of a state (the stamp: the state's)."""
    return GroundTruthMessage(header=header(stamp), knife_position=point(truth.knife_position),
                              pulling_position=point(truth.pulling_position),
                              **{name: getattr(truth, name) for name in _TRUTH_SCALARS})


def diagnostic_status(name: str, message: str, values: dict[str, object],
                      level: bytes = DiagnosticStatus.OK) -> DiagnosticStatus:
    """A diagnostic_msgs status ``name`` with ``values`` as key-value strings."""
    return DiagnosticStatus(level=level, name=name, message=message,
                            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])


def diagnostic_array(stamp: Time, statuses: list[DiagnosticStatus]) -> DiagnosticArray:
    return DiagnosticArray(header=header(stamp), status=statuses)


def marker(stamp: Time, ns: str, marker_id: int, kind: int, points: np.ndarray | None,
           rgba: tuple[float, float, float, float], width: float = 1.0, points_as_array: bool = False) -> Marker:
    """A marker in the world frame through (M, 3) ``points`` (m): lines of ``width`` (m), or
    triangles at scale 1; None deletes the marker (ns, id). With ``points_as_array`` its points
    are one (M, 3) float64 array, not M Point objects (about 1.5 µs each): such a message is
    published as its CDR bytes (:func:`arms_cell.bag.cdr.serialize`), which rclpy sends as
    they are (it cannot convert the array itself)."""
    msg = Marker(header=header(stamp), ns=ns, id=marker_id, type=kind,
                 action=Marker.DELETE if points is None else Marker.ADD,
                 **({"check_fields": False} if points_as_array else {}))
    msg.pose.orientation.w = 1.0
    msg.scale.x = msg.scale.y = msg.scale.z = width
    msg.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    if points is not None:
        msg.points = (np.array(points, dtype=np.float64).reshape(-1, 3) if points_as_array
                      else [point(p) for p in points])
    return msg


#: Colours of the muscles in /sim/meat_markers: A (fixed) darker, B (pulled) lighter.
MUSCLE_COLOURS = {"A": (0.62, 0.12, 0.14, 1.0), "B": (0.85, 0.36, 0.36, 1.0)}


def link_markers(stamp: Time, link_ends: np.ndarray, intact: np.ndarray) -> MarkerArray:
    """Line lists of the aponeurosis links ((L, 2, 3) ends, m): intact green, cut red."""
    return MarkerArray(markers=[
        marker(stamp, ns, 0, Marker.LINE_LIST, link_ends[mask].reshape(-1, 3), (*rgb, 1.0), width=0.001)
        for ns, mask, rgb in (("intact_links", intact, (0.1, 0.8, 0.1)), ("cut_links", ~intact, (0.9, 0.1, 0.1)))])


def meat_markers(stamp: Time, surfaces: dict[str, np.ndarray]) -> MarkerArray:
    """Triangle lists of the muscles' surfaces ({"A": (T, 3, 3) triangle corners, m, ...}):
    ns "meat", id 0 for A and 1 for B, one colour each; the points as arrays (:func:`marker`),
    thousands a message."""
    return MarkerArray(markers=[
        marker(stamp, "meat", i, Marker.TRIANGLE_LIST, triangles.reshape(-1, 3), MUSCLE_COLOURS[muscle],
               points_as_array=True)
        for i, (muscle, triangles) in enumerate(sorted(surfaces.items()))])


def event_statuses(cuts: list[CutEvent], breaks: list[BreakEvent], damage: list[DamageEvent]) -> list[DiagnosticStatus]:
    """One status per event of the tissue: a link cut (its passage, the knife tip), a link
    broken (its tension) or a knife entry into a muscle (its passage)."""
    statuses = [diagnostic_status("arms_cell/sim/cut", "link cut", {
        "time_s": f"{e.time:.6f}", "link": e.link, "passage": e.passage,
        "knife_x_m": e.knife_position[0], "knife_y_m": e.knife_position[1], "knife_z_m": e.knife_position[2]})
        for e in cuts]
    statuses += [diagnostic_status("arms_cell/sim/break", "link broken", {
        "time_s": f"{e.time:.6f}", "link": e.link, "tension_n": e.tension}) for e in breaks]
    statuses += [diagnostic_status("arms_cell/sim/damage", "knife entered a muscle", {
        "time_s": f"{e.time:.6f}", "muscle": e.muscle, "passage": e.passage}) for e in damage]
    return statuses
