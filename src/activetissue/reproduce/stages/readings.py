"""Readings (only when asked): the paper's best fit under every reading, a report section.

:func:`~activetissue.reproduce.readings.run_readings` on one droplet; the section is the
table of :func:`~activetissue.reproduce.readings.format_table`, and the stage adds no
row to the claims table.
"""

from __future__ import annotations

from typing import Any

from activetissue.reproduce.context import Context
from activetissue.reproduce.sizes import DT

NAME = "readings"


def work(s: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    steps = s.get("duration", 0.0) / DT
    return len(opts.get("readings") or range(6)) * s["cells"] * steps


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """The readings' rows and their table."""
    from activetissue.reproduce.readings import READINGS, format_table, run_readings

    s = opts["sizes"]
    readings = [tuple(r) for r in opts.get("readings") or READINGS]
    drop = ctx.droplet(s["cells"], ctx.seed)

    def prog(name: str, done: int, total: int, last={"n": None, "d": 0}) -> None:  # noqa: B006
        if name != last["n"]:
            last["n"], last["d"] = name, 0
        ctx.tracker.add(s["cells"] * (done - last["d"]), message=f"reading {name}")
        last["d"] = done

    rows = run_readings(
        drop,
        ctx.out / "readings",
        readings=readings,
        duration=s["duration"],
        skip=min(20.0, 0.2 * s["duration"]),
        seed=ctx.seed,
        progress=prog,
    )
    return {"rows": rows, "table": format_table(rows)}


def rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """None: the readings are a section of their own."""
    return []
