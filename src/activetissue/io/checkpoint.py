"""Checkpoints: a simulation's full state in a NumPy ``.npz`` file (no pickle).

Written atomically (temporary file in the same folder, then rename), so an interrupted
write never replaces a good checkpoint with a broken one. A checkpoint holds the state
arrays of :meth:`activetissue.model.integrator.Engine.get_state` plus a JSON string
of the run's parameters, which a resume compares with its own.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_path

_META = "__meta__"


def save_checkpoint(
    path: str | os.PathLike[str], state: dict[str, Any], meta: dict[str, Any]
) -> None:
    """Write ``state`` (arrays and scalars) and ``meta`` (JSON-able) to ``path``."""
    arrays = {k: np.asarray(v) for k, v in state.items()}
    arrays[_META] = np.array(json.dumps(meta, sort_keys=True))
    with atomic_path(path, fsync=True) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **arrays)


def load_checkpoint(path: str | os.PathLike[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read a checkpoint; returns (state, meta). A broken file is a :class:`UserError`."""
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{p}: no checkpoint to resume from")
    try:
        with np.load(p, allow_pickle=False) as data:
            state = {k: data[k] for k in data.files if k != _META}
            meta = json.loads(str(data[_META])) if _META in data.files else {}
    except (OSError, ValueError) as exc:
        raise UserError(f"{p}: unreadable checkpoint ({exc})") from None
    return state, meta
