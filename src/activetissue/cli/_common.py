"""What every command shares: units, the parser class, one progress adapter, --set, summaries,
and the refusal to write over an earlier run's results (:func:`add_outputs`)."""

from __future__ import annotations

import argparse
import dataclasses
import re
import sys
import textwrap
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn, TypeVar

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Options, option

if TYPE_CHECKING:
    pass

OptionsT = TypeVar("OptionsT", bound=Options)

UNITS = (
    "Units: length R (mean cell radius), time τ = b/K, force K·R; "
    "adhesion Γ, active_force σ and persistence_time p_t are dimensionless."
)


class _Formatter(argparse.HelpFormatter):
    """Wraps descriptions as argparse does, but keeps an epilog of several lines as it is."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if "\n" in text:
            return "".join(indent + line + "\n" for line in text.splitlines())
        return super()._fill_text(text, width, indent)


class Parser(argparse.ArgumentParser):
    """One-line errors; an epilog that may be computed only when ``--help`` shows it.

    ``epilog_factory`` (a callable returning text) is for an epilog that costs imports or
    file reads: the parsers are built on every command, the help is printed rarely.
    """

    def __init__(
        self, *args: Any, epilog_factory: Callable[[], str] | None = None, **kwargs: Any
    ) -> None:
        kwargs.setdefault("formatter_class", _Formatter)
        super().__init__(*args, **kwargs)
        self._epilog_factory = epilog_factory

    def error(self, message: str) -> NoReturn:  # one line, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")

    def resolved_epilog(self) -> str | None:
        """The epilog, computed from ``epilog_factory`` the first time it is needed."""
        if self._epilog_factory is not None and self.epilog is None:
            self.epilog = self._epilog_factory()
        return self.epilog

    def format_help(self) -> str:
        self.resolved_epilog()
        return super().format_help()


def _is_terminal(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


def _status_text(status: Any) -> str:
    if isinstance(status, dict):
        return ", ".join(
            f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
            for k, v in status.items()
            if v is not None and not isinstance(v, dict | list)
        )
    return str(status or "")


def _clock(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class ProgressBar:
    """The one progress adapter, fed by ``progress(done, total, status)``.

    ``done`` and ``total`` are in ``unit`` (τ for runs); ``status`` is a short text or a
    mapping whose entries are shown beside the bar (``{"force": 1.2}``). On a terminal it is a
    tqdm bar on stderr. When stderr is not a terminal (a log file, a pipe, a batch job) it
    writes plain lines instead of carriage-return updates: one each time another
    :attr:`EVERY_FRACTION` of the total is done, or :attr:`EVERY_SECONDS` have passed,
    whichever comes first, and one at the end. Nothing is written with ``quiet``, or for
    runs shorter than :attr:`DELAY` seconds.
    """

    DELAY = 2.0
    EVERY_SECONDS = 10.0
    EVERY_FRACTION = 0.1

    def __init__(
        self,
        desc: str,
        quiet: bool = False,
        unit: str = "τ",
        *,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.desc, self.unit, self.quiet, self.clock = desc, unit, quiet, clock
        self.plain = not quiet and not _is_terminal(sys.stderr)
        self.bar: Any = None
        self.start = clock()
        self.last_line: float | None = None  # clock time of the last plain line
        self.last_fraction = 0.0
        self.done, self.total, self.status = 0.0, 0.0, ""
        if not self.plain:
            from tqdm import tqdm

            self.bar = tqdm(
                total=None,
                desc=desc,
                unit=unit,
                disable=quiet,
                delay=self.DELAY,
                dynamic_ncols=True,
                leave=False,
            )

    def __call__(self, done: float, total: float, status: Any = None) -> None:
        text = _status_text(status)
        if self.bar is not None:
            if total and self.bar.total != total:
                self.bar.total = round(float(total), 6)
            self.bar.n = round(float(done), 6)
            if text:
                self.bar.set_postfix_str(text, refresh=False)
            self.bar.refresh()
            return
        if self.quiet:
            return
        self.done, self.total, self.status = float(done), float(total or 0.0), text
        now = self.clock()
        if now - self.start < self.DELAY:
            return
        fraction = self.done / self.total if self.total > 0 else 0.0
        due = self.last_line is None or now - self.last_line >= self.EVERY_SECONDS
        if due or fraction - self.last_fraction >= self.EVERY_FRACTION - 1e-12:
            self._line(now)

    def _line(self, now: float) -> None:
        self.last_line = now
        if self.total > 0:
            self.last_fraction = self.done / self.total
            of = f"/{self.total:g} {self.unit} ({100 * self.last_fraction:.0f} %)"
        else:
            of = f" {self.unit}"
        status = f", {self.status}" if self.status else ""
        print(
            f"{self.desc}: {self.done:g}{of}, {_clock(now - self.start)} elapsed{status}",
            file=sys.stderr,
            flush=True,
        )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.plain and self.last_line is not None and self.last_fraction < 1.0:
            self._line(self.clock())  # where it ended, if no line said so yet
        self.quiet, self.plain = True, False  # closed: nothing more

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


HELP_WIDTH = 88
"""Width of the help text laid out by hand (the ``--set`` keys)."""
_ROLE = re.compile(r":(?:py:)?\w+:`~?([^`]+)`")


def typed_default(value: Any) -> str:
    """A default as it is written after ``--set KEY=`` (TOML)."""
    if value is None:
        return "(unset)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple | list):  # one word, as typed; words quoted, as TOML reads them
        return (
            "["
            + ",".join(f'"{v}"' if isinstance(v, str) else typed_default(v) for v in value)
            + "]"
        )
    return str(value)


_ABBREVIATIONS = ("e.g.", "i.e.", "cf.", "vs.", "etc.")
"""Abbreviations whose full stop does not end a sentence."""


def _first_sentence(text: str) -> str:
    """The text up to its first full stop or semicolon followed by a space (abbreviations
    such as "e.g." and anything within parentheses do not end it)."""
    depth = 0
    for i, char in enumerate(text):
        depth += {"(": 1, ")": -1}.get(char, 0)
        if char not in ".;" or depth > 0 or not text[i + 1 : i + 2].isspace():
            continue
        if char == "." and text[: i + 1].endswith(_ABBREVIATIONS):
            continue
        return text[:i].rstrip(".;")
    return text.rstrip(".;")


SET_KEYS_TITLE = "--set keys (KEY=VALUE, repeatable), with their defaults:"


def _layout_set_keys(
    rows: list[tuple[str, str]], model_keys: bool = True, title: str = SET_KEYS_TITLE
) -> str:
    """The ``--set`` block of ``--help``: ``KEY=DEFAULT  text`` rows, then (``model_keys``)
    the model's keys."""
    width = max(len(k) for k, _ in rows) + 2
    lines = textwrap.wrap(title, HELP_WIDTH)
    for key, text in rows:
        wrapped = textwrap.wrap(text, max(30, HELP_WIDTH - 2 - width)) or [""]
        lines.append(f"  {key.ljust(width)}{wrapped[0]}")
        lines += [" " * (2 + width) + more for more in wrapped[1:]]
    if not model_keys:
        return "\n".join(lines)
    from activetissue.model.parameters import ModelParameters
    from activetissue.presets import DEFAULT_PRESET

    model = ModelParameters()
    values = ", ".join(
        f"{k}={typed_default(getattr(model, k))}" for k in model.to_dict() if k != "preset"
    )
    lines += [
        f"  model.KEY=VALUE: any model parameter; default the {DEFAULT_PRESET} preset:",
        *(f"    {chunk}" for chunk in textwrap.wrap(values, HELP_WIDTH - 4)),
        "  (units: length R, time τ, force K·R; Γ, σ and p_t dimensionless)",
    ]
    return "\n".join(lines)


def _help_text(description: str, value: str) -> str:
    # What "unset" stands for is in the rest of the description: keep all of it.
    text = _ROLE.sub(r"\1", description).replace("``", "").rstrip(".")
    text = text if value == "(unset)" else _first_sentence(text)
    if text[1:2].islower():  # "Time step", not "R in µm"
        text = text[:1].lower() + text[1:]
    return text


def options_help(
    *options: type[Options], model_keys: bool = True, title: str = SET_KEYS_TITLE
) -> str:
    """Every ``--set`` key of a command, from its options' fields (of each class given, in
    order): default, unit, description.

    ``model_keys`` adds the ``model.KEY=VALUE`` block (an assay runs the model; tracking and
    calibration do not take model keys), which stands for a field ``model`` (a run
    configuration's ``[model]`` table); a key whose default is empty is ``(required)``.
    """
    rows = []
    for name, default, unit, description in (r for o in options for r in o.help_rows()):
        if model_keys and name == "model":
            continue
        value = "(required)" if default == "" else typed_default(default)
        if unit and isinstance(default, int | float) and not isinstance(default, bool):
            value += f" {unit}"
        rows.append((f"{name}={value}", _help_text(description, value)))
    return _layout_set_keys(rows, model_keys, title)


CONFIG_KEYS_TITLE = (
    "Keys of the configuration (TOML; [model] holds the model's), also given as --set "
    "KEY=VALUE (repeatable), with their defaults:"
)
"""The title of the keys of a command that reads a configuration file (``activetissue run``)."""


def read_settings(
    keys: type[OptionsT] | tuple[type[Options], ...],
    sets: Sequence[str],
    flags: dict[str, Any] | None = None,
    flag_names: dict[str, str] | None = None,
    *,
    model: bool = False,
    base: Mapping[str, Any] | None = None,
) -> tuple[Any, dict[str, Any]]:
    """A command's settings: its own flags and its ``--set KEY=VALUE`` texts, the one way.

    ``keys`` is the options class the settings fill, or a tuple of them (``(RunKeys,
    CompressionOptions)``): each key goes to the class that has it, and each class is
    built and checked once, so the first result is the object or the tuple of them.
    ``flags`` maps keys to the values of the command's own options (None: not given). With
    ``model``, ``--set model.KEY=VALUE`` (and a flag for ``model.KEY``) goes to the model's
    keys, returned second (as given, for :meth:`ModelParameters.from_dict` or a preset to
    take); without, it is an unknown key. A key given twice (by its flag and by ``--set``,
    or twice by ``--set``) is refused: which one would win is not obvious. ``flag_names``
    (key -> ``--flag``) names the flag in that message.

    ``base`` holds the settings of a configuration file (``model``: its table of the
    model's keys), which the flags and ``--set`` change: a key of the file given again is
    no key given twice. A class with a field ``model`` (a run configuration) takes the
    model's keys there, and none are returned.

    Raises
    ------
    UserError
        A key given twice, an unknown key (:func:`activetissue.options.check_keys`) or a
        value out of range, in one line naming it.
    """
    from activetissue.options import check_keys, parse_override

    classes = keys if isinstance(keys, tuple) else (keys,)
    owner: dict[str, int] = {}
    for index, cls in enumerate(classes):
        for name in cls.field_names():
            owner.setdefault(name, index)
    given = {key: value for key, value in (flags or {}).items() if value is not None}
    overrides: dict[str, Any] = {}
    model_keys: dict[str, Any] = {}
    for text in sets:
        key, value = parse_override(text)
        is_model = model and key.startswith("model.")
        target, name = (model_keys, key[len("model.") :]) if is_model else (overrides, key)
        if name in target:
            raise UserError(f"--set {key}: given twice; give it once")
        if key in given:
            how = (
                f"as {flag_names[key]}" if flag_names and key in flag_names else "by its own option"
            )
            raise UserError(f"--set {key}: also given {how}; give it once")
        target[name] = value
    check_keys(overrides, tuple(owner), given_as="--set", others="model.KEY" if model else "")
    for key in [k for k in given if model and k.startswith("model.")]:
        model_keys[key[len("model.") :]] = given.pop(key)
    start = dict(base or {})
    check_keys(start, tuple(owner))
    merged = {**start, **given, **overrides}
    if model and "model" in owner:
        table = merged.get("model")
        if model_keys and (table is None or isinstance(table, Mapping)):
            merged["model"] = {**(table or {}), **model_keys}
        model_keys = {}
    built = tuple(
        cls.from_overrides({k: v for k, v in merged.items() if owner[k] == index})
        for index, cls in enumerate(classes)
    )
    return (built if isinstance(keys, tuple) else built[0]), model_keys


@dataclasses.dataclass(frozen=True)
class RunKeys(Options):
    """The ``--set`` keys of a run's identity: arguments of an assay, not its options.

    An assay's command reads them beside its options (``read_settings((RunKeys,
    CompressionOptions), ...)``), and its help lists them first.
    """

    dt: float = option(0.01, unit="τ", help="Time step (τ).", check=_checks.positive)
    seed: int = option(1, help="Random seed of the run.", check=_checks.whole(0))


def _value_text(q: dict[str, Any]) -> str:
    err = q.get("error")
    err_s = f" ± {err:.2g}" if isinstance(err, int | float) else ""
    val = q["value"]
    val_s = f"{val:.4g}" if isinstance(val, int | float) else str(val)
    return f"{val_s}{err_s} {q.get('unit', '')}".rstrip()


def print_summary(summary: dict[str, Any], keys: Sequence[str]) -> None:
    """One line per quantity: its value, and its physical value where it has one (whose
    error includes the units')."""
    for key in keys:
        q = summary.get(key)
        if isinstance(q, dict) and "value" in q:
            line = f"  {key}: {_value_text(q)}"
            phys = q.get("physical")
            if isinstance(phys, dict) and phys.get("value") is not None:
                line += f" = {_value_text(phys)}"
                if phys.get("units_relative_error"):
                    line += " (the units' errors in)"
            print(line)


@dataclasses.dataclass(frozen=True)
class Outputs:
    """Where a command writes, and the files there that say an earlier run left results.

    ``resume_from`` names the file (or folder) from which ``--resume`` continues, for a
    command that has that flag; ``record`` a JSON file whose ``status`` is ``"finished"``
    once the run is (a finished run has nothing to continue); ``kept`` says what an
    interrupted run keeps for the next (``"finished stages are cached"``), for a command
    that goes on from it by itself. ``holds`` replaces the test of ``names`` by presence:
    it returns the names of those that hold results.
    """

    folder: Path
    names: tuple[str, ...]
    resume_from: str | None = None
    kept: str | None = None
    record: str | None = None
    holds: Callable[[Path], list[str]] | None = None

    def existing(self) -> list[str]:
        """The names of ``names`` already in the folder (that hold results)."""
        if self.holds is not None:
            return self.holds(self.folder)
        return [n for n in self.names if (self.folder / n).exists()]

    def resumable(self) -> bool:
        """Whether ``--resume`` finds something to continue from."""
        return self.resume_from is not None and (self.folder / self.resume_from).exists()

    def finished(self) -> bool:
        """Whether the folder's ``record`` says the run finished."""
        if self.record is None:
            return False
        import json

        try:
            data = json.loads((self.folder / self.record).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return False
        return isinstance(data, dict) and data.get("status") == "finished"


FORCE_HELP = (
    "write over the results of an earlier run in the output folder (without it, a folder "
    "that holds them is refused)"
)


def add_outputs(
    p: argparse.ArgumentParser,
    outputs: Callable[[argparse.Namespace], Outputs],
    *,
    force: str | None = FORCE_HELP,
) -> None:
    """Declare where a command writes; ``--force`` (help ``force``; None: no such flag).

    :func:`refuse_overwrite` then refuses, before any work, to write where an earlier run
    left results, unless ``--force`` (or, for a command with ``--resume``, ``--resume``).
    """
    if force is not None:
        p.add_argument("--force", action="store_true", help=force)
    p.set_defaults(outputs=outputs)


def refuse_overwrite(args: argparse.Namespace) -> None:
    """Refuse to write over an earlier run's results (one line naming the folder and flags).

    Raises
    ------
    UserError
        The folder holds results and neither ``--force`` nor ``--resume`` was given, or
        both were.
    """
    declared = getattr(args, "outputs", None)
    if declared is None:
        return
    where = declared(args)
    resume, force = getattr(args, "resume", None), getattr(args, "force", None)
    if resume and force:
        raise UserError("--resume and --force: give one (continue the run, or start it again)")
    found = where.existing()
    if not found or resume or force:
        return
    finished = where.finished()
    ways = []
    if resume is not None and not finished:
        ways.append("--resume to continue it")
    if force is not None:
        ways.append("--force to write over it")
    given = getattr(args, "out", None)
    label = f"--out {given}" if given else f"{where.folder} (the default --out)"
    what = "a finished run" if finished else "the results of an earlier run"
    raise UserError(
        f"{label}: holds {what} ({', '.join(found)}); give "
        + " or ".join(ways)
        + ", or choose another folder"
    )


def interrupted_message(args: argparse.Namespace | None, terminated: bool) -> str:
    """What an interrupt (or SIGTERM) leaves, and how to go on, in one line."""
    how = "terminated" if terminated else "interrupted"
    declared = getattr(args, "outputs", None)
    if declared is None:
        return how
    where = declared(args)
    if where.resumable():
        return f"{how}: the same command with --resume continues it from {where.folder}"
    if where.kept is not None:
        return f"{how}: {where.kept}; the same command goes on from them"
    again = "run the command again"
    if where.existing() and getattr(args, "force", None) is not None:
        again += " with --force"
    if getattr(args, "resume", None) is not None:
        return f"{how} before its first checkpoint, so there is nothing to resume: {again}"
    return f"{how}: {again}"


def add_cluster_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scheduler",
        default=None,
        help="dask scheduler: tcp://host:8786, 'slurm', 'serial' (default: a local "
        "cluster on 127.0.0.1, one worker per core)",
    )
    p.add_argument("--workers", type=int, default=None, help="local workers (default: cores)")
