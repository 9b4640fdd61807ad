"""Who commands the plant: every publisher its command subscription matched, named by the
graph; anything but a fara controller contests the topic and counts as foreign."""

from __future__ import annotations

from fara_common.contract import UNKNOWN_NODE
from fara_sim.command_sources import CommandSources

CTL = ('g1', '/fara_controller')


def test_a_fara_controller_alone_is_followed() -> None:
    s = CommandSources()
    s.update(1, 1, [CTL])
    assert s.followed == ['/fara_controller'] and not s.contested and s.foreign == 0


def test_a_foreign_node_contests_while_matched_and_counts_once_gone() -> None:
    s = CommandSources()
    s.update(1, 1, [CTL])
    s.update(2, 2, [CTL, ('g2', '/teleop')])
    assert s.contested and s.foreign == 1 and 'teleop' in s.describe()
    s.update(1, 2, [CTL])  # it left
    assert not s.contested and s.foreign == 1


def test_an_unnamed_publisher_contests_until_named() -> None:
    s = CommandSources()
    s.update(2, 2, [CTL, ('g2', f'/{UNKNOWN_NODE}')])
    assert s.contested and s.unnamed and s.foreign == 0  # may still be a controller
    s.update(2, 2, [CTL, ('g2', '/fara_smc')])  # the graph names it: a law switch
    assert not s.contested and s.foreign == 0 and s.followed == ['/fara_controller', '/fara_smc']


def test_a_publisher_gone_before_it_was_named_is_foreign() -> None:
    # `ros2 topic pub --once`: matched, sent, gone, the graph never named its node
    s = CommandSources()
    s.update(1, 1, [CTL])
    s.update(2, 2, [CTL, ('g2', f'/{UNKNOWN_NODE}')])
    s.update(1, 2, [CTL])
    assert not s.contested and s.foreign == 1


def test_a_match_the_graph_never_showed_is_foreign() -> None:
    s = CommandSources()
    s.update(1, 1, [CTL])
    s.update(2, 2, [CTL])  # matched before the graph showed it
    assert s.contested  # two matched, one controller known
    s.update(1, 2, [CTL])
    assert not s.contested and s.foreign == 1


def test_a_controller_s_name_in_another_namespace_is_foreign() -> None:
    """Identity is the node name in the plant's namespace: /evil/fara_controller is another
    system's, /robot1/fara_proposed is followed by a plant in /robot1."""
    s = CommandSources()
    s.update(2, 2, [CTL, ('g2', '/evil/fara_controller')])
    assert s.contested and s.foreign == 1
    s = CommandSources(namespace='/robot1')
    s.update(1, 1, [('g1', '/robot1/fara_proposed')])
    assert s.followed and not s.contested


def test_only_the_named_sources_are_followed() -> None:
    """fara run names its own controller nodes: a fara_smc it did not start is foreign."""
    s = CommandSources(names={'fara_controller'})
    s.update(2, 2, [CTL, ('g2', '/fara_smc')])
    assert s.contested and s.foreign == 1 and 'fara_smc' in s.describe()
