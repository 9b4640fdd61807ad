"""ROS 2 node of the bringup package: ``fara_run_watch``, the supervisor of a launched run."""
