"""Figures of glassy dynamics and structure: MSD, non-Gaussian parameter, g(r).

Figures are built with the object-oriented matplotlib API (``matplotlib.figure.Figure``),
so nothing touches pyplot's global state or needs a display; each function draws into
``ax`` when given and returns the figure (:func:`plot_glassy_dynamics`, the Axes), and
writes nothing (:func:`activetissue.plots.save_figure` does). Units are given as the
canonical names of :mod:`activetissue.units` and drawn as µm, τ, R, ….
"""

from __future__ import annotations

import math
import textwrap
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from activetissue.errors import UserError

_PRETTY = {"um": "µm", "tau": "τ", "frame": "frames", "px": "px"}


def pretty_unit(unit: str) -> str:
    """Unit as drawn on an axis (``um`` → ``µm``, ``tau`` → ``τ``)."""
    return _PRETTY.get(unit, unit)


class _ReadableLogLocator(LogLocator):
    """Major ticks of a log axis that can all be labelled without running together.

    Over many decades, the decades (thinned as matplotlib does); over less than
    :data:`FEW_DECADES`, 1, 2, 5 × 10ᵏ; over less than one decade, 1, 1.5, 2, 3, 5, 7 × 10ᵏ.
    """

    def __init__(self) -> None:
        super().__init__(base=10.0, subs=(1.0,))

    def tick_values(self, vmin: float, vmax: float) -> np.ndarray:
        lo, hi = sorted((float(vmin), float(vmax)))
        if not (lo > 0 and math.isfinite(hi)):
            return super().tick_values(vmin, vmax)
        decades = math.log10(hi / lo)
        if decades >= FEW_DECADES:
            subs: tuple[float, ...] = (1.0,)
        elif decades >= 1.0:
            subs = (1.0, 2.0, 5.0)
        else:
            subs = (1.0, 1.5, 2.0, 3.0, 5.0, 7.0)
        return LogLocator(base=10.0, subs=subs, numticks=self.numticks).tick_values(vmin, vmax)


FEW_DECADES = 2.5
"""Below this many decades a log axis is labelled at 1, 2, 5 × 10ᵏ, not only at decades."""


def _log_tick_text(x: float, _pos: Any = None) -> str:
    """0.05, 2, 300 as plain numbers; 10⁻⁴ or 2×10⁵ beyond."""
    if x <= 0 or not math.isfinite(x):
        return ""
    if 1e-3 <= x < 1e4:
        return f"{x:.4g}"
    exponent = math.floor(math.log10(x) + 1e-9)
    mantissa = x / 10.0**exponent
    if abs(mantissa - 1.0) < 1e-6:
        return f"$10^{{{exponent}}}$"
    return f"${mantissa:.3g}\\times10^{{{exponent}}}$"


def readable_log_axes(ax: Axes, which: str = "both") -> None:
    """Label the log axes of ``ax`` so that tick labels never run together.

    Matplotlib labels the minor ticks of a log axis that spans about two decades or less
    (``2×10⁰3×10⁰4×10⁰``); here only major ticks are labelled, at positions chosen by
    the span (:class:`_ReadableLogLocator`), and minor ticks stay unlabelled.
    """
    axes = {"x": [ax.xaxis], "y": [ax.yaxis], "both": [ax.xaxis, ax.yaxis]}[which]
    for axis in axes:
        if axis.get_scale() != "log":
            continue
        axis.set_major_locator(_ReadableLogLocator())
        axis.set_major_formatter(FuncFormatter(_log_tick_text))
        axis.set_minor_formatter(NullFormatter())


def set_wrapped_title(ax: Axes, title: str | None, fontsize: float = 10.0) -> None:
    """A title wrapped to the width of ``ax``, so that a long one is not cut off."""
    if not title:
        return
    fig = ax.figure
    width_in = ax.get_position().width * fig.get_figwidth()
    chars = max(20, int(width_in * 72.0 / (0.58 * fontsize)))
    ax.set_title(textwrap.fill(title, chars), fontsize=fontsize)


def _figure(ax: Axes | None = None) -> tuple[Figure, Axes]:
    """A new figure and its axes, or the figure of the given ``ax`` (drawn into, not cleared)."""
    if ax is not None:
        return ax.figure, ax  # type: ignore[return-value]
    fig = Figure(figsize=(5.0, 3.8), layout="constrained", dpi=110)
    return fig, fig.add_subplot()


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True in ``mask``."""
    idx = np.flatnonzero(mask)
    if len(idx) == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def plot_msd(
    lag: np.ndarray,
    msd: np.ndarray,
    *,
    time_unit: str,
    length_unit: str,
    window: tuple[float, float] | np.ndarray | None = None,
    D: float | None = None,
    dim: int = 3,
    title: str | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Log–log MSD(t) with a slope-1 guide and the α/D window shaded.

    Parameters
    ----------
    lag : ndarray
        Lags (``time_unit``); lag 0 is left out.
    msd : ndarray
        MSD (``length_unit``²).
    time_unit : str
        Unit of the lags, a canonical name of :mod:`activetissue.units` (``"min"``, ``"tau"``).
    length_unit : str
        Unit of the positions (``"um"``, ``"R"``).
    window : (float, float) or ndarray of bool, optional
        The fit window: first and last lag, or a mask over ``lag`` (the paper's rank window
        need not be contiguous when the MSD is noisy; each run of lags is shaded).
    D : float, optional
        Diffusion constant (``length_unit``²/``time_unit``); the guide is then 2·dim·D·t,
        otherwise a slope-1 line through the MSD in the middle of the window (or curve).
    ax : matplotlib Axes, optional
        Draw into these axes; default a new figure. The figure is returned either way.
    """
    fig, ax = _figure(ax)
    lag = np.asarray(lag, dtype=np.float64)
    msd = np.asarray(msd, dtype=np.float64)
    ok = (lag > 0) & np.isfinite(msd) & (msd > 0)
    t, m = lag[ok], msd[ok]
    ax.loglog(t, m, color="C0", lw=1.8, label="MSD")
    spans: list[tuple[float, float]] = []
    if isinstance(window, np.ndarray) and window.dtype == bool:
        step = float(np.median(np.diff(lag))) if len(lag) > 1 else 1.0
        spans = [(lag[a] - step / 2, lag[b] + step / 2) for a, b in _runs(window)]
    elif window is not None and all(np.isfinite(window)):
        spans = [(float(window[0]), float(window[1]))]
    if len(t):
        lo, hi = m.min(), m.max()
        if hi / lo < 10:  # show at least a decade, so the guide's slope reads at a glance
            mid = np.sqrt(lo * hi)
            lo, hi = mid / np.sqrt(10), mid * np.sqrt(10)
        if D is not None and np.isfinite(D) and D > 0:
            guide = 2 * dim * D * t
            label = f"slope 1 ({2 * dim}Dt)"
        else:
            centre = np.sqrt(spans[0][0] * spans[-1][1]) if spans else np.sqrt(t[0] * t[-1])
            k = min(int(np.searchsorted(t, centre)), len(t) - 1)
            guide = m[k] * t / t[k]
            label = "slope 1"
        ax.loglog(t, guide, color="k", ls="--", lw=1.0, label=label)
        ax.set_ylim(lo / 1.5, hi * 1.5)
    for i, (a, b) in enumerate(spans):
        ax.axvspan(a, b, color="C1", alpha=0.25, lw=0, label="α, D window" if i == 0 else None)
    tu, lu = pretty_unit(time_unit), pretty_unit(length_unit)
    ax.set_xlabel(f"lag time t ({tu})")
    ax.set_ylabel(f"MSD ({lu}²)")
    ax.legend(frameon=False, loc="upper left")
    ax.grid(True, which="major", alpha=0.3)
    readable_log_axes(ax)
    set_wrapped_title(ax, title)
    return fig


def plot_alpha2(
    lag: np.ndarray,
    alpha2: np.ndarray,
    *,
    time_unit: str,
    t_c: float | None = None,
    min_lag: float | None = None,
    title: str | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Non-Gaussian parameter α₂(t) on a log time axis, with t_c marked.

    Lags below ``min_lag`` (excluded from the search for t_c) are shaded grey. With ``ax``,
    draws into it; the figure is returned either way.
    """
    fig, ax = _figure(ax)
    ok = (np.asarray(lag) > 0) & np.isfinite(alpha2)
    t, a = np.asarray(lag)[ok], np.asarray(alpha2)[ok]
    tu = pretty_unit(time_unit)
    ax.semilogx(t, a, color="C2", lw=1.8, label="α₂")
    ax.axhline(0.0, color="k", lw=0.8, alpha=0.6)
    if min_lag is not None and min_lag > 0 and len(t):
        ax.axvspan(t.min(), min_lag, color="0.6", alpha=0.25, lw=0, label="excluded (< min lag)")
    if t_c is not None and np.isfinite(t_c):
        ax.axvline(t_c, color="C3", ls="--", lw=1.2, label=f"t_c = {t_c:.3g} {tu}")
    ax.set_xlabel(f"lag time t ({tu})")
    ax.set_ylabel("non-Gaussian parameter α₂")
    ax.legend(frameon=False, loc="best")
    ax.grid(True, which="major", alpha=0.3)
    readable_log_axes(ax, "x")
    set_wrapped_title(ax, title)
    return fig


def plot_pair_correlation(
    r: np.ndarray,
    g: np.ndarray,
    *,
    length_unit: str,
    title: str | None = None,
    ax: Axes | None = None,
    label: str | None = None,
) -> Figure:
    """Pair correlation g(r) of the droplet interior, with g = 1 drawn.

    With ``ax``, draws into it (another curve beside those already there) and returns its
    figure; otherwise a new figure.
    """
    fig, ax = _figure(ax)
    ax.plot(r, g, color="C4", lw=1.5)
    ax.axhline(1.0, color="k", lw=0.8, ls="--", alpha=0.6)
    ax.set_xlim(0, float(np.max(r)) if len(r) else 1.0)
    ax.set_ylim(bottom=0)
    ax.set_xlabel(f"r ({pretty_unit(length_unit)})")
    ax.set_ylabel("g(r)")
    ax.grid(True, alpha=0.3)
    if label:
        ax.legend(frameon=False)
    set_wrapped_title(ax, title)
    return fig


def plot_glassy_dynamics(result: Any, *, ax: Any = None, which: str = "both") -> Figure:
    """Draw a computed :class:`~activetissue.analysis.glassy.GlassyDynamics`.

    Parameters
    ----------
    result : GlassyDynamics
        After ``compute``.
    ax : Axes or (Axes, Axes), optional
        One Axes for ``which="msd"`` / ``"alpha2"``, two for ``"both"``; default new ones
        on a new figure (10 × 3.8 in for both).
    which : {"both", "msd", "alpha2"}

    Returns
    -------
    Figure
        The figure drawn on.
    """
    if which not in ("both", "msd", "alpha2"):
        raise UserError(f"which: {which!r} is not one of both, msd, alpha2")
    tracks = result._need()
    T, L = tracks.time_unit, tracks.length_unit
    res = result.msd_result
    if ax is None:
        fig = Figure(figsize=(10.0 if which == "both" else 5.0, 3.8), layout="constrained")
        ax = tuple(fig.subplots(1, 2)) if which == "both" else fig.add_subplot()
    if which == "both" and isinstance(ax, Axes):
        raise UserError("ax: give two Axes for which='both' (or which='msd' / 'alpha2')")
    axes = tuple(ax) if which == "both" else (ax,)
    if len(axes) != (2 if which == "both" else 1):
        raise UserError("ax: give two Axes for which='both', one otherwise")
    k = 0
    if which in ("both", "msd"):
        plot_msd(
            res.lag,
            res.msd,
            time_unit=T,
            length_unit=L,
            window=result.window.window,
            dim=res.dim,
            title=f"D = {result.D:.3g} {pretty_unit(L)}²/{pretty_unit(T)}, α = {result.alpha:.2f}"
            if result.resolved.D
            else f"D not resolved: {result.resolved.D_reason}",
            ax=axes[k],
        )
        k += 1
    if which in ("both", "alpha2"):
        plot_alpha2(
            res.lag,
            res.alpha2,
            time_unit=T,
            t_c=result.t_c,
            min_lag=result.min_lag,
            title=f"τ* = {result.tau_star:.3g}"
            if np.isfinite(result.tau_star) and result.resolved.tau_star
            else (
                f"t_c not resolved: {result.resolved.t_c_reason}"
                if not result.resolved.t_c
                else None
            ),
            ax=axes[k],
        )
    return axes[0].figure
