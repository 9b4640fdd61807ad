"""The studies' figures say what they draw: titles, counts on a count axis, legends beside the
panels, every shading and colour explained."""

from __future__ import annotations

from pathlib import Path

import pytest

from fara_bringup.cli import main


def _capture(monkeypatch, module: str) -> dict[str, object]:
    import importlib

    mod = importlib.import_module(f'fara_studies.{module}')
    made: dict[str, object] = {}
    save = mod.save

    def keep(fig, figures: Path, name: str) -> str:
        made[name] = fig
        return save(fig, figures, name)

    monkeypatch.setattr(mod, 'save', keep)
    return made


@pytest.mark.slow
def test_the_robustness_histogram_counts_runs_and_has_titles(tmp_path: Path, monkeypatch,
                                                              capsys) -> None:
    made = _capture(monkeypatch, 'robustness')
    assert main(['study', 'robustness', '--runs', '3', '--duration', '3', '--jobs', '1',
                 '--out', str(tmp_path / 'rob')]) == 0
    capsys.readouterr()
    fig = made['robustness_distributions']
    assert fig._suptitle is not None and '3 sampled plants' in fig._suptitle.get_text()
    for ax in fig.axes:
        assert ax.get_title()  # there was none
        ticks = [t for t in ax.get_yticks() if ax.get_ylim()[0] <= t <= ax.get_ylim()[1]]
        assert all(float(t).is_integer() for t in ticks), ticks  # no 0.5 of a run
    legend = fig.axes[1].get_legend()
    assert legend.get_bbox_to_anchor().x0 > fig.axes[1].get_window_extent().x1  # beside it
    report = (tmp_path / 'rob' / 'report.md').read_text()
    assert 'holds on 3 of the 3 samples' in report  # was "on 1.000 of the 3 samples"
    assert '| 3 of 3 |' in report


@pytest.mark.slow
def test_the_ablation_figure_says_what_its_colours_mean(tmp_path: Path, monkeypatch,
                                                        capsys) -> None:
    made = _capture(monkeypatch, 'ablation')
    assert main(['study', 'ablation', '--duration', '2.5', '--jobs', '1',
                 '--out', str(tmp_path / 'abl')]) == 0
    capsys.readouterr()
    fig = made['ablation_rmse']
    texts = [t.get_text() for ax in fig.axes if ax.get_legend()
             for t in ax.get_legend().get_texts()]
    assert texts == ['with the observer term', 'without it']
