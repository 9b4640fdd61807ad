"""ROS 2 nodes of the bringup package (``fara_recorder``)."""
