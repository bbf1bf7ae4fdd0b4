rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 0
  starting_time:
    nanoseconds_since_epoch: 0
  message_count: 0
  topics_with_message_count:
  - topic_metadata:
      name: /clock
      type: rosgraph_msgs/msg/Clock
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
    message_count: 0
  - topic_metadata:
      name: /cutting_arm/joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 0
  - topic_metadata:
      name: /pulling_arm/joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 0
  - topic_metadata:
      name: /camera_arm/joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 0
  - topic_metadata:
      name: /cutting_arm/tool_pose
      type: geometry_msgs/msg/PoseStamped
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
    message_count: 0
  - topic_metadata:
      name: /pulling_arm/tool_pose
      type: geometry_msgs/msg/PoseStamped
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
    message_count: 0
  - topic_metadata:
      name: /camera_arm/tool_pose
      type: geometry_msgs/msg/PoseStamped
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
    message_count: 0
  - topic_metadata:
      name: /pulling_arm/wrench
      type: geometry_msgs/msg/WrenchStamped
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
    message_count: 0
  - topic_metadata:
      name: /sim/link_nodes
      type: sensor_msgs/msg/PointCloud2
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
    message_count: 0
  - topic_metadata:
      name: /camera/color/image_raw
      type: sensor_msgs/msg/Image
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 30
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47
    message_count: 0
  - topic_metadata:
      name: /camera/depth/image_raw
      type: sensor_msgs/msg/Image
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 30
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47
    message_count: 0
  - topic_metadata:
      name: /camera/color/camera_info
      type: sensor_msgs/msg/CameraInfo
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_b3dfd68ff46c9d56c80fd3bd4ed22c7a4ddce8c8348f2f59c299e73118e7e275
    message_count: 0
  - topic_metadata:
      name: /sim/link_markers
      type: visualization_msgs/msg/MarkerArray
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf
    message_count: 0
  - topic_metadata:
      name: /sim/meat_markers
      type: visualization_msgs/msg/MarkerArray
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf
    message_count: 0
  - topic_metadata:
      name: /tf
      type: tf2_msgs/msg/TFMessage
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
    message_count: 0
  - topic_metadata:
      name: /tf_static
      type: tf2_msgs/msg/TFMessage
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
    message_count: 0
  - topic_metadata:
      name: /cutting_arm/robot_description
      type: std_msgs/msg/String
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
    message_count: 0
  - topic_metadata:
      name: /pulling_arm/robot_description
      type: std_msgs/msg/String
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
    message_count: 0
  - topic_metadata:
      name: /camera_arm/robot_description
      type: std_msgs/msg/String
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
    message_count: 0
  - topic_metadata:
      name: /sim/ground_truth
      type: arms_cell_interfaces/msg/GroundTruth
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_4ef84c47027bfa97b8f16f5b407cc5c1a5df080453b40abd4f756dfd3f68a94f
    message_count: 0
  - topic_metadata:
      name: /sim/events
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
    message_count: 0
  - topic_metadata:
      name: /sim/status
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
    message_count: 0
  - topic_metadata:
      name: /vision/guide_line
      type: nav_msgs/msg/Path
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1957a5bb3cee5da65c4e52e52b65a93df227efce4c20f8458b36e73066ca334b
    message_count: 0
  - topic_metadata:
      name: /vision/guide_line_marker
      type: visualization_msgs/msg/Marker
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_45b13ccf791f225962bf74e746f9644518855d783a6f42ba0cc14fde2b4f3ce0
    message_count: 0
  - topic_metadata:
      name: /cutting_arm/effort_command
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 0
  - topic_metadata:
      name: /pulling_arm/effort_command
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 0
  - topic_metadata:
      name: /camera_arm/effort_command
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 0
  - topic_metadata:
      name: /cutting_arm/desired_path
      type: nav_msgs/msg/Path
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1957a5bb3cee5da65c4e52e52b65a93df227efce4c20f8458b36e73066ca334b
    message_count: 0
  - topic_metadata:
      name: /cutting_arm/desired_path_marker
      type: visualization_msgs/msg/Marker
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_45b13ccf791f225962bf74e746f9644518855d783a6f42ba0cc14fde2b4f3ce0
    message_count: 0
  - topic_metadata:
      name: /cutting_arm/tracking_error
      type: geometry_msgs/msg/Vector3Stamped
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_d4829622288cbb443886e7ea94ea5671a3b1be6bab4ad04224432a65f7d7887a
    message_count: 0
  - topic_metadata:
      name: /supervisor/segment
      type: arms_cell_interfaces/msg/SupervisorDecision
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: transient_local
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_8219ff0650ec7e4083cb313539f715988a1ceeb3e4c4d947f56e62cbef89f971
    message_count: 0
  - topic_metadata:
      name: /supervisor/state
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: keep_last
          depth: 1000
          reliability: reliable
          durability: volatile
          deadline:
            sec: 9223372036
            nsec: 854775807
          lifespan:
            sec: 9223372036
            nsec: 854775807
          liveliness: automatic
          liveliness_lease_duration:
            sec: 9223372036
            nsec: 854775807
          avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
    message_count: 0
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - bag_0.mcap
  files:
  - path: bag_0.mcap
    starting_time:
      nanoseconds_since_epoch: 0
    duration:
      nanoseconds: 0
    message_count: 0
  custom_data:
    arms_cell.params_yaml: |
      # Parameters of the cell run in /work/main/docs/data/scorecard/pd_cutting_controller/runs/6c9a72d646163898 (every node).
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
            max_correction: 0.05
            correction_lookahead: 0.02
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
              young_modulus: 25000.0
              stiffness_damping: 0.0005
              mass_damping: 20.0
              gravity_preload: true
            aponeurosis:
              stiffness_per_area: 2000000.0
              damping_per_area: 2000.0
              break_stress: 100000.0
              stride_x: 1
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
            output: /work/main/docs/data/scorecard/pd_cutting_controller/runs/6c9a72d646163898/bag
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
            params_file: /work/main/docs/data/scorecard/pd_cutting_controller/runs/6c9a72d646163898/params.yaml
          use_sim_time: true
  ros_distro: jazzy
