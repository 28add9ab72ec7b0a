rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    recorder: friwalk_socnav
    scenario: head_on_drift_right
    source: friwalk_socnav untidy sample
  duration:
    nanoseconds: 11660000000
  files:
  - duration:
      nanoseconds: 11660000000
    message_count: 1334
    path: untidy_yup_head_on.mcap
    starting_time:
      nanoseconds_since_epoch: 1767225600000000000
  message_count: 1334
  relative_file_paths:
  - untidy_yup_head_on.mcap
  ros_distro: jazzy
  starting_time:
    nanoseconds_since_epoch: 1767225600000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 667
    topic_metadata:
      name: vrpn_mocap/friwalk/pose
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 5
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: best_effort
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 667
    topic_metadata:
      name: vrpn_mocap/human_1/pose
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 5
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: best_effort
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  version: 9
