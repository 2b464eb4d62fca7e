"""Parameter sets: the shipped presets (``data/presets.toml``) and preset files.

A preset names model parameters (Γ, σ, p_t and the reading they were calibrated under)
with their uncertainties, and the physical units that go with them: the time unit τ in
seconds, the length unit R in µm and the force unit K·R in dyn. ``ectoderm`` is the
default of :class:`~activetissue.model.parameters.ModelParameters`, of run configs and of
the command line; ``[model] preset = "mesendoderm"`` in a config selects another, and any
key given beside it overrides the preset's value.

A preset file is the same thing in a file of its own: ``activetissue calibrate`` writes
one (``calib/preset.toml``), and every place that takes a preset's name takes its path
(``--set model.preset=calib/preset.toml``, ``[model] preset = "calib/preset.toml"``,
``activetissue predict calib/preset.toml``). Its form is that of ``data/presets.toml``:

.. code-block:: toml

    [calib]                       # the preset's table (any one name)
    description = "..."
    source = "..."                # how it was obtained, in words
    [calib.model]                 # model keys: Γ, σ, p_t and the reading
    adhesion = 0.04
    active_force = 0.9
    persistence_time = 0.06
    xi_normalization = "chi"
    [calib.error]                 # standard errors of the calibrated model values
    active_force = 0.05
    [calib.units]                 # each {value, error}: one standard error
    time_unit_s = { value = 3.7, error = 1.3 }
    length_unit_um = { value = 8.0, error = 1.0 }
    force_unit_dyn = { value = 2.8e-4, error = 0.9e-4 }
    [calib.surface_tension]       # optional: the model's γ at this point (K)
    value = 0.017
    error = 0.003
    source = "activetissue tension --cells 500 ..."
    [calib.calibration]           # optional: what it was calibrated from (provenance)

A file holding a single table with no preset's name (``[model]``, ``[units]`` at the top)
is read too, named after the file. :func:`preset_text` writes the form above.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from activetissue.errors import UserError
from activetissue.options import check_keys

DEFAULT_PRESET = "ectoderm"
UNIT_KEYS = ("time_unit_s", "length_unit_um", "force_unit_dyn")
"""The physical units a preset carries, each ``{value, error}``."""
PRESET_KEYS = (
    "description",
    "source",
    "model",
    "error",
    "units",
    "surface_tension",
    "calibration",
)
"""The keys of a preset's table (the last two optional)."""


@dataclass(frozen=True)
class Preset:
    """One parameter set, shipped or read from a file.

    Attributes
    ----------
    name : str
        The preset's name (``"ectoderm"``), or the path of its file as it was given.
    description : str
        One line on what it is.
    source : str
        Where its values come from.
    model : dict
        Model keys and values (natural units).
    error : dict
        Standard errors of the model values that were calibrated.
    units : dict
        ``time_unit_s``, ``length_unit_um``, ``force_unit_dyn``, each ``{value, error}``.
    surface_tension : dict or None
        The model's surface tension γ at this point, ``{value, error, unit: "K", source}``
        (K = the force unit over the length unit), when one was measured and recorded;
        fusion's rescaling to minutes uses it.
    calibration : dict
        What the preset was calibrated from (tracks, targets, grid, reading, estimator),
        for a preset that ``activetissue calibrate`` wrote; empty otherwise.
    path : str or None
        The file it was read from (None for a shipped preset).
    sha256 : str or None
        The file's SHA-256 digest (None for a shipped preset).
    """

    name: str
    description: str
    source: str
    model: dict[str, Any]
    error: dict[str, float]
    units: dict[str, dict[str, float]]
    surface_tension: dict[str, Any] | None = None
    calibration: dict[str, Any] = field(default_factory=dict)
    path: str | None = None
    sha256: str | None = None

    @property
    def time_unit_s(self) -> float:
        return float(self.units["time_unit_s"]["value"])

    @property
    def length_unit_um(self) -> float:
        return float(self.units["length_unit_um"]["value"])

    @property
    def force_unit_dyn(self) -> float:
        return float(self.units["force_unit_dyn"]["value"])

    def unit_error(self, key: str) -> float:
        """The standard error of one of :data:`UNIT_KEYS` (0 where none is given)."""
        return float(self.units[key].get("error", 0.0) or 0.0)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "model": dict(self.model),
            "error": dict(self.error),
            "units": {k: dict(v) for k, v in self.units.items()},
            "surface_tension": None if self.surface_tension is None else dict(self.surface_tension),
            "calibration": dict(self.calibration),
            "path": self.path,
            "sha256": self.sha256,
        }


@functools.cache
def _table() -> dict[str, Any]:
    text = resources.files("activetissue").joinpath("data/presets.toml").read_text("utf-8")
    return tomllib.loads(text)


_loaded: dict[str, Preset] = {}
"""Preset files read in this process, by the path as given (the latest last)."""
_stamps: dict[str, tuple[int, int]] = {}
"""The modification time and size of each file of :data:`_loaded` when it was read."""


def preset_names() -> tuple[str, ...]:
    """Names of the shipped presets."""
    return tuple(_table())


def known_presets() -> tuple[str, ...]:
    """The shipped presets, then the preset files read in this process (the latest first).

    :meth:`~activetissue.model.parameters.ModelParameters.preset` names the preset a
    parameter set was built from, else the first of these whose values it has, so that a
    run at a preset file's point records the file and takes its units.
    """
    return (*preset_names(), *reversed(tuple(_loaded)))


def preset_model(name: str) -> dict[str, Any]:
    """The model values of a preset of :func:`known_presets`, as read (no file is read
    again, and the order of :func:`known_presets` stays as it is)."""
    if name in _loaded:
        return dict(_loaded[name].model)
    return dict(_table()[name].get("model", {}))


def is_preset_path(name: Any) -> bool:
    """Whether ``name`` is meant as a file (a path object, or text ending in ``.toml`` or
    holding a directory separator) rather than a shipped preset's name."""
    if isinstance(name, os.PathLike):
        return True
    return isinstance(name, str) and (
        name.endswith(".toml") or "/" in name or os.sep in name or Path(name).is_file()
    )


def relative_to(name: Any, base_dir: str | os.PathLike[str]) -> Any:
    """A preset named in a file (a config's or a sweep's ``[model] preset``): a relative
    preset path is taken from that file's folder, as its other paths are; a shipped name
    (or anything else) is returned as it is."""
    if not isinstance(name, str) or name in _table() or not is_preset_path(name):
        return name
    return name if Path(name).is_absolute() else os.path.join(os.fspath(base_dir), name)


def load_preset(name: str | os.PathLike[str]) -> Preset:
    """The shipped preset ``name``, or the preset file at that path.

    Raises
    ------
    UserError
        One line: an unknown name (listing the known ones), a missing file, or a file
        that is not a preset (naming the key or value at fault).
    """
    table = _table()
    if isinstance(name, str) and name in table:
        return _preset(name, table[name], where=f"preset {name}")
    if is_preset_path(name):
        return load_preset_file(name)
    raise UserError(
        f"model.preset: {name!r} is not one of {', '.join(table)} (or a preset file, e.g. "
        "calib/preset.toml)"
    )


def load_preset_file(path: str | os.PathLike[str]) -> Preset:
    """Read a preset file (see the module notes) and remember it (:func:`known_presets`).

    Raises
    ------
    UserError
        A missing file, malformed TOML, an unknown key, a unit without a positive value.
    """
    given = os.fspath(path)
    p = Path(given)
    stamp = _stamp(p)
    cached = _loaded.get(given)
    if cached is not None and stamp in (None, _stamps.get(given)):
        _loaded[given] = _loaded.pop(given)  # named again: the latest
        return cached  # unchanged (or gone since): what this process read
    if stamp is None:
        raise UserError(f"model.preset: {given}: no such preset file")
    raw = p.read_bytes()
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise UserError(f"model.preset: {given}: not a TOML preset file ({exc})") from None
    if "model" in data or "units" in data:
        body = data
    else:
        tables = [k for k, v in data.items() if isinstance(v, dict)]
        if len(tables) != 1:
            raise UserError(
                f"model.preset: {given}: expected one preset table (e.g. [calib] with "
                f"[calib.model] and [calib.units]), found {len(tables)}"
            )
        body = data[tables[0]]
    preset = _preset(given, body, where=given, path=given)
    preset = Preset(**{**preset.__dict__, "sha256": hashlib.sha256(raw).hexdigest()})
    _loaded.pop(given, None)
    _loaded[given] = preset
    _stamps[given] = stamp
    return preset


def _stamp(p: Path) -> tuple[int, int] | None:
    """A file's modification time and size (None when it is not a file)."""
    try:
        st = p.stat()
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size) if p.is_file() else None


def _preset(name: str, t: Mapping[str, Any], *, where: str, path: str | None = None) -> Preset:
    """A preset from its table, checked (``where`` names it in messages)."""
    if not isinstance(t, Mapping):
        raise UserError(f"{where}: expected a table")
    check_keys(t, PRESET_KEYS, prefix=f"{where}: ")
    model = t.get("model", {})
    if not isinstance(model, Mapping):
        raise UserError(f"{where}: model: expected a table of model keys")
    for key, value in model.items():
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            raise UserError(f"{where}: model.{key}: expected a number or a word, got {value!r}")
    units: dict[str, dict[str, float]] = {}
    for key, entry in t.get("units", {}).items():
        if key not in UNIT_KEYS:
            raise UserError(f"{where}: units.{key}: unknown unit (known: {', '.join(UNIT_KEYS)})")
        units[key] = _unit(f"{where}: units.{key}", entry)
    if path is not None:  # a file must carry all its units: nothing to fall back to
        for key in UNIT_KEYS:
            if key not in units:
                raise UserError(
                    f"{where}: units.{key}: missing (e.g. {{ value = 8.0, error = 1.0 }})"
                )
    errors = {}
    for key, value in t.get("error", {}).items():
        errors[key] = _number(f"{where}: error.{key}", value, minimum=0.0)
    gamma = t.get("surface_tension")
    if gamma is not None:
        if not isinstance(gamma, Mapping) or "value" not in gamma:
            raise UserError(f"{where}: surface_tension: expected {{value, error, source}} (K)")
        gamma = {
            **gamma,
            "value": _number(f"{where}: surface_tension.value", gamma["value"]),
            "error": _number(
                f"{where}: surface_tension.error", gamma.get("error", 0.0), minimum=0.0
            ),
            "unit": str(gamma.get("unit", "K")),
        }
        if gamma["unit"] != "K":
            raise UserError(f"{where}: surface_tension.unit: {gamma['unit']!r} (must be K)")
    calibration = t.get("calibration", {})
    if not isinstance(calibration, Mapping):
        raise UserError(f"{where}: calibration: expected a table")
    return Preset(
        name=name,
        description=str(t.get("description", "")),
        source=str(t.get("source", "")),
        model=dict(model),
        error=errors,
        units=units,
        surface_tension=None if gamma is None else dict(gamma),
        calibration=dict(calibration),
        path=path,
    )


def _number(name: str, value: Any, *, minimum: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise UserError(f"{name}: expected a finite number, got {value!r}")
    if minimum is not None and value < minimum:
        raise UserError(f"{name}: {value!r} is below {minimum:g}")
    return float(value)


def _unit(name: str, entry: Any) -> dict[str, float]:
    if not isinstance(entry, Mapping) or "value" not in entry:
        raise UserError(f"{name}: expected {{ value = ..., error = ... }}")
    value = _number(f"{name}.value", entry["value"])
    if not value > 0:
        raise UserError(f"{name}.value: {value!r} must be > 0")
    out = {"value": value}
    if "error" in entry:
        out["error"] = _number(f"{name}.error", entry["error"], minimum=0.0)
    return out


# --------------------------------------------------------------------------- writing


def _toml_value(value: Any) -> str:
    """One TOML value: a number, a word, a list or an inline table (None is left out)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"TOML has no {value!r}")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # TOML basic strings escape as JSON
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value if _writable(v)) + "]"
    if isinstance(value, Mapping):
        items = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items() if _writable(v)]
        return "{ " + ", ".join(items) + " }" if items else "{}"
    raise ValueError(f"cannot write {value!r} as TOML")


def _writable(value: Any) -> bool:
    return value is not None and not (isinstance(value, float) and not math.isfinite(value))


def _toml_key(key: str) -> str:
    return key if key.replace("_", "").replace("-", "").isalnum() else json.dumps(key)


def preset_text(preset: Preset, table: str = "calibrated", comment: str = "") -> str:
    """A preset as the text of a preset file (the form of ``data/presets.toml``).

    Parameters
    ----------
    preset : Preset
        What to write; ``name``, ``path`` and ``sha256`` are not written.
    table : str
        The preset's table name in the file.
    comment : str
        Lines written as TOML comments at the top.
    """
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    lines += [
        f"[{table}]",
        f"description = {_toml_value(preset.description)}",
        f"source = {_toml_value(preset.source)}",
    ]
    for section, values in (
        ("model", preset.model),
        ("error", preset.error),
        ("units", preset.units),
        ("surface_tension", preset.surface_tension or {}),
        ("calibration", preset.calibration),
    ):
        if not values and section in ("surface_tension", "calibration"):
            continue
        lines += ["", f"[{table}.{section}]"]
        lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in values.items() if _writable(v)]
    return "\n".join(lines) + "\n"
