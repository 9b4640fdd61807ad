"""The tuning study's report.md body and the summary in results.json (no ROS import).

Everything said is computed from the records: the searched dimensions, how the intervals are
made and the rule that judges them, per condition the two figures
(:mod:`fara_studies.tuning.figures`), the configured gains, a row per search (per seed),
the gains behind every seed's best point, and the answer: each variant's best held-out RMSE
with its interval at each chattering level, every comparison as a ratio with its interval and
its computed verdict (:mod:`fara_studies.tuning.claims`), and per seed who owns the
combined held-out front (:mod:`fara_studies.tuning.analysis`). The report states no
verdict that the rule did not compute.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fara_common.parameters import specs
from fara_controller.config import GAIN_GROUPS
from fara_studies.common import LAW_NAMES, Record, fmt, table
from fara_studies.tuning import analysis as an
from fara_studies.tuning import claims as cl
from fara_studies.tuning import conditions as cond
from fara_studies.tuning.figures import front_figure, intervals_figure
from fara_studies.tuning.plan import Plan
from fara_studies.tuning.search import search_seed
from fara_studies.tuning.verdict import UNDECIDED, rule_text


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
             'see fara_studies/tuning/space.py for the rule):', '']
    rows = []
    for law, dims in plan.dims.items():
        declared = {s.name: s for s in specs(GAIN_GROUPS[law])}
        for d in dims:
            decl = d.declared if d.choices else declared[d.name].rule_text() \
                if d.name in declared else d.declared
            rows.append([f'{LAW_NAMES.get(law, law)} (`{law}`)', d.name, decl, d.text()])
    lines.append(table(['law', 'parameter', 'declared', 'searched'], rows))
    return lines


def configured_table(results: Sequence[an.SearchResult]) -> str:
    """The configured gains of every variant (one row each: the same in every seed)."""
    rows = []
    for s in results:
        if s.replicate != results[0].replicate:
            continue
        ref = s.reference
        rows.append([
            s.variant.name,
            _pair(ref['rmse_worst_rad'], ref['chattering_worst_nm']) + (
                '' if ref['converged'] else ' (not converged)') if ref else '-',
            _held_text(s.reference_held)])
    return table(['variant', 'configured gains, nominal: RMSE (rad) / chattering (N m)',
                  'configured gains, held-out mean'], rows)


def search_table(results: Sequence[an.SearchResult]) -> str:
    rows = []
    for s in sorted(results, key=lambda s: (s.variant.name, s.replicate)):
        best = s.front[0] if s.front else None
        rows.append([
            s.variant.name, s.seed, len(s.evaluations), s.converged, len(s.front),
            _pair(best['rmse_worst_rad'], best['chattering_worst_nm']) if best else '-',
            _held_text(s.best_held())])
    return table(['variant', 'seed', 'evaluations', 'converged', 'front points',
                  'most accurate searched: RMSE (rad) / chattering (N m)',
                  'most accurate held-out (mean)'], rows)


def chosen_table(a: cl.Assessment) -> str:
    """The gains behind every seed's best point, one row per distinct point (its levels
    joined)."""
    rows = []
    for v in dict.fromkeys(b.variant for b in a.best.values()):
        for k, seed in enumerate(a.seeds):
            seen: dict[int, list[str]] = {}
            points: dict[int, cl.Point] = {}
            for lv in a.levels:
                b = a.best.get((v, lv.key))
                point = b.chosen[k] if b is not None else None
                if point is None:
                    continue
                key = point[0].source['index']
                seen.setdefault(key, []).append(lv.key)
                points[key] = point
            for key, keys in seen.items():
                held, source = points[key]
                rows.append([v.name, seed, ', '.join(keys), source,
                             gains_text(held.source['gains']), _held_text(held)])
    if not rows:
        return 'No variant has a point that converged on every held-out sample.'
    return table(['variant', 'seed', 'best at level', 'source', 'gains',
                  'held-out mean RMSE (rad) / chattering (N m)'], rows)


def best_table(a: cl.Assessment) -> str:
    levels = [lv for lv in a.levels if lv.usable]
    rows = []
    for v in dict.fromkeys(b.variant for b in a.best.values()):
        row = [v.name]
        for lv in levels:
            b = a.best[(v, lv.key)]
            chat = b.chattering()
            row.append(f'{cl.interval_text(b.interval)}' + (
                f' at {fmt(chat, ".2g")}' if chat is not None else '')
                + f' ({b.seeds_with_a_point}/{len(a.seeds)})')
        rows.append(row)
    return table(['variant'] + [f'best RMSE (rad), {lv.text}' for lv in levels], rows)


def comparison_table(a: cl.Assessment) -> str:
    levels = [lv for lv in a.levels if lv.usable]
    rows = []
    by_claim: dict[str, list[cl.Comparison]] = {}
    for c in a.comparisons:
        by_claim.setdefault(c.claim.key, []).append(c)
    for comps in by_claim.values():
        claim = comps[0].claim
        cells = {c.level.key: f'{cl.interval_text(c.ratio)}: {c.verdict.verdict}'
                 for c in comps}
        rows.append([claim.group, claim.text] + [cells.get(lv.key, '-') for lv in levels])
    return table(['group', 'claim (ratio = RMSE of the first / RMSE of the second)']
                 + [lv.text for lv in levels], rows)


def answer(results: Sequence[an.SearchResult], a: cl.Assessment) -> list[str]:
    """The answer for one condition: intervals, ratios and verdicts, then per seed the
    combined held-out front."""
    seeds = f'seed {a.seeds[0]}' if len(a.seeds) == 1 else \
        f'seeds {a.seeds[0]}..{a.seeds[-1]}'
    lines = [f'**{a.condition}** ({seeds}, {a.samples} held-out samples per point). Best '
             'held-out RMSE per variant, median over seeds [95 % interval], at the median '
             'held-out chattering of the chosen points (N m per step), (seeds with a point '
             'within the level / seeds); inf: no point within the level:', '', best_table(a),
             '', 'Comparisons, ratio [95 % interval]: verdict (0 or inf: one of the two has no '
             'point within the level; groups: '
             + '; '.join(f'{k}: {text}' for k, text in cl.GROUPS.items()) + '):', '',
             comparison_table(a), '']
    reasons = {c.verdict.reason for c in a.comparisons if c.verdict.verdict == UNDECIDED}
    budget = [r for r in reasons if 'needs at least' in r]
    if budget:
        lines += [f'Every verdict here is "{UNDECIDED}": ' + '; '.join(sorted(budget)) + '.',
                  '']
    for k in sorted({s.replicate for s in results}):
        mine = [s for s in results if s.replicate == k]
        lines.append(_front_line(mine))
    unbeaten: dict[str, int] = {}
    for s in results:
        if s.configured_unbeaten():
            unbeaten[s.variant.name] = unbeaten.get(s.variant.name, 0) + 1
    if unbeaten:
        lines.append('Configured gains that no tuned point of their own variant dominates: '
                     + ', '.join(f'{n} ({k} of {len(a.seeds)} seeds)'
                                 for n, k in unbeaten.items()) + '.')
    return lines


def _front_line(results: Sequence[an.SearchResult]) -> str:
    seed = results[0].seed
    front = an.combined_front(results)
    if not front:
        return (f'- seed {seed}: no re-evaluated point converged on every held-out sample; '
                'no combined front.')
    segs = an.segments(front)
    owners = {(g['law'], g['observer']) for g in segs}
    others = [s.variant.name for s in results if s.candidates()
              and (s.variant.law, s.variant.observer) not in owners]
    text = (f'- seed {seed}: combined held-out front of {len(front)} points, from the most '
            'accurate end: ' + ' -> '.join(f"{g['name']} ({g['points']})" for g in segs))
    if others:
        text += '; not on it: ' + ', '.join(others)
    empty = [s.variant.name for s in results if not s.held_front]
    if empty:
        text += ('; no tuned held-out front (no re-evaluated point converged on every held-out '
                 'sample): ' + ', '.join(empty))
    return text + '.'


def report(records: Sequence[Record], plan: Plan, figures: Path) -> str:
    results = an.analyse(records, plan)
    assessed = {c: cl.assess(results, records, plan, c) for c in plan.conditions}
    lines = [
        f'Every law of {", ".join(dict.fromkeys(v.name for v in plan.variants))}, each with '
        'and without the observer term, tuned by Optuna multi-objective TPE searches '
        f'(seeded, ask-tell, batches of {plan.batch}, results told in the order asked) with '
        f'the same budget: **{plan.budget} closed-loop evaluations per search, '
        f'{plan.seeds} independent search(es) per variant and condition** (seeds '
        f'{plan.seed}..{plan.replicate_seed(plan.seeds - 1)}). Objectives, both minimised: '
        'worst-joint RMSE (eq 31, [2 s, end]) and worst-joint chattering '
        '(mean |tau_k - tau_(k-1)|, N m per step), torque limits as configured. A run that does '
        'not converge (max |e| > 1e-3 rad over the last second, or a non-finite step) is '
        'recorded and left off the fronts. Observer gains: Table 2 for every law that uses the '
        f'observer. Up to {plan.holdout_points} points of each searched front (always its '
        'lowest RMSE, knee, lowest chattering and most accurate point within each chattering '
        f'level) are re-run on the same {plan.holdout} held-out samples, which no search saw; '
        'a held-out value is the mean over them. PD is the computed-torque PD (`ctc`).',
        '',
    ]
    for c in plan.conditions:
        lines.append(f'- {c}: {cond.describe(c)}.')
    lines += [''] + dimensions_section(plan) + ['']
    lines += ['**Intervals.** ' + cl.method_text(plan), '', '**Verdicts.** ' + rule_text(), '']
    for c in plan.conditions:
        mine = [s for s in results if s.condition == c]
        a = assessed[c]
        lines += [f'## {c}', '', 'Chattering levels: ' + '; '.join(lv.text for lv in a.levels)
                  + '.', '', front_figure(mine, a, c, figures), '',
                  intervals_figure(a, figures), '', configured_table(mine), '',
                  search_table(mine), '',
                  "**The gains behind each seed's best point** (per level; a point best at "
                  'several levels is one row)', '', chosen_table(a), '']
    lines += ['## The answer', '']
    for c in plan.conditions:
        lines += answer([s for s in results if s.condition == c], assessed[c]) + ['']
    return '\n'.join(lines).rstrip()


def _point(p: an.HeldOut) -> dict[str, Any]:
    return {'index': p.source['index'], 'gains': p.source['gains'],
            'held_out_rmse_rad': p.rmse, 'held_out_chattering_nm': p.chattering,
            'held_out_converged_fraction': p.converged,
            'runs': [r['index'] for r in p.runs]}


def summary(records: Sequence[Record], plan: Plan) -> dict[str, Any]:
    """The fronts, the intervals and the verdicts as data, for results.json."""
    results = an.analyse(records, plan)
    out: dict[str, Any] = {
        'budget': plan.budget, 'batch': plan.batch, 'seeds': plan.seeds,
        'holdout': plan.holdout, 'holdout_points': plan.holdout_points, 'seed': plan.seed,
        'chattering_cap_nm': plan.chattering_cap_nm,
        'searched_dimensions': {law: [
            {'name': d.name, 'low': d.low, 'high': d.high, 'scale': d.scale,
             'declared': d.declared, 'choices': list(d.choices)} for d in dims]
            for law, dims in plan.dims.items()},
        'intervals': cl.intervals_json(plan),
        'searches': [],
        'answer': {},
    }
    for s in results:
        out['searches'].append({
            'variant': s.variant.label, 'name': s.variant.name, 'law': s.variant.law,
            'observer': s.variant.observer, 'condition': s.condition,
            'replicate': s.replicate, 'seed': s.seed,
            'sampler_seed': search_seed(s.seed, s.variant, s.condition),
            'evaluations': len(s.evaluations), 'converged': s.converged, 'raised': s.failed,
            'front': [r['index'] for r in s.front],
            'knee': s.front[s.knee]['index'] if s.front and s.knee is not None else None,
            'held_out_points': [_point(p) for p in s.points],
            'held_out_front': [p.source['index'] for p in s.held_front],
            'reference': s.reference['index'] if s.reference else None,
            'reference_held_out': _point(s.reference_held) if s.reference_held else None,
        })
    for c in plan.conditions:
        mine = [s for s in results if s.condition == c]
        a = cl.assess(results, records, plan, c)
        seeds = sorted({s.replicate for s in mine})
        out['answer'][c] = {
            **cl.assessment_json(a),
            'combined_front': {str(plan.replicate_seed(k)): an.segments(an.combined_front(
                [s for s in mine if s.replicate == k])) for k in seeds},
            'coverage': {str(plan.replicate_seed(k)): an.coverages(
                [s for s in mine if s.replicate == k]) for k in seeds},
            'text': answer(mine, a),
        }
    return out
