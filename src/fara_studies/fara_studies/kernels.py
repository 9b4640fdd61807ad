"""Compile every kernel once, into the cache (:mod:`fara_common.compiled`), so that no node, run,
study or test compiles: ``python -m fara_studies.kernels``.

``scripts/setup.sh`` runs it after installing the packages (about 20 s on a fresh clone of this
2-core machine; nothing when the cache is current). Without it every kernel still compiles
where it is first used: a node at its start, a loop at its first run.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from fara_common.compiled import cache_dir
from fara_common.model import RobotModel
from fara_common.trajectory import CosineReference
from fara_controller.laws import LAWS, make_law, proposed
from fara_sim.core import PlantCore
from fara_sim.plant.node_config import PlantNodeConfig
from fara_studies.closed_loop import ClosedLoop
from fara_studies.run_config import load_run_config


def compile_all() -> None:
    """Use every kernel with the argument types the suite uses."""
    base = load_run_config()
    for name in LAWS:  # the offline loop with each law, lockstep and with loop delays
        cfg = load_run_config(name)
        ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(0.002, truth=True)
        ClosedLoop(cfg.plant, cfg.observer, cfg.controller, 1, 1).run(0.002)
        law = make_law(name)
        law.command(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)))  # rows (metrics)
    values = make_law('proposed').gain_values
    proposed.terms_rows(values, np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3, 6)))
    core = PlantCore(base.plant, PlantNodeConfig(mode='realtime'))  # the node's own calls
    core.safe_torque_nm()
    core.truth_nm()
    model = RobotModel()
    z = np.zeros(3)
    model.mass_matrix(z), model.gravity(z), model.forward_dynamics(z, z, z)
    CosineReference().sample_many(np.zeros(2))


def main() -> int:
    start = time.perf_counter()
    compile_all()
    print(f'fara: kernels ready in {cache_dir()} ({time.perf_counter() - start:.1f} s)',
          file=sys.stderr)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
