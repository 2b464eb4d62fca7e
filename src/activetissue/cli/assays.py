"""The assays' commands (``compress``, ``fuse``, ``tension``), made from their descriptions.

Each assay says once what its command takes and writes
(:class:`activetissue.assays.registry.Assay`); this module turns every one into a command
with the same flags: its inputs, ``--out``, ``--seed``, its own flags, ``--set KEY=VALUE``
(``model.KEY`` for the model, ``dt``, ``seed`` and the assay's options, each listed with its
default in ``--help``), ``--resume`` where it checkpoints, ``--force`` and ``--quiet``. A
key given twice is refused, as everywhere (:func:`activetissue.cli._common.read_settings`).
"""

from __future__ import annotations

import argparse
import functools
from pathlib import Path
from typing import Any

from activetissue.assays.registry import Assay, assays
from activetissue.cli._common import (
    UNITS,
    Outputs,
    ProgressBar,
    RunKeys,
    add_outputs,
    options_help,
    print_summary,
    read_settings,
)
from activetissue.errors import UserError

SET_HELP = "override a key: model.KEY=VALUE or an option KEY=VALUE (repeatable)"


def _inputs(assay: Assay, args: argparse.Namespace) -> list[Any]:
    """The run function's leading arguments: each input's paths, None where not given."""
    values: list[Any] = []
    for item in assay.inputs:
        given = getattr(args, _dest(item.flag))
        paths = [] if given is None else [given] if isinstance(given, str) else list(given)
        if len(paths) not in item.counts:
            counts = sorted(item.counts, key=lambda n: n == 0)  # "2 GSD files or none"
            wanted = " or ".join(f"{n} GSD file{'s' * (n > 1)}" if n else "none" for n in counts)
            raise UserError(f"{item.flag}: give {wanted}, got {len(paths)}")
        values.extend(paths + [None] * (item.slots - len(paths)))
    return values


def _dest(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")


def _run(assay: Assay, args: argparse.Namespace) -> int:
    from activetissue.model.parameters import ModelParameters

    flags = {"seed": args.seed, **{f.key: getattr(args, _dest(f.flag)) for f in assay.flags}}
    names = {"seed": "--seed", **{f.key: f.flag for f in assay.flags}}
    keys = (RunKeys, assay.options_class())
    (run, options), model = read_settings(keys, args.set, flags, names, model=True)
    parameters = ModelParameters.from_dict(model)
    extra = {"resume": args.resume} if assay.resume else {}
    with ProgressBar(assay.command, args.quiet) as progress:
        summary = assay.run_function()(
            *_inputs(assay, args),
            args.out,
            options,
            parameters=parameters,
            dt=run.dt,
            seed=run.seed,
            progress=progress,
            quiet=args.quiet,
            **extra,
        )
    if not args.quiet:
        written = [n for n in assay.files[1:] if (Path(args.out) / n).exists()]
        print(f"{assay.name}: wrote {Path(args.out) / assay.files[0]}, {', '.join(written)}")
        print_summary(summary, assay.summary)
        for key in assay.summary:
            entry = summary.get(key)
            if isinstance(entry, dict) and entry.get("note"):
                print(f"  {key}: {entry['note']}")
    return 0


def add_assay_parser(sub: Any, assay: Assay) -> argparse.ArgumentParser:
    """The command of one assay (see the module notes)."""
    p = sub.add_parser(
        assay.command,
        help=assay.help,
        description=f"{assay.description} Every --set key is listed below with its default. "
        + UNITS,
        epilog_factory=lambda: options_help(RunKeys, assay.options_class()),
    )
    for item in assay.inputs:
        if item.counts == (1,):
            p.add_argument(item.flag, required=item.required, help=item.help)
        else:
            p.add_argument(item.flag, nargs="*", default=None, metavar="GSD", help=item.help)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=None, help="random seed (default 1)")
    for flag in assay.flags:
        p.add_argument(flag.flag, type=flag.type, default=None, help=flag.help)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)
    files = assay.files
    if assay.resume:
        p.add_argument(
            "--resume", action="store_true", help="continue from the checkpoint in --out"
        )
        add_outputs(
            p,
            lambda a: Outputs(Path(a.out), files, resume_from=files[-1]),
            force=f"start the {assay.name} again in a folder that holds one (without it, or "
            "--resume, such a folder is refused)",
        )
    else:
        add_outputs(p, lambda a: Outputs(Path(a.out), files))
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=functools.partial(_run, assay))
    return p


def add_parsers(sub: Any) -> None:
    for assay in assays():
        add_assay_parser(sub, assay)
