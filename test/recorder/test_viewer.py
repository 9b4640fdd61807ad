"""A robot people can see: URDF visuals that leave the dynamics alone, /tf and /tracking_error
derived into the bag (decoded with mcap-ros2), and the Foxglove layout in config/."""

from __future__ import annotations

import json
from pathlib import Path
import re
from xml.etree import ElementTree

import numpy as np
import pytest

from bag_writer import joint_state_rows
from fara_common.cdr.reference import typestore
from fara_common.contract import TOPIC_TYPES
from fara_common.model.robot import RobotModel, urdf_text
from fara_recorder.derived_topics import DERIVED_TYPES, derived_messages
from fara_recorder.tf import LinkTransforms, register_tf2

ROOT = Path(__file__).resolve().parents[2]
LAYOUT = ROOT / 'config' / 'foxglove_layout.json'
TABLE1_LENGTHS_M = (0.15, 0.255, 0.41)
"""l1, l2, l3 of Table 1."""


# --- URDF ----------------------------------------------------------------------------------
def test_every_link_has_a_visual_sized_by_table1() -> None:
    root = ElementTree.fromstring(urdf_text())
    links = {link.get('name'): link for link in root.iter('link')}
    assert all(link.find('visual/geometry') is not None for link in links.values()), links
    plate = float(links['base_link'].find('visual/geometry/box').get('size').split()[2])
    column = float(links['link1'].find('visual/geometry/cylinder').get('length'))
    assert plate + column == pytest.approx(TABLE1_LENGTHS_M[0])
    for name, length in (('link2', TABLE1_LENGTHS_M[1]), ('link3', TABLE1_LENGTHS_M[2])):
        assert float(links[name].find('visual/geometry/cylinder').get('length')) == length


def test_visuals_leave_the_dynamics_bit_identical() -> None:
    """The model built from the URDF without its visuals has the same inertias, placements and
    mass matrix to the bit."""
    import pinocchio as pin

    stripped = re.sub(r'<visual>.*?</visual>', '', urdf_text(), flags=re.DOTALL)
    assert '<visual>' not in stripped and '<inertial>' in stripped
    full, bare = pin.buildModelFromXML(urdf_text()), pin.buildModelFromXML(stripped)
    for a, b in zip(full.inertias, bare.inertias, strict=True):
        np.testing.assert_array_equal(a.toDynamicParameters(), b.toDynamicParameters())
    for a, b in zip(full.jointPlacements, bare.jointPlacements, strict=True):
        np.testing.assert_array_equal(a.homogeneous, b.homogeneous)
    q = np.array([0.3, -0.2, 0.5])
    da, db = full.createData(), bare.createData()
    np.testing.assert_array_equal(pin.crba(full, da, q), pin.crba(bare, db, q))


# --- derived topics ------------------------------------------------------------------------
def test_tf_and_tracking_error_decode_with_mcap_ros2(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from fara_recorder.rosbag2_writer import Rosbag2Writer

    k = 250
    stamp = np.arange(k, dtype=np.int64) * 1_000_000
    t = stamp * 1e-9
    q = np.stack([0.5 * np.sin(t), 0.3 * np.cos(2 * t) - 0.3, -0.2 * t], axis=1)
    q_d = q + 1e-3 * np.arange(k)[:, None] * np.array([1.0, -2.0, 3.0])
    z = np.zeros_like(q)
    kept = {'/joint_states': (list(stamp + 5), list(map(bytes, joint_state_rows(stamp, q, z, z)))),
            '/reference': (list(stamp + 9), list(map(bytes, joint_state_rows(stamp, q_d, z, z))))}
    messages = list(derived_messages(kept))
    w = Rosbag2Writer(tmp_path / 'v')
    w.open()
    conns = {}
    for topic, log, data, publish in messages:
        if topic not in conns:
            conns[topic] = w.add_connection(topic, DERIVED_TYPES[topic], typestore=register_tf2())
        w.write(conns[topic], log, data, publish)
    w.close()
    got: dict[str, list] = {}
    with (tmp_path / 'v' / 'v.mcap').open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, msg in reader.iter_decoded_messages():
            assert schema.name == DERIVED_TYPES[channel.topic]
            got.setdefault(channel.topic, []).append((message.log_time, msg))
    assert {t: len(v) for t, v in got.items()} == {'/tf': 25, '/tf_static': 1,
                                                  '/tracking_error': k}
    kin = LinkTransforms()
    trans, quat = kin.compute(q[::10], kin.moving())
    for i, (log, msg) in enumerate(got['/tf']):
        assert log == stamp[10 * i] + 5
        for e, tr in enumerate(msg.transforms):
            assert tr.header.stamp.nanosec == stamp[10 * i]
            v = tr.transform
            assert [v.translation.x, v.translation.y, v.translation.z] == list(trans[i, e])
            assert [v.rotation.x, v.rotation.y, v.rotation.z, v.rotation.w] == list(quat[i, e])
    # chaining base -> tool gives the model's tool position
    tool = RobotModel().tool_position(q[0])
    msg, static = got['/tf'][0][1], got['/tf_static'][0][1]
    pos = np.zeros(3)
    rot = np.eye(3)
    for tr in (*msg.transforms, *static.transforms):
        v = tr.transform
        x, y, zq, wq = v.rotation.x, v.rotation.y, v.rotation.z, v.rotation.w
        r = np.array([[1 - 2 * (y * y + zq * zq), 2 * (x * y - zq * wq), 2 * (x * zq + y * wq)],
                      [2 * (x * y + zq * wq), 1 - 2 * (x * x + zq * zq), 2 * (y * zq - x * wq)],
                      [2 * (x * zq - y * wq), 2 * (y * zq + x * wq), 1 - 2 * (x * x + y * y)]])
        pos = pos + rot @ np.array([v.translation.x, v.translation.y, v.translation.z])
        rot = rot @ r
    np.testing.assert_allclose(pos, tool, atol=1e-12)
    e = np.array([m.position for _, m in got['/tracking_error']])
    np.testing.assert_array_equal(e, q - q_d)


# --- Foxglove layout -----------------------------------------------------------------------
def _panel_ids(node: object) -> list[str]:
    if isinstance(node, str):
        return [node]
    assert isinstance(node, dict) and node['direction'] in ('row', 'column')
    assert 0 < node['splitPercentage'] < 100
    return _panel_ids(node['first']) + _panel_ids(node['second'])


def _field_ok(msgtype: str, path: str) -> bool:
    """Does ``field[i]`` or ``a.b`` name a field of ``msgtype`` (rosbags' definition)?"""
    ts = typestore()
    for part in path.split('.'):
        name, _, index = part.partition('[')
        fields = dict(ts.get_msgdef(msgtype).fields)
        if name not in fields:
            return False
        kind, detail = fields[name]
        if index:
            if not index.rstrip(']').isdigit() or int(index.rstrip(']')) > 2:
                return False
            detail = detail[0]
            kind = detail[0]
            detail = detail[1]
        if kind.name == 'NAME':
            msgtype = detail
    return True


def test_the_foxglove_layout_shows_the_arm_and_the_figures() -> None:
    layout = json.loads(LAYOUT.read_text())
    assert set(layout) >= {'configById', 'layout', 'globalVariables', 'userNodes',
                           'playbackConfig'}
    ids = _panel_ids(layout['layout'])
    assert sorted(ids) == sorted(layout['configById'])  # every panel placed, none dangling
    assert all(re.fullmatch(r'[A-Za-z0-9]+![A-Za-z0-9_]+', i) for i in ids)
    arm = layout['configById']['3D!arm']
    urdf = [v for v in arm['layers'].values() if v['layerId'] == 'foxglove.Urdf']
    assert [(u['sourceType'], u['topic']) for u in urdf] == [('topic', '/robot_description')]
    assert arm['topics']['/tf']['visible'] and arm['followTf'] == 'base_link'
    types = {**TOPIC_TYPES, **DERIVED_TYPES}
    plotted: set[str] = set()
    for pid, cfg in layout['configById'].items():
        if not pid.startswith('Plot!'):
            continue
        assert cfg['paths'], pid
        for p in cfg['paths']:
            topic, _, field = p['value'].partition('.')
            assert topic in types, p['value']
            assert _field_ok(types[topic], field), p['value']
            assert p['timestampMethod'] in ('receiveTime', 'headerStamp')
            plotted.add(p['value'])
    # Figs 6-10 and Fig 4: q and q_d, e, tau, psi_hat against psi, every joint
    for j in range(3):
        for value in (f'/joint_states.position[{j}]', f'/reference.position[{j}]',
                      f'/tracking_error.position[{j}]', f'/effort_controller/commands.data[{j}]',
                      f'/disturbance_estimate.effort[{j}]', f'/disturbance_truth.effort[{j}]'):
            assert value in plotted, value


def test_the_registered_tfmessage_has_the_jazzy_type_hash() -> None:
    """The RIHS01 hash rosbags computes for the registered definition is the one a Jazzy
    ``ros2 topic info -v /tf`` reports (tf2_msgs is not installed here to ask rclpy)."""
    assert register_tf2().hash_rihs01('tf2_msgs/msg/TFMessage') == \
        'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'


def test_batches_give_what_one_pass_gives_in_bounded_memory() -> None:
    """The recorder derives once a second: a /reference whose state comes in the next batch
    waits for it; the batches together give exactly the one-pass result."""
    from fara_recorder.derived_topics import DerivedTopics

    k = 1000
    stamp = np.arange(k, dtype=np.int64) * 1_000_000
    q = np.stack([np.sin(stamp * 1e-9), np.cos(stamp * 1e-9), stamp * 1e-9], axis=1)
    z = np.zeros_like(q)
    js = list(map(bytes, joint_state_rows(stamp, q, z, z)))
    ref = list(map(bytes, joint_state_rows(stamp, q * 0.5, z, z + 2.0)))
    one = derived_messages({'/joint_states': (list(stamp), js), '/reference': (list(stamp), ref)})
    d = DerivedTopics()
    out = []
    for start in range(0, k, 137):  # the reference of a batch's last state arrives first
        for i in range(start, min(start + 137, k)):
            d.add('/reference', int(stamp[i]), ref[i])
            if i < min(start + 137, k) - 1:
                d.add('/joint_states', int(stamp[i]), js[i])
        out += d.take()
        held = sum(len(v[1]) for v in d._kept.values())
        assert held <= 2, held  # only what still waits for its state
        d.add('/joint_states', int(stamp[min(start + 137, k) - 1]), js[min(start + 137, k) - 1])
    out += d.take(final=True)
    key = sorted
    assert key(out) == key(one)


def test_a_reference_whose_state_was_never_recorded_does_not_hold_the_run() -> None:
    """A /reference whose state the recorder missed must not keep every later state waiting
    (that grew the recorder by ~0.4 MB/s in a realtime soak): once the states are more than
    MAX_WAIT_NS ahead of it, it is given up."""
    from fara_recorder.derived_topics import MAX_WAIT_NS, DerivedTopics

    ms = 1_000_000
    k = 5000
    stamp = np.arange(k, dtype=np.int64) * ms
    q = np.stack([np.sin(stamp * 1e-9)] * 3, axis=1)
    z = np.zeros_like(q)
    js = list(map(bytes, joint_state_rows(stamp, q, z, z)))
    ref = list(map(bytes, joint_state_rows(stamp, q, z, z)))
    d = DerivedTopics()
    batch = 200
    for start in range(0, k, batch):
        for i in range(start, start + batch):
            d.add('/reference', int(stamp[i]), ref[i])
            if i != 10:  # state 10 is never recorded
                d.add('/joint_states', int(stamp[i]), js[i])
        d.take()
        held = sum(len(v[1]) for v in d._kept.values())
        assert held <= 2 * (MAX_WAIT_NS // ms) + 2 * batch, (start, held)
    assert sum(len(v[1]) for v in d._kept.values()) == 0
