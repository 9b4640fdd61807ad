"""Support of the bag, analysis and recorder tests: synthetic runs with a known error signal,
bags written from them (also deliberately damaged ones) and an isolated rclpy context."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import bag_writer as bagmod
from bag_writer import write_run_bag
from fara_common.contract import TOPIC_TYPES

DT = 1e-3
F_ERR_HZ = 5.0
"""Frequency of the steady tracking error (0.2 s: the [2 s, end] windows hold whole periods)."""
F_OBS_HZ = 50.0
"""Frequency of the observer's estimation error."""


@dataclass
class Synthetic:
    """A run with known answers: e = transient (t < 0.5 s) + a sin(2 pi 5 t); tau = d + c (-1)^k;
    psi_hat - psi = h cos(2 pi 50 t); joint1's guard active every 4th step."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_d: np.ndarray
    qd_d: np.ndarray
    tau: np.ndarray
    psi: np.ndarray
    psi_hat: np.ndarray
    guard: np.ndarray
    a: np.ndarray
    c: np.ndarray
    d: np.ndarray
    h: np.ndarray

    @property
    def error(self) -> np.ndarray:
        return self.q - self.q_d

    def write(self, path: Path, controller: str = 'proposed', **kwargs: Any) -> Path:
        args = dict(q_d=self.q_d, qd_d=self.qd_d, tau=self.tau, psi_hat=self.psi_hat,
                    psi=self.psi, controller=controller, guard_active=self.guard,
                    saturated=np.zeros_like(self.guard), robot_description='<robot name="x"/>')
        args.update(kwargs)
        return write_run_bag(path, self.t, self.q, self.qd, **args)


def synthetic(duration_s: float = 4.0, scale: float = 1.0) -> Synthetic:
    """The run of :class:`Synthetic` over ``duration_s`` (K = duration / 1 ms samples)."""
    k = int(round(duration_s / DT))
    t = np.arange(k) * DT
    amp = np.array([0.5, 0.3, 0.2])
    w = np.array([0.5, 1.0, 1.0])
    q_d = amp * (np.cos(np.outer(t, w)) - 1.0)
    qd_d = -amp * w * np.sin(np.outer(t, w))
    a = scale * np.array([1e-4, 2e-4, 3e-4])
    transient = 0.1 * np.clip(1.0 - t / 0.5, 0.0, None) ** 3
    err = transient[:, None] + a * np.sin(2 * np.pi * F_ERR_HZ * t)[:, None]
    q = q_d + err
    qd = qd_d.copy()
    c, d = np.array([0.5, 1.0, 2.0]), np.array([3.0, -20.0, 5.0])
    sign = np.where(np.arange(k) % 2 == 0, 1.0, -1.0)
    tau = d + c * sign[:, None]
    psi = np.array([4.0, 5.0, 6.0]) * np.sin(t)[:, None]
    h = np.array([0.01, 0.02, 0.03])
    psi_hat = psi + h * np.cos(2 * np.pi * F_OBS_HZ * t)[:, None]
    guard = np.zeros((k, 3), dtype=bool)
    guard[::4, 0] = True
    return Synthetic(t, q, qd, q_d, qd_d, tau, psi, psi_hat, guard, a, c, d, h)


# --- ROS -----------------------------------------------------------------------------------
# --- hand-made bags ------------------------------------------------------------------------
def _writer(path: Path, topics: list[str]) -> tuple[Any, dict[str, Any]]:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    w = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    w.open()
    return w, {t: w.add_connection(t, TOPIC_TYPES[t], typestore=ts) for t in topics}


def only_topics_bag(path: Path, topics: list[str], n: int = 100) -> Path:
    """A bag with ``n`` steps of only ``topics`` (of /clock, /reference, /joint_states)."""
    stamp = np.arange(n, dtype=np.int64) * 1_000_000
    z = np.zeros((n, 3))
    rows = {'/clock': bagmod.clock_rows(stamp),
            '/reference': bagmod.joint_state_rows(stamp, z, z, z),
            '/joint_states': bagmod.joint_state_rows(stamp, z, z, z)}
    w, conns = _writer(path, topics)
    for i in range(n):
        for t in topics:
            w.write(conns[t], int(stamp[i]), rows[t][i].tobytes())
    w.close()
    return path


def tamper_bag(run: Synthetic, path: Path, pad_joint_states: int, cut_reference_at: int) -> Path:
    """/joint_states with ``pad_joint_states`` zero bytes after the last field (as Fast DDS
    leaves after an empty sequence) and /reference message ``cut_reference_at`` cut to 40
    bytes; every other message intact."""
    stamp = np.round(run.t * 1e9).astype(np.int64)
    js = bagmod.joint_state_rows(stamp, run.q, run.qd, run.tau)
    ref = bagmod.joint_state_rows(stamp, run.q_d, run.qd_d, run.tau)
    pad = b'\x00' * pad_joint_states
    w, conns = _writer(path, ['/joint_states', '/reference'])
    for i in range(stamp.size):
        w.write(conns['/joint_states'], int(stamp[i]), js[i].tobytes() + pad)
        data = ref[i].tobytes()
        w.write(conns['/reference'], int(stamp[i]) + 1,
                data[:40] if i == cut_reference_at else data)
    w.close()
    return path
