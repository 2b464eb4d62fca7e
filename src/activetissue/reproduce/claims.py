"""The pieces of the report's rows: numbers as text, the agreement rule, a row.

"Agrees" in the table means within two combined standard errors (the quoted errors of the
two values in quadrature); where the reference is a range the paper states (φ within 10 % of
1, τ* in 0.03–0.08) it means inside the range; otherwise the ratio is given.

A row is a dict: ``section`` (the stage), ``claim``, ``paper``, ``experiment``,
``activetissue`` and ``agrees`` (the table's text), ``values`` (the numbers behind the text)
and ``status`` (the stage's: ``ok``, ``failed``, ``not run``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

Claim = tuple[str, str, str]
"""A claim of the table: its text, the paper's (simulation) value and the experiment's."""


def fmt(x: float | None, err: float | None = None, digits: int = 3) -> str:
    """A number (and error) for the table; "—" for a missing value."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    s = f"{x:.{digits}g}"
    if err is not None and math.isfinite(err) and err > 0:
        s += f" ± {err:.2g}"
    return s


def agreement(
    ours: float | None,
    ours_err: float | None,
    ref: float | None,
    ref_err: float | None = None,
    *,
    k: float = 2.0,
    ref_range: tuple[float, float] | None = None,
) -> tuple[bool | None, str]:
    """Within ``k`` combined standard errors (or inside ``ref_range``), else the ratio.

    A value whose own error is as large as itself decides nothing: it reads
    "not decided" (e.g. t_c = 128 ± 160 min against ~20 would agree only through its error).
    """
    if ours is None or (ref is None and ref_range is None):
        return None, "—"
    if ours_err is not None and math.isfinite(ours_err) and ours_err >= abs(ours) > 0:
        return None, f"not decided (error {ours_err:.2g} as large as the value {ours:.2g})"
    e = math.hypot(ours_err or 0.0, ref_err or 0.0)
    if ref_range is not None:
        lo, hi = ref_range
        ok = ours + k * (ours_err or 0.0) >= lo and ours - k * (ours_err or 0.0) <= hi
        if ok:
            return True, "yes"
        mid = 0.5 * (lo + hi)
        return False, f"no ({ours / mid:.2g}× the range's middle)"
    if abs(ours - ref) <= k * e:
        return True, "yes"
    if ref == 0:
        return False, "no"
    return False, f"no ({ours / ref:.2g}×)"


def row(section, claim, paper, experiment, ours, agrees, values, stage_status=None) -> dict:
    """One row of the table (see the module notes)."""
    return {
        "section": section,
        "claim": claim,
        "paper": paper,
        "experiment": experiment,
        "activetissue": ours,
        "agrees": agrees,
        "values": values,
        "status": stage_status or "ok",
    }


def agree_text(parts: list[tuple[str, tuple[bool | None, str]]]) -> tuple[str, list]:
    """The "agrees?" text of a value against each (name, :func:`agreement`) that decided."""
    shown = [(name, r) for name, r in parts if r[0] is not None]
    if not shown:
        return "—", []
    text = "; ".join(f"{name}: {r[1]}" for name, r in shown) if len(shown) > 1 else shown[0][1][1]
    if len(shown) == 1:
        text = f"{text} (vs {shown[0][0]})"
    return text, [{"against": n, "agrees": r[0], "text": r[1]} for n, r in shown]


def against(name: str, *args: Any, **kwargs: Any) -> str:
    """:func:`agree_text` of one comparison: ``agreement(*args, **kwargs)`` against ``name``."""
    return agree_text([(name, agreement(*args, **kwargs))])[0]


def not_run(summary: dict[str, Any], stage: str, claims: list[Claim]) -> list[dict[str, Any]]:
    """The rows of a stage that did not run: "not run: " and the reason, for each claim."""
    rec = summary["stages"].get(stage, {})
    why = rec.get("reason") or rec.get("status") or "not run"
    return [
        row(
            stage,
            claim,
            paper,
            experiment,
            f"not run: {why}",
            "—",
            {},
            stage_status=rec.get("status", "not run"),
        )
        for claim, paper, experiment in claims
    ]


def stage_rows(
    summary: dict[str, Any],
    stage: str,
    claims: list[Claim],
    rows_of: Callable[[dict[str, Any], list[Claim], dict[str, Any]], list[dict[str, Any]]],
) -> list[dict[str, Any]]:
    """A stage's rows: ``rows_of(result, claims, summary)`` when the stage succeeded, else
    its claims "not run" (:func:`not_run`)."""
    rec = summary["stages"].get(stage, {})
    if rec.get("status") != "ok":
        return not_run(summary, stage, claims)
    return rows_of(rec["result"], claims, summary)


def stage_result(summary: dict[str, Any], stage: str) -> dict[str, Any] | None:
    """The result of a stage that succeeded, else None."""
    rec = summary["stages"].get(stage, {})
    return rec["result"] if rec.get("status") == "ok" else None
