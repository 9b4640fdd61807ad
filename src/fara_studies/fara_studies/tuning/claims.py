"""The tuning study's answer as claims with intervals and computed verdicts (no ROS import).

Per condition and chattering level (:mod:`.levels`): every variant's best held-out RMSE, the
median over seeds with its interval (:mod:`.intervals`), and every comparison the answer
makes (:func:`claims`) as the ratio of two such values with its interval and the verdict of
:mod:`.verdict`. A variant's candidates in one seed are that search's re-evaluated front
points and the variant's configured gains (the same in every seed): a configured point that a
search did not find stays in the comparison, and each seed says which source won.

The comparisons, each "A is more accurate than B" (ratio RMSE_A / RMSE_B):

- the paper's ordering, with the paper's configurations (the observer for the proposed law
  only): NFTSMC than SMC, the proposed law + observer than NFTSMC, and than SMC;
- the same observer for every law: the proposed law + observer than each other law + observer;
- the observer's share: each law + observer than the same law without it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from fara_controller.laws import LAWS, PAPER_LAWS
from fara_studies.common import Record, fmt
from fara_studies.tuning import conditions as cond
from fara_studies.tuning import intervals as iv
from fara_studies.tuning.analysis import HeldOut, SearchResult
from fara_studies.tuning.levels import PROPOSED, Level, chattering_levels
from fara_studies.tuning.plan import Plan
from fara_studies.tuning.search import Variant
from fara_studies.tuning.verdict import Verdict, judge, rule_text

PAPER, SAME_OBSERVER, OBSERVER = 'paper', 'same observer', 'observer'
GROUPS = {PAPER: "the paper's ordering, with the paper's configurations (the observer for the "
                 'proposed law only)',
          SAME_OBSERVER: 'the same observer for every law',
          OBSERVER: "the observer's share"}
"""The groups of comparisons, by the key each comparison carries."""


@dataclass(frozen=True)
class Claim:
    """"``better`` is more accurate than ``worse``" (lower best held-out RMSE)."""

    group: str
    better: Variant
    worse: Variant

    @property
    def key(self) -> str:
        return f'{self.better.label} < {self.worse.label}'

    @property
    def text(self) -> str:
        return f'{self.better.name} more accurate than {self.worse.name}'


def claims(variants: Sequence[Variant]) -> list[Claim]:
    """The comparisons of the module docstring whose two variants were run, in that order."""
    have = set(variants)
    # Table 3's ordering, each law as the paper configures it (its own observer or none):
    # every law more accurate than each law above it (NFTSMC than SMC, proposed than both)
    paper = [Variant(law, LAWS[law].uses_observer) for law in PAPER_LAWS]
    out = [Claim(PAPER, better, worse) for i, better in enumerate(paper)
           for worse in reversed(paper[:i])]
    laws = list(dict.fromkeys(v.law for v in variants))
    out += [Claim(SAME_OBSERVER, PROPOSED, Variant(law, True)) for law in laws
            if law != PROPOSED.law]
    out += [Claim(OBSERVER, Variant(law, True), Variant(law, False)) for law in laws]
    return [c for c in out if c.better in have and c.worse in have]


Point = tuple[HeldOut, str]
"""A candidate: its held-out values and its source, ``tuned`` or ``configured``."""


def candidates(results: Sequence[SearchResult], samples: int
               ) -> tuple[iv.Candidates, list[list[Point]]]:
    """One variant's :class:`~.intervals.Candidates` from its searches (one per seed, in
    order) with ``samples`` held-out samples, and the points behind positions (k, p)."""
    points: list[list[Point]] = []
    for s in results:
        mine: list[Point] = [(p, 'tuned') for p in s.points]
        if s.reference_held is not None:
            mine.append((s.reference_held, 'configured'))
        points.append(mine)
    width = max((len(p) for p in points), default=0)
    shape = (len(points), width, samples)
    rmse, chat = np.full(shape, np.nan), np.full(shape, np.nan)
    eligible = np.zeros(shape[:2], dtype=bool)
    for k, mine in enumerate(points):
        for p, (held, _) in enumerate(mine):
            seen = 0
            for run in held.runs:
                j = cond.holdout_index(run['sample'])
                if j is None or j >= samples:
                    continue
                rmse[k, p, j] = _num(run.get('rmse_worst_rad'))
                chat[k, p, j] = _num(run.get('chattering_worst_nm'))
                seen += bool(run.get('converged'))
            eligible[k, p] = (seen == samples and np.all(np.isfinite(rmse[k, p]))
                              and np.all(np.isfinite(chat[k, p])))
    return iv.Candidates(rmse, chat, eligible), points


def _num(v: Any) -> float:
    return math.nan if v is None else float(v)


@dataclass(frozen=True)
class Best:
    """A variant's best held-out RMSE at one level."""

    variant: Variant
    level: Level
    interval: iv.Interval
    per_seed: list[float]
    """Each seed's best (inf: no point within the level)."""
    chosen: list[Point | None]
    """Each seed's best point (on all held-out samples)."""

    @property
    def seeds_with_a_point(self) -> int:
        return sum(c is not None for c in self.chosen)

    def chattering(self) -> float | None:
        """Median held-out chattering of the chosen points (N m per step)."""
        values = [c[0].chattering for c in self.chosen if c is not None]
        return float(np.median(values)) if values else None  # type: ignore[arg-type]


@dataclass(frozen=True)
class Comparison:
    claim: Claim
    level: Level
    ratio: iv.Interval
    verdict: Verdict


@dataclass(frozen=True)
class Assessment:
    """One condition's answer."""

    condition: str
    levels: list[Level]
    seeds: list[int]
    """The replicates' study seeds."""
    samples: int
    best: dict[tuple[Variant, str], Best]
    """By (variant, level key)."""
    comparisons: list[Comparison]


def assess(results: Sequence[SearchResult], records: Sequence[Record], plan: Plan,
           condition: str, n_boot: int = iv.BOOTSTRAP_REPLICATES) -> Assessment:
    """The answer of one condition from its search results (every replicate) and the records
    (the chattering levels come from the references)."""
    mine = [s for s in results if s.condition == condition]
    levels = chattering_levels(records, condition, plan.chattering_cap_nm)
    reps = sorted({s.replicate for s in mine})
    samples = plan.holdout
    rng = np.random.default_rng([plan.seed, cond.BOOTSTRAP_STREAM,
                                 cond.CONDITIONS.index(condition)])
    draws = iv.Draws.of(len(reps), samples, rng, n_boot)
    data: dict[Variant, tuple[iv.Candidates, list[list[Point]]]] = {}
    for v in plan.variants:
        per_seed = sorted((s for s in mine if s.variant == v), key=lambda s: s.replicate)
        data[v] = candidates(per_seed, samples)
    best: dict[tuple[Variant, str], Best] = {}
    boot: dict[tuple[Variant, str], np.ndarray] = {}
    for level in levels:
        if not level.usable:
            continue
        for v, (c, points) in data.items():
            chosen_at = iv.best_points(c, level.cap)
            reps_v = iv.replicates(c, level.cap, draws)
            boot[(v, level.key)] = reps_v
            best[(v, level.key)] = Best(
                v, level, iv.interval(iv.estimate(c, level.cap), reps_v),
                [float(x) for x in iv.best_per_seed(c, level.cap)],
                [points[k][p] if p >= 0 else None for k, p in enumerate(chosen_at)])
    comparisons = []
    for claim in claims(plan.variants):
        for level in levels:
            if not level.usable:
                continue
            a, b = best[(claim.better, level.key)], best[(claim.worse, level.key)]
            value = float(iv.ratio_replicates(a.interval.value, b.interval.value))
            ratio = iv.interval(value, iv.ratio_replicates(boot[(claim.better, level.key)],
                                                           boot[(claim.worse, level.key)]))
            comparisons.append(Comparison(claim, level, ratio,
                                          judge(ratio, len(reps), samples)))
    return Assessment(condition, levels, [plan.replicate_seed(k) for k in reps], samples,
                      best, comparisons)


def method_text(plan: Plan, n_boot: int = iv.BOOTSTRAP_REPLICATES) -> str:
    """How the intervals are made, for the report and results.json."""
    return (f'Best held-out RMSE of a variant at a chattering level: per seed, the lowest mean '
            f'over the {plan.holdout} held-out samples among its re-evaluated front points and '
            'its configured gains that converged on every held-out sample and whose mean '
            'chattering is within the level; the value is the median over the '
            f'{plan.seeds} seed(s). Interval: {iv.CONFIDENCE:.0%}, percentile, from {n_boot} '
            'bootstrap replicates that each redraw the seeds and the held-out samples with '
            'replacement, independently of each other (the pigeonhole bootstrap of crossed '
            'factors, Owen 2007; conservative), the same draws for every variant of a '
            'condition, the selection redone in each. A ratio is resampled on the same draws.')


def _json_float(x: float) -> float | None:
    return x if math.isfinite(x) else None


def interval_json(i: iv.Interval) -> dict[str, Any]:
    """An interval for results.json: null for an infinite or undefined bound (see
    :func:`interval_text`)."""
    return {'value': _json_float(i.value), 'low': _json_float(i.low),
            'high': _json_float(i.high), 'text': interval_text(i)}


def number_text(x: float, digits: int = 2) -> str:
    """``x`` to ``digits`` significant digits, more (up to 6) where that would print a value
    that is not 1 as ``1`` (a bound's side of 1 is the verdict); ``inf``, ``undefined``."""
    if math.isnan(x):
        return 'undefined'
    if math.isinf(x):
        return 'inf'
    for d in range(digits, 7):
        text = fmt(x, f'.{d}g')
        if x == 1.0 or float(text) != 1.0:
            return text
    return text


def interval_text(i: iv.Interval) -> str:
    """``2.1 [1.3, 3.9]`` (:func:`number_text`); ``no ratio`` if it is undefined."""
    if math.isnan(i.value):
        return 'no ratio'
    return f'{number_text(i.value)} [{number_text(i.low)}, {number_text(i.high)}]'


def _point_json(point: Point | None) -> dict[str, Any] | None:
    if point is None:
        return None
    held, source = point
    return {'index': held.source['index'], 'source': source, 'gains': held.source['gains'],
            'held_out_rmse_rad': held.rmse, 'held_out_chattering_nm': held.chattering}


def assessment_json(a: Assessment) -> dict[str, Any]:
    """One condition's intervals and verdicts as data."""
    return {
        'seeds': a.seeds, 'holdout_samples': a.samples,
        'levels': [{'key': lv.key, 'chattering_nm': lv.nm, 'text': lv.text}
                   for lv in a.levels],
        'best': [{'variant': b.variant.label, 'name': b.variant.name, 'level': b.level.key,
                  'rmse_rad': interval_json(b.interval),
                  'per_seed_rmse_rad': [_json_float(x) for x in b.per_seed],
                  'seeds_with_a_point': b.seeds_with_a_point,
                  'median_chattering_nm': b.chattering(),
                  'per_seed_point': [_point_json(c) for c in b.chosen]}
                 for b in a.best.values()],
        'comparisons': [{'claim': c.claim.text, 'group': c.claim.group,
                         'better': c.claim.better.label, 'worse': c.claim.worse.label,
                         'level': c.level.key, 'ratio': interval_json(c.ratio),
                         'verdict': c.verdict.verdict, 'reason': c.verdict.reason}
                        for c in a.comparisons],
    }


def intervals_json(plan: Plan) -> dict[str, Any]:
    """The method and the rule, stated once in results.json."""
    return {'method': method_text(plan), 'confidence': iv.CONFIDENCE,
            'bootstrap_replicates': iv.BOOTSTRAP_REPLICATES, 'rule': rule_text()}
