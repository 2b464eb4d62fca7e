"""The figure of a prediction (``activetissue predict``): the runs and the comparison.

Three panels: the tensiometer's force after the plates stop (each seed, with its fit), the
fusing pairs' hull aspect ratio (each seed, with its fit), and every physical prediction
as a ratio to the experiment's value, on a log scale, with both error bars (the
prediction's includes the units' errors). Data come in as plain mappings (what
``prediction.json`` holds), so the figure is drawn again from the file.

Each function draws into ``ax`` when given, else on a new
:class:`matplotlib.figure.Figure`, and returns the figure; nothing is written here
(``activetissue predict`` writes it with :func:`activetissue.plots.save_figure` at
``dpi=120``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from activetissue.plots.figures import supplied_axes


def _panel(ax: Any, what: str) -> tuple[Figure, Any]:
    """The figure and Axes to draw a panel into: ``ax``'s, or a new figure's (4.5 × 3.9 in)."""
    if ax is None:
        fig = Figure(figsize=(4.5, 3.9), layout="constrained")
        return fig, fig.add_subplot()
    fig, (ax,) = supplied_axes(ax, 1, what)
    return fig, ax


def _series_panel(
    ax: Any, curves: Sequence[Mapping[str, Any]], key: str, labels: tuple[str, str, str]
) -> None:
    """Each seed's series ``key`` against ``time`` and, where it converged, its fit
    plateau + amplitude exp(−(t − t0)/τ) (times as the series has them)."""
    for k, c in enumerate(curves):
        t, y = np.asarray(c["time"], float), np.asarray(c[key], float)
        line = ax.plot(t, y, lw=0.7, alpha=0.8, label=f"seed {c.get('seed', k)}")[0]
        fit = c.get("fit") or {}
        if fit.get("converged") and len(t):
            start = c.get("fit_t0", 0.0)
            model = fit["plateau"] + fit["amplitude"] * np.exp(-(t - start) / fit["tau"])
            ax.plot(t, model, color=line.get_color(), lw=1.5, ls="--")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title(labels[2], fontsize=10)
    if curves:
        ax.legend(fontsize=7, frameon=False)


def plot_force_panel(curves: Sequence[Mapping[str, Any]], *, ax: Any = None) -> Figure:
    """Force on the top plate against time since the stop (τ), each seed and its fit."""
    fig, ax = _panel(ax, "plot_force_panel")
    labels = ("time since the plates stopped (τ)", "force on the top plate (K·R)", "tensiometer")
    _series_panel(ax, curves, "force", labels)
    return fig


def plot_fusion_panel(curves: Sequence[Mapping[str, Any]], *, ax: Any = None) -> Figure:
    """The pairs' hull aspect ratio against time (τ), each seed and its fit (if any)."""
    fig, ax = _panel(ax, "plot_fusion_panel")
    _series_panel(ax, curves, "aspect_ratio", ("time (τ)", "hull aspect ratio", "fusion"))
    return fig


def plot_ratio_panel(predictions: Mapping[str, Mapping[str, Any]], *, ax: Any = None) -> Figure:
    """Each prediction with an experiment, as prediction / experiment (log scale)."""
    fig, ax = _panel(ax, "plot_ratio_panel")
    compared = [r for r in predictions.values() if r.get("experiment")]
    # a ratio on a log scale needs both positive (a model's γ may come out negative)
    rows = [
        (r["label"], r["physical"], r["experiment"])
        for r in compared
        if (r["physical"].get("value") or 0) > 0 and float(r["experiment"]["value"]) > 0
    ]
    missing = [r["label"] for r in compared if not (r["physical"].get("value") or 0) > 0]
    ys = np.arange(len(rows))[::-1]
    for y, (_label, p, e) in zip(ys, rows, strict=True):
        ratio = float(p["value"]) / float(e["value"])
        rel = math.hypot(float(p.get("error") or 0) / abs(float(p["value"])),
                         float(e.get("error") or 0) / float(e["value"]))  # fmt: skip
        # the combined standard error, as the verdict takes it (a bar through zero is cut
        # at 1 % of the ratio, the end of a log axis)
        lo, hi = max(ratio * (1.0 - rel), 0.01 * ratio), ratio * (1.0 + rel)
        ax.errorbar(ratio, y, xerr=[[ratio - lo], [hi - ratio]], fmt="o", color="C0", capsize=3)
    ax.axvline(1.0, color="k", lw=0.8)
    ax.set_xscale("log")
    ax.set_yticks(ys, [label for label, _, _ in rows], fontsize=8)
    ax.set_xlabel("prediction / experiment")
    title = "over the experiment"
    if missing:
        title += f" ({len(missing)} not predicted)"
    ax.set_title(title, fontsize=10)
    if not rows:
        ax.set_yticks([])
        ax.text(0.5, 0.5, "nothing to compare", ha="center", va="center", transform=ax.transAxes)
    ax.set_ylim(-0.7, max(len(rows) - 0.3, 0.7))
    return fig


def plot_predictions(
    predictions: Mapping[str, Mapping[str, Any]],
    curves: Mapping[str, Sequence[Mapping[str, Any]]],
    *,
    title: str = "",
    ax: Any = None,
) -> Figure:
    """The prediction's figure (module notes): the force, the aspect ratio, the ratios.

    ``ax``: the three Axes, in that order; default a new figure with the three in a row.
    ``title`` is the figure's (a suptitle).
    """
    if ax is None:
        fig = Figure(figsize=(13.0, 3.9), layout="constrained")
        ax_f, ax_a, ax_r = fig.subplots(1, 3, width_ratios=[1.0, 1.0, 1.15])
    else:
        fig, (ax_f, ax_a, ax_r) = supplied_axes(ax, 3, "plot_predictions")
    plot_force_panel(curves.get("compression", []), ax=ax_f)
    plot_fusion_panel(curves.get("fusion", []), ax=ax_a)
    plot_ratio_panel(predictions, ax=ax_r)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig
