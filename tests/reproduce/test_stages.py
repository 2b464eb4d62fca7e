"""Each stage owns its claims (by id) and answers; the table is one row per claim, in order."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from activetissue.reproduce import MODULES, STAGES, report_rows
from activetissue.reproduce.claims import Answer, Claim
from activetissue.reproduce.claims import stage_rows as claim_rows
from activetissue.reproduce.render import render_markdown, table_lines
from activetissue.reproduce.stages import rows as stage_rows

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
        for fn in ("work", "run", "claims", "answers"):
            assert callable(getattr(module, fn)), (name, fn)


def test_every_claim_has_a_stable_id_of_its_stage():
    ids = []
    for name, module in MODULES.items():
        for claim in module.claims():
            assert isinstance(claim, Claim)
            assert claim.id.startswith(f"{name}.") and claim.id.isascii(), claim.id
            ids.append(claim.id)
    assert len(ids) == len(set(ids)) == 35  # the recorded run's rows
    assert "compression.tau_r" in ids and "fusion.tau_f_rescaled" in ids


def test_rows_are_those_of_the_recorded_run(summary):
    expected = summary.pop("rows")
    assert report_rows(summary) == expected
    assert [r["section"] for r in expected] == [
        m.NAME for m in MODULES.values() for _ in m.claims()
    ]


@pytest.mark.parametrize("name", STAGES)
def test_a_stage_not_run_yields_the_rows_of_all_its_claims(summary, name):
    ran = [r for r in summary.pop("rows") if r["section"] == name]
    summary["stages"][name] = {"status": "failed", "reason": "RuntimeError: no engine today"}
    rows = [r for r in report_rows(summary) if r["section"] == name]
    # The very rows of the run that succeeded, each "not run" with the reason.
    assert [(r["claim"], r["paper"], r["experiment"]) for r in rows] == [
        (r["claim"], r["paper"], r["experiment"]) for r in ran
    ]
    claims = MODULES[name].claims()
    assert [r["claim"] for r in rows] == [claim.text for claim in claims]
    assert all(r["activetissue"] == "not run: RuntimeError: no engine today" for r in rows)
    assert all(r["status"] == "failed" and r["agrees"] == "—" for r in rows)
    summary["stages"][name] = {"status": "not run", "reason": "not selected (--stages)"}
    rows = stage_rows(name, summary)
    assert len(rows) == len(claims) and all(r["status"] == "not run" for r in rows)


def test_a_stage_answers_each_of_its_claims_by_id(summary):
    summary.pop("rows")
    for name, module in MODULES.items():
        result = summary["stages"][name].get("result")
        if result is None:  # readings: not run, and no claims
            assert module.claims() == [] and module.answers({}, summary) == {}
            continue
        answers = module.answers(result, summary)
        assert set(answers) == {claim.id for claim in module.claims()}, name
        assert all(isinstance(a, Answer) for a in answers.values())
    # An answer missing, or one to no claim, is the stage's mistake, named.
    tension = MODULES["tension"]
    with pytest.raises(KeyError, match=r"tension\.gamma_slab"):
        claim_rows(summary, "tension", tension.claims(), lambda result, summary: {})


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
