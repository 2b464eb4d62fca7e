"""The rows' pieces: numbers as text, the agreement rule, the rows of a stage not run."""

from __future__ import annotations

from activetissue.reproduce.claims import against, agree_text, fmt, not_run, stage_result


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
    rows = not_run(summary, "phase", [("claim", "paper", "exp")])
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
    assert not_run({"stages": {}}, "fusion", [("c", "p", "e")])[0]["activetissue"] == (
        "not run: not run"
    )
    assert stage_result(summary, "phase") is None
