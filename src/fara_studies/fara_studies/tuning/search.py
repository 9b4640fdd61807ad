"""One gain search: a law variant in one condition, an Optuna multi-objective TPE sampler
driven ask-tell (no ROS import).

Why this optimiser: the problem has two objectives that span decades, 3 to 8 mixed
continuous, log-scaled and categorical dimensions (NFTSMC's q/p), a budget of a few hundred
closed-loop runs, runs evaluated in parallel batches, and infeasible regions (gains that do
not converge). Optuna's TPESampler handles all of these natively: multi-objective TPE (MOTPE)
is built for small budgets of expensive evaluations, log and categorical dimensions are
first-class, ``constant_liar`` keeps a batch of pending trials diverse, trial constraints
rank non-converged runs below converged ones, and with a seed the sampler is deterministic
for the same sequence of asks and tells. NSGA-II (pymoo, or Optuna's) needs populations and
generations that 200 evaluations cannot pay for; CMA-ES is single-objective, so a front would
need one search per weighting.

Determinism: a search asks a batch of a fixed size, the batch is run (anywhere, in any order),
and the results are told back in the order they were asked; the sampler's seed comes from the
study seed, the law, the observer choice and the condition (not from which other laws run).

What the optimiser is told: ``(log10 RMSE, log10 chattering)`` (both objectives span decades;
TPE's hypervolume-based split would otherwise see only the largest values); a run with
non-finite objectives, or that raised, is told :data:`PENALTY` (worse than any finite run).
A run that did not converge is infeasible (``Trial.set_constraint``), graded by how far it
missed (:func:`violation`), so the sampler ranks it below every converged run and learns the
way back.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math
from typing import Any
import warnings
import zlib

import numpy as np

from fara_controller.laws import LAWS
from fara_studies.common import LAW_NAMES
from fara_studies.metrics import CONVERGED_RAD
from fara_studies.tuning.conditions import CONDITIONS
from fara_studies.tuning.space import Dimension

PENALTY = (3.0, 9.0)
"""log10 objectives told for a run without finite ones (1e3 rad, 1e9 N m per step)."""
MISSED = 10.0
"""Constraint violation of a run without a finite error (log10 of 1e7 rad / 1e-3 rad)."""
FLOOR = 1e-15
"""Objectives are floored here before the log (a zero chattering is possible)."""


def own_observer(law: str) -> bool:
    """True if the law's own torque includes the observer term (``use_observer: false``
    removes it); a law without it gets it as ``RunSpec.observer_term``."""
    return LAWS[law].uses_observer


@dataclass(frozen=True)
class Variant:
    """A law with or without the observer term."""

    law: str
    observer: bool

    @property
    def label(self) -> str:
        """The variant's identifier in records and results.json (``ctc + observer``)."""
        return f'{self.law} + observer' if self.observer else self.law

    @property
    def name(self) -> str:
        """What the report and the figures call it (``PD + observer``)."""
        law = LAW_NAMES.get(self.law, self.law)
        return f'{law} + observer' if self.observer else law

    @property
    def control(self) -> dict[str, Any]:
        """Controller overrides that select the variant."""
        return {'use_observer': False} if own_observer(self.law) and not self.observer \
            else {}

    @property
    def observer_term(self) -> bool:
        """RunSpec.observer_term: the observer given to a law that has none of its own."""
        return self.observer and not own_observer(self.law)


def variants(laws: Sequence[str]) -> list[Variant]:
    """Every law of ``laws`` with and without the observer, its configured variant first."""
    out = []
    for law in laws:
        first = own_observer(law)
        out += [Variant(law, first), Variant(law, not first)]
    return out


def search_seed(seed: int, variant: Variant, condition: str) -> int:
    """The sampler seed of one search (independent of the other searches of the study)."""
    spec = LAWS[variant.law]  # the built-in laws' orders are 0-3; another law: its name's crc
    key = spec.order if spec.order is not None else 1000 + zlib.crc32(spec.name.encode())
    ss = np.random.SeedSequence([seed, key, int(variant.observer), CONDITIONS.index(condition)])
    return int(ss.generate_state(1)[0])


def objectives(record: dict[str, Any]) -> tuple[float | None, float | None, bool]:
    """(worst-joint RMSE in rad, worst-joint chattering in N m per step, converged) of a
    record; None where the run gave no finite value."""
    def worst(key: str) -> float | None:
        values = record.get(key)
        if not values or any(v is None or not math.isfinite(v) for v in values):
            return None
        return float(max(values))

    rmse, chat = worst('rmse_rad'), worst('chattering_nm')
    converged = bool(record.get('converged')) and record.get('error') is None \
        and rmse is not None and chat is not None
    return rmse, chat, converged


class Search:
    """The ask-tell loop of one variant in one condition."""

    def __init__(self, variant: Variant, condition: str, dims: Sequence[Dimension], seed: int,
                 n_startup: int) -> None:
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self.variant, self.condition, self.dims = variant, condition, list(dims)
        self.seed = search_seed(seed, variant, condition)
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', optuna.exceptions.ExperimentalWarning)
            sampler = optuna.samplers.TPESampler(
                seed=self.seed, multivariate=True, constant_liar=True,
                n_startup_trials=n_startup)
        self.study = optuna.create_study(directions=['minimize', 'minimize'], sampler=sampler)
        self.asked = 0

    @property
    def name(self) -> str:
        return f'{self.variant.label} / {self.condition}'

    def ask(self, n: int) -> list[tuple[Any, dict[str, Any]]]:
        """``n`` new trials and their points (``{dimension: value}``), in asking order."""
        import optuna

        out = []
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', optuna.exceptions.ExperimentalWarning)
            for _ in range(n):
                trial = self.study.ask()
                point: dict[str, Any] = {}
                for d in self.dims:
                    if d.choices:
                        point[d.name] = trial.suggest_categorical(d.name, list(d.choices))
                    else:
                        point[d.name] = trial.suggest_float(d.name, d.low, d.high, log=d.log)
                out.append((trial, point))
                self.asked += 1
        return out

    def tell(self, trial: Any, record: dict[str, Any]) -> None:
        """Tell one finished run (in asking order)."""
        import optuna

        rmse, chat, converged = objectives(record)
        if rmse is None or chat is None:
            values = list(PENALTY)
        else:
            values = [math.log10(max(rmse, FLOOR)), math.log10(max(chat, FLOOR))]
        trial.set_constraint('converged', violation(record, converged))
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', optuna.exceptions.ExperimentalWarning)
            self.study.tell(trial, values)


def violation(record: dict[str, Any], converged: bool) -> float:
    """The constraint told for a run: 0 if it converged, else how far it missed, at least
    1e-3: ``log10(max |e| over the window / 1e-3 rad)`` (the largest joint), or
    :data:`MISSED` without a finite error."""
    if converged:
        return 0.0
    err = record.get('max_abs_error_rad')
    if not err or any(v is None or not math.isfinite(v) for v in err):
        return MISSED
    return min(MISSED, max(1e-3, math.log10(max(max(err), 1e-300) / CONVERGED_RAD)))
