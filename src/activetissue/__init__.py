"""activetissue: the minimal active adhesive sphere model of 3D embryonic tissue.

Simulate droplets of cells, measure glassy dynamics (MSD, non-Gaussian parameter,
crossover time) of simulated and experimental tracks, calibrate the model's three
parameters (adhesion Γ, active force σ, persistence time p_t) and predict the
macroscopic responses of tissue surface tensiometry and aggregate fusion.

Units throughout the model are the paper's natural units: length R (mean cell radius),
force K·R, time τ = b/K. In a notebook::

    import activetissue as at
    tissue, report = at.prepare_droplet(200, seed=1)
    sim = at.Simulation(tissue, at.ModelParameters(), dt=0.01, seed=1)
    tracks = sim.run(20_000, record_every=100).to_tracks()
    at.GlassyDynamics(radius=1.0, remove_rotation=True).compute(tracks).plot()

The names below are loaded on first use, so ``import activetissue`` stays light.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from activetissue._lazy import lazy_exports

try:
    __version__ = version("activetissue")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

# name -> module that defines it
_EXPORTS = {
    # the model
    "ModelParameters": "activetissue.model.parameters",
    "Tissue": "activetissue.model.state",
    "Simulation": "activetissue.simulation",
    "load_preset": "activetissue.presets",
    # run loop actions
    "GSDWriter": "activetissue.simulation",
    "Checkpointer": "activetissue.simulation",
    "Every": "activetissue.simulation",
    # data
    "Trajectory": "activetissue.io.trajectory",
    "read_trajectory": "activetissue.io.trajectory",
    "Tracks": "activetissue.io.tracks",
    "read_tracks": "activetissue.io.tracks",
    # analysis
    "GlassyDynamics": "activetissue.analysis.glassy",
    "DiffusiveWindow": "activetissue.analysis.dynamics",
    "analyze_tracks": "activetissue.analysis.glassy",
    "pair_correlation": "activetissue.analysis.structure",
    "packing_fraction": "activetissue.analysis.structure",
    # protocols
    "prepare_droplet": "activetissue.assays.droplet.run",
    "save_droplet": "activetissue.assays.droplet.write",
    "run_simulation": "activetissue.assays.run.run",
    "analyze_path": "activetissue.pipelines.analyze",
    "AnalysisOptions": "activetissue.pipelines.analysis_options",
    "run_compression": "activetissue.assays.compression.run",
    "CompressionOptions": "activetissue.assays.compression.options",
    "run_fusion": "activetissue.assays.fusion.run",
    "FusionOptions": "activetissue.assays.fusion.options",
    "run_tension": "activetissue.assays.tension",
    "TensionOptions": "activetissue.assays.tension.options",
    "predict": "activetissue.pipelines.predict",
    "PredictOptions": "activetissue.pipelines.predict_options",
    "track_movie": "activetissue.pipelines.track",
    "TrackingOptions": "activetissue.pipelines.tracking_options",
    # sweeps
    "run_sweep": "activetissue.sweep.execute",
    "phase_diagram": "activetissue.sweep.phase",
    "calibrate": "activetissue.sweep.calibrate",
    "CalibrationTargets": "activetissue.sweep.targets",
    "sensitivity": "activetissue.sweep.sensitivity",
    # errors
    "UserError": "activetissue.errors",
    "SimulationUnstable": "activetissue.errors",
}

__all__ = ["__version__", *sorted(_EXPORTS)]


__getattr__, _ = lazy_exports(globals(), _EXPORTS)


def __dir__() -> list[str]:  # what a notebook's completion offers: the public names only
    return __all__
