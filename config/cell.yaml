# Parameters of the whole cell, in the ROS 2 parameter-file layout. Every node (and the
# in-process runner) reads "/**"; each declares the groups it uses. Ranges and meanings are
# in README ("Parameters") and in the ParamSpec lists of the modules named below.
/**:
  ros__parameters:
    cutting_arm:                       # arms_cell/model/arms.py
      urdf: lwr4_knife.urdf            # under share/arms_cell/urdf unless absolute
      tool_frame: knife_tip
      base_position: [0.0, 0.0, 0.0]   # m, world frame (paper: world origin)
      base_rpy: [0.0, 0.0, 0.0]        # rad
      # knife at (0.22, 0.19, 0.38) m pointing down (R_init of eq. (12))
      initial_posture: [0.6135, 0.2118, 0.0738, 1.4989, 0.0162, -1.8539, 0.6902]
    pulling_arm:
      urdf: lwr4_gripper.urdf
      tool_frame: gripper_tip
      base_position: [0.0, 0.4, 0.0]   # m (paper: [0, 0.4, 0])
      base_rpy: [0.0, 0.0, 0.0]
      # gripper at the attachment point (0.40, 0.28, 0.35) m, pointing down
      initial_posture: [-0.3637, -0.0778, 0.0791, 1.3616, -0.0062, -1.7025, -0.2857]
    run:                               # arms_cell/experiment/runner.py
      max_sim_time: 90.0               # s, the run stops here if not finished
      steady_speed: 0.01               # m/s, the pull counts as steady below this tool speed
    sim:                               # arms_cell/sim/scene.py
      control_period: 0.001            # s (1 kHz)
      gravity: 9.81
      table_size: [0.6, 0.6, 0.05]     # m
      table_center_xy: [0.40, 0.20]    # m
      gui: false                       # the PyBullet window (sim node, experiment --gui)
      marker_period: 0.1               # s between /sim/link_markers and /sim/status
      clock_period: 0.01               # s between /clock messages
    lockstep:                          # arms_cell/timing.py (sim node)
      timeout: 10.0                    # s of wall time without a command before the safe stop
      wait_for_nodes: [cutting_controller, pulling_controller, supervisor, vision]
      start_grace: 1.0                 # s after discovery before t = 0
      hold_damping: 20.0               # 1/s: the safe stop brakes each joint, q_ddot = -20 q_dot
      hold_time: 0.5                   # s of sim time of the safe stop
    camera:                            # arms_cell/vision/camera.py
      noise_sigma: 0.0002              # m per coordinate
      rate_hz: 30.0
      latency: 0.01                    # s from image to usable guide line
      seed: 7
      samples: 40
      min_points: 5
      column_half_width: 0.012         # m (links are 20 mm apart in x)
    cutting_controller:                # arms_cell/control/computed_torque.py
      kp_position: 900.0               # 1/s^2
      kd_position: 60.0                # 1/s
      kp_orientation: 400.0
      kd_orientation: 40.0
      online_correction: true          # experiment 2; experiment 1 sets false
      correction_time_constant: 0.02   # s
      max_correction: 0.05             # m
      correction_lookahead: 0.02       # m ahead of the knife
      null_damping: 10.0
      null_stiffness: 0.0
      pinv_damping: 0.001
    pulling_controller:                # arms_cell/control/impedance.py
      desired_force: 100.0             # N (paper: 100 N)
      force_direction: [0.0, 1.0, 0.0] # away from the valley
      inertia: 4.0                     # kg
      damping: 250.0                   # N s/m
      stiffness: 3000.0                # N/m across the pull
      force_gain: 1.0
      rotation_stiffness: 200.0
      rotation_damping: 20.0
      rotation_inertia: 0.2
      max_travel: 0.12                 # m
      travel_stiffness: 5000.0         # N/m
      null_damping: 10.0
      null_stiffness: 0.0
      pinv_damping: 0.001
    supervisor:                        # arms_cell/supervisor/passages.py
      depths: [0.35, 0.33, 0.31, 0.29, 0.27]   # m, Table II
      max_passages: 7
      cut_clearance: 0.001             # m below each depth
      table_clearance: 0.0005          # m above the table, always
      table_height: 0.27
      approach_height: 0.38            # m
      move_speed: 0.15                 # m/s
      min_move_duration: 0.4           # s
      cut_speed: 0.08                  # m/s along the curve
      end_margin: 0.006                # m
      acquire_timeout: 1.0             # s
      start_delay: 0.3                 # s
    tissue:                            # arms_cell/config/tissue.py
      backend: lattice               # or pybullet: PyBullet's Neo-Hookean soft bodies (bullet_tissue.py, slow)
      gravity: 9.81                  # m/s^2, along -z
      table_friction: 0.3            # Coulomb mu between muscle and table
      geometry:                      # world frame, m
        table_height: 0.27           # z of the table top (paper: 270 mm)
        height: 0.08                 # muscle height, top at z = 0.35 (paper: 80 mm to cut)
        x_min: 0.25
        x_max: 0.55
        outer_y_a: 0.10              # muscle A's outer face, held fixed
        outer_y_b: 0.30              # muscle B's outer face, free
        # cutting surface y_s(x, z) = surface_y + c (x - surface_x)^2 + lean (z_top - z)
        surface_y: 0.20
        surface_x: 0.40
        surface_curvature: 1.0       # c, 1/m
        surface_lean: -0.1           # m of y per m of depth
        gap: 0.004                   # rest gap between the faces = link rest length
      mesh:                          # nodes per muscle, 0: chosen from the geometry (16 x 6 x 5 x 2 = 960 here)
        nodes_x: 0
        nodes_y: 0                   # 0: for each muscle, from its mean width
        nodes_z: 0                   # 5 here: levels at z = 0.27, 0.29, ..., 0.35 (Table II depths)
        spacing: 0.02                # m, target node spacing of the counts at 0
      material:
        density: 1050.0              # kg/m^3
        young_modulus: 5.0e+4         # Pa; Poisson's ratio is 1/4 (central-force lattice)
        stiffness_damping: 5.0e-4    # s, beta: spring damping c = beta k
        mass_damping: 20.0           # 1/s, alpha: node drag -alpha m v
        gravity_preload: true        # the nominal geometry is the equilibrium under gravity
      aponeurosis:
        stiffness_per_area: 2.0e+6    # N/m per m^2 of cutting surface (612 N/m per link here)
        damping_per_area: 2.0e+3      # N s/m per m^2
        break_stress: 1.0e+5          # Pa: a link breaks above this x its area (31 N here)
        stride_x: 1                  # a link at every n-th face node along x
        stride_z: 1                  # ... and along z
      attachment:
        point: [0.40, 0.28, 0.35]    # m, on top of muscle B
        radius: 0.025                # m, muscle-B nodes within it are gripped (8 here)
        stiffness: 1.0e+4             # N/m, tool-object coupling (total)
        damping: 10.0                # N s/m (total)
      cutting:
        tolerance: 0.005             # m, d of conditions (4)-(6)
        edge_allowance: 0.001        # m, e of (3): z_c <= min(z1, z2) + e (links on the table)
        damage_tolerance: 0.002      # m, knife depth into a muscle counted as damage
      integration:
        max_substep: 5.0e-4          # s, 2 substeps per 1 ms period (stable below 0.58 ms)
        kernel: numba                # or numpy (10x slower, reference)
      pybullet:                      # backend pybullet only
        contact_radius: 1.0e-4       # m, half size of each node's rigid carrier (rests this far above the table)
        contact_erp: 0.9             # PyBullet contactERP (at 0.2 the carriers sink into the table)
        settle_time: 1.0             # s under gravity before t = 0 (Neo-Hookean bodies cannot be preloaded)
