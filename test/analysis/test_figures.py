"""Figs 4-10 read well: every law drawn where several are, legends off the data, log axes
from where the data is meaningful, titles that say what is drawn, a caption for each."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fara_analysis import figure_style, figures
from fara_analysis.bag import read_bag


def _draw(runs, out: Path) -> tuple[list, dict[str, object]]:
    """make_figures, keeping the matplotlib Figure objects beside their PNGs."""
    made: dict[str, object] = {}
    save = figures.save_figure

    def keep(fig, path: Path) -> Path:
        made[path.name] = fig
        return save(fig, path)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(figures, 'save_figure', keep)
        return figures.make_figures(runs, out), made


@pytest.fixture(scope='module')
def two(bag4: Path, bag4_smc: Path, tmp_path_factory) -> tuple[list, dict[str, object]]:
    """smc (10x the error) then proposed."""
    return _draw([read_bag(bag4_smc), read_bag(bag4)], tmp_path_factory.mktemp('figs'))


def test_a_log_axis_starts_at_the_data_not_at_an_exact_zero() -> None:
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    data = np.concatenate([[0.0, 1e-12], np.full(998, 3e-7), [2e-4]])  # t = 0 and one dip
    figure_style.log_ylim(ax, [figure_style.positive_only(data)])
    lo, hi = ax.get_ylim()
    assert lo == pytest.approx(1e-7) and hi == pytest.approx(1e-3)  # was down to 1e-12


def test_every_figure_has_a_caption_and_a_legend_off_the_data(two) -> None:
    out, drawn = two
    assert len(out) == 8 and all(d.path.is_file() for d in out)  # Fig 4 per bag, 5-10
    for d in out:
        number = d.path.name.split('_')[0].removeprefix('fig')
        assert d.caption.startswith(f'Fig {number}'), d.caption
        fig = drawn[d.path.name]
        assert fig.legends, d.path.name  # one figure legend ...
        assert all(ax.get_legend() is None for ax in fig.axes), d.path.name  # ... none on data
    for name in ('fig6_joint_positions.png', 'fig10_control_torques.png'):
        title = drawn[name]._suptitle.get_text()
        assert 'smc and proposed' in title and 'every' not in title


def test_fig10_has_a_column_per_law_and_says_what_one_bag_is(two, bag4_smc: Path,
                                                           tmp_path: Path) -> None:
    titles = [ax.get_title() for ax in two[1]['fig10_control_torques.png'].axes
              if ax.get_title()]
    assert titles[0].startswith('smc, whole run') and titles[1].startswith('proposed, whole run')
    assert titles[2].startswith('zoom:')
    _, drawn = _draw([read_bag(bag4_smc)], tmp_path / 'one')
    title = drawn['fig10_control_torques.png']._suptitle.get_text()
    assert title == 'Fig 10: control torque of the smc run'  # was "... of every controller"


def test_the_error_panels_draw_the_largest_error_first(two) -> None:
    fig = two[1]['fig7_tracking_error_joint1.png']
    low = fig.axes[1]
    order = [line.get_label() for line in low.get_lines() if not line.get_label().startswith('_')]
    assert order[:2] == ['smc', 'proposed']  # smc (10x the error) under proposed
    lo, _ = low.get_ylim()
    assert lo >= 1e-6  # the synthetic error is ~1e-4: no axis down to a zero crossing
    shade = fig.axes[0].patches[0]
    assert shade.get_label().startswith('RMSE window [2 s, 3.999 s]')  # the grey band, named


def test_fig5_draws_each_run_beside_the_desired_path(two) -> None:
    fig = two[1]['fig5_end_effector_path.png']
    panels = [ax for ax in fig.axes if ax.name == '3d']
    assert len(panels) == 2  # one per run: drawn together the last would hide the others
    for ax, law in zip(panels, ('smc', 'proposed'), strict=True):
        labels = [line.get_label() for line in ax.get_lines()]
        assert labels == ['desired path', law]
        assert ax.get_lines()[0].get_linewidth() > 3 * ax.get_lines()[1].get_linewidth()
