rosbag2_bagfile_information:
  version: 4
  storage_identifier: sqlite3
  relative_file_paths:
    - zfile_0.db3.zstd
  duration:
    nanoseconds: 2000000000
  starting_time:
    nanoseconds_since_epoch: 100000000000
  message_count: 32
  topics_with_message_count: []
  compression_format: "zstd"
  compression_mode: "file"
