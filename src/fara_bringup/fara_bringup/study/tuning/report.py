"""The tuning study's report.md body and the summary in results.json (no ROS import).

Everything said is computed from the records: the searched dimensions, per condition the figure
(:mod:`fara_bringup.study.tuning.figures`), a table per search, the tuned gains of three points per
front (lowest RMSE, knee, lowest chattering) with their searched and held-out objectives, and the
answer (:mod:`fara_bringup.study.tuning.analysis`): who owns the combined held-out front, each
variant's most accurate held-out point, whether the paper's ordering survives tuning, and how the
configured gains compare with the tuned fronts.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fara_bringup.study.common import Record, fmt, table
from fara_bringup.study.tuning import analysis as an
from fara_bringup.study.tuning import conditions as cond
from fara_bringup.study.tuning.figures import front_figure
from fara_bringup.study.tuning.study import Plan
from fara_common.parameters import specs
from fara_controller.config import GAIN_GROUPS


def gains_text(gains: dict[str, Any]) -> str:
    return ', '.join(f'{k} = {v}' if isinstance(v, str) else f'{k} = {v:.3g}'
                     for k, v in gains.items())


def _pair(a: float | None, b: float | None) -> str:
    return f'{fmt(a)} / {fmt(b)}'


def _held_text(p: an.HeldOut | None) -> str:
    if p is None:
        return '-'
    conv = f'{round(p.converged * len(p.runs))}/{len(p.runs)}'
    return f'{_pair(p.rmse, p.chattering)} ({conv} converged)'


def dimensions_section(plan: Plan) -> list[str]:
    lines = ['**Searched gains** (every declared gain of each law, inside its declaration; '
             'see fara_bringup/study/tuning/space.py for the rule):', '']
    rows = []
    for law, dims in plan.dims.items():
        declared = {s.name: s for s in specs(GAIN_GROUPS[law])}
        for d in dims:
            decl = d.declared if d.choices else declared[d.name].rule_text() \
                if d.name in declared else d.declared
            rows.append([law, d.name, decl, d.text()])
    lines.append(table(['law', 'parameter', 'declared', 'searched'], rows))
    return lines


def search_table(results: Sequence[an.SearchResult]) -> str:
    rows = []
    for s in results:
        best = s.front[0] if s.front else None
        ref = s.reference
        rows.append([
            s.variant.label, len(s.evaluations), s.converged, len(s.front),
            _pair(best['rmse_worst_rad'], best['chattering_worst_nm']) if best else '-',
            _held_text(s.best_held()),
            _pair(ref['rmse_worst_rad'], ref['chattering_worst_nm']) + ('' if ref['converged']
                                                                        else ' (not converged)')
            if ref else '-',
            _held_text(s.reference_held)])
    return table(['variant', 'evaluations', 'converged', 'front points',
                  'most accurate searched: RMSE (rad) / chattering (N m)',
                  'most accurate held-out', 'configured gains, nominal',
                  'configured gains, held-out'], rows)


def gains_table(results: Sequence[an.SearchResult]) -> str:
    rows = []
    for s in results:
        for label, rec in s.picks().items():
            rows.append([s.variant.label, label, gains_text(rec['gains']),
                         _pair(rec['rmse_worst_rad'], rec['chattering_worst_nm']),
                         _held_text(s.held_of(rec))])
    if not rows:
        return 'No search converged.'
    return table(['variant', 'point', 'gains', 'searched RMSE (rad) / chattering (N m)',
                  'held-out mean'], rows)


def answer(results: Sequence[an.SearchResult], condition: str) -> list[str]:
    """The plain answer for one condition, from its held-out values (see
    :mod:`fara_bringup.study.tuning.analysis`)."""
    lines = []
    front = an.combined_front(results)
    if not front:
        return [f'**{condition}**: no re-evaluated point converged on every held-out sample; '
                'there is no front to compare.']
    segs = an.segments(front)
    shares: dict[str, list[an.HeldOut]] = {}
    for sr, p, src in front:
        label = sr.variant.label + (' at its configured gains' if src == 'configured' else '')
        shares.setdefault(label, []).append(p)
    parts = [f"{label}: {len(ps)} point{'s' if len(ps) > 1 else ''}, RMSE "
             f"{_range([min(p.rmse for p in ps), max(p.rmse for p in ps)])} rad at chattering "
             f"{_range([max(p.chattering for p in ps), min(p.chattering for p in ps)])} N m"
             for label, ps in shares.items()]  # type: ignore[type-var]
    lines.append(f'**{condition}**: the combined front of every variant (held-out means, '
                 f'{len(front)} points), by its most accurate point: ' + '; '.join(parts)
                 + '. Along it, from the most accurate end: '
                 + ' -> '.join(g['variant'] for g in segs) + '.')
    owners = {(g['law'], g['observer']) for g in segs}
    others = [s.variant.label for s in results if s.candidates()
              and (s.variant.law, s.variant.observer) not in owners]
    if others:
        lines.append('Dominated everywhere (no point on the combined front): '
                     + ', '.join(others) + '.')
    empty = [s.variant.label for s in results if not s.held_front]
    if empty:
        lines.append('No tuned held-out front (no re-evaluated point converged on every '
                     'held-out sample): ' + ', '.join(empty) + '.')
    ranked = sorted((s for s in results if s.best()),
                    key=lambda s: s.best()[0].rmse)  # type: ignore[index]
    lines.append('Most accurate point per variant: ' + ', '.join(
        f'{s.variant.label} {_at(s.best())}' for s in ranked) + '.')  # type: ignore[arg-type]
    order = an.paper_ordering(results)
    if order is None:
        lines.append("The paper's ordering cannot be judged here (a paper law was not run, or "
                     'neither its tuned points nor its configured gains converged on every '
                     'held-out sample).')
    else:
        b, src = order['lowest_held_out_rmse_rad'], order['source']
        verdict = 'holds' if order['holds'] else 'does not hold'
        values = ', '.join(f'{name} {fmt(b[law])} rad' + (' (configured gains)'
                                                            if src[law] == 'configured' else '')
                           for law, name in (('smc', 'SMC'), ('nftsmc', 'NFTSMC'),
                                             ('proposed', 'proposed + observer')))
        steps = [f"SMC > NFTSMC {'holds' if b['smc'] > b['nftsmc'] else 'fails'}",
                 f"NFTSMC > proposed {'holds' if b['nftsmc'] > b['proposed'] else 'fails'}"]
        lines.append("The paper's ordering, SMC > NFTSMC > proposed in RMSE (the paper's "
                     'configurations, the observer for the proposed law only; each law at its '
                     f'most accurate point): {values}: **{verdict}** ({"; ".join(steps)}).')
    beaten = [s.variant.label for s in results if s.reference_held is not None
              and s.reference_held.ok and not s.configured_unbeaten()]
    unbeaten = [s.variant.label for s in results if s.configured_unbeaten()]
    if beaten:
        lines.append('Configured gains dominated by their own tuned front: '
                     + ', '.join(beaten) + '.')
    if unbeaten:
        lines.append('Configured gains that no tuned point of their own variant dominates (the '
                     'search did not find them or better): ' + ', '.join(unbeaten) + '.')
    return lines


def _range(v: Sequence[float | None]) -> str:
    lo, hi = v
    return fmt(lo) if lo == hi else f'{fmt(lo)}..{fmt(hi)}'


def _at(best: tuple[an.HeldOut, str]) -> str:
    p, src = best
    return f'{fmt(p.rmse)} rad at {fmt(p.chattering)} N m' + (
        ' (configured gains)' if src == 'configured' else '')


def report(records: Sequence[Record], plan: Plan, figures: Path) -> str:
    results = an.analyse(records, plan)
    lines = [
        f'Every law of {", ".join(dict.fromkeys(v.law for v in plan.variants))}, each with '
        'and without the observer term, tuned by its own Optuna multi-objective TPE search '
        f'(seeded, ask-tell, batches of {plan.batch}, results told in the order asked) with '
        f'the same budget: **{plan.budget} closed-loop evaluations per search**. Objectives, '
        'both minimised: worst-joint RMSE (eq 31, [2 s, end]) and worst-joint chattering '
        '(mean |tau_k - tau_(k-1)|, N m per step), torque limits as configured. A run that does '
        'not converge (max |e| > 1e-3 rad over the last second, or a non-finite step) is '
        'recorded and left off the fronts. Observer gains: Table 2 for every law that uses the '
        f'observer. Up to {plan.holdout_points} points of each searched front (always its '
        'lowest RMSE, knee and lowest chattering) are re-run on '
        f'{plan.holdout} held-out samples no search saw; a held-out value is the mean over '
        'them.',
        '',
    ]
    for c in plan.conditions:
        lines.append(f'- {c}: {cond.describe(c)}.')
    lines += [''] + dimensions_section(plan) + ['']
    for c in plan.conditions:
        mine = [s for s in results if s.condition == c]
        lines += [f'## {c}', '', front_figure(mine, c, figures), '', search_table(mine), '',
                  '**Tuned gains** (knee: the front point nearest the ideal corner on '
                  'normalised log axes)', '', gains_table(mine), '']
    lines += ['## The answer', '']
    for c in plan.conditions:
        lines += answer([s for s in results if s.condition == c], c) + ['']
    return '\n'.join(lines).rstrip()


def _point(p: an.HeldOut) -> dict[str, Any]:
    return {'index': p.source['index'], 'gains': p.source['gains'],
            'held_out_rmse_rad': p.rmse, 'held_out_chattering_nm': p.chattering,
            'held_out_converged_fraction': p.converged,
            'runs': [r['index'] for r in p.runs]}


def summary(records: Sequence[Record], plan: Plan) -> dict[str, Any]:
    """The fronts and the answer as data, for results.json."""
    results = an.analyse(records, plan)
    out: dict[str, Any] = {
        'budget': plan.budget, 'batch': plan.batch, 'holdout': plan.holdout,
        'holdout_points': plan.holdout_points, 'seed': plan.seed,
        'searched_dimensions': {law: [
            {'name': d.name, 'low': d.low, 'high': d.high, 'scale': d.scale,
             'declared': d.declared, 'choices': list(d.choices)} for d in dims]
            for law, dims in plan.dims.items()},
        'searches': [],
        'answer': {},
    }
    for s in results:
        out['searches'].append({
            'variant': s.variant.label, 'law': s.variant.law, 'observer': s.variant.observer,
            'condition': s.condition, 'evaluations': len(s.evaluations),
            'converged': s.converged, 'raised': s.failed,
            'front': [r['index'] for r in s.front],
            'knee': s.front[s.knee]['index'] if s.front and s.knee is not None else None,
            'held_out_points': [_point(p) for p in s.points],
            'held_out_front': [p.source['index'] for p in s.held_front],
            'reference': s.reference['index'] if s.reference else None,
            'reference_held_out': _point(s.reference_held) if s.reference_held else None,
        })
    for c in plan.conditions:
        mine = [s for s in results if s.condition == c]
        out['answer'][c] = {
            'combined_front': an.segments(an.combined_front(mine)),
            'paper_ordering': an.paper_ordering(mine),
            'coverage': an.coverages(mine),
            'text': answer(mine, c),
        }
    return out
