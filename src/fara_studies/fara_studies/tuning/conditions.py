"""The tuning study's conditions and the samples each evaluation runs on (no ROS import).

- ``ideal`` (the paper's): exact sensing, exact rigid-body model, the paper's friction and
  disturbance, q0 = 0.1 rad per joint (the suite's plant default). Nothing is random, so every
  search evaluation runs this one setting. Its held-out samples vary what the search held
  fixed, the initial offset: ``q0 ~ U(-HOLDOUT_Q0_RAD, HOLDOUT_Q0_RAD)`` per joint.
- ``realistic``: ENCODER_BITS-bit encoders with the velocity by backward difference,
  COMMAND_DELAY_STEPS sample of command delay, and per evaluation a model error drawn from the
  robustness study's distribution (:data:`fara_studies.robustness.RANGES`, per joint:
  mass_error ~ U(-0.3, 0.3) of each true link, Coulomb ~ U(0, 0.5) N m, viscous ~
  U(0, 5) N m s/rad; the disturbance stays the paper's (4, 5, 6) sin t N m). Evaluation k of
  every search runs sample k of the search stream (so the laws are compared on the same
  models); the held-out samples come from another stream that no search evaluation used.

Sample i of stream ``s`` is drawn from ``numpy.random.default_rng([seed, s, i])``; the drawn
values go into the run's spec, so a record is reproducible from its spec wherever it ran. The
intervals' bootstrap draws from ``[seed, BOOTSTRAP_STREAM, condition]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fara_studies.robustness import RANGES

CONDITIONS = ('ideal', 'realistic')
ENCODER_BITS = 20
COMMAND_DELAY_STEPS = 1
HOLDOUT_Q0_RAD = 0.2
SEARCH_STREAM, HOLDOUT_STREAM, HOLDOUT_Q0_STREAM, BOOTSTRAP_STREAM = 0, 1, 2, 3
HOLDOUT_PREFIX = 'held-out '


@dataclass(frozen=True)
class Sample:
    """What one run of a condition changes: plant overrides and the command delay."""

    label: str
    """``nominal``, ``search k`` or ``held-out j``."""
    seed: list[int]
    """The seed sequence it was drawn from (empty: nothing drawn)."""
    plant: dict[str, Any] = field(default_factory=dict)
    command_delay_steps: int = 0


def _model(seed: int, stream: int, i: int) -> dict[str, list[float]]:
    rng = np.random.default_rng([seed, stream, i])
    out = {}
    for name in ('mass_error', 'coulomb_nm', 'viscous_nms'):
        lo, hi = RANGES[name]
        out[name] = [float(v) for v in rng.uniform(lo, hi, 3)]
    return out


def _sensing(condition: str) -> tuple[dict[str, Any], int]:
    if condition == 'ideal':
        return {}, 0
    if condition == 'realistic':
        return {'encoder_bits': ENCODER_BITS}, COMMAND_DELAY_STEPS
    raise ValueError(f'unknown condition {condition!r}')


def nominal(condition: str) -> Sample:
    """The condition without any draw (realistic: exact model, the paper's friction)."""
    plant, delay = _sensing(condition)
    return Sample('nominal', [], plant, delay)


def search_sample(condition: str, seed: int, k: int) -> Sample:
    """What search evaluation ``k`` (of every law) runs on."""
    plant, delay = _sensing(condition)
    if condition == 'ideal':
        return Sample(f'search {k}', [], plant, delay)
    return Sample(f'search {k}', [seed, SEARCH_STREAM, k],
                  {**plant, **_model(seed, SEARCH_STREAM, k)}, delay)


def holdout_sample(condition: str, seed: int, j: int) -> Sample:
    """Held-out sample ``j``: never run by a search evaluation."""
    plant, delay = _sensing(condition)
    if condition == 'ideal':
        rng = np.random.default_rng([seed, HOLDOUT_Q0_STREAM, j])
        q0 = [float(v) for v in rng.uniform(-HOLDOUT_Q0_RAD, HOLDOUT_Q0_RAD, 3)]
        return Sample(f'{HOLDOUT_PREFIX}{j}', [seed, HOLDOUT_Q0_STREAM, j], {'q0_rad': q0},
                      delay)
    return Sample(f'{HOLDOUT_PREFIX}{j}', [seed, HOLDOUT_STREAM, j],
                  {**plant, **_model(seed, HOLDOUT_STREAM, j)}, delay)


def holdout_index(label: str) -> int | None:
    """j of a held-out sample's label (``held-out j``), None for another label."""
    if not label.startswith(HOLDOUT_PREFIX):
        return None
    try:
        return int(label[len(HOLDOUT_PREFIX):])
    except ValueError:
        return None


def describe(condition: str) -> str:
    """One sentence for the report."""
    if condition == 'ideal':
        return ('exact sensing, exact rigid-body model, the paper\'s friction and disturbance, '
                'q0 = 0.1 rad; held-out: the same from q0 ~ U(-0.2, 0.2) rad per joint')
    return (f'{ENCODER_BITS}-bit encoders (differenced velocity), {COMMAND_DELAY_STEPS} '
            'sample of command delay, per evaluation mass_error ~ U(-0.3, 0.3), Coulomb ~ '
            'U(0, 0.5) N m, viscous ~ U(0, 5) N m s/rad per joint (the robustness study\'s '
            'ranges), the paper\'s disturbance; held-out: model samples of a stream no search '
            'evaluation used')
