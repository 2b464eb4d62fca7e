"""The ``activetissue`` command line: a thin layer over the package.

Every command states its units in ``--help``. A user mistake prints one line
(``activetissue: error: ...``) and exits with status 2; a run that becomes numerically
unstable exits with status 3 after keeping what it wrote; an interrupt exits with 130
(Ctrl-C) or 143 (SIGTERM), after recording what it kept.

Each submodule registers its own commands (``add_parsers``) next to their handlers:
:mod:`.simulate` (demo), :mod:`.assays` (droplet, run, compress, fuse, tension: made from the
assays' descriptions), :mod:`.analyze`, :mod:`.compression` (analyze-compression),
:mod:`.fusion` (analyze-fusion), :mod:`.predict`, :mod:`.sweeps` (sweep, phase-diagram,
calibrate, sensitivity), :mod:`.imaging` (track, render) and :mod:`.reproduce`.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

from activetissue.cli import (
    analyze,
    assays,
    compression,
    fusion,
    imaging,
    predict,
    reproduce,
    simulate,
    sweeps,
)
from activetissue.cli._common import UNITS, Parser, interrupted_message, refuse_overwrite
from activetissue.errors import SimulationUnstable, Terminated, UserError

EXIT_USER_ERROR = 2
EXIT_UNSTABLE = 3
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143  # 128 + SIGTERM, as a shell reports a process killed by it
COMMAND_MODULES = (
    simulate,
    assays,
    analyze,
    compression,
    fusion,
    predict,
    sweeps,
    imaging,
    reproduce,
)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand (the CLI reference is generated from it)."""
    from activetissue import __version__

    parser = Parser(
        prog="activetissue",
        description="Active adhesive sphere model of 3D embryonic tissue. New here? Start "
        "with `activetissue demo --out demo` (a droplet run at the calibrated ectoderm preset "
        "and compared with the experiment), then see each command's --help. " + UNITS,
    )
    parser.add_argument("--version", action="version", version=f"activetissue {__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, parser_class=Parser, metavar="COMMAND", title="commands"
    )
    for module in COMMAND_MODULES:
        module.add_parsers(sub)
    return parser


class _StderrHandler(logging.StreamHandler):
    """Writes to whatever ``sys.stderr`` is at the time of the record."""

    @property  # type: ignore[override]
    def stream(self) -> Any:
        return sys.stderr

    @stream.setter
    def stream(self, _value: object) -> None:
        pass


def _log_to_stderr(quiet: bool) -> None:
    """The library reports progress lines through ``logging``; show them unless --quiet."""
    logger = logging.getLogger("activetissue")
    if not any(isinstance(h, _StderrHandler) for h in logger.handlers):
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("%(message)s"))
        logger.addHandler(handler)
    logger.setLevel(logging.WARNING if quiet else logging.INFO)


def _terminate(signum: int, _frame: Any) -> None:
    # The first SIGTERM stops the command; a second (an impatient kill, a supervisor's
    # repeat) would cut short the record of that stop, so later ones are ignored.
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise Terminated(f"signal {signum}")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    SIGTERM is handled as Ctrl-C is (:class:`~activetissue.errors.Terminated`): the run
    records that it stopped and keeps its last checkpoint; the status is 143. Either
    signal, arriving during a run, waits for the end of its chunk
    (``activetissue.simulation.loop.held_signals``); a SIGTERM after the first is ignored
    while the command records its stop.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help, --version or a one-line usage error
        return int(exc.code or 0)
    _log_to_stderr(bool(getattr(args, "quiet", False)))
    # Signal handlers can only be set from the main thread (main() may run in another).
    handles = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGTERM) if handles else None
    if handles:
        signal.signal(signal.SIGTERM, _terminate)
    try:
        refuse_overwrite(args)
        return int(args.func(args))
    except UserError as exc:
        print(f"activetissue: error: {exc.cli_message()}", file=sys.stderr)
        return EXIT_USER_ERROR
    except SimulationUnstable as exc:
        print(f"activetissue: {exc} (frames written so far are kept)", file=sys.stderr)
        return EXIT_UNSTABLE
    except KeyboardInterrupt as exc:
        terminated = isinstance(exc, Terminated)
        print(f"activetissue: {interrupted_message(args, terminated)}", file=sys.stderr)
        return EXIT_TERMINATED if terminated else EXIT_INTERRUPTED
    finally:
        if handles:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
