"""The rows' pieces: numbers as text, the agreement rule, the rows of a stage not run."""

from __future__ import annotations

from activetissue.reproduce.claims import (
    Answer,
    Claim,
    against,
    agree_text,
    fmt,
    not_run,
    stage_result,
    stage_rows,
)


def test_fmt():
    assert fmt(None) == "—" and fmt(float("nan")) == "—"
    assert fmt(0.123456) == "0.123"
    assert fmt(2.0, 0.25) == "2 ± 0.25"
    assert fmt(2.0, 0.0) == "2"


def test_agree_text_names_the_reference_when_one_decides():
    assert against("paper", 1.0, 0.1, 1.05) == "yes (vs paper)"
    text, parts = agree_text([("paper", (True, "yes")), ("experiment", (False, "no (2×)"))])
    assert text == "paper: yes; experiment: no (2×)" and len(parts) == 2
    assert agree_text([("paper", (None, "—"))]) == ("—", [])


def test_not_run_rows():
    summary = {"stages": {"phase": {"status": "not run", "reason": "not selected (--stages)"}}}
    rows = not_run(summary, "phase", [Claim("phase.claim", "claim", "paper", "exp")])
    assert rows == [
        {
            "section": "phase",
            "claim": "claim",
            "paper": "paper",
            "experiment": "exp",
            "activetissue": "not run: not selected (--stages)",
            "agrees": "—",
            "values": {},
            "status": "not run",
        }
    ]
    claim = Claim("fusion.c", "c", "p", "e")
    assert not_run({"stages": {}}, "fusion", [claim])[0]["activetissue"] == "not run: not run"
    assert stage_result(summary, "phase") is None


def test_stage_rows_follow_the_claims_and_look_answers_up_by_id():
    claims = [
        Claim("stage.first", "first", "p1", "e1"),
        Claim("stage.second", "second", "p2", "e2"),
    ]
    summary = {"stages": {"stage": {"status": "ok", "result": {"x": 2}}}}

    def answers(result, _summary):  # in another order than the claims
        return {
            "stage.second": Answer(f"x = {result['x']}", "yes", {"x": result["x"]}),
            "stage.first": Answer("one", "—"),
        }

    rows = stage_rows(summary, "stage", claims, answers)
    assert [(r["claim"], r["activetissue"], r["agrees"]) for r in rows] == [
        ("first", "one", "—"),
        ("second", "x = 2", "yes"),
    ]
    assert rows[1]["values"] == {"x": 2} and rows[0]["paper"] == "p1"
    assert {r["status"] for r in rows} == {"ok"}
    summary["stages"]["stage"] = {"status": "not run", "reason": "not selected (--stages)"}
    rows = stage_rows(summary, "stage", claims, answers)
    assert [r["activetissue"] for r in rows] == ["not run: not selected (--stages)"] * 2
