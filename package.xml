<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypelevel="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arms_cell</name>
  <version>0.1.0</version>
  <description>
    Simulated dual-arm robotic meat-cutting cell (Long, Khalil, Martinet, ICAR 2013): two KUKA
    LWR arms in PyBullet, a deformable two-muscle beef piece with cuttable aponeurosis links,
    simulated vision of the guide line, Cartesian computed-torque cutting with online visual
    correction, impedance-controlled pulling, a passage supervisor, and MCAP bags.
  </description>
  <maintainer email="arms_cell@example.org">arms_cell developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>arms_cell_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <!-- rosdep keys that exist on Ubuntu 24.04 -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <!-- pybullet, numba, mcap, mcap-ros2-support and rosbags have no rosdep key:
       install them with pip (see README, "Building with colcon on ROS 2 Jazzy"). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
