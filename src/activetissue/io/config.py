"""Reading configuration files: TOML, with a one-line error for a missing or malformed file
(:func:`read_toml`).

A run configuration's keys are :class:`activetissue.assays.run.options.RunOptions`; its
old names here (``RunOptions``, ``RunConfig``, ``load_run_config``, ``config_from_dict``,
``apply_overrides``) still import, with a :class:`DeprecationWarning` that names their home
(they go in the next minor version).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from activetissue._lazy import lazy_exports
from activetissue.errors import UserError

_RUN = "activetissue.assays.run.options"
_DEPRECATED = {
    "RunOptions": (_RUN, "RunOptions"),
    "RunConfig": (_RUN, "RunOptions"),
    "apply_overrides": (_RUN, "apply_overrides"),
    "config_from_dict": (_RUN, "config_from_dict"),
    "load_run_config": (_RUN, "load_run_config"),
    "ModelParameters": ("activetissue.model.parameters", "ModelParameters"),
    "check_dt": ("activetissue.model.parameters", "check_dt"),
    "Options": ("activetissue.options", "Options"),
    "option": ("activetissue.options", "option"),
    "parse_override": ("activetissue.options", "parse_override"),
    "relative_to": ("activetissue.presets", "relative_to"),
}


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing or malformed file is a one-line :class:`UserError`."""
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{p}: no such configuration file")
    try:
        with open(p, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{p}: malformed TOML ({exc})") from None
    except UnicodeDecodeError:
        raise UserError(f"{p}: not a text file") from None


__getattr__, __dir__ = lazy_exports(globals(), {}, _DEPRECATED)
