"""The reproduction report's figures, drawn from ``summary.json``'s stage results.

:func:`make_figures` draws what the stages that succeeded give (Fig. 2E–F, g(r), Fig. 3A–B,
Fig. 4F, Fig. 5F and the fusion snapshots) with the functions of
:mod:`activetissue.plots.report`, and writes them with :func:`activetissue.plots.save_figure`
(PNG, 90 dpi) into ``DIR/figures/*.png``; a figure that cannot be drawn is left out with a
warning. :data:`FIGURE_CAPTIONS` are the report's captions.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.paper import paper_values, value
from activetissue.plots import report as rp
from activetissue.plots.figures import save_figure

logger = logging.getLogger(__name__)

FIGURE_CAPTIONS = {
    "fig2ef_msd_alpha2": "Fig. 2E–F: MSD and non-Gaussian parameter at the preset "
    "(physical units), "
    "with the experiment's D (6Dt) and t_c.",
    "fig3ab_phase": "Fig. 3A–B: log10 D over the slices through the preset, the jamming line "
    "D = 1e-4 R²/τ, points with φ within 10 % of 1, the preset (star) and the paper's best fit.",
    "fig4f_force": "Fig. 4F: force on the upper plate, with the single and (if preferred) double "
    "exponential fits after the stop.",
    "fig5f_fusion": "Fig. 5F: aspect ratio of the fusing pair (3D hull and 2D projection) with the "
    "exp + const fits; centre distance, neck radius and cells across the mid-plane.",
    "gofr_liquid_jammed": "g(r) of the droplet interior at the preset against a jammed point.",
    "fusion_snapshots": "Fusion at its start, middle and end (centres projected on x–y).",
}

Draw = Callable[[], Any]


class _ExpFit:
    """A cached exp + const fit (``t0``, ``plateau``, ``amplitude``, ``tau``), drawable."""

    def __init__(self, d: dict[str, Any]) -> None:
        self.__dict__.update(d)

    def predict(self, t: Any) -> Any:
        return self.plateau + self.amplitude * np.exp(-(np.asarray(t) - self.t0) / self.tau)


def make_figures(summary: dict[str, Any], out: Path) -> dict[str, Path]:
    """Draw the report's figures from the stage results into DIR/figures/."""
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    st = summary["stages"]
    figs: dict[str, Path] = {}
    draws: list[tuple[str, Draw]] = []
    if st.get("tracks", {}).get("status") == "ok":
        draws += _tracks(st["tracks"]["result"], summary["units"])
    if st.get("phase", {}).get("status") == "ok":
        draws.append(("fig3ab_phase", partial(_phase, st["phase"]["result"], summary)))
    if st.get("compression", {}).get("status") == "ok":
        draws += _compression(st["compression"]["result"]["runs"])
    if st.get("fusion", {}).get("status") == "ok":
        draws += _fusion(st["fusion"]["result"], out)
    for name, draw in draws:
        try:
            figs[name] = save_figure(draw(), figdir / f"{name}.png", dpi=90)[0]
        except Exception as exc:  # a figure that cannot be drawn is left out, not fatal
            logger.warning("figure %s not drawn: %s", name, exc)
    return figs


def _tracks(r: dict[str, Any], u: dict[str, Any]) -> list[tuple[str, Draw]]:
    exp = paper_values()["experiment"]["ectoderm"]
    tmin = u["time_s"] / 60
    curves = [
        {
            "lag": np.asarray(x["curve_lag"]) * tmin,
            "msd": np.asarray(x["curve_msd"]) * u["length_um"] ** 2,
            "alpha2": x["curve_alpha2"],
            "label": f"seed {k + 1}",
            "t_c": None if x.get("t_c") is None else x["t_c"] * tmin,
        }
        for k, x in enumerate(r["runs"])
        if x.get("curve_lag")
    ]
    marks = {
        "experiment_D": value(exp["D_um2_per_min"]),
        "experiment_t_c": float(exp["crossover_time_min"]),
    }
    out: list[tuple[str, Draw]] = [
        ("fig2ef_msd_alpha2", partial(rp.plot_msd_alpha2, curves, **marks))
    ]
    g = r.get("gofr") or {}
    if (g.get("best_fit") or {}).get("r") and (g.get("jammed") or {}).get("r"):
        gl, gj = g["best_fit"], g["jammed"]
        n = min(len(gl["r"]), len(gj["r"]))
        jp = r["jammed"]
        labels = (
            "best fit (liquid)",
            f"jammed (σ {jp['active_force']:g}, p_t {jp['persistence_time']:g})",
        )
        draw = partial(rp.plot_gofr_compare, gl["r"][:n], gl["g"][:n], gj["g"][:n], labels=labels)
        out.append(("gofr_liquid_jammed", draw))
    return out


def _phase(r: dict[str, Any], summary: dict[str, Any]) -> Any:
    from matplotlib.figure import Figure

    p = summary["parameters"]
    bfp = paper_values()["simulation"]["best_fit"]["ectoderm"]
    # the slice's p_t: the preset's, snapped to whole steps as the stage ran it
    p_t = r["slices"]["sigma_gamma"]["fixed"]["persistence_time"]
    fig = Figure(figsize=(10, 4), layout="constrained")
    axs = fig.subplots(1, 2)
    panels = (
        ("sigma_gamma", "Γ", p["adhesion"], bfp["adhesion"], f"σ × Γ at p_t = {p_t:g} (Fig. 3A)"),
        (
            "sigma_pt",
            "p_t",
            p["persistence_time"],
            bfp["persistence_time"],
            f"σ × p_t at Γ = {p['adhesion']:g} (Fig. 3B)",
        ),
    )
    for ax, (key, ylab, ybest, ypaper, title) in zip(axs, panels, strict=True):
        s = r["slices"][key]
        d = np.asarray(s["D"], float)
        with np.errstate(divide="ignore", invalid="ignore"):
            logd = np.where(d > 0, np.log10(d), np.nan)
        rp.plot_phase_slice(
            s["x"],
            s["y"],
            logd,
            np.asarray(s["phi"], float),
            ylabel=ylab,
            best=(p["active_force"], ybest),
            paper=(bfp["active_force"], ypaper),
            title=title,
            ax=ax,
        )
    return fig


def _compression(runs: list[dict[str, Any]]) -> list[tuple[str, Draw]]:
    if not runs:
        return []
    from activetissue.analysis.relaxation import TwoExponentialFit

    run = runs[0]
    c = run["curve"]
    dd = run["relaxation"]["double"]
    double = None
    if dd.get("converged"):
        double = TwoExponentialFit(
            dd["plateau"],
            dd["amplitude_fast"],
            dd["tau_fast"],
            dd["amplitude_slow"],
            dd["tau_slow"],
            (0,) * 5,
            dd["t0"],
            dd["window"],
            dd["n_points"],
            dd["rss"] or 0.0,
            True,
        )
    title = f"tensiometer, {run.get('cells')} cells, seed {run.get('seed')}"
    fits = {"single": _ExpFit(run["single_fit"]), "double": double}
    draw = partial(rp.plot_force_fits, c["time"], c["force"], t_stop=c["stop_time"], **fits)
    return [("fig4f_force", partial(draw, title=title))]


def _fusion(r: dict[str, Any], out: Path) -> list[tuple[str, Draw]]:
    s = r["series"]
    fp = r["fit_params"]
    fits = {"fit": _ExpFit(fp["3d"]), "fit_2d": _ExpFit(fp["2d"]), "geometry": r["geometry"]}
    series = (s["time"], s["aspect_ratio"])
    draw = partial(rp.plot_fusion_fit, *series, aspect_ratio_2d=s["aspect_ratio_2d"], **fits)
    draws: list[tuple[str, Draw]] = [("fig5f_fusion", draw)]
    snap = out / r["snapshots"]
    if snap.is_file():
        with np.load(snap) as z:
            shots = [
                (z[f"{k}_positions"], z["labels"], float(z[f"{k}_time"]))
                for k in ("start", "middle", "end")
            ]
        draws.append(("fusion_snapshots", partial(rp.plot_fusion_snapshots, shots)))
    return draws
