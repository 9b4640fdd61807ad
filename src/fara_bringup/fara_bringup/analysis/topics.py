"""The suite's recorded topics and their types (docs/interfaces.md), and the keys the recorder
writes into a bag's ``metadata.yaml`` custom data. No NumPy, no ROS: the recorder imports it."""

from __future__ import annotations

TOPIC_TYPES: dict[str, str] = {
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/effort_controller/commands': 'std_msgs/msg/Float64MultiArray',
    '/disturbance_estimate': 'sensor_msgs/msg/JointState',
    '/disturbance_truth': 'sensor_msgs/msg/JointState',
    '/reference': 'sensor_msgs/msg/JointState',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    '/robot_description': 'std_msgs/msg/String',
    '/clock': 'rosgraph_msgs/msg/Clock',
}
"""The suite's topics and their types (docs/interfaces.md), in the contract's order."""

JOINT_STATE_TOPICS = ('/joint_states', '/reference', '/disturbance_estimate', '/disturbance_truth')
COMMAND_TOPIC = '/effort_controller/commands'
PER_NODE_TOPICS = frozenset({'/diagnostics', COMMAND_TOPIC, '/reference'})
"""Topics several nodes may publish, each at most once: ``/diagnostics`` (one status per node)
and the controller's topics (standby controller nodes of other laws, fara_smc beside
fara_proposed, publish nothing but hold publishers)."""
SINGLE_PUBLISHER_TOPICS = frozenset(TOPIC_TYPES) - PER_NODE_TOPICS
"""Topics the contract gives exactly one publisher (the plant's and the observer's)."""

HEADER_STAMPED_TYPES = frozenset({
    'sensor_msgs/msg/JointState', 'diagnostic_msgs/msg/DiagnosticArray',
    'rosgraph_msgs/msg/Clock'})
"""Types whose CDR starts with a builtin_interfaces/Time (header.stamp, or Clock's clock) right
after the 4-byte encapsulation header: sec int32 at byte 4, nanosec uint32 at byte 8."""

LOG_TIME_KEY = 'fara.log_time'
"""``custom_data`` key of ``metadata.yaml`` with the recorder's log-time source."""
BACKWARDS_KEY = 'fara.stamps_backwards'
"""``custom_data`` key: JSON ``{topic: n}``, messages whose header stamp was below the previous
one of their topic as the recorder wrote them (JointState topics and /clock)."""
PUBLISHERS_KEY = 'fara.publishers'
"""``custom_data`` key: JSON ``{topic: [{"node": "/ns/name", "gid": "hex"}, ...]}``, every
distinct publisher the recorder saw on the ROS graph for each recorded topic during the run."""
