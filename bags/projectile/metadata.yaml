rosbag2_bagfile_information:
  version: 8
  storage_identifier: mcap
  duration:
    nanoseconds: 3299040609
  starting_time:
    nanoseconds_since_epoch: 1000000000000
  message_count: 330
  topics_with_message_count:
    - topic_metadata:
        name: "/projectile/pose"
        type: "geometry_msgs/msg/PoseStamped"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8"
      message_count: 164
    - topic_metadata:
        name: "/projectile/pose_truth"
        type: "geometry_msgs/msg/PoseStamped"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8"
      message_count: 166
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - "projectile_0.mcap"
  files:
    - path: "projectile_0.mcap"
      starting_time:
        nanoseconds_since_epoch: 1000000000000
      duration:
        nanoseconds: 3299040609
      message_count: 330
  custom_data: ~
  ros_distro: "jazzy"
