"""The plant's /diagnostics status: levels that mean something (diagnostic_updater style)."""

from __future__ import annotations

from fara_sim.plant_status import (
    ERROR,
    OK,
    STALLED_S,
    WARN,
    Counters,
    LoopState,
    PlantHealth,
)


def counters(**kw: object) -> Counters:
    base: dict[str, object] = dict(mode='realtime', steps=100, rejected_commands=0, timeouts=0,
                                   non_finite_states=0, command_publishers=1)
    base.update(kw)
    return Counters(**base)  # type: ignore[arg-type]


def loop(**kw: object) -> LoopState:
    base: dict[str, object] = dict(stretches=0, stretched_ns=0, max_late_ns=200_000,
                                   since_last_tick_ns=500_000, running=True)
    base.update(kw)
    return LoopState(**base)  # type: ignore[arg-type]


def test_ok_and_the_documented_keys() -> None:
    r = PlantHealth().report(counters(), loop())
    assert r.level == OK and r.message == 'ok'
    assert r.values == {
        'mode': 'realtime', 'steps': '100', 'rejected_commands': '0', 'timeouts': '0',
        'non_finite_states': '0', 'command_publishers': '1', 'foreign_command_publishers': '0',
        'foreign_command_nodes': 'none', 'contested_commands': '0', 'safe_torque_active': 'False',
        'stretches': '0', 'stretched_s': '0.000', 'max_late_ms': '0.200', 'loop_priority': '0',
        'pacing': 'thread', 'loop': 'running'}
    lockstep = PlantHealth().report(counters(mode='lockstep'))
    assert lockstep.level == OK and 'loop' not in lockstep.values


def test_errors_dead_loop_second_publisher_non_finite_states() -> None:
    r = PlantHealth().report(counters(), loop(running=False, error='ValueError: math domain'))
    assert r.level == ERROR and r.values['loop'] == 'dead: ValueError: math domain'
    assert r.message.startswith('realtime loop died: ValueError')
    r = PlantHealth().report(counters(command_publishers=2), loop())
    assert r.level == ERROR and '2 publishers on the command topic' in r.message
    r = PlantHealth().report(counters(), loop(since_last_tick_ns=int(2 * STALLED_S * 1e9)))
    assert r.level == ERROR and r.values['loop'] == 'stalled'


def test_events_raise_the_level_only_while_they_happen() -> None:
    h = PlantHealth()
    assert h.report(counters(non_finite_states=3), loop()).level == ERROR
    assert h.report(counters(non_finite_states=3), loop()).level == OK  # no new refusal
    assert h.report(counters(non_finite_states=4), loop()).level == ERROR
    r = h.report(counters(non_finite_states=4), loop(stretches=2, stretched_ns=30_000_000))
    assert r.level == WARN and 'fell behind 2 times' in r.message
    assert r.values['stretched_s'] == '0.030'
    assert h.report(counters(non_finite_states=4), loop(stretches=2)).level == OK
    r = h.report(counters(non_finite_states=4, rejected_commands=5), loop(stretches=2))
    assert r.level == WARN and '5 invalid commands rejected' in r.message


def test_safe_torque_warns_and_the_most_severe_reason_comes_first() -> None:
    r = PlantHealth().report(counters(safe_torque_active=True), loop())
    assert r.level == WARN and r.values['safe_torque_active'] == 'True'
    r = PlantHealth().report(counters(safe_torque_active=True, command_publishers=2), loop())
    assert r.level == ERROR and r.message.index('publishers') < r.message.index('safe torque')


def test_a_foreign_command_publisher_is_an_error_while_matched_and_when_it_came() -> None:
    """One that came and went between two reports still raises one ERROR (it counts); one
    matched now keeps the level at ERROR; lockstep commands dropped for it are an ERROR."""
    h = PlantHealth()
    r = h.report(counters(foreign_command_publishers=1))
    assert r.level == ERROR and '1 publishers on the command topic that are not' in r.message
    assert r.values['foreign_command_publishers'] == '1'
    assert h.report(counters(foreign_command_publishers=1)).level == OK  # gone, counted
    assert h.report(counters(foreign_command_publishers=1, contested=True)).level == ERROR
    r = h.report(counters(foreign_command_publishers=1, contested_commands=2))
    assert r.level == ERROR and '2 commands dropped' in r.message
    assert h.report(counters(foreign_command_publishers=1, contested_commands=2)).level == OK
