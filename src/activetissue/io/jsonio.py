"""Atomic writes and strict JSON for every output file of the package.

A file is written to a temporary file in its folder and renamed over the target, so an
interrupted write never leaves a half-written file in place of a good one. JSON is strict:
NaN and ±inf become null, numpy scalars and arrays become Python numbers and lists.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def json_clean(obj: Any) -> Any:
    """Replace NaN/inf by None, numpy values by Python ones and paths by strings, recursively."""
    if isinstance(obj, dict):
        return {str(k): json_clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_clean(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def atomic_write(
    path: str | os.PathLike[str], write: Callable[[Any], None], mode: str = "w"
) -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then rename it to ``path``."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        kwargs = {} if "b" in mode else {"encoding": "utf-8", "newline": ""}
        with os.fdopen(fd, mode, **kwargs) as fh:
            write(fh)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def write_json(path: str | os.PathLike[str], data: Any) -> Path:
    """Write ``data`` as strict, indented JSON, atomically."""
    text = json.dumps(json_clean(data), indent=2, allow_nan=False) + "\n"
    return atomic_write(path, lambda fh: fh.write(text))
