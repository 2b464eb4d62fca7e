"""Figures of the reproduction report: the paper's Fig. 2E–F, 3A–B, 4F, 5F and g(r).

Each function draws into ``ax`` when given (a sequence of Axes for a figure of several
panels), else on a new :class:`matplotlib.figure.Figure` (no pyplot state), and returns the
figure. The data come as plain arrays (from the report's cached stage results); nothing
here reads or writes files (:func:`png_bytes` gives a figure's PNG bytes; the report's
files are written by :func:`activetissue.plots.save_figure`, at ``dpi=90``).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from activetissue.plots.dynamics import readable_log_axes
from activetissue.plots.figures import supplied_axes


def _axes(
    ax: Any, what: str, n: int = 1, figsize: tuple[float, float] = (5.0, 3.6)
) -> tuple[Figure, list]:
    if ax is not None:
        return supplied_axes(ax, n, what)
    fig = Figure(figsize=(figsize[0] * n, figsize[1]), layout="constrained")
    return fig, list(fig.subplots(1, n, squeeze=False)[0])


def png_bytes(fig: Figure, dpi: int = 90) -> bytes:
    """The figure as PNG bytes."""
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def plot_msd_alpha2(
    curves: Sequence[dict[str, Any]],
    *,
    time_unit: str = "min",
    length_unit: str = "µm",
    experiment_D: float | None = None,
    experiment_t_c: float | None = None,
    ax: Any = None,
) -> Figure:
    """Fig. 2E–F: MSD(t) and α₂(t), one line per run (``lag``, ``msd``, ``alpha2``, ``label``).

    ``experiment_D`` (``length_unit``²/``time_unit``) draws 6Dt; ``experiment_t_c`` marks the
    experiment's crossover time. ``ax``: two Axes (MSD, α₂); default a new figure.
    """
    fig, (a, b) = _axes(ax, "plot_msd_alpha2", 2)
    for k, c in enumerate(curves):
        lag, msd, a2 = (np.asarray(c[key], float) for key in ("lag", "msd", "alpha2"))
        ok = lag > 0
        a.loglog(lag[ok], msd[ok], color=f"C{k}", lw=1.5, label=c.get("label"))
        b.semilogx(lag[ok], a2[ok], color=f"C{k}", lw=1.5, label=c.get("label"))
        if c.get("t_c"):
            b.axvline(c["t_c"], color=f"C{k}", ls=":", lw=1)
    if experiment_D and curves:
        lag = np.asarray(curves[0]["lag"], float)
        lag = lag[lag > 0]
        a.loglog(lag, 6 * experiment_D * lag, "k--", lw=1, label="6 D t, experiment D")
    if experiment_t_c:
        b.axvline(experiment_t_c, color="k", ls="--", lw=1, label="experiment t_c")
    a.set_xlabel(f"lag ({time_unit})")
    a.set_ylabel(f"MSD ({length_unit}²)")
    a.set_title("MSD (Fig. 2E)", fontsize=9)
    b.set_xlabel(f"lag ({time_unit})")
    b.set_ylabel("α₂")
    b.axhline(0, color="0.5", lw=0.7)
    b.set_title("non-Gaussian parameter (Fig. 2F)", fontsize=9)
    for panel in (a, b):
        panel.grid(alpha=0.3)
        panel.legend(fontsize=7, frameon=False)
        readable_log_axes(panel)
    return fig


def plot_phase_slice(
    x: Sequence[float],
    y: Sequence[float],
    log_d: np.ndarray,
    phi: np.ndarray | None = None,
    *,
    xlabel: str = "σ",
    ylabel: str = "p_t",
    best: tuple[float, float] | None = None,
    paper: tuple[float, float] | None = None,
    jamming_log_d: float = -4.0,
    phi_band: tuple[float, float] = (0.9, 1.1),
    title: str | None = None,
    ax: Any = None,
) -> Figure:
    """Fig. 3A–B: log10 D over a 2D slice, the jamming line, the φ ≈ 1 band, best fits.

    ``log_d`` and ``phi`` have shape (len(y), len(x)); NaN marks a missing point.
    """
    fig, (a,) = _axes(ax, "plot_phase_slice", 1, (5.0, 4.0))
    xv, yv = np.asarray(x, float), np.asarray(y, float)
    z = np.asarray(log_d, float)
    mesh = a.pcolormesh(xv, yv, z, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=a, label="log10 D (R²/τ)")
    if len(xv) > 1 and len(yv) > 1 and np.isfinite(z).sum() >= 4:
        zmin, zmax = np.nanmin(z), np.nanmax(z)
        if zmin < jamming_log_d < zmax:
            a.contour(
                xv, yv, np.nan_to_num(z, nan=zmin), levels=[jamming_log_d], colors="w", linewidths=2
            )
            a.plot([], [], color="w", lw=2, label="jamming line D = 1e-4")
    if phi is not None:
        p = np.asarray(phi, float)
        band = (p >= phi_band[0]) & (p <= phi_band[1])
        yy, xx = np.nonzero(band)
        a.scatter(
            xv[xx],
            yv[yy],
            marker="s",
            s=60,
            facecolors="none",
            edgecolors="orange",
            label="φ within 10 % of 1",
        )
    if best is not None:
        a.plot(*best, marker="*", ms=16, color="red", mec="k", ls="", label="best fit (preset)")
    if paper is not None:
        a.plot(*paper, marker="P", ms=11, color="magenta", mec="k", ls="", label="paper's fit")
    a.set_xlabel(xlabel)
    a.set_ylabel(ylabel)
    a.legend(fontsize=7, loc="upper left", framealpha=0.7)
    if title:
        a.set_title(title, fontsize=9)
    return fig


def plot_force_fits(
    time: np.ndarray,
    force: np.ndarray,
    *,
    t_stop: float,
    single: Any = None,
    double: Any = None,
    time_unit: str = "τ",
    force_unit: str = "K·R",
    title: str | None = None,
    ax: Any = None,
) -> Figure:
    """Fig. 4F: the force on the upper plate after the stop, with the fitted relaxations.

    Drawn against the time since the stop on a log axis, so that a fast decay and a long
    hold show together. ``single`` and ``double`` are fits with ``predict(t)``,
    ``plateau`` and ``converged`` (:mod:`activetissue.analysis.relaxation`), or None.
    """
    fig, (a,) = _axes(ax, "plot_force_fits", 1, (6.0, 3.8))
    t = np.asarray(time, float)
    f = np.asarray(force, float)
    after = t > t_stop
    x = t[after] - t_stop
    a.semilogx(x, f[after], color="0.6", lw=0.6, label="force on upper plate (bin means)")
    xx = np.geomspace(max(x.min(), 1e-3), x.max(), 400) if len(x) else np.array([])
    for fit, color, name in ((single, "C3", "exp + const"), (double, "C0", "two exp + const")):
        if fit is not None and fit.converged and len(xx):
            a.semilogx(xx, fit.predict(xx + t_stop), color=color, lw=1.8, label=name)
    if single is not None and single.converged:
        a.axhline(single.plateau, color="C3", ls="--", lw=0.8)
    a.axhline(0.0, color="k", lw=0.6)
    a.set_xlabel(f"time since the plate stopped ({time_unit})")
    a.set_ylabel(f"force ({force_unit})")
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=7, frameon=False)
    readable_log_axes(a, "x")
    a.set_title(title or "tensiometer force (Fig. 4F)", fontsize=9)
    return fig


def plot_fusion_fit(
    time: np.ndarray,
    aspect_ratio: np.ndarray,
    *,
    aspect_ratio_2d: np.ndarray | None = None,
    fit: Any = None,
    fit_2d: Any = None,
    geometry: dict[str, Sequence[float]] | None = None,
    time_unit: str = "τ",
    ax: Any = None,
) -> Figure:
    """Fig. 5F: aspect ratio against time with the exp + const fit; centres and neck beside.

    ``ax``: one Axes, two with ``geometry`` (the aspect ratio, then the centres and neck);
    default a new figure.
    """
    n = 2 if geometry else 1
    fig, axs = _axes(ax, "plot_fusion_fit", n, (5.0, 3.6))
    a = axs[0]
    t = np.asarray(time, float)
    a.plot(t, aspect_ratio, ".", ms=2, color="C3", label="3D hull")
    if aspect_ratio_2d is not None:
        a.plot(t, aspect_ratio_2d, ".", ms=2, color="C0", alpha=0.6, label="2D projection")
    for f, color in ((fit, "k"), (fit_2d, "C0")):
        if f is not None and f.converged:
            a.plot(t, f.predict(t), color=color, lw=1.5, label=f"fit τ_f = {f.tau:.3g} {time_unit}")
    a.set_xlabel(f"time ({time_unit})")
    a.set_ylabel("aspect ratio")
    a.grid(alpha=0.3)
    a.legend(fontsize=7, frameon=False)
    a.set_title("fusion (Fig. 5F)", fontsize=9)
    if geometry:
        b = axs[1]
        gt = np.asarray(geometry["time"], float)
        b.plot(gt, geometry["centre_distance"], color="C2", label="centre distance (R)")
        b.plot(gt, geometry["neck_radius"], color="C1", label="neck radius (R)")
        c = b.twinx()
        c.plot(
            gt,
            100 * np.asarray(geometry["crossed_fraction"]),
            color="C4",
            ls="--",
            label="cells across mid-plane (%)",
        )
        c.set_ylabel("across mid-plane (%)")
        b.set_xlabel(f"time ({time_unit})")
        b.set_ylabel("R")
        b.grid(alpha=0.3)
        lines = b.get_lines() + c.get_lines()
        b.legend(lines, [ln.get_label() for ln in lines], fontsize=7, frameon=False)
        b.set_title("centres, neck, inter-diffusion", fontsize=9)
    return fig


def plot_gofr_compare(
    r: np.ndarray,
    g_liquid: np.ndarray,
    g_jammed: np.ndarray,
    *,
    labels: tuple[str, str] = ("best fit (liquid)", "jammed"),
    length_unit: str = "R",
    ax: Any = None,
) -> Figure:
    """g(r) at the best fit against a jammed point (higher first peak, split second)."""
    fig, (a,) = _axes(ax, "plot_gofr_compare", 1, (5.0, 3.6))
    a.plot(r, g_liquid, color="C0", lw=1.5, label=labels[0])
    a.plot(r, g_jammed, color="C3", lw=1.5, label=labels[1])
    a.axhline(1.0, color="k", lw=0.7, ls="--")
    a.set_xlabel(f"r ({length_unit})")
    a.set_ylabel("g(r)")
    a.set_ylim(bottom=0)
    a.grid(alpha=0.3)
    a.legend(fontsize=7, frameon=False)
    a.set_title("pair correlation of the interior", fontsize=9)
    return fig


def plot_fusion_snapshots(
    snapshots: Sequence[tuple[np.ndarray, np.ndarray, float]],
    *,
    time_unit: str = "τ",
    ax: Any = None,
) -> Figure:
    """Start, middle and end of a fusion: centres projected on x–y, by droplet.

    ``snapshots`` are (positions (N, 3), labels (N,), time); ``ax``, one Axes for each
    (default a new figure with them in a row).
    """
    fig, axs = _axes(ax, "plot_fusion_snapshots", len(snapshots), (3.2, 3.0))
    for a, (pos, lab, t) in zip(axs, snapshots, strict=True):
        p = np.asarray(pos, float)
        p = p - p.mean(axis=0)
        lab = np.asarray(lab)
        for k, color in ((0, "C0"), (1, "C1")):
            sel = lab == k
            a.scatter(p[sel, 0], p[sel, 1], s=2, color=color, alpha=0.6, lw=0)
        a.set_aspect("equal")
        a.set_title(f"t = {t:.4g} {time_unit}", fontsize=9)
        a.set_xlabel("x (R)")
    axs[0].set_ylabel("y (R)")
    return fig
