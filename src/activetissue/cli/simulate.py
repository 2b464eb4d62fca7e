"""The demo (listed first: the place to start): a droplet prepared, run and compared with the
experiment. The droplet and run commands are made from the assays' descriptions
(:mod:`activetissue.cli.assays`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from activetissue.cli._common import UNITS, Outputs, ProgressBar, add_outputs

# What the demo writes in its folder: a folder that holds any of these is refused without
# --force.
DEMO_FILES = ("demo.json", "droplet.gsd", "run", "analysis")


def _cmd_demo(args: argparse.Namespace) -> int:
    from activetissue.assays.run.write import run_line
    from activetissue.io.jsonio import write_json
    from activetissue.reproduce.demo import format_demo, run_demo

    bars: dict[str, Any] = {}

    def progress(stage: str, k: int, total: int) -> None:
        if stage not in bars:
            for bar in bars.values():
                bar.close()
            bars[stage] = ProgressBar(
                stage, args.quiet, unit="τ" if stage == "rounding" else "step"
            )
        bars[stage](k, total)

    if not args.quiet:
        print(
            f"demo: a droplet of {args.cells} cells (seed {args.seed}) at the "
            f"{args.preset} preset for {args.time:g} τ"
        )
    try:
        result = run_demo(
            args.out,
            cells=args.cells,
            time=args.time,
            seed=args.seed,
            preset=args.preset,
            progress=progress,
        )
    finally:
        for bar in bars.values():
            bar.close()
    write_json(Path(args.out) / "demo.json", result)
    print(run_line(result["record"], Path(args.out) / "run"))
    print(format_demo(result))
    print(f"demo: analysis in {Path(args.out) / 'analysis'} (summary.json, msd.csv, figures)")
    return 0


def add_parsers(sub: Any) -> None:
    p = sub.add_parser(
        "demo",
        help="start here: prepare a droplet, run it at the calibrated ectoderm preset and "
        "compare D, α, t_c, τ* and φ with the experiment",
        description="Prepare a droplet, run it at a calibrated preset (default ectoderm) and "
        "print D, α, t_c, τ* and φ in natural and physical units beside the experiment. " + UNITS,
    )
    p.add_argument("--out", default="demo", help="output folder (default ./demo)")
    p.add_argument("--cells", type=int, default=1000, help="number of cells (default 1000)")
    p.add_argument(
        "--time",
        type=float,
        default=420.0,
        help="run length in τ, the 20 τ transient included (default 420)",
    )
    p.add_argument(
        "--preset",
        default="ectoderm",
        help="parameter preset: ectoderm (default), mesendoderm, paper",
    )
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    add_outputs(p, lambda a: Outputs(Path(a.out), DEMO_FILES))
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_demo)
