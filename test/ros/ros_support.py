"""Support for the ROS tests: an isolated rclpy context per test, executor, collectors.

Every test gets its own ``rclpy.Context`` on a domain id it holds exclusively on this host
(:func:`fara_bringup.domains.lease_domain`), one
executor (``rclpy.experimental.EventsExecutor``, or ``SingleThreadedExecutor`` with
``FARA_TEST_EXECUTOR=single``) and tears everything down in reverse order.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
import os
import time
from typing import Any

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.task import Future
from sensor_msgs.msg import JointState

from fara_bringup.domains import lease_domain
from fara_common.ros import qos
from fara_common.ros.ros_params import to_overrides, to_python


def make_executor(context: Context) -> Executor:
    """EventsExecutor unless ``FARA_TEST_EXECUTOR=single``."""
    if os.environ.get('FARA_TEST_EXECUTOR', 'events') == 'single':
        return SingleThreadedExecutor(context=context)
    from rclpy.experimental import EventsExecutor

    return EventsExecutor(context=context)


class RosHarness:
    """Nodes of one test on one context and executor."""

    def __init__(self) -> None:
        self._lease = lease_domain()
        self.domain_id = self._lease.domain_id
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id)
        self.executor = make_executor(self.context)
        self.nodes: list[Node] = []
        self._poller: Node | None = None

    def add(self, node: Node) -> Any:
        """Spin ``node`` on the executor; destroyed at teardown. Returns ``node``."""
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def node(self, name: str, **kwargs: Any) -> Node:
        """A plain helper node on this context."""
        return self.add(Node(name, context=self.context, **kwargs))

    def spin_until(
        self, predicate: Callable[[], bool], timeout_s: float, poll_s: float = 0.005
    ) -> bool:
        """Spin until ``predicate()`` holds (True) or ``timeout_s`` wall seconds pass (False).

        The predicate is polled by a wall timer every ``poll_s`` while the executor spins
        uninterrupted (a Python ``spin_once`` loop would slow the nodes down). The same timer
        ends the spin at ``timeout_s``: rclpy's EventsExecutor does not return at the timeout
        of ``spin_until_future_complete`` while events keep coming (a lockstep loop).
        """
        if predicate():
            return True
        if self._poller is None:
            self._poller = self.node('_test_harness')
        done = Future()
        deadline = time.monotonic() + timeout_s

        def poll() -> None:
            if not done.done() and (predicate() or time.monotonic() > deadline):
                done.set_result(True)

        timer = self._poller.create_timer(poll_s, poll)
        try:
            self.executor.spin_until_future_complete(done, timeout_sec=timeout_s)
        finally:
            self._poller.destroy_timer(timer)
        return predicate()

    def spin_for(self, seconds: float) -> None:
        """Spin for ``seconds`` wall seconds."""
        self.spin_until(lambda: False, seconds)

    def close(self) -> None:
        """Destroy the nodes in reverse order, shut the executor and the context down."""
        for node in reversed(self.nodes):
            self.executor.remove_node(node)
            node.destroy_node()
        self.nodes.clear()
        self.executor.shutdown()
        self.context.try_shutdown()
        self._lease.release()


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
