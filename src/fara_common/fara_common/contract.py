"""The suite's contract, written once: topics, node names, modes, bag metadata keys.

Every node, the recorder, ``fara run``, the bag analysis, the launch file and the tests take
their names from here; docs/interfaces.md describes the same contract in prose. No ROS import
(the analysis runs without ROS); :mod:`fara_common.ros.qos` turns each topic's QoS role into an
rclpy profile.

Topics
    Each :class:`Topic` has its absolute name (as a bag records it), its message type and its
    QoS role. The nodes create their endpoints with :attr:`Topic.node_name`, the name relative
    to the node's namespace (``joint_states``), so that ``--ros-args -r`` remaps and namespaces
    work as in any ROS 2 package; ``/diagnostics`` and ``/clock`` are global by convention.

Nodes
    The default node names. The controller runs either as ``fara_controller`` (its law set by
    the ``controller`` parameter) or as one node per law, ``fara_<law>``
    (:func:`law_node_name`; the laws are ``fara_controller.laws.LAWS``, this package does not
    list them); :func:`is_controller_node` is the test the plant, the controllers' activation
    and the bag integrity checks apply to a publisher on the command topic.
    :data:`UNKNOWN_NODE` is what the ROS graph names the node of an endpoint whose node it has
    not discovered yet.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

MODES: tuple[str, str] = ('lockstep', 'realtime')
"""Plant modes: ``lockstep`` (the plant steps once per command and publishes /clock: a run is
deterministic) and ``realtime`` (1/dt_s against the wall clock)."""
LOCKSTEP, REALTIME = MODES

# --- QoS roles ---------------------------------------------------------------------------
STATE = 'state'
"""Reliable, a deep publisher history (a recorder may fall behind and catch up)."""
LATCHED = 'latched'
"""Reliable, transient local, depth 1 (``/robot_description``)."""
CLOCK_ROLE = 'clock'
"""``/clock``: reliable publisher, read best effort by rclpy's time source."""
STATUS = 'status'
"""``/diagnostics``: reliable, depth 10."""

PUBLISHER_DEPTH = 5000
"""History of every data publisher (:data:`STATE`, :data:`CLOCK_ROLE`): a reliable KEEP_LAST
writer drops its oldest sample when its history is full, acknowledged or not, so a recorder
process descheduled for 0.6 s on a loaded machine lost ~640 lockstep states with depth 10. 5000
samples are 5 s at 1 kHz (less in a fast lockstep run), a few MB per topic."""
STATUS_DEPTH = 10
"""History of /diagnostics (10 Hz) at either end, as diagnostic_updater uses it."""
DEPTHS = {STATE: PUBLISHER_DEPTH, CLOCK_ROLE: PUBLISHER_DEPTH, LATCHED: 1, STATUS: STATUS_DEPTH}
"""Publisher history depth of each QoS role."""


# --- nodes --------------------------------------------------------------------------------
PLANT_NODE = 'fara_plant'
OBSERVER_NODE = 'fara_observer'
CONTROLLER_NODE = 'fara_controller'
RECORDER_NODE = 'fara_recorder'
GATE_NODE = 'fara_run_gate'
"""``fara run``'s own node: it subscribes /joint_states once this run's recorder, observer and
controller are connected; the lockstep plant publishes step 0 only once it has (the plant's
``gate_node``)."""
MONITOR_NODE = 'fara_run_monitor'
"""``fara run``'s node that watches the graph and the run (its gate in ``--processes`` runs)."""
RUN_WATCH_NODE = 'fara_run_watch'
"""The launch file's counterpart of :data:`MONITOR_NODE`."""
UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'
"""The node name the ROS graph gives an endpoint whose node it has not discovered yet."""


@dataclass(frozen=True)
class Topic:
    """One topic of the contract."""

    name: str
    """Absolute name, as recorded in a bag."""
    type: str
    """Message type, ``pkg/msg/Type``."""
    qos: str
    """QoS role: :data:`STATE`, :data:`LATCHED`, :data:`CLOCK_ROLE` or :data:`STATUS`."""
    content: str
    """What the message carries, with units (docs/interfaces.md says more)."""
    global_name: bool = False
    """True for names that stay absolute under a node namespace (/diagnostics, /clock)."""
    publisher: str = ''
    """The node that publishes it (:data:`CONTROLLER_NODE`: the run's controller nodes, the
    standby ones included; '' for /diagnostics, which every node publishes)."""
    readers: tuple[str, ...] = ()
    """The nodes of the loop that subscribe it (a recorder comes on top)."""

    @property
    def node_name(self) -> str:
        """The name a node creates its endpoint with: relative (namespaced, remappable), or
        absolute for a global topic."""
        return self.name if self.global_name else self.name.lstrip('/')


JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
JOINT_STATES = Topic('/joint_states', JOINT_STATE_TYPE, STATE,
                     'measured q (rad), qd (rad/s), effort = torque applied over the last '
                     'period (N m); stamp t_k', publisher=PLANT_NODE,
                     readers=(OBSERVER_NODE, CONTROLLER_NODE))
COMMANDS = Topic('/effort_controller/commands', 'std_msgs/msg/Float64MultiArray', STATE,
                 'torque command per joint (N m), ros2_control JointGroupEffortController '
                 'layout', publisher=CONTROLLER_NODE, readers=(PLANT_NODE,))
ESTIMATE = Topic('/disturbance_estimate', JOINT_STATE_TYPE, STATE,
                 'position = q_k (rad), velocity = y2_hat (rad/s), effort = psi_hat (N m); '
                 'stamp t_k', publisher=OBSERVER_NODE, readers=(CONTROLLER_NODE,))
TRUTH = Topic('/disturbance_truth', JOINT_STATE_TYPE, STATE,
              'true q (rad), qd (rad/s), effort = true lumped uncertainty psi (N m); stamp t_k',
              publisher=PLANT_NODE)
REFERENCE = Topic('/reference', JOINT_STATE_TYPE, STATE,
                  'q_d (rad), qd_d (rad/s), effort = the torque command for state k (N m); '
                  'stamp t_k', publisher=CONTROLLER_NODE)
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', STATUS,
                    'one status per node at 10 Hz', global_name=True)
ROBOT_DESCRIPTION = Topic('/robot_description', 'std_msgs/msg/String', LATCHED,
                          'the URDF, once, transient local', publisher=PLANT_NODE)
CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock', CLOCK_ROLE,
              'lockstep: simulated time, every clock_period_s', global_name=True,
              publisher=PLANT_NODE)

RECORDED: tuple[Topic, ...] = (JOINT_STATES, COMMANDS, ESTIMATE, TRUTH, REFERENCE,
                               DIAGNOSTICS, ROBOT_DESCRIPTION, CLOCK)
"""The topics a recorder records by default, in the contract's order."""
TOPIC_TYPES: dict[str, str] = {t.name: t.type for t in RECORDED}
"""``{absolute name: type}`` of :data:`RECORDED`."""
BY_NAME: dict[str, Topic] = {t.name: t for t in RECORDED}

REFERENCE_ORIGIN = Topic(
    '/fara/reference_origin', 'std_msgs/msg/Header', LATCHED,
    "the active controller's reference time origin t_0 (stamp) and its full node name "
    '(frame_id); transient local: a controller that becomes active takes it, so that a law '
    'switch does not jump the reference')
PLANT_STATUS = Topic(
    '/fara/plant_status', 'std_msgs/msg/Int64MultiArray', STATUS,
    "the plant's counters at 10 Hz, one value per name of PLANT_STATUS_FIELDS, in that order, "
    'each dimension labelled with its name')
PLANT_STATUS_FIELDS: tuple[str, ...] = (
    'steps', 'foreign_command_publishers', 'contested_commands', 'rejected_commands',
    'non_finite_states', 'timeouts')
"""The values of :data:`PLANT_STATUS`: steps taken, publishers ever matched on the command topic
that were not followed controllers, commands dropped while the topic was contested, invalid
commands, refused steps, command timeouts."""
INPUT_PUBLISHERS = Topic(
    '/fara/input_publishers', 'std_msgs/msg/String', LATCHED,
    "an observer's or controller's inputs that matched more publishers in all than the run has "
    '(JSON: {"node": its full name, "extra": {topic: the publishers the graph named, "N '
    'unnamed"}}), sent when that changes; transient local: fara run --processes and '
    'fara_run_watch fail the run on it')
INTERNAL: tuple[Topic, ...] = (REFERENCE_ORIGIN, PLANT_STATUS, INPUT_PUBLISHERS)
"""Typed topics the suite's nodes exchange besides the loop's (not recorded): what
``/diagnostics``, which is for people, must not carry as data."""

TF = Topic('/tf', 'tf2_msgs/msg/TFMessage', STATE, 'link transforms every 10 ms of state')
TF_STATIC = Topic('/tf_static', 'tf2_msgs/msg/TFMessage', LATCHED, 'the fixed joints, once')
TRACKING_ERROR = Topic('/tracking_error', JOINT_STATE_TYPE, STATE,
                       'e = q - q_d (rad), qd - qd_d (rad/s), effort = tau (N m); stamp t_k')
DERIVED: tuple[Topic, ...] = (TF, TF_STATIC, TRACKING_ERROR)
DERIVED_BY_NAME: dict[str, Topic] = {t.name: t for t in DERIVED}
"""Topics a recorder derives from what it recorded (for viewers), not published by a node."""

JOINT_STATE_TOPICS: tuple[str, ...] = tuple(
    t.name for t in RECORDED if t.type == JOINT_STATE_TYPE)
"""The stamped ``JointState`` topics (one message per state k, stamp t_k)."""
LOOP_TOPICS: tuple[str, ...] = (JOINT_STATES.name, COMMANDS.name, ESTIMATE.name, CLOCK.name)
"""Topics a second plant, observer or controller would publish into a run."""
PER_NODE_TOPICS: frozenset[str] = frozenset({DIAGNOSTICS.name, COMMANDS.name, REFERENCE.name})
"""Topics several nodes may publish, each at most once: /diagnostics (one status per node) and
the controller's topics (a law switch: the per-law controller nodes take turns)."""
SINGLE_PUBLISHER_TOPICS: frozenset[str] = frozenset(TOPIC_TYPES) - PER_NODE_TOPICS
"""Topics the contract gives exactly one publisher (the plant's and the observer's)."""
HEADER_STAMPED_TYPES: frozenset[str] = frozenset({
    JOINT_STATE_TYPE, DIAGNOSTICS.type, CLOCK.type})
"""Types whose CDR starts with a ``builtin_interfaces/Time`` (header.stamp, or Clock's clock)
right after the 4-byte encapsulation header."""

SUITE_NODES: frozenset[str] = frozenset({
    PLANT_NODE, OBSERVER_NODE, RECORDER_NODE, GATE_NODE, MONITOR_NODE, RUN_WATCH_NODE})
"""The suite's nodes that are not controllers (no law may be named after one)."""
LAW_NODE_PREFIX = 'fara_'


def law_node_name(law: str) -> str:
    """The node of one law's controller, ``fara_<law>`` (``ros2 run fara_controller <law>``)."""
    return LAW_NODE_PREFIX + law


ANY_LAW_NODE = law_node_name('*')
"""A ``command_sources`` entry that follows every ``fara_<law>`` node (any law: a plug-in's
too), whichever laws are installed, but none of :data:`SUITE_NODES`."""
CONTROLLER_NODES: tuple[str, ...] = (CONTROLLER_NODE, ANY_LAW_NODE)
"""Every name a fara controller node has by default: ``fara_controller`` and any
``fara_<law>``."""


def split_name(full: str) -> tuple[str, str]:
    """``'/ns/name'`` -> (``'/ns'``, ``'name'``); the root namespace is ``'/'``."""
    ns, _, base = full.rpartition('/')
    return ns or '/', base


def is_controller_node(full: str, namespace: str = '/',
                       names: Iterable[str] = CONTROLLER_NODES) -> bool:
    """True if ``full`` (``'/ns/name'``, as the graph names a node) is a fara controller of
    ``namespace``: one of ``names`` in that namespace (a ``fara_controller`` of another
    namespace is another system's). :data:`ANY_LAW_NODE` among ``names`` stands for every
    ``fara_<identifier>`` that is not one of :data:`SUITE_NODES`."""
    ns, base = split_name(full)
    if ns != (namespace.rstrip('/') or '/'):
        return False
    names = set(names)
    if base in names:
        return True
    law = base.removeprefix(LAW_NODE_PREFIX)
    return (ANY_LAW_NODE in names and law != base and law.isidentifier()
            and base not in SUITE_NODES)


def known(name: str) -> bool:
    """False while the graph has not discovered the node of an endpoint."""
    return bool(name) and UNKNOWN_NODE not in name


# --- bag metadata (custom data of metadata.yaml) -------------------------------------------
LOG_TIME_KEY = 'fara.log_time'
"""The recorder's log-time source: ``receive`` or ``clock``."""
RECORDER_KEY = 'fara.recorder'
"""The node that recorded the bag."""
BACKWARDS_KEY = 'fara.stamps_backwards'
"""JSON ``{topic: n}``: messages whose header stamp was below the previous one of their topic
as the recorder wrote them (JointState topics and /clock)."""
PUBLISHERS_KEY = 'fara.publishers'
"""JSON ``{topic: [{"node": "/ns/name", "gid": "hex"}, ...]}``: every distinct publisher the
recorder's subscriptions matched during the run, named as the ROS graph named it."""
MATCHED_KEY = 'fara.matched_publishers'
"""JSON ``{topic: n}``: publishers each subscription matched in all (its matched-event
``total_count``), however short-lived: more than :data:`PUBLISHERS_KEY` lists means a
publisher came and went before the graph could name it."""
LOST_KEY = 'fara.lost_messages'
"""JSON ``{topic: n}``: samples the middleware reported lost to the recorder's subscriptions."""
