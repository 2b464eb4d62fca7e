"""Readings (only when asked): the paper's best fit under every reading, a report section.

:func:`~activetissue.reproduce.readings.run_readings` on one droplet; the section is the
table of :func:`~activetissue.reproduce.readings.format_table`, and the stage adds no
row to the claims table.
"""

from __future__ import annotations

from typing import Any

from activetissue.reproduce.claims import Answer, Claim
from activetissue.reproduce.context import Context
from activetissue.reproduce.sizes import DT

NAME = "readings"


def work(sizes: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    steps = sizes.get("duration", 0.0) / DT
    return len(opts.get("readings") or range(6)) * sizes["cells"] * steps


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """The readings' rows and their table."""
    from activetissue.reproduce.readings import READINGS, format_table, run_readings

    sizes = opts["sizes"]
    readings = [tuple(r) for r in opts.get("readings") or READINGS]
    droplet = ctx.droplet(sizes["cells"], ctx.seed)
    last = {"name": None, "done": 0}

    def progress(name: str, done: int, total: int) -> None:
        if name != last["name"]:
            last["name"], last["done"] = name, 0
        ctx.tracker.add(sizes["cells"] * (done - last["done"]), message=f"reading {name}")
        last["done"] = done

    rows = run_readings(
        droplet,
        ctx.out / "readings",
        readings=readings,
        duration=sizes["duration"],
        skip=min(20.0, 0.2 * sizes["duration"]),
        seed=ctx.seed,
        progress=progress,
    )
    return {"rows": rows, "table": format_table(rows)}


def claims() -> list[Claim]:
    """None: the readings are a section of their own."""
    return []


def answers(result: dict[str, Any], summary: dict[str, Any]) -> dict[str, Answer]:
    """None: the stage has no claims."""
    return {}
