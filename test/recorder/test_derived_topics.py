"""The recorder's derived topics: every /reference gets its /tracking_error whatever the batch
boundaries, no /tf twice, and what can never pair up is let go."""

from __future__ import annotations

from collections import Counter

from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from fara_common.ros import messages as m
from fara_recorder.derived_topics import MAX_WAIT_NS, DerivedTopics

MS = 1_000_000


def js(k: int, base: float = 0.0) -> bytes:
    msg = JointState(name=['joint1', 'joint2', 'joint3'])
    m.set_stamp(msg.header.stamp, k * MS)
    msg.position, msg.velocity, msg.effort = [base + k * 1e-3, 0.0, 0.0], [0.0, k, 0.0], [0.0] * 3
    return serialize_message(msg)


def test_a_batch_boundary_between_a_state_and_its_reference_loses_nothing() -> None:
    """The controller publishes reference k after state k: a take() between them (every batch
    boundary can fall there) must keep the state for the reference (found as a flaky count
    in test_recorder: one /tracking_error short)."""
    d = DerivedTopics()
    out = []
    for k in range(3000):
        d.add('/joint_states', k, js(k))
        d.add('/disturbance_truth', k, js(k, 1.0))
        if k % 700 == 0:
            out += d.take()  # between state k and reference k
        d.add('/reference', k, js(k, 3.0))
        if k % 900 == 450:
            out += d.take()  # between reference k and state k+1
    out += d.take(final=True)
    counts = Counter(topic for topic, *_ in out)
    assert counts == {'/tracking_error': 3000, '/tf': 300, '/tf_static': 1}
    errors = sorted(stamp for topic, _, _, stamp in out if topic == '/tracking_error')
    assert errors == [k * MS for k in range(3000)]
    tf = [stamp for topic, _, _, stamp in out if topic == '/tf']
    assert len(set(tf)) == len(tf)


def test_states_whose_reference_never_comes_are_let_go() -> None:
    """Without any /reference (no controller) the states kept for a reference to come stay
    within MAX_WAIT_NS of the newest one: memory stays bounded."""
    d = DerivedTopics()
    n = 3 * MAX_WAIT_NS // MS
    for k in range(n):
        d.add('/joint_states', k, js(k))
        d.add('/disturbance_truth', k, js(k, 1.0))
        if k % 500 == 499:
            d.take()
            held = len(d._kept['/disturbance_truth'][0])
            assert held <= MAX_WAIT_NS // MS + 1
