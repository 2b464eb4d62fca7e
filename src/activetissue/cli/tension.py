"""The ``tension`` command: surface tension of a periodic slab (Kirkwood–Buff)."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from activetissue.assays.tension_options import TensionOptions
from activetissue.cli._common import (
    UNITS,
    Outputs,
    ProgressBar,
    RunKeys,
    add_outputs,
    assay_run,
    options_help,
    print_summary,
)

TENSION_FILES = ("summary.json", "profile.csv", "tension.csv", "tension.png")


@dataclasses.dataclass(frozen=True)
class TensionKeys(TensionOptions, RunKeys):
    """Every ``--set`` key of ``tension``: ``dt`` and ``seed``, then the slab's options."""


def _cmd_tension(args: argparse.Namespace) -> int:
    from activetissue.assays.tension import run_tension

    flags = {"cells": args.cells}
    options, parameters, dt, seed = assay_run(TensionKeys, TensionOptions, args, flags)
    with ProgressBar("tension", args.quiet) as progress:
        summary = run_tension(
            args.out,
            options,
            parameters=parameters,
            seed=seed,
            dt=dt,
            progress=progress,
            quiet=args.quiet,
        )
    if not args.quiet:
        out = Path(args.out)
        print(f"tension: wrote {out / 'summary.json'}, profile.csv, tension.csv, tension.png")
        print_summary(summary, ("surface_tension",))
        phys = summary["surface_tension"]["physical"]
        print(
            f"  = {phys['value']:.3g} ± {phys['error']:.2g} dyn/cm in the preset's units (the "
            f"error with theirs; ± {phys.get('statistical_error') or 0:.2g} without)"
        )
    return 0


def add_parsers(sub: Any) -> None:
    p = sub.add_parser(
        "tension",
        help="surface tension of a slab of tissue by the virial (no plates, no fit)",
        description="A minimised packing at packing fraction 1 is cut along z and tiled "
        "in x and y into a slab periodic in x and y with two free surfaces; the tissue runs "
        "equilibrate τ, then the virial of every pair force (contacts and active pulls) is "
        "sampled every sample_every τ for duration τ, and γ = <2 W_zz − W_xx − W_yy>/(4A) "
        "(K; dyn/cm by the preset's units), its error by 10 blocks in time. Writes "
        "summary.json, profile.csv (density and P_N − P_T across the slab), tension.csv "
        "(γ per sample) and tension.png. Every --set key is listed below with its default. "
        + UNITS,
        epilog_factory=lambda: options_help(TensionKeys),
    )
    p.add_argument(
        "--cells", type=int, default=500, help="cells in the slab (default 500; or --set cells=)"
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override: model.KEY=VALUE or an option KEY=VALUE (repeatable)",
    )
    add_outputs(p, lambda a: Outputs(Path(a.out), TENSION_FILES))
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_tension)
