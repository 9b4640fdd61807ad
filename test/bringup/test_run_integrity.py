"""``fara run`` does not report success with a bag that is not one run of one system."""

from __future__ import annotations

from pathlib import Path

from bag_support import Ros
import pytest

from fara_bringup.bringup import RunError, RunRequest, run

pytestmark = pytest.mark.ros


def test_a_second_joint_states_publisher_fails_the_run(ros: Ros, tmp_path: Path) -> None:
    """An outside node offers /joint_states on the run's domain (a second plant): the recorder
    sees two publishers, and the run fails (or is refused) naming the topic."""
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    intruder = ros.add(Node('second_plant', context=ros.context))
    intruder.create_publisher(JointState, '/joint_states', 10)
    ros.spin_in_thread()
    with pytest.raises(RunError, match='/joint_states'):
        run(RunRequest('proposed', 'lockstep', 0.3, tmp_path / 'bag', domain_id=ros.domain_id))
