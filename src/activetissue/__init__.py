"""activetissue: the minimal active adhesive sphere model of 3D embryonic tissue.

Simulate droplets of cells, measure glassy dynamics (MSD, non-Gaussian parameter,
crossover time) of simulated and experimental tracks, calibrate the model's three
parameters (adhesion Γ, active force σ, persistence time p_t) and predict the
macroscopic responses of tissue surface tensiometry and aggregate fusion.

Units throughout the model are the paper's natural units: length R (mean cell radius),
force K·R, time τ = b/K.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("activetissue")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
