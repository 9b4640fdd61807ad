"""``fara study tuning``: every law tuned with the same budget; Pareto fronts of accuracy against
chattering, under ideal and realistic sensing, and what generalises to held-out samples.

For each law of ``--laws`` with and without the observer term (:func:`search.variants`) and
each condition of ``--conditions`` (:mod:`.conditions`), one search (:class:`search.Search`)
of ``--budget`` closed-loop evaluations over the law's declared gains (:mod:`.space`). Two
objectives per run, both minimised: the worst-joint RMSE of eq 31 over ``[2 s, end]`` and the
worst-joint chattering, mean ``|tau_k - tau_(k-1)|`` over the same window (N m per step), with
the configured torque limits. A run that does not converge (max ``|e|`` over the last second
above 1e-3 rad, or a non-finite step) is a result: recorded, told to the optimiser as
infeasible, left off the fronts.

Order of the runs (each a :class:`~fara_bringup.study.run.RunSpec`, record index = position):

1. the references: every variant with its configured gains (the proposed law: Table 2, the
   paper's printed gains, with our guard epsilon; the baselines: config/controller.yaml) on the
   condition's nominal sample and on every held-out sample;
2. rounds: every search asks ``--batch`` points, all of them run as one batch on the runner
   (local processes or a Dask cluster), then each search is told its results in asking order.
   The references run with round 0;
3. held-out: per search, up to ``--holdout-points`` points of its front (always its lowest
   RMSE, lowest chattering and knee) re-run on each of ``--holdout`` held-out samples.

The report is :mod:`fara_bringup.study.tuning.report`.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
import dataclasses
import math
from pathlib import Path
from typing import Any

from fara_bringup.study.common import ALL_LAWS, Record, int_in
from fara_bringup.study.run import RunSpec, check, run_config
from fara_bringup.study.tuning import conditions as cond
from fara_bringup.study.tuning import pareto
from fara_bringup.study.tuning.search import Search, Variant, objectives, variants
from fara_bringup.study.tuning.space import Dimension, overrides, space
from fara_common.errors import DomainError
from fara_controller.config import controller_setup

STUDY = 'tuning'
MAX_BUDGET = 10_000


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

    @classmethod
    def of(cls, args: argparse.Namespace, dims: dict[str, list[Dimension]] | None = None
           ) -> Plan:
        laws = tuple(dict.fromkeys(args.laws))  # a law named twice is searched once
        return cls(variants(laws), tuple(args.conditions),
                   dims or {law: space(law) for law in laws}, args.budget, args.batch,
                   args.holdout, args.holdout_points, args.seed, args.duration,
                   args.config_dir)

    @property
    def n_searches(self) -> int:
        return len(self.variants) * len(self.conditions)

    @property
    def n_references(self) -> int:
        return self.n_searches * (1 + self.holdout)

    def planned(self) -> int:
        """Runs at most (the held-out phase re-runs at most holdout_points per front)."""
        return self.n_references + self.n_searches * (
            self.budget + self.holdout_points * self.holdout)

    def spec(self, index: int, variant: Variant, condition: str, sample: cond.Sample,
             role: str, point: dict[str, Any], **extra: Any) -> RunSpec:
        """One run of ``variant`` at ``point`` (a searched point, or the configured gains
        when ``role`` is ``reference``)."""
        control = dict(variant.control)
        if role != 'reference':
            control.update(overrides(variant.law, point))
        settings = {'role': role, 'variant': variant.label, 'observer': variant.observer,
                    'condition': condition, 'search': f'{variant.label} / {condition}',
                    'sample': sample.label, 'sample_seed': list(sample.seed),
                    'gains': dict(point), **extra}
        return RunSpec(STUDY, index, variant.law, self.duration_s, settings=settings,
                       plant=dict(sample.plant), control=control,
                       observer_term=variant.observer_term, seed=self.seed,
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


class TuningStudy:
    name = STUDY
    help = ('every law tuned with the same budget (Optuna MOTPE): Pareto fronts of RMSE against '
            'chattering, ideal and realistic sensing, held-out re-evaluation')
    default_duration_s = 10.0
    default_laws = ALL_LAWS
    reports_failed = True
    """report() gets every record (a run that raised is a non-converged point here)."""

    def __init__(self) -> None:
        self.dims_override: dict[str, list[Dimension]] | None = None
        """Tests only: searched dimensions instead of the declared ones."""

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument('--budget', type=int_in(1, MAX_BUDGET), default=200, metavar='N',
                       help='closed-loop evaluations per search, i.e. per law, observer choice '
                       f'and condition, 1 to {MAX_BUDGET} (default 200)')
        p.add_argument('--conditions', type=conditions_list, default=cond.CONDITIONS,
                       metavar='LIST', help='ideal (exact sensing and model) and/or realistic '
                       f'({cond.ENCODER_BITS}-bit encoders, {cond.COMMAND_DELAY_STEPS} sample '
                       'of command delay, drawn model error and friction); default both')
        p.add_argument('--batch', type=int_in(1, 1000), default=8, metavar='N',
                       help='points each search asks per round; every search\'s batch runs at '
                       'once (default 8)')
        p.add_argument('--holdout', type=int_in(1, 100), default=5, metavar='K',
                       help='held-out samples each re-evaluated front point runs on, 1 to 100 '
                       '(default 5)')
        p.add_argument('--holdout-points', type=int_in(1, 100), default=10, metavar='P',
                       help='front points re-evaluated per search, 1 to 100 (default 10)')
        p.add_argument('--seed', type=int_in(0), default=0,
                       help='seed of the samplers and of the drawn samples, an integer >= 0 '
                       '(default 0)')

    def plan(self, args: argparse.Namespace) -> Plan:
        return Plan.of(args, self.dims_override)

    def specs(self, args: argparse.Namespace) -> list[RunSpec]:
        """The reference runs (checked with every other study's runs before any work), after
        checking that each law builds at both corners of its searched box."""
        plan = self.plan(args)
        for v in plan.variants:
            dims = plan.dims[v.law]
            for corner in ('low', 'high'):
                point = {d.name: (d.choices[0 if corner == 'low' else -1] if d.choices
                                  else getattr(d, corner)) for d in dims}
                spec = plan.spec(0, v, plan.conditions[0], cond.nominal(plan.conditions[0]),
                                 'search', point)
                try:
                    check(spec)
                except DomainError as exc:
                    raise DomainError(f'{v.law}: the searched box fails at its {corner} '
                                      f'corner: {exc}') from None
        return plan.references()

    def planned_runs(self, args: argparse.Namespace, specs: Sequence[RunSpec]) -> int:
        return self.plan(args).planned()

    def execute(self, runner: Any, specs: Sequence[RunSpec], args: argparse.Namespace,
                finished: Callable[[int, Record], None],
                replan: Callable[[int], None]) -> list[Record]:
        """The search rounds and the held-out phase (module docstring); every record in
        position order. ``specs``: the references (positions 0..)."""
        plan = self.plan(args)
        records: dict[int, Record] = {}

        def run(batch: list[RunSpec]) -> list[Record]:
            def done(i: int, record: Record) -> None:
                annotate(record)
                records[batch[i].index] = record
                finished(batch[i].index, record)
            return runner.run(batch, done)

        searches = [Search(v, c, plan.dims[v.law], plan.seed, n_startup=2 * plan.batch)
                    for c in plan.conditions for v in plan.variants]
        position = len(specs)
        for r in range(math.ceil(plan.budget / plan.batch)):
            batch: list[RunSpec] = list(specs) if r == 0 else []
            asked: list[tuple[Search, Any]] = []
            for s in searches:
                for trial, point in s.ask(min(plan.batch, plan.budget - s.asked)):
                    k = trial.number
                    batch.append(plan.spec(position, s.variant, s.condition,
                                           cond.search_sample(s.condition, plan.seed, k),
                                           'search', point, trial=k))
                    asked.append((s, trial))
                    position += 1
            done = run(batch)
            for (s, trial), record in zip(asked, done[len(batch) - len(asked):]):
                s.tell(trial, record)
        held: list[RunSpec] = []
        for s in searches:
            mine = [records[i] for i in sorted(records)
                    if records[i]['role'] == 'search' and records[i]['search'] == s.name]
            front, knee = search_front(mine)
            if not front:
                continue
            picks = pareto.spread(len(front), plan.holdout_points,
                                  first=[0, len(front) - 1, knee or 0])
            for f in picks:
                rec = front[f]
                for j in range(plan.holdout):
                    held.append(plan.spec(position, s.variant, s.condition,
                                          cond.holdout_sample(s.condition, plan.seed, j),
                                          'holdout', rec['gains'], trial=rec['trial'],
                                          front_point=rec['index']))
                    position += 1
        replan(position)
        run(held)
        return [records[i] for i in sorted(records)]

    def report(self, records: Sequence[Record], args: argparse.Namespace,
               figures: Path) -> str:
        from fara_bringup.study.tuning.report import report

        return report(records, self.plan(args), figures)

    def results_extra(self, records: Sequence[Record], args: argparse.Namespace
                      ) -> dict[str, Any]:
        from fara_bringup.study.tuning.report import summary

        return summary(records, self.plan(args))
