"""The old path of :mod:`activetissue.assays.fusion.measure`: it imports as that module, with
a :class:`DeprecationWarning` (the path goes in the next minor version)."""

import importlib
import sys
import warnings

warnings.warn(
    "activetissue.assays.fusion.measurement moved to activetissue.assays.fusion.measure",
    DeprecationWarning,
    stacklevel=2,
)
sys.modules[__name__] = importlib.import_module("activetissue.assays.fusion.measure")
