"""The chattering levels at which the tuning study compares accuracy (no ROS import).

Accuracy alone favours gains that switch the torque by tens of N m every step; an actuator
pays for that. So every variant's best held-out RMSE is also taken among its points whose
held-out mean worst-joint chattering is at most a level (N m per step):

- ``unconstrained``: no bound;
- ``configured``: the proposed law's own chattering at its configured gains (Table 2 with our
  guard epsilon), the held-out mean of the proposed law + observer in that condition, i.e. "as
  smooth as the paper's law as printed" (none if that law was not run, or its configured gains
  did not converge on every held-out sample);
- ``cap``: ``--chattering-cap`` (default :data:`DEFAULT_CAP_NM`), the same in both conditions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fara_studies.common import Record, fmt
from fara_studies.tuning.conditions import holdout_index
from fara_studies.tuning.search import Variant

PROPOSED = Variant('proposed', True)
"""The paper's law as the paper runs it: its configured chattering is the first level."""
DEFAULT_CAP_NM = 1.0
"""Second level (N m per step): a torque that moves by at most 1 N m per 1 ms step on average.
One value for both conditions, an actuator's budget rather than a law's: below every
sliding-mode baseline at its configured gains (20-80 N m, docs/tuning.md) and between the
proposed law's configured chattering in the two conditions (0.05 ideal, 2.7 realistic)."""
UNCONSTRAINED, CONFIGURED, CAP = 'unconstrained', 'configured', 'cap'


@dataclass(frozen=True)
class Level:
    key: str
    nm: float | None
    """Bound on the held-out mean worst-joint chattering (N m per step); None: no bound (or,
    for ``configured``, not available)."""
    text: str
    per_sample: tuple[float, ...] = ()
    """For a level measured on the held-out samples (``configured``): its value on each of
    them, by sample index (``nm`` is their mean); the intervals redraw it with them."""

    @property
    def usable(self) -> bool:
        return self.key == UNCONSTRAINED or self.nm is not None

    def admits(self, chattering_nm: float) -> bool:
        return self.nm is None or chattering_nm <= self.nm

    @property
    def cap(self) -> float | np.ndarray | None:
        """The level as :data:`~.intervals.Cap` takes it."""
        return np.array(self.per_sample) if self.per_sample else self.nm


def configured_runs(records: Sequence[Record], condition: str) -> list[Record] | None:
    """The proposed law + observer's held-out reference runs in ``condition``, by held-out
    sample, or None (not run, a sample missing, or one did not converge or has no value)."""
    runs = {holdout_index(r['sample']): r for r in records if r.get('role') == 'reference'
            and r.get('condition') == condition and r.get('variant') == PROPOSED.label
            and holdout_index(r.get('sample', '')) is not None}
    if not runs or sorted(runs) != list(range(len(runs))):
        return None
    out = [runs[j] for j in range(len(runs))]
    if not all(r.get('converged') and r.get('chattering_worst_nm') is not None for r in out):
        return None
    return out


def configured_chattering(records: Sequence[Record], condition: str) -> float | None:
    """The proposed law + observer's held-out mean worst-joint chattering at its configured
    gains in ``condition`` (N m per step), or None (:func:`configured_runs`)."""
    runs = configured_runs(records, condition)
    return None if runs is None else float(np.mean([r['chattering_worst_nm'] for r in runs]))


def chattering_levels(records: Sequence[Record], condition: str, cap_nm: float
                      ) -> list[Level]:
    """The three levels of ``condition`` (module docstring), unconstrained first."""
    runs = configured_runs(records, condition)
    conf = configured_chattering(records, condition)
    if conf is not None and runs is not None:
        configured = Level(CONFIGURED, conf, f"<= {fmt(conf)} N m (the proposed law's "
                           'configured chattering)',
                           tuple(float(r['chattering_worst_nm']) for r in runs))
    else:
        configured = Level(CONFIGURED, None, "the proposed law's configured chattering (not "
                           'available: not run, or not converged on every held-out sample)')
    return [Level(UNCONSTRAINED, None, 'unconstrained'), configured,
            Level(CAP, cap_nm, f'<= {fmt(cap_nm)} N m (--chattering-cap)')]
