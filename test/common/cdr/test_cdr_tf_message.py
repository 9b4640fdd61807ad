"""fara_common.cdr.tf_message: TFMessage rows are rosbags' serialization of the same messages."""

from __future__ import annotations

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from fara_common.cdr.tf_message import VALUES, TFMessageSerializer

TFMESSAGE = 'tf2_msgs/msg/TFMessage'


def _rosbags_tf(ts, frames, stamp_ns: int, values: np.ndarray) -> bytes:  # noqa: ANN001
    t = ts.types
    sec, nanosec = divmod(stamp_ns, 10**9)
    transforms = [t['geometry_msgs/msg/TransformStamped'](
        header=t['std_msgs/msg/Header'](stamp=t['builtin_interfaces/msg/Time'](
            sec=sec, nanosec=nanosec), frame_id=parent),
        child_frame_id=child,
        transform=t['geometry_msgs/msg/Transform'](
            translation=t['geometry_msgs/msg/Vector3'](x=v[0], y=v[1], z=v[2]),
            rotation=t['geometry_msgs/msg/Quaternion'](x=v[3], y=v[4], z=v[5], w=v[6])))
        for (parent, child), v in zip(frames, values, strict=True)]
    return bytes(ts.serialize_cdr(t[TFMESSAGE](transforms=transforms), TFMESSAGE))


def test_rows_are_rosbags_tf_messages() -> None:
    ts = get_typestore(Stores.ROS2_JAZZY)
    ts.register(get_types_from_msg('geometry_msgs/TransformStamped[] transforms\n', TFMESSAGE))
    rng = np.random.default_rng(4)
    for frames in ([('base_link', 'link1'), ('link1', 'link2'), ('link2', 'link3')],
                   [('a', 'bcd')], [('', 'é'), ('xyz', '')], []):
        k = 5
        stamps = rng.integers(0, 2**31 * 10**9, k)
        values = rng.normal(size=(k, len(frames), VALUES))
        rows = TFMessageSerializer(frames).rows(stamps, values)
        for i in range(k):
            assert rows[i].tobytes() == _rosbags_tf(ts, frames, int(stamps[i]), values[i])
