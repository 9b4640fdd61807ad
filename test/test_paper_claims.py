"""docs/paper.md's numeric claims agree with its own tables (and with the configured gains,
Table 2, where a claim is computed from them).

Each test reads a claim's numbers from the prose (a pattern that must match exactly once, so a
reworded claim fails here until its check is updated) and the numbers of the table the claim is
about, and computes the claim again. A printed number agrees if the computed value, rounded to
the printed number's significant digits, is that number (:func:`printed_as`). Claims that rest
on a study's report rather than on a table of this page (the epsilon, delay, robustness and
sensing paragraphs) are checked only where they restate a number of a table here."""

from __future__ import annotations

from decimal import Decimal
import math
from pathlib import Path
import re

import numpy as np
import pytest

from fara_controller.config import controller_setup
from fara_studies.run_config import load_run_config

ROOT = Path(__file__).resolve().parents[1]
PAGE = (ROOT / 'docs' / 'paper.md').read_text()
NUMBER = r'(\d+(?:\.\d+)?(?:e-?\d+)?)'


def section(heading: str) -> str:
    """The text from ``heading`` (a whole heading line) to the next heading of any level."""
    lines = PAGE.splitlines()
    start = lines.index(heading)
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith('#')),
               len(lines))
    return '\n'.join(lines[start + 1:end])


def _tables(lines: list[str]) -> list[tuple[int, int]]:
    """(first, end) line ranges of the markdown tables: a ``|`` line followed by a ``|---``
    line, and the ``|`` lines after them (a wrapped prose line may start with ``|e0|``)."""
    out, i = [], 0
    while i < len(lines) - 1:
        if lines[i].startswith('|') and lines[i + 1].startswith('|---'):
            end = i + 2
            while end < len(lines) and lines[end].startswith('|'):
                end += 1
            out.append((i, end))
            i = end
        else:
            i += 1
    return out


def prose(text: str) -> str:
    """``text`` without tables and code blocks, its lines joined (a claim may wrap)."""
    lines = text.splitlines()
    skip = {i for a, b in _tables(lines) for i in range(a, b)}
    out, code = [], False
    for i, line in enumerate(lines):
        if line.startswith('```'):
            code = not code
            continue
        if not code and i not in skip:
            out.append(line)
    return ' '.join(' '.join(out).split())


def table(text: str) -> dict[str, list[str]]:
    """The first markdown table of ``text``: {first cell: the other cells} (an escaped pipe
    inside a cell stays in it)."""
    lines = text.splitlines()
    found = _tables(lines)
    assert found, 'no table'
    first, end = found[0]
    out = {}
    for row in lines[first + 2:end]:
        cells = [c.strip().replace('\x00', '|')
                 for c in row.replace('\\|', '\x00').strip('|').split('|')]
        out[cells[0]] = cells[1:]
    return out


def num(cell: str) -> float:
    """The first number of a cell (``2.4e-3 (not converged)`` -> 0.0024)."""
    m = re.search(r'-?\d+(?:\.\d+)?(?:e-?\d+)?', cell)
    assert m, cell
    return float(m.group(0))


def claim(pattern: str, text: str) -> list[str]:
    """The groups of the one match of ``pattern`` (spaces match any run of spaces)."""
    found = re.findall(pattern.replace(' ', r'\s+'), text)
    assert len(found) == 1, f'{pattern!r}: {len(found)} matches'
    return list(found[0]) if isinstance(found[0], tuple) else [found[0]]


def printed_as(value: float, text: str) -> bool:
    """``value`` rounded to the significant digits of ``text`` is ``text`` (``900``: one
    digit, ``0.06``: one, ``1.09e3``: three, ``18``: two)."""
    mantissa = text.lower().split('e')[0]
    digits = mantissa.replace('.', '').lstrip('0')
    if '.' not in mantissa:
        digits = digits.rstrip('0')
    sig = max(len(digits), 1)
    rounded = float(f'{Decimal(repr(float(value))):.{sig - 1}e}')
    return math.isclose(rounded, float(text), rel_tol=1e-9)


def test_printed_as_reads_significant_digits() -> None:
    assert printed_as(35.8, '36') and printed_as(924.0, '900') and printed_as(1370.0, '1400')
    assert printed_as(0.0637, '0.06') and printed_as(1094.8, '1.09e3')
    assert not printed_as(2.86, '2.8') and not printed_as(0.0024, '1e-3')


# -- Table 3 ------------------------------------------------------------------------------

T3 = section('## Table 3')
T3_ROWS = table(T3)
LAWS = ('SMC', 'NFTSMC', 'proposed')


def ours(law: str) -> list[float]:
    return [num(c) for c in T3_ROWS[law][0:3]]


def papers(law: str) -> list[float]:
    return [num(c) for c in T3_ROWS[law][3:6]]


def chattering(law: str) -> list[float]:
    return [float(v) for v in T3_ROWS[law][6].split(',')]


def test_table3_ordering_holds_on_every_joint() -> None:
    claim(r"The paper's ordering holds on every joint \(SMC > NFTSMC > proposed\)", prose(T3))
    for j in range(3):
        assert ours('SMC')[j] > ours('NFTSMC')[j] > ours('proposed')[j]


def test_table3_every_law_below_its_printed_rmse_and_by_how_much() -> None:
    text = prose(T3)
    claim(r'every law is below its printed RMSE', text)
    for law in LAWS:
        assert all(o < p for o, p in zip(ours(law), papers(law))), law
    lo, hi = claim(rf'the proposed law {NUMBER}-{NUMBER} times', text)
    ratios = [p / o for p, o in zip(papers('proposed'), ours('proposed'))]
    assert printed_as(min(ratios), lo) and printed_as(max(ratios), hi)


def test_table3_torque_changes_less_than_smcs() -> None:
    lo, hi = claim(rf'Its torque changes {NUMBER}-{NUMBER} times less per step than SMC',
                   prose(T3))
    ratios = [s / p for s, p in zip(chattering('SMC'), chattering('proposed'))]
    assert printed_as(min(ratios), lo) and printed_as(max(ratios), hi)


# -- the configured gains (Table 2) --------------------------------------------------------


def configured() -> tuple[object, float]:
    cfg = load_run_config('proposed')
    gains = controller_setup(dict(cfg.raw['controller'], controller='proposed')).gains[
        'proposed']
    return gains, cfg.plant.dt_s


def test_the_guards_velocity_gain_is_table_2s() -> None:
    """K = rho1 kappa1^(1/rho1) epsilon^(1 - 1/rho1), the guarded term's gain."""
    g, h = configured()
    text = prose(section('## Which term acts in steady state'))
    k_text, kh_text = claim(rf'a fixed velocity gain K = {NUMBER} 1/s, K h = {NUMBER}', text)
    k = g.rho1 * g.kappa1 ** (1 / g.rho1) * g.epsilon ** (1 - 1 / g.rho1)  # type: ignore
    assert printed_as(k, k_text) and printed_as(k * h, kh_text)


def test_the_fixed_time_bound_is_table_2s() -> None:
    g, _ = configured()
    text = prose(section("## Settling and reaching against the paper's bounds"))
    (t_text,) = claim(rf'1/\(kappa1 \(1-rho1\)\) = {NUMBER} s', text)
    t_max = 1 / (g.psi1 * (g.mu1 - 1)) + 1 / (g.kappa1 * (1 - g.rho1))  # type: ignore
    assert printed_as(t_max, t_text)


# -- the ablation --------------------------------------------------------------------------

AB = section('## The observer, not the surface, carries the accuracy')
AB_ROWS = table(AB)


def row(start: str) -> list[float]:
    """The ablation row named ``start`` (exactly, else the one row that starts so)."""
    keys = [start] if start in AB_ROWS else [k for k in AB_ROWS if k.startswith(start)]
    (key,) = keys
    return [num(c) for c in AB_ROWS[key]]


def test_the_pds_gains_are_what_the_text_says() -> None:
    (key,) = [k for k in AB_ROWS if 'kp = 900' in k]
    kp, kd = (float(v) for v in re.findall(r'k[pd] = (\d+(?:\.\d+)?(?:e\d+)?)', key))
    (pole,) = claim(rf'double pole at -{NUMBER} rad/s', prose(AB))
    assert kp == float(pole) ** 2 and kd == 2 * float(pole)
    (fast,) = [k for k in AB_ROWS if 'K h = 1' in k]
    kd_fast = float(re.search(r'kd = (\d+(?:\.\d+)?(?:e\d+)?)', fast).group(1))  # type: ignore
    _, h = configured()
    assert kd_fast * h == pytest.approx(1.0)


def test_the_pd_against_the_papers_table3() -> None:
    worst, e1, e2 = claim(rf'its worst joint, {NUMBER} rad, lies between the paper\'s E1 and E2 '
                          rf'\({NUMBER} and {NUMBER} rad', prose(AB))
    pd = row('computed-torque PD + observer, kp = 900')[0]
    paper = papers('proposed')
    assert float(worst) == pd and float(e1) == paper[0] and float(e2) == paper[1]
    assert paper[0] < pd < paper[1]
    fast, prop = claim(rf'beats our proposed law \({NUMBER} against {NUMBER} rad\)', prose(AB))
    assert float(fast) == row('computed-torque PD + observer, kp = 2.5e5')[0]
    assert float(prop) == row('proposed + observer')[0]
    assert all(f < p for f, p in zip(row('computed-torque PD + observer, kp = 2.5e5'),
                                     row('proposed + observer')))


def test_without_the_observer_the_proposed_law_and_the_pd() -> None:
    lo, hi, mlo, mhi = claim(rf'do not converge: {NUMBER} to {NUMBER} rad on the exact model, '
                             rf'{NUMBER} to {NUMBER} with the mass error', prose(AB))
    a, b = row('proposed without observer'), row('computed-torque PD without observer')
    assert (float(lo), float(hi)) == (min(a[0], b[0]), max(a[0], b[0]))
    assert (float(mlo), float(mhi)) == (min(a[1], b[1]), max(a[1], b[1]))
    cells = [c for k in AB_ROWS if 'without observer' in k and not k.startswith(('SMC', 'NFT'))
             for c in AB_ROWS[k]]
    assert cells and all('not converged' in c for c in cells)


def test_what_the_observer_gives_nftsmc_and_smc() -> None:
    text = prose(AB)
    lo, hi = claim(rf'The observer helps NFTSMC {NUMBER}-{NUMBER} times', text)
    gain = [w / o for w, o in zip(row('NFTSMC'), row('NFTSMC + observer'))]
    assert printed_as(min(gain), lo) and printed_as(max(gain), hi)
    exact, mass = claim(rf'and SMC {NUMBER} times on the exact model, {NUMBER} times with a 20 % '
                        'mass error', text)
    smc = [w / o for w, o in zip(row('SMC'), row('SMC + observer'))]
    assert printed_as(smc[0], exact) and printed_as(smc[1], mass)
    claim(r"With `mass_error = 0.2` the paper's ordering SMC > NFTSMC > proposed still holds",
          text)
    assert row('SMC')[1] > row('NFTSMC')[1] > row('proposed + observer')[1]


def test_the_studies_restate_the_ablations_numbers() -> None:
    """The sensing paragraph's noise-free value and the baseline sweep's defaults are the
    ablation's rows (the same 10 s runs, worst joint)."""
    (before,) = claim(rf'lifts it from {NUMBER} to', prose(section('## Sensing')))
    assert float(before) == row('proposed + observer')[0]
    sweep = section('## Baseline gains')
    block = sweep.split('```')[1]
    def values(label: str) -> list[float]:
        (line,) = [ln for ln in block.splitlines() if ln.strip().startswith(label)]
        return [float(v) for v in re.findall(r'\d+(?:\.\d+)?e-\d+', line.split('RMSE')[1])]

    assert max(values('defaults psi3 = 10')) == row('SMC')[0]
    assert max(values('defaults psi4 = 0.1')) == row('NFTSMC')[0]
    assert max(values('proposed without observer')) == row('proposed without observer')[0]


def test_the_proposed_law_below_every_baseline_row() -> None:
    sweep = section('## Baseline gains')
    block = sweep.split('```')[1]

    def span(label: str) -> tuple[float, float]:
        (line,) = [ln for ln in block.splitlines() if ln.startswith(label)]
        lo, hi = re.findall(r'RMSE (\S+) \.\.\. (\S+) rad', line)[0]
        return float(lo), float(hi)

    smc, nft, prop = span('SMC (kappa3'), span('NFTSMC (q/p'), span('proposed epsilon')
    worst, k_nft, nft_best, k_smc, smc_best = claim(
        rf'its least accurate epsilon, {NUMBER} rad, is {NUMBER} times below NFTSMC\'s most '
        rf'accurate row \({NUMBER}\) and {NUMBER} times below SMC\'s \({NUMBER}\)', prose(sweep))
    assert (float(worst), float(nft_best), float(smc_best)) == (prop[1], nft[0], smc[0])
    assert printed_as(nft[0] / prop[1], k_nft) and printed_as(smc[0] / prop[1], k_smc)


# -- settling -----------------------------------------------------------------------------

ST = section("## Settling and reaching against the paper's bounds")
ST_ROWS = table(ST)
E0 = np.array([num(k) for k in ST_ROWS])
SETTLE, EQ14, REACH, EQ27 = (np.array([num(v[i]) for v in ST_ROWS.values()]) for i in range(4))


def test_settling_against_the_fixed_time_bound() -> None:
    text = prose(ST)
    (t_max,) = claim(rf'1/\(kappa1 \(1-rho1\)\) = {NUMBER} s', text)
    longest, share = claim(rf'the longest settling, {NUMBER} s, is {NUMBER} T_max', text)
    assert printed_as(SETTLE.max(), longest)
    assert printed_as(SETTLE.max() / float(t_max), share)


def test_settling_grows_like_a_power_of_the_offset() -> None:
    grows, eq14 = claim(rf'settling grows like \|e0\|\^{NUMBER} \(eq 14 predicts {NUMBER}',
                        prose(ST))
    slope = np.polyfit(np.log(E0), np.log(SETTLE), 1)[0]
    slope14 = np.polyfit(np.log(E0), np.log(EQ14), 1)[0]
    assert printed_as(float(slope), grows) and printed_as(float(slope14), eq14)


def test_reaching_against_eq_27() -> None:
    text = prose(ST)
    lo, hi = claim(rf"The reaching time exceeds eq 27's prediction {NUMBER}-{NUMBER} times", text)
    ratios = REACH / EQ27
    assert printed_as(float(ratios.min()), lo) and printed_as(float(ratios.max()), hi)
    bound_ms, times = claim(rf'its bound T_max = {NUMBER} ms up to {NUMBER} times', text)
    assert printed_as(float(REACH.max() / (float(bound_ms) * 1e-3)), times)


# -- encoders -----------------------------------------------------------------------------

ENC = section('### With encoders instead of ideal sensing')
ENC_ROWS = table(ENC)


def test_with_encoders_the_proposed_law_is_no_better_than_nftsmc() -> None:
    claim(r'The proposed law is no better than NFTSMC here and above the paper\'s Table 3 on '
          r'every joint', prose(ENC))
    prop = [num(c) for c in ENC_ROWS['proposed'][:3]]
    nft = [num(c) for c in ENC_ROWS['NFTSMC'][:3]]
    assert all(p >= n for p, n in zip(prop, nft))
    assert all(p > t for p, t in zip(prop, papers('proposed')))


def test_halving_h() -> None:
    text = prose(section('## The accuracy is set by epsilon and h'))
    lo, hi, a, b, c = claim(rf"Halving h divides every law's RMSE by {NUMBER}-{NUMBER} "
                            rf'\(proposed: {NUMBER} at 1 ms, {NUMBER} at 0.5 ms, {NUMBER} at '
                            r'0.25 ms\)', text)
    steps = [float(a) / float(b), float(b) / float(c)]
    assert all(float(lo) <= s <= float(hi) for s in steps)
