"""The ``tension`` command: surface tension of a periodic slab (Kirkwood–Buff)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from activetissue.cli._common import UNITS, ProgressBar, print_summary, protocol_kwargs


def _cmd_tension(args: argparse.Namespace) -> int:
    from activetissue.assays.tension import run_tension

    kwargs = protocol_kwargs(run_tension, args.set)
    kwargs.setdefault("seed", args.seed)
    kwargs.setdefault("cells", args.cells)
    with ProgressBar("tension", args.quiet) as progress:
        summary = run_tension(args.out, progress=progress, quiet=args.quiet, **kwargs)
    if not args.quiet:
        out = Path(args.out)
        print(f"tension: wrote {out / 'summary.json'}, profile.csv, tension.csv, tension.png")
        print_summary(summary, ("surface_tension",))
        phys = summary["surface_tension"]["physical"]
        print(f"  = {phys['value']:.3g} ± {phys['error']:.2g} dyn/cm (the preset's units)")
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
        "(γ per sample) and tension.png. --set keys: model.KEY (any model parameter), "
        "tiles (box side / slab thickness, default 2), equilibrate (τ, 100), duration "
        "(τ, 500), sample_every (τ, 1), bins (40), dt (τ, 0.01). " + UNITS,
    )
    p.add_argument("--cells", type=int, default=500, help="cells in the slab (default 500)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override: model.KEY=VALUE or an option KEY=VALUE (repeatable)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_tension)
