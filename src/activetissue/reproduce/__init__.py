"""The paper's argument end to end: tracks → phase slice → sensitivities → compression → fusion.

:func:`reproduce` runs the stages in order at a preset (default ``ectoderm``) and writes

- ``DIR/summary.json``: every stage's options, status, wall time and results, and the rows
  of the report's table (numbers and their formatted text);
- ``DIR/report.md`` and ``DIR/report.html`` (self-contained: figures embedded as base64
  PNG) with one table ``| claim | paper (simulation) | experiment | activetissue | agrees? |``
  generated from those rows;
- ``DIR/figures/*.png``: Fig. 2E–F (MSD, α₂), Fig. 3A–B (phase slices with the jamming line
  and the best fit), Fig. 4F (force curve and fits), Fig. 5F (aspect ratio and fit), g(r)
  liquid against jammed, fusion snapshots.

Stages
------
``tracks``
    Droplets at the preset (``seeds`` of them), run, and measured as the paper does (D and α
    from the 80–90 % MSD-rank window, t_c at the α₂ peak, τ* = D t_c/R², φ from the hull),
    the rigid rotation removed; g(r) of the interior at the preset and at a jammed point
    (the paper's jammed example, σ 0.57, p_t 0.01, scaled by the preset's σ/0.88 and
    p_t/0.07). Physical units from the preset.
``phase``
    Slices through the preset: σ × p_t at the preset's Γ, σ × Γ at its p_t; D and φ at
    each point (one run each); the jamming line D = 1e-4 R²/τ. The points run on the
    sweep executor (:func:`~activetissue.reproduce.measure.run_points`) into
    ``DIR/phase/runs-*``, serially or on ``scheduler``.
``sensitivity``
    (∂O/∂x)(x/O) of D and φ by central differences at ±``step`` (paired seeds,
    :func:`activetissue.sweep.sensitivity.sensitivity_from_rows`); the −20 % points answer
    the paper's "σ or p_t 20 % lower arrests the tissue". Its runs (points x₀(1 ± step),
    replicate k on seed ``seed + k``) go to the sweep executor likewise, into
    ``DIR/sensitivity/runs-*``.
``compression``
    The tensiometer on ``seeds`` droplets (:func:`~activetissue.assays.compression.
    run_compression`), or existing runs (``compression_runs``); each run's measurement is
    the one the assay wrote to its ``summary.json``; mean ± standard deviation over seeds
    (:func:`~activetissue.analysis.compression.combine_seeds`).
``fusion``
    Two droplets (:func:`~activetissue.assays.fusion.run_fusion`), or an existing run
    (``fusion_run``, finished or not); the measurement is the assay's (a finished run's
    ``summary.json``, else :func:`~activetissue.assays.fusion.analyze_fusion_run` of the
    record so far), τ_f rescaled by Young's relation with the measured surface tension.
``readings`` (only when asked)
    The paper's best fit under every reading (:func:`~activetissue.reproduce.readings.
    run_readings`), a section of the report.

Each stage's result is cached in ``DIR/<stage>/result.json`` with its options; a stage whose
cache matches its options is not run again (resumable; :mod:`~activetissue.reproduce.cache`).
A stage that fails keeps the others: its rows say "not run" with the reason.
``progress(t, total, status)`` is called as work is done: ``t`` and ``total`` in cell-steps
(the estimated cost), ``status`` with the ``stage``, ``elapsed_s`` and ``eta_s`` (from the
rate so far).

Layout
------
``stages/<name>.py``
    One module per stage: its ``run(ctx, options)``, its ``claims()`` (each with a stable id)
    and its ``answers(result, summary)`` by claim id (:mod:`activetissue.reproduce.stages`);
    :func:`report_rows` joins the stages' rows, one per claim.
``driver.py``
    :func:`reproduce`: the stages' options, each stage run or read from its cache, the report.
``cache.py``, ``claims.py``, ``context.py``, ``measure.py``, ``sizes.py``, ``render.py``
    Freshness and resume; the claims, the agreement rule and the rows; what a stage is handed;
    run-and-measure of a droplet and the stages' sweeps; the sizes
    (``data/reproduce-sizes.toml``); Markdown and HTML.
    The figures are :mod:`activetissue.plots.reproduction`.

"Agrees" in the table means within two combined standard errors (the quoted errors of the
two values in quadrature); where the reference is a range the paper states (φ within 10 % of
1, τ* in 0.03–0.08) it means inside the range; otherwise the ratio is given.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from activetissue.reproduce.claims import agreement, fmt
from activetissue.reproduce.driver import measured_gamma, report_rows, reproduce
from activetissue.reproduce.measure import measure_frames
from activetissue.reproduce.render import render_html, render_markdown, table_lines
from activetissue.reproduce.sizes import DT, MODES, SIZES, load_sizes, snap, stage_sizes
from activetissue.reproduce.stages import DEFAULT_STAGES, MODULES, STAGES
from activetissue.reproduce.stages.sensitivity import SENSITIVITY_PARAMETERS
from activetissue.reproduce.stages.tension import TENSION_MIN_CELLS
from activetissue.simulation import Progress

__all__ = [
    "DEFAULT_STAGES",
    "DT",
    "FIGURE_CAPTIONS",
    "MODES",
    "MODULES",
    "SENSITIVITY_PARAMETERS",
    "SIZES",
    "STAGES",
    "TENSION_MIN_CELLS",
    "Progress",
    "agreement",
    "fmt",
    "gofr_peaks",
    "load_sizes",
    "make_figures",
    "measure_frames",
    "measured_gamma",
    "render_html",
    "render_markdown",
    "report_rows",
    "reproduce",
    "snap",
    "stage_sizes",
    "table_lines",
]

# Names that live in lower layers, loaded on first use (analysis and plots are slow to import).
_LAZY = {
    "gofr_peaks": "activetissue.analysis.structure",
    "make_figures": "activetissue.plots.reproduction",
    "FIGURE_CAPTIONS": "activetissue.plots.reproduction",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'activetissue.reproduce' has no attribute {name!r}")
