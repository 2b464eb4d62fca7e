"""Glassy dynamics of a set of tracks: MSD, α(t), D, α₂, t_c, τ* — one implementation.

:class:`GlassyDynamics` is a compute object in the style of freud: configure it, call
:meth:`~GlassyDynamics.compute` on :class:`~activetissue.io.tracks.Tracks` (simulated or
experimental), then read its results. The command line's ``analyze``, the sweeps' observables
and the calibration all use it, so each observable is computed in one place.

    gd = GlassyDynamics(radius=1.0).compute(tracks)
    gd.D, gd.t_c, gd.tau_star       # floats in the tracks' units
    gd.summary["D"]                 # {"value", "error", "unit", "resolved", ...}
    gd.plot()                       # MSD and α₂ side by side

Nothing here draws or writes; :meth:`GlassyDynamics.plot` hands the result to
:mod:`activetissue.plots.dynamics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from activetissue import paper
from activetissue.analysis.caging import cage_breaking_events
from activetissue.analysis.dynamics import (
    DiffusionEstimate,
    DiffusiveWindow,
    Resolution,
    bootstrap_over_cells,
    crossover_time,
    estimate_diffusion,
    gyration_squared,
    local_slope,
    paper_estimate,
    resolution,
    tau_star,
    window_estimates,
)
from activetissue.analysis.glassy_options import GlassyOptions
from activetissue.analysis.msd import MSDResult, mean_squared_displacement
from activetissue.analysis.structure import (
    asphericity,
    hull_depth,
    packing_fraction,
    pair_correlation,
    voronoi_volumes,
)
from activetissue.io.tracks import Tracks
from activetissue.units import diffusion_unit, quantity_dict

SIMULATION_TRANSIENT = float(paper.paper_values()["simulation"]["setup"]["transient"])
"""τ discarded at the start of a simulated trajectory by default (the paper's transient)."""
JAMMING_D = float(paper.paper_values()["simulation"]["constraints"]["jamming_D"])
"""The paper's glassy criterion: D below this (R²/τ) is an arrested tissue."""
TRACK_SUFFIXES = (".csv", ".parquet", ".xml")
G_R_MAX = 4.0
"""Default largest distance of g(r), in cell radii."""
AGING_TOLERANCE = 0.2
"""A second-half MSD more than this fraction away from the first half's is flagged as ageing."""


def _std(values: np.ndarray) -> float:
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    return float(np.std(v, ddof=1)) if len(v) >= 2 else float("nan")


def not_resolved(field: dict[str, Any], ok: bool, reason: str, **bound: float) -> dict[str, Any]:
    """A summary quantity, or "not resolved" with its reason and a bound instead of a value."""
    if ok:
        return {**field, "resolved": True}
    out = {**field, "value": None, "error": None, "resolved": False, "reason": reason}
    for name, value in bound.items():
        out[name] = value if np.isfinite(value) else None
    return out


def _alpha_text(est: DiffusionEstimate) -> str:
    if est.estimator == "paper":
        return "mean of d log MSD/d log t, same window"
    return "least-squares slope of log MSD against log t, same window"


def _estimate_field(
    est: DiffusionEstimate, value: float, error: float, unit: str, text: str, *, bound: bool = True
) -> dict[str, Any]:
    """One estimate as a summary quantity, or "not resolved" with the reason (and bound)."""
    extra = {"upper_bound": est.upper_bound} if bound else {}
    return not_resolved(
        quantity_dict(value, error, unit, estimator=text), est.resolved, est.reason, **extra
    )


def _window_field(
    est: DiffusionEstimate, unit: str, rule: DiffusiveWindow | None
) -> dict[str, Any]:
    """The lags an estimate read (in ``unit``), and the rule that chose them."""
    idx = np.flatnonzero(est.window)
    out: dict[str, Any] = {
        "estimator": est.estimator,
        "lag_min": est.lag_min if len(idx) else None,
        "lag_max": est.lag_max if len(idx) else None,
        "n_lags": len(idx),
        "contiguous": bool(len(idx) > 0 and np.ptp(idx) + 1 == len(idx)),
        "unit": unit,
    }
    if rule is not None:
        out["rule"] = rule.to_dict()
    return out


class GlassyDynamics:
    """MSD, α(t), D and α, α₂(t), t_c and τ* of a set of tracks.

    D and α come from the diffusive window by default (lags beyond 3 t_c where the MSD has
    reached one cell radius squared, up to a third of the longest lag:
    :func:`~activetissue.analysis.dynamics.diffusive_estimate`), or from the paper's rank
    window (``estimator="paper"``); the paper's values are always computed too, as
    ``D_paper`` and ``alpha_paper``, for comparison.

    Parameters
    ----------
    options : GlassyOptions, optional
        How to measure (:class:`~activetissue.analysis.glassy_options.GlassyOptions`, each
        field with its one default): ``radius`` (cell radius in the tracks' length unit, 1
        for simulations; for τ* and the diffusive window's MSD bound), ``min_lag``,
        ``max_lag``, ``remove_drift``, ``remove_rotation`` (pair forces are not central, so
        droplets rotate slowly: remove it for simulations), ``n_bootstrap`` (replicates over
        cells for the errors; 0: none, fastest), ``seed``, ``estimator``, ``window_ranks``,
        ``known_t_c``, ``fft_workers``.
    diffusive_window : DiffusiveWindow, optional
        The diffusive estimator's window rule (default :class:`DiffusiveWindow()`).
    **fields
        Fields of ``options`` by name (``radius=1.0, n_bootstrap=0``), replacing its values.

    Attributes
    ----------
    msd_result : MSDResult
        Lags (time unit), MSD (length unit²), fourth moment and α₂. This and the
        attributes below are set by :meth:`compute`.
    window : DiffusionEstimate
        The chosen estimator's reading (D in length²/time, α, its lags, whether resolved).
    paper : DiffusionEstimate
        The paper's window estimate, whichever estimator is chosen.
    D : float
        Diffusion constant of the chosen estimator, in length²/time.
    alpha : float
        Log–log slope of the MSD over the chosen window (dimensionless).
    D_paper : float
        D from the paper's window, in length²/time.
    alpha_paper : float
        α from the paper's window (dimensionless).
    t_c : float
        Crossover time: the lag of the maximum of α₂, in the time unit.
    tau_star : float
        τ* = D t_c / R² (dimensionless; NaN without ``radius``).
    alpha2_max : float
        Maximum of α₂ (dimensionless).
    stationarity : dict
        ``lag`` (time unit), ``ratio`` of the MSD at that lag from the second half of the
        run's time origins to that from the first, and a ``note`` where they differ by
        more than :data:`AGING_TOLERANCE` (the dynamics changes during the run).
    gyration_radius : float
        The tracked cells' radius of gyration about their centroid, mean over frames
        (length unit): the aggregate's size, for the diffusive window's confinement bound.
    resolved : Resolution
        Whether D and t_c are results or artefacts (too short a run, a plateau, α₂ still
        rising).
    errors : dict
        Bootstrap standard errors of alpha, D, t_c, tau_star, alpha_paper, D_paper (NaN
        without bootstrap).
    """

    def __init__(
        self,
        options: GlassyOptions | None = None,
        *,
        diffusive_window: DiffusiveWindow | None = None,
        **fields: Any,
    ) -> None:
        self.options = GlassyOptions.from_keywords(fields, options, caller="GlassyDynamics")
        self.diffusive_window = diffusive_window or DiffusiveWindow()
        self._tracks: Tracks | None = None

    def __getattr__(self, name: str) -> Any:
        # the options' fields read as attributes (gd.radius, gd.n_bootstrap)
        options = self.__dict__.get("options")
        if options is not None and name in GlassyOptions.field_names():
            return getattr(options, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    # -- computing ----------------------------------------------------------------------
    def compute(self, tracks: Tracks) -> GlassyDynamics:
        """Compute everything for ``tracks``; returns ``self`` (results as attributes)."""
        radius, min_lag = self.radius, self.min_lag
        res = mean_squared_displacement(
            tracks.positions,
            tracks.frame_interval,
            max_lag=self.max_lag,
            remove_drift=self.remove_drift,
            remove_rotation=self.remove_rotation,
            per_track=self.n_bootstrap > 0,
            workers=self.fft_workers,
        )
        dim = res.dim
        alpha2 = res.alpha2
        t_c = crossover_time(res.lag, alpha2, min_lag)
        paper = paper_estimate(res.lag, res.msd, t_c, dim, ranks=self.window_ranks)
        rg2 = gyration_squared(tracks.positions)
        a2_ok = np.isfinite(alpha2) & (res.lag >= min_lag) & (res.lag > 0)
        a2_max = float(np.max(alpha2[a2_ok])) if a2_ok.any() else math.nan
        t_c_check = resolution(
            res.lag, res.msd, window_estimates(res.lag, res.msd, dim, self.window_ranks), t_c, dim
        )
        known = self.known_t_c is not None
        est = estimate_diffusion(
            res.lag,
            res.msd,
            self.known_t_c if known else t_c,
            dim,
            estimator=self.estimator,
            radius=radius,
            window=self.diffusive_window,
            ranks=self.window_ranks,
            t_c_resolved=known or t_c_check.t_c,
            gyration2=rg2,
            alpha2=None if known else np.where(res.lag >= min_lag, alpha2, np.nan),
        )
        keys = ("alpha", "D", "t_c", "tau_star", "alpha_paper", "D_paper")
        err = dict.fromkeys(keys, float("nan"))
        if self.n_bootstrap > 0 and res.per_track is not None and tracks.n_tracks >= 2:
            reps = bootstrap_over_cells(
                res.lag,
                res.per_track.n_pairs,
                res.per_track.sum2,
                res.per_track.sum4,
                dim,
                self.options,
                window=self.diffusive_window,
                gyration2=rg2,
            )
            err = {k: _std(v) for k, v in reps.items()}
        self._tracks = tracks
        self.msd_result: MSDResult = res
        self.gyration_radius = float(np.sqrt(rg2))
        self.local_slope = local_slope(res.lag, res.msd)
        self.window: DiffusionEstimate = est
        self.paper: DiffusionEstimate = paper
        self.D = float(est.D)
        self.alpha = float(est.alpha)
        self.D_paper = float(paper.D)
        self.alpha_paper = float(paper.alpha)
        self.t_c = float(t_c)
        self.alpha2_max = a2_max
        t_c_used = self.known_t_c if known else t_c
        self.tau_star = float(tau_star(est.D, t_c_used, radius)) if radius else math.nan
        self.resolved: Resolution = Resolution(
            D=est.resolved,
            t_c=known or t_c_check.t_c,
            D_reason=est.reason,
            t_c_reason=t_c_check.t_c_reason,
            D_upper_bound=est.upper_bound,
            t_c_lower_bound=t_c_check.t_c_lower_bound,
        )
        self.errors = err
        self.stationarity = self._stationarity(tracks)
        return self

    def _stationarity(self, tracks: Tracks) -> dict[str, Any]:
        """The MSD at one lag over the first and the second half of the run's time origins.

        The lag is the diffusive window's end (a third of the run when there is no window).
        A ratio away from 1 says the dynamics changes during the run — a droplet that still
        ages after its preparation, or a tissue that slows down — and then the MSD at the
        longest lags, whose time origins all lie at the run's start, grows faster than
        diffusion: the paper's window reads that.
        """
        res = self.msd_result
        n = tracks.positions.shape[1]
        half = n // 2
        lag = self.window.lag_max if np.isfinite(self.window.lag_max) else res.lag[-1] / 3
        k = int(round(lag / tracks.frame_interval)) if tracks.frame_interval > 0 else 0
        if half < 3 or not 0 < k < half:
            return {"lag": None, "ratio": None, "note": "run too short to compare its halves"}
        parts = []
        for positions in (tracks.positions[:, : half + k], tracks.positions[:, half:]):
            part = mean_squared_displacement(
                positions,
                tracks.frame_interval,
                max_lag=k,
                remove_drift=self.remove_drift,
                remove_rotation=self.remove_rotation,
                workers=self.fft_workers,
            )
            parts.append(float(part.msd[k]))
        ratio = parts[1] / parts[0] if parts[0] > 0 else math.nan
        note = ""
        if np.isfinite(ratio) and abs(ratio - 1) > AGING_TOLERANCE:
            note = (
                f"the MSD at lag {res.lag[k]:.4g} is {ratio:.2f}x as large from the second "
                "half's time origins as from the first: the dynamics changes during the run "
                "(ageing); a longer transient would help"
            )
        return {
            "lag": float(res.lag[k]),
            "ratio": ratio,
            "first": parts[0],
            "second": parts[1],
            "note": note,
        }

    def _need(self) -> Tracks:
        if self._tracks is None:
            raise RuntimeError("GlassyDynamics: call compute(tracks) first")
        return self._tracks

    # -- results ------------------------------------------------------------------------
    @property
    def summary(self) -> dict[str, Any]:
        """D, α, t_c, α₂ max, τ* with errors, units and the estimator; "not resolved" where so.

        ``D``, ``alpha`` and ``window`` are the chosen estimator's; ``D_paper``,
        ``alpha_paper`` and ``window_paper`` the paper's rank window, for comparison.
        """
        tracks = self._need()
        T, L = tracks.time_unit, tracks.length_unit
        dim, resolved, err = self.msd_result.dim, self.resolved, self.errors
        du = diffusion_unit(L, T)
        est, paper = self.window, self.paper
        return {
            "dim": dim,
            "n_tracks": tracks.n_tracks,
            "n_tracks_dropped": tracks.n_dropped,
            "n_frames": tracks.n_frames,
            "n_detections": int(tracks.present.sum()),
            "duration": quantity_dict(tracks.times[-1] - tracks.times[0], None, T),
            "estimator": est.estimator,
            "D": _estimate_field(est, est.D, err["D"], du, est.description),
            "alpha": _estimate_field(
                est, est.alpha, err["alpha"], "1", _alpha_text(est), bound=False
            ),
            "window": _window_field(
                est, T, self.diffusive_window if est.estimator == "diffusive" else None
            ),
            "D_paper": _estimate_field(paper, paper.D, err["D_paper"], du, paper.description),
            "alpha_paper": _estimate_field(
                paper, paper.alpha, err["alpha_paper"], "1", _alpha_text(paper), bound=False
            ),
            "window_paper": _window_field(paper, T, None),
            "t_c": not_resolved(
                quantity_dict(self.t_c, err["t_c"], T, estimator="lag of the maximum of alpha2"),
                resolved.t_c,
                resolved.t_c_reason,
                lower_bound=resolved.t_c_lower_bound,
            ),
            "alpha2_max": quantity_dict(self.alpha2_max, None, "1"),
            "stationarity": {**self.stationarity, "unit": T},
            "tau_star": not_resolved(
                quantity_dict(
                    self.tau_star,
                    err["tau_star"] if self.radius else None,
                    "1",
                    estimator=f"D t_c / R^2 with the {est.estimator} D",
                ),
                resolved.tau_star,
                resolved.D_reason or resolved.t_c_reason,
            ),
            "errors": f"bootstrap over cells, {self.n_bootstrap} replicates, seed {self.seed}"
            if self.n_bootstrap > 0
            else "none (n_bootstrap = 0)",
        }

    def to_frame(self) -> pd.DataFrame:
        """The curves: lag, msd, alpha (local slope), alpha2, n_pairs, msd4, lag_frames."""
        self._need()
        res = self.msd_result
        return pd.DataFrame(
            {
                "lag": res.lag,
                "msd": res.msd,
                "alpha": self.local_slope,
                "alpha2": res.alpha2,
                "n_pairs": res.n_pairs,
                "msd4": res.msd4,
                "lag_frames": res.lag_frames,
            }
        )

    def to_dict(self) -> dict[str, Any]:
        """:attr:`summary` (JSON-ready)."""
        return self.summary

    # -- display ------------------------------------------------------------------------
    def plot(self, ax: Any = None, *, which: str = "both") -> Any:
        """Draw the MSD with its window and α₂ with t_c.

        Parameters
        ----------
        ax : matplotlib Axes or a pair of them, optional
            Where to draw: one Axes for ``which="msd"`` or ``"alpha2"``, two for ``"both"``;
            default new axes on a new figure.
        which : {"both", "msd", "alpha2"}

        Returns
        -------
        The Axes drawn into (a tuple of two for ``"both"``).
        """
        from activetissue.plots.dynamics import plot_glassy_dynamics

        fig = plot_glassy_dynamics(self, ax=ax, which=which)
        if ax is not None:
            return ax if which != "both" else tuple(ax)
        # freud's way: the Axes drawn into (the figure's, in the order drawn)
        return tuple(fig.axes) if which == "both" else fig.axes[0]

    def _repr_markdown_(self) -> str:
        if self._tracks is None:
            return "GlassyDynamics (not computed)"
        return "\n".join(
            ["| quantity | value |", "|---|---|"]
            + [
                f"| {name} | {format_quantity(self.summary.get(name))} |"
                for name in (
                    "D",
                    "alpha",
                    "D_paper",
                    "alpha_paper",
                    "t_c",
                    "alpha2_max",
                    "tau_star",
                )
            ]
        )

    def __repr__(self) -> str:
        if self._tracks is None:
            return "GlassyDynamics(not computed)"
        s = self.summary
        return (
            f"GlassyDynamics(D={format_quantity(s['D'])}, alpha={format_quantity(s['alpha'])}, "
            f"t_c={format_quantity(s['t_c'])}, tau_star={format_quantity(s['tau_star'])})"
        )


@dataclass
class AnalysisResult:
    """What :func:`analyze_tracks` computes: the summary and its tables (nothing written)."""

    summary: dict[str, Any]
    msd: pd.DataFrame
    events: pd.DataFrame | None = None
    gofr: pd.DataFrame | None = None
    dynamics: GlassyDynamics | None = None


def analyze_tracks(
    tracks: Tracks,
    options: GlassyOptions | None = None,
    *,
    diffusive_window: DiffusiveWindow | None = None,
    **fields: Any,
) -> AnalysisResult:
    """Dynamics of a set of tracks (:class:`GlassyDynamics`) and cage-breaking events.

    ``options`` and ``fields`` are those of :class:`GlassyDynamics`
    (:class:`~activetissue.analysis.glassy_options.GlassyOptions`); the cage-breaking
    criterion (cage 0.5 R, jump 1 R) needs ``radius``.
    """
    opts = GlassyOptions.from_keywords(fields, options, caller="analyze_tracks")
    gd = GlassyDynamics(opts, diffusive_window=diffusive_window).compute(tracks)
    radius = opts.radius
    L, T = tracks.length_unit, tracks.time_unit
    summary = gd.summary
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
    return AnalysisResult(summary=summary, msd=gd.to_frame(), events=events, dynamics=gd)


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


def _sci(x: float) -> str:
    """1e-4 rather than 0.0001 or 1e-04."""
    mantissa, exponent = f"{x:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def arrested_verdict(D: dict[str, Any] | None) -> tuple[bool | None, str]:
    """The paper's glassy criterion D < :data:`JAMMING_D` (R²/τ) applied to a summary's D.

    Parameters
    ----------
    D : dict or None
        The summary's ``D`` (:attr:`GlassyDynamics.summary`), in R²/τ.

    Returns
    -------
    (bool or None, str)
        True (arrested) or False when D is resolved; None ("not decided") when it is not,
        with the reason: an unresolved D is no measurement, whatever its bound.
    """
    if not D or D.get("resolved") is False or D.get("value") is None:
        reason = (D or {}).get("reason") or "no D"
        bound = (D or {}).get("upper_bound")
        text = f"D not resolved ({reason}"
        if bound is not None:
            text += f"; D < {bound:.2g} R^2/tau from the longest lag"
        return None, text + ")"
    return bool(D["value"] < JAMMING_D), ""


def _window_text(window: dict[str, Any] | None) -> str:
    """ "   (diffusive, lags 900-2000 τ)" for a summary's window; empty without one."""
    if not window or window.get("lag_min") is None:
        return f"   ({window['estimator']} estimator)" if window else ""
    unit = window.get("unit") or ""
    return (
        f"   ({window['estimator']}, lags {window['lag_min']:.4g}-{window['lag_max']:.4g}"
        f"{' ' + unit if unit else ''})"
    )


def format_summary(summary: dict[str, Any]) -> str:
    """A few human-readable lines: D, α, t_c, τ*, φ with units and errors."""
    inp = summary.get("input", {})
    lines = [
        f"{inp.get('path', '')}: {summary.get('n_tracks')} tracks, {summary.get('n_frames')} "
        f"frames (dropped {summary.get('n_tracks_dropped', 0)} tracks)",
        f"D     = {format_quantity(summary.get('D'))}{_window_text(summary.get('window'))}",
        f"alpha = {format_quantity(summary.get('alpha'))}",
        f"        (the paper's 80-90 % window: D = {format_quantity(summary.get('D_paper'))}, "
        f"alpha = {format_quantity(summary.get('alpha_paper'))})",
        f"t_c   = {format_quantity(summary.get('t_c'))}",
        f"tau*  = {format_quantity(summary.get('tau_star'))}",
        f"phi   = {format_quantity(summary.get('phi'))}",
    ]
    if inp.get("units_assumed"):
        assumed = ", ".join(inp["units_assumed"])
        lines.insert(1, f"units assumed (not in the file, none given): {assumed}")
    note = (summary.get("stationarity") or {}).get("note")
    if note:
        lines.append(f"note: {note}")
    if "arrested" in summary:
        verdict = summary["arrested"]
        text = "not decided" if verdict is None else "yes" if verdict else "no"
        if verdict is None and summary.get("arrested_reason"):
            text += f": {summary['arrested_reason']}"
        lines.append(f"arrested (D < {_sci(JAMMING_D)} R^2/tau): {text}")
    return "\n".join(lines)
