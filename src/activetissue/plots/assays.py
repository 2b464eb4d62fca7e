"""Figures of the macroscopic assays: tensiometer force curves, fusion aspect ratio,
3D snapshots with the convex hull, and hull overlays on fusion images.

Every function draws into ``ax`` when given (a sequence of Axes for a figure of several
panels), else on its own :class:`matplotlib.figure.Figure` (no pyplot state, no backend
switching), and returns the figure; it writes nothing. The assays write them with
:func:`activetissue.plots.save_figure` at ``dpi=120``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from activetissue.analysis.relaxation import RelaxationFit
from activetissue.analysis.shape import HullAspectRatio
from activetissue.errors import UserError
from activetissue.plots.figures import supplied_axes


def _running_mean(y: np.ndarray, width: int) -> np.ndarray:
    if width <= 1 or len(y) < width:
        return y
    c = np.cumsum(np.insert(np.asarray(y, float), 0, 0.0))
    out = (c[width:] - c[:-width]) / width
    pad = width // 2
    return np.concatenate([np.full(pad, np.nan), out, np.full(len(y) - len(out) - pad, np.nan)])


def _fit_label(fit: RelaxationFit, name: str, time_unit: str, value_unit: str) -> str:
    if not fit.converged:
        return "fit not converged"
    unit = f" {value_unit}" if value_unit else ""
    return (
        f"fit: {name}∞ = {fit.plateau:.3g} ± {fit.plateau_error:.2g}{unit}, "
        f"τ = {fit.tau:.3g} ± {fit.tau_error:.2g} {time_unit}"
    )


def plot_force_curve(
    time: np.ndarray,
    force: np.ndarray,
    *,
    fit: RelaxationFit | None = None,
    stop_time: float | None = None,
    wall_z: np.ndarray | None = None,
    time_unit: str = "τ",
    force_unit: str = "K·R",
    length_unit: str = "R",
    title: str | None = None,
    smooth: int | None = None,
    ax: Any = None,
) -> Figure:
    """Force on the upper plate against time, with the relaxation fit and the plate height.

    Parameters
    ----------
    time : ndarray
        Time (``time_unit``).
    force : ndarray
        Force on the upper plate (``force_unit``).
    fit : RelaxationFit, optional
        Drawn over its window when given (and converged).
    stop_time : float, optional
        When the plate stopped (dashed line).
    wall_z : ndarray, optional
        Upper plate height (``length_unit``); drawn in a bottom panel. With ``stop_time``
        a middle panel shows the hold with the y axis fitted to its later part.
    smooth : int, optional
        Width (samples) of a running mean drawn over the raw curve; default ~1 % of it.
    ax : Axes or sequence of Axes, optional
        One Axes per panel, top to bottom: the force, the hold in close-up (with
        ``stop_time``, when there are samples after it) and the plate height (with
        ``wall_z``); default a new figure, its panels sharing the time axis.

    Returns
    -------
    Figure
    """
    t = np.asarray(time, float)
    f = np.asarray(force, float)
    zoom = stop_time is not None and np.any(t > stop_time)
    ratios = [3] + ([2] if zoom else []) + ([1] if wall_z is not None else [])
    if ax is None:
        fig = Figure(figsize=(7.0, 2.2 + 1.3 * sum(ratios) / 2), layout="constrained")
        axes = fig.subplots(len(ratios), 1, sharex=True, squeeze=False, height_ratios=ratios)
        axes = axes[:, 0]
    else:
        fig, axes = supplied_axes(ax, len(ratios), "plot_force_curve")
    width = smooth if smooth is not None else max(1, len(t) // 100)
    smoothed = _running_mean(f, width) if width > 1 else f
    # The hold in close-up: the plateau F_eq is small next to the peak at the stop.
    panels = [axes[0]] + ([axes[1]] if zoom else [])
    for k, a in enumerate(panels):
        a.plot(t, f, color="0.75", lw=0.5, label="force on upper plate")
        if width > 1:
            a.plot(t, smoothed, color="C0", lw=1.2, label=f"running mean ({width} pts)")
        if fit is not None and np.isfinite(fit.tau):
            tt = np.linspace(fit.t0, fit.t0 + fit.window, 400)
            a.plot(tt, fit.predict(tt), color="C3", lw=1.8, ls="-" if fit.converged else ":",
                   label=_fit_label(fit, "F", time_unit, force_unit))  # fmt: skip
            if fit.converged:
                a.axhline(fit.plateau, color="C3", lw=0.8, ls="--")
        a.set_ylabel(f"force ({force_unit})")
        a.grid(alpha=0.3)
        if k == 0:
            lo, hi = np.nanpercentile(f, [0.5, 99.5]) if len(f) else (0.0, 1.0)
            a.legend(fontsize=8, loc="upper right")
        else:
            late = f[t >= stop_time + 0.2 * (t[-1] - stop_time)]
            lo, hi = np.nanpercentile(late, [1, 99]) if len(late) else (0.0, 1.0)
            a.set_title("hold, close-up", fontsize=8, loc="left")
        pad = 0.15 * (hi - lo if hi > lo else 1.0)
        a.set_ylim(min(lo, 0.0) - pad, hi + pad)
    if stop_time is not None:
        for a in axes:
            a.axvline(stop_time, color="k", lw=0.8, ls="--")
        axes[0].annotate("plate stops", (stop_time, 1.0), xycoords=("data", "axes fraction"),
                         xytext=(3, -12), textcoords="offset points", fontsize=8)  # fmt: skip
    if title:
        axes[0].set_title(title, fontsize=10)
    if wall_z is not None:
        axes[-1].plot(t, np.asarray(wall_z, float), color="C2")
        axes[-1].set_ylabel(f"plate z ({length_unit})")
        axes[-1].grid(alpha=0.3)
    axes[-1].set_xlabel(f"time ({time_unit})")
    return fig


def plot_aspect_ratio(
    time: np.ndarray,
    aspect_ratio: np.ndarray,
    *,
    fit: RelaxationFit | None = None,
    aspect_ratio_2d: np.ndarray | None = None,
    fit_2d: RelaxationFit | None = None,
    time_unit: str = "τ",
    title: str | None = None,
    label: str = "3D hull",
    ax: Any = None,
) -> Figure:
    """Aspect ratio against time with its exponential fit (and an optional 2D series).

    With ``ax``, draws into it; the figure is returned either way.
    """
    t = np.asarray(time, float)
    if ax is None:
        fig = Figure(figsize=(7.0, 4.0), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig, (ax,) = supplied_axes(ax, 1, "plot_aspect_ratio")
    ax.plot(t, aspect_ratio, "o", ms=3, color="C3", label=label)
    if aspect_ratio_2d is not None:
        ax.plot(t, aspect_ratio_2d, "s", ms=2.5, color="C0", alpha=0.7, label="2D projection")
    for f, color in ((fit, "k"), (fit_2d, "C0")):
        if f is not None and np.isfinite(f.tau):
            tt = np.linspace(f.t0, max(f.t0 + f.window, t.max() if len(t) else 0), 400)
            ax.plot(
                tt,
                f.predict(tt),
                color=color,
                lw=1.5,
                ls="-" if f.converged else ":",
                label=_fit_label(f, "AR", time_unit, ""),
            )
    ax.set_xlabel(f"time ({time_unit})")
    ax.set_ylabel("aspect ratio (major / minor)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_hull_snapshot(
    positions: np.ndarray,
    *,
    hull: HullAspectRatio | None = None,
    labels: np.ndarray | None = None,
    length_unit: str = "R",
    title: str | None = None,
    ax: Any = None,
) -> Figure:
    """3D view of cell centres with the convex hull (translucent) and its major/minor axes.

    With ``ax`` (3D Axes: ``projection="3d"``), draws into it; the figure is returned
    either way.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    pos = np.asarray(positions, float)
    if ax is None:
        fig = Figure(figsize=(6.0, 5.0), layout="constrained")
        ax = fig.add_subplot(projection="3d")
    else:
        fig, (ax,) = supplied_axes(ax, 1, "plot_hull_snapshot")
        if ax.name != "3d":
            raise UserError("plot_hull_snapshot: ax: give 3D Axes (projection='3d')")
    colors = np.where(np.asarray(labels) == 0, "C0", "C1") if labels is not None else "C0"
    ax.scatter(pos[:, 0], pos[:, 1], pos[:, 2], s=4, c=colors, depthshade=True, alpha=0.6)
    if hull is not None:
        tri = hull.vertices[hull.simplices]
        ax.add_collection3d(
            Poly3DCollection(tri, facecolor="C3", edgecolor="C3", linewidths=0.2, alpha=0.08)
        )
        e = hull.major_ends
        ax.plot(e[:, 0], e[:, 1], e[:, 2], color="gold", lw=2.5, label=f"major {hull.major:.3g}")
        m = np.array([2 * hull.centre - hull.minor_foot, hull.minor_foot])
        ax.plot(m[:, 0], m[:, 1], m[:, 2], color="k", lw=2.5, label=f"minor {hull.minor:.3g}")
        ax.legend(fontsize=8, title=f"AR = {hull.aspect_ratio:.3f}", title_fontsize=8)
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.5 * float((hi - lo).max()) + 1.0
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    ax.set_xlabel(f"x ({length_unit})")
    ax.set_ylabel(f"y ({length_unit})")
    ax.set_zlabel(f"z ({length_unit})")
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_image_overlay(
    frames: Sequence[np.ndarray],
    hulls: Sequence[HullAspectRatio],
    *,
    pixel_size: float = 1.0,
    length_unit: str = "µm",
    titles: Sequence[str] | None = None,
    ax: Any = None,
) -> Figure:
    """Frames (e.g. first and last) side by side with the hull outline and its axes.

    ``hulls`` are in physical units (as from :func:`mask_aspect_ratio` with ``pixel_size``).
    ``ax``: one Axes per frame; default a new figure with the frames in a row.
    """
    n = len(frames)
    if ax is None:
        rows0, cols0 = np.asarray(frames[0]).shape[:2]
        fig = Figure(figsize=(4.2 * n, 4.2 * rows0 / cols0 + 1.2), layout="constrained")
        axes = fig.subplots(1, n, squeeze=False)[0]
    else:
        fig, axes = supplied_axes(ax, n, "plot_image_overlay")
    for k, (a, img, h) in enumerate(zip(axes, frames, hulls, strict=True)):
        rows, cols = np.asarray(img).shape[:2]
        extent = (
            -0.5 * pixel_size,
            (cols - 0.5) * pixel_size,
            (rows - 0.5) * pixel_size,
            -0.5 * pixel_size,
        )
        a.imshow(img, cmap="gray", extent=extent)
        v = h.vertices
        from scipy.spatial import ConvexHull

        order = ConvexHull(v).vertices
        ring = v[np.append(order, order[0])]
        a.plot(ring[:, 0], ring[:, 1], color="red", lw=1.2, label="convex hull")
        a.plot(
            h.major_ends[:, 0],
            h.major_ends[:, 1],
            color="gold",
            lw=1.5,
            label=f"major {h.major:.4g} {length_unit}",
        )
        m = np.array([2 * h.centre - h.minor_foot, h.minor_foot])
        a.plot(m[:, 0], m[:, 1], color="cyan", lw=1.5, label=f"minor {h.minor:.4g} {length_unit}")
        a.set_xlabel(f"x ({length_unit})")
        a.set_ylabel(f"y ({length_unit})")
        a.set_title((titles[k] + ", " if titles else "") + f"AR = {h.aspect_ratio:.3f}", fontsize=9)
        a.legend(fontsize=7, loc="lower right")
    return fig
