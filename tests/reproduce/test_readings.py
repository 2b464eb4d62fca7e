"""The readings comparison runs end to end on a tiny droplet and tabulates each reading."""

from activetissue.paper import paper_values
from activetissue.reproduce.readings import format_table, run_readings


def test_paper_values_are_shipped():
    pv = paper_values()
    assert pv["simulation"]["best_fit"]["ectoderm"]["active_force"] == 0.88


def test_readings_table(tmp_path, small_droplet):
    rows = run_readings(
        small_droplet,
        tmp_path,
        readings=[("per_pair", "unit_variance"), ("per_cell", "chi")],
        duration=15.0,
        skip=2.0,
    )
    assert [r["reading"] for r in rows] == [
        "per_pair-unit_variance-deterministic",
        "per_cell-chi-deterministic",
    ]
    for r in rows:
        assert r["stable"] and r["contacts_per_cell"] > 0
        # a 13 τ record may leave D unresolved: then the row says why
        assert r["D"] is not None or r["D_note"]
    # contracting every pair packs cells much more densely than one pull per cell
    assert rows[0]["contacts_per_cell"] > rows[1]["contacts_per_cell"]
    table = format_table(rows)
    assert "paper (best fit)" in table and "per_cell-chi" in table
    assert (tmp_path / "readings.md").read_text() == table
