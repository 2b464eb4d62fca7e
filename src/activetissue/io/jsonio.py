"""Atomic writes and strict JSON for every output file of the package.

A file is written to a temporary file in its folder and renamed over the target, so an
interrupted write never leaves a half-written file in place of a good one
(:func:`atomic_path`, and :func:`atomic_write` for writers that take an open file). A new
file gets the permissions a plain ``open()`` would give it (0666 less the umask, or what
the folder's default ACL says), so collaborators who may read the folder may read its
results; a file written over keeps its mode. The temporary file is ``.NAME.PID.tmp`` (one
per target and process); one a killed process left is removed by the next write of the
target. JSON is strict: NaN and ±inf become null, numpy scalars and arrays become Python
numbers and lists.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import stat
import threading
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


_writing: set[str] = set()
"""The temporary files this process is writing now (another thread's is not stale)."""
_writing_lock = threading.Lock()


def _key(path: Path) -> str:
    return os.path.abspath(path)


def create_file(path: str | os.PathLike[str], *, exclusive: bool = False) -> int:
    """Create ``path`` empty, as ``open()`` would: the kernel applies the umask and the
    folder's default ACL to 0666. Returns its permission bits. An existing file is left as
    it is (``exclusive``: refused, :class:`FileExistsError`)."""
    flags = os.O_CREAT | os.O_WRONLY | (os.O_EXCL if exclusive else 0)
    fd = os.open(path, flags, 0o666)
    try:
        return stat.S_IMODE(os.fstat(fd).st_mode)
    finally:
        os.close(fd)


def _temporary_name(name: str) -> str:
    """``.NAME.PID.tmp``; a thread other than the main one adds its id (two threads may
    write one target)."""
    tag = str(os.getpid())
    if threading.current_thread() is not threading.main_thread():
        tag += f"-{threading.get_native_id()}"
    return f".{name}.{tag}.tmp"


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (signal 0 tests for it; on Windows it would end it)."""
    if os.name == "nt":
        return True
    if pid <= 0:
        return False  # 0 and below name process groups, not a writer
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):
        return False
    except PermissionError:
        return True  # another user's
    return True


def _clear_stale(target: Path) -> None:
    """Remove the temporary files of ``target`` that no running process is writing: those
    of a process killed mid-write (their pid is gone, or is this process's own but none of
    its writes), and the random-named ones of earlier versions."""
    prefix, me = f".{target.name}.", os.getpid()
    with contextlib.suppress(OSError):
        for entry in os.scandir(target.parent):
            name = entry.name
            if not (name.startswith(prefix) and name.endswith(".tmp")):
                continue
            tag = name[len(prefix) : -len(".tmp")]
            head = tag.split("-", 1)[0]
            if head.isdigit():
                pid = int(head)
                with _writing_lock:
                    busy = _key(target.with_name(name)) in _writing if pid == me else _alive(pid)
                if busy:
                    continue
            elif "." in tag:  # another target's (".a.json.bak.123.tmp" is not ".a.json"'s)
                continue
            with contextlib.suppress(OSError):
                os.unlink(target.with_name(name))


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, fsync: bool = False) -> Iterator[Path]:
    """A temporary path beside ``path``, renamed to ``path`` when the block ends without error.

    For writers that take a file name (Parquet, GSD, TIFF, NumPy given an open file). The
    temporary file exists, empty, when the block starts: made as ``open()`` makes a file,
    so a writer that opens it keeps the mode the umask and the folder's default ACL give.
    On success it gets the mode of the file it replaces, if there is one, or else that
    mode again if the writer changed it; then it is renamed over ``path``. It is removed
    when the block raises, so ``path`` keeps its old content. ``fsync`` flushes it to the
    disk first (checkpoints). The folder is made if needed.

    Examples
    --------
    >>> with atomic_path(out / "rows.parquet") as tmp:  # doctest: +SKIP
    ...     pq.write_table(table, tmp)
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    _clear_stale(p)
    tmp = p.with_name(_temporary_name(p.name))
    with _writing_lock:
        _writing.add(_key(tmp))
    try:
        created = create_file(tmp, exclusive=True)
        yield tmp
        if fsync:
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        try:
            mode = stat.S_IMODE(os.stat(p).st_mode)  # a file written over keeps its mode
        except FileNotFoundError:
            mode = created
        if stat.S_IMODE(os.stat(tmp).st_mode) != mode:
            os.chmod(tmp, mode)
        os.replace(tmp, p)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        with _writing_lock:
            _writing.discard(_key(tmp))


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
