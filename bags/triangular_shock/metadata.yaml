rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    command: seat-twin bag make triangular_shock
    description: 'idealised bucket-loading shock: triangle 0 -> -4.5 m/s^2 in 0.1
      s, back to 0 at 0.9 s'
    frame_id: floor
    fs_hz: '500.0'
    generator: seat_twin.bags.synth
    msgtype: geometry_msgs/msg/AccelStamped
    not_measured: synthesised from the paper's published statistics; not field 
      data
    paper_section: 2.3.2, Fig. 7
    quantum_m_s2: '1.52587890625e-05'
    recipe: triangular_shock
    seed: '2017'
    source_paper: Fleury G., Mistrot P. (2006), Numerical assessment of 
      fore-and-aft suspension performance to reduce whole-body vibration of 
      wheel loader drivers, J. Sound Vib.
    synthesised: 'true'
    targets: '{"x_peak_m_s2": -4.5, "rise_s": 0.1, "duration_s": 0.9, "shock_start_s":
      1.0}'
    topic: /floor/accel
    units: m/s^2; x fore-and-aft positive forward (deceleration negative), z 
      vertical positive up, gravity removed
    z_channel: zero
  duration:
    nanoseconds: 3998000000
  files:
  - duration:
      nanoseconds: 3998000000
    message_count: 2000
    path: triangular_shock.mcap
    starting_time:
      nanoseconds_since_epoch: 1136073600000000000
  message_count: 2000
  relative_file_paths:
  - triangular_shock.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1136073600000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 2000
    topic_metadata:
      name: /floor/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/AccelStamped
      type_description_hash: 
        RIHS01_ef1df9eabae0a708cc049a061ebcddc4e2a5f745730100ba680e086a9698b165
  version: 9
