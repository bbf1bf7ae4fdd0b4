# Every parameter of the cell at its default, in the ROS 2 parameter-file layout.
# Generated from the specs in arms_cell/config by `make config`: do not edit; a test checks it.
# Copy the lines you want to change into a file of yours and pass it with --params-file
# (to `cell`, `experiment` or a node's --ros-args): the values it does not name keep these.
# Each value's comment gives its meaning, unit and allowed values (docs/parameters.md).
/**:
  ros__parameters:
    cutting_arm:
      # URDF file (absolute, or relative to share/arms_cell/urdf) (string)
      urdf: lwr4_knife.urdf
      # tool frame name in the URDF (string)
      tool_frame: knife_tip
      # base position in the world, m (list of number of length 3 in [-2, 2])
      base_position: [0.0, 0.0, 0.0]
      # base roll-pitch-yaw, rad (list of number of length 3 in [-3.14159, 3.14159])
      base_rpy: [0.0, 0.0, 0.0]
      # joint positions at start, rad (list of number of length 7 in [-3.14159, 3.14159])
      initial_posture: [0.6135, 0.2118, 0.0738, 1.4989, 0.0162, -1.8539, 0.6902]
    pulling_arm:
      # URDF file (absolute, or relative to share/arms_cell/urdf) (string)
      urdf: lwr4_gripper.urdf
      # tool frame name in the URDF (string)
      tool_frame: gripper_tip
      # base position in the world, m (list of number of length 3 in [-2, 2])
      base_position: [0.0, 0.4, 0.0]
      # base roll-pitch-yaw, rad (list of number of length 3 in [-3.14159, 3.14159])
      base_rpy: [0.0, 0.0, 0.0]
      # joint positions at start, rad (list of number of length 7 in [-3.14159, 3.14159])
      initial_posture: [-0.3637, -0.0778, 0.0791, 1.3616, -0.0062, -1.7025, -0.2857]
    camera_arm:
      # URDF file (absolute, or relative to share/arms_cell/urdf) (string)
      urdf: lwr4_camera.urdf
      # tool frame name in the URDF (string)
      tool_frame: camera_color_optical_frame
      # base position in the world, m (list of number of length 3 in [-2, 2])
      base_position: [0.9, 0.2, 0.4]
      # base roll-pitch-yaw, rad (list of number of length 3 in [-3.14159, 3.14159])
      base_rpy: [0.0, 0.0, 3.141592653589793]
      # joint positions at start, rad (list of number of length 7 in [-3.14159, 3.14159])
      initial_posture: [0.0211, 0.019, 0.0052, 1.742, -0.0133, -0.9824, 1.6021]
    run:
      # stop the run after this much simulated time, s (number in [0.1, 3600])
      max_sim_time: 90.0
      # the pull is steady while the pulling tool is slower than this (and off its travel stop), m/s (number in [0, 1])
      steady_speed: 0.01
    sim:
      # control period = sim step, s: one of the LWR's FRI cycles (number one of [0.001, 0.002, 0.005, 0.01])
      control_period: 0.001
      # periods between a state and the period that applies the command answering it: 0 = zero-delay co-simulation, 1 = the robot under FRI (applied from the next cycle on) (integer in [0, 2])
      command_delay: 1
      # gravity along -z for the arms, m/s^2 (number in [0, 20])
      gravity: 9.81
      # table box (x, y, thickness), m (list of number of length 3 in [0.01, 5])
      table_size: [0.6, 0.6, 0.05]
      # table centre in the world, m (list of number of length 2 in [-2, 2])
      table_center_xy: [0.4, 0.2]
      # show the PyBullet window (sim node, experiment --gui) (bool)
      gui: false
      # sim time between link markers and status, s (number in [0.001, 10])
      marker_period: 0.1
      # sim time between /tf messages (the arms' moving frames), s; 0: no /tf (number in [0, 10])
      tf_period: 0.01
      # publish the muscles' outer surfaces on /sim/meat_markers at the marker period (bool)
      meat_markers: true
      # sim time between /clock messages, s (node clocks tick at this rate; the lockstep itself runs on message stamps) (number in [0.0001, 1])
      clock_period: 0.01
    lockstep:
      # wall-clock wait for a command before the safe stop, s (number in [0.05, 600])
      timeout: 10.0
      # nodes that must be up before the first state is published (the launcher adds the recorder, and camera_controller with vision.source camera) (list of string)
      wait_for_nodes: [cutting_controller, pulling_controller, supervisor, vision]
      # wall-clock pause after discovery before the first state, s (number in [0, 60])
      start_grace: 1.0
      # wall-clock limit of a node's wait for the graph (the nodes it waits for seen, its publishers matched, the recorder hearing every node); beyond it the node names what is missing and exits 3, s (number in [1, 3600])
      start_timeout: 120.0
      # rate at which the safe stop brakes every joint (q_ddot = -rate q_dot), 1/s (number in [0, 500])
      hold_damping: 20.0
      # sim time of the safe stop before the node exits, s (number in [0, 60])
      hold_time: 0.5
    camera:
      # Gaussian noise on each coordinate of each point, m (number in [0, 0.05])
      noise_sigma: 0.0002
      # image rate, Hz (number in [0.1, 1000])
      rate_hz: 30.0
      # time from an image to its guide line being usable, s (number in [0, 1])
      latency: 0.01
      # seed of the noise generator (integer in [0, 2.14748e+09])
      seed: 7
      # points per guide line (x samples over the line's extent, ends included) (integer in [2, 10000])
      samples: 40
      # fewer points than this: no guide line (a quadratic needs 3) (integer in [3, 10000])
      min_points: 5
      # x half-width of a column when finding the top of the surface, m (number in [0.0001, 0.1])
      column_half_width: 0.012
      # x half-length of the straight piece the guide line is through a lone link (or links at one x), m: one link gives the valley's place, not its direction, so the piece is flat in y and short (read 1 cm from the link, it missed the curved valley's offset by its slope there) (number in [0.0001, 0.1])
      lone_link_half_width: 0.002
      # while a passage is cut, the geometric line is the midline between the two faces' nodes of the links, intact or cut, whose midpoints lie within this height of its depth (the level cut, on both sides of the cutting front), m (number in [0.0001, 0.1])
      cut_level_band: 0.005
      # image width (vision.source camera), pixels (integer in [16, 4096])
      width: 320
      # image height (vision.source camera), pixels (integer in [16, 4096])
      height: 240
      # vertical field of view (vision.source camera), deg (number in [5, 150])
      fov_y: 60.0
      # near clipping distance of the rendering (vision.source camera), m (number in [0.001, 10])
      near: 0.05
      # far clipping distance of the rendering (vision.source camera), m (number in [0.01, 100])
      far: 2.0
    vision:
      # geometric: read off the intact links' nodes (the paper's equivalent visual primitive); camera: extracted from the images of the eye-in-hand camera on camera_arm (string one of ['geometric', 'camera'])
      source: geometric
    cutting_controller:
      # null-space damping of the secondary task Z, 1/s (number in [0, 1000])
      null_damping: 10.0
      # null-space pull toward the initial posture, 1/s^2 (number in [0, 10000])
      null_stiffness: 0.0
      # damping of the pseudo-inverse J+ (in the units of J) (number in [0, 1])
      pinv_damping: 0.001
      # K_p, translation, 1/s^2 (number in [0, 1e+06])
      kp_position: 900.0
      # K_d, translation, 1/s (number in [0, 10000])
      kd_position: 60.0
      # K_p, rotation, 1/s^2 (number in [0, 1e+06])
      kp_orientation: 400.0
      # K_d, rotation, 1/s (number in [0, 10000])
      kd_orientation: 40.0
      # eqs. (18)-(19) on (experiment 2) or off (experiment 1) (bool)
      online_correction: true
      # Delta y is predicted from the camera lines of this last time window (least-squares quadratic in time), s (number in [0, 10])
      correction_window: 0.2
      # Delta y is predicted at most this long past the newest image, then held (0: the fit's value at the newest image, no feed-forward), s (number in [0, 1])
      correction_horizon: 0.0
      # when no line has come for correction_return_time past the horizon (the line lost, as the camera loses it near a passage's end), Delta y is held to the passage's end (hold) or returns to the plan with that time constant (return); auto: return with vision.source camera, else hold (string one of ['auto', 'hold', 'return'])
      correction_lost: auto
      # how long Delta y is held past the horizon before it returns, and the time constant of its return (correction_lost return), s (number in [0.001, 10])
      correction_return_time: 0.05
      # bound on |Delta y|, m (number in [0, 0.5])
      max_correction: 0.05
      # with vision.source camera, Delta y is measured this far ahead of the knife in x (the geometric line is read at the knife); with either, at the line's nearest point within this distance where the line does not reach there, m (number in [0, 0.2])
      correction_lookahead: 0.02
      # Delta y adds the valley's shape between the measured point and the knife, from the lines of the last correction_window in which the knife's x was still ahead of the measured point (false: the offset measured ahead is applied as it is at the knife) (bool)
      correction_shape: true
      # Delta y uses only guide-line points within this height of the knife's set point, m (number in [0, 0.1])
      correction_level_band: 0.005
    pulling_controller:
      # null-space damping of the secondary task Z, 1/s (number in [0, 1000])
      null_damping: 10.0
      # null-space pull toward the initial posture, 1/s^2 (number in [0, 10000])
      null_stiffness: 0.0
      # damping of the pseudo-inverse J+ (in the units of J) (number in [0, 1])
      pinv_damping: 0.001
      # pulling force |h^d|, N (number in [0, 300])
      desired_force: 100.0
      # pulling direction (world; normalised, non-zero) (list of number of length 3 in [-1, 1])
      force_direction: [0.0, 1.0, 0.0]
      # desired inertia M (lambda = 1/M), kg (number in [0.01, 1000])
      inertia: 4.0
      # desired damping D, N s/m (number in [0, 100000])
      damping: 250.0
      # desired stiffness K across the pull, N/m (number in [0, 1e+06])
      stiffness: 3000.0
      # k_f, force error gain (dimensionless) (number in [0, 100])
      force_gain: 1.0
      # K for orientation, N m/rad (number in [0, 100000])
      rotation_stiffness: 200.0
      # D for orientation, N m s/rad (number in [0, 10000])
      rotation_damping: 20.0
      # M for orientation, kg m^2 (number in [0.0001, 1000])
      rotation_inertia: 0.2
      # safety travel limit along the pull before the stop spring (sized to the workspace: a normal run stays well within it), m (number in [0, 1])
      max_travel: 0.25
      # stop-spring stiffness beyond max_travel, N/m (number in [0, 1e+06])
      travel_stiffness: 5000.0
    camera_controller:
      # null-space damping of the secondary task Z, 1/s (number in [0, 1000])
      null_damping: 10.0
      # null-space pull toward the initial posture, 1/s^2 (critically damped with null_damping 10 1/s: the posture does not drift over the passages) (number in [0, 10000])
      null_stiffness: 25.0
      # damping of the pseudo-inverse J+ (in the units of J) (number in [0, 1])
      pinv_damping: 0.001
      # K_p, translation, 1/s^2 (number in [0, 1e+06])
      kp_position: 900.0
      # K_d, translation, 1/s (number in [0, 10000])
      kd_position: 60.0
      # K_p, rotation, 1/s^2 (number in [0, 1e+06])
      kp_orientation: 400.0
      # K_d, rotation, 1/s (number in [0, 10000])
      kd_orientation: 40.0
      # z of the optical centre in the world (0.35 m above the meat's top; fixed: the camera does not follow the knife's descents), m (number in [-1, 3])
      camera_height: 0.7
      # z of the point the optical axis is aimed at (the meat's top), m (number in [-1, 3])
      aim_height: 0.35
      # the optical axis leans this far from straight down toward -x: the camera looks back at the valley from beyond the aim, under the cutting arm's wrist (which hides the valley around the knife from straight above), deg (number in [0, 60])
      view_tilt: 25.0
      # the camera looks this far ahead of the knife along its travel in x, m (number in [0, 0.5])
      lead: 0.05
      # the aim's x is clamped to [aim_x_min, aim_x_max] (from 0.35 m over the top, tilted 25 deg, the default image spans x -0.17..0.57 m at the top at aim_x_min: the whole valley x 0.25..0.55 m stays in view), m (number in [-3, 3])
      aim_x_min: 0.34
      # upper end of the aim's x (the camera then sees the meat to its end at x 0.55 m and keeps joint 4 10 deg from its limit), m (number in [-3, 3])
      aim_x_max: 0.42
      # T of the aim's critically damped filter (a ramp at v lags 2 T v), s (number in [0.001, 10])
      smoothing_time: 0.15
    supervisor:
      # passage depths z_k (Table II), m (list of number in [0, 1])
      depths: [0.35, 0.33, 0.31, 0.29, 0.27]
      # passages at most (the last depth repeats) (integer in [1, 100])
      max_passages: 7
      # knife runs this far below each depth, m (number in [0, 0.02])
      cut_clearance: 0.001
      # knife never goes closer to the table top, m (number in [0, 0.02])
      table_clearance: 0.0005
      # table top z, m (number in [0, 1])
      table_height: 0.27
      # knife height between passages, m (number in [0, 1])
      approach_height: 0.38
      # a cut's retreat lifts the knife this far above the shallowest passage depth (the meat's top), or to approach_height if that is lower: above the passage's far end the cutting arm is at the edge of its workspace, and with the knife down its joint 6 reaches its limit near 0.38 m, m (number in [0.001, 1])
      retreat_clearance: 0.01
      # speed of approach/descent/retreat moves, m/s (number in [0.001, 2])
      move_speed: 0.15
      # shortest approach/descent/retreat move, s (number in [0.01, 10])
      min_move_duration: 0.4
      # mean knife speed along the curve while cutting, m/s (number in [0.001, 1])
      cut_speed: 0.08
      # the curve (7) is fitted to the guide-line points within this height of the passage's depth, the guide line at that depth (to all of them when fewer than 3 are); 0: to every point, m (number in [0, 1])
      fit_level_band: 0.005
      # passage runs this far beyond the line's ends (in x), m (number in [0, 0.1])
      end_margin: 0.006
      # after a cut the knife goes up out of the valley, along the cutting surface's lean to the first passage's curve (up), or up and then back above the passage's start (to_start: the cutting arm leaves the eye-in-hand camera's view of the valley before the next line is taken); auto: to_start with vision.source camera, else up (string one of ['auto', 'up', 'to_start'])
      retreat: auto
      # each passage runs over its own guide line's extent in x (line), or over the widest extent of the lines of the passages so far (widest: the eye-in-hand camera does not see the deep levels' ends, hidden under the muscles' leaning faces, though the valley is as long as at the top); auto: widest with vision.source camera, else line (string one of ['auto', 'line', 'widest'])
      passage_span: auto
      # give up when no guide line comes for this long, s (number in [0.01, 60])
      acquire_timeout: 1.0
      # time for the pull to build up before the first passage, s (number in [0, 60])
      start_delay: 0.3
    tissue:
      # what integrates the muscles: the project's mass-spring lattice or PyBullet's Neo-Hookean FEM soft bodies (string one of ['lattice', 'pybullet'])
      backend: lattice
      # gravity along -z, m/s^2 (number in [0, 100])
      gravity: 9.81
      # Coulomb friction coefficient mu with the table (number in [0, 10])
      table_friction: 0.3
      # the muscles' bottom face on the table: held in its plane (two_sided, the paper's object), only kept from going below it (one_sided), or auto: two_sided on the lattice, one_sided on PyBullet's soft bodies (all they can do) (string one of ['auto', 'two_sided', 'one_sided'])
      table_contact: auto
      geometry:
        # z of the table top (paper: 270 mm), m (number in [-1, 3])
        table_height: 0.27
        # muscle height H (top at table_height + H), m (number in [0.005, 1])
        height: 0.08
        # muscle start along x, m (number in [-3, 3])
        x_min: 0.25
        # muscle end along x, m (number in [-3, 3])
        x_max: 0.55
        # y of muscle A's fixed outer face, m (number in [-3, 3])
        outer_y_a: 0.1
        # y of muscle B's free outer face, m (number in [-3, 3])
        outer_y_b: 0.3
        # y_s at x = surface_x on the top, m (number in [-3, 3])
        surface_y: 0.2
        # x of the vertex of the guide line, m (number in [-3, 3])
        surface_x: 0.4
        # c in y_s, 1/m (number in [-20, 20])
        surface_curvature: 1.0
        # dy_s per metre of depth, m/m (number in [-2, 2])
        surface_lean: -0.1
        # rest gap between the two faces (link length), m (number in [0.0001, 0.05])
        gap: 0.004
      mesh:
        # nodes along x (0: from the geometry) (integer in [0, 400])
        nodes_x: 0
        # nodes across each muscle (y; 0: from each muscle's mean width) (integer in [0, 100])
        nodes_y: 0
        # nodes over the height (z; 0: from the geometry); 5 puts levels at the depths of Table II (integer in [0, 100])
        nodes_z: 0
        # target node spacing of the counts at 0, m (number in [0.001, 1])
        spacing: 0.02
      material:
        # density rho, kg/m^3 (number in [1, 100000])
        density: 1050.0
        # Young's modulus E (nu = 1/4), Pa (number in [10, 1e+09])
        young_modulus: 50000.0
        # beta, spring damping c = beta k, s (number in [0, 1])
        stiffness_damping: 0.0005
        # alpha, drag -alpha m v, 1/s (number in [0, 10000])
        mass_damping: 20.0
        # start in equilibrium under gravity (bool)
        gravity_preload: true
      aponeurosis:
        # link stiffness per m^2 of surface, N/m^3 (number in [0, 1e+10])
        stiffness_per_area: 2000000.0
        # link damping per m^2 of surface, N s/m^3 (number in [0, 1e+08])
        damping_per_area: 2000.0
        # tension per m^2 that breaks a link, Pa (number in [1, 1e+12])
        break_stress: 100000.0
        # a link at every n-th face node along x (integer in [1, 400])
        stride_x: 1
        # a link at every n-th face node along z (integer in [1, 100])
        stride_z: 1
      attachment:
        # pulling-tool attachment on muscle B, m (list of number of length 3 in [-3, 3])
        point: [0.4, 0.28, 0.35]
        # muscle-B nodes within this distance are gripped, m (number in [0.0001, 0.5])
        radius: 0.025
        # tool-object coupling stiffness (total, split over the gripped nodes by mass), N/m (number in [1, 1e+08])
        stiffness: 10000.0
        # tool-object coupling damping (total), N s/m (number in [0, 100000])
        damping: 10.0
      restraint:
        # total stiffness of the restraint, split over the face's nodes by their share of its area, N/m (1.25e4: the rest of the carcass as a block of B's tissue as wide as B, E A / w; 0: B is free in the plane of the table) (number in [0, 1e+07])
        stiffness: 12500.0
        # total damping of the restraint, split as the stiffness, N s/m (beta K = 5e-4 K: the muscles' own spring damping) (number in [0, 100000])
        damping: 6.25
        # how far a tied node moves in the table's plane before its tether pulls it back (the toe of connective tissue's stress-strain curve), m (number in [0, 1])
        slack: 0.01
        # the face of muscle B that is tied: its outer face (y = outer_y_b) or its two ends (x = x_min and x = x_max) (string one of ['outer', 'ends'])
        face: outer
      cutting:
        # d of conditions (4)-(6), m (number in [1e-05, 0.1])
        tolerance: 0.005
        # e of condition (3): tip height above a link that still cuts it, m (number in [0, 0.02])
        edge_allowance: 0.001
        # knife depth into a muscle counted as damage, m (number in [0, 0.1])
        damage_tolerance: 0.002
      integration:
        # longest explicit substep h, s (shortened to the stable step where needed) (number in [1e-06, 0.01])
        max_substep: 0.0005
        # lattice stepping kernel (string one of ['numba', 'numpy'])
        kernel: numba
      pybullet:
        # half size of the rigid carrier of each node (nodes rest this far above the table), m (number in [1e-06, 0.01])
        contact_radius: 0.0001
        # PyBullet's contactERP for the world (carriers on the table; at its default 0.2 they sink into it) (number in [0.01, 1])
        contact_erp: 0.9
        # settling under gravity before t = 0 (stands in for gravity_preload), s (number in [0, 10])
        settle_time: 1.0
    recorder:
      # bag directory to create (required); must not hold a bag (string)
      output: ''
      # topics to record, from the cell's topic table (list of string one of ['/clock', '/cutting_arm/joint_states', '/pulling_arm/joint_states', '/camera_arm/joint_states', '/cutting_arm/tool_pose', '/pulling_arm/tool_pose', '/camera_arm/tool_pose', '/pulling_arm/wrench', '/sim/link_nodes', '/camera/color/image_raw', '/camera/depth/image_raw', '/camera/color/camera_info', '/sim/link_markers', '/sim/meat_markers', '/tf', '/tf_static', '/cutting_arm/robot_description', '/pulling_arm/robot_description', '/camera_arm/robot_description', '/sim/ground_truth', '/sim/events', '/sim/status', '/vision/guide_line', '/vision/guide_line_marker', '/cutting_arm/effort_command', '/pulling_arm/effort_command', '/camera_arm/effort_command', '/cutting_arm/desired_path', '/cutting_arm/desired_path_marker', '/cutting_arm/tracking_error', '/supervisor/segment', '/supervisor/state'])
      topics: [/clock, /cutting_arm/joint_states, /pulling_arm/joint_states, /camera_arm/joint_states, /cutting_arm/tool_pose, /pulling_arm/tool_pose, /camera_arm/tool_pose, /pulling_arm/wrench, /sim/link_nodes, /camera/color/image_raw, /camera/depth/image_raw, /camera/color/camera_info, /sim/link_markers, /sim/meat_markers, /tf, /tf_static, /cutting_arm/robot_description, /pulling_arm/robot_description, /camera_arm/robot_description, /sim/ground_truth, /sim/events, /sim/status, /vision/guide_line, /vision/guide_line_marker, /cutting_arm/effort_command, /pulling_arm/effort_command, /camera_arm/effort_command, /cutting_arm/desired_path, /cutting_arm/desired_path_marker, /cutting_arm/tracking_error, /supervisor/segment, /supervisor/state]
      # chunk compression (string one of ['zstd', 'lz4', 'none'])
      compression: zstd
      # keep-last depth of each subscription (integer in [1, inf])
      qos_depth: 10000
      # uncompressed bytes per MCAP chunk (integer in [1, inf])
      chunk_size: 1048576
      # longest wall-clock time (s) a message waits in an unfinished chunk (number in [0.001, inf])
      flush_period: 1.0
      # parameter file of the run, kept in the bag's metadata (custom_data 'arms_cell.params_yaml') so the bag alone can be analysed; empty: none (string)
      params_file: ''
