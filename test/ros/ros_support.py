"""Support for the ROS tests: collectors, parameters, diagnostics (the harness itself is
test/ros_harness.py)."""

from __future__ import annotations

from collections.abc import Iterable
import time
from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState

from fara_common.ros import qos
from fara_common.ros.ros_params import to_overrides, to_python
from ros_harness import RosHarness


def stamp_ns(stamp: Any) -> int:
    """A ``builtin_interfaces/Time`` as integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class StateCollector:
    """Keeps the first JointState of every stamp on ``topic`` (arrays as float64)."""

    def __init__(self, node: Node, topic: str, qos: QoSProfile = qos.STATE_QOS) -> None:
        self.by_ns: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.received = 0
        self.arrival: list[float] = []
        node.create_subscription(JointState, topic, self._on_msg, qos)

    def _on_msg(self, msg: JointState) -> None:
        self.received += 1
        self.arrival.append(time.monotonic())
        ns = stamp_ns(msg.header.stamp)
        if ns not in self.by_ns:
            self.by_ns[ns] = (
                np.array(msg.position), np.array(msg.velocity), np.array(msg.effort)
            )

    def count(self) -> int:
        """Distinct stamps received."""
        return len(self.by_ns)

    def stamps(self) -> list[int]:
        """Distinct stamps in increasing order."""
        return sorted(self.by_ns)

    def field(self, index: int, stamps: Iterable[int]) -> np.ndarray:
        """``(len(stamps), 3)`` array of position (0), velocity (1) or effort (2)."""
        return np.array([self.by_ns[ns][index] for ns in stamps])


def with_sim_time(values: dict[str, Any]) -> list[Parameter]:
    """Parameter overrides from ``values`` plus ``use_sim_time=True``."""
    return to_overrides(values) + [Parameter('use_sim_time', value=True)]


def diagnostic_values(msg: Any, name: str) -> dict[str, str] | None:
    """The key/values of status ``name`` in a DiagnosticArray, or None."""
    for status in msg.status:
        if status.name == name:
            return {kv.key: kv.value for kv in status.values}
    return None


def watch_diagnostics(node: Node, name: str) -> dict[str, str]:
    """Subscribe ``node`` to /diagnostics; the returned dict always holds the latest key/values
    of status ``name`` (empty until one arrives)."""
    from diagnostic_msgs.msg import DiagnosticArray

    latest: dict[str, str] = {}

    def on_diag(msg: DiagnosticArray) -> None:
        values = diagnostic_values(msg, name)
        if values is not None:
            latest.clear()
            latest.update(values)

    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
    return latest


class ParamClient:
    """Raw SetParameters / GetParameters clients of a remote node (what ``ros2 param`` does)."""

    def __init__(self, ros: RosHarness, client_node: Node, target: str) -> None:
        from rcl_interfaces.srv import GetParameters, SetParameters, SetParametersAtomically

        self.ros = ros
        self.set_cli = client_node.create_client(SetParameters, f'/{target}/set_parameters')
        self.atomic_cli = client_node.create_client(
            SetParametersAtomically, f'/{target}/set_parameters_atomically'
        )
        self.get_cli = client_node.create_client(GetParameters, f'/{target}/get_parameters')

    def _call(self, client: Any, request: Any) -> Any:
        assert self.ros.spin_until(client.service_is_ready, 10.0), client.srv_name
        future = client.call_async(request)
        assert self.ros.spin_until(future.done, 10.0), client.srv_name
        return future.result()

    def set(self, name: str, value: Any) -> Any:
        """Set one parameter; the ``SetParametersResult``."""
        return self.set_many({name: value})[0]

    def set_many(self, values: dict[str, Any]) -> list[Any]:
        """One SetParameters request: each parameter set on its own, in order; the results."""
        req = self.set_cli.srv_type.Request(
            parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
        return list(self._call(self.set_cli, req).results)

    def set_atomically(self, values: dict[str, Any]) -> Any:
        """Set ``values`` all or none; the ``SetParametersResult``."""
        params = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        req = self.atomic_cli.srv_type.Request(parameters=params)
        return self._call(self.atomic_cli, req).result

    def get(self, name: str) -> Any:
        """The value of one parameter (arrays as lists)."""
        return self.get_many([name])[name]

    def get_many(self, names: list[str]) -> dict[str, Any]:
        """The values of ``names`` in one GetParameters request (arrays as lists)."""
        from rcl_interfaces.msg import Parameter as ParameterMsg

        reply = self._call(self.get_cli, self.get_cli.srv_type.Request(names=names))
        msgs = [ParameterMsg(name=n, value=v) for n, v in zip(names, reply.values)]
        return {m.name: to_python(Parameter.from_parameter_msg(m).value) for m in msgs}
