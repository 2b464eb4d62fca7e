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

ASSAY_PACKAGES = ("compression", "fusion", "tension")
"""The packages under :mod:`activetissue.assays` whose ``options.ASSAY`` is a command."""


@dataclasses.dataclass(frozen=True)
class Input:
    """A file an assay starts from, given on the command line.

    ``flag`` (``--droplet``) takes one path, or with ``counts`` any of those numbers of
    paths (``(0, 2)``: none, or two); ``slots`` is how many positional arguments of the run
    function it fills (a missing path is None).
    """

    flag: str
    help: str
    required: bool = False
    counts: tuple[int, ...] = (1,)
    slots: int = 1


@dataclasses.dataclass(frozen=True)
class Flag:
    """A command-line flag that sets one of the assay's options (``--cells`` for ``cells``):
    given with ``--set`` too, it is refused as a key given twice."""

    flag: str
    key: str
    type: Callable[[str], Any]
    help: str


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
        ``run(*inputs, out, options, parameters=, dt=, seed=, progress=, quiet=)`` (and
        ``resume=`` where ``resume``), returning the summary it writes.
    help : str
        The command's one-line help.
    description : str
        The command's description.
    files : tuple of str
        What it writes into its folder, ``summary.json`` first (an earlier run's are
        refused without ``--force``).
    summary : tuple of str
        The summary's quantities the command prints.
    stage : str
        The stage of ``activetissue reproduce`` that reports it.
    inputs : tuple of Input
        The files it starts from.
    flags : tuple of Flag
        Flags that set options.
    resume : bool
        Whether it checkpoints, so that ``--resume`` continues it (from ``files``' last).
    """

    name: str
    command: str
    options: str
    run: str
    help: str
    description: str
    files: tuple[str, ...]
    summary: tuple[str, ...]
    stage: str
    inputs: tuple[Input, ...] = ()
    flags: tuple[Flag, ...] = ()
    resume: bool = False

    def options_class(self) -> type:
        """The options class (imports its light module)."""
        return _load(self.options)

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
