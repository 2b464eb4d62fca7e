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


def test_the_report_and_the_snapshots_are_written_atomically(tmp_path, monkeypatch):
    import numpy as np

    from activetissue.io.trajectory import TrajectoryWriter, make_frame
    from activetissue.plots import reproduction
    from activetissue.reproduce import driver
    from activetissue.reproduce.stages.fusion import snapshots
    from tests.io.test_jsonio import record_atomic_writes

    run = tmp_path / "run"
    run.mkdir()
    with TrajectoryWriter(run / "trajectory.gsd") as w:
        for k in range(3):
            w.append(make_frame(np.full((4, 3), float(k)), np.ones(4), step=k, time=0.1 * k))
    # The writing, not the rendering: rows, figures and pages stand in.
    monkeypatch.setattr(driver, "report_rows", lambda summary: [])
    monkeypatch.setattr(reproduction, "make_figures", lambda summary, out: {})
    monkeypatch.setattr(driver, "render_markdown", lambda summary: "# report\n")
    monkeypatch.setattr(driver, "render_html", lambda summary, out: "<p>report</p>\n")
    written = record_atomic_writes(monkeypatch)
    report = tmp_path / "report"
    snapshots(run, report / "fusion" / "snapshots.npz", 2)
    with np.load(report / "fusion" / "snapshots.npz") as frames:
        assert list(frames["labels"]) == [0, 0, 1, 1] and float(frames["end_time"]) == 0.2
    driver.write_report({}, report)
    assert {"snapshots.npz", "summary.json", "report.md", "report.html"} <= set(written)
    assert (report / "report.md").read_text() == "# report\n"
    assert sorted(p.name for p in report.iterdir()) == [
        "fusion", "report.html", "report.md", "summary.json"
    ]  # fmt: skip
