"""What a tuning study runs, from its options: :class:`Plan` (the variants, conditions, searched
dimensions and sizes, each run's spec, the references) and the helpers the study and its
report share: the objectives of a record (:func:`annotate`) and a search's front
(:func:`search_front`). No ROS import.
"""


from __future__ import annotations

import argparse
from collections.abc import Sequence
import dataclasses
import math
from typing import Any

from fara_controller.config import controller_setup
from fara_studies.common import Record
from fara_studies.run import RunSpec, run_config
from fara_studies.tuning import conditions as cond
from fara_studies.tuning import pareto
from fara_studies.tuning.levels import DEFAULT_CAP_NM
from fara_studies.tuning.search import Variant, objectives, variants
from fara_studies.tuning.space import Dimension, overrides, space

STUDY = 'tuning'
MAX_BUDGET = 10_000
MAX_SEEDS = 100
DEFAULT_SEEDS = 5
DEFAULT_HOLDOUT = 20


def conditions_list(text: str) -> tuple[str, ...]:
    """``'ideal,realistic'`` -> condition names (argparse type)."""
    names = tuple(n.strip() for n in text.split(',') if n.strip())
    bad = [n for n in names if n not in cond.CONDITIONS]
    if not names or bad or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(
            f'expected a comma-separated subset of {",".join(cond.CONDITIONS)}, got {text!r}')
    return names


def configured_gains(law: str, config_dir: str | None) -> dict[str, Any]:
    """The law's configured gains as a searched point (``q/p`` as ``'q/p'``)."""
    cfg = run_config(law, config_dir)
    gains = controller_setup(dict(cfg.raw['controller'], controller=law)).gains[law]
    values = {f.name: getattr(gains, f.name) for f in dataclasses.fields(gains)}
    if 'q' in values and 'p' in values:
        values['q/p'] = f'{values.pop("q")}/{values.pop("p")}'
    return values


def positive_nm(text: str) -> float:
    """argparse type: a chattering level in N m per step, > 0 and finite."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number (N m per step), got {text!r}') \
            from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f'expected a number > 0 (N m per step), got {text!r}')
    return v


def reference_label(law: str) -> str:
    return 'Table 2' if law == 'proposed' else 'default'


@dataclasses.dataclass
class Plan:
    """What the study runs, from its options."""

    variants: list[Variant]
    conditions: tuple[str, ...]
    dims: dict[str, list[Dimension]]
    budget: int
    batch: int
    holdout: int
    holdout_points: int
    seed: int
    duration_s: float
    config_dir: str | None
    seeds: int = 1
    """Independent searches per variant and condition (replicates)."""
    chattering_cap_nm: float = DEFAULT_CAP_NM
    """The second chattering level (N m per step, :mod:`.levels`)."""

    @classmethod
    def of(cls, args: argparse.Namespace, dims: dict[str, list[Dimension]] | None = None
           ) -> Plan:
        laws = tuple(dict.fromkeys(args.laws))  # a law named twice is searched once
        return cls(variants(laws), tuple(args.conditions),
                   dims or {law: space(law) for law in laws}, args.budget, args.batch,
                   args.holdout, args.holdout_points, args.seed, args.duration,
                   args.config_dir, getattr(args, 'seeds', 1),
                   getattr(args, 'chattering_cap', DEFAULT_CAP_NM))

    def replicate_seed(self, replicate: int) -> int:
        """The study seed of replicate ``replicate`` (module docstring)."""
        return self.seed + replicate

    @property
    def n_searches(self) -> int:
        """Searches per replicate."""
        return len(self.variants) * len(self.conditions)

    @property
    def n_references(self) -> int:
        return self.n_searches * (1 + self.holdout)

    def per_replicate(self) -> int:
        """Runs of one replicate at most (the held-out phase re-runs at most holdout_points
        per front)."""
        return self.n_searches * (self.budget + self.holdout_points * self.holdout)

    def planned(self) -> int:
        """Runs at most."""
        return self.n_references + self.seeds * self.per_replicate()

    def spec(self, index: int, variant: Variant, condition: str, sample: cond.Sample,
             role: str, point: dict[str, Any], replicate: int | None = None,
             **extra: Any) -> RunSpec:
        """One run of ``variant`` at ``point`` (a searched point, or the configured gains
        when ``role`` is ``reference``; ``replicate``: whose search it belongs to, None for a
        reference)."""
        control = dict(variant.control)
        if role != 'reference':
            control.update(overrides(variant.law, point))
        settings = {'role': role, 'variant': variant.label, 'observer': variant.observer,
                    'condition': condition, 'search': f'{variant.label} / {condition}',
                    'sample': sample.label, 'sample_seed': list(sample.seed),
                    'gains': dict(point), **extra}
        if replicate is not None:
            settings['replicate'] = replicate
        seed = self.seed if replicate is None else self.replicate_seed(replicate)
        return RunSpec(STUDY, index, variant.law, self.duration_s, settings=settings,
                       plant=dict(sample.plant), control=control,
                       observer_term=variant.observer_term, seed=seed,
                       command_delay_steps=sample.command_delay_steps,
                       config_dir=self.config_dir)

    def references(self, start: int = 0) -> list[RunSpec]:
        out = []
        for condition in self.conditions:
            samples = [cond.nominal(condition)] + [
                cond.holdout_sample(condition, self.seed, j) for j in range(self.holdout)]
            for v in self.variants:
                gains = configured_gains(v.law, self.config_dir)
                for s in samples:
                    out.append(self.spec(start + len(out), v, condition, s, 'reference',
                                         gains, reference=reference_label(v.law)))
        return out


def annotate(record: Record) -> Record:
    """Add the two objectives and make ``converged`` False for a run that raised."""
    rmse, chat, converged = objectives(record)
    record['rmse_worst_rad'] = rmse
    record['chattering_worst_nm'] = chat
    record['converged'] = converged
    return record


def search_front(records: Sequence[Record]) -> tuple[list[Record], int | None]:
    """The converged records' Pareto front (sorted by RMSE) and the knee's position in it."""
    ok = [r for r in records if r['converged']]
    pts = [(r['rmse_worst_rad'], r['chattering_worst_nm']) for r in ok]
    idx = pareto.front(pts)
    front = [ok[i] for i in idx]
    knee = pareto.knee([pts[i] for i in idx]) if idx else None
    return front, knee
