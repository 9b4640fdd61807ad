"""The ROS 2 node ``fara_recorder``."""
