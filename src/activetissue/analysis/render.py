"""The old path of :mod:`activetissue.imaging.render`: it imports as that module, with a
:class:`DeprecationWarning` (the path goes in the next minor version)."""

import importlib
import sys
import warnings

warnings.warn(
    "activetissue.analysis.render moved to activetissue.imaging.render",
    DeprecationWarning,
    stacklevel=2,
)
sys.modules[__name__] = importlib.import_module("activetissue.imaging.render")
