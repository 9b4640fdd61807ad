"""ROS 2 side of what every fara node needs: parameter binding, messages, QoS, executor."""
