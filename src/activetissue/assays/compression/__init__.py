"""Parallel-plate compression: the tissue surface tensiometer (TST), simulated and measured.

The assay in four steps, one module each: the options
(:class:`~activetissue.assays.compression.options.CompressionOptions`), the set-up
(:mod:`.setup`: the droplet placed, the walls and their targets), the run
(:mod:`.run`: :func:`run_compression` and its run loop, which returns a record), the
measurements (:mod:`.measure`, on the pure computations of
:mod:`activetissue.analysis.compression`) and the files (:mod:`.write`). A finished run is
measured again from its files by :mod:`.reanalyze`; an experimental curve by :mod:`.curve`.
Every name is loaded on first use, so that reading the options (``activetissue compress
--help`` builds its key list from them) imports nothing numerical.

The simulated assay (the walls: docs/model.md, "Tensiometer walls")
------------------------------------------------------------------
1. The droplet is centred at the origin. Its initial z-radius r_z is half the distance
   between the top and bottom of its surface, each measured robustly as the azimuthal
   average of the highest (lowest) cell surface z_i ± R_i in the central column
   (:func:`cap_heights`), so that one protruding cell does not set the strain. Two walls
   (triangular lattices of wall particles, :class:`activetissue.model.walls.Walls`; a cell
   touches a wall when its centre comes within R_i + R_w of a wall particle) are placed
   clear of every cell, so neither touches the droplet: the top wall ``initial_gap``
   (0.5 R) above the highest cell surface, the bottom wall ``bottom_gap`` (0.05 R) below
   the lowest. The bottom gap is small on purpose: the dynamics is overdamped against a
   fixed background, so the top wall cannot carry the droplet (drag N) across a gap at
   1 R/τ — it indents its top, and the droplet reaches the bottom wall only by drifting
   at F/N. So that the bottom wall meets the droplet's bulk and not a protruding cell, the
   droplet is first turned onto its flattest bottom (``orient``; the model is isotropic).
   ``setup.bottom_clearance`` (in the summary) reports how far the bottom surface starts
   above the wall.
   With ``closing="both"`` (the default) the bottom wall starts ``initial_gap`` below the
   lowest cell surface instead, as the top one starts above the highest.
2. ``closing="top"`` (the paper's): the bottom wall stays fixed; the top wall moves down at
   ``wall_speed`` (R/τ) until the gap between the wall surfaces (the planes z_w ± R_w) is
   the initial extent less ``strain`` × r_z, i.e. the droplet is compressed in z by
   ``strain`` of its initial z-radius; the wall then stays there for ``hold_time`` (τ).
   ``closing="both"``: both walls move at ``wall_speed``/2 towards the middle of the
   droplet's surfaces until the same gap is reached. Under ``"top"`` the top wall pushes
   the whole droplet down through the fixed background, so its force is part drag until
   the droplet rests on the bottom wall; closing both walls leaves no net push, and the
   two walls' forces balance at the plateau (``force_balance`` in the summary).
   Cell–wall force (engine): k_w [(d/(R_i + R_w))⁻³ − 1] for d < R_i + R_w, the paper's
   "δ⁻³ − 1" read with δ the distance over the contact distance; ``wall_law="harmonic"``
   gives k_w (R_i + R_w − d).
3. At every step the net z-force of the cells on the top wall (>= 0, upwards) and on the
   bottom wall (<= 0) is recorded with the wall height (``force.csv``); frames with the
   wall particles (type ``wall``) go to ``trajectory.gsd``.

Measurements
------------
- F(t) after the stop is fitted with F_eq + A exp(−(t − t_stop)/τ_r)
  (:func:`activetissue.analysis.tensiometry.fit_relaxation`, block-bootstrap errors);
  ``fit_delay`` starts the fit later, past the fast transient right after the stop.
- Over the last ``geometry_window`` fraction of the hold, at every output frame: the
  azimuthally averaged profile r(z) of the cell centres (or of the cell surfaces, option),
  and the cells touching the upper wall. A circle fitted to the time-averaged profile
  between the two contact layers gives R2 (its radius, the radius of curvature at the
  equator) and R1 = r_c + R2 (the equatorial radius); R3, the radius of the contact disc,
  is √(2⟨ρ²⟩) of the centres of the cells touching the upper wall (the paper used "which
  cells are in contact with the upper plate"); the circle's radius at the contact layer
  is reported as ``R3_circle``. Errors: standard error over 5 blocks of frames.
- γ by the contact form of Laplace's law F_eq/(π R3²) = (1/R2 + 1/R1) γ (the paper's for
  simulations) and, for comparison, the modified form F_eq/(π R1²) = (1/R2 − 1/R1) γ.
  ``surface_tension_cap`` uses the contact form with R3 the disc of the squeeze's cap,
  √(d (2 R1 − d)) with d half the compression (``R3_cap``): once the stress has relaxed
  about one cell touches a plate at a time, too few to measure the disc by.
- Physical units from R, τ and the force unit (defaults 8 µm, 4 s, 3e-4 dyn).

:func:`analyze_compression_curve` applies the same relaxation fit to an experimental
tensiometer curve, with the modified Laplace law and a Hertz fit of the loading.
"""

from __future__ import annotations

from activetissue._lazy import lazy_exports

_HOME = "activetissue.assays.compression"
# name -> module that defines it
_EXPORTS = {
    "CompressionOptions": f"{_HOME}.options",
    "CLOSINGS": f"{_HOME}.options",
    "CompressionSetup": f"{_HOME}.setup",
    "place_droplet": f"{_HOME}.setup",
    "plate_setup": f"{_HOME}.setup",
    "CompressionRecord": f"{_HOME}.record",
    "compress": f"{_HOME}.run",
    "run_compression": f"{_HOME}.run",
    "PAPER_COMPRESSION": f"{_HOME}.measure",
    "measure_compression": f"{_HOME}.measure",
    "stop_time": f"{_HOME}.measure",
    "FORCE_COLUMNS": f"{_HOME}.write",
    "compression_summary": f"{_HOME}.write",
    "run_header": f"{_HOME}.write",
    "write_force_figure": f"{_HOME}.write",
    "write_force_table": f"{_HOME}.write",
    "analyze_compression_run": f"{_HOME}.reanalyze",
    "compression_geometry_from_trajectory": f"{_HOME}.reanalyze",
    "recorded_options": f"{_HOME}.reanalyze",
    "analyze_compression_curve": f"{_HOME}.curve",
}
# Names defined elsewhere that older code imported from here: they still import, with a
# DeprecationWarning that names their home.
_DEPRECATED = {
    "positive_number": ("activetissue._checks", "positive"),
    **{
        name: (module, name)
        for module, names in {
            "activetissue.analysis.compression": (
                "SEED_KEYS",
                "combine_seeds",
                "compression_measurements",
                "hertz_from_loading",
                "r1_r2_fitted",
            ),
            "activetissue.analysis.relaxation": ("analyze_relaxation", "fit_relaxation"),
            "activetissue.analysis.shape": (
                "CompressionGeometry",
                "cap_heights",
                "rest_orientation",
            ),
            "activetissue.analysis.tensiometry": (
                "SimulationUnits",
                "cap_radius",
                "fit_hertz",
                "force_balance",
                "preset_units",
                "propagate_error",
                "quantity_with_physical",
                "surface_tension_contact",
                "surface_tension_equatorial",
            ),
            "activetissue.assays.common": ("load_droplet", "write_csv_atomic"),
            "activetissue.assays.droplet.measure": ("roundness",),
            "activetissue.errors": ("SimulationUnstable", "UserError"),
            "activetissue.io.jsonio": ("write_json",),
            "activetissue.io.trajectory": ("TrajectoryWriter", "make_frame", "read_trajectory"),
            "activetissue.model.parameters": ("ModelParameters",),
            "activetissue.model.state": ("Tissue",),
            "activetissue.model.walls": ("WALL_LAWS", "Walls", "cell_wall_forces"),
            "activetissue.paper": ("compression_values",),
            "activetissue.simulation": ("Every", "Progress", "Simulation"),
            "activetissue.units": ("quantity_dict",),
        }.items()
        for name in names
    },
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS, _DEPRECATED)
