"""Tracks: droplets at the preset, run and measured as the paper does (Fig. 2E–F, g(r)).

``seeds`` droplets, D and α from the diffusive window (lags from the later of 3 t_c and
MSD = R² to a third of the run; "not resolved" where the run is too short for one), the
paper's 80–90 % MSD-rank window beside them for comparison, t_c at the α₂ peak,
τ* = D t_c/R², φ from the hull, the rigid rotation removed; g(r) of the interior at the
preset and at a jammed point (the paper's jammed example, σ 0.57, p_t 0.01, scaled by the
preset's σ/0.88 and p_t/0.07). Physical units from the preset.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from activetissue.paper import paper_values
from activetissue.reproduce.claims import Answer, Claim, against, agree_text, agreement, fmt
from activetissue.reproduce.context import Context
from activetissue.reproduce.measure import mean_sd, run_and_measure
from activetissue.reproduce.sizes import DT

NAME = "tracks"


def work(sizes: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    steps = sizes.get("duration", 0.0) / DT
    return sizes["cells"] * (sizes["seeds"] * steps + sizes["jammed_duration"] / DT)


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """Run and measure the droplets at the preset and the jammed point."""
    sizes = opts["sizes"]
    runs = []
    for k in range(sizes["seeds"]):
        droplet = ctx.droplet(sizes["cells"], ctx.seed + k)
        runs.append(
            run_and_measure(
                ctx,
                droplet,
                ctx.params,
                sizes["duration"],
                sizes["transient"],
                ctx.seed + k,
                gofr_frames=20 if k == 0 else 0,
                status=f"tracks seed {ctx.seed + k}",
            )
        )
    jammed_point = opts["jammed"]
    jammed_params = replace(
        ctx.params,
        active_force=jammed_point["active_force"],
        persistence_time=jammed_point["persistence_time"],
    )
    jammed = run_and_measure(
        ctx,
        ctx.droplet(sizes["cells"], ctx.seed),
        jammed_params,
        sizes["jammed_duration"],
        min(sizes["transient"], 0.5 * sizes["jammed_duration"]),
        ctx.seed,
        gofr_frames=20,
        status="tracks jammed g(r)",
    )
    result: dict[str, Any] = {"runs": [{k: v for k, v in r.items() if k != "gofr"} for r in runs]}
    for key in ("D", "alpha", "t_c", "tau_star", "phi", "alpha2_max", "D_paper", "alpha_paper"):
        mean, sd, n = mean_sd([r.get(key) for r in runs])
        result[key] = {"value": mean, "error": sd, "n": n}
    bounds = [r.get("D_upper_bound") for r in runs if not r.get("D_resolved")]
    result["D"]["not_resolved"] = len(bounds)
    result["D"]["upper_bound"] = max((b for b in bounds if b is not None), default=None)
    result["duration"] = sizes["duration"] - sizes["transient"]
    units = ctx.units
    diffusion_unit = units.length_um**2 / units.time_min(1.0)
    for key in ("D", "D_paper"):
        value, error = result[key]["value"], result[key]["error"]
        result[f"{key}_physical"] = {
            "value": None if value is None else value * diffusion_unit,
            "error": None if error is None else error * diffusion_unit,
            "unit": "um^2/min",
        }
    t_c = result["t_c"]
    result["t_c_physical"] = {
        "value": None if t_c["value"] is None else units.time_min(t_c["value"]),
        "error": None if t_c["error"] is None else units.time_min(t_c["error"]),
        "unit": "min",
    }
    result["gofr"] = {"best_fit": runs[0].get("gofr"), "jammed": jammed.get("gofr")}
    result["jammed"] = {**jammed_point, "D": jammed.get("D"), "phi": jammed.get("phi")}
    result["clusters"] = [r.get("clusters") for r in runs]
    return result


def claims() -> list[Claim]:
    """The stage's claims: D (two windows), α, t_c, τ*, φ and g(r)."""
    values = paper_values()
    experiment = values["experiment"]["ectoderm"]
    best_fit = values["simulation"]["best_fit"]["ectoderm"]
    d_paper = best_fit["D"] * best_fit["length_unit_um"] ** 2 / (best_fit["time_unit_s"] / 60)
    d_experiment = fmt(experiment["D_um2_per_min"]["value"], experiment["D_um2_per_min"]["error"])
    d_simulation = f"{best_fit['D']:g} R²/τ = {d_paper:.2g}"
    return [
        Claim("tracks.D", "D (µm²/min), diffusive window", d_simulation, d_experiment),
        Claim(
            "tracks.D_paper_window",
            "D (µm²/min) by the paper's 80–90 % window, same runs",
            d_simulation,
            d_experiment,
        ),
        Claim("tracks.alpha", "α above t_c (log–log MSD slope, diffusive window)", "≈ 1", "≈ 1"),
        Claim("tracks.t_c", "t_c, peak of α₂ (min)", "—", f"~{experiment['crossover_time_min']}"),
        Claim(
            "tracks.tau_star",
            "τ* = D t_c / R²",
            "0.03–0.08 (constraint)",
            f"{experiment['tau_star']}",
        ),
        Claim(
            "tracks.phi",
            "φ, packing fraction",
            "within 10 % of 1",
            f"{experiment['packing_fraction']:g}",
        ),
        Claim(
            "tracks.gofr",
            "g(r): jammed has a higher first peak and a split second peak",
            "yes",
            "—",
        ),
    ]


def answers(result: dict[str, Any], summary: dict[str, Any]) -> dict[str, Answer]:
    """What the runs measured for each claim."""
    values = paper_values()
    experiment, simulation = values["experiment"]["ectoderm"], values["simulation"]
    d_experiment = experiment["D_um2_per_min"]
    out = {}
    diffusion, diffusion_physical = result["D"], result["D_physical"]
    if diffusion["value"] is None or diffusion.get("not_resolved"):
        bound = diffusion.get("upper_bound")
        text = (
            f"not resolved in {diffusion.get('not_resolved', 0)} of {len(result['runs'])} "
            f"runs of {fmt(result.get('duration'))} τ"
            + (f" (D < {fmt(bound)} R²/τ)" if bound is not None else "")
        )
        out["tracks.D"] = Answer(text, "not decided (runs too short)", {"sim": diffusion})
    else:
        agrees = against(
            "experiment",
            diffusion_physical["value"],
            diffusion_physical["error"],
            d_experiment["value"],
            d_experiment["error"],
        )
        out["tracks.D"] = Answer(
            f"{fmt(diffusion['value'], diffusion['error'])} R²/τ = "
            f"{fmt(diffusion_physical['value'], diffusion_physical['error'])}",
            agrees + " (τ was calibrated on D)",
            {"activetissue": diffusion_physical, "sim": diffusion},
        )
    paper_window, paper_window_physical = result["D_paper"], result["D_paper_physical"]
    agrees = against(
        "experiment",
        paper_window_physical["value"],
        paper_window_physical["error"],
        d_experiment["value"],
        d_experiment["error"],
    )
    out["tracks.D_paper_window"] = Answer(
        f"{fmt(paper_window['value'], paper_window['error'])} R²/τ = "
        f"{fmt(paper_window_physical['value'], paper_window_physical['error'])} "
        f"(runs of {fmt(result.get('duration'))} τ; "
        f"α {fmt(result['alpha_paper']['value'])})",
        agrees,
        {"activetissue": paper_window_physical, "sim": paper_window},
    )
    alpha = result["alpha"]
    if alpha["value"] is None:
        out["tracks.alpha"] = Answer("not resolved (no diffusive window)", "not decided", {})
    else:
        agrees = against("paper", alpha["value"], alpha["error"], 1.0)
        out["tracks.alpha"] = Answer(
            fmt(alpha["value"], alpha["error"]), agrees, {"activetissue": alpha}
        )
    t_c, t_c_physical = result["t_c"], result["t_c_physical"]
    agrees = against(
        "experiment",
        t_c_physical["value"],
        t_c_physical["error"],
        float(experiment["crossover_time_min"]),
    )
    out["tracks.t_c"] = Answer(
        f"{fmt(t_c['value'], t_c['error'])} τ = "
        f"{fmt(t_c_physical['value'], t_c_physical['error'])}"
        f" (seeds: {', '.join(fmt(r.get('t_c')) for r in result['runs'])} τ)",
        agrees,
        {"activetissue": t_c_physical, "sim": t_c},
    )
    tau_star = result["tau_star"]
    lo, hi = simulation["constraints"]["tau_star_range"]
    agrees, _ = agree_text(
        [
            ("paper", agreement(tau_star["value"], tau_star["error"], None, ref_range=(lo, hi))),
            ("experiment", agreement(tau_star["value"], tau_star["error"], experiment["tau_star"])),
        ]
    )
    seeds = ", ".join(fmt(r.get("tau_star"), None, 2) for r in result["runs"])
    text = fmt(tau_star["value"], tau_star["error"]) + f" (seeds: {seeds})"
    if tau_star["value"] is None:
        text, agrees = "not resolved (D not resolved)", "not decided"
    out["tracks.tau_star"] = Answer(text, agrees, {"activetissue": tau_star})
    phi = result["phi"]
    tolerance = simulation["constraints"]["packing_fraction_tolerance"]
    agrees = against(
        "paper", phi["value"], phi["error"], None, ref_range=(1 - tolerance, 1 + tolerance)
    )
    out["tracks.phi"] = Answer(fmt(phi["value"], phi["error"]), agrees, {"activetissue": phi})
    out["tracks.gofr"] = _gofr_answer(result)
    return out


def _gofr_answer(result: dict[str, Any]) -> Answer:
    gofr = result.get("gofr") or {}
    fluid, jammed = (gofr.get("best_fit") or {}), (gofr.get("jammed") or {})
    if not (fluid.get("first_peak") and jammed.get("first_peak")):
        return Answer("g(r) not determined (droplet too small)", "—", {})
    peak_fluid, peak_jammed = fluid["first_peak"]["g"], jammed["first_peak"]["g"]
    ok = peak_jammed > peak_fluid and jammed.get("split_second_peak", False)
    text = (
        f"first peak {peak_fluid:.2g} (fit) vs {peak_jammed:.2g} (jammed, σ "
        f"{result['jammed']['active_force']:g}, "
        f"p_t {result['jammed']['persistence_time']:g}); second peak split: "
        f"{'yes' if fluid['split_second_peak'] else 'no'} / "
        f"{'yes' if jammed['split_second_peak'] else 'no'}"
    )
    if ok:
        agrees = "yes"
    else:
        agrees = "partly (higher first peak only)" if peak_jammed > peak_fluid else "no"
    return Answer(text, agrees, {"first_peak_fit": peak_fluid, "first_peak_jammed": peak_jammed})
