# Parameters of fara_controller. The gains of each law:
#   proposed.*: Table 2 (epsilon is our singularity guard)
#   smc.*: the paper gives none, see docs/paper.md "Baseline gains"
#   nftsmc.*: the paper gives none, see docs/paper.md "Baseline gains"
#   ctc.*: not in the paper: the computed-torque PD baseline (laws/ctc.py)
# Generated: python -m fara_bringup.param_docs --write-config
# Use: ros2 run fara_controller fara_controller --ros-args --params-file config/controller.yaml
/**:
  ros__parameters:
    # control law in use; may be changed at run time (one of: proposed, smc, nftsmc, ctc)
    controller: proposed
    # saturation of the torque command per joint [N m] (3 values, each in (0, 10000])
    torque_limits_nm: [300.0, 300.0, 150.0]
    # add the observer's psi_hat (tau_ob of eq 17) for laws that use it; false only for ablation studies
    use_observer: true
    # reference of eq 28: A in q_d = A (cos(w t) - 1) [rad] (3 values, each in [-3.141592653589793, 3.141592653589793])
    reference_amplitude_rad: [0.5, 0.3, 0.2]
    # reference of eq 28: w in q_d = A (cos(w t) - 1) [rad/s] (3 values, each in [0, 1000])
    reference_omega_rad_s: [0.5, 1.0, 1.0]
    # publish commands; false: standby (steps on every state, so a switch is bumpless, publishes nothing). At most one controller on a command topic stays active: one that sees a newer active one goes standby (in realtime once the new one has published)
    active: true
    # joint names, in model order (joint i of the model is joints[i]); joint_states may list them in any order, with extra joints; commands are sent in this order (3 values)
    joints: [joint1, joint2, joint3]
    # which estimate a state is controlled with: exact = only the estimate of the same stamp (lockstep, bit-exact with the offline loop); newest = act on every state at once with the newest estimate not newer than it (realtime); auto = exact with use_sim_time, else newest (one of: auto, exact, newest)
    pairing: auto
    # newest pairing: an estimate older than this (or none) is not used, the observer term is dropped for that step (WARN, counted) [s] (in [0, 3600])
    max_estimate_age_s: 0.01
    # a state this far behind the last one taken (replayed bag, restarted plant) re-initialises the node (the observer its estimate, the controller its time origin); one less far back is ignored (counted) [s] (in (0, 3600])
    stamp_reset_s: 0.1
    # a state this far ahead of the last one is dropped (WARN, counted: one bad stamp must not re-initialise the node); 3 consecutive states on the new timeline confirm it and re-initialise the node (>= 0.5 s: above any sample period) [s] (in [0.5, 3600])
    max_stamp_jump_s: 1.0
    proposed:
      # FxSTSS gain psi1 of eq 13 [rad^(1-mu1)/s] (in (0, 10000])
      psi1: 0.2
      # FxSTSS gain kappa1 of eq 13 [rad^(1-rho1)/s] (in (0, 10000])
      kappa1: 3.0
      # FxSTSS exponent mu1 of eq 13 (in (1, 3])
      mu1: 1.4
      # FxSTSS exponent rho1 of eq 13 (in (0.5, 1))
      rho1: 0.6
      # FxPRRL gain psi2 of eq 17 [rad^(rho2-1)] (in (0, 10000])
      psi2: 10.0
      # FxPRRL gain kappa2 of eq 17 [rad^(1-rho2)/s^2] (in (0, 10000])
      kappa2: 40.0
      # FxPRRL exponent rho2 of eq 17 (in (0, 1))
      rho2: 0.6
      # singularity guard of tau_eq: |Y| is replaced by max(|Y|, epsilon) [rad/s] (in [1e-09, 1])
      epsilon: 0.0002
    smc:
      # SMC surface slope psi3 of eq 29 [1/s] (in (0, 10000])
      psi3: 10.0
      # SMC proportional reaching gain kappa3 of eq 29 [1/s] (in (0, 10000])
      kappa3: 10.0
      # SMC switching gain kappa4 of eq 29 (same as nftsmc.kappa6) [rad/s^2] (in (0, 10000])
      kappa4: 10.0
    nftsmc:
      # NFTSMC surface gain psi4 (1/psi4 enters the command) [s^(q/p) rad^(1-q/p)] (in [1e-06, 10000])
      psi4: 0.1
      # NFTSMC proportional reaching gain kappa5 [1/s^2] (in (0, 10000])
      kappa5: 10.0
      # NFTSMC switching gain kappa6 (same as smc.kappa4) [rad/s^2] (in (0, 10000])
      kappa6: 10.0
      # NFTSMC exponent numerator q (odd, 1 < q/p < 2) (in [1, 99])
      q: 5
      # NFTSMC exponent denominator p (odd, 1 < q/p < 2) (in [1, 99])
      p: 3
    ctc:
      # CTC position gain kp [1/s^2] (in (0, 1000000])
      kp: 900.0
      # CTC velocity gain kd [1/s] (in (0, 10000])
      kd: 60.0
