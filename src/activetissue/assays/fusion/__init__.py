"""Aggregate fusion: two droplets fuse; the aspect ratio of the pair decays.

The simulated assay (the model: docs/model.md)
---------------------------------------------
1. Two droplets (files, tissues, or prepared on the fly with different seeds) are centred
   on the x axis, their centres of mass a distance R_a + R_b − ``overlap`` apart, R the
   outer radius of each (:func:`activetissue.analysis.structure.outer_radius`: the
   equivalent-sphere radius of the hull of the centres plus the mean cell radius), so
   their outer radii overlap by ``overlap`` (0.5 R). Cells 0 … N_a − 1 are droplet A.
2. The pair evolves freely under the model. Every ``measure_every`` τ the aspect ratio
   of the 3D convex hull of all centres is measured
   (:func:`activetissue.analysis.shape.hull_aspect_ratio`), with the 2D version of its
   projection along ``view_axis`` (z: seen from above, the fusion axis in the image).
3. AR(t) = AR_∞ + A exp(−t/τ_f) is fitted (block-bootstrap errors). τ_f is rescaled to
   the experiment by Young's relation dr_a/dt ∝ γ/(η V^(1/3)):
   τ_exp = τ_f · (R_exp/R_sim) / (γ_exp/γ_sim) (paper: ≈ 2 and ≈ 23), in minutes via τ.
4. Checkpoints (``checkpoint.npz``: the engine state and the AR series so far) are written
   every ``checkpoint_every`` τ, at the end, and on Ctrl-C; ``resume=True`` continues a run
   bit-identically (the trajectory is cut back to the checkpoint), also to a longer
   ``duration``. With ``plateau_stop`` the run ends once the fit has converged and the run
   has lasted ``plateau_factor`` × τ_f (AR within e^-3 ≈ 5 % of its plateau by default).

The assay in steps: :mod:`.options` (:class:`FusionOptions`), :mod:`.setup` (the pair
placed), :mod:`.run` (:func:`run_fusion`: the run loop, checkpoints, the plateau stop),
:mod:`.measurement` (the fits and the geometry; :func:`analyze_fusion_run` of a run
folder), :mod:`.write` (aspect_ratio.csv, figures, summary.json); the array computations
are in :mod:`activetissue.analysis.fusion`. :func:`analyze_fusion_movie` (:mod:`.movie`)
measures the same aspect ratio on an experimental movie.

The names below are loaded on first use: ``activetissue.assays.fusion.options`` (what
``activetissue fuse --help`` reads) imports no numpy.
"""

from __future__ import annotations

from activetissue._lazy import lazy_exports

# name -> module that defines it
_EXPORTS = {
    "FusionOptions": "activetissue.assays.fusion.options",
    "DROPLET_SHAPES": "activetissue.assays.fusion.options",
    "VIEW_AXES": "activetissue.assays.fusion.options",
    "FusionSetup": "activetissue.assays.fusion.setup",
    "place_droplets": "activetissue.assays.fusion.setup",
    "set_up_fusion": "activetissue.assays.fusion.setup",
    "FusionRecord": "activetissue.assays.fusion.record",
    "RunningPair": "activetissue.assays.fusion.run",
    "evolve": "activetissue.assays.fusion.run",
    "run_fusion": "activetissue.assays.fusion.run",
    "FusionMeasurement": "activetissue.assays.fusion.measure",
    "analyze_fusion_run": "activetissue.assays.fusion.measure",
    "fusion_geometry_series": "activetissue.assays.fusion.measure",
    "measure_fusion": "activetissue.assays.fusion.measure",
    "PAPER_FUSION": "activetissue.assays.fusion.write",
    "write_fusion": "activetissue.assays.fusion.write",
    "analyze_fusion_movie": "activetissue.assays.fusion.movie",
}

# Names defined elsewhere that older code imported from here: they still import, with a
# DeprecationWarning that names their home. (The old ``measure``, aspect_ratio_row, is the
# package's ``measure`` module now.)
_DEPRECATED = {
    "logger": ("activetissue.assays.fusion.run", "logger"),
    **{
        name: (home, name)
        for home, names in {
            "activetissue.analysis.fusion": (
                "COLUMNS",
                "PLATEAU_BOOTSTRAP",
                "PLATEAU_PRECISION",
                "young_rescaling",
            ),
            "activetissue.analysis.relaxation": ("plateau_check",),
            "activetissue.analysis.shape": (
                "classify_fusion",
                "fit_aspect_ratio",
                "fusion_geometry",
                "hull_aspect_ratio",
                "mask_aspect_ratio",
                "projected_aspect_ratio",
                "segment_aggregate",
            ),
            "activetissue.analysis.tensiometry": (
                "RelaxationFit",
                "SimulationUnits",
                "preset_units",
                "quantity_with_physical",
            ),
            "activetissue.assays.common": ("load_droplet", "write_csv_atomic"),
            "activetissue.errors": ("UserError",),
            "activetissue.io.checkpoint": ("load_checkpoint", "save_checkpoint"),
            "activetissue.io.jsonio": ("write_json",),
            "activetissue.io.trajectory": ("truncate_after_step",),
            "activetissue.model.parameters": ("ModelParameters",),
            "activetissue.model.state": ("Tissue",),
            "activetissue.paper": ("fusion_values",),
            "activetissue.simulation": (
                "Every",
                "GSDWriter",
                "Progress",
                "Simulation",
                "load_resumable",
            ),
            "activetissue.units": ("quantity_dict", "to_unit"),
        }.items()
        for name in names
    },
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS, _DEPRECATED)
