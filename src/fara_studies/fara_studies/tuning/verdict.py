"""The rule that turns a ratio's interval into a verdict on a claim (no ROS import).

A claim is "A is more accurate than B", judged on the ratio R = RMSE_A / RMSE_B of the two
variants' best held-out RMSE (:mod:`.intervals`) with its 95 % interval [low, high]:

- :data:`HOLDS` if high < 1 (every value the interval admits has A more accurate);
- :data:`REFUTED` if low > 1 (every value has B more accurate);
- :data:`UNDECIDED` ("not distinguishable at this budget") otherwise: the interval contains 1,
  or it is not defined (neither variant has a point within the chattering level), or the
  budget cannot support a verdict: fewer than :data:`MIN_SEEDS` seeds (the interval over K
  seeds is about their range, which covers the seeds' median with probability 1 - 2^(1-K):
  94 % at 5 seeds, 75 % at 3, nothing measured at 1) or fewer than :data:`MIN_HOLDOUT`
  held-out samples per point.

No margin of practical equivalence: a ratio of 0.99 whose interval excludes 1 "holds". The
verdict says only which way the interval lies; its size is in the ratio beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

from fara_studies.tuning.intervals import Interval, seed_coverage

HOLDS = 'holds'
REFUTED = 'refuted'
UNDECIDED = 'not distinguishable at this budget'
VERDICTS = (HOLDS, REFUTED, UNDECIDED)
MIN_SEEDS = 5
MIN_HOLDOUT = 20


@dataclass(frozen=True)
class Verdict:
    verdict: str
    reason: str


def judge(ratio: Interval, seeds: int, samples: int) -> Verdict:
    """The verdict on "A is more accurate than B" from R = RMSE_A / RMSE_B (module docstring),
    ``seeds`` independent searches per variant, ``samples`` held-out samples per point."""
    if seeds < MIN_SEEDS:
        return Verdict(UNDECIDED, f'{seeds} seed(s): a verdict needs at least {MIN_SEEDS} (the '
                       f'interval over {seeds} covers the seeds\' median with probability '
                       f'{seed_coverage(seeds):.0%} at best)')
    if samples < MIN_HOLDOUT:
        return Verdict(UNDECIDED, f'{samples} held-out sample(s) per point: a verdict needs at '
                       f'least {MIN_HOLDOUT}')
    if not ratio.defined:
        return Verdict(UNDECIDED, 'no ratio: neither variant has a point within the level on '
                       'some bootstrap replicates')
    if ratio.high < 1.0:
        return Verdict(HOLDS, 'the whole interval is below 1')
    if ratio.low > 1.0:
        return Verdict(REFUTED, 'the whole interval is above 1')
    return Verdict(UNDECIDED, 'the interval contains 1')


def rule_text() -> str:
    """The rule in one paragraph, for the report and results.json."""
    return (f'A claim "A is more accurate than B" is judged on R = RMSE_A / RMSE_B (best '
            f'held-out RMSE, median over seeds) and its 95 % interval: "{HOLDS}" if the '
            f'interval lies below 1, "{REFUTED}" if it lies above 1, "{UNDECIDED}" if it '
            f'contains 1, is undefined, or rests on fewer than {MIN_SEEDS} seeds or fewer than '
            f'{MIN_HOLDOUT} held-out samples per point (with K seeds the interval covers the '
            f"seeds' median with probability about 1 - 2^(1-K): "
            f'{seed_coverage(MIN_SEEDS):.0%} at {MIN_SEEDS}). No equivalence margin.')
