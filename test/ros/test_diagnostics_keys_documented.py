"""Every /diagnostics key a node publishes is documented in docs/interfaces.md."""

from __future__ import annotations

from pathlib import Path
import re

import pytest

from fara_common.ros.ros_params import to_overrides
from fara_sim.plant_status import Counters, LoopState, PlantHealth

DOC = (Path(__file__).resolve().parents[2] / 'docs' / 'interfaces.md').read_text()
DOCUMENTED = set(re.findall(r'`([a-z_]+)`', DOC))


def test_every_plant_status_key_is_documented() -> None:
    report = PlantHealth().report(Counters('realtime', 1, 0, 0, 0, 1), LoopState(0, 0, 0, 0,
                                                                                  True))
    assert set(report.values) - DOCUMENTED == set()


@pytest.mark.ros
def test_every_observer_and_controller_status_key_is_documented(ros) -> None:
    from fara_controller.nodes.controller_node import ControllerNode
    from fara_observer.nodes.observer_node import ObserverNode

    obs = ros.add(ObserverNode(context=ros.context, parameter_overrides=to_overrides({})))
    ctl = ros.add(ControllerNode(context=ros.context, parameter_overrides=to_overrides({})))
    keys = set(obs._diagnostic_values()[0]) | set(ctl._report()[0])
    # added by NodeDiagnostics to every status
    keys |= {'publishers', 'callback_errors', 'matched_publishers', 'extra_publishers'}
    assert keys - DOCUMENTED == set()
