# Parameters of fara_recorder: records the suite's topics (docs/interfaces.md) into a rosbag2 bag
# with MCAP storage. All parameters are read-only (they fix the bag at start-up).
# Generated: python -m fara_bringup.param_docs --write-config
# Use: ros2 run fara_recorder fara_recorder --ros-args --params-file config/recorder.yaml \
#        -p bag_path:=runs/proposed
/**:
  ros__parameters:
    # output bag directory (rosbag2, MCAP storage); required, must not exist yet
    bag_path: ''
    # topics to record: the suite's (types of docs/interfaces.md) or NAME:pkg/msg/Type (1 to 64 values)
    topics: ['/joint_states', '/effort_controller/commands', '/disturbance_estimate', '/disturbance_truth', '/reference', '/diagnostics', '/robot_description', '/clock']
    # log time of each message: receive = system clock when the recorder takes it; clock = node clock in the callback (sim time with use_sim_time: it moves with /clock, every clock_period_s of the plant; fara run sets that to dt_s then) (one of: receive, clock)
    log_time: receive
    # MCAP chunk compression (one of: none, zstd)
    compression: none
    # history depth of each subscription: messages held while the writer catches up (0 = keep all) (in [0, 1000000])
    queue_depth: 10000
    # the open MCAP chunk is written out at least this often, bounding what a killed recorder loses (0: only when it reaches 1 MiB) [s] (in [0, 3600])
    flush_period_s: 1.0
    # subscribe /joint_states only once every other recorded topic of the suite has had a matched publisher for 0.5 s (fara run sets it in lockstep: the plant's step 0 waits for this subscription, so no topic loses its start; the wait is for the publishers' own discovery of the recorder)
    joint_states_last: false
