# Parameters of fara_observer: the USOSMDO of eq 9 with the gains of Table 2
# (gamma = 2 sqrt(20)). Generated: python -m fara_bringup.param_docs --write-config
# Use: ros2 run fara_observer fara_observer --ros-args --params-file config/observer.yaml
/**:
  ros__parameters:
    # USOSMDO gain xi1 of eq 9 [(rad/s)^(1/2)/s] (in (0, 100])
    xi1: 3.0
    # USOSMDO gain xi2 of eq 9 [rad/s^3] (in (0, 100])
    xi2: 40.0
    # USOSMDO weight gamma of eq 9 (Table 2: 2 sqrt(20)) [(rad/s)^-1] (in (0, 100])
    gamma: 8.94427190999916
    # joint names, in model order (joint i of the model is joints[i]); joint_states may list them in any order, with extra joints (3 values)
    joints: [joint1, joint2, joint3]
    # nominal sample period: a longer interval is integrated in sub-steps no longer than this (>= 0.1 ms: each sub-step costs a full observer update) [s] (in [0.0001, 1])
    period_s: 0.001
    # a sample interval longer than this re-initialises the observer (WARN, counted; beyond ~0.25 s the interpolated state is no better than starting over) [s] (in [0, 10])
    max_gap_s: 0.25
    # most sub-steps per sample: an interval needing more re-initialises the observer (WARN, counted), so one sample never costs more than this many observer updates (in [1, 10000])
    max_substeps: 1000
    # bound on the magnitude of psi_hat per joint: an estimate beyond it (or non-finite) is never published, the observer re-initialises (ERROR, counted) [N m] (in [1, 1000000])
    max_estimate_nm: 1000.0
    # a state this far behind the last one taken (replayed bag, restarted plant) re-initialises the node (the observer its estimate, the controller its time origin); one less far back is ignored (counted) [s] (in (0, 3600])
    stamp_reset_s: 0.1
    # a state this far ahead of the last one is dropped (WARN, counted: one bad stamp must not re-initialise the node); 3 consecutive states on the new timeline confirm it and re-initialise the node (>= 0.5 s: above any sample period) [s] (in [0.5, 3600])
    max_stamp_jump_s: 1.0
