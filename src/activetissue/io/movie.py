"""3D time-lapse movies of nuclei: read a 4D TIFF or a series of 3D TIFFs, write a 4D stack.

Accepted input
--------------
* one 4D TIFF: an ImageJ hyperstack or an OME-TIFF, whose axes (T, Z, Y, X, and C for
  several channels) come from the file's metadata. A multichannel file needs ``channel``.
  A TIFF without axis metadata (as numpy writes it) needs ``axes``, e.g. ``"TZYX"``.
* a folder of 3D TIFFs, or a glob pattern (``"movie/t*.tif"``): one file per time point,
  each a stack (Z, Y, X), in natural sort order (``t2`` before ``t10``).

Voxel size (x, y, z, µm) and frame interval (min) come from the metadata where present
(ImageJ: the resolution tags, ``unit``, ``spacing``, ``finterval``/``tunit``; OME:
``PhysicalSize*`` and ``TimeIncrement``). Values given by the user override them (the
difference is noted). A movie is read one frame (one 3D stack) at a time; a
:class:`Movie` is picklable, so worker processes can read their own frames.

:func:`write_movie` writes an ImageJ hyperstack (T, Z, Y, X) with the voxel size and frame
interval in its metadata, to a temporary file that is renamed into place when complete.
"""

from __future__ import annotations

import glob
import math
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_path
from activetissue.units import conversion_factor, normalize_unit, parse_quantity

TIFF_SUFFIXES = (".tif", ".tiff")
_GLOB_CHARS = re.compile(r"[*?\[]")


# --------------------------------------------------------------------------- text options


def parse_lengths(
    text: str | float | Sequence[float | str],
    *,
    what: str,
    unit: str = "um",
    counts: tuple[int, ...] = (3,),
) -> tuple[float, ...]:
    """Read one or three lengths: ``"0.86,0.86,4"``, ``"0.86,0.86,4um"``, ``"8um"``.

    Parameters
    ----------
    text : str, float or sequence
        Comma-separated values; a unit written after the last value applies to the bare
        ones, a bare number is in ``unit``.
    what : str
        The option's name, for error messages.
    unit : str
        Unit of the result (and of bare numbers), default µm.
    counts : tuple of int
        How many values are allowed (e.g. ``(1, 3)``).

    Returns
    -------
    tuple of float
        The values in ``unit``; each must be positive.
    """
    if isinstance(text, str):
        items = [s.strip() for s in text.split(",")]
    elif isinstance(text, int | float):
        items = [text]
    else:
        items = list(text)
    if len(items) not in counts or any(i == "" for i in items):
        want = " or ".join(str(c) for c in counts)
        raise UserError(f"{what}: expected {want} comma-separated lengths, got {text!r}")
    last = _quantity(items[-1], unit, "length", what)
    values = []
    for item in items:
        q = _quantity(item, last.unit, "length", what)
        try:
            value = q.value * conversion_factor(q.unit, unit)
        except UserError:
            raise UserError(f"{what}: {item!r} cannot be expressed in {unit}") from None
        if not (math.isfinite(value) and value > 0):
            raise UserError(f"{what}: {item!r} must be a positive length")
        values.append(value)
    return tuple(values)


def _quantity(text: object, unit: str, kind: str, what: str) -> Any:
    """parse_quantity, with the option's name in every message."""
    try:
        return parse_quantity(text, unit, kind=kind, what=what)  # type: ignore[arg-type]
    except UserError as exc:
        msg = str(exc)
        raise UserError(msg if msg.startswith(what) else f"{what}: {msg}") from None


def parse_interval(text: str | float, *, what: str = "frame_interval") -> float:
    """A time such as ``"2min"`` or ``"120s"`` in minutes (a bare number is minutes)."""
    q = _quantity(text, "min", "time", what)
    try:
        value = q.value * conversion_factor(q.unit, "min")
    except UserError:
        raise UserError(f"{what}: {text!r} cannot be expressed in minutes") from None
    if not (math.isfinite(value) and value > 0):
        raise UserError(f"{what}: {text!r} must be a positive time")
    return value


# --------------------------------------------------------------------------- the movie


@dataclass
class _Plan:
    """How to read frame t of one TIFF: page indices, or a slice of the whole array."""

    path: str
    axes: str  # axes of ``shape``
    shape: tuple[int, ...]
    pages: np.ndarray | None  # (T, Z) page indices into series 0, or None: load whole
    channel: int | None


@dataclass
class Movie:
    """A 3D time-lapse movie, read one frame at a time.

    Attributes
    ----------
    source : str
        The file, folder or pattern it was read from.
    shape : (int, int, int, int)
        (T, Z, Y, X).
    dtype : numpy dtype
    voxel_size : (float, float, float) or None
        Voxel size (x, y, z) in µm, None where unknown.
    frame_interval : float or None
        Minutes between frames, None where unknown.
    axes : str
        The axes as found in the file (e.g. ``"TZCYX"``).
    channel : int or None
        The channel read from a multichannel file.
    notes : tuple of str
        What was assumed or overridden while reading.
    """

    source: str
    shape: tuple[int, int, int, int]
    dtype: np.dtype
    voxel_size: tuple[float, float, float] | None
    frame_interval: float | None
    axes: str
    channel: int | None = None
    notes: tuple[str, ...] = ()
    _plans: list[_Plan] = field(default_factory=list, repr=False)
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __len__(self) -> int:
        return self.shape[0]

    @property
    def n_frames(self) -> int:
        return self.shape[0]

    def frame(self, t: int) -> np.ndarray:
        """Frame ``t`` as an array (Z, Y, X) of the file's dtype."""
        if not 0 <= t < self.shape[0]:
            raise IndexError(f"frame {t} out of range (movie has {self.shape[0]})")
        if len(self._plans) == 1:
            plan, local = self._plans[0], t
        else:
            plan, local = self._plans[t], 0
        return _read_frame(plan, local, self._cache)

    def frames(self) -> Iterable[np.ndarray]:
        for t in range(self.shape[0]):
            yield self.frame(t)

    def with_metadata(
        self,
        voxel_size: tuple[float, float, float] | None = None,
        frame_interval: float | None = None,
    ) -> Movie:
        """The movie with the user's voxel size and frame interval (noted where they differ)."""
        notes = list(self.notes)
        vox, dt = self.voxel_size, self.frame_interval
        if voxel_size is not None:
            voxel_size = tuple(float(v) for v in voxel_size)  # type: ignore[assignment]
            if vox is not None and not np.allclose(vox, voxel_size, rtol=1e-3):
                notes.append(
                    f"voxel size {_fmt3(voxel_size)} um given; the file says {_fmt3(vox)} um"
                )
            vox = voxel_size
        if frame_interval is not None:
            if dt is not None and not math.isclose(dt, frame_interval, rel_tol=1e-3):
                notes.append(
                    f"frame interval {frame_interval:g} min given; the file says {dt:g} min"
                )
            dt = float(frame_interval)
        return replace(self, voxel_size=vox, frame_interval=dt, notes=tuple(notes), _cache={})

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_cache"] = {}  # open files stay with their process
        return state

    def close(self) -> None:
        for tif in self._cache.values():
            tif.close()
        self._cache.clear()


def _fmt3(v: Sequence[float]) -> str:
    return ",".join(f"{x:g}" for x in v)


def _open(path: str, cache: dict[str, Any]) -> Any:
    import tifffile

    tif = cache.get(path)
    if tif is None:
        if len(cache) >= 4:  # a folder of files: keep only a few open
            for old in list(cache):
                cache.pop(old).close()
        tif = tifffile.TiffFile(path)
        cache[path] = tif
    return tif


def _read_frame(plan: _Plan, t: int, cache: dict[str, Any]) -> np.ndarray:
    tif = _open(plan.path, cache)
    if plan.pages is not None:
        data = tif.asarray(series=0, key=[int(i) for i in plan.pages[t]])
        return np.asarray(data).reshape(len(plan.pages[t]), *data.shape[-2:])
    whole = cache.get(plan.path + "::data")
    if whole is None:
        whole = _arrange(np.asarray(tif.series[0].asarray()), plan.axes, plan.channel)
        cache[plan.path + "::data"] = whole
    return whole[t]


def _arrange(data: np.ndarray, axes: str, channel: int | None) -> np.ndarray:
    """Reorder an array with named axes into (T, Z, Y, X), picking the channel."""
    if "C" in axes:
        data = np.take(data, channel or 0, axis=axes.index("C"))
        axes = axes.replace("C", "")
    for ax in "TZ":
        if ax not in axes:
            data = data[np.newaxis]
            axes = ax + axes
    return np.transpose(data, [axes.index(a) for a in "TZYX"])


# --------------------------------------------------------------------------- metadata


def _unit_um(text: object) -> float | None:
    """Factor from a metadata length unit to µm, or None if it is not a physical length."""
    if text is None:
        return None
    s = str(text).strip().replace("\\u00B5", "µ").replace("\\u00b5", "µ")
    if s.lower() in ("", "pixel", "pixels", "px", "none"):
        return None
    try:
        return conversion_factor(normalize_unit(s), "um")
    except UserError:
        return None


def _time_min(value: object, unit: object) -> float | None:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    if not (math.isfinite(v) and v > 0):
        return None
    try:
        return v * conversion_factor(normalize_unit(str(unit or "s")), "min")
    except UserError:
        return None


def _resolution(tif: Any, axis: str) -> float | None:
    """Pixel size from the X/YResolution tag (pixels per unit), in the file's unit."""
    tag = tif.pages[0].tags.get(f"{axis}Resolution")
    if tag is None:
        return None
    num, den = tag.value if isinstance(tag.value, tuple) else (tag.value, 1)
    if not num or not den:
        return None
    return float(den) / float(num)


def _metadata(tif: Any) -> tuple[tuple[float, float, float] | None, float | None, list[str]]:
    """Voxel size (x, y, z, µm) and frame interval (min) from ImageJ or OME metadata."""
    notes: list[str] = []
    if tif.is_ome and tif.ome_metadata:
        try:
            root = ET.fromstring(tif.ome_metadata)
        except ET.ParseError:
            return None, None, ["OME metadata could not be parsed"]
        pixels = next((el for el in root.iter() if el.tag.endswith("Pixels")), None)
        if pixels is None:
            return None, None, notes
        sizes = []
        for ax in "XYZ":
            value = pixels.get(f"PhysicalSize{ax}")
            factor = _unit_um(pixels.get(f"PhysicalSize{ax}Unit", "µm"))
            if value is None or factor is None:
                sizes = []
                break
            sizes.append(float(value) * factor)
        dt = _time_min(pixels.get("TimeIncrement"), pixels.get("TimeIncrementUnit", "s"))
        vox = tuple(sizes) if len(sizes) == 3 and all(s > 0 for s in sizes) else None
        return vox, dt, notes  # type: ignore[return-value]
    meta = tif.imagej_metadata if tif.is_imagej else None
    if meta:
        factor = _unit_um(meta.get("unit"))
        dt = _time_min(meta.get("finterval"), meta.get("tunit", "s"))
        vx, vy = _resolution(tif, "X"), _resolution(tif, "Y")
        vz = meta.get("spacing")
        if factor is None or vx is None or vy is None or vz is None:
            return None, dt, notes
        return (vx * factor, vy * factor, float(vz) * factor), dt, notes
    return None, None, notes


# --------------------------------------------------------------------------- reading


def _natural_key(path: str) -> list[Any]:
    return [int(tok) if tok.isdigit() else tok.lower() for tok in re.split(r"(\d+)", path)]


def _series_axes(tif: Any, axes: str | None, path: str) -> tuple[str, tuple[int, ...], bool]:
    """Axes and shape of series 0 (without length-1 extras); whether they came from metadata."""
    series = tif.series[0]
    if axes is not None:
        want = axes.upper().replace(" ", "")
        shape = tuple(int(s) for s in series.shape)
        if len(want) != len(shape) or set(want) - set("TZCYX") or len(set(want)) != len(want):
            raise UserError(
                f"{path}: axes={axes!r} does not fit the data of shape {shape} "
                "(one letter per dimension among T, Z, C, Y, X)"
            )
        return want, shape, False
    full_axes = series.get_axes(False)
    full_shape = tuple(int(s) for s in series.get_shape(False))
    keep = [(a, s) for a, s in zip(full_axes, full_shape, strict=True) if s > 1 or a in "TZCYX"]
    ax = "".join(a for a, _ in keep)
    shape = tuple(s for _, s in keep)
    known = (tif.is_imagej or tif.is_ome) and not (set(ax) - set("TZCYX"))
    return ax, shape, known


def _plan_for(tif: Any, path: str, axes: str, shape: tuple[int, ...], channel: int | None) -> _Plan:
    """Read frames page by page where every page is one (Y, X) plane."""
    series = tif.series[0]
    page_axes = str(series.keyframe.axes)
    lead = axes[:-2]
    if axes.endswith("YX") and page_axes in ("YX", "YXS") and "S" not in axes:
        lead_shape = shape[:-2]
        if int(np.prod(lead_shape, dtype=np.int64)) == len(series):
            idx = np.arange(len(series)).reshape(lead_shape)
            # idx has axes ``lead``; bring it to (T, Z), choosing the channel.
            if "C" in lead:
                idx = np.take(idx, channel or 0, axis=lead.index("C"))
                lead = lead.replace("C", "")
            for ax in "TZ":
                if ax not in lead:
                    idx = idx[np.newaxis]
                    lead = ax + lead
            pages = np.transpose(idx, [lead.index("T"), lead.index("Z")])
            return _Plan(path, axes, shape, pages, channel)
    return _Plan(path, axes, shape, None, channel)


def _check_channel(axes: str, shape: tuple[int, ...], channel: int | None, path: str) -> None:
    n_c = shape[axes.index("C")] if "C" in axes else 1
    if channel is None and n_c > 1:
        raise UserError(
            f"{path}: the file has {n_c} channels; choose one with channel (0-{n_c - 1})"
        )
    if channel is not None and not 0 <= channel < n_c:
        raise UserError(f"channel={channel}: out of range (the file has {n_c} channel(s))")


def _open_tiff(path: Path) -> Any:
    import tifffile

    try:
        return tifffile.TiffFile(str(path))
    except Exception as exc:  # tifffile raises several types for a bad file
        raise UserError(f"{path}: not a readable TIFF file ({exc})") from None


def _describe(axes: str, shape: tuple[int, ...]) -> str:
    return ", ".join(f"{a}={s}" for a, s in zip(axes, shape, strict=True) if s > 1)


def read_movie(
    source: str | os.PathLike[str],
    *,
    channel: int | None = None,
    axes: str | None = None,
    voxel_size: Sequence[float] | None = None,
    frame_interval: float | None = None,
) -> Movie:
    """Open a 4D TIFF, or a folder / glob of 3D TIFFs, as a :class:`Movie`.

    Parameters
    ----------
    source : path-like or str
        A ``.tif``/``.tiff`` file (ImageJ hyperstack, OME-TIFF), a folder of 3D TIFFs, or a
        glob pattern of them (one file per time point, natural sort order).
    channel : int, optional
        Channel to read from a multichannel file (required when it has several).
    axes : str, optional
        The axes of a file whose metadata does not name them, e.g. ``"TZYX"`` or
        ``"TZCYX"`` (one letter per dimension of the stored array).
    voxel_size : (float, float, float), optional
        Voxel size (x, y, z) in µm; overrides the metadata.
    frame_interval : float, optional
        Minutes between frames; overrides the metadata.

    Returns
    -------
    Movie
        Frames of shape (Z, Y, X); ``voxel_size``/``frame_interval`` None where neither the
        file nor the user gives them.

    Raises
    ------
    UserError
        If the input is missing or unreadable, is not 4D (a 2D image or a single 3D stack),
        has several channels and no ``channel``, or its files differ in shape.
    """
    text = os.fspath(source)
    p = Path(text)
    if p.is_dir():
        files = [str(f) for f in p.iterdir() if f.suffix.lower() in TIFF_SUFFIXES]
        if not files:
            raise UserError(f"{p}: the folder holds no .tif/.tiff files")
        movie = _read_series(sorted(files, key=_natural_key), text, channel, axes)
    elif _GLOB_CHARS.search(text) and not p.exists():
        files = [f for f in glob.glob(text) if Path(f).is_file()]
        if not files:
            raise UserError(f"{text}: no file matches the pattern")
        movie = _read_series(sorted(files, key=_natural_key), text, channel, axes)
    elif p.is_file():
        if p.suffix.lower() not in TIFF_SUFFIXES:
            raise UserError(
                f"{p}: unknown movie type {p.suffix!r} (expected a .tif/.tiff file or a folder "
                "of them; convert other formats to OME-TIFF, e.g. with Fiji or bioio)"
            )
        movie = _read_one(p, channel, axes)
    else:
        raise UserError(f"{p}: no such file or folder")
    return movie.with_metadata(
        None if voxel_size is None else tuple(voxel_size),  # type: ignore[arg-type]
        frame_interval,
    )


def _read_one(path: Path, channel: int | None, axes: str | None) -> Movie:
    tif = _open_tiff(path)
    try:
        ax, shape, known = _series_axes(tif, axes, str(path))
        if not known and axes is None:
            raise UserError(
                f"{path}: the file does not say which axes are time and z (shape "
                f"{shape}); give axes, e.g. axes='TZYX', or save it as an ImageJ hyperstack "
                "or OME-TIFF"
            )
        if "Y" not in ax or "X" not in ax or not ax.endswith("YX"):
            raise UserError(f"{path}: expected the last two axes to be Y, X, got {ax!r}")
        _check_channel(ax, shape, channel, str(path))
        size = dict(zip(ax, shape, strict=True))
        n_t, n_z = size.get("T", 1), size.get("Z", 1)
        if n_t < 2 or n_z < 2:
            what = (
                "a 2D image"
                if n_z < 2 and n_t < 2
                else ("a 2D movie (T, Y, X)" if n_z < 2 else "a single 3D stack (Z, Y, X)")
            )
            raise UserError(
                f"{path}: {what} ({_describe(ax, shape)}); tracking needs a 4D movie "
                "(T, Z, Y, X) or a folder of 3D stacks, one per time point"
            )
        plan = _plan_for(tif, str(path), ax, shape, channel)
        vox, dt, notes = _metadata(tif)
        dtype = np.dtype(tif.series[0].dtype)
    finally:
        tif.close()
    return Movie(
        source=str(path),
        shape=(n_t, n_z, size["Y"], size["X"]),
        dtype=dtype,
        voxel_size=vox,
        frame_interval=dt,
        axes=ax,
        channel=channel,
        notes=tuple(notes),
        _plans=[plan],
    )


def _read_series(files: list[str], source: str, channel: int | None, axes: str | None) -> Movie:
    plans: list[_Plan] = []
    first_shape: tuple[int, int, int] | None = None
    vox = None
    notes: list[str] = []
    dtype = None
    for f in files:
        tif = _open_tiff(Path(f))
        try:
            ax, shape, known = _series_axes(tif, axes, f)
            if not known and axes is None:
                # A 3D TIFF without axis metadata: its pages are the z planes.
                if len(shape) != 3:
                    raise UserError(
                        f"{f}: expected a 3D stack (Z, Y, X), got shape {shape}; give axes, "
                        "e.g. axes='ZYX' or 'ZCYX'"
                    )
                ax = "ZYX"
            _check_channel(ax, shape, channel, f)
            size = dict(zip(ax, shape, strict=True))
            if size.get("T", 1) > 1:
                raise UserError(
                    f"{f}: holds {size['T']} time points; a folder must hold one 3D stack per file"
                )
            if size.get("Z", 1) < 2:
                raise UserError(
                    f"{f}: a 2D image ({_describe(ax, shape)}); each file must be a 3D "
                    "stack (Z, Y, X)"
                )
            zyx = (size["Z"], size["Y"], size["X"])
            if first_shape is None:
                first_shape = zyx
                vox, _, notes = _metadata(tif)
                dtype = np.dtype(tif.series[0].dtype)
            elif zyx != first_shape:
                raise UserError(
                    f"{f}: stack shape {zyx} differs from the first file's {first_shape} "
                    f"({files[0]})"
                )
            plans.append(_plan_for(tif, f, ax, shape, channel))
        finally:
            tif.close()
    if len(files) < 2:
        raise UserError(
            f"{source}: only one 3D stack found; tracking needs at least two time points"
        )
    assert first_shape is not None and dtype is not None
    # A 3D file's own frame interval (if any) says nothing about the series.
    notes = [*notes, f"{len(files)} files read in natural sort order"]
    return Movie(
        source=source,
        shape=(len(files), *first_shape),
        dtype=dtype,
        voxel_size=vox,
        frame_interval=None,
        axes="T+" + (axes or "ZYX"),
        channel=channel,
        notes=tuple(notes),
        _plans=plans,
    )


# --------------------------------------------------------------------------- writing


def write_movie(
    path: str | os.PathLike[str],
    frames: np.ndarray | Iterable[np.ndarray],
    *,
    voxel_size: Sequence[float],
    frame_interval: float,
    shape: Sequence[int] | None = None,
) -> Path:
    """Write a uint16 4D stack (T, Z, Y, X) as an ImageJ hyperstack, atomically.

    Parameters
    ----------
    path : path-like
        Target ``.tif`` file; written to a temporary file beside it and renamed when done,
        so an interrupted write leaves no partial movie.
    frames : ndarray (T, Z, Y, X) or iterable of ndarray (Z, Y, X)
        The data; an iterable (with ``shape``) is written frame by frame without holding
        the whole movie in memory.
    voxel_size : (float, float, float)
        Voxel size (x, y, z), µm (stored as resolution, ``spacing`` and ``unit=um``).
    frame_interval : float
        Minutes between frames (stored as ``finterval`` in seconds).
    shape : (int, int, int, int), optional
        (T, Z, Y, X); required when ``frames`` is an iterable.
    """
    import tifffile

    p = Path(path)
    vx, vy, vz = (float(v) for v in voxel_size)
    if isinstance(frames, np.ndarray):
        if frames.ndim != 4:
            raise UserError(f"write_movie: expected a 4D array (T, Z, Y, X), got {frames.shape}")
        shape = frames.shape
        data: Any = frames.astype(np.uint16, copy=False)
    else:
        if shape is None or len(shape) != 4:
            raise UserError("write_movie: give shape=(T, Z, Y, X) with an iterable of frames")

        def planes() -> Iterable[np.ndarray]:
            for frame in frames:
                yield from np.asarray(frame, dtype=np.uint16)

        data = planes()
    with atomic_path(p) as tmp:
        tifffile.imwrite(
            tmp,
            data,
            shape=tuple(int(s) for s in shape),
            dtype=np.uint16,
            imagej=True,
            resolution=(1.0 / vx, 1.0 / vy),
            metadata={
                "axes": "TZYX",
                "spacing": vz,
                "unit": "um",
                "finterval": float(frame_interval) * 60.0,
            },
        )
    return p
