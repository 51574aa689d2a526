rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    acceptance: 'phase draw 1: Welch (Hann, nperseg 4096, 8192, 16384) peak within
      0.06 Hz of 1.6 Hz'
    command: seat-twin bag make niae_ride_4kmh
    description: NIAE (ISO 5008) track ride at 4 km/h mean velocity (tachometer 
      9 km/h), 100 m, empty bucket
    frame_id: floor
    fs_hz: '500.0'
    generator: seat_twin.bags.synth
    method: 'random-phase multisine: pitch mode 1.6 Hz (Q 8) + 1.75 Hz hump (Q 2)
      + 0.5-20 Hz floor; 0.5 s cosine fades; scaled to the Table 1 rms'
    msgtype: geometry_msgs/msg/AccelStamped
    not_measured: synthesised from the paper's published statistics; not field 
      data
    paper_section: 2.2, Table 1, Fig. 5
    quantum_m_s2: '1.52587890625e-05'
    recipe: niae_ride_4kmh
    seed: '2007'
    source_paper: Fleury G., Mistrot P. (2006), Numerical assessment of 
      fore-and-aft suspension performance to reduce whole-body vibration of 
      wheel loader drivers, J. Sound Vib.
    synthesised: 'true'
    targets: '{"x_rms_unweighted_m_s2": 0.5, "x_spectral_peak_hz": 1.6, "duration_s":
      90.0, "speed_mean_kmh": 4, "speed_tachometer_kmh": 9}'
    topic: /floor/accel
    units: m/s^2; x fore-and-aft positive forward (deceleration negative), z 
      vertical positive up, gravity removed
    z_channel: 'assumption, not from the paper: same rms as x, peaked at 2.5 Hz (Q
      5)'
  duration:
    nanoseconds: 89998000000
  files:
  - duration:
      nanoseconds: 89998000000
    message_count: 45000
    path: niae_ride_4kmh.mcap
    starting_time:
      nanoseconds_since_epoch: 1136073600000000000
  message_count: 45000
  relative_file_paths:
  - niae_ride_4kmh.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1136073600000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 45000
    topic_metadata:
      name: /floor/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/AccelStamped
      type_description_hash: 
        RIHS01_ef1df9eabae0a708cc049a061ebcddc4e2a5f745730100ba680e086a9698b165
  version: 9
