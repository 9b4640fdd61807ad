"""The measurements behind the ceilings of fara_common/limits.py (run by hand, not a test).

    .venv/bin/python bench/param_ceilings.py

Offline loop (ideal sensing, h = 1 ms, the shipped configuration), one parameter changed at a
time, the declared bounds bypassed (the values are above the ceilings): whether
the run stays finite, the largest |psi_hat| (N m) and the largest |q|, |qd| reached. An
estimate that diverges shows as max |psi_hat| at the observer's ``max_estimate_nm`` bound
(1000 N m): beyond it the estimate is never published and the observer re-initialises.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar
import warnings

import numpy as np

from fara_controller.config import controller_setup
from fara_observer.config import observer_setup
from fara_observer.observer import ObserverGains
from fara_sim.plant.config import PlantConfig
from fara_sim.plant.node_config import plant_config
from fara_studies.closed_loop import ClosedLoop

T = TypeVar('T')


def unchecked(config: T, **changes: Any) -> T:
    """``config`` with ``changes`` applied past its declared bounds (measurement only)."""
    for name, value in changes.items():
        object.__setattr__(config, name, value)
    return config


def run(duration_s: float, plant: PlantConfig | None = None,
        gains: ObserverGains | None = None) -> str:
    setup = observer_setup({})
    if gains is not None:
        setup = dataclasses.replace(setup, gains=gains)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        r = ClosedLoop(plant or plant_config({}), setup, controller_setup({})).run(duration_s)
    arrays = (r.tau_nm, r.q_rad, r.qd_rad_s, r.psi_hat_nm)
    if not all(np.isfinite(a).all() for a in arrays):
        return 'NON-FINITE'
    return (f'finite, max |psi_hat| {np.abs(r.psi_hat_nm).max():.3g} N m, '
            f'max |q| {np.abs(r.q_rad).max():.3g} rad, max |qd| {np.abs(r.qd_rad_s).max():.3g} '
            'rad/s')


def main() -> None:
    print('observer gains, 1 s each:')
    for name in ('xi1', 'xi2', 'gamma'):
        for value in (100.0, 300.0, 1000.0, 3000.0):
            gains = unchecked(ObserverGains(), **{name: value})
            print(f'  {name} = {value:g}: {run(1.0, gains=gains)}')
    gains = unchecked(ObserverGains(), xi1=100.0, xi2=100.0, gamma=100.0)
    print(f'  all three = 100: {run(1.0, gains=gains)}')
    print('disturbance amplitude (every joint), 5 s each:')
    for a in (100.0, 300.0, 1000.0):
        plant = unchecked(PlantConfig(), disturbance_amplitude_nm=[a] * 3)
        print(f'  a = {a:g} N m: {run(5.0, plant=plant)}')


if __name__ == '__main__':
    main()
