"""Atomic writes and strict JSON for every output file of the package.

A file is written to a temporary file in its folder and renamed over the target, so an
interrupted write never leaves a half-written file in place of a good one
(:func:`atomic_path`, and :func:`atomic_write` for writers that take an open file). The
file gets the permissions a plain ``open()`` would give it, 0666 less the umask
(:func:`default_file_mode`), so collaborators who may read the folder may read its
results. JSON is strict: NaN and ±inf become null, numpy scalars and arrays become Python
numbers and lists.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import secrets
from collections.abc import Callable, Iterator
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


def default_file_mode() -> int:
    """The permission bits ``open()`` gives a new file: 0666 less the process's umask."""
    status = Path("/proc/self/status")
    with contextlib.suppress(OSError, ValueError):
        for line in status.read_text().splitlines():
            if line.startswith("Umask:"):
                return 0o666 & ~int(line.split()[1], 8)
    mask = os.umask(0o022)  # no /proc: read the umask by setting it, and set it back
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, fsync: bool = False) -> Iterator[Path]:
    """A temporary path beside ``path``, renamed to ``path`` when the block ends without error.

    For writers that take a file name (Parquet, GSD, TIFF, NumPy). The temporary file is
    removed when the block raises, so ``path`` keeps its old content; on success it gets
    :func:`default_file_mode` (whatever mode the writer created it with) before the rename.
    ``fsync`` flushes it to the disk first (checkpoints). The folder is made if needed.

    Examples
    --------
    >>> with atomic_path(out / "rows.parquet") as tmp:  # doctest: +SKIP
    ...     pq.write_table(table, tmp)
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.name}.{secrets.token_hex(4)}.tmp")
    try:
        yield tmp
        if fsync:
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        os.chmod(tmp, default_file_mode())
        os.replace(tmp, p)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write(
    path: str | os.PathLike[str], write: Callable[[Any], None], mode: str = "w"
) -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then rename it to ``path``.

    ``mode`` is ``"w"`` (text, UTF-8) or ``"wb"``; see :func:`atomic_path`.
    """
    p = Path(path)
    with atomic_path(p) as tmp:
        kwargs = {} if "b" in mode else {"encoding": "utf-8", "newline": ""}
        with open(tmp, mode, **kwargs) as fh:
            write(fh)
    return p


def write_json(path: str | os.PathLike[str], data: Any) -> Path:
    """Write ``data`` as strict, indented JSON, atomically."""
    text = json.dumps(json_clean(data), indent=2, allow_nan=False) + "\n"
    return atomic_write(path, lambda fh: fh.write(text))
