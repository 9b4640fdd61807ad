# Parameters of fara_plant (fara_sim): Section 4.1 of the paper; the initial state is
# our choice (the paper gives none). Generated: python -m fara_bringup.param_docs --write-config
# Use: ros2 run fara_sim fara_plant --ros-args --params-file config/plant.yaml
/**:
  ros__parameters:
    # initial joint positions (the reference starts at 0) [rad] (3 values, each in [-3.141592653589793, 3.141592653589793])
    q0_rad: [0.1, 0.1, 0.1]
    # initial joint velocities [rad/s] (3 values, each in [-10, 10])
    qd0_rad_s: [0.0, 0.0, 0.0]
    # control period: plant step, zero-order-hold interval, 1/publish rate [s] (in [1e-05, 0.1])
    dt_s: 0.001
    # RK4 sub-steps per control period (in [1, 1000])
    substeps: 1
    # Coulomb friction level f_c of Section 4.1 [N m] (3 values, each in [0, 100])
    coulomb_nm: [0.1, 0.1, 0.1]
    # viscous friction coefficient f_v of Section 4.1 [N m s/rad] (3 values, each in [0, 1000])
    viscous_nms: [2.0, 2.0, 2.0]
    # external disturbance amplitude a in a sin(w t), Section 4.1 [N m] (3 values, each in [-100, 100])
    disturbance_amplitude_nm: [4.0, 5.0, 6.0]
    # external disturbance frequency w in a sin(w t) [rad/s] (in [0, 1000])
    disturbance_omega_rad_s: 1.0
    # relative mass/inertia error of each true link against the nominal model (3 values, each in [-0.99, 10])
    mass_error: [0.0, 0.0, 0.0]
    # actuator torque limit per joint [N m] (3 values, each in (0, 10000])
    torque_limits_nm: [300.0, 300.0, 150.0]
    # position encoder resolution in bits per revolution (0 or 8 to 32), velocity by backward difference; 0 = ideal sensing (the paper) (in [0, 32])
    encoder_bits: 0
    # lockstep: step k -> k+1 once the command for step k arrived, publishes /clock; realtime: wall-clock fixed rate with zero-order hold on the latest command (one of: lockstep, realtime)
    mode: lockstep
    # time without a valid command after which the plant reports a timeout (lockstep: wall time, then it re-publishes the current state; realtime: its own time, steps of dt_s, then it applies the safe torque) [s] (in [0.001, 3600])
    command_timeout_s: 0.1
    # publish the ground-truth lumped uncertainty on /disturbance_truth
    publish_truth: true
    # publish step 0 (realtime: start the loop) only once the joint_states publisher has matched at least this many subscribers, and every subscriber the graph shows (fara run sets it to the number of its nodes that subscribe) (in [0, 1000])
    min_subscribers: 0
    # the node names (in the plant's namespace) whose commands the lockstep plant follows (fara_* stands for every fara_<law> node); a command while any other publisher is matched on the command topic is dropped (counted, ERROR). fara run gives its own controller nodes (1 to 64 values)
    command_sources: [fara_controller, 'fara_*']
    # publish step 0 (realtime: start the loop) only once a node of this name subscribes joint_states (fara run's gate node, which subscribes once the run's recorder, observer and controller are connected, each checked by name: outside viewers cannot stand in for them); '' = no such condition
    gate_node: ''
    # lockstep: stop stepping once the simulated time reaches this (0: run until shut down); the last state stays published [s] (in [0, 1000000000])
    stop_after_s: 0.0
    # lockstep: /clock is published with the first state of every window of this many simulated seconds (0.01 = 100 Hz; dt_s or less = with every state), as gazebo_ros publishes /clock at a set rate rather than every step: the observer and controller read their clock only for /diagnostics stamps, a recorder only with log_time = clock (fara run then sets dt_s), and each /clock message costs each of them a callback [s] (in [1e-06, 10])
    clock_period_s: 0.01
    # joint damping D of the safe torque G_c(q) - D qd applied after a timeout [N m s/rad] (3 values, each in [0, 1000])
    safe_damping_nms: [5.0, 5.0, 5.0]
    # realtime: what paces the steps: 'thread', a loop thread of its own against absolute deadlines (SCHED_FIFO with realtime_priority; a plant process of its own); 'executor', a steady timer on the node's executor, so that in one process the observer's and controller's answers to a state run before the next step (fara run sets it in one process: bench/realtime_pacing.py) (one of: thread, executor)
    pacing: thread
    # realtime: SCHED_FIFO priority of the loop thread (1-99, as ros2_control's controller manager runs its loop); 0 = the normal scheduler; give the observer and controller the same, or they fall behind a punctual plant; without the permission (CAP_SYS_NICE or an rtprio limit) the loop warns and runs on the normal scheduler; pacing executor: not applied (in [0, 99])
    realtime_priority: 0
