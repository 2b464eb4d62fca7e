"""Analyse a trajectory or track file: read, compute, draw and write (``activetissue analyze``).

The computing is :mod:`activetissue.analysis.glassy`; this module reads the input, makes the
figures (:mod:`activetissue.plots.dynamics`) and writes ``summary.json``, ``msd.csv``,
``events.csv``, ``gofr.csv`` and the figures, each atomically.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.analysis.dynamics import FIT_WINDOW, PAPER_WINDOW
from activetissue.analysis.glassy import (
    G_R_MAX,
    JAMMING_D,
    SIMULATION_TRANSIENT,
    TRACK_SUFFIXES,
    AnalysisResult,
    analyze_tracks,
    arrested_verdict,
    structure_summary,
)
from activetissue.assays.common import parse_formats
from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_write, json_clean
from activetissue.io.tracks import DEFAULT_MIN_TRACK_LENGTH, read_tracks
from activetissue.plots.dynamics import (
    plot_alpha2,
    plot_msd,
    plot_pair_correlation,
    pretty_unit,
    save_figure,
)
from activetissue.units import normalize_unit, parse_quantity, quantity_dict, to_unit


def dynamics_figures(result: AnalysisResult, tracks_time_unit: str, length_unit: str) -> dict:
    """The MSD and α₂ figures of an analysis, titled with D, α and τ* (or why not)."""
    gd = result.dynamics
    assert gd is not None
    T, L = tracks_time_unit, length_unit
    res, win, resolved = gd.msd_result, gd.window, gd.resolved
    pretty_d = f"{pretty_unit(L)}²/{pretty_unit(T)}"
    ts = gd.tau_star
    return {
        "msd": plot_msd(
            res.lag,
            res.msd,
            time_unit=T,
            length_unit=L,
            window=win.window,
            dim=res.dim,
            title=(
                f"D = {win.D:.3g} {pretty_d},  α = {win.alpha:.2f}"
                if resolved.D
                else f"D not resolved (< {resolved.D_upper_bound:.2g} {pretty_d}): "
                f"{resolved.D_reason}"
            ),
        ),
        "alpha2": plot_alpha2(
            res.lag,
            res.alpha2,
            time_unit=T,
            t_c=gd.t_c,
            min_lag=gd.min_lag,
            title=(
                f"τ* = D t_c / R² = {ts:.3g}"
                if np.isfinite(ts) and resolved.tau_star
                else (f"t_c not resolved: {resolved.t_c_reason}" if not resolved.t_c else None)
            ),
        ),
    }


_UNIT_OPTIONS = {
    # what is missing: (its name, the Python argument and example, the CLI option and example)
    "time": ("frame interval", "frame_interval='2min'", "--frame-interval 2min"),
    "length": ("length unit", "length_unit='um'", "--length-unit um"),
}


class UnitsNotGiven(UserError):
    """A track table whose frame interval or length unit neither the file nor the call gives.

    ``str()`` names the Python arguments; :meth:`cli_message` the command-line options.
    """

    def __init__(self, path: str | os.PathLike[str], missing: Iterable[str]) -> None:
        self.path = str(path)
        self.missing = tuple(missing)
        super().__init__(self._message(python=True))

    def _message(self, *, python: bool) -> str:
        names = " and no ".join(_UNIT_OPTIONS[m][0] for m in self.missing)
        options = " and ".join(_UNIT_OPTIONS[m][1 if python else 2] for m in self.missing)
        assume = "assume_pixels=True" if python else "--assume-pixels"
        units = " and ".join({"length": "px", "time": "frames"}[m] for m in self.missing)
        return f"{self.path}: the file gives no {names}; pass {options}, or {assume} to use {units}"

    def cli_message(self) -> str:
        """The message with the options of ``activetissue analyze``."""
        return self._message(python=False)


ASSUMED_UNITS = {"length": "positions in px", "time": "time in frames"}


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
    assume_pixels: bool = False,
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
    remove_rotation : bool
        Remove the rigid rotation (and the drift) of the droplet or explant before the MSD.
    remove_drift : bool
        Remove the centre-of-mass drift before the MSD.
    n_bootstrap : int
        Bootstrap replicates over cells for the errors (0: no errors).
    seed : int
        Seed of the bootstrap.
    duplicates : {"error", "first", "mean"}
        Two rows for the same track and frame in a track table: an error, or keep the first,
        or average (:func:`~activetissue.io.tracks.read_tracks`).
    drop_nan : bool
        Drop rows of a track table with a missing position instead of raising.
    g_r_max : str or float, optional
        Largest distance of g(r) (simulations; default 4 R).
    assume_pixels : bool
        A track table whose file carries no units (trackpy CSV/Parquet) needs
        ``frame_interval`` and ``length_unit``; without them it is refused
        (:class:`UnitsNotGiven`) unless this is True, in which case positions are taken as
        px and time is measured in frames, and ``summary["input"]["units_assumed"]`` says
        so.

    Returns
    -------
    dict
        The summary, as written to ``summary.json``.

    Raises
    ------
    UnitsNotGiven
        A track table without the units it needs (a :class:`~activetissue.errors.UserError`).
    """
    p = Path(path)
    out = Path(out_dir)
    fmts = parse_formats(formats)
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
        if tracks.units_assumed and not assume_pixels:
            raise UnitsNotGiven(p, tracks.units_assumed)
        if tracks.units_assumed:
            inputs["units_assumed"] = [ASSUMED_UNITS[u] for u in tracks.units_assumed]
            notes.append(
                "units assumed, not read from the file (assume_pixels): "
                + ", ".join(inputs["units_assumed"])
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
    figures = dynamics_figures(result, T, L)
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
        # An unresolved D decides nothing: "not decided" (None), with the reason.
        verdict, why = arrested_verdict(summary["D"])
        summary["arrested"] = verdict
        if verdict is None:
            summary["arrested_reason"] = why
        summary["arrested_criterion"] = f"D < {JAMMING_D:g} R^2/tau (paper)"
        result.gofr = gofr
        if gofr is not None:
            figures["gofr"] = plot_pair_correlation(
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
    for stem, fig in figures.items():
        outputs[stem] = [path.name for path in save_figure(fig, out, stem, fmts)]
    summary["outputs"] = outputs
    summary = json_clean(summary)
    atomic_write(out / "summary.json", lambda fh: json.dump(summary, fh, indent=2))
    return summary
