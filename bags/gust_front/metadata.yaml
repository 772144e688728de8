rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 38860628716
  starting_time:
    nanoseconds_since_epoch: 1782059412001174116
  message_count: 195
  topics_with_message_count:
  - topic_metadata:
      name: /diagnostics
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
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
    message_count: 77
  - topic_metadata:
      name: /gust_front/risk
      type: windsafe_msgs/msg/RiskAssessment
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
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
      type_description_hash: RIHS01_9b840a4b0b2287544fac204da9f5b825e20a92b8e9b7c8748fe14e4ef8c48079
    message_count: 38
  - topic_metadata:
      name: /gust_front/surface/in_force
      type: windsafe_msgs/msg/RoadSurface
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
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
      type_description_hash: RIHS01_a7f2902b8fb8036d6e5eb014b335be388c9c58d32e9378b4829d382f9d459272
    message_count: 0
  - topic_metadata:
      name: /gust_front/advisory
      type: windsafe_msgs/msg/SpeedAdvisory
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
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
      type_description_hash: RIHS01_3cdea77bebc4a8270e3fe2234cf3404f46af19fae7afe81402f00411d3baaaee
    message_count: 42
  - topic_metadata:
      name: /gust_front/wind
      type: windsafe_msgs/msg/WindObservation
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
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
      type_description_hash: RIHS01_520397d56c015f7d667bd13ecfe5d568d795a6d5dc072e91fc88a69703b12a87
    message_count: 38
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - gust_front_0.mcap
  files:
  - path: gust_front_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1782059412001174116
    duration:
      nanoseconds: 38860628716
    message_count: 195
  custom_data: null
  ros_distro: jazzy
