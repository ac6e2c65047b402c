rosbag2_bagfile_information:
  version: 8
  storage_identifier: mcap
  duration:
    nanoseconds: 19996282590
  starting_time:
    nanoseconds_since_epoch: 1000001184413
  message_count: 1997
  topics_with_message_count:
    - topic_metadata:
        name: "/pedestrian/pose"
        type: "geometry_msgs/msg/PoseStamped"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8"
      message_count: 996
    - topic_metadata:
        name: "/pedestrian/pose_truth"
        type: "geometry_msgs/msg/PoseStamped"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8"
      message_count: 1001
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - "pedestrian_0.mcap"
  files:
    - path: "pedestrian_0.mcap"
      starting_time:
        nanoseconds_since_epoch: 1000001184413
      duration:
        nanoseconds: 19996282590
      message_count: 1997
  custom_data: ~
  ros_distro: "jazzy"
