"""The old path of :mod:`activetissue.imaging.nuclei`: it imports as that package, with a
:class:`DeprecationWarning` (the path goes in the next minor version)."""

import importlib
import sys
import warnings

warnings.warn(
    "activetissue.analysis.nuclei moved to activetissue.imaging.nuclei",
    DeprecationWarning,
    stacklevel=2,
)
sys.modules[__name__] = importlib.import_module("activetissue.imaging.nuclei")
