"""The typed topics between the nodes: write-then-read round trips, and what is not theirs is
ignored; no node and no part of fara run subscribes to /diagnostics for data."""

from __future__ import annotations

from pathlib import Path
import re

from std_msgs.msg import Header, Int64MultiArray, MultiArrayDimension, String

from fara_common.contract import PLANT_STATUS_FIELDS
from fara_common.ros.typed import (
    input_publishers,
    input_publishers_values,
    origin_ns,
    plant_status,
    plant_status_values,
    reference_origin,
)

ROOT = Path(__file__).resolve().parents[2]


def test_the_plant_status_round_trips_and_a_foreign_array_is_ignored() -> None:
    values = {name: 10 * i + 3 for i, name in enumerate(PLANT_STATUS_FIELDS)}
    msg = plant_status(values)
    assert [d.label for d in msg.layout.dim] == list(PLANT_STATUS_FIELDS)
    assert plant_status_values(msg) == values
    other = Int64MultiArray(data=[1, 2, 3])  # someone else's array on the topic
    assert plant_status_values(other) is None
    reordered = plant_status(values)
    reordered.layout.dim = [MultiArrayDimension(label=n, size=1, stride=1)
                            for n in reversed(PLANT_STATUS_FIELDS)]
    assert plant_status_values(reordered) is None


def test_the_reference_origin_round_trips_to_the_nanosecond() -> None:
    for ns in (0, 1, 1_797_000_000_123_456_789):
        msg = reference_origin(ns, '/robot1/fara_smc')
        assert origin_ns(msg) == ns and msg.frame_id == '/robot1/fara_smc'
    bad = Header()
    bad.stamp.sec, bad.stamp.nanosec = -1, 0
    assert origin_ns(bad) is None


def test_the_input_publishers_round_trip_and_a_stranger_is_ignored() -> None:
    extra = {'/arm/joint_states': '/stray_joint_states, 1 unnamed'}
    assert input_publishers_values(input_publishers('/arm/fara_observer', extra)) == (
        '/arm/fara_observer', extra)
    assert input_publishers_values(input_publishers('/fara_smc', {})) == ('/fara_smc', {})
    for text in ('hello', '[1, 2]', '{"node": 3, "extra": {}}', '{"node": "/a"}',
                 '{"node": "/a", "extra": {"/t": 1}}'):
        assert input_publishers_values(String(data=text)) is None, text


def test_no_node_or_fara_run_subscribes_to_diagnostics_for_data() -> None:
    """/diagnostics is for people: only the recorder takes it (to record it)."""
    found = []
    for path in (ROOT / 'src').rglob('*.py'):
        text = path.read_text()
        if re.search(r'create_subscription\(\s*DiagnosticArray', text):
            found.append(path.relative_to(ROOT).as_posix())
    assert found == []
