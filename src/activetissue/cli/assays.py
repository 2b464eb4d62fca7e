"""The assays' commands (``droplet``, ``run``, ``compress``, ``fuse``, ``tension``), made
from their descriptions.

Each assay says once what its command takes and writes
(:class:`activetissue.assays.registry.Assay`); this module turns every one into a command
with the same flags: its inputs (a configuration file among them, read into its settings),
``--out``, ``--seed``, its own flags, ``--set KEY=VALUE`` (``model.KEY`` for the model, the
run's keys (``dt``, ``seed``) and the assay's options, each listed with its default in
``--help``), ``--resume`` where it checkpoints, ``--force`` and ``--quiet``. A key given
twice is refused, as everywhere (:func:`activetissue.cli._common.read_settings`).
"""

from __future__ import annotations

import argparse
import functools
import os
from pathlib import Path
from typing import Any

from activetissue.assays.registry import Assay, assays
from activetissue.cli._common import (
    CONFIG_KEYS_TITLE,
    SET_KEYS_TITLE,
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
        if item.settings:  # read into the settings, not passed on
            continue
        given = getattr(args, _dest(item.flag))
        paths = [] if given is None else [given] if isinstance(given, str) else list(given)
        if len(paths) not in item.counts:
            counts = sorted(item.counts, key=lambda n: n == 0)  # "2 GSD files or none"
            wanted = " or ".join(f"{n} GSD file{'s' * (n > 1)}" if n else "none" for n in counts)
            raise UserError(f"{item.flag}: give {wanted}, got {len(paths)}")
        values.extend(paths + [None] * (item.slots - len(paths)))
    return values


def _settings(assay: Assay, args: argparse.Namespace) -> dict[str, Any]:
    """The settings of the configuration files the command was given."""
    out: dict[str, Any] = {}
    for item in assay.inputs:
        if item.settings:
            out.update(item.read_settings(getattr(args, _dest(item.flag))))
    return out


def _dest(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")


def _keys(assay: Assay) -> type:
    return assay.keys_class() or RunKeys


def _check_out(out: Path) -> None:
    """Refuse, before any work, an output folder that cannot be made."""
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    parent = next(p for p in (out, *out.absolute().parents) if p.exists())
    if not os.access(parent, os.W_OK):
        raise UserError(f"--out {out}: {parent} is not writable")


def _run(assay: Assay, args: argparse.Namespace) -> int:
    flags = {"seed": args.seed, **{f.key: getattr(args, _dest(f.flag)) for f in assay.flags}}
    names = {"seed": "--seed", **{f.key: f.flag for f in assay.flags}}
    classes = (_keys(assay), assay.options_class())
    base = _settings(assay, args)
    (keys, options), model = read_settings(classes, args.set, flags, names, model=True, base=base)
    out = Path(args.out)
    _check_out(out)
    parameters = None
    if model:
        from activetissue.model.parameters import ModelParameters

        parameters = ModelParameters.from_dict(model)
    extra = {"resume": args.resume} if assay.resume else {}
    with ProgressBar(assay.command, args.quiet) as progress:
        summary = assay.run_function()(
            *_inputs(assay, args),
            args.out,
            options,
            parameters=parameters,
            progress=progress,
            quiet=args.quiet,
            **keys.to_dict(),
            **extra,
        )
    if args.quiet:
        return 0
    report = assay.report_function()
    if report is not None:
        print(report(summary, out))
        return 0
    written = [n for n in assay.files[1:] if (out / n).exists()]
    print(f"{assay.name}: wrote {out / assay.files[0]}, {', '.join(written)}")
    print_summary(summary, assay.summary)
    for key in assay.summary:
        entry = summary.get(key)
        if isinstance(entry, dict) and entry.get("note"):
            print(f"  {key}: {entry['note']}")
    return 0


def _seed_help(assay: Assay) -> str:
    """``--seed``'s help, with the default of the class that holds the seed."""
    rows = (row for c in (_keys(assay), assay.options_class()) for row in c.help_rows())
    default = next(d for name, d, _, _ in rows if name == "seed")
    if any(item.settings for item in assay.inputs):
        return f"random seed (default: the configuration's, else {default})"
    return f"random seed (default {default})"


def add_assay_parser(sub: Any, assay: Assay) -> argparse.ArgumentParser:
    """The command of one assay (see the module notes)."""
    reads = any(item.settings for item in assay.inputs)
    title = CONFIG_KEYS_TITLE if reads else SET_KEYS_TITLE
    listed = (
        "The configuration's keys are listed below."
        if reads
        else "Every --set key is listed below with its default."
    )
    p = sub.add_parser(
        assay.command,
        help=assay.help,
        description=f"{assay.description} {listed} {UNITS}",
        epilog_factory=lambda: options_help(_keys(assay), assay.options_class(), title=title),
    )
    for item in assay.inputs:
        if not item.flag.startswith("-"):
            p.add_argument(item.flag, help=item.help)
        elif item.counts == (1,):
            p.add_argument(item.flag, required=item.required, help=item.help)
        else:
            p.add_argument(item.flag, nargs="*", default=None, metavar="GSD", help=item.help)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=None, help=_seed_help(assay))
    for flag in assay.flags:
        choices = flag.choices or None
        p.add_argument(flag.flag, type=flag.type, default=None, choices=choices, help=flag.help)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)
    files = assay.files
    if assay.resume:
        p.add_argument(
            "--resume", action="store_true", help="continue from the checkpoint in --out"
        )
        add_outputs(
            p,
            lambda a: Outputs(Path(a.out), files, resume_from=files[-1], record=files[0]),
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
