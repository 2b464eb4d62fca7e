"""The old path of :mod:`activetissue.assays.droplet.options`: it imports as that module,
with a :class:`DeprecationWarning` (the path goes in the next minor version)."""

import importlib
import sys
import warnings

warnings.warn(
    "activetissue.assays.droplet_options moved to activetissue.assays.droplet.options",
    DeprecationWarning,
    stacklevel=2,
)
sys.modules[__name__] = importlib.import_module("activetissue.assays.droplet.options")
