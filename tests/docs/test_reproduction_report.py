"""The generator of docs/reproduction.md's tables (tools/ring_point_report.py) writes
whole Markdown tables: a sweep's table keeps its header and separator rows."""

import importlib.util
import sys
from pathlib import Path

import pytest

TOOLS = Path(__file__).resolve().parents[2] / "tools"
TABLE = (
    "| active_force | D | seeds |\n|---|---|---|\n| 0.6 | 0.00015 | 1 |\n\n"
    "1 runs, 2 CPU-minutes in all."
)


@pytest.fixture
def report(monkeypatch):
    monkeypatch.syspath_prepend(str(TOOLS))  # the script imports evidence_tables
    spec = importlib.util.spec_from_file_location(
        "ring_point_report", TOOLS / "ring_point_report.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    import evidence_tables

    monkeypatch.setattr(evidence_tables, "table", lambda store: TABLE)
    yield module
    sys.modules.pop("evidence_tables", None)


def test_a_sweep_block_is_a_whole_table(report, tmp_path):
    block = report.block(tmp_path, "sweep:per_cell_per_step")
    lines = block.splitlines()
    assert lines[0] == "| active_force | D | seeds |" and lines[1] == "|---|---|---|"
    assert block.endswith("in all.\n")


def test_update_writes_the_tables_between_their_markers(report, tmp_path):
    page = tmp_path / "page.md"
    page.write_text("Intro\n\n<!-- BEGIN sweep:x -->\n| old | rows |\n<!-- END sweep:x -->\nEnd\n")
    report.update(page, tmp_path)
    text = page.read_text()
    assert f"<!-- BEGIN sweep:x -->\n{TABLE}\n<!-- END sweep:x -->" in text
    assert text.startswith("Intro") and text.endswith("End\n")


def test_a_calibration_that_holds_tau_says_so(report, tmp_path):
    """The mesendoderm preset holds the ectoderm's τ: the table must not read as another τ."""
    import json

    q = {"value": 1.0, "error": 0.1}
    verification = {k: q for k in ("D", "tau_star", "phi", "alpha", "t_c")}
    calibration = {
        "tissue": "mesendoderm",
        "parameters": {"active_force": q, "persistence_time": q},
        "verification": verification,
        "time_unit_s": {"value": 2.8, "error": 0.8},
        "calibration_targets": {"time_unit": "3.7s"},
    }
    (tmp_path / "calib-meso").mkdir()
    (tmp_path / "calib-meso" / "calibration.json").write_text(json.dumps(calibration))
    row = report.calibrations(tmp_path).splitlines()[2]
    assert "| 3.7s held (its D gives 2.8 ± 0.8) |" in row
