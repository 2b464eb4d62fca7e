"""Compression: the tensiometer on ``seeds`` droplets (Fig. 4F), or existing runs.

:func:`~activetissue.assays.compression.run_compression` on balls carved from a packing
(round from the start) under :func:`stage_options`, or the runs in ``compression_runs``; a
run already made under the same options is kept (:func:`reusable`). Each run's measurement
is the assay's own, read back from the ``summary.json`` it wrote (:func:`measured_run`: its
physical values in the run's units, their errors included); ``force.csv`` is read only for
the figure's force curve. Then mean ± standard deviation over seeds
(:func:`~activetissue.analysis.compression.combine_seeds`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from activetissue.assays.compression.options import CompressionOptions
from activetissue.errors import UserError
from activetissue.paper import paper_values
from activetissue.reproduce.cache import run_matches, run_summary
from activetissue.reproduce.claims import Answer, Claim, against, agree_text, agreement, fmt
from activetissue.reproduce.context import Context
from activetissue.reproduce.measure import fit_parameters
from activetissue.reproduce.sizes import DT

NAME = "compression"
BOOTSTRAP = 30
"""Block-bootstrap refits of each run's relaxation fit (the errors of a single run)."""
RECORD_KEYS = frozenset(
    {
        "protocol",
        "status",
        "seed",
        "dt",
        "parameters",
        "reading",
        "preset",
        "options",
        "droplet",
        "units",
        "setup",
        "paper",
        "files",
        "force_balance",
        "plates",
        "geometry",
    }
)
"""The keys of a run's ``summary.json`` that record the run rather than measure it; the
others are the assay's measurements (τ_r, F_eq, R1–R3, γ, E, the fits)."""


def work(sizes: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps (none for existing runs)."""
    if opts.get("runs"):
        return 0.0
    return sizes["seeds"] * sizes["cells"] * (sizes["hold_time"] + 5) / DT


def stage_options(sizes: dict[str, Any]) -> CompressionOptions:
    """The assay's options from the stage's sizes: the hold, the output interval, and the
    relaxation fit's bootstrap (:data:`BOOTSTRAP`)."""
    return CompressionOptions.from_overrides(
        {
            "hold_time": sizes["hold_time"],
            "output_every": sizes["output_every"],
            "bootstrap": BOOTSTRAP,
        }
    )


def reusable(run_dir: Path, options: CompressionOptions, seed: int, cells: int) -> bool:
    """Whether ``run_dir`` holds a complete run of these options, seed and droplet size
    (also one an older version wrote: :func:`~activetissue.reproduce.cache.run_matches`)."""
    want = {"hold_time": options.hold_time, "closing": options.closing}
    return run_matches(run_dir, {**want, "seed": seed, "cells": cells})


def _simulate(ctx: Context, sizes: dict[str, Any]) -> list[Path]:
    """One tensiometer run per seed in DIR/compression/seed<k>/ (kept when it matches)."""
    from activetissue.assays.compression import run_compression

    options = stage_options(sizes)
    cells = sizes["cells"]
    dirs = []
    for k in range(sizes["seeds"]):
        seed = ctx.seed + k
        run_dir = ctx.out / "compression" / f"seed{seed}"
        if not reusable(run_dir, options, seed, cells):
            droplet = ctx.droplet(cells, seed, shape="ball")  # round from the start
            last = {"t": 0.0}

            def progress(
                t: float, _total: float, _status: dict[str, Any], last=last, seed=seed
            ) -> None:
                ctx.tracker.add(cells * (t - last["t"]) / DT, message=f"compression seed {seed}")
                last["t"] = t

            run_compression(
                droplet,
                run_dir,
                options,
                parameters=ctx.params,
                seed=seed,
                progress=progress,
                quiet=True,
            )
        else:
            ctx.tracker.add(cells * (sizes["hold_time"] + 5) / DT)
        dirs.append(run_dir)
    return dirs


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """Each run's measurement (with its force curve for the figure), and the seeds combined."""
    from activetissue.analysis.compression import combine_seeds

    dirs = [Path(d) for d in opts.get("runs") or []]
    if not dirs:
        dirs = _simulate(ctx, opts["sizes"])
    runs = [measured_run(run_dir) for run_dir in dirs]
    combined = combine_seeds(runs)
    combined["contacts_top_mean"] = [r["contacts"]["top_mean"] for r in runs]
    combined["contacts_bottom_mean"] = [r["contacts"]["bottom_mean"] for r in runs]
    combined["force_balance"] = [r["force_balance"] for r in runs]
    combined["closing"] = sorted({r["closing"] for r in runs})
    combined["contact_lost"] = [r["contacts"]["lost"] for r in runs]
    return {"runs": runs, "combined": combined, "sources": [str(d) for d in dirs]}


def measured_run(run_dir: Path) -> dict[str, Any]:
    """The assay's measurement of the run in ``run_dir``, as its ``summary.json`` records it.

    Beside the measurements (:data:`RECORD_KEYS` are the record's other keys): the run's
    record (seed, cells, parameters, hold, strain, closing, stop time, units, status), the
    single fit's parameters and the contacts of the plateau geometry, and the force curve
    for the figure (:func:`force_curve`, from ``force.csv``).
    """
    import pandas as pd

    from activetissue.assays.compression import recorded_options

    summary = run_summary(run_dir)
    if summary is None:
        raise UserError(f"{run_dir}: no summary.json (not a finished compression run)")
    if "relaxation_time" not in summary:
        raise UserError(
            f"{run_dir}: its summary.json holds no measurement (status {summary.get('status')})"
        )
    options = recorded_options(summary)
    setup = summary.get("setup") or {}
    geometry = summary.get("geometry") or {}
    fit = summary.get("fit") or {}
    table = pd.read_csv(run_dir / "force.csv")
    stop = setup.get("stop_time")
    return {
        "source": str(run_dir),
        "closing": options.closing,
        "force_balance": summary.get("force_balance") or {},
        "seed": summary.get("seed"),
        "cells": (summary.get("droplet") or {}).get("cells"),
        "parameters": summary.get("parameters"),
        "hold_time": options.hold_time,
        "strain": options.strain,
        "stop_time": stop,
        "duration": float(table["time"].iloc[-1]),
        "units": summary.get("units"),
        "status": summary.get("status"),
        **{key: value for key, value in summary.items() if key not in RECORD_KEYS},
        "curve": force_curve(table, stop),
        "single_fit": fit_parameters(fit),
        "contacts": {
            "top_mean": geometry.get("contacts_top_mean"),
            "lost": geometry.get("contact_layer_fallback", []),
            "profile_z": geometry.get("profile_z"),
            "profile_r": geometry.get("profile_r"),
            "bottom_mean": geometry.get("contacts_bottom_mean"),
        },
    }


def force_curve(table: Any, t_stop: float, points: int = 600) -> dict[str, list[float]]:
    """The force curve for the figure: means over log-spaced bins of the time since the stop.

    ``table`` is the run's ``force.csv`` (a DataFrame with ``time`` and ``force_top``).
    """
    t, force = table["time"].to_numpy(float), table["force_top"].to_numpy(float)
    since = t - t_stop
    keep = since > 0
    since, force = since[keep], force[keep]
    if len(since) == 0:
        return {"time": [], "force": [], "stop_time": t_stop}
    edges = np.unique(np.geomspace(since.min(), since.max() * (1 + 1e-9), points))
    bins = np.digitize(since, edges)
    counts = np.bincount(bins, minlength=len(edges) + 1)
    sums_t = np.bincount(bins, weights=since, minlength=len(edges) + 1)
    sums_f = np.bincount(bins, weights=force, minlength=len(edges) + 1)
    filled = counts > 0
    return {
        "time": (sums_t[filled] / counts[filled] + t_stop).tolist(),
        "force": (sums_f[filled] / counts[filled]).tolist(),
        "stop_time": t_stop,
    }


# -- claims and answers -------------------------------------------------------------------
def _paper() -> dict[str, Any]:
    values = paper_values()
    experiment = values["experiment"]["ectoderm"]
    simulation = values["simulation"]["compression"]
    best_fit = values["simulation"]["best_fit"]["ectoderm"]
    relaxation = simulation["relaxation_time"]
    minute = best_fit["time_unit_s"] / 60
    return {
        "simulation": simulation,
        "tau_r_min": (relaxation["value"] * minute, relaxation["error"] * minute),
        "tst": experiment["tst_relaxation_min"],
        "gamma": experiment["surface_tension_dyn_per_cm"],
        "young": experiment["young_modulus_Pa"],
    }


GAMMA_FORMS = {
    "compression.gamma_simulation_form": "surface_tension",
    "compression.gamma_experimental_form": "surface_tension_equatorial",
    "compression.gamma_R3_alternative": "surface_tension_R3",
}
"""The claims of γ by the forms of Laplace's law, and the measurement of each."""


def claims() -> list[Claim]:
    """The stage's claims: τ_r, one or two exponentials, plateau, F_eq, R1–R3, γ in three
    forms, the plates' balance, the plates' γ against the slab's, E."""
    paper = _paper()
    simulation, relaxation = paper["simulation"], paper["simulation"]["relaxation_time"]
    tau_min = paper["tau_r_min"]
    gamma = fmt(paper["gamma"]["value"], paper["gamma"]["error"])
    return [
        Claim(
            "compression.tau_r",
            "τ_r, exp + const (min)",
            f"{relaxation['value']:g} ± {relaxation['error']:g} τ = "
            f"{tau_min[0]:.2g} ± {tau_min[1]:.2g}",
            fmt(paper["tst"]["value"], paper["tst"]["error"]),
        ),
        Claim(
            "compression.two_exponentials",
            "two exponentials (if ΔAIC > 10): τ_fast, τ_slow (τ)",
            "single exponential",
            "single exponential",
        ),
        Claim(
            "compression.plateau",
            "force plateau reached (criterion in notes)",
            f"yes ({simulation['hold_time']:g} τ hold)",
            "yes",
        ),
        Claim("compression.F_eq", "F_eq (K·R)", f"{simulation['F_eq']:g}", "—"),
        Claim(
            "compression.R1_R2_R3",
            "R1, R2, R3 (R)",
            f"{simulation['R1']:g}, {simulation['R2']:g}, {simulation['R3']:g}",
            "—",
        ),
        Claim(
            "compression.gamma_simulation_form",
            "γ, simulation form F/(πR3²) = γ(1/R1+1/R2) (dyn/cm)",
            f"{simulation['surface_tension_dyn_per_cm']:g}",
            gamma,
        ),
        Claim(
            "compression.gamma_experimental_form",
            "γ, experimental form F/(πR1²) = γ(1/R2−1/R1) (dyn/cm)",
            "— (R2 > R1: undefined)",
            gamma,
        ),
        Claim(
            "compression.gamma_R3_alternative",
            "γ, R3 alternative R1 = R2 = R_max (dyn/cm)",
            "—",
            gamma,
        ),
        Claim(
            "compression.plates_balance",
            "the plates' forces balance on the plateau (K·R)",
            "— (not reported)",
            "—",
        ),
        Claim("compression.gamma_plates_slab", "γ from the plates = γ of the slab (K)", "—", "—"),
        Claim(
            "compression.gamma_cap_slab",
            "γ from the plates, R3 from the squeeze's cap, = γ of the slab (K)",
            "—",
            "—",
        ),
        Claim(
            "compression.young_modulus",
            "Young's modulus, Hertz at 10 % strain (Pa)",
            "—",
            fmt(paper["young"]["value"], paper["young"]["error"]),
        ),
    ]


def answers(result: dict[str, Any], summary: dict[str, Any]) -> dict[str, Answer]:
    """The seeds' combined measurements for each claim (the plates' γ against the slab's
    needs the tension stage too)."""
    paper = _paper()
    combined = result["combined"]
    out = _relaxation_answers(combined, paper)
    out |= _gamma_answers(combined, paper)
    out |= plate_answers(combined, summary["stages"].get("tension", {}))
    modulus = combined["young_modulus"]
    physical = modulus.get("physical") or {}
    agrees = against(
        "experiment", physical.get("value"), physical.get("error"), *_value_error(paper["young"])
    )
    if modulus["value"] is not None:
        text = (
            f"{fmt(modulus['value'], modulus['error'])} K/R = "
            f"{fmt(physical.get('value'), physical.get('error'))}"
        )
    else:
        text = "not computed"
    values = {"activetissue": physical, "sim": modulus}
    out["compression.young_modulus"] = Answer(text, agrees, values)
    return out


def _value_error(quantity: dict[str, Any]) -> tuple[Any, Any]:
    return quantity["value"], quantity["error"]


def _relaxation_answers(combined: dict[str, Any], paper: dict[str, Any]) -> dict[str, Answer]:
    """τ_r, one or two exponentials, the plateau, F_eq and R1–R3."""
    simulation = paper["simulation"]
    runs = combined["runs"]
    tau = combined["relaxation_time"]
    physical = tau.get("physical") or {}
    value, error = physical.get("value"), physical.get("error")
    agrees, _ = agree_text(
        [
            ("experiment", agreement(value, error, *_value_error(paper["tst"]))),
            ("paper", agreement(value, error, *paper["tau_r_min"])),
        ]
    )
    text = f"{fmt(tau['value'], tau['error'])} τ = {fmt(value, error)} (n = {tau['n']})"
    out = {
        "compression.tau_r": Answer(text, agrees, {"activetissue": physical, "sim": tau}),
    }
    preferred = combined["preferred_model"]
    doubles = sum(model == "double" for model in preferred)
    fast, slow = combined["relaxation_time_fast"], combined["relaxation_time_slow"]
    text = (
        f"double preferred in {doubles}/{runs}: τ_fast {fmt(fast['value'], fast['error'])}, "
        f"τ_slow {fmt(slow['value'], slow['error'])}"
    )
    agrees = "yes" if doubles == 0 else f"no ({doubles}/{runs} double)"
    values = {"fast": fast, "slow": slow, "preferred": preferred}
    out["compression.two_exponentials"] = Answer(text, agrees, values)
    reached = combined["plateau_reached"]
    agrees = "yes" if reached == runs else f"no ({reached}/{runs})"
    out["compression.plateau"] = Answer(
        f"{reached}/{runs} runs", agrees, {"reached": reached, "runs": runs}
    )
    force = combined["F_eq"]
    agrees = against("paper", force["value"], force["error"], simulation["F_eq"])
    tops = [x for x in combined["contacts_top_mean"] if x is not None]
    lost = sum(bool(x) for x in combined["contact_lost"])
    contact = f"; {np.mean(tops):.2g} cells touch the upper plate on average" if tops else ""
    if lost:
        contact += f", a plate untouched in the hold's second half in {lost}/{runs} runs"
    values = {"activetissue": force, "contacts_top_mean": tops, "contact_lost": lost}
    out["compression.F_eq"] = Answer(fmt(force["value"], force["error"]) + contact, agrees, values)
    r1, r2, r3 = combined["R1"], combined["R2"], combined["R3"]
    fitted = combined["r1_r2_fitted"]
    text = (
        f"{fmt(r1['value'], r1['error'])}, {fmt(r2['value'], r2['error'])}, "
        f"{fmt(r3['value'], r3['error'])}"
    )
    if fitted < runs:
        text += f" (R1, R2 fitted in {fitted}/{runs})"
    agrees = against("paper R3", r3["value"], r3["error"], simulation["R3"])
    out["compression.R1_R2_R3"] = Answer(text, agrees, {"R1": r1, "R2": r2, "R3": r3})
    return out


def _gamma_answers(combined: dict[str, Any], paper: dict[str, Any]) -> dict[str, Answer]:
    """γ in the simulation's form, the experiment's and the R3 alternative."""
    runs = combined["runs"]
    out = {}
    for claim_id, key in GAMMA_FORMS.items():
        gamma = combined[key]
        physical = gamma.get("physical") or {}
        value, error = physical.get("value"), physical.get("error")
        parts = [("experiment", agreement(value, error, *_value_error(paper["gamma"])))]
        if key == "surface_tension":
            reference = paper["simulation"]["surface_tension_dyn_per_cm"]
            parts.append(("paper", agreement(value, error, reference)))
        agrees, _ = agree_text(parts)
        if gamma["value"] is None:
            notes = [x.removeprefix("not computed: ") for x in gamma.get("notes") or []]
            note = f"in {runs}/{runs} runs; " + "; ".join(notes) if notes else "in every run"
            out[claim_id] = Answer(f"not computed: {note}", "—", {"activetissue": gamma})
        else:
            text = (
                f"{fmt(gamma['value'], gamma['error'])} K = {fmt(value, error)} (n = {gamma['n']})"
            )
            out[claim_id] = Answer(text, agrees, {"activetissue": physical, "sim": gamma})
    return out


def _against_slab(plates: dict[str, Any], slab: dict[str, Any]) -> Answer:
    """The plates' γ against the slab's: both, their ratio, and whether they agree."""
    agrees = agreement(plates["value"], plates.get("error"), slab["value"], slab.get("error"))
    plates_text = fmt(plates["value"], plates.get("error"))
    slab_text = fmt(slab["value"], slab.get("error"))
    text = f"plates {plates_text}, slab {slab_text}: ratio {plates['value'] / slab['value']:.2g}"
    return Answer(text, agrees[1], {"plates": plates, "slab": slab})


def plate_answers(combined: dict[str, Any], tension: dict[str, Any]) -> dict[str, Answer]:
    """The plates' force balance, and γ from the plates against the slab's (``tension`` is
    the tension stage's record)."""
    out = {}
    balances = [
        b for b in combined.get("force_balance") or [] if b and b.get("balanced") is not None
    ]
    runs = len(balances)
    closing = ", ".join(combined.get("closing") or ["top"])
    if runs:
        balanced = sum(bool(b["balanced"]) for b in balances)
        top = np.mean([b["top"]["value"] for b in balances])
        bottom = np.mean([b["bottom"]["value"] for b in balances])
        bottoms = [x for x in combined.get("contacts_bottom_mean") or [] if x is not None]
        cells = f"; {np.mean(bottoms):.2g} cells touch the lower plate" if bottoms else ""
        text = (
            f"{balanced}/{runs} runs within 3 SE; top {top:.3g}, bottom {bottom:.3g} "
            f"(closing: {closing}){cells}"
        )
        agrees = "yes" if balanced == runs else "no"
        out["compression.plates_balance"] = Answer(text, agrees, {})
    else:
        out["compression.plates_balance"] = Answer("not measured", "—", {})
    tension_result = tension.get("result") or {}
    slab = tension_result.get("surface_tension") if tension.get("status") == "ok" else None
    has_slab = bool(slab) and slab.get("value") is not None
    plates = combined.get("surface_tension") or {}
    if plates.get("value") is not None and has_slab:
        out["compression.gamma_plates_slab"] = _against_slab(plates, slab)
    else:
        text = "needs both the tension and compression stages"
        out["compression.gamma_plates_slab"] = Answer(text, "—", {})
    cap = combined.get("surface_tension_cap") or {}
    if cap.get("value") is not None and has_slab:
        out["compression.gamma_cap_slab"] = _against_slab(cap, slab)
    elif "surface_tension_cap" not in combined:
        text = "not in this run's record (made before it)"
        out["compression.gamma_cap_slab"] = Answer(text, "—", {})
    else:
        text = "needs both the tension and compression stages, and a fitted R1"
        out["compression.gamma_cap_slab"] = Answer(text, "—", {})
    return out
