rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths:
  - ref_small.mcap
  duration:
    nanoseconds: 40000000
  starting_time:
    nanoseconds_since_epoch: 0
  message_count: 201
  topics_with_message_count:
  - topic_metadata:
      name: /wing/state
      type: flexwing_msgs/msg/BeamState
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1081c4b47e3eca267d2022a7b23d7f85ab38cce3c4001e4ec5af069ca51aaab7
    message_count: 21
  - topic_metadata:
      name: /tunnel/condition
      type: flexwing_msgs/msg/TunnelCondition
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_d7832d5eaa803af696b3accbe5734e902881e58cae2d481c124202cca5e88134
    message_count: 3
  - topic_metadata:
      name: /clock
      type: rosgraph_msgs/msg/Clock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
    message_count: 20
  - topic_metadata:
      name: /sensors/fbg
      type: flexwing_msgs/msg/FbgScan
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_e249db544d0fd09e03a6168cd2f840d4a7d26ab474e96bd2875c349069397faa
    message_count: 21
  - topic_metadata:
      name: /sensors/adxl345/raw
      type: flexwing_msgs/msg/Adxl345Raw
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_68c616944e371f09dfe577c8b9faa2b639966dc1732807f3dfc5d0333c67438e
    message_count: 17
  - topic_metadata:
      name: /sensors/adxl345/imu
      type: sensor_msgs/msg/Imu
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
    message_count: 17
  - topic_metadata:
      name: /gust/servo
      type: flexwing_msgs/msg/GustServo
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a325e2657619f1446fea455709d34c55113b3fa6a26af1e67a28497b41ebae43
    message_count: 20
  - topic_metadata:
      name: /gust/field
      type: flexwing_msgs/msg/GustField
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1a211dc8f35e281ed2063d103d6221c47e3da16f7357778545d18319744b163a
    message_count: 20
  - topic_metadata:
      name: /sdt/shape
      type: flexwing_msgs/msg/WingShape
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_e3498b1a3df28c9d6ad1716522803eb57d306fd90c2ddf43a135a7ae59405250
    message_count: 21
  - topic_metadata:
      name: /sdt/tip
      type: geometry_msgs/msg/PointStamped
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897
    message_count: 21
  - topic_metadata:
      name: /aero/loads
      type: flexwing_msgs/msg/AeroLoads
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 2147483647
          nsec: 4294967295
        lifespan:
          sec: 2147483647
          nsec: 4294967295
        liveliness: automatic
        liveliness_lease_duration:
          sec: 2147483647
          nsec: 4294967295
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_3da475944ab52e6ddd3f3ca520015ca1e6f0ae9626a373d3d23fadeb3687054b
    message_count: 20
  compression_format: ''
  compression_mode: ''
  files:
  - path: ref_small.mcap
    starting_time:
      nanoseconds_since_epoch: 0
    duration:
      nanoseconds: 40000000
    message_count: 201
  custom_data:
    flexwing_version: 0.1.0
    config: small-test
    seed: '3'
    transport: inproc
    dt: '0.002'
    flexwing_config: "name: small-test\nwing:\n  span: 0.9\n  chord: 0.1\n  elements:\
      \ 8\n  section:\n  - {EI_flap: 2.0672, EI_chord: 1125.5, GJ: 3.09, mass: 0.55,\
      \ EA: 11025000.0, GA_chord: null, GA_flap: null,\n    cg: 0.5, inertia: 0.0004,\
      \ s: 0.0}\n  elastic_axis: 0.5\n  spar: {width: 0.035, thickness: 0.0015, youngs_modulus:\
      \ 210000000000.0, density: 7750.0}\n  point_masses:\n  - s: 1.0\n    mass: 0.062\n\
      \    chord_offset: 0.0\n    span_offset: 0.0\n    inertia: [0.000207, 1.0e-06,\
      \ 0.000207]\n  root_alpha_deg: 3.0\n  gravity: [9.81, 0.0, 0.0]\n  damping:\
      \ {modal_ratio: 0.01, rayleigh: null}\n  rigid: false\naero: {density: 1.225,\
      \ chordwise_panels: 2, spanwise_panels: null, wake_length_chords: 4.0, mirror_root:\
      \ false,\n  core_radius: 0.001, far_wake: horseshoe, wake_merge_ratio: 0.25}\n\
      tunnel: {speed: 14.0, schedule: null, settle_time: 0.01}\ngust:\n  kind: one_minus_cosine\n\
      \  frequency_hz: 2.0\n  blade_amplitude_deg: 5.0\n  coefficient: null\n  distance:\
      \ 2.0\n  blade_chord: 0.3\n  blade_span: 2.0\n  blade_spacing: 0.6\n  blade_pivot:\
      \ 0.25\n  finite_span: true\n  model: vortex\n  ramp_cycles: 0.0\n  length:\
      \ 0.28\n  amplitude: 0.5\n  samples: []\n  servo: {bandwidth_hz: 12.0, damping_ratio:\
      \ 0.7, rate_limit_deg_s: 400.0, travel_deg: 7.0, linkage_gain: 1.0,\n    backlash_deg:\
      \ 0.0}\nsensors:\n  fbg:\n    stations: [0.1, 0.3, 0.5, 0.7, 0.9]\n    faces:\
      \ [flap]\n    rate_hz: 500.0\n    noise_pm: 1.0\n    resolution_pm: 1.0\n  \
      \  photoelastic: 0.22\n    grating_length: 0.01\n    temperature_offset: 0.0\n\
      \    strain_range: 0.002\n    channels: 1\n    strain_field: linear\n    dropout_probability:\
      \ 0.0\n  adxl345:\n    station: 0.667\n    chord_offset: 0.0\n    range_g: 4\n\
      \    odr_hz: 400.0\n    full_resolution: true\n    noise_mg: [2.9, 2.9, 4.3]\n\
      \    mount_rpy_deg: [0.0, 0.0, 0.0]\n    offset_mg: [0.0, 0.0, 0.0]\nsdt: {method:\
      \ curvature, output_stations: 10}\nrun:\n  duration: 0.04\n  dt: 0.002\n  seed:\
      \ 3\n  transport: inproc\n  realtime_factor: 0.0\n  blas_threads: 1\n  dds:\n\
      \    domain_id: null\n    peers: []\n    interface: null\n    node_timeout:\
      \ 30.0\n"
  ros_distro: rosbags
