"""The lockstep protocol: step 0 waits for the run's nodes by name, one step per accepted
command from a fara controller, nothing after the end, re-publication of an unanswered state."""

from __future__ import annotations

import numpy as np

from fara_sim.command_sources import CommandSources
from fara_sim.core import PlantCore
from fara_sim.lockstep import Lockstep
from fara_sim.plant.config import PlantConfig
from fara_sim.plant.node_config import PlantNodeConfig

CTL = ('g1', '/fara_controller')
RUN = ['/fara_observer', '/fara_controller', '/fara_recorder', '/fara_run_gate']


def followed() -> CommandSources:
    s = CommandSources()
    s.update(1, 1, [CTL])
    return s


def test_viewers_cannot_stand_in_for_the_gate_node() -> None:
    cfg = PlantNodeConfig(min_subscribers=4, gate_node='fara_run_gate')
    step = Lockstep(followed())
    viewers = ['/fara_observer', '/fara_controller', '/rviz', '/foxglove_bridge']
    assert 'fara_run_gate' in step.gate(cfg, 4, viewers)  # four matched, but not ours
    assert 'fara_run_gate' in step.gate(cfg, 5, [*viewers, '/mine/fara_run_gate'])  # by full name
    assert not step.started
    assert 'matched' in step.gate(cfg, 5, [*viewers, '/fara_recorder', '/fara_run_gate'])
    assert step.gate(cfg, 6, [*viewers, '/fara_recorder', '/fara_run_gate']) is None
    assert step.started


def test_step_0_waits_for_every_reader_the_graph_shows_and_an_uncontested_command_topic() -> None:
    cfg = PlantNodeConfig(min_subscribers=0)
    sources = CommandSources()
    step = Lockstep(sources)
    assert step.gate(cfg, 1, ['/fara_observer', '/fara_controller']) is not None  # 1 unmatched
    sources.update(1, 1, [('g1', '/_NODE_NAME_UNKNOWN_')])
    assert 'fara controller' in step.gate(cfg, 2, ['/fara_observer', '/fara_controller'])
    sources.update(1, 1, [CTL])
    assert step.gate(cfg, 2, ['/fara_observer', '/fara_controller']) is None


def test_only_a_valid_command_from_a_followed_publisher_steps() -> None:
    cfg = PlantNodeConfig(stop_after_s=0.01)
    sources = followed()
    step = Lockstep(sources)
    assert step.on_command(True, cfg, 0) == 'hold'  # before step 0
    step.gate(cfg, 0, [])
    assert step.on_command(True, cfg, 0) == 'step'
    assert step.on_command(False, cfg, 0) == 'rejected'
    sources.update(2, 2, [CTL, ('g2', '/ros2cli')])
    assert step.on_command(True, cfg, 0) == 'contested' and step.contested_commands == 1
    sources.update(1, 2, [CTL])
    assert step.on_command(True, cfg, 0) == 'step'
    assert step.on_command(True, cfg, 10_000_000) == 'hold'  # stop_after_s reached


def test_an_unanswered_state_is_republished_once_per_timeout() -> None:
    cfg = PlantNodeConfig(command_timeout_s=0.1)
    step = Lockstep(followed())
    assert not step.due_republish(cfg, 0, 10**9)  # not started
    step.gate(cfg, 0, [])
    step.published(0)
    assert not step.due_republish(cfg, 0, 50_000_000)
    assert step.due_republish(cfg, 0, 150_000_000) and step.timeouts == 1
    step.published(150_000_000)
    assert not step.due_republish(cfg, 0, 200_000_000)


def test_the_core_never_steps_on_a_rejected_or_contested_command() -> None:
    core = PlantCore(PlantConfig(), PlantNodeConfig(mode='lockstep'))
    core.sources.update(1, 1, [CTL])
    core.lockstep.gate(core.node_config, 0, [])
    assert core.command([1.0, 2.0, 3.0], 0) == 'step'
    assert core.command([float('nan'), 0.0, 0.0], 1) == 'rejected'
    assert core.command(None, 2) == 'rejected'  # bytes of no Float64MultiArray
    assert core.rejected_commands == 2
    core.sources.update(2, 2, [CTL, ('g2', '/intruder')])
    assert core.command([0.0, 0.0, 0.0], 3) == 'contested'
    np.testing.assert_array_equal(core.held_nm, [1.0, 2.0, 3.0])  # the foreign one not held
    realtime = PlantCore(PlantConfig(), PlantNodeConfig(mode='realtime'))
    realtime.sources.update(2, 2, [CTL, ('g2', '/intruder')])
    assert realtime.command([0.5, 0.5, 0.5], 0) == 'hold'  # a robot drives on; counted
