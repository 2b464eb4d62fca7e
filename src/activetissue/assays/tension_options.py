"""The old path of :mod:`activetissue.assays.tension.options`: it imports as that module,
with a :class:`DeprecationWarning` (the path goes in the next minor version)."""

import importlib
import sys
import warnings

warnings.warn(
    "activetissue.assays.tension_options moved to activetissue.assays.tension.options",
    DeprecationWarning,
    stacklevel=2,
)
sys.modules[__name__] = importlib.import_module("activetissue.assays.tension.options")
