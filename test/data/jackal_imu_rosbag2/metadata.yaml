rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 11980000000
  files:
  - duration:
      nanoseconds: 11980000000
    message_count: 600
    path: jackal_imu_rosbag2.db3
    starting_time:
      nanoseconds_since_epoch: 47580000000
  message_count: 600
  relative_file_paths:
  - jackal_imu_rosbag2.db3
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 47580000000
  storage_identifier: sqlite3
  topics_with_message_count:
  - message_count: 600
    topic_metadata:
      name: /imu/data
      offered_qos_profiles: ''
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  version: 8
