"""Names, types and QoS of the cell's topics and services: one table for every node."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Topic:
    name: str
    msg_type: str  # pkg/msg/Type
    rate: str  # for the README table
    description: str


CLOCK = Topic("/clock", "rosgraph_msgs/msg/Clock", "100 Hz", "sim time (every sim.clock_period)")
CUTTING_JOINTS = Topic("/cutting_arm/joint_states", "sensor_msgs/msg/JointState", "1 kHz",
                       "q (rad), q_dot (rad/s), applied torque (N m) of the cutting arm")
PULLING_JOINTS = Topic("/pulling_arm/joint_states", "sensor_msgs/msg/JointState", "1 kHz",
                       "the same for the pulling arm")
KNIFE_POSE = Topic("/cutting_arm/tool_pose", "geometry_msgs/msg/PoseStamped", "100 Hz",
                   "knife tip in the world frame")
GRIPPER_POSE = Topic("/pulling_arm/tool_pose", "geometry_msgs/msg/PoseStamped", "100 Hz",
                     "pulling frame (attachment) in the world frame")
WRENCH = Topic("/pulling_arm/wrench", "geometry_msgs/msg/WrenchStamped", "1 kHz",
               "force the pulling tool exerts on the meat (the cell's force sensor), N")
LINK_NODES = Topic("/sim/link_nodes", "sensor_msgs/msg/PointCloud2", "camera rate",
                   "the nodes of every link, in pairs, float64 x y z intact (1 for a link neither cut nor broken, "
                   "else 0): the geometric camera's input, and with vision.source camera the truth its image line "
                   "is measured against")
LINK_MARKERS = Topic("/sim/link_markers", "visualization_msgs/msg/MarkerArray", "10 Hz",
                     "links (green intact, red cut) and the knife, for RViz/Foxglove")
MEAT_MARKERS = Topic("/sim/meat_markers", "visualization_msgs/msg/MarkerArray", "10 Hz",
                     "the muscles' current outer surfaces: triangle lists, ns 'meat', id 0 muscle A, id 1 muscle B")
TF = Topic("/tf", "tf2_msgs/msg/TFMessage", "100 Hz",
           "the arms' moving frames: <arm>/link_1 .. link_7 and the tool frames (knife_tip, gripper_tip), "
           "each in its parent link")
TF_STATIC = Topic("/tf_static", "tf2_msgs/msg/TFMessage", "latched",
                  "the fixed frames: world -> table, world -> <arm>/link_0 (each arm's base)")
CUTTING_DESCRIPTION = Topic("/cutting_arm/robot_description", "std_msgs/msg/String", "latched",
                            "the cutting arm's URDF, links prefixed 'cutting_arm/' (for RViz's RobotModel, Foxglove)")
PULLING_DESCRIPTION = Topic("/pulling_arm/robot_description", "std_msgs/msg/String", "latched",
                            "the pulling arm's URDF, links prefixed 'pulling_arm/'")
CAMERA_JOINTS = Topic("/camera_arm/joint_states", "sensor_msgs/msg/JointState", "1 kHz",
                      "the same for the camera arm (vision.source camera)")
CAMERA_POSE = Topic("/camera_arm/tool_pose", "geometry_msgs/msg/PoseStamped", "100 Hz",
                    "the camera's optical frame (z forward, x right, y down) in the world frame (vision.source camera)")
CAMERA_DESCRIPTION = Topic("/camera_arm/robot_description", "std_msgs/msg/String", "latched",
                           "the camera arm's URDF, links prefixed 'camera_arm/' (vision.source camera)")
COLOR_IMAGE = Topic("/camera/color/image_raw", "sensor_msgs/msg/Image", "camera rate",
                    "the eye-in-hand camera's colour image, rgb8, frame camera_arm/camera_color_optical_frame "
                    "(vision.source camera)")
DEPTH_IMAGE = Topic("/camera/depth/image_raw", "sensor_msgs/msg/Image", "camera rate",
                    "its depth image, 32FC1, m along the optical axis (NaN: nothing seen), same frame and stamp")
CAMERA_INFO = Topic("/camera/color/camera_info", "sensor_msgs/msg/CameraInfo", "camera rate",
                    "the camera's intrinsics (pinhole, no distortion), one per image")
GROUND_TRUTH = Topic("/sim/ground_truth", "arms_cell_interfaces/msg/GroundTruth", "1 kHz",
                     "per period, for measuring only: knife-to-true-valley error (m, NaN off the object), links "
                     "intact, cut and broken, pulling speed (m/s), damage events and depth (m), torque clamps and "
                     "joint-limit crossings of each arm, knife and pulling frame positions (m), knife clearance to "
                     "the nearer face (m)")
SIM_EVENTS = Topic("/sim/events", "diagnostic_msgs/msg/DiagnosticArray", "on event",
                   "each link cut (link, passage, knife xyz), link broken (tension) and knife entry into a "
                   "muscle (passage, depth), one status per event, stamped with the state after it")
SIM_STATUS = Topic("/sim/status", "diagnostic_msgs/msg/DiagnosticArray", "10 Hz",
                   "step, links, damage, clamps, real-time factor, rejected commands; message 'running', "
                   "or at once when the sim stops advancing: 'run ended', 'paused' or 'arms held' (its last state), "
                   "'stopping the arms' as a safe stop begins")
#: /sim/status's message once the run is over (the sim ended it and holds the last state).
RUN_ENDED = "run ended"
#: /sim/status's message when the sim is paused (by /sim/pause) before the run's end.
PAUSED = "paused"
#: /sim/status's message as a safe stop begins: the sim brakes and holds the arms (the states
#: of the hold follow, then ARMS_HELD).
STOPPING_ARMS = "stopping the arms"
#: /sim/status's message after a safe stop: the arms are held, the sim exits.
ARMS_HELD = "arms held"
#: The messages of a /sim/status that says the sim holds its state: its step is the last one.
HOLDING = (RUN_ENDED, PAUSED, ARMS_HELD)
GUIDE_LINE = Topic("/vision/guide_line", "nav_msgs/msg/Path", "camera rate",
                   "the guide line seen (world frame, ordered along the cut); empty: none seen")
CUTTING_COMMAND = Topic("/cutting_arm/effort_command", "sensor_msgs/msg/JointState", "1 kHz",
                        "joint torques (effort, N m, in the arm's joint order; no names), stamped with the state "
                        "they answer")
PULLING_COMMAND = Topic("/pulling_arm/effort_command", "sensor_msgs/msg/JointState", "1 kHz",
                        "joint torques of the pulling arm, stamped likewise")
CAMERA_COMMAND = Topic("/camera_arm/effort_command", "sensor_msgs/msg/JointState", "1 kHz",
                       "joint torques of the camera arm, stamped likewise (vision.source camera)")
GUIDE_LINE_MARKER = Topic("/vision/guide_line_marker", "visualization_msgs/msg/Marker", "camera rate",
                          "the guide line seen, as a line strip (deleted while none is seen)")
DESIRED_PATH = Topic("/cutting_arm/desired_path", "nav_msgs/msg/Path", "per segment",
                     "the knife's planned motion of the current segment")
DESIRED_PATH_MARKER = Topic("/cutting_arm/desired_path_marker", "visualization_msgs/msg/Marker", "per segment",
                            "the knife's planned motion of the current segment, as a line strip")
TRACKING_ERROR = Topic("/cutting_arm/tracking_error", "geometry_msgs/msg/Vector3Stamped", "100 Hz",
                       "knife position error to its (corrected) set point, m")
SEGMENT = Topic("/supervisor/segment", "arms_cell_interfaces/msg/SupervisorDecision", "1 kHz",
                "the supervisor's decision of each period: phase, passage, depth, pull on or off, the knife's "
                "motion (a straight move or a passage along the fitted guide line)")
SUPERVISOR_STATE = Topic("/supervisor/state", "diagnostic_msgs/msg/DiagnosticArray", "on change + 2 Hz",
                         "phase, passage, depth, links intact, failure reason")

ALL_TOPICS = [CLOCK, CUTTING_JOINTS, PULLING_JOINTS, CAMERA_JOINTS, KNIFE_POSE, GRIPPER_POSE, CAMERA_POSE, WRENCH,
              LINK_NODES, COLOR_IMAGE, DEPTH_IMAGE, CAMERA_INFO, LINK_MARKERS, MEAT_MARKERS, TF, TF_STATIC,
              CUTTING_DESCRIPTION, PULLING_DESCRIPTION, CAMERA_DESCRIPTION, GROUND_TRUTH, SIM_EVENTS, SIM_STATUS,
              GUIDE_LINE, GUIDE_LINE_MARKER, CUTTING_COMMAND, PULLING_COMMAND, CAMERA_COMMAND, DESIRED_PATH,
              DESIRED_PATH_MARKER, TRACKING_ERROR, SEGMENT, SUPERVISOR_STATE]

#: Each arm's topics: its joint states, its tool pose, its effort commands, its description.
ARM_JOINTS = {"cutting_arm": CUTTING_JOINTS, "pulling_arm": PULLING_JOINTS, "camera_arm": CAMERA_JOINTS}
ARM_TOOL_POSES = {"cutting_arm": KNIFE_POSE, "pulling_arm": GRIPPER_POSE, "camera_arm": CAMERA_POSE}
ARM_COMMANDS = {"cutting_arm": CUTTING_COMMAND, "pulling_arm": PULLING_COMMAND, "camera_arm": CAMERA_COMMAND}
ARM_DESCRIPTIONS = {"cutting_arm": CUTTING_DESCRIPTION, "pulling_arm": PULLING_DESCRIPTION,
                    "camera_arm": CAMERA_DESCRIPTION}

#: Not recorded: the recorder says, once, that it hears every node of the run (their names, in
#: a std_msgs/String); the sim starts time only after that (discovery between two processes
#: can be one-sided for a few seconds on a loaded machine, and a message sent meanwhile would
#: be lost to the bag).
RECORDER_HEARS = "/recorder/hears"
#: Not recorded: the step through which the bag holds every state topic (std_msgs/Int64,
#: latched), said every arms_cell.nodes.recorder.RECORDED_WORD_EVERY periods and at the state
#: the sim holds; the sim runs at most arms_cell.nodes.qos.RECORDER_SLACK periods ahead of it
#: (what the writers still hold for a recorder that lags), names the recorder when it stays
#: behind, and waits for it to reach its last state before it exits after a safe stop.
RECORDER_RECORDED = "/recorder/recorded"

#: The sim node's services (std_srvs).
RESET_SERVICE = "/sim/reset"  # std_srvs/srv/Trigger: back to the initial state
PAUSE_SERVICE = "/sim/pause"  # std_srvs/srv/SetBool: true pauses, false resumes

#: The topics every state and its answers put on the wire, one message per period each,
#: stamped with the state's time:
#: the sim's, then the other nodes' answers (which a safe stop's hold does not wait for).
STATE_TOPICS = (CUTTING_JOINTS, PULLING_JOINTS, CAMERA_JOINTS, WRENCH, GROUND_TRUTH)
PER_PERIOD_TOPICS = (*STATE_TOPICS, CUTTING_COMMAND, PULLING_COMMAND, CAMERA_COMMAND, SEGMENT)
#: (answer, asked): a topic with one message for each message of another, stamped like it:
#: the vision's guide line for each camera frame (the frame's link nodes, in either mode).
FRAME_ANSWERS = ((GUIDE_LINE, LINK_NODES),)

#: Message type (pkg/msg/Type) of every topic of the cell, by name.
TOPIC_TYPES = {topic.name: topic.msg_type for topic in ALL_TOPICS}
