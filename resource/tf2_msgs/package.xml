<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- tf2_msgs' message (TFMessage) only, for environments without ROS 2 installed: arms_cell's
     `make setup` builds it from the PyPI rosidl wheels when `import tf2_msgs.msg` fails. The
     message definition, and so its type hash, is Jazzy's (geometry2 0.36.x); TF2Error and the
     LookupTransform action are left out. On a ROS 2 install use its own tf2_msgs. -->
<package format="3">
  <name>tf2_msgs</name>
  <version>0.36.0</version>
  <description>tf2_msgs' TFMessage (/tf, /tf_static) for environments without ROS 2 installed</description>
  <maintainer email="arms_cell@example.org">arms_cell developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
