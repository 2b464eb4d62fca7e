"""The full analysis of a trajectory or track file: summary, tables and figures.

:func:`analyze_path` reads a simulation trajectory (``.gsd``) or an experimental track table
(``.csv``, ``.parquet``, ``.xml``), discards the first ``skip`` time units, and writes to
``out_dir``:

* ``summary.json`` — D, α, t_c, τ*, φ (simulations) … each as ``{"value", "error", "unit"}``,
  with the inputs used, the number of tracks and frames, and every repair or removal made;
* ``msd.csv`` — columns lag, msd, alpha, alpha2, n_pairs, msd4, lag_frames;
* ``events.csv`` — cage-breaking events (when the cell radius is known);
* ``gofr.csv`` — g(r) of the droplet interior (simulations);
* figures ``msd``, ``alpha2`` and ``gofr`` (simulations) in the formats asked for.

Every file is written to a temporary file in ``out_dir`` and moved into place. Errors are
the bootstrap standard deviations over cells (:func:`bootstrap_over_cells`); the error of φ
is the paper's one-cell-radius uncertainty of the outer radius.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue.analysis.caging import cage_breaking_events
from activetissue.analysis.dynamics import (
    FIT_WINDOW,
    PAPER_WINDOW,
    bootstrap_over_cells,
    crossover_time,
    fit_diffusion,
    local_slope,
    resolution,
    tau_star,
    window_estimates,
)
from activetissue.analysis.msd import mean_squared_displacement
from activetissue.analysis.structure import (
    asphericity,
    hull_depth,
    packing_fraction,
    pair_correlation,
    voronoi_volumes,
)
from activetissue.analysis.units import (
    diffusion_unit,
    normalize_unit,
    parse_quantity,
    quantity_dict,
    to_unit,
)
from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_write, json_clean
from activetissue.io.tracks import DEFAULT_MIN_TRACK_LENGTH, Tracks, read_tracks
from activetissue.plots.dynamics import (
    plot_alpha2,
    plot_msd,
    plot_pair_correlation,
    pretty_unit,
    save_figure,
)

SIMULATION_TRANSIENT = 20.0
"""τ discarded at the start of a simulated trajectory by default (the paper's transient)."""
JAMMING_D = 1e-4
"""The paper's glassy criterion: D below this (R²/τ) is an arrested tissue."""
TRACK_SUFFIXES = (".csv", ".parquet", ".xml")
G_R_MAX = 4.0
"""Default largest distance of g(r), in cell radii."""


@dataclass
class AnalysisResult:
    """Everything :func:`analyze_tracks` computes (before anything is written)."""

    summary: dict[str, Any]
    msd: pd.DataFrame
    events: pd.DataFrame | None = None
    gofr: pd.DataFrame | None = None
    figures: dict[str, Any] = field(default_factory=dict)


def _std(values: np.ndarray) -> float:
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    return float(np.std(v, ddof=1)) if len(v) >= 2 else float("nan")


def _maybe(field: dict[str, Any], ok: bool, reason: str, **bound: float) -> dict[str, Any]:
    """A summary quantity, or "not resolved" with its reason and a bound instead of a value."""
    if ok:
        return {**field, "resolved": True}
    out = {**field, "value": None, "error": None, "resolved": False, "reason": reason}
    for name, value in bound.items():
        out[name] = value if np.isfinite(value) else None
    return out


def analyze_tracks(
    tracks: Tracks,
    *,
    radius: float | None = None,
    min_lag: float = 0.0,
    max_lag: int | None = None,
    remove_drift: bool = True,
    remove_rotation: bool = False,
    n_bootstrap: int = 200,
    seed: int = 0,
    window_ranks: tuple[float, float] = PAPER_WINDOW,
    fit_ranks: tuple[float, float] = FIT_WINDOW,
) -> AnalysisResult:
    """Dynamics of a set of tracks: MSD, α, D, α₂, t_c, τ* and cage-breaking events.

    Parameters
    ----------
    tracks : Tracks
        Positions in ``tracks.length_unit``, frames every ``tracks.frame_interval``.
    radius : float, optional
        Cell radius R in ``tracks.length_unit`` (1 for simulations); needed for τ* and for
        the caging criterion.
    min_lag : float
        Smallest lag (``tracks.time_unit``) at which t_c may lie.
    max_lag : int, optional
        Largest lag in frames.
    remove_drift, remove_rotation : bool
        See :func:`~activetissue.analysis.msd.mean_squared_displacement`.
    n_bootstrap : int
        Bootstrap replicates over cells for the errors (0: no errors).
    seed : int
        Seed of the bootstrap.
    window_ranks, fit_ranks : (float, float)
        Rank windows of the paper's estimator and of the linear fit of D.
    """
    T, L = tracks.time_unit, tracks.length_unit
    res = mean_squared_displacement(
        tracks.positions,
        tracks.frame_interval,
        max_lag=max_lag,
        remove_drift=remove_drift,
        remove_rotation=remove_rotation,
        per_track=n_bootstrap > 0,
    )
    dim = res.dim
    alpha_t = local_slope(res.lag, res.msd)
    alpha2 = res.alpha2
    win = window_estimates(res.lag, res.msd, dim, window_ranks)
    d_fit, _, _ = fit_diffusion(res.lag, res.msd, dim, ranks=fit_ranks)
    t_c = crossover_time(res.lag, alpha2, min_lag)
    a2_ok = np.isfinite(alpha2) & (res.lag >= min_lag) & (res.lag > 0)
    a2_max = float(np.max(alpha2[a2_ok])) if a2_ok.any() else float("nan")
    ts = tau_star(win.D, t_c, radius) if radius else float("nan")
    resolved = resolution(res.lag, res.msd, win, t_c, dim)

    err = dict.fromkeys(("alpha", "D", "D_fit", "t_c", "tau_star"), float("nan"))
    if n_bootstrap > 0 and res.per_track is not None and tracks.n_tracks >= 2:
        reps = bootstrap_over_cells(
            res.lag,
            res.per_track.n_pairs,
            res.per_track.sum2,
            res.per_track.sum4,
            dim,
            n_boot=n_bootstrap,
            seed=seed,
            ranks=window_ranks,
            fit_ranks=fit_ranks,
            min_lag=min_lag,
            radius=radius or 1.0,
        )
        err = {k: _std(v) for k, v in reps.items()}
    du = diffusion_unit(L, T)
    lo, hi = (int(round(100 * x)) for x in window_ranks)
    summary: dict[str, Any] = {
        "dim": dim,
        "n_tracks": tracks.n_tracks,
        "n_tracks_dropped": tracks.n_dropped,
        "n_frames": tracks.n_frames,
        "n_detections": int(tracks.present.sum()),
        "duration": quantity_dict(tracks.times[-1] - tracks.times[0], None, T),
        "D": _maybe(
            quantity_dict(
                win.D,
                err["D"],
                du,
                estimator=f"mean of (1/{2 * dim}) dMSD/dt over lags whose MSD ranks {lo}-{hi} %",
            ),
            resolved.D,
            resolved.D_reason,
            upper_bound=resolved.D_upper_bound,
        ),
        "D_fit": _maybe(
            quantity_dict(
                d_fit,
                err["D_fit"],
                du,
                estimator=(
                    f"least-squares line through MSD ranks {fit_ranks[0]:.0%}-{fit_ranks[1]:.0%}"
                ),
            ),
            resolved.D,
            resolved.D_reason,
            upper_bound=resolved.D_upper_bound,
        ),
        "alpha": _maybe(
            quantity_dict(
                win.alpha, err["alpha"], "1", estimator="mean of d log MSD/d log t, same window"
            ),
            resolved.D,
            resolved.D_reason,
        ),
        "window": {
            "lag_min": win.lag_min,
            "lag_max": win.lag_max,
            "n_lags": int(win.window.sum()),
            "contiguous": bool(
                len(np.flatnonzero(win.window)) > 0
                and np.ptp(np.flatnonzero(win.window)) + 1 == win.window.sum()
            ),
            "unit": T,
        },
        "t_c": _maybe(
            quantity_dict(t_c, err["t_c"], T, estimator="lag of the maximum of alpha2"),
            resolved.t_c,
            resolved.t_c_reason,
            lower_bound=resolved.t_c_lower_bound,
        ),
        "alpha2_max": quantity_dict(a2_max, None, "1"),
        "tau_star": _maybe(
            quantity_dict(ts, err["tau_star"] if radius else None, "1"),
            resolved.tau_star,
            resolved.D_reason or resolved.t_c_reason,
        ),
        "errors": f"bootstrap over cells, {n_bootstrap} replicates, seed {seed}"
        if n_bootstrap > 0
        else "none (n_bootstrap = 0)",
    }
    msd_table = pd.DataFrame(
        {
            "lag": res.lag,
            "msd": res.msd,
            "alpha": alpha_t,
            "alpha2": alpha2,
            "n_pairs": res.n_pairs,
            "msd4": res.msd4,
            "lag_frames": res.lag_frames,
        }
    )
    events = None
    if radius:
        events = cage_breaking_events(
            tracks.positions,
            tracks.times,
            cage_radius=0.5 * radius,
            min_jump=1.0 * radius,
            track_ids=tracks.track_ids,
        )
        summary["caging"] = {
            "n_events": len(events),
            "tracks_with_events": int(events["track"].nunique()) if len(events) else 0,
            "criterion": {
                "cage_radius": quantity_dict(0.5 * radius, None, L),
                "min_jump": quantity_dict(radius, None, L),
                "min_stay": quantity_dict(10 * tracks.frame_interval, None, T),
                "max_transit": quantity_dict(10 * tracks.frame_interval, None, T),
            },
        }
    pretty_d = f"{pretty_unit(L)}²/{pretty_unit(T)}"
    figures = {
        "msd": plot_msd(
            res.lag,
            res.msd,
            time_unit=T,
            length_unit=L,
            window=win.window,
            dim=dim,
            title=(
                f"D = {win.D:.3g} {pretty_d},  α = {win.alpha:.2f}"
                if resolved.D
                else f"D not resolved (< {resolved.D_upper_bound:.2g} {pretty_d}): "
                f"{resolved.D_reason}"
            ),
        ),
        "alpha2": plot_alpha2(
            res.lag,
            alpha2,
            time_unit=T,
            t_c=t_c,
            min_lag=min_lag,
            title=(
                f"τ* = D t_c / R² = {ts:.3g}"
                if np.isfinite(ts) and resolved.tau_star
                else (f"t_c not resolved: {resolved.t_c_reason}" if not resolved.t_c else None)
            ),
        ),
    }
    return AnalysisResult(summary=summary, msd=msd_table, events=events, figures=figures)


def structure_summary(
    positions: np.ndarray, radii: np.ndarray, frames_for_gofr: list[np.ndarray], r_max: float
) -> tuple[dict[str, Any], pd.DataFrame | None, list[str]]:
    """φ (two estimators), Voronoi φ of the interior, shape, and g(r) of a droplet (units R)."""
    notes: list[str] = []
    phi = packing_fraction(positions, radii, "hull")
    phi_r = packing_fraction(positions, radii, "radial")
    gyr = asphericity(positions)
    idx, vols = voronoi_volumes(positions, margin=2.0 * float(np.mean(radii)))
    out: dict[str, Any] = {
        "phi": quantity_dict(
            phi.phi,
            phi.error,
            "1",
            estimator="sum of 4/3 pi R_i^3 over 4/3 pi R_out^3, R_out = equivalent-sphere "
            "radius of the convex hull of the centres + mean cell radius (last frame); "
            "error from 1 cell radius of uncertainty in R_out",
        ),
        "phi_radial": quantity_dict(
            phi_r.phi, phi_r.error, "1", estimator="R_out = sqrt(5/3) R_g + mean cell radius"
        ),
        "outer_radius": quantity_dict(phi.outer_radius, float(np.mean(radii)), "R"),
        "radius_of_gyration": quantity_dict(gyr.radius_of_gyration, None, "R"),
        "asphericity": quantity_dict(gyr.asphericity, None, "R^2"),
        "relative_anisotropy": quantity_dict(gyr.relative_anisotropy, None, "1"),
    }
    if len(idx):
        v_cells = 4.0 / 3.0 * math.pi * radii[idx] ** 3
        out["phi_voronoi_interior"] = quantity_dict(
            float(v_cells.sum() / vols.sum()),
            None,
            "1",
            estimator="cell volumes over Voronoi volumes of cells 2 R inside the hull",
            n_cells=len(idx),
        )
    gofr = None
    # Every frame used must have cells that deep (a droplet that changes shape may not).
    depth = min(float(hull_depth(p).max()) for p in [positions, *frames_for_gofr])
    r_use = min(r_max, 0.9 * depth)
    if r_use < 2.0:
        notes.append(
            f"g(r) not computed: no cell lies more than {depth:.2f} R inside the convex hull "
            "(a small, thin or hollow aggregate)"
        )
    else:
        if r_use < r_max:
            notes.append(f"g(r) up to {r_use:.2f} R only (droplet core depth {depth:.2f} R)")
        parts = [pair_correlation(p, r_use, dr=0.05) for p in frames_for_gofr]
        counts = np.sum([p.counts for p in parts], axis=0)
        norm = np.sum([p.n_reference * p.density for p in parts])
        shell = np.diff(4.0 / 3.0 * math.pi * parts[0].edges ** 3)
        gofr = pd.DataFrame({"r": parts[0].r, "g": counts / (norm * shell), "counts": counts})
        out["gofr"] = {
            "r_max": quantity_dict(r_use, None, "R"),
            "frames": len(parts),
            "n_reference_per_frame": float(np.mean([p.n_reference for p in parts])),
        }
    return out, gofr, notes


def _parse_formats(formats: str | Iterable[str]) -> tuple[str, ...]:
    if isinstance(formats, str):
        formats = [f for f in formats.replace(" ", "").split(",") if f]
    return tuple(f.lower().lstrip(".") for f in formats)


def analyze_path(
    path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    frame_interval: str | float | None = None,
    length_unit: str | None = None,
    radius: str | float | None = None,
    skip: str | float | None = None,
    min_track_length: int | str = DEFAULT_MIN_TRACK_LENGTH,
    min_lag: str | float | None = None,
    max_lag: int | str | None = None,
    formats: str | Iterable[str] = ("png",),
    remove_rotation: bool = False,
    remove_drift: bool = True,
    n_bootstrap: int | str = 200,
    seed: int | str = 0,
    duplicates: str = "error",
    drop_nan: bool = False,
    g_r_max: str | float | None = None,
) -> dict[str, Any]:
    """Analyse a trajectory or track file and write summary, tables and figures.

    Parameters
    ----------
    path : path-like
        ``.gsd`` simulation trajectory, or ``.csv`` / ``.parquet`` / ``.xml`` track table
        (:func:`activetissue.io.tracks.read_tracks`).
    out_dir : path-like
        Output folder (created if needed).
    frame_interval : str or float, optional
        Time between frames for track tables, e.g. ``"2min"``; GSD files carry their times
        (if given, it must agree).
    length_unit : str, optional
        Unit of the track positions, e.g. ``"um"``; simulations are in R.
    radius : str or float, optional
        Cell radius R, e.g. ``"8um"`` (a bare number is in the positions' unit); 1 R for
        simulations. Needed for τ* and the caging criterion.
    skip : str or float, optional
        Time discarded at the start (τ for simulations, the tracks' time unit otherwise;
        ``"20min"`` also works). Default: the paper's 20 τ transient for simulations,
        0 for track tables (experimental tracks have no transient to discard).
    min_track_length : int
        Tracks with fewer detected frames (after skipping) are dropped.
    min_lag : str or float, optional
        Smallest lag for t_c, e.g. ``"6min"`` (skips the short-lag α₂ peak of noisy data).
    max_lag : int, optional
        Largest lag in frames (default: all).
    formats : str or iterable of str
        Figure formats among png, svg, pdf (``"png,svg"`` works).
    remove_rotation, remove_drift : bool
        Remove the rigid rotation (and drift) / the centre-of-mass drift before the MSD.
    n_bootstrap, seed : int
        Bootstrap replicates over cells for the errors, and their seed.
    duplicates, drop_nan :
        Repairs of bad track tables (:func:`~activetissue.io.tracks.read_tracks`).
    g_r_max : str or float, optional
        Largest distance of g(r) (simulations; default 4 R).

    Returns
    -------
    dict
        The summary, as written to ``summary.json``.
    """
    p = Path(path)
    out = Path(out_dir)
    fmts = _parse_formats(formats)
    suffix = p.suffix.lower()
    notes: list[str] = []
    inputs: dict[str, Any] = {"path": str(p), "format": suffix.lstrip(".")}
    sim_params: dict[str, Any] | None = None
    traj = None
    if suffix == ".gsd":
        from activetissue.io.tracks import tracks_from_trajectory
        from activetissue.io.trajectory import read_trajectory

        traj = read_trajectory(p)
        tracks = tracks_from_trajectory(traj, source=str(p))
        sim_params = traj.parameters
        inputs["kind"] = "simulation"
        if frame_interval is not None:
            given = to_unit(frame_interval, "tau", what="frame_interval")
            if abs(given - tracks.frame_interval) > 1e-6 * tracks.frame_interval:
                raise UserError(
                    f"{p}: frame_interval={frame_interval!r} disagrees with the file "
                    f"({tracks.frame_interval:g} tau)"
                )
        if length_unit is not None and normalize_unit(length_unit) != "R":
            raise UserError(f"{p}: a simulation trajectory is in units of R, not {length_unit!r}")
        r_cell = 1.0 if radius is None else to_unit(radius, "R", what="radius")
    elif suffix in TRACK_SUFFIXES:
        tracks = read_tracks(
            p,
            frame_interval=frame_interval,
            length_unit=length_unit,
            min_track_length=1,  # applied below, after skipping
            duplicates=duplicates,
            drop_nan=drop_nan,
        )
        inputs["kind"] = "experiment"
        r_cell = None
        if radius is not None:
            q = parse_quantity(radius, tracks.length_unit, kind="length", what="radius")
            r_cell = to_unit(q, tracks.length_unit, what="radius")
    else:
        raise UserError(f"{p}: unknown file type {suffix!r} (expected .gsd, .csv, .parquet, .xml)")
    T, L = tracks.time_unit, tracks.length_unit
    if skip is None:
        skip = SIMULATION_TRANSIENT if traj is not None else 0.0
    skip_value = to_unit(skip, T, what="skip")
    min_lag_value = 0.0 if min_lag is None else to_unit(min_lag, T, what="min_lag")
    min_len = int(min_track_length)
    tracks = tracks.skip(skip_value).drop_short(min_len)
    if tracks.n_frames < 3:
        raise UserError(
            f"{p}: only {tracks.n_frames} frames left after skipping {skip_value:g} {T}"
        )
    inputs.update(
        frame_interval=quantity_dict(tracks.frame_interval, None, T),
        time_unit=T,
        length_unit=L,
        radius=None if r_cell is None else quantity_dict(r_cell, None, L),
        skip=quantity_dict(skip_value, None, T),
        min_track_length=min_len,
        min_lag=quantity_dict(min_lag_value, None, T),
        max_lag_frames=None if max_lag is None else int(max_lag),
        remove_drift=bool(remove_drift),
        remove_rotation=bool(remove_rotation),
        n_bootstrap=int(n_bootstrap),
        seed=int(seed),
        window_ranks=list(PAPER_WINDOW),
        fit_ranks=list(FIT_WINDOW),
    )
    result = analyze_tracks(
        tracks,
        radius=r_cell,
        min_lag=min_lag_value,
        max_lag=None if max_lag is None else int(max_lag),
        remove_drift=remove_drift,
        remove_rotation=remove_rotation,
        n_bootstrap=int(n_bootstrap),
        seed=int(seed),
    )
    summary: dict[str, Any] = {"input": inputs}
    if sim_params is not None:
        summary["reading"] = sim_params.get("reading")
        summary["preset"] = sim_params.get("preset")
        summary["simulation_parameters"] = sim_params
    summary.update(result.summary)
    if traj is not None:
        r_max = G_R_MAX if g_r_max is None else to_unit(g_r_max, "R", what="g_r_max")
        n_an = tracks.n_frames
        picks = np.unique(
            np.linspace(traj.n_frames - n_an, traj.n_frames - 1, min(10, n_an)).astype(int)
        )
        struct, gofr, s_notes = structure_summary(
            traj.positions[-1], traj.radii, [traj.positions[k] for k in picks], r_max
        )
        summary.update(struct)
        notes.extend(s_notes)
        D = summary["D"]["value"]
        # An unresolved D is an MSD plateau or no growth at all: caged for the whole run.
        summary["arrested"] = bool(D is None or D < JAMMING_D)
        summary["arrested_criterion"] = f"D < {JAMMING_D:g} R^2/tau (paper)"
        result.gofr = gofr
        if gofr is not None:
            result.figures["gofr"] = plot_pair_correlation(
                gofr["r"].to_numpy(), gofr["g"].to_numpy(), length_unit="R"
            )
    else:
        summary["phi"] = None
        notes.append("phi not computed: tracks of a subset of cells do not give the packing")
        if r_cell is None:
            notes.append("radius not given: tau_star and cage-breaking events not computed")
    summary["notes"] = [*tracks.notes, *notes]
    try:
        from activetissue import __version__
    except ImportError:  # pragma: no cover
        __version__ = "unknown"
    summary["activetissue_version"] = __version__
    outputs: dict[str, Any] = {
        "msd.csv": {
            "lag": T,
            "msd": f"{L}^2",
            "alpha": "1",
            "alpha2": "1",
            "n_pairs": "1",
            "msd4": f"{L}^4",
            "lag_frames": "frames",
        }
    }
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "msd.csv", lambda fh: result.msd.to_csv(fh, index=False))
    if result.events is not None:
        atomic_write(out / "events.csv", lambda fh: result.events.to_csv(fh, index=False))
        outputs["events.csv"] = {"start_time": T, "end_time": T, "jump_length": L}
    if result.gofr is not None:
        atomic_write(out / "gofr.csv", lambda fh: result.gofr.to_csv(fh, index=False))
        outputs["gofr.csv"] = {"r": "R", "g": "1", "counts": "1"}
    for stem, fig in result.figures.items():
        outputs[stem] = [path.name for path in save_figure(fig, out, stem, fmts)]
    summary["outputs"] = outputs
    summary = json_clean(summary)
    atomic_write(out / "summary.json", lambda fh: json.dump(summary, fh, indent=2))
    return summary


def format_quantity(q: dict[str, Any] | None, digits: int = 3) -> str:
    """One summary quantity as text: value ± error unit, or "not resolved (bound: reason)"."""
    if q and q.get("resolved") is False:
        unit = q.get("unit")
        unit = f" {unit}" if unit and unit != "1" else ""
        if q.get("upper_bound") is not None:
            return f"not resolved (< {q['upper_bound']:.2g}{unit}: {q['reason']})"
        if q.get("lower_bound") is not None:
            return f"not resolved (> {q['lower_bound']:.3g}{unit}: {q['reason']})"
        return f"not resolved ({q['reason']})"
    if not q or q.get("value") is None:
        return "n/a"
    text = f"{q['value']:.{digits}g}"
    if q.get("error") is not None:
        text += f" ± {q['error']:.2g}"
    unit = q.get("unit")
    return text + (f" {unit}" if unit and unit != "1" else "")


def format_summary(summary: dict[str, Any]) -> str:
    """A few human-readable lines: D, α, t_c, τ*, φ with units and errors."""
    inp = summary.get("input", {})
    lines = [
        f"{inp.get('path', '')}: {summary.get('n_tracks')} tracks, {summary.get('n_frames')} "
        f"frames (dropped {summary.get('n_tracks_dropped', 0)} tracks)",
        f"D     = {format_quantity(summary.get('D'))}   "
        f"(linear fit: {format_quantity(summary.get('D_fit'))})",
        f"alpha = {format_quantity(summary.get('alpha'))}",
        f"t_c   = {format_quantity(summary.get('t_c'))}",
        f"tau*  = {format_quantity(summary.get('tau_star'))}",
        f"phi   = {format_quantity(summary.get('phi'))}",
    ]
    if "arrested" in summary:
        lines.append(f"arrested (D < 1e-4 R^2/tau): {'yes' if summary['arrested'] else 'no'}")
    return "\n".join(lines)
