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


def started_core() -> PlantCore:
    core = PlantCore(PlantConfig(), PlantNodeConfig(mode='lockstep'))
    core.sources.update(1, 1, [CTL])
    core.lockstep.gate(core.node_config, 0, [])
    assert core.command([0.5, 0.5, 0.5], 0) == 'step'
    return core


def test_a_command_while_the_graph_names_a_new_publisher_waits_for_its_name() -> None:
    """A controller's publisher matched before the graph named it (fara_control starting):
    its command is kept, not dropped (the controller answers each state once, so a dropped
    command stalled the run for good), and taken once the graph names a fara controller."""
    core = started_core()
    core.sources.update(2, 2, [CTL, ('g2', '/_NODE_NAME_UNKNOWN_')])
    assert core.command([1.0, 2.0, 3.0], 1) == 'pending'
    assert core.settle(2) is None  # still unnamed: it waits
    np.testing.assert_array_equal(core.held_nm, [0.5, 0.5, 0.5])
    core.sources.update(2, 2, [CTL, ('g2', '/fara_smc')])
    assert core.settle(3) == 'step' and core.pending_nm is None
    np.testing.assert_array_equal(core.held_nm, [1.0, 2.0, 3.0])
    assert core.lockstep.contested_commands == 0 and core.settle(4) is None


def test_a_kept_command_is_dropped_when_the_publisher_turns_out_foreign() -> None:
    core = started_core()
    core.sources.update(2, 2, [CTL, ('g2', '/_NODE_NAME_UNKNOWN_')])
    assert core.command([1.0, 2.0, 3.0], 1) == 'pending'
    core.sources.update(2, 2, [CTL, ('g2', '/teleop')])  # named: not a fara controller
    assert core.settle(2) == 'contested' and core.lockstep.contested_commands == 1
    np.testing.assert_array_equal(core.held_nm, [0.5, 0.5, 0.5])  # never held
    assert core.command([1.0, 2.0, 3.0], 3) == 'contested'  # while it is matched


def test_a_kept_command_is_dropped_when_its_possible_sender_left_unnamed() -> None:
    """A match the graph never showed, gone again: the command may have been its."""
    core = started_core()
    core.sources.update(2, 2, [CTL])  # two matched, one shown
    assert core.command([1.0, 2.0, 3.0], 1) == 'pending'
    core.sources.update(1, 2, [CTL])  # it left before the graph showed it
    assert not core.sources.contested and core.sources.foreign == 1
    assert core.settle(2) == 'contested' and core.lockstep.contested_commands == 1
    np.testing.assert_array_equal(core.held_nm, [0.5, 0.5, 0.5])


def test_a_rejected_command_is_never_kept() -> None:
    core = started_core()
    core.sources.update(2, 2, [CTL, ('g2', '/_NODE_NAME_UNKNOWN_')])
    assert core.command([float('nan'), 0.0, 0.0], 1) == 'rejected'
    assert core.pending_nm is None and core.rejected_commands == 1
