"""The plot contract, checked on every public function of every module of ``activetissue.plots``.

Each drawing function (``plot_*``) takes ``ax=None`` as a keyword: given Axes (one, or a
sequence for a figure of several panels), it draws into them, on their figure; without,
it makes its own :class:`~matplotlib.figure.Figure` (no pyplot state). It returns the
figure and writes nothing: files are written by the one writer,
:func:`activetissue.plots.save_figure`.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest
from matplotlib.figure import Figure

import activetissue.plots
from tests.plots.cases import CASES, first_case

MODULES = [
    importlib.import_module(f"activetissue.plots.{m.name}")
    for m in pkgutil.iter_modules(activetissue.plots.__path__)
]

HELPERS = {
    "save_figure": "the one writer",
    "png_bytes": "the figure as PNG bytes, written nowhere",
    "make_figures": "the reproduction report's figures: draws with plot_* and saves them",
    "pretty_unit": "a unit's name as drawn",
    "readable_log_axes": "sets the tick locators of given Axes",
    "set_wrapped_title": "sets the title of given Axes",
    "supplied_axes": "checks the Axes given to a plot function",
}
"""Public functions of ``activetissue.plots`` that do not draw a figure of their own."""


def _public_functions():
    for module in MODULES:
        for name, obj in inspect.getmembers(module, inspect.isfunction):
            if not name.startswith("_") and obj.__module__ == module.__name__:
                yield f"{module.__name__.rsplit('.', 1)[1]}.{name}", obj


FUNCTIONS = dict(_public_functions())
PLOTS = {key: f for key, f in FUNCTIONS.items() if f.__name__ not in HELPERS}


def test_every_public_function_is_a_plot_or_a_named_helper():
    odd = [key for key, f in PLOTS.items() if not f.__name__.startswith("plot_")]
    assert not odd, f"public functions of activetissue.plots that are neither plot_* nor {HELPERS}"
    assert len(PLOTS) >= 20


@pytest.mark.parametrize("key", sorted(PLOTS))
def test_takes_ax_none_as_keyword(key):
    params = inspect.signature(PLOTS[key]).parameters
    assert "ax" in params, f"{key} takes no ax"
    ax = params["ax"]
    assert ax.kind is inspect.Parameter.KEYWORD_ONLY, f"{key}: ax is not keyword-only"
    assert ax.default is None, f"{key}: ax defaults to {ax.default!r}, not None"
    for writer in ("path", "out", "out_dir", "axes"):
        assert writer not in params, f"{key} takes {writer!r}"


@pytest.mark.parametrize("key", sorted(PLOTS))
def test_is_annotated_to_return_the_figure(key):
    assert inspect.signature(PLOTS[key]).return_annotation in ("Figure", Figure), key


@pytest.mark.parametrize("key", sorted(PLOTS))
def test_new_figure_when_no_ax(key):
    name = PLOTS[key].__name__
    result = first_case(name).draw()
    assert type(result) is Figure, f"{key} returned {type(result).__name__}"
    assert result.canvas.manager is None  # not a pyplot figure


@pytest.mark.parametrize("key", sorted(PLOTS))
def test_draws_into_the_given_axes_and_returns_their_figure(key):
    name = PLOTS[key].__name__
    case = first_case(name)
    fig = Figure(figsize=(12.0, 8.0))
    given = case.panels(fig)
    before = len(fig.axes)
    result = case.draw(ax=given)
    assert result is fig, f"{key} returned {result!r}, not the figure of the given Axes"
    panels = given if isinstance(given, list) else [given]
    for k, ax in enumerate(panels):
        assert ax.has_data() or ax.texts, f"{key}: nothing drawn in panel {k}"
    # no new panel on the figure besides twins and colour bars (which share a drawn panel's box)
    boxes = {tuple(ax.get_position().bounds) for ax in panels}
    extra = [ax for ax in fig.axes[before:] if tuple(ax.get_position().bounds) not in boxes]
    extra = [ax for ax in extra if ax.get_label() != "<colorbar>"]
    assert not extra, f"{key} added {len(extra)} panel(s) of its own"


def test_a_wrong_number_of_axes_is_refused():
    from activetissue.errors import UserError

    case = first_case("plot_predictions")
    fig = Figure()
    with pytest.raises(UserError, match="ax"):
        case.draw(ax=list(fig.subplots(1, 2)))
    with pytest.raises(UserError, match="ax"):
        first_case("plot_hull_snapshot").draw(ax=Figure().add_subplot())


@pytest.mark.parametrize("case", sorted(CASES))
def test_writes_nothing(case, tmp_path, monkeypatch):
    saved = []
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: saved.append(a))
    monkeypatch.chdir(tmp_path)
    CASES[case].draw()
    assert not saved, f"{case} saved its figure"
    assert not list(tmp_path.rglob("*")), f"{case} wrote {list(tmp_path.rglob('*'))}"


def test_every_plot_function_has_a_case():
    covered = {name.split(" ")[0] for name in CASES}
    missing = {f.__name__ for f in PLOTS.values()} - covered
    assert not missing, sorted(missing)


def test_one_writer():
    from activetissue.plots import figures, save_figure

    writers = [key for key in FUNCTIONS if key.rsplit(".", 1)[1] in ("save_figure", "save_png")]
    assert writers == ["figures.save_figure"]
    assert save_figure is figures.save_figure
