"""Analyse a trajectory or track file: read, compute, draw and write (``activetissue analyze``).

The computing is :mod:`activetissue.analysis.glassy`; this module reads the input, makes the
figures (:mod:`activetissue.plots.dynamics`) and writes ``summary.json``, ``msd.csv``,
``events.csv``, ``gofr.csv`` and the figures, each atomically (and removes those of an
earlier analysis in the folder that this one does not write). The settings are an
:class:`~activetissue.pipelines.analysis_options.AnalysisOptions`, recorded in the summary.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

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
from activetissue.analysis.glassy_options import PAPER_WINDOW
from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_write, json_clean
from activetissue.io.tracks import Tracks, read_tracks
from activetissue.pipelines.analysis_options import AnalysisOptions
from activetissue.plots import (
    FORMATS,
    plot_alpha2,
    plot_msd,
    plot_pair_correlation,
    pretty_unit,
    save_figure,
)
from activetissue.units import normalize_unit, parse_quantity, quantity_dict, to_unit

if TYPE_CHECKING:
    from activetissue.io.trajectory import Trajectory


FIGURES = ("msd", "alpha2", "gofr")
"""The stems of an analysis's figures (``msd.png``, …)."""
OPTIONAL_OUTPUTS = (
    "events.csv",
    "gofr.csv",
    *(f"{stem}.{fmt}" for stem in FIGURES for fmt in FORMATS),
)
"""What an analysis may write besides summary.json and msd.csv: what it did not write this
time is removed from its folder."""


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


@dataclasses.dataclass
class _Source:
    """What the input file gives: its tracks and, for a simulation, its trajectory."""

    path: Path
    tracks: Tracks
    inputs: dict[str, Any]  # the summary's "input" record
    notes: list[str]
    radius: float | None  # R in the tracks' length unit; None: not given (tracks)
    trajectory: Trajectory | None = None
    min_lag: float = 0.0  # smallest lag for t_c, in the tracks' time unit


def analyze_path(
    path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    options: AnalysisOptions | None = None,
    **keywords: Any,
) -> dict[str, Any]:
    """Analyse a trajectory or track file and write summary, tables and figures.

    Parameters
    ----------
    path : path-like
        ``.gsd`` simulation trajectory, or ``.csv`` / ``.parquet`` / ``.xml`` track table
        (:func:`activetissue.io.tracks.read_tracks`).
    out_dir : path-like
        Output folder (created if needed).
    options : AnalysisOptions, optional
        How the file is read and analysed (units, skip, lags, bootstrap, figure formats);
        None: the defaults.
    **keywords
        Fields of :class:`~activetissue.pipelines.analysis_options.AnalysisOptions`
        replacing those of ``options``, e.g. ``frame_interval="2min"``,
        ``length_unit="um"``, ``radius="8um"`` (a bare number is in the positions' unit),
        ``skip="4min"`` (τ for simulations, the tracks' time unit otherwise),
        ``min_lag="6min"``, ``n_bootstrap=50``, ``formats="png,svg"``,
        ``assume_pixels=True``.

    Returns
    -------
    dict
        The summary, as written to ``summary.json``; ``summary["options"]`` records the
        options (``AnalysisOptions.from_dict(summary["options"])`` reads them back).

    Raises
    ------
    UnitsNotGiven
        A track table whose file carries no units, given none, without ``assume_pixels``
        (a :class:`~activetissue.errors.UserError`).
    UserError
        An option out of range, naming it, or an unreadable file.
    TypeError
        A keyword that is no field of the options.
    """
    opts = AnalysisOptions.from_keywords(keywords, options, caller="analyze_path")
    source = _read_source(Path(path), opts)
    result, summary, figures = _measure(source, opts)
    return _write_outputs(Path(out_dir), result, summary, figures, opts.formats)


def _read_source(p: Path, opts: AnalysisOptions) -> _Source:
    """Read the file, check the units given against it, and skip the start of the tracks."""
    suffix = p.suffix.lower()
    inputs: dict[str, Any] = {"path": str(p), "format": suffix.lstrip(".")}
    if suffix == ".gsd":
        source = _simulation_source(p, opts, inputs)
    elif suffix in TRACK_SUFFIXES:
        source = _table_source(p, opts, inputs)
    else:
        raise UserError(f"{p}: unknown file type {suffix!r} (expected .gsd, .csv, .parquet, .xml)")
    tracks = source.tracks
    T, L = tracks.time_unit, tracks.length_unit
    skip = opts.skip
    if skip is None:
        skip = SIMULATION_TRANSIENT if source.trajectory is not None else 0.0
    skip_value = to_unit(skip, T, what="skip")
    min_lag_value = 0.0 if opts.min_lag is None else to_unit(opts.min_lag, T, what="min_lag")
    tracks = tracks.skip(skip_value).drop_short(opts.min_track_length)
    if tracks.n_frames < 3:
        raise UserError(
            f"{p}: only {tracks.n_frames} frames left after skipping {skip_value:g} {T}"
        )
    r_cell = source.radius
    inputs.update(
        frame_interval=quantity_dict(tracks.frame_interval, None, T),
        time_unit=T,
        length_unit=L,
        radius=None if r_cell is None else quantity_dict(r_cell, None, L),
        skip=quantity_dict(skip_value, None, T),
        min_track_length=opts.min_track_length,
        min_lag=quantity_dict(min_lag_value, None, T),
        max_lag_frames=opts.max_lag,
        remove_drift=opts.remove_drift,
        remove_rotation=opts.remove_rotation,
        n_bootstrap=opts.n_bootstrap,
        seed=opts.seed,
        estimator=opts.estimator,
        diffusive_window=opts.diffusive_window().to_dict(),
        window_ranks=list(PAPER_WINDOW),
    )
    return dataclasses.replace(source, tracks=tracks, min_lag=min_lag_value)


def _simulation_source(p: Path, opts: AnalysisOptions, inputs: dict[str, Any]) -> _Source:
    """A GSD trajectory: units R and τ, its own frame interval."""
    from activetissue.io.trajectory import read_trajectory

    traj = read_trajectory(p)
    tracks = traj.to_tracks(source=str(p))
    inputs["kind"] = "simulation"
    if opts.frame_interval is not None:
        given = to_unit(opts.frame_interval, "tau", what="frame_interval")
        if abs(given - tracks.frame_interval) > 1e-6 * tracks.frame_interval:
            raise UserError(
                f"{p}: frame_interval={opts.frame_interval!r} disagrees with the file "
                f"({tracks.frame_interval:g} tau)"
            )
    if opts.length_unit is not None and normalize_unit(opts.length_unit) != "R":
        raise UserError(f"{p}: a simulation trajectory is in units of R, not {opts.length_unit!r}")
    r_cell = 1.0 if opts.radius is None else to_unit(opts.radius, "R", what="radius")
    return _Source(p, tracks, inputs, [], r_cell, traj)


def _table_source(p: Path, opts: AnalysisOptions, inputs: dict[str, Any]) -> _Source:
    """A track table: units from the file or the options, or refused (or assumed)."""
    tracks = read_tracks(
        p,
        frame_interval=opts.frame_interval,
        length_unit=opts.length_unit,
        min_track_length=1,  # applied after skipping
        duplicates=opts.duplicates,
        drop_nan=opts.drop_nan,
    )
    if tracks.units_assumed and not opts.assume_pixels:
        raise UnitsNotGiven(p, tracks.units_assumed)
    notes = []
    if tracks.units_assumed:
        inputs["units_assumed"] = [ASSUMED_UNITS[u] for u in tracks.units_assumed]
        notes.append(
            "units assumed, not read from the file (assume_pixels): "
            + ", ".join(inputs["units_assumed"])
        )
    inputs["kind"] = "experiment"
    r_cell = None
    if opts.radius is not None:
        q = parse_quantity(opts.radius, tracks.length_unit, kind="length", what="radius")
        r_cell = to_unit(q, tracks.length_unit, what="radius")
    return _Source(p, tracks, inputs, notes, r_cell)


def _measure(
    source: _Source, opts: AnalysisOptions
) -> tuple[AnalysisResult, dict[str, Any], dict[str, Any]]:
    """The dynamics (and, for a simulation, the structure): result, summary and figures."""
    tracks, traj = source.tracks, source.trajectory
    result = analyze_tracks(
        tracks,
        radius=source.radius,
        min_lag=source.min_lag,
        max_lag=opts.max_lag,
        remove_drift=opts.remove_drift,
        remove_rotation=opts.remove_rotation,
        n_bootstrap=opts.n_bootstrap,
        seed=opts.seed,
        estimator=opts.estimator,
        diffusive_window=opts.diffusive_window(),
    )
    figures = dynamics_figures(result, tracks.time_unit, tracks.length_unit)
    summary: dict[str, Any] = {"input": source.inputs, "options": opts.to_dict()}
    notes = list(source.notes)
    if traj is not None:
        sim_params = traj.parameters
        summary["reading"] = sim_params.get("reading")
        summary["preset"] = sim_params.get("preset")
        summary["simulation_parameters"] = sim_params
    summary.update(result.summary)
    if traj is not None:
        r_max = G_R_MAX if opts.g_r_max is None else opts.g_r_max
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
        if source.radius is None:
            notes.append("radius not given: tau_star and cage-breaking events not computed")
    summary["notes"] = [*tracks.notes, *notes]
    try:
        from activetissue import __version__
    except ImportError:  # pragma: no cover
        __version__ = "unknown"
    summary["activetissue_version"] = __version__
    return result, summary, figures


def _write_outputs(
    out: Path,
    result: AnalysisResult,
    summary: dict[str, Any],
    figures: dict[str, Any],
    formats: tuple[str, ...],
) -> dict[str, Any]:
    """Write the tables, the figures and ``summary.json`` (each atomically); the summary."""
    T, L = summary["input"]["time_unit"], summary["input"]["length_unit"]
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
    written = {"msd.csv", *outputs}
    for stem, fig in figures.items():
        outputs[stem] = [path.name for path in save_figure(fig, out, stem, formats)]
        written.update(outputs[stem])
    summary["outputs"] = outputs
    summary = json_clean(summary)
    atomic_write(out / "summary.json", lambda fh: json.dump(summary, fh, indent=2))
    # An earlier analysis's tables and figures that this one did not write (no events, a
    # figure in another format) would read as this one's.
    for name in OPTIONAL_OUTPUTS:
        if name not in written:
            (out / name).unlink(missing_ok=True)
    return summary
