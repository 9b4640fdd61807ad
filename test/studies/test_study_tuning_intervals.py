"""The tuning study's intervals and verdicts: the crossed bootstrap covers a known ratio at
about its nominal rate (and at the rate its documented limit predicts with few seeds), the
selection within a chattering level and the eligibility rule do what they say, and the
verdict rule gives each of its three outcomes where it should."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fara_studies.tuning import intervals as iv
from fara_studies.tuning.claims import OBSERVER, PAPER, SAME_OBSERVER, claims, number_text
from fara_studies.tuning.levels import CAP, CONFIGURED, UNCONSTRAINED, chattering_levels
from fara_studies.tuning.search import Variant, variants
from fara_studies.tuning.verdict import (
    HOLDS,
    MIN_HOLDOUT,
    MIN_SEEDS,
    REFUTED,
    UNDECIDED,
    judge,
)


def synthetic(rng: np.random.Generator, base: float, seeds: int, samples: int,
              seed_sd: float, sample_sd: float, noise_sd: float,
              shared: np.ndarray | None = None) -> iv.Candidates:
    """One point per seed: RMSE = base * exp(seed_sd Z_k) * exp(sample_sd W_j + noise_sd N_kj)
    (``shared``: W_j given, the same held-out samples for two variants). The seeds' median of
    the mean over an infinite held-out set is base * exp((sample_sd^2 + noise_sd^2) / 2)."""
    s = np.exp(seed_sd * rng.standard_normal((seeds, 1, 1)))
    w = shared if shared is not None else rng.standard_normal(samples)
    e = np.exp(sample_sd * w[None, None, :] + noise_sd * rng.standard_normal((seeds, 1,
                                                                              samples)))
    rmse = base * s * e
    return iv.Candidates(rmse, np.ones_like(rmse), np.ones((seeds, 1), dtype=bool))


def coverage(seeds: int, seed_sd: float, sample_sd: float, noise_sd: float,
             shared: bool = False, trials: int = 300) -> tuple[float, float]:
    """Fraction of synthetic studies whose interval covers the true value of one variant, and
    of the ratio of two (true ratio 2)."""
    rng = np.random.default_rng(12345)
    samples = 20
    hit_one = hit_ratio = 0
    truth = 2.0 * math.exp((sample_sd ** 2 + noise_sd ** 2) / 2)
    for _ in range(trials):
        w = rng.standard_normal(samples) if shared else None
        a = synthetic(rng, 2.0, seeds, samples, seed_sd, sample_sd, noise_sd, w)
        b = synthetic(rng, 1.0, seeds, samples, seed_sd, sample_sd, noise_sd, w)
        draws = iv.Draws.of(seeds, samples, rng, 1000)
        ra = iv.replicates(a, None, draws)
        one = iv.interval(iv.estimate(a, None), ra)
        hit_one += one.low <= truth <= one.high
        ratio = iv.ratio(a, b, None, draws)
        hit_ratio += ratio.low <= 2.0 <= ratio.high
    return hit_one / trials, hit_ratio / trials


@pytest.mark.parametrize(('seed_sd', 'sample_sd', 'noise_sd', 'shared'), [
    (0.3, 0.3, 0.1, False),  # seeds and samples alike
    (0.5, 0.05, 0.05, False),  # the seeds dominate
    (0.1, 0.3, 0.1, True),  # the samples dominate, the same samples for both variants
])
def test_the_bootstrap_covers_a_known_value_and_ratio_at_about_the_nominal_rate(
        seed_sd: float, sample_sd: float, noise_sd: float, shared: bool) -> None:
    """Five seeds, twenty samples, 300 synthetic studies: a 95 % interval covers the truth in
    0.95 +- 3 binomial sd (0.013) of them, less what five seeds can give (their range covers
    the median with probability 0.9375): [0.90, 0.99]."""
    one, ratio = coverage(5, seed_sd, sample_sd, noise_sd, shared)
    assert 0.90 <= one <= 0.99
    assert 0.90 <= ratio <= 0.99


def test_with_three_seeds_the_coverage_is_what_the_stated_limit_says() -> None:
    """Seeds dominating, three of them: the interval is about their range, which covers the
    median with probability 1 - 2^(1-3) = 0.75 (the reason a verdict needs 5 seeds)."""
    one, ratio = coverage(3, 0.5, 0.02, 0.02)
    assert iv.seed_coverage(3) == 0.75
    assert abs(one - 0.75) < 0.08 and abs(ratio - 0.75) < 0.08
    assert iv.seed_coverage(MIN_SEEDS) == pytest.approx(0.9375)


def test_an_interval_that_ignored_the_seeds_would_fail_the_coverage() -> None:
    """The test above can fail: resampling only the held-out samples (every replicate keeps
    the seeds as they are) covers the seeds-dominated truth far less often."""
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(200):
        a = synthetic(rng, 2.0, 5, 20, 0.5, 0.05, 0.05)
        draws = iv.Draws.of(5, 20, rng, 500)
        frozen = iv.Draws(np.tile(np.arange(5), (draws.n, 1)), draws.samples)
        i = iv.interval(iv.estimate(a, None), iv.replicates(a, None, frozen))
        hits += i.low <= 2.0 * math.exp((0.05 ** 2 * 2) / 2) <= i.high
    assert hits / 200 < 0.5


def test_the_statistic_selects_within_the_level_and_only_eligible_points() -> None:
    # Two seeds, three points, four samples.
    rmse = np.array([[[1.0, 1.0, 1.0, 1.0], [0.5, 0.5, 0.5, 0.5], [0.1, 0.1, 0.1, 0.1]],
                     [[2.0, 2.0, 2.0, 2.0], [3.0, 3.0, 3.0, 3.0], [np.nan] * 4]])
    chat = np.array([[[0.1] * 4, [1.0] * 4, [9.0] * 4],
                     [[5.0] * 4, [0.2] * 4, [np.nan] * 4]])
    eligible = np.array([[True, True, False], [True, True, False]])  # point 3 diverged once
    c = iv.Candidates(rmse, chat, eligible)
    assert list(iv.best_per_seed(c, None)) == [0.5, 2.0]  # 0.1 is not eligible
    assert list(iv.best_points(c, None)) == [1, 0]
    assert list(iv.best_per_seed(c, 0.5)) == [1.0, 3.0]
    assert list(iv.best_per_seed(c, 0.15)) == [1.0, math.inf]
    assert list(iv.best_points(c, 0.15)) == [0, -1]
    assert iv.estimate(c, None) == 1.25  # the median of two
    assert iv.estimate(c, 0.15) == math.inf
    identity = iv.Draws(np.array([[0, 1]]), np.array([[0, 1, 2, 3]]))
    assert list(iv.replicates(c, None, identity)) == [1.25]
    with pytest.raises(ValueError, match='non-finite'):
        iv.Candidates(rmse, chat, np.ones((2, 3), dtype=bool))


def test_the_selection_is_redone_in_every_replicate() -> None:
    """Two points whose order depends on the samples: each replicate takes the better one
    on the samples it drew, so the replicates are never above the better of the two means."""
    rmse = np.array([[[1.0, 3.0, 1.0, 3.0], [2.0, 2.0, 2.0, 2.0]]])
    c = iv.Candidates(rmse, np.ones_like(rmse), np.ones((1, 2), dtype=bool))
    draws = iv.Draws.of(1, 4, np.random.default_rng(0), 400)
    reps = iv.replicates(c, None, draws)
    means = [rmse[0, p][draws.samples].mean(axis=1) for p in (0, 1)]
    assert np.allclose(reps, np.minimum(*means))
    assert reps.min() < 2.0 and reps.max() == 2.0


def test_ratios_of_missing_points() -> None:
    assert iv.ratio_replicates(np.array([1.0, math.inf]), np.array([math.inf, math.inf])
                               ).tolist()[0] == 0.0
    both = iv.interval(math.nan, np.array([1.0, math.nan]))
    assert not both.defined
    one = iv.interval(math.inf, np.array([math.inf] * 10))
    assert one.defined and one.low == math.inf


def _i(low: float, high: float) -> iv.Interval:
    return iv.Interval(math.sqrt(low * high) if math.isfinite(high) else low, low, high)


@pytest.mark.parametrize(('interval', 'verdict'), [
    (_i(0.5, 0.9), HOLDS),
    (_i(0.01, 0.999), HOLDS),
    (_i(1.2, 3.0), REFUTED),
    (_i(1.001, math.inf), REFUTED),
    (_i(0.8, 1.2), UNDECIDED),
    (_i(0.0, math.inf), UNDECIDED),
    (_i(1.0, 2.0), UNDECIDED),  # touching 1 is not excluding it
    (_i(0.5, 1.0), UNDECIDED),
    (iv.Interval(math.nan, math.nan, math.nan), UNDECIDED),
])
def test_the_rule_gives_each_outcome(interval: iv.Interval, verdict: str) -> None:
    assert judge(interval, MIN_SEEDS, MIN_HOLDOUT).verdict == verdict


def test_the_rule_gives_no_verdict_below_its_budget() -> None:
    clear = _i(0.1, 0.2)
    assert judge(clear, MIN_SEEDS, MIN_HOLDOUT).verdict == HOLDS
    few_seeds = judge(clear, MIN_SEEDS - 1, 100)
    assert few_seeds.verdict == UNDECIDED and 'seed' in few_seeds.reason
    few_samples = judge(_i(3.0, 4.0), 10, MIN_HOLDOUT - 1)
    assert few_samples.verdict == UNDECIDED and 'held-out' in few_samples.reason
    assert judge(clear, 1, 1).verdict == UNDECIDED


def test_the_comparisons_are_those_the_answer_makes() -> None:
    every = claims(variants(('proposed', 'smc', 'nftsmc', 'ctc')))
    text = [(c.group, c.better.label, c.worse.label) for c in every]
    assert text == [
        (PAPER, 'nftsmc', 'smc'), (PAPER, 'proposed + observer', 'nftsmc'),
        (PAPER, 'proposed + observer', 'smc'),
        (SAME_OBSERVER, 'proposed + observer', 'smc + observer'),
        (SAME_OBSERVER, 'proposed + observer', 'nftsmc + observer'),
        (SAME_OBSERVER, 'proposed + observer', 'ctc + observer'),
        (OBSERVER, 'proposed + observer', 'proposed'), (OBSERVER, 'smc + observer', 'smc'),
        (OBSERVER, 'nftsmc + observer', 'nftsmc'), (OBSERVER, 'ctc + observer', 'ctc')]
    assert [c.text for c in every][5] == 'proposed + observer more accurate than PD + observer'
    some = claims(variants(('proposed', 'nftsmc')))
    assert [(c.better, c.worse) for c in some] == [
        (Variant('proposed', True), Variant('nftsmc', False)),
        (Variant('proposed', True), Variant('nftsmc', True)),
        (Variant('proposed', True), Variant('proposed', False)),
        (Variant('nftsmc', True), Variant('nftsmc', False))]


def test_a_bound_is_never_printed_as_1_when_it_is_not() -> None:
    assert number_text(0.9996) == '0.9996' and number_text(1.00002) == '1.00002'
    assert number_text(1.0) == '1' and number_text(0.93) == '0.93'
    assert number_text(math.inf) == 'inf' and number_text(math.nan) == 'undefined'


def test_a_level_measured_on_the_held_out_samples_is_redrawn_with_them() -> None:
    """The configured gains' own point sits exactly at the level their chattering defines:
    given per sample, the level moves with every draw and the point stays within it; given
    as the fixed mean, about half the draws would put the point above it."""
    chat = np.array([[[0.04, 0.06, 0.05, 0.07]]])
    c = iv.Candidates(np.full((1, 1, 4), 2e-7), chat, np.ones((1, 1), dtype=bool))
    draws = iv.Draws.of(1, 4, np.random.default_rng(1), 500)
    redrawn = iv.replicates(c, chat[0, 0], draws)
    assert np.all(redrawn == 2e-7)
    fixed = iv.replicates(c, float(chat.mean()), draws)
    assert 0.2 < np.mean(np.isinf(fixed)) < 0.8


def _reference(j: int, chattering: float, converged: bool = True,
               variant: str = 'proposed + observer') -> dict[str, object]:
    return {'role': 'reference', 'condition': 'ideal', 'variant': variant,
            'sample': f'held-out {j}', 'chattering_worst_nm': chattering,
            'converged': converged}


def test_the_levels_come_from_the_proposed_laws_configured_runs() -> None:
    runs = [_reference(j, v) for j, v in enumerate((0.04, 0.06))] + [
        {**_reference(0, 0.1), 'sample': 'nominal'}, _reference(0, 9.0, variant='smc')]
    levels = chattering_levels(runs, 'ideal', 1.5)
    assert [lv.key for lv in levels] == [UNCONSTRAINED, CONFIGURED, CAP]
    assert levels[0].nm is None and levels[0].usable
    assert levels[1].nm == pytest.approx(0.05) and levels[1].per_sample == (0.04, 0.06)
    assert levels[2].nm == 1.5 and levels[2].cap == 1.5
    failed = chattering_levels([_reference(0, 0.04), _reference(1, 0.06, False)], 'ideal', 1.0)
    assert failed[1].nm is None and not failed[1].usable
    missing = chattering_levels([_reference(1, 0.04)], 'ideal', 1.0)  # sample 0 absent
    assert missing[1].nm is None
