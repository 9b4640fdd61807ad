"""Fixtures of the ROS tests: one isolated context per test, no leaked threads."""

from __future__ import annotations

from collections.abc import Callable, Iterator
import os
import tempfile
import threading
import time
from typing import Any

# Before rclpy creates any participant: discovery stays on this host, logs out of $HOME.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='fara-ros-test-log-'))

import pytest  # noqa: E402
from ros_support import RosHarness, with_sim_time  # noqa: E402

from fara_bringup.runs import RunConfig  # noqa: E402
from fara_common.ros.ros_params import to_overrides  # noqa: E402
from fara_controller.nodes.controller_node import ControllerNode  # noqa: E402
from fara_observer.nodes.observer_node import ObserverNode  # noqa: E402
from fara_sim.nodes.plant_node import PlantNode  # noqa: E402

_native_threads_after_first_test: list[int] = []


def _native_threads() -> int:
    """Threads of this process, Python and native (DDS) alike."""
    return len(os.listdir('/proc/self/task'))


@pytest.fixture
def ros() -> Iterator[RosHarness]:
    """A fresh context (own domain id) and executor; torn down and checked for thread leaks.

    Python threads must return to their count before the test; native threads must not grow
    from one test to the next (the first test may start a few process-wide DDS/log threads).
    """
    baseline = threading.active_count()
    harness = RosHarness()
    try:
        yield harness
    finally:
        harness.close()
    first = _native_threads_after_first_test
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline and (
        threading.active_count() > baseline or (first and _native_threads() > first[0])
    ):
        time.sleep(0.01)
    assert threading.active_count() <= baseline, [t.name for t in threading.enumerate()]
    if not first:
        first.append(_native_threads())
    assert _native_threads() <= first[0]


@pytest.fixture
def lockstep(ros: RosHarness) -> Callable[..., tuple[PlantNode, ObserverNode, ControllerNode]]:
    """Factory: the three nodes of a lockstep run of ``cfg`` (observer and controller on sim
    time), spinning on the test's executor. Extra plant parameters go in ``plant``."""

    def start(
        cfg: RunConfig, plant: dict[str, Any] | None = None
    ) -> tuple[PlantNode, ObserverNode, ControllerNode]:
        ctx = ros.context
        obs = ros.add(
            ObserverNode(context=ctx, parameter_overrides=with_sim_time(cfg.raw['observer']))
        )
        ctl = ros.add(
            ControllerNode(context=ctx, parameter_overrides=with_sim_time(cfg.raw['controller']))
        )
        values = {**cfg.raw['plant'], 'mode': 'lockstep', **(plant or {})}
        pl = ros.add(PlantNode(context=ctx, parameter_overrides=to_overrides(values)))
        return pl, obs, ctl

    return start
