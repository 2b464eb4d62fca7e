"""The ``activetissue reproduce`` command: the paper's argument end to end, one report.

``add_parsers(sub)`` registers the command on the main parser's subparsers; the work is
:func:`activetissue.reproduce.reproduce`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from activetissue.cli._common import Outputs, ProgressBar, add_outputs
from activetissue.errors import UserError

UNITS = (
    "Units: length R (mean cell radius), time τ = b/K, force K·R; physical units from the "
    "preset (R in µm, τ in s, K·R in dyn)."
)


FULL_FUSION_TIME = 50_000
"""τ of the --full fusion (data/reproduce-sizes.toml; tests/cli/test_help.py checks it)."""


def _readings(text: str | None) -> bool | list[tuple[str, str]]:
    if text is None:
        return False
    if text == "all":
        return True
    out = []
    for item in text.split(","):
        parts = tuple(item.strip().split(":", 1))
        if len(parts) != 2 or not all(parts):
            raise UserError(f"--readings: {item!r} is not SCOPE:XI (e.g. per_cell:chi)")
        out.append(parts)
    return out


def _cells(text: str) -> int | dict[str, int]:
    if "=" not in text:
        return int(text)
    out = {}
    for item in text.split(","):
        key, _, val = item.partition("=")
        out[key.strip()] = int(val)
    return out


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from activetissue.reproduce import STAGES, reproduce

    stages = None
    if args.stages:
        stages = [s.strip() for s in args.stages.split(",") if s.strip()]
        bad = [s for s in stages if s not in STAGES]
        if bad:
            raise UserError(f"--stages: unknown {', '.join(bad)} (from {', '.join(STAGES)})")
    with ProgressBar("reproduce", args.quiet, unit="work") as progress:
        summary = reproduce(
            args.out,
            mode="full" if args.full else "quick",
            preset=args.preset,
            reading=args.reading,
            stages=stages,
            readings=_readings(args.readings),
            cells=args.cells,
            time_scale=args.time_scale,
            seed=args.seed,
            compression_runs=args.compression_runs,
            fusion_run=args.fusion_run,
            force=args.force,
            progress=progress,
            scheduler=args.scheduler,
            workers=args.workers,
        )
    out = Path(args.out)
    if not args.quiet:
        from activetissue.reproduce import table_lines

        print("\n".join(table_lines(summary["rows"])))
        failed = [k for k, v in summary["stages"].items() if v["status"] == "failed"]
        if failed:
            print(f"failed stages: {', '.join(failed)} (reasons in the report)")
        print(f"wrote {out / 'report.md'}, {out / 'report.html'} and {out / 'summary.json'}")
    return 0


def add_parsers(sub: Any) -> None:
    """Register ``reproduce`` on the main parser's subparsers."""
    p = sub.add_parser(
        "reproduce",
        help="the paper's argument end to end: tracks, phase slice, sensitivities, "
        "compression, fusion; one report",
        description="Run, in order, the track statistics at a preset (MSD, α, α₂, t_c, τ*, φ, "
        "g(r) against the experiment in µm²/min and min), the phase-diagram slices through the "
        "preset with the jamming line, the sensitivity table, compression and fusion, and write "
        "DIR/report.md, a self-contained DIR/report.html and DIR/summary.json with one table of "
        "claims: paper (simulation), experiment, activetissue, agrees. Each stage is cached in "
        "DIR/<stage>/ and skipped when its cache matches (resumable). --quick (default) takes "
        "about 10 minutes on 2 cores at reduced sizes; --full uses the paper's sizes (hours: "
        f"the fusion alone is 2 × 1,000 cells over {FULL_FUSION_TIME:,} τ, as long as the "
        "paper's). " + UNITS,
    )
    p.add_argument("--out", required=True, help="output folder")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="reduced sizes (default)")
    size.add_argument("--full", action="store_true", help="the paper's sizes")
    p.add_argument("--preset", default="ectoderm", help="parameter preset (default ectoderm)")
    p.add_argument(
        "--reading",
        choices=["per_cell", "per_pair"],
        default=None,
        help="active_scope to run under (default: the preset's)",
    )
    p.add_argument(
        "--readings",
        nargs="?",
        const="all",
        default=None,
        metavar="SCOPE:XI,...",
        help="add the paper's best fit under every reading as a section (or the listed ones, "
        "e.g. per_pair:chi,per_cell:chi)",
    )
    p.add_argument(
        "--stages",
        default=None,
        help="comma list of stages to run: tracks, phase, sensitivity, compression, fusion, "
        "readings (default: all but readings); the others come from their cache or read 'not run'",
    )
    p.add_argument(
        "--cells",
        type=_cells,
        default=None,
        help="droplet size of every stage, or per stage: tracks=1000,phase=300",
    )
    p.add_argument(
        "--time-scale",
        type=float,
        default=None,
        help="multiply every run length (e.g. 0.1 for a toy run)",
    )
    p.add_argument(
        "--seed", type=int, default=1, help="first seed, replicate k: seed + k (default 1)"
    )
    p.add_argument(
        "--compression-runs",
        nargs="+",
        default=None,
        metavar="DIR",
        help="analyse these finished `activetissue compress` runs instead of simulating",
    )
    p.add_argument(
        "--fusion-run",
        default=None,
        metavar="DIR",
        help="analyse this `activetissue fuse` run (finished or still running) instead",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="where the phase and sensitivity points run: a dask scheduler (tcp://host:8786), "
        "'local' (a local cluster of --workers processes), 'slurm', or 'serial' (default: in "
        "this process); the results are the same",
    )
    p.add_argument(
        "--workers", type=int, default=None, help="workers of --scheduler local (default: cores)"
    )
    add_outputs(
        p,
        lambda a: Outputs(Path(a.out), (), kept="its finished stages are cached"),
        force="re-run the selected stages despite a cache, and replace a stage that ran "
        "with other settings (refused without it; the phase and sensitivity points kept "
        "in DIR/<stage>/runs-* are reused: delete those folders to run them again)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or table")
    p.set_defaults(func=_cmd_reproduce)
