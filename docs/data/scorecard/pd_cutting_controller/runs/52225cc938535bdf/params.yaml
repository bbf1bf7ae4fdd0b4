# Parameters of the cell run in /work/main/docs/data/scorecard/pd_cutting_controller/runs/52225cc938535bdf (every node).
# cutting_controller is run by "python3 examples/pd_cutting_controller/pd_cutting_controller/node.py"
/**:
  ros__parameters:
    cutting_arm:
      urdf: lwr4_knife.urdf
      tool_frame: knife_tip
      base_position:
      - 0.0
      - 0.0
      - 0.0
      base_rpy:
      - 0.0
      - 0.0
      - 0.0
      initial_posture:
      - 0.6135
      - 0.2118
      - 0.0738
      - 1.4989
      - 0.0162
      - -1.8539
      - 0.6902
    pulling_arm:
      urdf: lwr4_gripper.urdf
      tool_frame: gripper_tip
      base_position:
      - 0.0
      - 0.4
      - 0.0
      base_rpy:
      - 0.0
      - 0.0
      - 0.0
      initial_posture:
      - -0.3637
      - -0.0778
      - 0.0791
      - 1.3616
      - -0.0062
      - -1.7025
      - -0.2857
    camera_arm:
      urdf: lwr4_camera.urdf
      tool_frame: camera_color_optical_frame
      base_position:
      - 0.9
      - 0.2
      - 0.4
      base_rpy:
      - 0.0
      - 0.0
      - 3.141592653589793
      initial_posture:
      - 0.0211
      - 0.019
      - 0.0052
      - 1.742
      - -0.0133
      - -0.9824
      - 1.6021
    run:
      max_sim_time: 90.0
      steady_speed: 0.01
    sim:
      control_period: 0.001
      command_delay: 1
      gravity: 9.81
      table_size:
      - 0.6
      - 0.6
      - 0.05
      table_center_xy:
      - 0.4
      - 0.2
      gui: false
      marker_period: 0.1
      tf_period: 0.01
      meat_markers: true
      clock_period: 0.01
    lockstep:
      timeout: 10.0
      wait_for_nodes:
      - recorder
      - vision
      - cutting_controller
      - pulling_controller
      - supervisor
      start_grace: 1.0
      start_timeout: 120.0
      hold_damping: 20.0
      hold_time: 0.5
    camera:
      noise_sigma: 0.0002
      rate_hz: 30.0
      latency: 0.01
      seed: 7
      samples: 40
      min_points: 5
      column_half_width: 0.012
      lone_link_half_width: 0.002
      cut_level_band: 0.005
      width: 320
      height: 240
      fov_y: 60.0
      near: 0.05
      far: 2.0
    vision:
      source: geometric
    cutting_controller:
      null_damping: 10.0
      null_stiffness: 0.0
      pinv_damping: 0.001
      kp_position: 900.0
      kd_position: 60.0
      kp_orientation: 400.0
      kd_orientation: 40.0
      online_correction: true
      correction_window: 0.2
      correction_horizon: 0.0
      correction_lost: auto
      correction_return_time: 0.05
      max_correction: 0.05
      correction_lookahead: 0.02
      correction_shape: true
      correction_level_band: 0.005
    pulling_controller:
      null_damping: 10.0
      null_stiffness: 0.0
      pinv_damping: 0.001
      desired_force: 100.0
      force_direction:
      - 0.0
      - 1.0
      - 0.0
      inertia: 4.0
      damping: 250.0
      stiffness: 3000.0
      force_gain: 1.0
      rotation_stiffness: 200.0
      rotation_damping: 20.0
      rotation_inertia: 0.2
      max_travel: 0.25
      travel_stiffness: 5000.0
    camera_controller:
      null_damping: 10.0
      null_stiffness: 25.0
      pinv_damping: 0.001
      kp_position: 900.0
      kd_position: 60.0
      kp_orientation: 400.0
      kd_orientation: 40.0
      camera_height: 0.7
      aim_height: 0.35
      view_tilt: 25.0
      lead: 0.05
      aim_x_min: 0.34
      aim_x_max: 0.42
      smoothing_time: 0.15
    supervisor:
      depths:
      - 0.35
      - 0.33
      - 0.31
      - 0.29
      - 0.27
      max_passages: 7
      cut_clearance: 0.001
      table_clearance: 0.0005
      table_height: 0.27
      approach_height: 0.38
      retreat_clearance: 0.01
      move_speed: 0.15
      min_move_duration: 0.4
      cut_speed: 0.08
      fit_level_band: 0.005
      end_margin: 0.006
      retreat: auto
      passage_span: auto
      acquire_timeout: 1.0
      start_delay: 0.3
    tissue:
      backend: lattice
      gravity: 9.81
      table_friction: 0.3
      table_contact: auto
      geometry:
        table_height: 0.27
        height: 0.08
        x_min: 0.25
        x_max: 0.55
        outer_y_a: 0.1
        outer_y_b: 0.3
        surface_y: 0.2
        surface_x: 0.4
        surface_curvature: 1.0
        surface_lean: -0.1
        gap: 0.004
      mesh:
        nodes_x: 0
        nodes_y: 0
        nodes_z: 0
        spacing: 0.02
      material:
        density: 1050.0
        young_modulus: 50000.0
        stiffness_damping: 0.0005
        mass_damping: 20.0
        gravity_preload: true
      aponeurosis:
        stiffness_per_area: 2000000.0
        damping_per_area: 2000.0
        break_stress: 100000.0
        stride_x: 2
        stride_z: 1
      attachment:
        point:
        - 0.4
        - 0.28
        - 0.35
        radius: 0.025
        stiffness: 10000.0
        damping: 10.0
      restraint:
        stiffness: 12500.0
        damping: 6.25
        slack: 0.01
        face: outer
      cutting:
        tolerance: 0.005
        edge_allowance: 0.001
        damage_tolerance: 0.002
      integration:
        max_substep: 0.0005
        kernel: numba
      pybullet:
        contact_radius: 0.0001
        contact_erp: 0.9
        settle_time: 1.0
    recorder:
      output: /work/main/docs/data/scorecard/pd_cutting_controller/runs/52225cc938535bdf/bag
      topics:
      - /clock
      - /cutting_arm/joint_states
      - /pulling_arm/joint_states
      - /camera_arm/joint_states
      - /cutting_arm/tool_pose
      - /pulling_arm/tool_pose
      - /camera_arm/tool_pose
      - /pulling_arm/wrench
      - /sim/link_nodes
      - /camera/color/image_raw
      - /camera/depth/image_raw
      - /camera/color/camera_info
      - /sim/link_markers
      - /sim/meat_markers
      - /tf
      - /tf_static
      - /cutting_arm/robot_description
      - /pulling_arm/robot_description
      - /camera_arm/robot_description
      - /sim/ground_truth
      - /sim/events
      - /sim/status
      - /vision/guide_line
      - /vision/guide_line_marker
      - /cutting_arm/effort_command
      - /pulling_arm/effort_command
      - /camera_arm/effort_command
      - /cutting_arm/desired_path
      - /cutting_arm/desired_path_marker
      - /cutting_arm/tracking_error
      - /supervisor/segment
      - /supervisor/state
      compression: zstd
      qos_depth: 10000
      chunk_size: 1048576
      flush_period: 1.0
      params_file: /work/main/docs/data/scorecard/pd_cutting_controller/runs/52225cc938535bdf/params.yaml
    use_sim_time: true
