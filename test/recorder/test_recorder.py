"""``fara_recorder``: every message of a 1 kHz run reaches the bag, the bag opens with rosbags
and with the mcap reader, SIGTERM/SIGKILL leave a readable bag, bad parameters are refused."""

from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from fara_analysis.bag import read_bag
from fara_common.contract import TOPIC_TYPES
from fara_common.errors import DomainError
from fara_recorder.config import HOLD_SETTLE_S
from fara_recorder.derived_topics import DERIVED_TYPES
from ros_harness import RosHarness as Ros

pytestmark = pytest.mark.ros

N = 2000
"""Steps published at ~1 kHz in the round trip (every topic of the contract but /diagnostics)."""
URDF = '<robot name="fara_at2_test"/>'
EXE_DIR = Path(sys.executable).parent


def _joint_state(k: int, sec_ns: int, base: float) -> object:
    from sensor_msgs.msg import JointState

    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(sec_ns, 10**9)
    m.name = ['joint1', 'joint2', 'joint3']
    m.position = [base + k * 1e-3, base - k * 1e-3, base + 0.5]
    m.velocity = [base + 1.0, float(k), -float(k)]
    m.effort = [base * k, base + 2.0, base - 2.0]
    return m


def _recorder(ros: Ros, bag: Path, **params: object) -> object:
    from rclpy.parameter import Parameter

    from fara_recorder.nodes.recorder_node import RecorderNode

    overrides = [Parameter('bag_path', value=str(bag))]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return ros.add(RecorderNode(context=ros.context, parameter_overrides=overrides))


def _wait_matched(ros: Ros, pubs: list, timeout_s: float = 10.0) -> None:
    assert ros.wait_for(lambda: all(p.get_subscription_count() >= 1 for p in pubs), timeout_s), \
        'the recorder did not match every publisher'


def test_round_trip_keeps_every_message_at_1khz(ros: Ros, tmp_path: Path) -> None:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String

    from fara_common.ros.qos import LATCHED_QOS, STATE_QOS

    pub_node = ros.add(Node('test_suite_publisher', context=ros.context))
    # published before the recorder exists: transient local must still deliver it
    desc = pub_node.create_publisher(String, '/robot_description', LATCHED_QOS)
    desc.publish(String(data=URDF))
    bag = tmp_path / 'run'
    rec = _recorder(ros, bag)
    js_topics = ('/joint_states', '/disturbance_truth', '/disturbance_estimate', '/reference')
    pubs = {t: pub_node.create_publisher(JointState, t, STATE_QOS) for t in js_topics}
    cmd = pub_node.create_publisher(Float64MultiArray, '/effort_controller/commands', STATE_QOS)
    clock = pub_node.create_publisher(Clock, '/clock', STATE_QOS)
    diag = pub_node.create_publisher(DiagnosticArray, '/diagnostics', 10)
    ros.spin_in_thread()
    _wait_matched(ros, [*pubs.values(), cmd, clock, diag, desc])
    assert ros.wait_for(lambda: min(rec.matched_publishers().values()) >= 1, 10.0)
    assert ros.wait_for(lambda: rec.received_counts()['/robot_description'] == 1, 5.0)

    start = time.perf_counter()
    for k in range(N):
        stamp = k * 1_000_000
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(stamp, 10**9)
        clock.publish(c)
        for i, t in enumerate(js_topics):
            pubs[t].publish(_joint_state(k, stamp, float(i)))
        m = Float64MultiArray()
        m.layout.dim = [MultiArrayDimension(label='joints', size=3, stride=3)]
        m.data = [float(k), -float(k), 0.5 * k]
        cmd.publish(m)
        if k % 100 == 99:
            d = DiagnosticArray()
            d.header.stamp = c.clock
            d.status = [DiagnosticStatus(name='fara_controller', values=[
                KeyValue(key='controller', value='nftsmc'),
                KeyValue(key='steps', value=str(k + 1)),
                KeyValue(key='guard_active_steps', value='0,0,0'),
                KeyValue(key='saturated_steps', value='1,2,3'),
                KeyValue(key='non_finite_steps', value='0')])]
            diag.publish(d)
        wait = start + (k + 1) * 1e-3 - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
    rate = N / (time.perf_counter() - start)
    expected = {t: N for t in (*js_topics, '/effort_controller/commands', '/clock')}
    expected.update({'/diagnostics': N // 100, '/robot_description': 1})
    assert ros.wait_for(lambda: rec.received_counts() == expected, 20.0), rec.received_counts()
    rec.close()
    # the test's own publisher (Python, seven messages a step) reached 470 Hz on this machine
    # under load, 1 kHz when idle: the rate only has to be a realtime run's order of magnitude
    # (a sanity bound; the property is that the recorder kept every message)
    print(f'published at {rate:.0f} Hz')
    assert rate > 100, f'published at only {rate:.0f} Hz'

    assert (bag / 'metadata.yaml').is_file()
    run = read_bag(bag)
    assert run.warnings == ()
    assert dict(run.message_counts) == expected
    assert run.log_time_source == 'receive'
    k = np.arange(N)
    np.testing.assert_array_equal(run.joint_states.stamp_ns, k * 1_000_000)
    for series, base in ((run.joint_states, 0.0), (run.truth, 1.0), (run.estimate, 2.0),
                         (run.reference, 3.0)):
        np.testing.assert_array_equal(series.position[:, 0], base + k * 1e-3)
        np.testing.assert_array_equal(series.velocity[:, 1], k.astype(float))
        np.testing.assert_array_equal(series.effort[:, 0], base * k)
    np.testing.assert_array_equal(run.commands.tau_nm[:, 2], 0.5 * k)
    np.testing.assert_array_equal(run.clock_ns, k * 1_000_000)
    assert run.diagnostics.controller == 'nftsmc'
    assert run.diagnostics.saturated_steps == (1, 2, 3)
    assert run.robot_description == URDF
    # log times: system-clock times the recorder's callback took them, increasing with the
    # publishing
    span_s = (run.joint_states.log_time_ns[-1] - run.joint_states.log_time_ns[0]) * 1e-9
    assert 0.5 * N * 1e-3 < span_s < N / rate + 5.0  # paced at 1 kHz at most

    derived = {'/tf': N // 10, '/tf_static': 1, '/tracking_error': N}  # /tf at 100 Hz
    _check_interoperable(bag, sum(expected.values()) + sum(derived.values()))
    _check_rosbag2_conventions(bag, pub_node)
    _check_derived_topics(bag, run, derived)


def _check_derived_topics(bag: Path, run: object, counts: dict[str, int]) -> None:
    """/tf, /tf_static and /tracking_error decode with mcap_ros2; chaining the transforms of
    each /tf message (and /tf_static) gives the model's tool position at that state; e = q - q_d
    of the recorded topics."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from fara_common.model.robot import RobotModel

    model = RobotModel()
    got: dict[str, list] = {t: [] for t in counts}
    with next(bag.glob('*.mcap')).open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(topics=list(counts)):
            got[channel.topic].append(msg)
    assert {t: len(v) for t, v in got.items()} == counts

    def matrix(tr) -> np.ndarray:
        x, y, z, w = (tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w)
        m = np.eye(4)
        m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
        m[:3, 3] = (tr.translation.x, tr.translation.y, tr.translation.z)
        return m

    (static,) = got['/tf_static']
    assert [(t.header.frame_id, t.child_frame_id) for t in static.transforms] == \
        [('link3', 'tool')]
    stamps = run.joint_states.stamp_ns
    for msg in got['/tf']:
        chain = [(t.header.frame_id, t.child_frame_id) for t in msg.transforms]
        assert chain == [('base_link', 'link1'), ('link1', 'link2'), ('link2', 'link3')]
        st = msg.transforms[0].header.stamp
        k = int(np.flatnonzero(stamps == st.sec * 10**9 + st.nanosec)[0])
        assert k % 10 == 0  # the first state of every 10 ms
        m = np.eye(4)
        for t in (*msg.transforms, *static.transforms):
            m = m @ matrix(t.transform)
        np.testing.assert_allclose(m[:3, 3], model.tool_position(run.q[k]), atol=1e-12)
    e = np.array([m.position for m in got['/tracking_error']])
    np.testing.assert_array_equal(e, run.truth.position - run.reference.position)


def _check_rosbag2_conventions(bag: Path, pub_node: object) -> None:
    """What rosbag2 itself writes: ros_distro, the publishers' RIHS01 type hash in metadata.yaml
    (type_description_hash) and in every MCAP channel (topic_type_hash), publish_time = header
    stamp where the message has one; and the publishers the recorder saw on the graph."""
    import json

    from mcap.reader import make_reader
    import yaml

    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['ros_distro'] == (os.environ.get('ROS_DISTRO') or 'jazzy')
    graph = {t: pub_node.get_publishers_info_by_topic(t) for t in TOPIC_TYPES}
    hashes = {t: str(v[0].topic_type_hash) for t, v in graph.items()}
    assert all(h.startswith('RIHS01_') and len(h) == 71 for h in hashes.values()), hashes
    meta = {m['topic_metadata']['name']: m['topic_metadata']['type_description_hash']
            for m in info['topics_with_message_count']}
    assert {t: h for t, h in meta.items() if t in TOPIC_TYPES} == hashes
    assert meta['/tf'] == meta['/tf_static'] and meta['/tf'].startswith('RIHS01_')
    assert json.loads(info['custom_data']['fara.stamps_backwards']) == {
        t: 0 for t in ('/joint_states', '/disturbance_truth', '/disturbance_estimate',
                       '/reference', '/clock')}
    seen = json.loads(info['custom_data']['fara.publishers'])
    for t, pubs in graph.items():
        assert seen[t] == [{'node': '/test_suite_publisher',
                            'gid': bytes(pubs[0].endpoint_gid).hex()}], (t, seen[t])
    with next(bag.glob('*.mcap')).open('rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert {c.topic: c.metadata['topic_type_hash'] for c in summary.channels.values()} \
            == meta
        assert all('offered_qos_profiles' in c.metadata for c in summary.channels.values())
        stamped = {'/joint_states', '/disturbance_truth', '/disturbance_estimate', '/reference',
                   '/clock', '/diagnostics', '/tracking_error'}
        derived_stamped = {'/tf', '/tf_static'}
        n_stamped = 0
        for _, channel, message in reader.iter_messages():
            if channel.topic in stamped:
                sec, nsec = np.frombuffer(message.data[4:12], '<u4')
                assert message.publish_time == int(sec) * 10**9 + int(nsec)
                assert message.publish_time < 10**10 < message.log_time  # stamps from 0 s
                n_stamped += 1
            elif channel.topic in derived_stamped:  # stamp of the first transform
                sec, nsec = np.frombuffer(message.data[8:16], '<u4')
                assert message.publish_time == int(sec) * 10**9 + int(nsec)
            else:
                assert message.publish_time == message.log_time
        assert n_stamped == 6 * N + N // 100  # 5 JointState topics, /clock, /diagnostics


def _check_interoperable(bag: Path, total: int) -> None:
    """rosbags deserializes every message; mcap + mcap_ros2 decode every message on their own."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    n = 0
    with Reader(bag) as reader:
        for conn, _, data in reader.messages():
            ts.deserialize_cdr(data, conn.msgtype)
            n += 1
    assert n == total
    n = 0
    with next(bag.glob('*.mcap')).open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == total
        for schema, channel, _, decoded in reader.iter_decoded_messages():
            assert schema.name == {**TOPIC_TYPES, **DERIVED_TYPES}[channel.topic]
            if channel.topic == '/joint_states':
                assert list(decoded.name) == ['joint1', 'joint2', 'joint3']
            n += 1
    assert n == total


def test_a_best_effort_publisher_is_still_recorded_zstd(ros: Ros, tmp_path: Path) -> None:
    """The subscription falls back to best effort; the bag's chunks are zstd-compressed."""
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosbags.rosbag2 import Reader
    from rosgraph_msgs.msg import Clock

    rec = _recorder(ros, tmp_path / 'be', topics=['/clock'], compression='zstd')
    pub_node = ros.add(Node('test_best_effort', context=ros.context))
    pub = pub_node.create_publisher(
        Clock, '/clock', QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    ros.spin_in_thread()
    _wait_matched(ros, [pub])  # only after the recorder subscribed again, best effort
    for _ in range(50):
        pub.publish(Clock())
        time.sleep(0.004)
    assert ros.wait_for(lambda: rec.received_counts()['/clock'] >= 45, 5.0)
    rec.close()
    with Reader(tmp_path / 'be') as reader:
        assert reader.message_count == rec.received_counts()['/clock']
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with (tmp_path / 'be' / 'be.mcap').open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert {c.compression for c in reader.get_summary().chunk_indexes} == {'zstd'}
        n = sum(1 for _ in reader.iter_decoded_messages())
    assert n == rec.received_counts()['/clock']


def test_bad_parameters_are_refused_with_the_reason(ros: Ros, tmp_path: Path) -> None:
    from rclpy.parameter import Parameter

    from fara_recorder.nodes.recorder_node import RecorderNode

    with pytest.raises(DomainError, match='bag_path is required'):
        RecorderNode(context=ros.context)
    (tmp_path / 'taken').mkdir()
    with pytest.raises(DomainError, match='exists already'):
        RecorderNode(context=ros.context,
                     parameter_overrides=[Parameter('bag_path', value=str(tmp_path / 'taken'))])
    with pytest.raises(DomainError, match='not a topic of docs/interfaces.md'):
        RecorderNode(context=ros.context, parameter_overrides=[
            Parameter('bag_path', value=str(tmp_path / 'x')), Parameter('topics', value=['/odd'])])
    assert not (tmp_path / 'x').exists()


def _start_recorder(ros: Ros, bag: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, 'ROS_DOMAIN_ID': str(ros.domain_id),
           'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    return subprocess.Popen(
        [str(EXE_DIR / 'fara_recorder'), '--ros-args', '-p', f'bag_path:={bag}',
         '-p', "topics:=['/joint_states']", *extra],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _publish_joint_states(ros: Ros, n: int) -> None:
    from rclpy.duration import Duration
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from fara_common.ros.qos import STATE_QOS

    node = ros.add(Node('test_js_publisher', context=ros.context))
    pub = node.create_publisher(JointState, '/joint_states', STATE_QOS)
    _wait_matched(ros, [pub], timeout_s=20.0)
    for k in range(n):  # reliable, history 5000: a reader still matching it gets them all
        pub.publish(_joint_state(k, k * 1_000_000, 0.0))
        time.sleep(0.001)
    assert pub.wait_for_all_acked(Duration(seconds=20.0))  # the recorder has every one


def test_sigterm_closes_the_bag_cleanly(ros: Ros, tmp_path: Path) -> None:
    bag = tmp_path / 'term'
    proc = _start_recorder(ros, bag)
    try:
        _publish_joint_states(ros, 300)  # every one acknowledged by the recorder
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=15)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert 'Traceback' not in err
    assert (bag / 'metadata.yaml').is_file()
    run = read_bag(bag)
    assert run.warnings == () and len(run.joint_states) == 300


def test_sigkill_leaves_a_bag_that_still_reads(ros: Ros, tmp_path: Path) -> None:
    bag = tmp_path / 'killed'
    proc = _start_recorder(ros, bag, '-p', 'flush_period_s:=0.1')
    try:
        _publish_joint_states(ros, 300)
        time.sleep(0.6)  # > flush_period_s: the last chunk is on disk
        proc.kill()
        proc.communicate(timeout=15)
    finally:
        proc.kill()
    assert not (bag / 'metadata.yaml').exists()
    run = read_bag(bag)
    assert len(run.joint_states) == 300
    assert any('no metadata.yaml' in w for w in run.warnings)
    assert any('cut short' in w for w in run.warnings)


def test_main_without_bag_path_exits_2_with_one_line(ros: Ros) -> None:
    env = {**os.environ, 'ROS_DOMAIN_ID': str(ros.domain_id)}
    proc = subprocess.run([str(EXE_DIR / 'fara_recorder')], env=env, capture_output=True,
                          text=True, timeout=30)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        'fara_recorder: error: bag_path is required: the output bag directory, e.g. '
        '-p bag_path:=runs/proposed']


def test_joint_states_last_subscribes_joint_states_once_the_others_matched(
        ros: Ros, tmp_path: Path) -> None:
    """``joint_states_last`` (fara run, lockstep): the lockstep plant's step 0 waits for the
    recorder's /joint_states subscription, which comes only once /reference has a publisher."""
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from fara_common.ros.qos import STATE_QOS

    pub_node = ros.add(Node('test_gate_publisher', context=ros.context))
    states = pub_node.create_publisher(JointState, '/joint_states', STATE_QOS)
    rec = _recorder(ros, tmp_path / 'bag', topics=['/joint_states', '/reference'],
                    joint_states_last=True)
    ros.spin_in_thread()
    assert not ros.wait_for(lambda: states.get_subscription_count() > 0, 1.0)
    assert rec.matched_publishers() == {'/joint_states': 0, '/reference': 0}
    pub_node.create_publisher(JointState, '/reference', STATE_QOS)
    assert ros.wait_for(lambda: rec.matched_publishers()['/reference'] == 1, 10.0)
    matched = time.monotonic()
    # and only HOLD_SETTLE_S later (the publishers' own discovery of the recorder): the lower
    # bound is half of it, for the polling of both sides
    assert ros.wait_for(lambda: states.get_subscription_count() == 1, 10.0)
    assert time.monotonic() - matched >= 0.5 * HOLD_SETTLE_S
    assert ros.wait_for(lambda: rec.matched_publishers() == {'/joint_states': 1,
                                                            '/reference': 1}, 10.0)
