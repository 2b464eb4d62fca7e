"""Options of an assay as one typed, frozen object.

An assay's settings (:class:`~activetissue.assays.compression.CompressionOptions`,
:class:`~activetissue.assays.fusion.FusionOptions`, ...) are a frozen dataclass whose
fields carry their unit, a one-line description and a validator, declared with
:func:`option`. The same object is what the Python call takes, what ``--set KEY=VALUE``
builds (:meth:`Options.from_overrides`), what ``--help`` lists (:meth:`Options.help_rows`),
what a run's ``summary.json`` records (:meth:`Options.to_dict`) and what a later analysis
reads back (:meth:`Options.from_dict`), so a value travels as a field from the command line
to its use. ::

    @dataclasses.dataclass(frozen=True)
    class HoldOptions(Options):
        hold_time: float = option(500.0, unit="τ", help="Time the plates are held.",
                                  check=lambda name, v: _checks.positive(name, v))

    HoldOptions.from_overrides(["hold_time=3000"]).hold_time   # 3000.0
"""

from __future__ import annotations

import dataclasses
import os
import tomllib
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, ClassVar, Self

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.units import normalize_unit, parse_quantity, to_unit, unit_kind

Check = Callable[[str, Any], Any]
"""A field's validator: ``check(name, value)`` returns the value (normalised, e.g. an int
to a float, or None for "unset") or raises :class:`~activetissue.errors.UserError` naming
``name``. What it returns is what the field holds."""


def option(
    default: Any = dataclasses.MISSING,
    *,
    default_factory: Callable[[], Any] | None = None,
    unit: str = "",
    help: str = "",
    check: Check | None = None,
) -> Any:
    """A field of an :class:`Options` class, with its unit, description and validator.

    Parameters
    ----------
    default
        The default value (a tuple for a sequence: the object is frozen).
    default_factory : callable, optional
        Makes the default, in place of ``default``, when the object is made (a value read
        from a data file, not at import).
    unit : str
        The unit of a number (``"τ"``, ``"R"``, ``"R/τ"``, ``"K·R"``, ``"µm"``, ``"s"``);
        empty for a count, a fraction or a word.
    help : str
        What the option does, one sentence first (``--help`` shows the first sentence).
    check : callable(name, value), optional
        Validator run by :meth:`Options.validate`.
    """
    metadata = {"unit": unit, "help": help, "check": check}
    if default_factory is not None:
        return dataclasses.field(default_factory=default_factory, metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``key=value`` and read the value as TOML (or a bare string)."""
    if "=" not in text:
        raise UserError(f"--set {text!r}: expected key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    raw = raw.strip()
    if not key:
        raise UserError(f"--set {text!r}: empty key")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def check_keys(
    keys: Iterable[str],
    names: Sequence[str],
    *,
    given_as: str | None = None,
    others: str = "",
    prefix: str = "",
) -> None:
    """Refuse a key that is not one of ``names``: the one check of unknown keys.

    The message is ``--set KEY: unknown key (one of ...)`` with ``given_as="--set"``,
    ``PREFIXKEY: unknown key (one of ...)`` with a ``prefix`` (``"model."``), else
    ``KEY: unknown option (one of ...)``; ``others`` names what else is accepted
    (``"model.KEY"``).

    Raises
    ------
    UserError
        The first key that is not one of ``names``.
    """
    for key in keys:
        if key not in names:
            if given_as:
                what = f"{given_as} {prefix}{key}: unknown key"
            else:
                what = f"{prefix}{key}: unknown key" if prefix else f"{key}: unknown option"
            also = f"{others} or " if others else ""
            raise UserError(f"{what} ({also}one of {', '.join(names)})")


def model_unit(unit: str) -> Any:
    """A field holding the physical value of one of the model's units, unset by default.

    ``unit`` is ``"µm"`` (R), ``"s"`` (τ) or ``"dyn"`` (K·R). Unset, an assay takes it from
    the parameters' preset (:mod:`activetissue.presets`), or from the default preset for a
    custom set.
    """
    text = {
        "µm": "R in µm; default: that of the parameters' preset (:mod:`activetissue.presets`), "
        "or of the default preset for a custom set.",
        "s": "τ in s; default as for ``length_unit_um``.",
        "dyn": "K·R in dyn; default as for ``length_unit_um``.",
    }[unit]
    return option(None, unit=unit, help=text, check=_checks.optional(_checks.positive))


def _plain(value: Any) -> Any:
    """A field's value as JSON/TOML writes it (tuples as lists, tables as dicts)."""
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _frozen(value: Any) -> Any:
    """A value read back from JSON/TOML as a frozen object stores it (lists as tuples)."""
    if isinstance(value, list):
        return tuple(_frozen(v) for v in value)
    if isinstance(value, Mapping):
        return {k: _frozen(v) for k, v in value.items()}
    return value


@dataclasses.dataclass(frozen=True)
class Options:
    """Base class of an assay's options (and of the model's parameters): typed fields declared
    with :func:`option`."""

    key_prefix: ClassVar[str] = ""
    """What the messages put before a field's name (``"model."`` for the model's keys)."""

    def validate(self) -> Self:
        """Check every field (and :meth:`check_together`); return the options, normalised.

        Raises
        ------
        UserError
            Naming the first field out of range.
        """
        changes = {}
        for f in dataclasses.fields(self):
            check = f.metadata.get("check")
            if check is not None:
                value = check(self.key_prefix + f.name, getattr(self, f.name))
                if value is not getattr(self, f.name):
                    changes[f.name] = value
        out = dataclasses.replace(self, **changes) if changes else self
        out.check_together()
        # Checked once: a call handed these options (from_keywords with no keyword) takes
        # them as they are. Not a field, so equality and the record ignore it.
        object.__setattr__(out, "_checked", True)
        return out

    def check_together(self) -> None:
        """Checks that involve several fields (none by default); raise UserError."""

    def to_dict(self) -> dict[str, Any]:
        """Every field and its value (sequences as lists), in declaration order."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The options' names, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, strict: bool = True) -> Self:
        """Options from a mapping (a summary's record, a TOML table), validated.

        Keys absent take their default. With ``strict`` an unknown key is an error;
        without, it is ignored (a record written by a later version).
        """
        names = cls.field_names()
        if strict:
            check_keys(sorted(data), names, prefix=cls.key_prefix)
        return cls(**{k: _frozen(v) for k, v in data.items() if k in names}).validate()

    @classmethod
    def from_record(cls, data: Mapping[str, Any]) -> Self:
        """The options a finished run recorded, read back without refusing it.

        Unlike :meth:`from_dict`, for a record already written: unknown keys (a later
        version's) are ignored, and a value today's checks refuse but an earlier version
        accepted (``orient = "no"``, ``output_every = 0``) takes the field's default, with
        a warning: the run happened, and its analysis must still read it. A record that
        today's checks accept reads as :meth:`from_dict` reads it.
        """
        import logging

        try:
            return cls.from_dict(data, strict=False)
        except UserError:
            pass
        defaults = cls()
        values = {}
        for f in dataclasses.fields(cls):
            if f.name not in data:
                continue
            value, check = _frozen(data[f.name]), f.metadata.get("check")
            try:
                checked = check(cls.key_prefix + f.name, value) if check is not None else value
            except UserError as exc:
                logging.getLogger(__name__).warning(
                    "%s: the record's %s = %r is read as the default %r (%s)",
                    cls.__name__,
                    f.name,
                    value,
                    getattr(defaults, f.name),
                    exc,
                )
                continue
            values[f.name] = checked
        return cls(**values)  # as it ran: the fields' rules together are not asked again

    @classmethod
    def check_keys(
        cls, keys: Iterable[str], *, given_as: str | None = None, others: str = ""
    ) -> None:
        """Refuse a key that is no field: the one check of unknown keys.

        The message is ``--set KEY: unknown key (one of ...)`` with ``given_as="--set"``,
        else ``KEY: unknown option (one of ...)``; ``others`` names what else is accepted
        (``"model.KEY"``).

        Raises
        ------
        UserError
            The first key that is no field.
        """
        check_keys(keys, cls.field_names(), given_as=given_as, others=others, prefix=cls.key_prefix)

    @classmethod
    def from_overrides(
        cls, overrides: Mapping[str, Any] | Iterable[str], base: Self | None = None
    ) -> Self:
        """``base`` (default: the defaults) with some fields changed, validated.

        ``overrides`` is a mapping of field names to values, or ``KEY=VALUE`` texts as
        ``--set`` takes them (the value read as TOML).

        Raises
        ------
        UserError
            An unknown key (``--set KEY: unknown key (one of ...)`` for a text,
            ``KEY: unknown option (one of ...)`` for a mapping) or a value out of range.
        """
        texts = not isinstance(overrides, Mapping)
        items = [parse_override(text) for text in overrides] if texts else list(overrides.items())
        cls.check_keys([key for key, _ in items], given_as="--set" if texts else None)
        changes = {key: _frozen(value) for key, value in items}
        start = base if base is not None else cls()
        return dataclasses.replace(start, **changes).validate()

    @classmethod
    def from_keywords(
        cls, keywords: Mapping[str, Any], base: Self | None = None, *, caller: str
    ) -> Self:
        """``base`` (default: the defaults) with the fields a call named as keywords.

        What a function taking ``options=None, **keywords`` does first, so that a call naming
        the fields (``run_compression(d, out, hold_time=300)``) and one passing the object
        agree.

        Raises
        ------
        TypeError
            ``base`` of another class, or a keyword that is no field (Python's own message
            for ``caller``).
        UserError
            A value out of range (naming the field).
        """
        if base is not None and not isinstance(base, cls):
            raise TypeError(
                f"{caller}(): options must be {cls.__name__}, got {type(base).__name__}"
            )
        names = cls.field_names()
        for key in keywords:
            if key not in names:
                raise TypeError(f"{caller}() got an unexpected keyword argument {key!r}")
        if not keywords and base is not None and getattr(base, "_checked", False):
            return base
        return cls.from_overrides(keywords, base=base)

    @classmethod
    def help_rows(cls) -> list[tuple[str, Any, str, str]]:
        """``(name, default, unit, description)`` of every field, for ``--help``."""
        return [
            (f.name, _default(f), f.metadata.get("unit", ""), f.metadata.get("help", ""))
            for f in dataclasses.fields(cls)
        ]


def _default(f: dataclasses.Field) -> Any:
    """A field's default, made by its factory where it has one."""
    if f.default is dataclasses.MISSING and f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return f.default


# Field checks for quantities with units (they need activetissue.units).


def quantity(unit: str, *, allow_zero: bool = False) -> Check:
    """A quantity > 0 (>= 0 with ``allow_zero``), as a float in ``unit``.

    A bare number is taken in ``unit``; a text may carry another unit of the same kind
    (``"600s"`` for ``unit="min"`` gives 10.0).
    """

    def run(name: str, value: Any) -> float:
        return _checks.positive(name, to_unit(value, unit, what=name), allow_zero=allow_zero)

    return run


def quantity_text(kind: str, *, allow_zero: bool = False) -> Check:
    """A number or a text with a unit of ``kind`` (``"time"``, ``"length"``), kept as given.

    For a value whose bare number is in a unit known only later (the file's).
    """

    def run(name: str, value: Any) -> Any:
        q = parse_quantity(value, "frame" if kind == "time" else "px", kind=kind, what=name)
        _checks.positive(name, q.value, allow_zero=allow_zero)
        return value

    return run


def unit_name(kind: str) -> Check:
    """The name of a unit of ``kind`` (``"um"``, ``"micron"``), kept as given."""

    def run(name: str, value: Any) -> str:
        try:
            unit = normalize_unit(value)
        except UserError as exc:
            raise UserError(f"{name}: {exc}") from None
        if unit_kind(unit) != kind:
            raise UserError(f"{name}: {value!r} is not a unit of {kind}")
        return str(value)

    return run


def path_text(name: str, value: Any) -> str:
    """A file path, as text (JSON writes it)."""
    if not isinstance(value, str | os.PathLike):
        raise UserError(f"{name}: expected a file path, got {value!r}")
    return os.fspath(value)
