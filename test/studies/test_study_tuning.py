"""``fara study tuning``: the searched box comes from the declarations, the search is
deterministic for a seed (whatever order the runs finish in, locally or on a Dask cluster), a
bad box gives non-converged runs rather than a crash, and a tiny budget runs end to end.

The closed-loop runs are short (2.1-2.3 s simulated); the ask-tell tests use a synthetic
runner so that they exercise the loop, not the simulator."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fara_bringup.cli import main
from fara_common.parameters import ParamSpec, check_spec, param, specs
from fara_controller.config import GAIN_GROUPS
from fara_controller.laws import LAWS
from fara_controller.laws.nftsmc import NftsmcGains
from fara_studies import run as study_run
from fara_studies.robustness import RANGES
from fara_studies.run import RunSpec, execute
from fara_studies.studies import STUDIES
from fara_studies.tuning import conditions as cond
from fara_studies.tuning import pareto
from fara_studies.tuning.levels import chattering_levels
from fara_studies.tuning.plan import annotate, search_front
from fara_studies.tuning.search import Search, Variant, search_seed, variants
from fara_studies.tuning.space import LOG_DECADES, OPEN_MARGIN, Dimension, space
from fara_studies.tuning.verdict import UNDECIDED

TINY = ['--duration', '2.3', '--holdout', '1', '--holdout-points', '2', '--batch', '2',
        '--seeds', '2']


def strip(records: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != 'wall_time_s'} for r in records]


# -- the searched box ---------------------------------------------------------------------


def _expected(spec: ParamSpec) -> tuple[float, float, bool]:
    """The rule of space.py, restated: log for a quantity with a unit, from the declared low
    bound if positive, else 7 decades below the ceiling; linear for an exponent, open ends
    pulled in by 1e-3 of the interval."""
    lo, hi = float(spec.low), float(spec.high)  # type: ignore[arg-type]
    if spec.unit:
        return (lo if lo > 0 else hi / 10**LOG_DECADES), hi, True
    m = OPEN_MARGIN * (hi - lo)
    return (lo + m if spec.low_open else lo), (hi - m if spec.high_open else hi), False


@pytest.mark.parametrize('law', list(LAWS))
def test_every_declared_gain_is_searched_inside_its_declaration(law: str) -> None:
    dims = {d.name: d for d in space(law)}
    declared = specs(GAIN_GROUPS[law])
    floats = [s for s in declared if s.kind == 'float']
    assert set(dims) - {'q/p'} == {s.name for s in floats}
    for s in floats:
        d = dims[s.name]
        assert (d.low, d.high, d.log) == pytest.approx(_expected(s)), s.name
        check_spec(s, d.low)  # both ends satisfy the declaration (open ends excluded)
        check_spec(s, d.high)
        assert d.low < d.high
    if law == 'nftsmc':
        pairs = [tuple(int(v) for v in c.split('/')) for c in dims['q/p'].choices]
        ratios = [q / p for q, p in pairs]
        assert len(set(ratios)) == len(ratios) == 9 and ratios == sorted(ratios)
        for q, p in pairs:
            assert q % 2 == 1 and p % 2 == 1 and 1 < q / p < 2 and p <= 9
            NftsmcGains(q=q, p=p)  # accepted by the law itself


def test_the_box_follows_a_changed_declaration() -> None:
    @dataclass(frozen=True)
    class Gains:
        k: float = param(1.0, 'a gain', unit='1/s', gt=0.0, high=50.0)
        a: float = param(0.5, 'an exponent', gt=0.2, lt=0.8)
        e: float = param(1e-3, 'a threshold', unit='rad', low=1e-6, high=0.1)

    dims = {d.name: d for d in space('fake', Gains)}
    assert (dims['k'].low, dims['k'].high, dims['k'].log) == pytest.approx((5e-6, 50.0, True))
    assert (dims['a'].low, dims['a'].high, dims['a'].log) == pytest.approx(
        (0.2 + 6e-4, 0.8 - 6e-4, False))
    assert (dims['e'].low, dims['e'].high, dims['e'].log) == pytest.approx((1e-6, 0.1, True))


def test_variants_are_every_law_with_and_without_the_observer() -> None:
    vs = variants(('proposed', 'smc', 'ctc'))
    assert [(v.law, v.observer) for v in vs] == [
        ('proposed', True), ('proposed', False), ('smc', False), ('smc', True),
        ('ctc', True), ('ctc', False)]
    assert Variant('proposed', False).control == {'use_observer': False}
    assert Variant('smc', True).observer_term and not Variant('smc', True).control
    assert not Variant('ctc', True).observer_term and Variant('ctc', True).control == {}


# -- samples ------------------------------------------------------------------------------


def test_samples_are_seeded_disjoint_and_in_the_robustness_ranges() -> None:
    a = cond.search_sample('realistic', 3, 7)
    assert a == cond.search_sample('realistic', 3, 7)
    assert a.plant != cond.search_sample('realistic', 3, 8).plant
    assert a.plant != cond.search_sample('realistic', 4, 7).plant
    assert a.plant != cond.holdout_sample('realistic', 3, 7).plant  # another stream
    assert a.plant['encoder_bits'] == 20 and a.command_delay_steps == 1
    for k in range(50):
        for s in (cond.search_sample('realistic', 0, k), cond.holdout_sample('realistic', 0, k)):
            for name in ('mass_error', 'coulomb_nm', 'viscous_nms'):
                lo, hi = RANGES[name]
                assert all(lo <= v <= hi for v in s.plant[name])
            assert 'disturbance_amplitude_nm' not in s.plant  # the paper's disturbance
        q0 = cond.holdout_sample('ideal', 0, k).plant['q0_rad']
        assert all(abs(v) <= cond.HOLDOUT_Q0_RAD for v in q0)
    assert cond.search_sample('ideal', 0, 5).plant == {} == cond.nominal('ideal').plant
    assert cond.nominal('realistic').plant == {'encoder_bits': 20}


# -- Pareto helpers -----------------------------------------------------------------------


def test_front_knee_spread_and_coverage() -> None:
    pts = [(1.0, 10.0), (2.0, 5.0), (2.0, 6.0), (4.0, 1.0), (5.0, 5.0), (1.0, 10.0),
           (3.0, 4.9)]
    assert pareto.front(pts) == [0, 1, 6, 3]
    f = [pts[i] for i in pareto.front(pts)]
    # Normalised log distance to the ideal corner (1, 1): (2, 5) and (3, 4.9) are inside.
    assert f[pareto.knee(f)] in {(2.0, 5.0), (3.0, 4.9)}
    assert pareto.knee([(1e-6, 1.0)]) == 0
    assert pareto.spread(10, 4, first=[0, 9, 5]) == [0, 2, 5, 9]  # the largest gap's middle
    assert pareto.spread(10, 3) == [0, 4, 9]  # 4 and 5 tie: the lower
    assert pareto.spread(10, 2, first=[4]) == [0, 4]
    assert pareto.spread(3, 5) == [0, 1, 2]
    assert pareto.coverage([(1.0, 1.0)], [(2.0, 2.0), (0.5, 3.0)]) == 0.5
    assert pareto.coverage([(1.0, 1.0)], []) is None


# -- the ask-tell loop --------------------------------------------------------------------


def synthetic(spec: RunSpec) -> dict[str, Any]:
    """A made-up record from the gains alone: a smooth trade-off, non-converged in a corner."""
    g = spec.control
    x = sum(math.log10(float(v)) for k, v in sorted(g.items())
            if k.startswith(spec.controller + '.') and k.split('.')[1] != 'q')
    rmse = 10.0 ** (-6 + math.sin(x))
    chat = 10.0 ** (1 + math.cos(x))
    rec = study_run._head(spec)
    rec.update({'error': None, 'rmse_rad': [rmse] * 3, 'chattering_nm': [chat] * 3,
                'max_abs_error_rad': [rmse * 10] * 3, 'converged': math.sin(3 * x) > -0.9})
    return rec


class FakeRunner:
    """Runs nothing: synthetic records, handed to ``on_record`` in ``order``."""

    def __init__(self, order: str) -> None:
        self.order = order
        self.batches: list[int] = []

    def run(self, batch: list[RunSpec], on_record: Any) -> list[dict[str, Any]]:
        self.batches.append(len(batch))
        recs = [synthetic(s) for s in batch]
        idx = list(range(len(batch)))
        for i in (reversed(idx) if self.order == 'reverse' else idx):
            on_record(i, recs[i])
        return recs


def tuning_args(**kw: Any) -> argparse.Namespace:
    base = {'laws': ('proposed', 'nftsmc'), 'conditions': ('ideal',), 'budget': 12,
            'batch': 4, 'holdout': 2, 'holdout_points': 3, 'seed': 0, 'duration': 2.3,
            'config_dir': None, 'seeds': 1, 'chattering_cap': 1.0}
    return argparse.Namespace(**{**base, **kw})


def run_fake(order: str, **kw: Any) -> tuple[list[dict[str, Any]], FakeRunner]:
    study = STUDIES['tuning']
    args = tuning_args(**kw)
    refs = study.specs(args)
    runner = FakeRunner(order)
    seen: dict[int, dict[str, Any]] = {}
    records = study.execute(runner, refs, args, seen.__setitem__, lambda n: None)
    assert sorted(seen) == [r['index'] for r in records] == list(range(len(records)))
    return records, runner


def test_search_is_deterministic_and_told_in_spec_order() -> None:
    a, runner = run_fake('forward')
    b, _ = run_fake('reverse')  # the runs "finish" in the opposite order
    assert a == b
    # 4 variants x (nominal + 2 held-out) references with round 0, then 3 rounds of 4 x 4.
    assert runner.batches[:3] == [12 + 16, 16, 16]
    searched = [r for r in a if r['role'] == 'search']
    assert len(searched) == 4 * 12
    c, _ = run_fake('forward', seed=1)
    assert [r['gains'] for r in c if r['role'] == 'search'] != \
        [r['gains'] for r in searched]
    # The sampler learns: later rounds find better points than its random start.
    for v in ('proposed + observer', 'nftsmc'):
        mine = [r for r in searched if r['variant'] == v]
        assert min(r['rmse_worst_rad'] for r in mine[4:]) <= min(
            r['rmse_worst_rad'] for r in mine[:4])


def _searches(records: list[dict[str, Any]], replicate: int = 0) -> dict[str, list[Any]]:
    """Per search, what it asked and what it was told: (trial, gains, sample seed, RMSE,
    chattering, converged), in asking order."""
    out: dict[str, list[Any]] = {}
    for r in records:
        if r['role'] == 'search' and r['replicate'] == replicate:
            out.setdefault(r['search'], []).append(
                (r['trial'], r['gains'], r['sample_seed'], r['rmse_worst_rad'],
                 r['chattering_worst_nm'], r['converged']))
    return out


def test_one_seed_is_the_search_as_derived_before_seeds() -> None:
    """--seeds 1: one search per variant and condition, its sampler seeded by search_seed(S,
    variant, condition) and its evaluations on search samples [S, 0, k], the derivation of the
    study before it had seeds: a search run here by hand from those seeds asks the same points
    and is told the same values."""
    args = tuning_args(seed=3, conditions=('ideal', 'realistic'), laws=('nftsmc',))
    records, _ = run_fake('forward', seed=3, conditions=('ideal', 'realistic'),
                          laws=('nftsmc',))
    got = _searches(records)
    plan = STUDIES['tuning'].plan(args)
    assert {r['replicate'] for r in records if r['role'] != 'reference'} == {0}
    for c in plan.conditions:
        for v in plan.variants:
            s = Search(v, c, plan.dims[v.law], 3, n_startup=2 * plan.batch)
            assert s.seed == search_seed(3, v, c)
            mine = got[f'{v.label} / {c}']
            by_hand = []
            while s.asked < plan.budget:
                asked = s.ask(min(plan.batch, plan.budget - s.asked))
                for trial, point in asked:
                    sample = cond.search_sample(c, 3, trial.number)
                    spec = plan.spec(0, v, c, sample, 'search', point, 0, trial=trial.number)
                    rec = annotate(synthetic(spec))
                    by_hand.append((trial.number, point, list(sample.seed),
                                    rec['rmse_worst_rad'], rec['chattering_worst_nm'],
                                    rec['converged']))
                    s.tell(trial, rec)
            assert mine == by_hand
            if c == 'realistic':
                assert [m[2] for m in mine] == [[3, cond.SEARCH_STREAM, k]
                                                for k in range(plan.budget)]


def test_seed_k_is_the_study_of_seed_plus_k_and_seeds_run_one_after_the_other() -> None:
    one, _ = run_fake('forward')
    three, runner = run_fake('forward', seeds=3)
    # Replicate 0 first, whole (searches and held-out), then 1, then 2: a one-seed study is
    # the first part of a three-seed one, record for record.
    assert three[:len(one)] == one
    assert [r['replicate'] for r in three if r['role'] != 'reference'] == sorted(
        r['replicate'] for r in three if r['role'] != 'reference')
    for k in (1, 2):
        alone, _ = run_fake('forward', seed=k)
        assert _searches(three, k) == _searches(alone, 0)
        mine = [r for r in three if r.get('replicate') == k]
        assert all(r['seed'] == k for r in mine)
    # The references run once; the held-out samples are the same for every seed and none of
    # them is a search sample of any seed.
    assert sum(r['role'] == 'reference' for r in three) == sum(
        r['role'] == 'reference' for r in one)
    held = {k: {tuple(r['sample_seed']) for r in three
                if r['role'] == 'holdout' and r['replicate'] == k} for k in range(3)}
    assert held[0] == held[1] == held[2] and len(held[0]) == 2
    searched = {tuple(r['sample_seed']) for r in three if r['role'] == 'search'}
    assert not held[0] & searched


def test_the_held_out_picks_include_the_best_point_within_each_level() -> None:
    """The most accurate front point whose searched chattering is within each bounded level
    is re-run, even when --holdout-points leaves room for few others."""
    records, _ = run_fake('forward', holdout_points=4, budget=24, chattering_cap=5.0)
    plan = STUDIES['tuning'].plan(tuning_args(holdout_points=4, budget=24,
                                              chattering_cap=5.0))
    levels = chattering_levels(records, 'ideal', 5.0)
    assert levels[1].nm is not None and levels[2].nm == 5.0
    held = {r['front_point'] for r in records if r['role'] == 'holdout'}
    for v in plan.variants:
        evals = [r for r in records if r['role'] == 'search' and r['variant'] == v.label]
        front, _ = search_front(evals)
        for level in levels[1:]:
            within = [r for r in front if r['chattering_worst_nm'] <= level.nm]
            if within:
                assert within[0]['index'] in held, (v.label, level.key)


def test_a_search_sees_only_its_own_law_seed() -> None:
    """A law's search does not depend on which other laws run beside it."""
    alone, _ = run_fake('forward', laws=('nftsmc',))
    both, _ = run_fake('forward')
    def pick(recs: list[dict[str, Any]]) -> list[Any]:
        return [(r['gains'], r['rmse_worst_rad']) for r in recs
                if r['role'] == 'search' and r['controller'] == 'nftsmc']

    assert pick(alone) == pick(both)


def test_held_out_points_are_front_points_on_unseen_samples() -> None:
    records, _ = run_fake('forward')
    by_index = {r['index']: r for r in records}
    held = [r for r in records if r['role'] == 'holdout']
    assert held
    search_seeds = {tuple(r['sample_seed']) for r in records if r['role'] == 'search'}
    for r in held:
        src = by_index[r['front_point']]
        assert src['role'] == 'search' and src['converged'] and src['gains'] == r['gains']
        assert src['variant'] == r['variant'] and tuple(r['sample_seed']) not in search_seeds
    per_point: dict[int, int] = {}
    for r in held:
        per_point[r['front_point']] = per_point.get(r['front_point'], 0) + 1
    assert set(per_point.values()) == {2}  # --holdout 2 samples each
    per_search: dict[str, set[int]] = {}
    for r in held:
        per_search.setdefault(r['search'], set()).add(r['front_point'])
    assert all(len(v) <= 3 for v in per_search.values())  # --holdout-points 3


def test_search_tells_infeasible_runs_below_converged_ones() -> None:
    dims = [Dimension('k', 1e-3, 1e3, True, '')]
    s = Search(Variant('smc', False), 'ideal', dims, seed=0, n_startup=4)
    trials = s.ask(3)
    recs = [{'rmse_rad': [1e-6] * 3, 'chattering_nm': [1.0] * 3, 'converged': True,
             'error': None, 'max_abs_error_rad': [1e-5] * 3},
            {'rmse_rad': [1e-1] * 3, 'chattering_nm': [1e3] * 3, 'converged': False,
             'error': None, 'max_abs_error_rad': [1.0] * 3},
            {'error': 'RuntimeError: boom'}]
    for (t, _), r in zip(trials, recs):
        s.tell(t, r)
    done = s.study.trials
    assert done[0].constraints == {'converged': 0.0}
    assert done[1].constraints['converged'] == pytest.approx(3.0)  # log10(1 rad / 1e-3 rad)
    assert done[2].constraints['converged'] == 10.0 and done[2].values == [3.0, 9.0]
    assert done[0].values == pytest.approx([-6.0, 0.0])


# -- closed-loop runs through the CLI -----------------------------------------------------


def run_cli(out: Path, *extra: str) -> dict[str, Any]:
    assert main(['study', 'tuning', '--out', str(out), *TINY, *extra]) == 0
    return json.loads((out / 'results.json').read_text())


@pytest.fixture(scope='module')
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    out = tmp_path_factory.mktemp('tuning') / 'out'
    return out, run_cli(out, '--budget', '4', '--laws', 'proposed,nftsmc', '--jobs', '2')


def test_a_tiny_budget_runs_end_to_end(tiny: tuple[Path, dict[str, Any]]) -> None:
    out, data = tiny
    assert data['study'] == 'tuning' and data['partial'] is False
    runs = data['runs']
    assert [r['index'] for r in runs] == list(range(len(runs)))
    for r in runs:
        assert {'controller', 'condition', 'gains', 'seed', 'sample_seed', 'rmse_worst_rad',
                'chattering_worst_nm', 'converged', 'role', 'variant'} <= set(r)
        assert r['error'] is None
        if r['rmse_worst_rad'] is not None:
            assert r['rmse_worst_rad'] == max(r['rmse_rad'])
            assert r['chattering_worst_nm'] == max(r['chattering_nm'])
    searched = [r for r in runs if r['role'] == 'search']
    per_search: dict[tuple[str, int], int] = {}
    for r in searched:
        key = (r['search'], r['replicate'])
        per_search[key] = per_search.get(key, 0) + 1
    assert per_search == {(f'{v} / {c}', k): 4 for v in ('proposed + observer', 'proposed',
                                                         'nftsmc', 'nftsmc + observer')
                          for c in ('ideal', 'realistic') for k in (0, 1)}
    assert data['seeds'] == 2 and data['holdout'] == 1
    refs = [r for r in runs if r['role'] == 'reference']
    assert len(refs) == 8 * 2  # 4 variants x 2 conditions x (nominal + 1 held-out)
    prop = next(r for r in refs if r['variant'] == 'proposed + observer')
    assert prop['gains']['kappa2'] == 40.0 and prop['reference'] == 'Table 2'
    assert [s['variant'] for s in data['searches']][:4] == [
        'proposed + observer', 'proposed', 'nftsmc', 'nftsmc + observer']
    assert [(s['replicate'], s['seed']) for s in data['searches']] == [(0, 0)] * 8 + [(1, 1)] * 8
    assert set(data['answer']) == {'ideal', 'realistic'}
    report = (out / 'report.md').read_text()
    for c in ('ideal', 'realistic'):
        for name in (f'tuning_{c}', f'tuning_{c}_intervals'):
            assert f'![{name}](figures/{name}.png)' in report
            assert (out / 'figures' / f'{name}.png').stat().st_size > 10_000
    assert '## The answer' in report and 'Searched gains' in report


def test_the_answer_carries_ratios_bounds_and_verdicts_and_the_report_quotes_them(
        tiny: tuple[Path, dict[str, Any]]) -> None:
    out, data = tiny
    report = (out / 'report.md').read_text()
    assert data['intervals']['method'] in report and data['intervals']['rule'] in report
    assert data['intervals']['confidence'] == 0.95
    for c in ('ideal', 'realistic'):
        a = data['answer'][c]
        assert a['seeds'] == [0, 1] and a['holdout_samples'] == 1
        assert [lv['key'] for lv in a['levels']] == ['unconstrained', 'configured', 'cap']
        usable = [lv['key'] for lv in a['levels'] if lv['chattering_nm'] is not None
                  or lv['key'] == 'unconstrained']
        assert a['levels'][2]['chattering_nm'] == 1.0
        # 4 variants: NFTSMC than SMC needs SMC (not run); proposed + observer than NFTSMC,
        # than NFTSMC + observer; the observer for both laws.
        claims = list(dict.fromkeys(x['claim'] for x in a['comparisons']))
        assert claims == ['proposed + observer more accurate than NFTSMC',
                          'proposed + observer more accurate than NFTSMC + observer',
                          'proposed + observer more accurate than proposed',
                          'NFTSMC + observer more accurate than NFTSMC']
        assert len(a['comparisons']) == len(claims) * len(usable)
        for x in a['comparisons']:
            assert set(x['ratio']) == {'value', 'low', 'high', 'text'}
            assert x['verdict'] == UNDECIDED and 'a verdict needs at least 5' in x['reason']
            assert f"{x['ratio']['text']}: {x['verdict']}" in report
            lo, hi = x['ratio']['low'], x['ratio']['high']
            if lo is not None and hi is not None and x['ratio']['value'] is not None:
                assert lo <= x['ratio']['value'] * (1 + 1e-12) and \
                    x['ratio']['value'] <= hi * (1 + 1e-12)
        for b in a['best']:
            assert len(b['per_seed_rmse_rad']) == 2
            if b['rmse_rad']['value'] is not None:
                assert b['rmse_rad']['text'] in report


def test_the_report_states_no_verdict_the_rule_did_not_compute(
        tiny: tuple[Path, dict[str, Any]]) -> None:
    """Without the rule's own paragraph and the verdict cells, no word of a verdict is left:
    the report says nothing stronger than the computed verdicts."""
    out, data = tiny
    report = (out / 'report.md').read_text().replace(data['intervals']['rule'], '')
    for c in ('ideal', 'realistic'):
        for x in data['answer'][c]['comparisons']:
            report = report.replace(f": {x['verdict']}", '')
    for word in ('holds', 'refuted', 'does not hold', 'fails', 'beats', 'matches',
                 'outperform', UNDECIDED):
        assert word not in report.replace('Every verdict here is "' + UNDECIDED, ''), word


def test_every_record_is_reproducible_from_its_spec(tiny: tuple[Path, dict[str, Any]]) -> None:
    _, data = tiny
    runs = data['runs']
    picks = [next(r for r in runs if r['role'] == role and r['condition'] == 'realistic')
             for role in ('search', 'holdout', 'reference') if any(
                 x['role'] == role and x['condition'] == 'realistic' for x in runs)]
    for r in picks:
        spec = RunSpec(r['study'], r['index'], r['controller'], r['duration_s'],
                       settings={k: r[k] for k in r['settings']}, seed=r['seed'],
                       **{k: v for k, v in r['spec'].items() if k != 'duration_s'})
        again = execute(spec)
        assert again['rmse_rad'] == r['rmse_rad'] and again['chattering_nm'] == \
            r['chattering_nm']


def test_the_same_seed_gives_the_same_fronts(tiny: tuple[Path, dict[str, Any]],
                                             tmp_path: Path) -> None:
    _, first = tiny
    again = run_cli(tmp_path / 'again', '--budget', '4', '--laws', 'proposed,nftsmc',
                    '--jobs', '1')
    assert strip(again['runs']) == strip(first['runs'])
    assert again['searches'] == first['searches'] and again['answer'] == first['answer']


def test_a_dask_cluster_gives_the_same_fronts(tiny: tuple[Path, dict[str, Any]],
                                              tmp_path: Path) -> None:
    distributed = pytest.importorskip('distributed')
    _, local = tiny
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host='127.0.0.1') as cluster:
        got = run_cli(tmp_path / 'dask', '--budget', '4', '--laws', 'proposed,nftsmc',
                      '--scheduler', cluster.scheduler_address)
    assert strip(got['runs']) == strip(local['runs'])
    assert got['searches'] == local['searches'] and got['answer'] == local['answer']


def test_a_bad_box_gives_non_converged_runs_not_a_crash(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """A PD box far too soft to pull in the 0.1 rad initial error (kp <= 0.01 1/s^2, kd <= 0.01
    1/s: the error decays with a time constant of at least 100 s). (An unstable box, kd h >=
    3, is no such test: the saturated torque then flips sign every step and holds |e| below
    1e-3 rad, a converged run with ~600 N m of chattering.)"""
    bad = {'ctc': [Dimension('kp', 1e-3, 1e-2, True, ''), Dimension('kd', 1e-3, 1e-2, True, '')]}
    monkeypatch.setattr(STUDIES['tuning'], 'dims_override', bad)
    out = tmp_path / 'bad'
    data = run_cli(out, '--budget', '4', '--laws', 'ctc', '--conditions', 'ideal',
                   '--jobs', '2')
    searched = [r for r in data['runs'] if r['role'] == 'search']
    assert len(searched) == 2 * 2 * 4 and not any(r['converged'] for r in searched)
    assert all(r['error'] is None for r in searched)
    assert all(s['front'] == [] and s['held_out_points'] == [] for s in data['searches'])
    assert not [r for r in data['runs'] if r['role'] == 'holdout']
    report = (out / 'report.md').read_text()
    assert 'no re-evaluated point converged' in report
    assert (out / 'figures' / 'tuning_ideal.png').exists()
    assert 'Traceback' not in capsys.readouterr().err


@pytest.mark.parametrize(('argv', 'message'), [
    (['--budget', '0'], 'argument --budget'),
    (['--conditions', 'ideal,lab'], 'argument --conditions'),
    (['--conditions', 'ideal,ideal'], 'argument --conditions'),
    (['--holdout', '0'], 'argument --holdout'),
    (['--seeds', '0'], 'argument --seeds'),
    (['--seeds', '101'], 'argument --seeds'),
    (['--chattering-cap', '0'], 'argument --chattering-cap'),
    (['--chattering-cap', 'nan'], 'argument --chattering-cap'),
    (['--chattering-cap', 'much'], 'argument --chattering-cap'),
])
def test_bad_tuning_options_are_usage_errors(tmp_path: Path, argv: list[str], message: str,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / 'out'
    with pytest.raises(SystemExit) as exc:
        main(['study', 'tuning', '--out', str(out), *argv])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err.strip().splitlines()[-1]
    assert not out.exists()


def test_records_hold_no_nan(tiny: tuple[Path, dict[str, Any]]) -> None:
    _, data = tiny
    json.dumps(data, allow_nan=False)
    vals = [r['rmse_worst_rad'] for r in data['runs'] if r['rmse_worst_rad'] is not None]
    assert vals and np.all(np.isfinite(vals))
