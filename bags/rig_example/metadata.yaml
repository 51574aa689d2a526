rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    acquisition_faults: none
    clean_gap_nmse: '0.22230671479418262'
    command: seat-twin bag make rig --effect slide_friction --duration 60 --rate
      250 --seed 2025
    duration_s: '60.0'
    effect_parameters: '{"suspension.friction_coefficient": 0.19782281091412612}'
    excitation_windows: '[{"bag": "quarry_work_cycle_15min", "start_s": 320.888, "gain":
      1.2790036089642696}]'
    fs_hz: '250.0'
    generator: seat_twin.gap.truth.make_trial + seat_twin.gap.rig.write_rig_bag
    nominal_parameters: 'the twin defaults (config/twin_default.yaml): diagnose with
      seat-twin gap --bag PATH and no --params'
    not_measured: a synthetic rig recording made by the gap truth model; not a 
      test
    out_of_library: 'null'
    quanta: '{"floor": 1.52587890625e-05, "seat_frame_accel": 1.52587890625e-05, "seat_accel":
      1.52587890625e-05, "backrest_accel": 1.52587890625e-05, "travel": 5.960464477539063e-08,
      "seat_pan_force": 0.0009765625, "backrest_force": 0.0009765625}'
    recipe: rig
    rig_drift: '{"randomise_sigma": 0.0, "mass_uncertainty": 0.0}'
    samples: '15000'
    seed: '2025'
    sensor_noise: "white Gaussian: 0.03 x each channel rms + {'seat_frame_accel':
      0.003, 'seat_accel': 0.003, 'backrest_accel': 0.003, 'travel': 2e-05, 'seat_pan_force':
      0.3, 'backrest_force': 0.3} (absolute, channel units); floor 0.02 x its rms"
    sign_convention: x fore-and-aft, positive forward; forces of the seat on the
      body
    synthesised: 'true'
    topics: '{"/rig/floor_accel": "accel.linear.x (input, m/s^2), accel.linear.z (m/s^2)",
      "/rig/seat_frame_accel": "accel.linear.x = twin seat_frame_accel [m/s^2]", "/rig/seat_accel":
      "accel.linear.x = twin lower_body_accel [m/s^2]", "/rig/backrest_accel": "accel.linear.x
      = twin upper_body_accel [m/s^2]", "/rig/suspension_travel": "vector.x = twin
      travel [m]", "/rig/seat_pan_force": "force.x = twin seat_pan_force [N]", "/rig/backrest_force":
      "force.x = twin backrest_force [N]"}'
    withheld_effect: slide_friction
  duration:
    nanoseconds: 59996000000
  files:
  - duration:
      nanoseconds: 59996000000
    message_count: 105000
    path: rig_example.mcap
    starting_time:
      nanoseconds_since_epoch: 1136073600000000000
  message_count: 105000
  relative_file_paths:
  - rig_example.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1136073600000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 15000
    topic_metadata:
      name: /rig/floor_accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/AccelStamped
      type_description_hash: 
        RIHS01_ef1df9eabae0a708cc049a061ebcddc4e2a5f745730100ba680e086a9698b165
  - message_count: 15000
    topic_metadata:
      name: /rig/seat_frame_accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/AccelStamped
      type_description_hash: 
        RIHS01_ef1df9eabae0a708cc049a061ebcddc4e2a5f745730100ba680e086a9698b165
  - message_count: 15000
    topic_metadata:
      name: /rig/seat_accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/AccelStamped
      type_description_hash: 
        RIHS01_ef1df9eabae0a708cc049a061ebcddc4e2a5f745730100ba680e086a9698b165
  - message_count: 15000
    topic_metadata:
      name: /rig/backrest_accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/AccelStamped
      type_description_hash: 
        RIHS01_ef1df9eabae0a708cc049a061ebcddc4e2a5f745730100ba680e086a9698b165
  - message_count: 15000
    topic_metadata:
      name: /rig/suspension_travel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/Vector3Stamped
      type_description_hash: 
        RIHS01_d4829622288cbb443886e7ea94ea5671a3b1be6bab4ad04224432a65f7d7887a
  - message_count: 15000
    topic_metadata:
      name: /rig/seat_pan_force
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/WrenchStamped
      type_description_hash: 
        RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
  - message_count: 15000
    topic_metadata:
      name: /rig/backrest_force
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/WrenchStamped
      type_description_hash: 
        RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
  version: 9
