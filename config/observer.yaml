# Parameters of fara_observer: the USOSMDO of eq 9 with the gains of Table 2
# (gamma = 2 sqrt(20)). Generated: python -m fara_bringup.param_docs --write-config
# Use: ros2 run fara_observer fara_observer --ros-args --params-file config/observer.yaml
/**:
  ros__parameters:
    # USOSMDO gain xi1 of eq 9 (> 0) [(rad/s)^(1/2)/s]
    xi1: 3.0
    # USOSMDO gain xi2 of eq 9 (> 0) [rad/s^3]
    xi2: 40.0
    # USOSMDO weight gamma of eq 9 (> 0; Table 2: 2 sqrt(20)) [(rad/s)^-1]
    gamma: 8.94427190999916
