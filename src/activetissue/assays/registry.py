"""The assays, each described once: the command line makes its commands from these.

An assay is a package ``activetissue.assays.<name>`` whose ``options`` module (light: no
numerical library, so that ``--help`` is fast) defines its options class and ``ASSAY``, an
:class:`Assay` naming the command, the options, the run function, its inputs and files, and
the stage of ``activetissue reproduce`` that reports it. :data:`ASSAY_PACKAGES` lists them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from importlib import import_module
from typing import Any

ASSAY_PACKAGES = ("droplet", "run", "compression", "fusion", "tension")
"""The packages under :mod:`activetissue.assays` whose ``options.ASSAY`` is a command."""


@dataclasses.dataclass(frozen=True)
class Input:
    """A file an assay starts from, given on the command line.

    ``flag`` (``--droplet``) takes one path, or with ``counts`` any of those numbers of
    paths (``(0, 2)``: none, or two); a name without dashes (``config``) is a positional
    argument. ``slots`` is how many positional arguments of the run function it fills (a
    missing path is None). A configuration file names in ``settings`` the
    ``module:function`` that reads it, ``read(path) -> dict``: its keys are the settings
    the command's flags and ``--set`` then change (the model's under ``model``), and its
    path is no argument of the run function.
    """

    flag: str
    help: str
    required: bool = False
    counts: tuple[int, ...] = (1,)
    slots: int = 1
    settings: str = ""

    def read_settings(self, path: str) -> dict[str, Any]:
        """The settings of the configuration file at ``path`` (``settings``' function)."""
        return _load(self.settings)(path)


@dataclasses.dataclass(frozen=True)
class Flag:
    """A command-line flag that sets one of the assay's keys (``--cells`` for ``cells``, or
    ``--preset`` for the model's ``model.preset``): given with ``--set`` too, it is refused
    as a key given twice. ``choices`` are the values it takes, where they are few."""

    flag: str
    key: str
    type: Callable[[str], Any]
    help: str
    choices: tuple[str, ...] = ()


@dataclasses.dataclass(frozen=True)
class Assay:
    """One assay, as the command line and the reproduction know it.

    Attributes
    ----------
    name : str
        The package under ``activetissue.assays`` (``"compression"``).
    command : str
        Its command (``"compress"``).
    options : str
        ``module:Class`` of its :class:`~activetissue.options.Options`.
    run : str
        ``module:function`` that runs it:
        ``run(*inputs, out, options, parameters=, progress=, quiet=, **keys)`` (and
        ``resume=`` where ``resume``), returning the summary it writes; ``keys`` are those
        of ``keys`` by name (``dt=``, ``seed=``), and ``parameters`` is None where no model
        key is given.
    help : str
        The command's one-line help.
    description : str
        The command's description.
    files : tuple of str
        What it writes into its folder, its record first (``summary.json``; an earlier
        run's files are refused without ``--force``).
    summary : tuple of str
        The summary's quantities the command prints.
    stage : str
        The stage of ``activetissue reproduce`` that reports it (empty: every stage starts
        from it, none reports it alone).
    inputs : tuple of Input
        The files it starts from.
    flags : tuple of Flag
        Flags that set its keys: options, the run's identity or the model's.
    resume : bool
        Whether it checkpoints, so that ``--resume`` continues it (from ``files``' last).
    keys : str
        ``module:Class`` of the :class:`~activetissue.options.Options` read beside the
        options and passed to the run function by name: the run's identity (empty: ``dt``
        and ``seed``, the command line's ``RunKeys``).
    report : str
        ``module:function`` of the text the command prints after a run,
        ``report(summary, out) -> str`` (empty: the files written and ``summary``'s
        quantities).
    """

    name: str
    command: str
    options: str
    run: str
    help: str
    description: str
    files: tuple[str, ...]
    summary: tuple[str, ...]
    stage: str = ""
    inputs: tuple[Input, ...] = ()
    flags: tuple[Flag, ...] = ()
    resume: bool = False
    keys: str = ""
    report: str = ""

    def options_class(self) -> type:
        """The options class (imports its light module)."""
        return _load(self.options)

    def keys_class(self) -> type | None:
        """The class of the keys read beside the options (None: the command line's)."""
        return _load(self.keys) if self.keys else None

    def report_function(self) -> Callable[[dict[str, Any], Any], str] | None:
        """The function that writes the text printed after a run (None: the default)."""
        return _load(self.report) if self.report else None

    def run_function(self) -> Callable[..., dict[str, Any]]:
        """The run function (imports the assay)."""
        return _load(self.run)


def _load(path: str) -> Any:
    module, name = path.split(":")
    return getattr(import_module(module), name)


def assays() -> tuple[Assay, ...]:
    """Every assay's :class:`Assay`, in :data:`ASSAY_PACKAGES` order."""
    return tuple(
        import_module(f"activetissue.assays.{name}.options").ASSAY for name in ASSAY_PACKAGES
    )
