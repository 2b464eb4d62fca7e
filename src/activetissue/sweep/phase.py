"""Phase diagrams of a sweep: colour maps of log10 D and φ over two axes, as in the paper.

Each figure shows, over a grid of two model parameters (every other parameter fixed):

* the colour map of the observable, the mean over the stable seeds of each point (log10 D in
  R²/τ for ``D``, with D ≤ 1e-7 drawn at −7, since noise makes the window D of an arrested
  point scatter around zero);
* the experimental constraint regions, hatched per grid cell as in the paper's figure 3:
  φ within 10 % of 1 (``\\\\``), D > 1e-4 (``//``, the paper's proxy for α ≈ 1; both together
  look cross-hatched) and 0.03 < τ* < 0.08 (dots) — all configurable;
* the jamming line D = 1e-4 (a contour of the seed-mean log10 D);
* the unstable region (most seeds of the point blew up), solid grey with a white outline;
* the best-fit point(s): by default the paper's (red circle: ectoderm Γ 0.04, σ 0.88,
  p_t 0.07; green cross: mesendoderm p_t 0.08), drawn where both of their coordinates are
  known, as the paper draws them on both panels.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue import paper
from activetissue.errors import UserError
from activetissue.options import check_keys
from activetissue.sweep.store import read_store

ALIASES = {
    "gamma": "adhesion",
    "Gamma": "adhesion",
    "Γ": "adhesion",
    "sigma": "active_force",
    "σ": "active_force",
    "p_t": "persistence_time",
    "pt": "persistence_time",
}
LABELS = {
    "adhesion": "adhesion Γ",
    "active_force": "active force σ",
    "persistence_time": "persistence time p_t (τ)",
}
COLORS = {
    "D": "log10 D (R²/τ)",
    "phi": "packing fraction φ",
    "tau_star": "τ* = D t_c / R²",
    "alpha": "α",
    "t_c": "t_c (τ)",
    "max_overlap": "largest overlap (R)",
    "contacts_per_cell": "contacts per cell",
}
LOG_D_FLOOR = -7.0

_CONSTRAINTS = paper.paper_values()["simulation"]["constraints"]
DEFAULT_CONSTRAINTS: dict[str, Any] = {
    "phi_target": float(paper.experiment()["packing_fraction"]),
    "phi_tolerance": float(_CONSTRAINTS["packing_fraction_tolerance"]),  # of the target
    "D_min": float(_CONSTRAINTS["jamming_D"]),  # R²/τ; below: arrested (the paper's criterion)
    "tau_star_range": tuple(float(x) for x in _CONSTRAINTS["tau_star_range"]),
    "unstable_fraction": 0.5,  # a point is unstable when at least this fraction of seeds is
}
"""The paper's experimental constraints (SI, "Calibrating the model"), from paper.py."""

PAPER_BEST_FIT = tuple(
    {
        "label": f"paper {tissue}",
        **{k: paper.best_fit(tissue)[k] for k in ("adhesion", "active_force", "persistence_time")},
        "marker": marker,
        "color": color,
    }
    for tissue, marker, color in (("ectoderm", "o", "red"), ("mesendoderm", "x", "limegreen"))
)


def axis_key(name: str) -> str:
    """Model key for an axis name (``sigma``, ``model.active_force`` → ``active_force``)."""
    key = name[len("model.") :] if name.startswith("model.") else name
    return ALIASES.get(key, key)


@dataclass
class Grid:
    """Seed-aggregated observables on a rectilinear grid of model parameters.

    Attributes
    ----------
    axes : list of str
        Model keys of the grid axes.
    values : list of ndarray
        Sorted values of each axis.
    mean : dict of ndarray
        Mean over the stable seeds of each point, per observable, in the observable's
        units (NaN where no seed is stable or the point is not in the store).
    sem : dict of ndarray
        Standard error of ``mean``, per observable, in the same units (NaN as ``mean``).
    count : ndarray, optional
        Stable seeds per point.
    runs : ndarray, optional
        Runs per point.
    unstable : ndarray, optional
        Fraction of the runs of each point that ended unstable.
    fixed : dict
        Values of the other model parameters (constant in the selected rows).
    """

    axes: list[str]
    values: list[np.ndarray]
    mean: dict[str, np.ndarray] = field(default_factory=dict)
    sem: dict[str, np.ndarray] = field(default_factory=dict)
    count: np.ndarray | None = None
    runs: np.ndarray | None = None
    unstable: np.ndarray | None = None
    fixed: dict[str, Any] = field(default_factory=dict)

    def to_frame(self) -> pd.DataFrame:
        mesh = np.meshgrid(*self.values, indexing="ij")
        data: dict[str, Any] = {a: m.ravel() for a, m in zip(self.axes, mesh, strict=True)}
        for k, v in self.mean.items():
            data[k] = v.ravel()
            data[f"{k}_sem"] = self.sem[k].ravel()
        data["stable_seeds"] = self.count.ravel()
        data["runs"] = self.runs.ravel()
        data["unstable_fraction"] = self.unstable.ravel()
        return pd.DataFrame(data)


GRID_OBSERVABLES = ("D", "alpha", "t_c", "tau_star", "phi", "max_overlap", "contacts_per_cell")


def varying_parameters(df: pd.DataFrame) -> list[str]:
    """The ``model.*`` columns of a result table that take more than one value."""
    out = []
    for c in df.columns:
        if c.startswith("model.") and df[c].nunique(dropna=False) > 1:
            out.append(c[len("model.") :])
    return out


def aggregate(
    df: pd.DataFrame,
    axes: Sequence[str],
    *,
    fixed: dict[str, Any] | None = None,
    observables: Iterable[str] = GRID_OBSERVABLES,
) -> Grid:
    """Average a store's rows over seeds onto the grid of ``axes``.

    Parameters
    ----------
    df : DataFrame
        Rows of a store (:func:`activetissue.sweep.store.read_store`).
    axes : sequence of str
        Model keys (or aliases) of the grid axes.
    fixed : dict, optional
        Values of other varying parameters to select (e.g. ``{"persistence_time": 0.1}``).
    """
    keys = [axis_key(a) for a in axes]
    for k in keys:
        if f"model.{k}" not in df.columns:
            raise UserError(f"axis {k!r}: not a model parameter of the store")
    if len(set(keys)) != len(keys):
        raise UserError(f"axes {list(axes)}: the same parameter twice")
    sel = df
    for name, value in (fixed or {}).items():
        col = f"model.{axis_key(name)}"
        if col not in df.columns:
            raise UserError(f"fixed {name!r}: not a model parameter of the store")
        sel = sel[np.isclose(sel[col].astype(float), float(value), rtol=1e-9, atol=1e-12)]
        if sel.empty:
            raise UserError(f"fixed {name} = {value}: no row of the store has this value")
    others = [v for v in varying_parameters(sel) if v not in keys]
    if others:
        raise UserError(
            f"the store also varies {', '.join(others)}: fix them (fixed={{'{others[0]}': ...}})"
        )
    values = [np.unique(sel[f"model.{k}"].astype(float).to_numpy()) for k in keys]
    shape = tuple(len(v) for v in values)
    index = tuple(
        np.searchsorted(v, sel[f"model.{k}"].astype(float).to_numpy())
        for k, v in zip(keys, values, strict=True)
    )
    flat = np.ravel_multi_index(index, shape)
    n = int(np.prod(shape))
    stable = (sel["status"] == "ok").to_numpy()
    runs = np.bincount(flat, minlength=n)
    unstable = np.bincount(flat, weights=(sel["status"] == "unstable").to_numpy(), minlength=n)
    grid = Grid(keys, values)
    grid.runs = runs.reshape(shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        grid.unstable = (unstable / runs).reshape(shape)
    count = None
    for obs in observables:
        v = sel[obs].to_numpy(dtype=float)
        ok = stable & np.isfinite(v)
        c = np.bincount(flat[ok], minlength=n).astype(float)
        s1 = np.bincount(flat[ok], weights=v[ok], minlength=n)
        s2 = np.bincount(flat[ok], weights=v[ok] ** 2, minlength=n)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(c > 0, s1 / c, np.nan)
            var = np.where(c > 1, (s2 - c * mean**2) / (c - 1), np.nan)
            sem = np.sqrt(np.clip(var, 0, None) / c)
        grid.mean[obs] = mean.reshape(shape)
        grid.sem[obs] = sem.reshape(shape)
        if obs == "D" or count is None:
            count = c
    grid.count = (count if count is not None else np.zeros(n)).reshape(shape)
    grid.fixed = {
        c[len("model.") :]: sel[c].iloc[0]
        for c in sel.columns
        if c.startswith("model.") and c[len("model.") :] not in keys
    }
    return grid


def constraint_masks(
    grid: Grid, constraints: dict[str, Any] | None = None
) -> dict[str, np.ndarray]:
    """Boolean grid masks: ``phi``, ``D``, ``tau_star`` (met), ``all`` (all three), ``unstable``."""
    c = {**DEFAULT_CONSTRAINTS, **(constraints or {})}
    check_keys(sorted(c), list(DEFAULT_CONSTRAINTS), prefix="constraints.")
    lo, hi = c["tau_star_range"]
    with np.errstate(invalid="ignore"):
        phi = np.abs(grid.mean["phi"] - c["phi_target"]) <= c["phi_tolerance"] * c["phi_target"]
        d = grid.mean["D"] > c["D_min"]
        tau = (grid.mean["tau_star"] > lo) & (grid.mean["tau_star"] < hi)
        unstable = grid.unstable >= c["unstable_fraction"]
    return {"phi": phi, "D": d, "tau_star": tau, "all": phi & d & tau, "unstable": unstable}


def _edges(v: np.ndarray) -> np.ndarray:
    if len(v) == 1:
        h = 0.5 * (abs(v[0]) if v[0] != 0 else 1.0) * 0.2
        return np.array([v[0] - h, v[0] + h])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def _hatch(
    ax: Any, xe: np.ndarray, ye: np.ndarray, mask: np.ndarray, hatch: str, color: str
) -> None:
    from matplotlib.patches import Rectangle

    for i, j in zip(*np.nonzero(mask), strict=True):
        ax.add_patch(
            Rectangle(
                (xe[i], ye[j]),
                xe[i + 1] - xe[i],
                ye[j + 1] - ye[j],
                fill=False,
                hatch=hatch,
                edgecolor=color,
                linewidth=0.0,
            )
        )


def plot_phase(
    grid: Grid,
    color: str = "D",
    *,
    constraints: dict[str, Any] | None = None,
    best_fit: Iterable[dict[str, Any]] | None = PAPER_BEST_FIT,
    title: str | None = None,
) -> Any:
    """The phase-diagram figure of one observable (see the module notes)."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if len(grid.axes) != 2:
        raise UserError("a phase diagram needs exactly two axes")
    if color not in COLORS:
        raise UserError(f"color {color!r}: expected one of {', '.join(COLORS)}")
    c = {**DEFAULT_CONSTRAINTS, **(constraints or {})}
    xv, yv = grid.values
    xe, ye = _edges(xv), _edges(yv)
    z = grid.mean[color]
    if color == "D":
        with np.errstate(invalid="ignore", divide="ignore"):
            z = np.where(np.isfinite(z), np.log10(np.clip(z, 10**LOG_D_FLOOR, None)), np.nan)
    masks = constraint_masks(grid, constraints)
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    cmap = "viridis" if color != "phi" else "cividis"
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(z).T, cmap=cmap, shading="flat")
    fig.colorbar(mesh, ax=ax, label=COLORS[color])
    handles = []
    _hatch(ax, xe, ye, masks["phi"], "\\\\\\", "black")
    handles.append(
        Patch(
            facecolor="none",
            edgecolor="black",
            hatch="\\\\\\",
            label=f"φ within {c['phi_tolerance']:.0%} of {c['phi_target']:g}",
        )
    )
    _hatch(ax, xe, ye, masks["D"], "///", "white")
    handles.append(
        Patch(facecolor="grey", edgecolor="white", hatch="///", label=f"D > {c['D_min']:g}")
    )
    _hatch(ax, xe, ye, masks["tau_star"], "..", "orange")
    lo, hi = c["tau_star_range"]
    handles.append(
        Patch(facecolor="none", edgecolor="orange", hatch="..", label=f"{lo:g} < τ* < {hi:g}")
    )
    if masks["unstable"].any():
        from matplotlib.colors import ListedColormap

        solid = np.where(masks["unstable"], 1.0, np.nan)
        ax.pcolormesh(
            xe, ye, np.ma.masked_invalid(solid).T, cmap=ListedColormap(["0.45"]), shading="flat"
        )
        if len(xv) > 1 and len(yv) > 1:
            ax.contour(
                xv, yv, masks["unstable"].T.astype(float), levels=[0.5], colors="white",
                linewidths=1.5, linestyles="solid",
            )  # fmt: skip
        handles.append(Patch(facecolor="0.45", edgecolor="white", label="numerically unstable"))
    logd = np.log10(np.clip(grid.mean["D"], 10**LOG_D_FLOOR, None))
    if len(xv) > 1 and len(yv) > 1 and np.isfinite(logd).sum() >= 4:
        level = math.log10(c["D_min"])
        finite = logd[np.isfinite(logd)]
        if finite.min() < level < finite.max():
            ax.contour(
                xv, yv, np.ma.masked_invalid(logd).T, levels=[level], colors="black",
                linewidths=2, linestyles="solid",
            )  # fmt: skip
            handles.append(
                Line2D([], [], color="black", lw=2, label=f"jamming line D = {c['D_min']:g}")
            )
    for p in best_fit or ():
        kx, ky = grid.axes
        if kx in p and ky in p:
            ax.plot(
                p[kx], p[ky], marker=p.get("marker", "o"), color=p.get("color", "red"),
                markersize=10, markeredgewidth=2.5, linestyle="none",
                markerfacecolor="none" if p.get("marker", "o") == "o" else None,
            )  # fmt: skip
            handles.append(
                Line2D([], [], marker=p.get("marker", "o"), color=p.get("color", "red"),
                       linestyle="none", markerfacecolor="none", markeredgewidth=2,
                       label=p.get("label", "best fit"))
            )  # fmt: skip
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    ax.set_xlabel(LABELS.get(grid.axes[0], grid.axes[0]))
    ax.set_ylabel(LABELS.get(grid.axes[1], grid.axes[1]))
    fixed = ", ".join(f"{k} = {v:g}" for k, v in grid.fixed.items() if k in LABELS)
    ax.set_title(title or f"{COLORS[color]}  ({fixed})", fontsize=9)
    ax.legend(handles=handles, fontsize=7, loc="upper left", framealpha=0.8)
    return fig


def _colors(color: str | Sequence[str]) -> list[str]:
    if isinstance(color, str):
        items = [c.strip() for c in color.split(",") if c.strip()]
    else:
        items = list(color)
    if items == ["all"] or items == ["both"]:
        items = ["D", "phi"]
    for c in items:
        if c not in COLORS:
            raise UserError(f"color {c!r}: expected one of {', '.join(COLORS)} (or 'both')")
    return items


def phase_diagram(
    out_dir: str | Path,
    *,
    x: str,
    y: str,
    color: str | Sequence[str] = "D",
    out: str | Path | None = None,
    constraints: dict[str, Any] | None = None,
    fixed: dict[str, Any] | None = None,
    best_fit: Iterable[dict[str, Any]] | None = PAPER_BEST_FIT,
    formats: Sequence[str] = ("png",),
) -> list[Path]:
    """Draw phase diagrams of a sweep's store.

    Parameters
    ----------
    out_dir : path-like
        The sweep's out dir (or its ``results.parquet``).
    x : str
        Model key of the horizontal axis (``active_force``, ``adhesion``,
        ``persistence_time``, or ``sigma``, ``Gamma``, ``p_t``, or ``model.<key>``).
    y : str
        Model key of the vertical axis (the same keys as ``x``).
    color : str or list of str
        Observable(s) of the colour map: ``D`` (log10 D), ``phi``, ``tau_star``, ``alpha``,
        ``t_c``, ``max_overlap``, ``contacts_per_cell``; ``"D,phi"`` or ``"both"`` for two figures.
    out : path-like, optional
        A figure file (one colour only) or a directory; default ``out_dir``.
    constraints : dict, optional
        Overrides of :data:`DEFAULT_CONSTRAINTS` (``phi_target``, ``phi_tolerance``,
        ``D_min``, ``tau_star_range``, ``unstable_fraction``).
    fixed : dict, optional
        Values of the other varying parameters of the store.
    best_fit : iterable of dict, optional
        Points to mark (model keys, ``label``, ``marker``, ``color``); default the paper's.
    formats : sequence of str
        Figure formats when ``out`` is a directory.

    Returns
    -------
    list of Path
        The figures written (and, beside them, the aggregated grid as CSV).
    """
    from activetissue.io.jsonio import atomic_write, write_json
    from activetissue.plots import save_figure

    colors = _colors(color)
    df = read_store(out_dir)
    grid = aggregate(df, [x, y], fixed=fixed)
    base = Path(out_dir) if Path(out_dir).is_dir() else Path(out_dir).parent
    target = Path(out) if out is not None else base
    if target.suffix.lower().lstrip(".") in ("png", "svg", "pdf"):
        if len(colors) != 1:
            raise UserError(f"out={target}: a single file takes one colour, got {len(colors)}")
        directory, stems, fmts = target.parent, [target.stem], [target.suffix.lstrip(".")]
    else:
        directory = target
        stems = [f"phase-{grid.axes[0]}-{grid.axes[1]}-{c}" for c in colors]
        fmts = list(formats)
    directory.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for c, stem in zip(colors, stems, strict=True):
        fig = plot_phase(grid, c, constraints=constraints, best_fit=best_fit)
        written.extend(save_figure(fig, directory, stem, fmts))
    table = directory / f"phase-{grid.axes[0]}-{grid.axes[1]}.csv"
    atomic_write(table, lambda fh: grid.to_frame().to_csv(fh, index=False))
    write_json(
        directory / f"phase-{grid.axes[0]}-{grid.axes[1]}.json",
        {"fixed": grid.fixed, "constraints": {**DEFAULT_CONSTRAINTS, **(constraints or {})}},
    )
    return written
