"""The ``predict`` command: a preset's tensiometer, fusion and slab, beside the experiment."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from activetissue.cli._common import (
    UNITS,
    Outputs,
    ProgressBar,
    RunKeys,
    add_outputs,
    options_help,
    read_settings,
)
from activetissue.errors import UserError
from activetissue.pipelines.predict_options import PredictOptions

PREDICT_FILES = ("prediction.json", "prediction.txt", "runs")


def _cmd_predict(args: argparse.Namespace) -> int:
    from activetissue.pipelines.predict import format_prediction, predict

    flags = {"size": "full" if args.full else None, "seed": args.seed}
    names = {"size": "--full", "seed": "--seed"}
    keys = (RunKeys, PredictOptions)
    (run, options), model = read_settings(keys, args.set, flags, names, model=True)
    if "preset" in model:
        raise UserError("--set model.preset: the preset is predict's first argument")
    result = predict(
        args.preset,
        args.out,
        options,
        experiment=args.experiment,
        model=model,
        dt=run.dt,
        seed=run.seed,
        resume=args.resume,
        progress=lambda name: ProgressBar(name, args.quiet),
    )
    print(format_prediction(result))
    out = Path(args.out)
    print(f"predict: wrote {out / 'prediction.json'}, .txt, .png and the runs in {out / 'runs'}")
    if result.get("preset_written"):
        print(f"predict: {result['preset_written']} is the preset with the slab's γ recorded")
    return 0


def add_parsers(sub: Any) -> None:
    p = sub.add_parser(
        "predict",
        help="a preset's tensiometer, fusion and slab tension, in minutes, dyn and dyn/cm "
        "beside the experiment",
        description="At a preset's point (a name, or the preset.toml that `activetissue "
        "calibrate` writes): the slab's surface tension, the tensiometer on round droplets "
        "(τ_r, F_eq, γ) and the fusion of two droplets (τ_f, and τ_f in the experiment's "
        "minutes by Young's relation with the model's own γ), with no fit parameter. Each "
        "prediction is given in natural units and in minutes, dyn and dyn/cm, its error "
        "the seeds' scatter with the preset's unit errors, beside the experiment (the "
        "paper's ectoderm by default) with a verdict. Quick by default (minutes on one "
        "core); --full runs the paper's sizes (hours). Writes prediction.json, .txt, .png, "
        "preset.toml (the preset with the slab's γ) and runs/. An interrupted prediction "
        "goes on with --resume. Every --set key is listed below with its default. " + UNITS,
        epilog_factory=lambda: options_help(RunKeys, PredictOptions),
    )
    p.add_argument("preset", help="a preset's name (ectoderm) or a preset file (calib/preset.toml)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--full", action="store_true", help="the paper's sizes (--set size=full)")
    p.add_argument("--seed", type=int, default=None, help="seed of the first run (default 1)")
    p.add_argument(
        "--experiment",
        default=None,
        help="CSV of measured values to compare with (columns quantity, value, error, unit; "
        "quantities relaxation_time, F_eq, surface_tension, fusion_time); default: the "
        "paper's ectoderm",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an option below, or model.KEY=VALUE to override the preset's model (its units "
        "are kept) (repeatable)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="reuse the finished runs in --out and resume an interrupted fusion",
    )
    add_outputs(
        p,
        lambda a: Outputs(Path(a.out), PREDICT_FILES, resume_from="runs"),
        force="predict again in a folder that holds a prediction (without it, or --resume, "
        "such a folder is refused): every run is made again",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_predict)
