# Description of the KUKA LWR 4 from which urdf/lwr4_*.urdf are generated
# (python -m arms_cell.model.urdf_gen; a test checks the committed URDFs match).
#
# Kinematics: Table I of Long, Khalil, Martinet (ICAR 2013), modified Denavit-Hartenberg
# (Khalil-Kleinfinger): ^{j-1}T_j = Rot_x(alpha_j) Trans_x(d_j) Rot_z(theta_j) Trans_z(r_j).
# r_7 is the tool offset, given per tool below.
#
# Dynamics: link masses, centres of mass and inertia tensors (about the centre of mass) of the
# LWR 4 dynamic model identified by Gaz, Flacco, De Luca, "Identifying the dynamic model used
# by the KUKA LWR: a reverse engineering approach", ICRA 2014, as tabulated in the standard-DH
# link frames of P. Corke's Robotics Toolbox (mdl_LWR.m). The generator moves them into the
# MDH frames (standard frame j = MDH frame j . Rot_x(alpha_{j+1})).
#
# Limits: KUKA LWR 4+ data sheet (position deg, velocity deg/s, torque N.m).
mdh:
  alpha: [0.0, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966,
          1.5707963267948966, 1.5707963267948966, -1.5707963267948966]
  d: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  r: [0.0, 0.0, 0.4, 0.0, 0.39, 0.0]     # r_1..r_6 in metres; r_7 is the tool offset
dynamics_standard_dh:
  mass: [4.0, 4.0, 3.0, 2.7, 1.7, 1.8, 0.3]
  com:                                      # metres, in standard-DH link frame j
    - [0.0, -0.03, 0.12]
    - [0.0003, 0.059, 0.042]
    - [0.0, 0.03, 0.13]
    - [0.0, 0.007, 0.034]
    - [0.0001, 0.021, 0.076]
    - [0.0, 0.0006, 0.0004]
    - [0.0, 0.0, 0.02]
  inertia_diagonal:                         # kg.m^2 about the COM: Ixx, Iyy, Izz (products 0)
    - [0.0038166, 0.0038166, 0.0036]
    - [0.05, 0.018, 0.044]
    - [0.08, 0.075, 0.01]
    - [0.03, 0.01, 0.029]
    - [0.02, 0.018, 0.005]
    - [0.005, 0.0036, 0.0047]
    - [0.001, 0.001, 0.001]
limits:
  position_deg: [170, 120, 170, 120, 170, 120, 170]
  velocity_deg_s: [110, 110, 128, 128, 204, 184, 184]
  effort: [176, 176, 100, 100, 100, 38, 38]
# Joint viscous damping used by the simulator only (N.m.s/rad); the control model has none.
joint_damping: 0.0
tools:
  knife:                   # cutting arm: knife tip frame = MDH frame 7 (theta_7 with r_7)
    urdf: lwr4_knife.urdf
    frame: knife_tip
    r7: 0.12               # m, flange to knife tip along z_7
    mass: 0.2              # kg, lumped at half the offset
  gripper:                 # pulling arm: attachment frame
    urdf: lwr4_gripper.urdf
    frame: gripper_tip
    r7: 0.10
    mass: 0.3
  camera:                  # camera arm: the eye-in-hand camera of §II-D (REP 103 frames)
    urdf: lwr4_camera.urdf
    frame: camera_color_optical_frame   # optical frame (the tool frame): z forward = z_7, x right, y down
    body_frame: camera_link             # body frame: x forward = z_7, y left, z up
    r7: 0.045              # m, flange to the optical centre along z_7 (bracket 20 mm + body depth)
    mass: 0.3              # kg, a RealSense D435-class camera with its bracket, at the body's centre
    box: [0.025, 0.09, 0.025]   # m, body depth (x), width (y), height (z) in camera_link
