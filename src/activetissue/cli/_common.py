"""What every command shares: units, the parser class, one progress adapter, --set, summaries."""

from __future__ import annotations

import argparse
import inspect
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from activetissue.errors import UserError

UNITS = (
    "Units: length R (mean cell radius), time τ = b/K, force K·R; "
    "adhesion Γ, active_force σ and persistence_time p_t are dimensionless."
)


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


class ProgressBar:
    """The one progress adapter: a tqdm bar fed by ``progress(done, total, status)``.

    ``done`` and ``total`` are in ``unit`` (τ for runs); ``status`` is a short text or a
    mapping whose entries are shown beside the bar (``{"force": 1.2}``). Nothing is drawn
    with ``quiet``, or for runs shorter than two seconds.
    """

    def __init__(self, desc: str, quiet: bool = False, unit: str = "τ") -> None:
        from tqdm import tqdm

        self.bar = tqdm(
            total=None,
            desc=desc,
            unit=unit,
            disable=quiet,
            delay=2.0,
            dynamic_ncols=True,
            leave=False,
        )

    def __call__(self, done: float, total: float, status: Any = None) -> None:
        if total and self.bar.total != total:
            self.bar.total = round(float(total), 6)
        self.bar.n = round(float(done), 6)
        if isinstance(status, dict):
            text = ", ".join(
                f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
                for k, v in status.items()
                if v is not None and not isinstance(v, dict | list)
            )
        else:
            text = str(status or "")
        if text:
            self.bar.set_postfix_str(text, refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def protocol_kwargs(func: Callable[..., Any], sets: list[str]) -> dict[str, Any]:
    """``--set`` overrides: ``model.KEY=...`` for the model, ``KEY=...`` for ``func``'s options."""
    from activetissue.io.config import parse_override
    from activetissue.model.parameters import ModelParameters

    allowed = {
        name
        for name, prm in inspect.signature(func).parameters.items()
        if prm.kind is inspect.Parameter.KEYWORD_ONLY
        and name not in ("progress", "parameters", "quiet", "resume")
    }
    model: dict[str, Any] = {}
    kwargs: dict[str, Any] = {}
    for text in sets:
        key, value = parse_override(text)
        if key.startswith("model."):
            model[key[len("model.") :]] = value
        elif key in allowed:
            kwargs[key] = value
        else:
            raise UserError(
                f"--set {key}: unknown key (model.* or one of {', '.join(sorted(allowed))})"
            )
    kwargs["parameters"] = ModelParameters.from_dict(model)
    return kwargs


def print_summary(summary: dict[str, Any], keys: Sequence[str]) -> None:
    for key in keys:
        q = summary.get(key)
        if isinstance(q, dict) and "value" in q:
            err = q.get("error")
            err_s = f" ± {err:.2g}" if isinstance(err, int | float) else ""
            val = q["value"]
            val_s = f"{val:.4g}" if isinstance(val, int | float) else str(val)
            print(f"  {key}: {val_s}{err_s} {q.get('unit', '')}".rstrip())


def print_run(record: dict[str, Any], out: Path) -> None:
    print(
        f"run: {record['cells']} cells, {record['steps_done']} steps ({record['time']:g} τ), "
        f"seed {record['seed']}, {record['wall_time_s']:.1f} s "
        f"({record['particle_steps_per_s'] or 0:.3g} particle-steps/s); "
        f"wrote {out / 'trajectory.gsd'}"
    )


def add_cluster_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scheduler",
        default=None,
        help="dask scheduler: tcp://host:8786, 'slurm', 'serial' (default: a local "
        "cluster on 127.0.0.1, one worker per core)",
    )
    p.add_argument("--workers", type=int, default=None, help="local workers (default: cores)")
