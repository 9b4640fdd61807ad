"""Every parameter of every node: a hostile value is rejected, or the loop it sets up stays finite.

No ROS here (test/ros/test_ros_parameter_safety.py sets the same values through the parameter
services of running nodes). Each parameter gets NaN, +-inf, 0, -1, 1e308 and its declared
bounds; the rest of the set keeps the shipped defaults. An accepted value must leave every
component constructible and a short closed-loop run (the offline loop, with the law the
parameter belongs to) finite: the torque commands, the true state and the observer's estimate.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
import math
from typing import Any

import numpy as np
import pytest

from fara_common.errors import DomainError
from fara_common.parameters import ParamSpec, specs
from fara_controller.config import controller_setup, controller_specs
from fara_observer.config import observer_setup, observer_specs
from fara_recorder.nodes.recorder_node import RecorderConfig, recorder_config
from fara_sim.core import PlantCore
from fara_sim.plant.node_config import (
    plant_config,
    plant_node_config,
    plant_node_specs,
    plant_specs,
)
from fara_studies.closed_loop import ClosedLoop

HOSTILE = (math.nan, math.inf, -math.inf, 0.0, -1.0, 1e308)
STEPS_S = 0.03
"""Duration of the closed-loop run after an accepted value (30 control steps)."""

GROUPS: dict[str, tuple[Callable[[], list[ParamSpec]], Callable[[Mapping[str, Any]], Any]]] = {
    'plant': (plant_specs, plant_config),
    'plant_node': (plant_node_specs, plant_node_config),
    'observer': (observer_specs, observer_setup),
    'controller': (controller_specs, controller_setup),
    'recorder': (lambda: specs(RecorderConfig), recorder_config),
}
"""Each group of declared parameters and the validator its node runs on a candidate set."""

BASE = {'recorder': {'bag_path': 'runs/x'}}
"""Values a group needs beyond the defaults (the recorder's bag path is required)."""


def all_specs() -> Iterator[tuple[str, ParamSpec]]:
    for group, (make_specs, _) in GROUPS.items():
        for spec in make_specs():
            yield group, spec


def hostile_values(spec: ParamSpec) -> list[Any]:
    """The values to try on ``spec``: the hostile list, its bounds, as the spec's shape."""
    values: list[Any] = list(HOSTILE)
    if spec.kind == 'int':
        values += [0, -1, 2**63 - 1]
    values += [b for b in (spec.low, spec.high) if b is not None]
    if spec.kind == 'int':
        values = [int(v) if isinstance(v, float) and v.is_integer() and abs(v) < 2**63 else v
                  for v in values]
    if spec.is_list:
        n = spec.length[0] if spec.length else 1
        return [[v] * n for v in values]
    return values


def run_is_finite(
    values: dict[str, dict[str, Any]], law: str | None, duration_s: float = STEPS_S
) -> None:
    """Build every component from ``values`` and run the closed loop briefly; assert finite."""
    plant = plant_config(values['plant'])
    node = plant_node_config(values['plant_node'])
    observer = observer_setup(values['observer'])
    ctl = dict(values['controller'])
    if law is not None:
        ctl['controller'] = law
    setup = controller_setup(ctl)
    recorder_config(values['recorder']).topic_types()
    PlantCore(plant, node)
    record = ClosedLoop(plant, observer, setup).run(duration_s)
    for name in ('tau_nm', 'q_rad', 'qd_rad_s', 'psi_hat_nm'):
        assert np.isfinite(getattr(record, name)).all(), name
    assert record.non_finite_steps == 0


def law_of(name: str) -> str | None:
    group = name.split('.', 1)[0]
    return group if group in ('proposed', 'smc', 'nftsmc') else None


CASES = [(g, s) for g, s in all_specs()]


@pytest.mark.parametrize(('group', 'spec'), CASES, ids=[f'{g}:{s.name}' for g, s in CASES])
def test_every_hostile_value_is_rejected_or_safe(group: str, spec: ParamSpec) -> None:
    validate = GROUPS[group][1]
    accepted = []
    for value in hostile_values(spec):
        values = {g: dict(BASE.get(g, {})) for g in GROUPS}
        values[group][spec.name] = value
        try:
            validate(values[group])
        except DomainError as exc:
            assert spec.name in str(exc) or spec.name.split('.')[0] in str(exc), str(exc)
            continue
        accepted.append(value)
        run_is_finite(values, law_of(spec.name))
    flat = [v for a in accepted for v in (a if isinstance(a, list) else [a])]
    assert all(math.isfinite(v) for v in flat if not isinstance(v, str))
    assert not {math.nan, 1e308} & {v for v in flat if isinstance(v, float)}


def edge_values(spec: ParamSpec) -> list[Any]:
    """The extreme values ``spec`` accepts (the next float inside an exclusive bound)."""
    out = []
    for bound, is_open, inward in ((spec.low, spec.low_open, math.inf),
                                   (spec.high, spec.high_open, -math.inf)):
        if bound is None or spec.kind != 'float':
            continue
        v = math.nextafter(bound, inward) if is_open else bound
        out.append([v] * spec.length[0] if spec.is_list else v)
    return out


SIM = [(g, s) for g, s in CASES if g in ('plant', 'observer', 'controller') and s.kind == 'float']


@pytest.mark.slow
@pytest.mark.parametrize(('group', 'spec'), SIM, ids=[f'{g}:{s.name}' for g, s in SIM])
def test_each_declared_extreme_keeps_a_1s_run_finite(group: str, spec: ParamSpec) -> None:
    """The measurement behind the maxima of fara_common.limits, one parameter at a time."""
    for value in edge_values(spec):
        values = {g: dict(BASE.get(g, {})) for g in GROUPS}
        values[group][spec.name] = value
        try:
            GROUPS[group][1](values[group])
        except DomainError:  # a derived constant overflows (kappa1 -> 0) or a rule between
            continue          # fields (max_gap_s > period_s) refuses the extreme
        run_is_finite(values, law_of(spec.name), 1.0)


def test_every_numeric_parameter_declares_both_bounds() -> None:
    """So every one has a documented maximum (docs/parameters.md, ros2 param describe)."""
    unbounded = [s.name for _, s in all_specs()
                 if s.is_number and (s.low is None or s.high is None or not s.finite)]
    assert not unbounded


def test_every_list_parameter_declares_its_length() -> None:
    assert all(s.length is not None for _, s in all_specs() if s.is_list)


# --- values a hostile probe set on the running nodes, each as it was set there -------------
PROBED = [
    ('plant', 'coulomb_nm', [-1.0, -1.0, -1.0], 'coulomb_nm must be >= 0'),
    ('plant', 'viscous_nms', [-1.0, -1.0, -1.0], 'viscous_nms must be >= 0'),
    ('plant', 'disturbance_omega_rad_s', math.inf, 'disturbance_omega_rad_s must be finite'),
    ('plant', 'disturbance_omega_rad_s', math.nan, 'disturbance_omega_rad_s must be finite'),
    ('plant', 'disturbance_omega_rad_s', 1e308,
     'disturbance_omega_rad_s must be >= 0 and <= 1000'),
    ('plant', 'torque_limits_nm', [1e308] * 3, 'torque_limits_nm must be > 0 and <= 10000'),
    ('observer', 'gamma', 1e308, 'gamma must be > 0 and <= 100'),
    ('controller', 'proposed.kappa1', 1e308, 'proposed.kappa1 must be > 0 and <= 10000'),
    ('controller', 'proposed.psi2', 1e308, 'proposed.psi2 must be > 0 and <= 10000'),
    ('controller', 'torque_limits_nm', [1e308] * 3, 'torque_limits_nm must be > 0 and <= 10000'),
]


@pytest.mark.parametrize(('group', 'name', 'value', 'reason'), PROBED,
                         ids=[f'{g}:{n}={v!r}' for g, n, v, _ in PROBED])
def test_probed_values_are_rejected_at_the_set(
    group: str, name: str, value: Any, reason: str
) -> None:
    with pytest.raises(DomainError) as exc:
        GROUPS[group][1]({name: value})
    assert str(exc.value).startswith(reason)
