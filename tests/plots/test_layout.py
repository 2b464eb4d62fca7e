"""Every figure of ``activetissue.plots`` reads well: nothing clipped, no tick labels overlap.

Each drawing function is rendered on small synthetic data (:mod:`tests.plots.cases`), in the
cases that went wrong before: log axes spanning less than two decades (minor ticks labelled
``2×10⁰3×10⁰``), and long titles (a "not resolved" reason) wider than the figure.
"""

from __future__ import annotations

import pytest
from matplotlib.figure import Figure

from tests.plots.cases import CASES
from tests.plots.layout import layout_problems


def _figure(result) -> Figure:
    assert isinstance(result, Figure)
    return result


@pytest.mark.parametrize("case", sorted(CASES))
def test_figure_reads_well(case):
    fig = _figure(CASES[case].draw())
    problems = layout_problems(fig, case)
    assert not problems, "\n".join(problems)


def test_checker_finds_clipping_and_overlap():
    fig = Figure(figsize=(3, 2))
    ax = fig.add_subplot()
    ax.set_xticks([1.0, 1.001], ["a long tick label", "another long one"])
    ax.set_title("a title much wider than the figure it is drawn on, cut off at both sides")
    problems = "\n".join(layout_problems(fig))
    assert "cut off at the left" in problems and "cut off at the right" in problems
    assert "overlap" in problems
