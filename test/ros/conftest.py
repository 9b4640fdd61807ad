"""Fixtures of the ROS tests (the ``ros`` harness itself is test/conftest.py's)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest  # noqa: E402
from ros_support import with_sim_time  # noqa: E402

from fara_common.ros.ros_params import to_overrides  # noqa: E402
from fara_controller.nodes.controller_node import ControllerNode  # noqa: E402
from fara_observer.nodes.observer_node import ObserverNode  # noqa: E402
from fara_sim.nodes.plant_node import PlantNode  # noqa: E402
from fara_studies.run_config import RunConfig  # noqa: E402
from ros_harness import RosHarness  # noqa: E402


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
