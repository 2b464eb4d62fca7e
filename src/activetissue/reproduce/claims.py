"""The claims of the report and the pieces of its rows: numbers as text, the agreement rule.

A stage declares each of its claims once (:class:`Claim`, with a stable ``id`` such as
``"compression.tau_r"``) and answers them by id (:class:`Answer`); :func:`stage_rows` puts
the two together in the order of the claims, and a stage that did not succeed gets every
one of its claims "not run" with the reason, without code of its own for that.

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
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Claim:
    """A claim of the table: its id, its text, the paper's (simulation) value and the
    experiment's."""

    id: str
    text: str
    paper: str
    experiment: str


@dataclass(frozen=True)
class Answer:
    """What activetissue measured for a claim: the table's text, whether it agrees, and the
    numbers behind the text."""

    text: str
    agrees: str
    values: dict[str, Any] = field(default_factory=dict)


Answers = Callable[[dict[str, Any], dict[str, Any]], dict[str, Answer]]
"""A stage's ``answers(result, summary)``: its claims' answers by claim id."""


def fmt(x: float | None, err: float | None = None, digits: int = 3) -> str:
    """A number (and error) for the table; "—" for a missing value."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    text = f"{x:.{digits}g}"
    if err is not None and math.isfinite(err) and err > 0:
        text += f" ± {err:.2g}"
    return text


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
    combined_err = math.hypot(ours_err or 0.0, ref_err or 0.0)
    if ref_range is not None:
        lo, hi = ref_range
        ok = ours + k * (ours_err or 0.0) >= lo and ours - k * (ours_err or 0.0) <= hi
        if ok:
            return True, "yes"
        mid = 0.5 * (lo + hi)
        return False, f"no ({ours / mid:.2g}× the range's middle)"
    if abs(ours - ref) <= k * combined_err:
        return True, "yes"
    if ref == 0:
        return False, "no"
    return False, f"no ({ours / ref:.2g}×)"


def row(section: str, claim: Claim, answer: Answer, stage_status: str | None = None) -> dict:
    """One row of the table: a stage's claim and its answer (see the module notes)."""
    return {
        "section": section,
        "claim": claim.text,
        "paper": claim.paper,
        "experiment": claim.experiment,
        "activetissue": answer.text,
        "agrees": answer.agrees,
        "values": answer.values,
        "status": stage_status or "ok",
    }


def agree_text(parts: list[tuple[str, tuple[bool | None, str]]]) -> tuple[str, list]:
    """The "agrees?" text of a value against each (name, :func:`agreement`) that decided."""
    shown = [(name, result) for name, result in parts if result[0] is not None]
    if not shown:
        return "—", []
    if len(shown) > 1:
        text = "; ".join(f"{name}: {result[1]}" for name, result in shown)
    else:
        text = f"{shown[0][1][1]} (vs {shown[0][0]})"
    return text, [
        {"against": name, "agrees": result[0], "text": result[1]} for name, result in shown
    ]


def against(name: str, *args: Any, **kwargs: Any) -> str:
    """:func:`agree_text` of one comparison: ``agreement(*args, **kwargs)`` against ``name``."""
    return agree_text([(name, agreement(*args, **kwargs))])[0]


def not_run(summary: dict[str, Any], stage: str, claims: list[Claim]) -> list[dict[str, Any]]:
    """The rows of a stage that did not run: "not run: " and the reason, for each claim."""
    record = summary["stages"].get(stage, {})
    why = record.get("reason") or record.get("status") or "not run"
    answer = Answer(f"not run: {why}", "—", {})
    return [row(stage, claim, answer, record.get("status", "not run")) for claim in claims]


def stage_rows(
    summary: dict[str, Any], stage: str, claims: list[Claim], answers: Answers
) -> list[dict[str, Any]]:
    """A stage's rows, one per claim in the order of ``claims``.

    When the stage succeeded, each claim's row is its answer in
    ``answers(result, summary)`` (looked up by the claim's id; an answer to no claim, or a
    claim without an answer, is an error of the stage); else every claim is "not run"
    (:func:`not_run`).
    """
    record = summary["stages"].get(stage, {})
    if record.get("status") != "ok":
        return not_run(summary, stage, claims)
    given = answers(record["result"], summary)
    ids = [claim.id for claim in claims]
    if set(given) != set(ids):
        missing = ", ".join(i for i in ids if i not in given) or "none"
        extra = ", ".join(i for i in given if i not in ids) or "none"
        raise KeyError(
            f"stage {stage}: claims not answered: {missing}; answers to no claim: {extra}"
        )
    return [row(stage, claim, given[claim.id]) for claim in claims]


def stage_result(summary: dict[str, Any], stage: str) -> dict[str, Any] | None:
    """The result of a stage that succeeded, else None."""
    record = summary["stages"].get(stage, {})
    return record["result"] if record.get("status") == "ok" else None
