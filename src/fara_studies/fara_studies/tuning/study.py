"""``fara study tuning``: every law tuned with the same budget; Pareto fronts of accuracy against
chattering, under ideal and realistic sensing, what generalises to held-out samples, and how
much of it survives another sampler seed.

For each law of ``--controllers`` with and without the observer term (:func:`search.variants`) and
each condition of ``--conditions`` (:mod:`.conditions`), ``--seeds`` independent searches
(:class:`search.Search`) of ``--budget`` closed-loop evaluations over the law's declared gains
(:mod:`.space`). Two objectives per run, both minimised: the worst-joint RMSE of eq 31 over
``[2 s, end]`` and the worst-joint chattering, mean ``|tau_k - tau_(k-1)|`` over the same
window (N m per step), with the configured torque limits. A run that does not converge (max
``|e|`` over the last second above 1e-3 rad, or a non-finite step) is a result: recorded, told
to the optimiser as infeasible, left off the fronts.

Seeds: replicate r (0 .. K-1) is the study of seed ``--seed + r`` (:meth:`Plan.replicate_seed`):
its samplers (:func:`search.search_seed`) and its search samples (:func:`conditions.search_sample`)
come from that seed, so ``--seeds 1`` is the search of the study before seeds existed, and
replicate r of ``--seed S`` is the search of ``--seed S+r --seeds 1``. The references and the
held-out samples come from ``--seed`` alone: every replicate and variant is re-evaluated on the
same held-out samples (the intervals resample them jointly, :mod:`.intervals`).

Order of the runs (each a :class:`~fara_studies.run.RunSpec`, record index = position),
one replicate after the other, so that an interrupted study keeps whole replicates:

1. the references: every variant with its configured gains (the proposed law: Table 2, the
   paper's printed gains, with our guard epsilon; the baselines: config/controller.yaml) on the
   condition's nominal sample and on every held-out sample (once, with replicate 0's first
   round);
2. rounds: every search of the replicate asks ``--batch`` points, all of them run as one batch
   on the runner (local processes or a Dask cluster), then each search is told its results in
   asking order;
3. held-out: per search, up to ``--holdout-points`` points of its front (always its lowest
   RMSE, lowest chattering and knee, and its most accurate point within each chattering level
   of :mod:`.levels`) re-run on each of ``--holdout`` held-out samples.

The report is :mod:`fara_studies.tuning.report`.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable, Sequence
import math
from pathlib import Path
import time
from typing import Any

from fara_common.errors import DomainError
from fara_studies.common import ALL_LAWS, Record, int_in
from fara_studies.run import RunSpec, check
from fara_studies.tuning import conditions as cond
from fara_studies.tuning import pareto
from fara_studies.tuning.levels import DEFAULT_CAP_NM, chattering_levels
from fara_studies.tuning.plan import (
    DEFAULT_HOLDOUT,
    DEFAULT_SEEDS,
    MAX_BUDGET,
    MAX_SEEDS,
    STUDY,
    Plan,
    annotate,
    conditions_list,
    positive_nm,
    search_front,
)
from fara_studies.tuning.report import report, summary
from fara_studies.tuning.search import Search
from fara_studies.tuning.space import Dimension


class TuningStudy:
    name = STUDY
    help = ('every law tuned with the same budget (Optuna MOTPE), several seeds: Pareto fronts '
            'of RMSE against chattering, ideal and realistic sensing, held-out re-evaluation, '
            'intervals over seeds and held-out samples, computed verdicts')
    default_duration_s = 10.0
    default_laws = ALL_LAWS
    reports_failed = True
    """report() gets every record (a run that raised is a non-converged point here)."""

    def __init__(self) -> None:
        self.dims_override: dict[str, list[Dimension]] | None = None
        """Tests only: searched dimensions instead of the declared ones."""

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument('--budget', type=int_in(1, MAX_BUDGET), default=200, metavar='N',
                       help='closed-loop evaluations per search (one law, observer choice, '
                       f'condition and seed), 1 to {MAX_BUDGET} (default 200)')
        p.add_argument('--conditions', type=conditions_list, default=cond.CONDITIONS,
                       metavar='LIST', help='ideal (exact sensing and model) and/or realistic '
                       f'({cond.ENCODER_BITS}-bit encoders, {cond.COMMAND_DELAY_STEPS} sample '
                       'of command delay, drawn model error and friction); default both')
        p.add_argument('--batch', type=int_in(1, 1000), default=8, metavar='N',
                       help='points each search asks per round; every search\'s batch runs at '
                       'once (default 8)')
        p.add_argument('--seeds', type=int_in(1, MAX_SEEDS), default=DEFAULT_SEEDS,
                       metavar='K', help='independent searches per law, observer choice and '
                       'condition; search k (k = 0 .. K-1) takes the seed --seed + k for its '
                       'sampler and its drawn samples, so --seeds 1 is one search each; 1 to '
                       f'{MAX_SEEDS} (default {DEFAULT_SEEDS}: the intervals need at least 5 '
                       'for a verdict)')
        p.add_argument('--holdout', type=int_in(1, 100), default=DEFAULT_HOLDOUT, metavar='J',
                       help='held-out samples each re-evaluated front point runs on, the same '
                       f'for every search, 1 to 100 (default {DEFAULT_HOLDOUT}: the intervals '
                       'need at least 20 for a verdict)')
        p.add_argument('--holdout-points', type=int_in(1, 100), default=10, metavar='P',
                       help='front points re-evaluated per search, 1 to 100 (default 10)')
        p.add_argument('--chattering-cap', type=positive_nm, default=DEFAULT_CAP_NM,
                       metavar='NM', help='the second chattering level, in N m per step, at '
                       'which the best held-out RMSE of every variant is compared (the first '
                       "is the proposed law's chattering at its configured gains; default "
                       f'{DEFAULT_CAP_NM:g})')
        p.add_argument('--seed', type=int_in(0), default=0,
                       help='seed of the samplers, of the drawn samples and of the bootstrap, '
                       'an integer >= 0 (default 0)')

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
        """Per seed, one after the other, the search rounds and the held-out phase (module
        docstring); every record in position order. ``specs``: the references (positions
        0..), run with seed 0's first round."""
        plan = self.plan(args)
        records: dict[int, Record] = {}
        cost = self.cost = {'optimiser_s': 0.0, 'runs_s': 0.0}

        def run(batch: list[RunSpec]) -> list[Record]:
            def done(i: int, record: Record) -> None:
                annotate(record)
                records[batch[i].index] = record
                finished(batch[i].index, record)
            start = time.perf_counter()
            try:
                return runner.run(batch, done)
            finally:
                cost['runs_s'] += time.perf_counter() - start

        position = len(specs)
        for replicate in range(plan.seeds):
            seed = plan.replicate_seed(replicate)
            start = time.perf_counter()
            searches = [Search(v, c, plan.dims[v.law], seed, n_startup=2 * plan.batch)
                        for c in plan.conditions for v in plan.variants]
            cost['optimiser_s'] += time.perf_counter() - start
            for r in range(math.ceil(plan.budget / plan.batch)):
                batch: list[RunSpec] = list(specs) if replicate == 0 and r == 0 else []
                asked: list[tuple[Search, Any]] = []
                start = time.perf_counter()
                for s in searches:
                    for trial, point in s.ask(min(plan.batch, plan.budget - s.asked)):
                        k = trial.number
                        batch.append(plan.spec(position, s.variant, s.condition,
                                               cond.search_sample(s.condition, seed, k),
                                               'search', point, replicate, trial=k))
                        asked.append((s, trial))
                        position += 1
                cost['optimiser_s'] += time.perf_counter() - start
                done = run(batch)
                start = time.perf_counter()
                for (s, trial), record in zip(asked, done[len(batch) - len(asked):]):
                    s.tell(trial, record)
                cost['optimiser_s'] += time.perf_counter() - start
            held: list[RunSpec] = []
            for s in searches:
                mine = [records[i] for i in sorted(records)
                        if records[i]['role'] == 'search' and records[i]['search'] == s.name
                        and records[i]['replicate'] == replicate]
                for rec in self.holdout_picks(plan, mine, records.values(), s.condition):
                    for j in range(plan.holdout):
                        held.append(plan.spec(position, s.variant, s.condition,
                                              cond.holdout_sample(s.condition, plan.seed, j),
                                              'holdout', rec['gains'], replicate,
                                              trial=rec['trial'], front_point=rec['index']))
                        position += 1
            replan(position + (plan.seeds - 1 - replicate) * plan.per_replicate())
            run(held)
        return [records[i] for i in sorted(records)]

    @staticmethod
    def holdout_picks(plan: Plan, evaluations: Sequence[Record], records: Iterable[Record],
                      condition: str) -> list[Record]:
        """The front points of one search that are re-run on the held-out samples: its lowest
        RMSE, lowest chattering and knee, its most accurate point within each bounded
        chattering level (:mod:`.levels`, from the references in ``records``), then spread
        along the front; at most ``holdout_points``."""
        front, knee = search_front(evaluations)
        if not front:
            return []
        first = [0, len(front) - 1, knee or 0]
        for level in chattering_levels(list(records), condition, plan.chattering_cap_nm):
            if level.nm is not None:
                within = [i for i, r in enumerate(front)
                          if level.admits(r['chattering_worst_nm'])]
                if within:
                    first.append(within[0])
        return [front[f] for f in pareto.spread(len(front), plan.holdout_points, first=first)]

    def report(self, records: Sequence[Record], args: argparse.Namespace,
               figures: Path) -> str:
        return report(records, self.plan(args), figures)

    def results_extra(self, records: Sequence[Record], args: argparse.Namespace
                      ) -> dict[str, Any]:
        out = summary(records, self.plan(args))
        steps = sum(round(r['duration_s'] / 1e-3) for r in records if r.get('error') is None)
        out['cost'] = {
            **{k: round(v, 3) for k, v in getattr(self, 'cost', {}).items()},
            'runs': len(records), 'simulated_steps': steps,
            'note': 'wall s in this process: optimiser_s in Optuna (sampler construction, asks '
                    'and tells), runs_s waiting for the runs; simulated_steps at 1 ms'}
        return out
