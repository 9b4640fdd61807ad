"""The activation rule of several controller nodes on one command topic."""

from __future__ import annotations

from fara_controller.activation import ACTIVATING, ACTIVE, STANDBY, Activation, split_publishers


def test_newer_activation_wins_and_the_old_one_says_so() -> None:
    old, new = Activation('fara_proposed', True, False), Activation('fara_smc', False, False)
    assert old.publishing and not new.has_publisher
    assert old.tick(1) is None  # alone
    assert new.request(True) == 'fara_smc: activating'
    assert new.has_publisher and not new.publishing  # lockstep: never two answering
    assert new.tick(2, ['fara_proposed']) is None
    line = old.tick(2, ['fara_smc'])
    assert line is not None and 'going standby' in line and old.state == STANDBY
    assert 'active' in new.tick(1) and new.publishing


def test_realtime_activation_overlaps_instead_of_leaving_a_gap() -> None:
    new = Activation('fara_smc', False, True)
    new.request(True)
    assert new.state == ACTIVE  # publishes at once; the old one yields at its next tick
    assert new.tick(2, ['fara_proposed']) is None and new.publishing


def test_in_realtime_the_old_controller_yields_only_once_the_new_one_publishes() -> None:
    """The old one yielded as soon as the new one's publisher existed, before that was ready
    to publish: half the switches on a loaded machine left 8 to 23 ms without a command."""
    old = Activation('fara_proposed', True, True)
    assert old.tick(1) is None  # alone
    for _ in range(20):  # the new one's publisher is there, it does not publish yet
        assert old.tick(2, ['fara_smc'], publishing=False) is None and old.publishing
    line = old.tick(2, ['fara_smc'], publishing=True)
    assert line is not None and 'going standby' in line and old.state == STANDBY
    lockstep = Activation('fara_proposed', True, False)  # lockstep: yields on sight (the new
    lockstep.tick(1)  # one waits until it is alone, the plant waits for a command)
    assert 'going standby' in lockstep.tick(2, ['fara_smc'], publishing=False)


def test_two_started_together_both_stay_and_warn_once() -> None:
    a = Activation('fara_smc', True, False)
    line = a.tick(2, ['outside'])
    assert line is not None and 'staying active' in line
    assert a.tick(2, ['outside']) is None and a.publishing  # warned once
    assert a.tick(1) is None and a.tick(2, ['fara_nftsmc']) is not None  # then it yields
    assert a.state == STANDBY


def test_standby_request_and_idempotence() -> None:
    a = Activation('fara_smc', True, False)
    assert a.request(True) is None
    assert a.request(False) == 'fara_smc: standby (requested)' and not a.has_publisher
    assert a.tick(5) is None and a.state == STANDBY
    a.request(True)
    assert a.state == ACTIVATING


def test_only_fara_controllers_count_a_foreign_publisher_is_neither() -> None:
    controllers, foreign = split_publishers(
        ['/fara_smc', '/teleop', '/my_law', '/_NODE_NAME_UNKNOWN_', '/_ros2cli_1234',
         '/evil/fara_controller'], ['my_law'])
    assert controllers == ['/fara_smc', '/my_law']  # by name, or as it shares its time origin
    # e.g. ros2 topic pub; a controller's name in another namespace is another system's
    assert foreign == ['/teleop', '/_ros2cli_1234', '/evil/fara_controller']
    assert split_publishers(['/robot1/fara_smc', '/fara_smc'], namespace='/robot1') == (
        ['/robot1/fara_smc'], ['/fara_smc'])
    a = Activation('fara_proposed', True, False)
    assert a.tick(1) is None  # alone among controllers: a foreign publisher never counts
    assert a.tick(1 + len(controllers[:0])) is None and a.publishing


def test_a_new_activation_publishes_only_once_its_publishers_are_ready() -> None:
    """Ready: each new publisher has matched every reader the graph shows (the recorder's):
    before that its first commands and references would be lost to the bag."""
    lockstep = Activation('fara_smc', False, False)
    lockstep.request(True)
    assert lockstep.tick(1, ready=False) is None and lockstep.state == ACTIVATING
    assert lockstep.tick(1, ready=True) is not None and lockstep.publishing
    realtime = Activation('fara_smc', False, True)
    realtime.request(True)
    assert realtime.state == ACTIVE and not realtime.publishing  # at once, once ready
    realtime.tick(2, ready=False)
    assert not realtime.publishing
    realtime.tick(2, ready=True)
    assert realtime.publishing
    assert Activation('fara_proposed', True, True).publishing  # started active: as before
