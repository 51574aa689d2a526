rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    command: seat-twin bag make bucket_loading_10cycles
    cycle_length_s: '[21.901566550283317, 20.019027641273325, 19.766996756621623,
      20.210305235512177, 21.097105763413424, 21.844524495699712, 21.746772328232836,
      20.519370284558565, 20.068148052895413, 19.90309054235442]'
    cycle_start_s: '[1.0, 22.901566550283317, 42.920594191556646, 62.68759094817827,
      82.89789618369045, 103.99500194710387, 125.83952644280359, 147.5862987710364,
      168.10566905559497, 188.1738171084904]'
    description: '10 bucket-loading cycles at a heap: approach, bucket into the heap
      (main deceleration), secondary peaks, backing out, braking'
    frame_id: floor
    fs_hz: '250.0'
    generator: seat_twin.bags.synth
    main_peak_design_m_s2: '[-6.03013280940518, -6.359942224848086, -5.886577177587544,
      -6.181938318603954, -5.669594769723252, -6.047515201550727, -6.374240978387476,
      -6.125168867539835, -6.034317852317542, -6.37316235024091]'
    main_peak_time_s: '[7.62229980164396, 29.55818765051571, 49.609178364067, 69.35337852048774,
      89.54799172061112, 110.64615871674957, 132.52159023251536, 154.20732979347457,
      174.77751386137197, 194.79584400317123]'
    msgtype: geometry_msgs/msg/AccelStamped
    not_measured: synthesised from the paper's published statistics; not field 
      data
    paper_section: 2.3, Fig. 6
    quantum_m_s2: '1.52587890625e-05'
    recipe: bucket_loading_10cycles
    seed: '2016'
    source_paper: Fleury G., Mistrot P. (2006), Numerical assessment of 
      fore-and-aft suspension performance to reduce whole-body vibration of 
      wheel loader drivers, J. Sound Vib.
    synthesised: 'true'
    targets: '{"x_main_peak_m_s2": -6.0, "x_main_peak_min_duration_s": 1.0, "cycles":
      10}'
    topic: /floor/accel
    units: m/s^2; x fore-and-aft positive forward (deceleration negative), z 
      vertical positive up, gravity removed
    z_channel: 'assumption, not from the paper: 3.2 Hz vertical jolt at each impact'
  duration:
    nanoseconds: 209072000000
  files:
  - duration:
      nanoseconds: 209072000000
    message_count: 52269
    path: bucket_loading_10cycles.mcap
    starting_time:
      nanoseconds_since_epoch: 1136073600000000000
  message_count: 52269
  relative_file_paths:
  - bucket_loading_10cycles.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1136073600000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 52269
    topic_metadata:
      name: /floor/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/AccelStamped
      type_description_hash: 
        RIHS01_ef1df9eabae0a708cc049a061ebcddc4e2a5f745730100ba680e086a9698b165
  version: 9
