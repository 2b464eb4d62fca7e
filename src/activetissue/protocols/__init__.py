"""The old home of the run loop, the assays and the file pipelines.

They now live in :mod:`activetissue.simulation`, :mod:`activetissue.assays`,
:mod:`activetissue.pipelines` and :mod:`activetissue.reproduce`. Each old module path
still imports, as the same module object, with a :class:`DeprecationWarning`; the paths go
in the next release.
"""

from __future__ import annotations

import importlib
import sys
import warnings


def moved(old: str, new: str) -> None:
    """Make ``old`` (a module being imported) the module ``new``, with a warning."""
    warnings.warn(f"{old} moved to {new}", DeprecationWarning, stacklevel=3)
    sys.modules[old] = importlib.import_module(new)
