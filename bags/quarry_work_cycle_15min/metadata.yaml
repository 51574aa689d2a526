rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    command: seat-twin bag make quarry_work_cycle_15min
    cycle_length_s: '[89.32412842508022, 86.01599275102225, 93.86735247326206, 94.74056882028644,
      85.58224587713124, 86.05727603438253, 94.3441588225228, 90.70195226598858, 86.8235251418186,
      92.54279938850524]'
    description: '15-min gravel-pit work: 10 cycles (loading, carrying loaded up to
      the crusher, emptying, returning empty)'
    frame_id: floor
    fs_hz: '200.0'
    generator: seat_twin.bags.synth
    interpretation: carrying (30 s) taken both ways so 20+30+10+30 s = the 90 s 
      cycle
    low_frequency_source: 'g*sin(grade): 9 % ramp to the crusher, climbed loaded in
      70 % of the carrying phase, descended empty in 25 % of the return'
    main_peak_time_s: '[6.645737821190978, 95.72457982315909, 182.28607794599174,
      276.1901888110777, 370.2530417293939, 455.88163109744676, 542.5341681498626,
      636.6265103306896, 727.0841493313795, 814.3107391133993]'
    msgtype: geometry_msgs/msg/AccelStamped
    not_measured: synthesised from the paper's published statistics; not field 
      data
    paper_section: 2.1.1, 2.1.2, Fig. 4
    phases: '[{"cycle": 0, "phase": "loading", "start_s": 0.0, "end_s": 19.849806316684493},
      {"cycle": 0, "phase": "carrying", "start_s": 19.849806316684493, "end_s": 49.62451579171123},
      {"cycle": 0, "phase": "emptying", "start_s": 49.62451579171123, "end_s": 59.54941895005348},
      {"cycle": 0, "phase": "returning", "start_s": 59.54941895005348, "end_s": 89.32412842508022},
      {"cycle": 1, "phase": "loading", "start_s": 89.32412842508022, "end_s": 108.43879348086294},
      {"cycle": 1, "phase": "carrying", "start_s": 108.43879348086294, "end_s": 137.110791064537},
      {"cycle": 1, "phase": "emptying", "start_s": 137.110791064537, "end_s": 146.66812359242837},
      {"cycle": 1, "phase": "returning", "start_s": 146.66812359242837, "end_s": 175.34012117610246},
      {"cycle": 2, "phase": "loading", "start_s": 175.34012117610246, "end_s": 196.19953283682736},
      {"cycle": 2, "phase": "carrying", "start_s": 196.19953283682736, "end_s": 227.4886503279147},
      {"cycle": 2, "phase": "emptying", "start_s": 227.4886503279147, "end_s": 237.91835615827716},
      {"cycle": 2, "phase": "returning", "start_s": 237.91835615827716, "end_s": 269.2074736493645},
      {"cycle": 3, "phase": "loading", "start_s": 269.2074736493645, "end_s": 290.2609333872059},
      {"cycle": 3, "phase": "carrying", "start_s": 290.2609333872059, "end_s": 321.84112299396804},
      {"cycle": 3, "phase": "emptying", "start_s": 321.84112299396804, "end_s": 332.36785286288875},
      {"cycle": 3, "phase": "returning", "start_s": 332.36785286288875, "end_s": 363.9480424696509},
      {"cycle": 4, "phase": "loading", "start_s": 363.94804246965094, "end_s": 382.96631933123564},
      {"cycle": 4, "phase": "carrying", "start_s": 382.96631933123564, "end_s": 411.49373462361274},
      {"cycle": 4, "phase": "emptying", "start_s": 411.49373462361274, "end_s": 421.0028730544051},
      {"cycle": 4, "phase": "returning", "start_s": 421.0028730544051, "end_s": 449.5302883467822},
      {"cycle": 5, "phase": "loading", "start_s": 449.5302883467822, "end_s": 468.65412746553386},
      {"cycle": 5, "phase": "carrying", "start_s": 468.65412746553386, "end_s": 497.3398861436614},
      {"cycle": 5, "phase": "emptying", "start_s": 497.3398861436614, "end_s": 506.9018057030372},
      {"cycle": 5, "phase": "returning", "start_s": 506.9018057030372, "end_s": 535.5875643811647},
      {"cycle": 6, "phase": "loading", "start_s": 535.5875643811647, "end_s": 556.552933008392},
      {"cycle": 6, "phase": "carrying", "start_s": 556.552933008392, "end_s": 588.0009859492329},
      {"cycle": 6, "phase": "emptying", "start_s": 588.0009859492329, "end_s": 598.4836702628465},
      {"cycle": 6, "phase": "returning", "start_s": 598.4836702628465, "end_s": 629.9317232036875},
      {"cycle": 7, "phase": "loading", "start_s": 629.9317232036875, "end_s": 650.0877125961294},
      {"cycle": 7, "phase": "carrying", "start_s": 650.0877125961294, "end_s": 680.3216966847923},
      {"cycle": 7, "phase": "emptying", "start_s": 680.3216966847923, "end_s": 690.3996913810132},
      {"cycle": 7, "phase": "returning", "start_s": 690.3996913810132, "end_s": 720.6336754696761},
      {"cycle": 8, "phase": "loading", "start_s": 720.6336754696761, "end_s": 739.927792167858},
      {"cycle": 8, "phase": "carrying", "start_s": 739.927792167858, "end_s": 768.8689672151309},
      {"cycle": 8, "phase": "emptying", "start_s": 768.8689672151309, "end_s": 778.5160255642218},
      {"cycle": 8, "phase": "returning", "start_s": 778.5160255642218, "end_s": 807.4572006114946},
      {"cycle": 9, "phase": "loading", "start_s": 807.4572006114947, "end_s": 828.0222671422737},
      {"cycle": 9, "phase": "carrying", "start_s": 828.0222671422737, "end_s": 858.8698669384421},
      {"cycle": 9, "phase": "emptying", "start_s": 858.8698669384421, "end_s": 869.1524002038316},
      {"cycle": 9, "phase": "returning", "start_s": 869.1524002038316, "end_s": 900.0}]'
    quantum_m_s2: '1.52587890625e-05'
    recipe: quarry_work_cycle_15min
    seed: '2018'
    source_paper: Fleury G., Mistrot P. (2006), Numerical assessment of 
      fore-and-aft suspension performance to reduce whole-body vibration of 
      wheel loader drivers, J. Sound Vib.
    synthesised: 'true'
    targets: '{"cycle_s": 90.0, "total_s": 900.0, "phases_s": {"loading": 20.0, "carrying":
      30.0, "emptying": 10.0, "returning": 30.0}, "low_band_hz": [0.0, 0.01], "pitch_band_hz":
      [1.5, 2.0], "x_main_peak_m_s2": -6.0}'
    topic: /floor/accel
    units: m/s^2; x fore-and-aft positive forward (deceleration negative), z 
      vertical positive up, gravity removed
  duration:
    nanoseconds: 899995000000
  files:
  - duration:
      nanoseconds: 899995000000
    message_count: 180000
    path: quarry_work_cycle_15min.mcap
    starting_time:
      nanoseconds_since_epoch: 1136073600000000000
  message_count: 180000
  relative_file_paths:
  - quarry_work_cycle_15min.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1136073600000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 180000
    topic_metadata:
      name: /floor/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/AccelStamped
      type_description_hash: 
        RIHS01_ef1df9eabae0a708cc049a061ebcddc4e2a5f745730100ba680e086a9698b165
  version: 9
