"""The one harness of the tests that run rclpy nodes: an isolated context per test.

Every test gets its own ``rclpy.Context`` on a domain id it holds exclusively on this host
(:func:`fara_bringup.domains.lease_domain`), the suite's executor (rclpy's EventsExecutor,
:func:`fara_common.ros.executor.make_executor`; ``FARA_TEST_EXECUTOR=single`` takes the
SingleThreadedExecutor instead), and tears everything down in reverse order. The ``ros``
fixture of ``test/conftest.py`` makes one per test and checks that no thread outlives it.

Two ways to spin: :meth:`RosHarness.spin_until` spins in the test's thread until a condition
holds (the executor runs uninterrupted, a timer polls the condition); after
:meth:`RosHarness.spin_in_thread` a thread spins and the test waits with
:meth:`RosHarness.wait_for` (while it runs subprocesses, say).
"""

from __future__ import annotations

from collections.abc import Callable
import os
import threading
import time
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from fara_bringup.domains import lease_domain
from fara_common.ros.executor import make_executor as suite_executor


def make_executor(context: Context) -> Executor:
    """The suite's executor, or the SingleThreadedExecutor with ``FARA_TEST_EXECUTOR=single``."""
    if os.environ.get('FARA_TEST_EXECUTOR', 'events') == 'single':
        return SingleThreadedExecutor(context=context)
    return suite_executor(context)


class RosHarness:
    """Nodes of one test on one context and executor (module docstring)."""

    def __init__(self) -> None:
        self._lease = lease_domain()
        self.domain_id = self._lease.domain_id
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id)
        self.executor = make_executor(self.context)
        self.nodes: list[Node] = []
        self._poller: Node | None = None
        self._thread: threading.Thread | None = None
        self._stop = False

    def add(self, node: Any) -> Any:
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
        """Spin in this thread until ``predicate()`` holds (True) or ``timeout_s`` wall seconds
        pass (False); the predicate is polled by a wall timer every ``poll_s``. The same timer
        ends the spin at ``timeout_s``: rclpy's EventsExecutor does not return at the timeout
        of ``spin_until_future_complete`` while events keep coming (a lockstep loop)."""
        if self._thread is not None:
            return self.wait_for(predicate, timeout_s)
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

    def spin_in_thread(self) -> None:
        """Spin on a thread of its own from now on, until :meth:`close`."""
        def spin() -> None:
            try:
                while self.context.ok() and not self._stop:
                    self.executor.spin_once(timeout_sec=0.05)
            except ExternalShutdownException:
                pass

        self._stop = False
        self._thread = threading.Thread(target=spin, name='test-executor', daemon=True)
        self._thread.start()

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        """While the executor spins on its thread: wait until ``predicate()`` holds (True) or
        ``timeout_s`` wall seconds pass (False)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if predicate():
                return True
            time.sleep(0.01)
        return predicate()

    def close(self) -> None:
        """Stop spinning, destroy the nodes in reverse order, shut the executor and the
        context down, give the domain back."""
        if self._thread is not None:
            self._stop = True
            self._thread.join(timeout=5.0)
            self._thread = None
        for node in reversed(self.nodes):
            self.executor.remove_node(node)
            node.destroy_node()
        self.nodes.clear()
        self.executor.shutdown()
        self.context.try_shutdown()
        self._lease.release()
