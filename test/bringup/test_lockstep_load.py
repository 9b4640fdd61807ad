"""Lockstep stays deterministic whatever the load (issue 8): with both cores busy, and with
callbacks delayed past the plant's wall-clock ``command_timeout_s`` (so the plant re-publishes
states and the observer re-sends estimates), the bag holds the offline loop's trajectory to
the last bit. (The delayed-callback run uses the smallest timeout the plant accepts, 1 ms, so
re-publishes happen often; the production value is 0.1 s.)

Why it holds (checked here, not assumed): the only wall-clock timeout in lockstep is the
plant's ``command_timeout_s``, and all it does is re-publish state k with its stamp; the
observer answers a repeated stamp with its last estimate without updating, the controller acts
on each stamp once (exact pairing: state k with estimate k), and the plant steps only on a
command. Estimate staleness is judged on stamps, not wall time. ``fara run``'s own
``STALL_S`` ends a run that stalls, loudly; it never changes a state.
"""

from __future__ import annotations

import os
from pathlib import Path
import random
import subprocess
import sys
import time

import numpy as np
import pytest

from fara_analysis.bag import read_bag
from fara_bringup.bringup import RunRequest, run
from fara_bringup.domains import lease_domain
from fara_studies.closed_loop import ClosedLoop
from fara_studies.run_config import load_run_config

DURATION_S = 1.0


def offline(law: str, duration_s: float):
    cfg = load_run_config(law)
    return ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(duration_s)


def assert_bit_exact(bag: Path, law: str, duration_s: float) -> None:
    data = read_bag(bag)
    ref = offline(law, duration_s)
    n = ref.t_s.size
    assert len(data.joint_states) == n + 1  # states 0..N, each once
    assert np.array_equal(data.q[:n], ref.q_rad)  # not "close": equal
    assert np.array_equal(data.reference.effort[:n], ref.tau_nm)


def start_hogs() -> list[subprocess.Popen]:
    """One busy-looping process per core (the machine's two cores fully taken)."""
    return [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
            for _ in range(os.cpu_count() or 2)]


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('processes', [False, True], ids=['in-process', 'processes'])
def test_lockstep_is_bit_exact_with_every_core_busy(tmp_path: Path, processes: bool) -> None:
    hogs = start_hogs()
    try:
        time.sleep(0.5)
        with lease_domain() as lease:
            run(RunRequest('nftsmc', 'lockstep', DURATION_S, tmp_path / 'bag',
                           domain_id=lease.domain_id), processes=processes)
        assert all(h.poll() is None for h in hogs)  # they were busy all along
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    assert_bit_exact(tmp_path / 'bag', 'nftsmc', DURATION_S)


@pytest.mark.ros
@pytest.mark.slow
def test_lockstep_is_bit_exact_with_callbacks_delayed_past_the_command_timeout(
        tmp_path: Path, monkeypatch) -> None:
    from fara_common.cdr import stamp_ns
    from fara_controller.nodes.controller_node import ControllerNode
    from fara_observer.nodes.observer_node import ObserverNode
    from fara_sim.nodes.plant_node import PlantNode

    rng = random.Random(8)
    # The smallest command timeout the plant accepts, so that its watchdog (every 10 ms) fires
    # often: one executor runs everything here, and a timer that expired during a callback
    # does not always run before the command that callback published.
    timeout_s = 0.001
    seen: dict[str, list[int]] = {'controller': [], 'observer': []}

    def delayed(original, who: str, long_every: int):
        def callback(self, msg):  # the nodes subscribe raw: msg is the CDR bytes
            ns = stamp_ns(msg)
            seen[who].append(ns)
            k = len(seen[who])
            # mostly a little late, now and then longer than the plant's command timeout
            time.sleep(0.03 if k % long_every == 0 else rng.uniform(0.0, 2 * timeout_s))
            return original(self, msg)
        return callback

    monkeypatch.setattr(ControllerNode, '_on_estimate',
                        delayed(ControllerNode._on_estimate, 'controller', 47))
    monkeypatch.setattr(ObserverNode, '_on_state', delayed(ObserverNode._on_state, 'observer', 43))
    publishes = []
    original_publish = PlantNode._publish_state
    monkeypatch.setattr(PlantNode, '_publish_state',
                        lambda self: (publishes.append(self.core.plant.time_ns),
                                      original_publish(self)))
    duration = 0.5
    with lease_domain() as lease:
        run(RunRequest('proposed', 'lockstep', duration, tmp_path / 'bag',
                       domain_id=lease.domain_id,
                       overrides={'plant': {'command_timeout_s': repr(timeout_s)}}))
    # the plant did re-publish states on its wall-clock timeout, and the nodes saw them again
    assert len(publishes) > len(set(publishes)) >= 501
    assert len(seen['observer']) > len(set(seen['observer']))
    assert_bit_exact(tmp_path / 'bag', 'proposed', duration)
