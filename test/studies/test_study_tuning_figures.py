"""The tuning study's figures and report text: no marker covers another (the configured gains'
star and diamond, their not-converged cross, the best-per-variant markers), and the
computed-torque PD is "PD" in every legend, tick label and sentence (``ctc`` only as the
command-line identifier).

The data are synthetic (the ask-tell loop of test_study_tuning with a made-up record per run):
the no-observer variants' configured gains do not converge and share one point, as in the
ideal condition of the real study (2.2e-3 and 2.4e-3 rad at 0.017 N m per step)."""

from __future__ import annotations

import argparse
from itertools import combinations
import math
from pathlib import Path
import re
from typing import Any

import numpy as np
import pytest
from test_study_tuning import FakeRunner, synthetic, tuning_args

from fara_studies.run import RunSpec
from fara_studies.studies import STUDIES
from fara_studies.tuning import analysis as an
from fara_studies.tuning import claims as cl
from fara_studies.tuning import figures
from fara_studies.tuning.report import report

LAWS = ('proposed', 'smc', 'ctc')


def record(spec: RunSpec) -> dict[str, Any]:
    rec = synthetic(spec)
    if spec.settings['role'] == 'reference':
        off = spec.controller in ('proposed', 'ctc') and spec.control.get('use_observer') is \
            False
        rec['converged'] = not off
        rec['rmse_rad'] = [2.3e-3 if off else 1e-6] * 3
        rec['chattering_nm'] = [0.017 if off else 1.0 + len(spec.controller)] * 3
    else:
        j = spec.settings['sample_seed'][-1] if spec.settings['role'] == 'holdout' else 0
        rec['rmse_rad'] = [v * (1 + 0.05 * math.sin(j + 1)) for v in rec['rmse_rad']]
    return rec


class Runner(FakeRunner):
    def run(self, batch: list[RunSpec], on_record: Any) -> list[dict[str, Any]]:
        recs = [record(s) for s in batch]
        for i, r in enumerate(recs):
            on_record(i, r)
        return recs


@pytest.fixture(scope='module')
def study() -> tuple[list[dict[str, Any]], argparse.Namespace]:
    args = tuning_args(laws=LAWS, seeds=3, holdout=4, budget=16)
    tuning = STUDIES['tuning']
    records = tuning.execute(Runner('forward'), tuning.specs(args), args,
                             lambda i, r: None, lambda n: None)
    return records, args


def drawn(monkeypatch: pytest.MonkeyPatch, draw: Any) -> Any:
    """The figure ``draw()`` makes, before it is saved and closed."""
    got: list[Any] = []
    monkeypatch.setattr(figures, 'save', lambda fig, where, name, tight=True:
                        got.append(fig) or f'![{name}]')
    draw()
    assert len(got) == 1
    got[0].canvas.draw()
    return got[0]


def markers(ax: Any, kinds: str) -> list[tuple[np.ndarray, float, str]]:
    """Display position (pixels), size (pixels) and kind of every single-point marker of
    ``kinds`` on ``ax``."""
    out = []
    for line in ax.get_lines():
        m = line.get_marker()
        data = line.get_xydata()
        if isinstance(m, str) and m in kinds and len(data) == 1 and np.all(np.isfinite(data)):
            xy = line.get_transform().transform(data)[0]
            out.append((xy, line.get_markersize() * ax.figure.dpi / 72.0, m))
    return out


def test_no_marker_covers_another_on_the_front_figure(
        study: tuple[list[dict[str, Any]], argparse.Namespace],
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    records, args = study
    plan = STUDIES['tuning'].plan(args)
    results = an.analyse(records, plan)
    a = cl.assess(results, records, plan, 'ideal', n_boot=200)
    fig = drawn(monkeypatch, lambda: figures.front_figure(results, a, 'ideal', tmp_path))
    for ax in fig.axes[:2]:
        big = markers(ax, '*Dos^v')
        big = [b for b in big if b[1] >= 8 * fig.dpi / 72.0]  # references and best markers
        crosses = [c for c in markers(ax, 'x') if c[1] <= 5.5 * fig.dpi / 72.0]
        assert len(big) >= 6 and len(crosses) == 2  # two configured gains did not converge
        for (p, s, m), (q, t, n) in combinations(big, 2):
            assert np.linalg.norm(p - q) >= (s + t) / 2, (m, n, p, q)
        for q, t, _ in crosses:
            for p, s, m in big:
                assert np.linalg.norm(p - q) >= (s + t) / 2, (m, p, q)


def test_no_marker_covers_another_on_the_intervals_figure(
        study: tuple[list[dict[str, Any]], argparse.Namespace],
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    records, args = study
    plan = STUDIES['tuning'].plan(args)
    a = cl.assess(an.analyse(records, plan), records, plan, 'ideal', n_boot=200)
    fig = drawn(monkeypatch, lambda: figures.intervals_figure(a, tmp_path))
    for ax in fig.axes[:2]:
        values = markers(ax, 'osD')
        assert len(values) >= 3 * 6
        for (p, s, m), (q, t, n) in combinations(values, 2):
            assert np.linalg.norm(p - q) >= (s + t) / 2, (m, n, p, q)


def test_pd_is_named_pd_everywhere(study: tuple[list[dict[str, Any]], argparse.Namespace],
                                   monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    records, args = study
    plan = STUDIES['tuning'].plan(args)
    results = an.analyse(records, plan)
    a = cl.assess(results, records, plan, 'ideal', n_boot=200)
    texts: list[str] = []
    for draw in (lambda: figures.front_figure(results, a, 'ideal', tmp_path),
                 lambda: figures.intervals_figure(a, tmp_path)):
        fig = drawn(monkeypatch, draw)
        texts += [t.get_text() for t in fig.findobj(match=lambda o: hasattr(o, 'get_text'))]
    assert any(t.startswith('PD + observer') for t in texts)
    assert any(re.match(r'PD\b(?! \+)', t) for t in texts)
    assert not [t for t in texts if 'ctc' in t.lower()]
    monkeypatch.undo()
    body = report(records, plan, tmp_path / 'figures')
    assert 'PD + observer' in body
    assert not re.findall(r'(?<!`)\bctc\b(?!`)', body), 'ctc outside `ctc`'


def test_fanned_markers_end_apart_even_when_fanning_makes_new_neighbours() -> None:
    """Three markers on one spot and a fourth just beside it: fanning the three pushes one
    onto the fourth, so all four end in one row, each at least its size from the others."""
    pos = [(100.0, 50.0), (100.0, 50.0), (101.0, 51.0), (118.0, 50.0), (300.0, 50.0)]
    sizes = [10.0] * 5
    shift = figures.fan(pos, sizes)
    assert shift[4] == 0.0  # alone: not moved
    end = [(x + d, y) for (x, y), d in zip(pos, shift)]
    for i, j in combinations(range(5), 2):
        assert math.dist(end[i], end[j]) >= (sizes[i] + sizes[j]) / 2
    assert figures.fan([(0.0, 0.0), (50.0, 0.0)], [10.0, 10.0]) == [0.0, 0.0]
