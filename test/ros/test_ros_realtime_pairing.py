"""A short realtime run (newest pairing) against the offline loop's realtime-pairing mode."""

from __future__ import annotations

import numpy as np
import pytest
from ros_support import StateCollector

from fara_common.ros.ros_params import to_overrides
from fara_controller.nodes.controller_node import ControllerNode
from fara_observer.nodes.observer_node import ObserverNode
from fara_sim.nodes.plant_node import PlantNode
from fara_studies.closed_loop import ClosedLoop
from fara_studies.run_config import load_run_config

CONTROL_S = 2.0
WINDOW_S = (1.0, 2.0)


@pytest.mark.ros
def test_realtime_run_tracks_like_the_offline_realtime_pairing(ros, record_property) -> None:
    cfg = load_run_config('proposed')
    probe = ros.node('probe')
    states = StateCollector(probe, 'joint_states')
    references = StateCollector(probe, 'reference')
    ctl = ros.add(ControllerNode(context=ros.context,
                                 parameter_overrides=to_overrides(cfg.raw['controller'])))
    ros.add(ObserverNode(context=ros.context,
                         parameter_overrides=to_overrides(cfg.raw['observer'])))
    ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
        {**cfg.raw['plant'], 'mode': 'realtime', 'publish_truth': False})))
    n = int(CONTROL_S * 1000)
    assert ros.spin_until(lambda: references.count() >= n, 60.0)
    assert ctl.core.pairing == 'newest'

    refs = references.stamps()
    t0 = refs[0]
    acted = [ns for ns in refs if ns in states.by_ns]
    t = (np.array(acted) - t0) / 1e9
    e = states.field(0, acted) - references.field(0, acted)
    w = (t >= WINDOW_S[0]) & (t < WINDOW_S[1])
    ros_rms = np.sqrt(np.mean(e[w] ** 2, axis=0))
    span = [ns for ns in states.stamps() if t0 <= ns <= refs[-1]]
    fraction = len(refs) / len(span)

    off = ClosedLoop(cfg.plant, cfg.observer, cfg.controller, 1, 1).run(WINDOW_S[1])
    wo = off.t_s >= WINDOW_S[0]
    off_rms = np.sqrt(np.mean((off.q_rad[wo] - off.q_ref_rad[wo]) ** 2, axis=0))
    ages = ctl.core.max_age_ns / 1e6
    print(f'realtime RMS {ros_rms}, offline (1, 1) RMS {off_rms}, states acted on '
          f'{fraction:.3f}, stale steps {ctl.core.stale_estimate_steps}, max age {ages} ms')
    record_property('realtime_rms', ros_rms.tolist())
    record_property('acted_fraction', fraction)
    # Loose, because this 2-core machine is shared: measured here 1e-7 .. 7e-5 rad RMS (2-30x
    # the offline prediction) on a quiet loop, up to 1e-3 when the observer stalled for 0.1 s
    # (its term dropped as stale, the law then tracks as without observer, README ~1e-3).
    # What must hold whatever the load: the arm tracks (RMS far below the reference
    # amplitudes of 0.2-0.5 rad and the initial 0.1 rad error), no non-finite step, and the
    # offline prediction itself is the observer-based law's.
    assert fraction > 0.3
    assert (ros_rms < 1e-2).all()
    assert (off_rms < 1e-5).all()
    assert ctl.core.controller.counters.non_finite == 0
