"""The arm's link transforms as ``tf2_msgs/msg/TFMessage``, from joint positions, vectorised.

Forward kinematics: the URDF (``fara_common/urdf/fara_at2.urdf``) in Pinocchio; for every URDF
joint from ``parent`` link to ``child`` link, the transform published is
``T = oMf(parent)^-1 oMf(child)`` at the joint positions q (rad), as robot_state_publisher does
(translation in m, rotation as a unit quaternion x, y, z, w). Revolute joints go to ``/tf``
(one message per sample, one TransformStamped per joint, stamped with the sample's stamp),
fixed joints (``tool_joint``) to ``/tf_static``.

``tf2_msgs`` is not among the PyPI wheels here, so ``tf2_msgs/msg/TFMessage`` is registered in
the ``rosbags`` typestore from its .msg text (``geometry_msgs/TransformStamped[] transforms``,
as in ros2/geometry2) for the recorder's connections; the messages are written by
:class:`fara_common.cdr.TFMessageSerializer`, all samples at once (the bytes ``rosbags``
writes).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any
from xml.etree import ElementTree

import numpy as np

from fara_common import JOINT_NAMES
from fara_common.cdr import TFMessageSerializer
from fara_common.cdr.reference import typestore
from fara_common.contract import TF
from fara_common.mathutil import FloatArray

TFMESSAGE = TF.type
TFMESSAGE_MSG = 'geometry_msgs/TransformStamped[] transforms\n'
"""tf2_msgs/msg/TFMessage.msg of ROS 2 Jazzy (ros2/geometry2)."""
TF_PERIOD_NS = 10_000_000
"""/tf is written for the first sample of every 10 ms (100 Hz; /joint_states is at 1 kHz)."""


def register_tf2(ts: Any | None = None) -> Any:
    """Register ``tf2_msgs/msg/TFMessage`` in the ``rosbags`` typestore (idempotent)."""
    from rosbags.typesys import get_types_from_msg

    ts = ts or typestore()
    if TFMESSAGE not in ts.types:
        ts.register(get_types_from_msg(TFMESSAGE_MSG, TFMESSAGE))
    return ts


@dataclass(frozen=True)
class Edge:
    joint: str
    parent: str
    child: str
    fixed: bool


class LinkTransforms:
    """Forward kinematics of every URDF joint (see the module docstring)."""

    def __init__(self, urdf: str | None = None) -> None:
        import pinocchio as pin

        from fara_common.model.robot import urdf_text

        text = urdf if urdf is not None else urdf_text()
        self._pin = pin
        self.model = pin.buildModelFromXML(text)
        self.data = self.model.createData()
        root = ElementTree.fromstring(text)
        self.edges = tuple(
            Edge(j.get('name'), j.find('parent').get('link'), j.find('child').get('link'),
                 j.get('type') == 'fixed')
            for j in root.iter('joint'))
        self._frames = {e.joint: (self.model.getFrameId(e.parent), self.model.getFrameId(e.child))
                        for e in self.edges}
        self._q_index = [self.model.joints[self.model.getJointId(n)].idx_q for n in JOINT_NAMES]

    def moving(self) -> tuple[Edge, ...]:
        return tuple(e for e in self.edges if not e.fixed)

    def fixed(self) -> tuple[Edge, ...]:
        return tuple(e for e in self.edges if e.fixed)

    def compute(self, q: FloatArray, edges: tuple[Edge, ...]) -> tuple[FloatArray, FloatArray]:
        """Translations (K, E, 3) in m and quaternions (K, E, 4) x, y, z, w of ``edges`` at the
        joint positions ``q`` (K, 3) rad (joint1..3)."""
        pin = self._pin
        q = np.atleast_2d(np.asarray(q, dtype=float))
        trans = np.empty((q.shape[0], len(edges), 3))
        quat = np.empty((q.shape[0], len(edges), 4))
        qv = np.zeros(self.model.nq)
        for k, row in enumerate(q):
            qv[self._q_index] = row
            pin.framesForwardKinematics(self.model, self.data, qv)
            for e, edge in enumerate(edges):
                fp, fc = self._frames[edge.joint]
                t = self.data.oMf[fp].actInv(self.data.oMf[fc])
                trans[k, e] = t.translation
                quat[k, e] = pin.Quaternion(t.rotation).coeffs()  # x, y, z, w
        return trans, quat


def tf_rows(stamp_ns: np.ndarray, edges: tuple[Edge, ...], trans: FloatArray,
            quat: FloatArray) -> np.ndarray:
    """CDR bytes of K ``TFMessage`` (one TransformStamped per edge, header.frame_id = parent,
    child_frame_id = child, stamped ``stamp_ns``), one message per row."""
    values = np.concatenate([trans, quat], axis=2)  # (K, E, 7)
    return TFMessageSerializer([(e.parent, e.child) for e in edges]).rows(stamp_ns, values)


def decimate(stamp_ns: np.ndarray, period_ns: int = TF_PERIOD_NS) -> np.ndarray:
    """Indices of the first sample of every ``period_ns`` bin of the sorted ``stamp_ns``."""
    bins = np.asarray(stamp_ns, dtype=np.int64) // period_ns
    keep = np.ones(bins.size, dtype=bool)
    keep[1:] = bins[1:] != bins[:-1]
    return np.flatnonzero(keep)
