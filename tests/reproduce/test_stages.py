"""Each stage owns its claims and rows; the table is the stages' rows in order."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from activetissue.reproduce import MODULES, STAGES, report_rows
from activetissue.reproduce.render import render_markdown, table_lines

SUMMARY = Path(__file__).parent / "data" / "summary-quick.json"


@pytest.fixture
def summary():
    """A quick run's summary (arrays the rows do not read trimmed) and its rows."""
    return json.loads(SUMMARY.read_text(encoding="utf-8"))


def test_every_stage_has_the_interface():
    assert STAGES == ("tracks", "phase", "sensitivity", "tension", "compression", "fusion",
                      "readings")  # fmt: skip
    for name, module in MODULES.items():
        assert module.NAME == name
        for fn in ("work", "run", "rows"):
            assert callable(getattr(module, fn)), (name, fn)


def test_rows_are_those_of_the_recorded_run(summary):
    expected = summary.pop("rows")
    assert report_rows(summary) == expected
    assert [r["section"] for r in expected] == [
        m.NAME for m in MODULES.values() for _ in m.rows(summary)
    ]


def test_stage_rows_say_not_run_for_each_claim(summary):
    summary.pop("rows")
    for name, module in MODULES.items():
        if name == "readings":
            assert module.rows(summary) == []
            continue
        s = copy.deepcopy(summary)
        s["stages"][name] = {"status": "failed", "reason": "RuntimeError: no engine today"}
        rows = module.rows(s)
        assert [(r["claim"], r["paper"], r["experiment"]) for r in rows] == module.claims()
        assert all(r["activetissue"] == "not run: RuntimeError: no engine today" for r in rows)
        assert all(r["status"] == "failed" and r["agrees"] == "—" for r in rows)


def test_stage_rows_answer_the_stage_claims(summary):
    summary.pop("rows")
    for name in ("tracks", "phase", "tension", "fusion"):
        module = MODULES[name]
        got = [(r["claim"], r["paper"], r["experiment"]) for r in module.rows(summary)]
        assert got == module.claims(), name


def test_markdown_holds_the_table(summary):
    summary["figures"] = {}
    md = render_markdown(summary).splitlines()
    lines = table_lines(summary["rows"])
    start = md.index(lines[0])
    assert md[start : start + len(lines)] == lines
    assert "Quick mode: reduced sizes" in "\n".join(md)
