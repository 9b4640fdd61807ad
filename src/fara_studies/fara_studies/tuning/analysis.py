"""From the tuning study's records to fronts, held-out aggregates and the answer (no ROS).

Per search (a variant in a condition, one replicate: one of ``--seeds`` independent searches):

- the searched front: the Pareto front of its converged search evaluations (each on its own
  sample), its knee (:func:`~.pareto.knee`);
- held-out points: each re-evaluated front point with the mean over its held-out samples of
  the worst-joint RMSE and chattering, and the fraction of those runs that converged; the
  held-out front is the Pareto front of the points that converged on every held-out sample;
- the reference: the configured gains on the nominal sample and their held-out mean.

The answer compares held-out values, which is what generalises. A variant's candidates are its
held-out front points and its configured gains (held-out mean, if they converged on every
sample): the searches start from nothing, so a configured point the search did not find stays
in the comparison, marked as such. From them: the combined front of a condition and who owns
which part of it, each variant's most accurate point, and the coverage C(A, B) of one tuned
front by another (:func:`~.pareto.coverage`), each per replicate. The intervals over
replicates and held-out samples, and the verdicts, are :mod:`.claims`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fara_studies.common import Record
from fara_studies.tuning import pareto
from fara_studies.tuning.plan import Plan, search_front
from fara_studies.tuning.search import Variant


@dataclass
class HeldOut:
    """A front point (or the reference) re-run on the held-out samples."""

    source: Record
    """The search record (or the nominal reference record) whose gains were re-run."""
    runs: list[Record]
    rmse: float | None
    chattering: float | None
    converged: float
    """Fraction of the held-out runs that converged."""

    @property
    def ok(self) -> bool:
        return self.converged == 1.0 and self.rmse is not None and self.chattering is not None

    @property
    def xy(self) -> tuple[float, float]:
        return (self.rmse or np.nan, self.chattering or np.nan)


def held_out(source: Record, runs: Sequence[Record]) -> HeldOut:
    rm = [r['rmse_worst_rad'] for r in runs]
    ch = [r['chattering_worst_nm'] for r in runs]
    def mean(v: list[float | None]) -> float | None:
        return None if not v or any(x is None for x in v) else float(np.mean(v))

    conv = float(np.mean([r['converged'] for r in runs])) if runs else 0.0
    return HeldOut(source, list(runs), mean(rm), mean(ch), conv)


@dataclass
class SearchResult:
    variant: Variant
    condition: str
    replicate: int
    seed: int
    """The replicate's study seed (``--seed`` + replicate)."""
    evaluations: list[Record]
    front: list[Record]
    knee: int | None
    points: list[HeldOut]
    held_front: list[HeldOut]
    reference: Record | None
    reference_held: HeldOut | None
    failed: int = field(default=0)

    @property
    def name(self) -> str:
        return f'{self.variant.label} / {self.condition}'

    @property
    def converged(self) -> int:
        return sum(r['converged'] for r in self.evaluations)

    def picks(self) -> dict[str, Record]:
        """Lowest RMSE, knee, lowest chattering of the searched front (one entry per distinct
        point, its labels joined: ``'lowest RMSE, knee'``)."""
        if not self.front:
            return {}
        named = (('lowest RMSE', self.front[0]), ('knee', self.front[self.knee or 0]),
                 ('lowest chattering', self.front[-1]))
        out: dict[str, Record] = {}
        for label, rec in named:
            same = next((k for k, r in out.items() if r is rec), None)
            if same is None:
                out[label] = rec
            else:
                out[f'{same}, {label}'] = out.pop(same)
        return out

    def held_of(self, record: Record) -> HeldOut | None:
        for p in self.points:
            if p.source['index'] == record['index']:
                return p
        return None

    def best_held(self) -> HeldOut | None:
        return self.held_front[0] if self.held_front else None

    def candidates(self) -> list[tuple[HeldOut, str]]:
        """The held-out front points (``'tuned'``) and the configured gains' held-out point if
        it converged on every sample (``'configured'``)."""
        out = [(p, 'tuned') for p in self.held_front]
        if self.reference_held is not None and self.reference_held.ok:
            out.append((self.reference_held, 'configured'))
        return out

    def best(self) -> tuple[HeldOut, str] | None:
        """The most accurate candidate (tuned or configured)."""
        pool = self.candidates()
        return min(pool, key=lambda c: c[0].rmse) if pool else None  # type: ignore[arg-type]

    def configured_unbeaten(self) -> bool:
        """The configured gains converged on every held-out sample and no tuned held-out
        point of this variant dominates them."""
        rh = self.reference_held
        return rh is not None and rh.ok and not any(
            pareto.dominates(p.xy, rh.xy) for p in self.held_front)


def replicate_of(record: Record) -> int:
    """The replicate a search or held-out record belongs to (0 in a results.json written before
    the study had seeds)."""
    return int(record.get('replicate', 0))


def replicates(records: Sequence[Record]) -> list[int]:
    """The replicates that have a search evaluation, in order."""
    return sorted({replicate_of(r) for r in records if r.get('role') == 'search'})


def analyse(records: Sequence[Record], plan: Plan) -> list[SearchResult]:
    """One :class:`SearchResult` per replicate, condition and variant (in that order); every
    replicate of a variant shares its references."""
    by_search: dict[tuple[str, int], list[Record]] = {}
    refs_of: dict[str, list[Record]] = {}
    for r in records:
        if r['role'] == 'reference':
            refs_of.setdefault(r['search'], []).append(r)
        else:
            by_search.setdefault((r['search'], replicate_of(r)), []).append(r)
    out = []
    for k in replicates(records) or [0]:
        for c in plan.conditions:
            for v in plan.variants:
                name = f'{v.label} / {c}'
                recs = by_search.get((name, k), [])
                evals = [r for r in recs if r['role'] == 'search']
                front, knee = search_front(evals)
                index = {r['index']: r for r in evals}
                groups: dict[int, list[Record]] = {}
                for r in recs:
                    if r['role'] == 'holdout':
                        groups.setdefault(r['front_point'], []).append(r)
                points = [held_out(index[i], rs) for i, rs in sorted(groups.items())
                          if i in index]
                ok = [p for p in points if p.ok]
                held_front = [ok[i] for i in pareto.front([p.xy for p in ok])]
                refs = refs_of.get(name, [])
                nominal = next((r for r in refs if r['sample'] == 'nominal'), None)
                ref_held = [r for r in refs if r['sample'] != 'nominal']
                out.append(SearchResult(
                    v, c, k, plan.replicate_seed(k), evals, front, knee, points, held_front,
                    nominal,
                    held_out(nominal, ref_held) if nominal is not None and ref_held else None,
                    failed=sum(r.get('error') is not None for r in evals)))
    return out


Candidate = tuple[SearchResult, HeldOut, str]


def combined_front(results: Sequence[SearchResult]) -> list[Candidate]:
    """The Pareto front of every candidate of ``results`` (tuned held-out front points and
    configured gains), by RMSE."""
    pool = [(s, p, src) for s in results for p, src in s.candidates()]
    return [pool[i] for i in pareto.front([p.xy for _, p, _ in pool])]


def segments(front: Sequence[Candidate]) -> list[dict[str, Any]]:
    """Consecutive runs of one variant (and source) along a combined front, from the lowest
    RMSE on."""
    out: list[dict[str, Any]] = []
    for s, p, src in front:
        label = s.variant.label + (' at its configured gains' if src == 'configured' else '')
        if out and out[-1]['variant'] == label:
            seg = out[-1]
        else:
            seg = {'variant': label, 'law': s.variant.law, 'observer': s.variant.observer,
                   'name': s.variant.name + (' at its configured gains'
                                             if src == 'configured' else ''),
                   'source': src, 'points': 0, 'rmse_rad': [p.rmse, p.rmse],
                   'chattering_nm': [p.chattering, p.chattering]}
            out.append(seg)
        seg['points'] += 1
        seg['rmse_rad'] = [min(seg['rmse_rad'][0], p.rmse), max(seg['rmse_rad'][1], p.rmse)]
        seg['chattering_nm'] = [min(seg['chattering_nm'][0], p.chattering),
                                max(seg['chattering_nm'][1], p.chattering)]
    return out


def coverages(results: Sequence[SearchResult]) -> dict[str, dict[str, float | None]]:
    """C(A, B) for every pair of held-out fronts of one condition."""
    out: dict[str, dict[str, float | None]] = {}
    for a in results:
        out[a.variant.label] = {b.variant.label: pareto.coverage(
            [p.xy for p in a.held_front], [p.xy for p in b.held_front])
            for b in results if b is not a}
    return out
