"""The typed topics the nodes exchange besides the loop's (:data:`fara_common.contract.INTERNAL`):
what a node or ``fara run`` reads as data, instead of parsing ``/diagnostics``, which is for
people and aggregators.

- :data:`~fara_common.contract.PLANT_STATUS`: the plant's counters, ``std_msgs/Int64MultiArray``
  with one value per name of :data:`~fara_common.contract.PLANT_STATUS_FIELDS`, in that order,
  each dimension labelled with its name (no custom message package can be built without ROS'
  rosidl toolchain, which this suite does without; the labels make the message
  self-describing and are checked on reading);
- :data:`~fara_common.contract.REFERENCE_ORIGIN`: the active controller's reference time origin,
  ``std_msgs/Header`` (stamp: t_0; frame_id: the controller's full node name);
- :data:`~fara_common.contract.INPUT_PUBLISHERS`: the inputs of a node that matched more
  publishers in all than allowed, ``std_msgs/String`` holding a JSON object (names and counts
  of publishers do not fit a standard message's fields).
"""

from __future__ import annotations

from collections.abc import Mapping
import json

from std_msgs.msg import Header, Int64MultiArray, MultiArrayDimension, String

from fara_common.contract import PLANT_STATUS_FIELDS
from fara_common.ros.messages import set_stamp
from fara_common.units import NS_PER_S, to_ns


def plant_status(values: Mapping[str, int]) -> Int64MultiArray:
    """The plant's status message of ``values`` (every name of ``PLANT_STATUS_FIELDS``)."""
    msg = Int64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=name, size=1, stride=1)
                      for name in PLANT_STATUS_FIELDS]
    msg.data = [int(values[name]) for name in PLANT_STATUS_FIELDS]
    return msg


def plant_status_values(msg: Int64MultiArray) -> dict[str, int] | None:
    """The values of a plant status message, or None if it is not one (other labels, another
    length): a message from something else on the topic is ignored."""
    labels = tuple(d.label for d in msg.layout.dim)
    if labels != PLANT_STATUS_FIELDS or len(msg.data) != len(labels):
        return None
    return dict(zip(labels, (int(v) for v in msg.data)))


def reference_origin(origin_ns: int, node: str) -> Header:
    """The reference-origin message: t_0 (ns) of ``node`` (its full name)."""
    msg = Header(frame_id=node)
    set_stamp(msg.stamp, origin_ns)
    return msg


def origin_ns(msg: Header) -> int | None:
    """t_0 (ns) of a reference-origin message, None if its stamp is not a valid time."""
    sec, nsec = msg.stamp.sec, msg.stamp.nanosec
    return to_ns(sec, nsec) if sec >= 0 and 0 <= nsec < NS_PER_S else None


def input_publishers(node: str, extra: Mapping[str, str]) -> String:
    """The input-publishers message of node ``node``: ``extra`` is ``{full topic name: who}``
    (:meth:`fara_common.ros.graph.InputWatch.extra`; empty once nothing is extra)."""
    return String(data=json.dumps({'node': node, 'extra': dict(extra)}, sort_keys=True))


def input_publishers_values(msg: String) -> tuple[str, dict[str, str]] | None:
    """``(node, extra)`` of an input-publishers message, or None if it is not one (a message
    from something else on the topic is ignored)."""
    try:
        data = json.loads(msg.data)
    except ValueError:
        return None
    if not isinstance(data, dict) or not isinstance(data.get('node'), str):
        return None
    extra = data.get('extra')
    if not isinstance(extra, dict) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in extra.items()):
        return None
    return data['node'], extra
