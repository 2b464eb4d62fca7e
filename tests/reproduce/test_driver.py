"""`reproduce`: the whole chain at toy sizes, its report, its cache and its failures."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from activetissue import reproduce as rep
from activetissue.errors import UserError
from activetissue.reproduce import (
    agreement,
    fmt,
    reproduce,
    stage_sizes,
    table_lines,
)

TOY = {"cells": 60, "time_scale": 0.1}


@pytest.fixture(autouse=True, scope="module")
def _one_thread():
    import numba

    old = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(old)


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    calls: list[tuple[float, float, dict]] = []
    summary = reproduce(out, progress=lambda t, n, s: calls.append((t, n, s)), **TOY)
    return out, summary, calls


def test_toy_quick_report_has_every_row_filled_or_not_run(toy):
    out, summary, calls = toy
    for name in ("report.md", "report.html", "summary.json"):
        assert (out / name).stat().st_size > 1000
    assert set(summary["stages"]) == set(rep.STAGES)
    assert summary["stages"]["readings"]["status"] == "not run"
    rows = summary["rows"]
    sections = {r["section"] for r in rows}
    assert sections == {"tracks", "phase", "sensitivity", "tension", "compression", "fusion"}
    for r in rows:
        text = r["activetissue"]
        assert text and text != "—", r["claim"]
        if r["status"] != "ok":
            assert text.startswith("not run: ") and len(text) > len("not run: ")
    md = (out / "report.md").read_text()
    assert "Quick mode: reduced sizes" in md
    html = (out / "report.html").read_text()
    assert "data:image/png;base64," in html and "<table>" in html
    # progress: monotonic work, a total, the stage and an ETA
    done = [c[0] for c in calls]
    assert done == sorted(done) and calls[-1][0] <= calls[-1][1]
    assert {"stage", "eta_s", "elapsed_s"} <= set(calls[-1][2])


def test_toy_stages_ran_and_give_units(toy):
    _, summary, _ = toy
    st = summary["stages"]
    for name in ("tracks", "phase", "sensitivity", "compression", "fusion"):
        assert st[name]["status"] == "ok", st[name].get("reason")
    tracks = st["tracks"]["result"]
    # Toy runs of a few τ: the diffusive window has no lags (D "not resolved", with a bound);
    # the paper's window reads a number from the last lags.
    assert tracks["D_physical"]["unit"] == "um^2/min" and tracks["D"]["not_resolved"] == 2
    assert tracks["D_paper_physical"]["value"] > 0 and tracks["D"]["upper_bound"] > 0
    comb = st["compression"]["result"]["combined"]
    assert comb["runs"] == 3
    assert comb["surface_tension_R3"]["physical"]["unit"] == "dyn/cm"
    assert comb["relaxation_time"]["physical"]["unit"] == "min"


def test_the_stages_take_the_assays_measurements(toy):
    out, summary, _ = toy
    st = summary["stages"]
    for run in st["compression"]["result"]["runs"]:
        recorded = json.loads(
            (out / "compression" / f"seed{run['seed']}" / "summary.json").read_text()
        )
        for key in ("relaxation_time", "F_eq", "R3", "surface_tension", "fit"):
            assert run[key] == recorded[key], key
    fusion = st["fusion"]["result"]
    recorded = json.loads((out / "fusion" / "run" / "summary.json").read_text())
    assert fusion["finished"] and fusion["hull"]["fit"] == recorded["fit"]
    assert fusion["decay_time"] == recorded["decay_time"]
    assert fusion["projected"]["fit"] == recorded["projected"]["fit"]


def test_report_rows_match_summary_json(toy):
    out, _, _ = toy
    on_disk = json.loads((out / "summary.json").read_text())
    md = (out / "report.md").read_text().splitlines()
    lines = table_lines(on_disk["rows"])
    start = md.index(lines[0])
    assert md[start : start + len(lines)] == lines
    # the numbers in the text are those of the stage results
    d_row = next(r for r in on_disk["rows"] if r["claim"].startswith("D (µm²/min) by the paper"))
    d = on_disk["stages"]["tracks"]["result"]["D_paper_physical"]
    assert fmt(d["value"], d["error"]) in d_row["activetissue"]
    assert d_row["values"]["activetissue"]["value"] == d["value"]
    bound = on_disk["stages"]["tracks"]["result"]["D"]["upper_bound"]
    d_row = next(r for r in on_disk["rows"] if r["claim"].startswith("D (µm²/min), diffusive"))
    assert d_row["activetissue"].startswith("not resolved") and fmt(bound) in d_row["activetissue"]
    tau_row = next(r for r in on_disk["rows"] if r["claim"].startswith("τ_r"))
    q = on_disk["stages"]["compression"]["result"]["combined"]["relaxation_time"]
    if q["value"] is not None:
        assert fmt(q["physical"]["value"], q["physical"]["error"]) in tau_row["activetissue"]


def test_resume_reuses_the_cache(toy):
    out, summary, _ = toy
    again = reproduce(out, **TOY)
    for name in ("tracks", "compression", "fusion"):
        assert again["stages"][name]["wall_time_s"] == summary["stages"][name]["wall_time_s"]
    assert again["rows"] == summary["rows"]


def test_failed_stage_keeps_the_others(tmp_path, monkeypatch):
    def boom(ctx, opts):
        raise RuntimeError("no engine today")

    monkeypatch.setattr(rep.MODULES["phase"], "run", boom)
    s = reproduce(tmp_path, stages=["phase"], **TOY)
    assert s["stages"]["phase"]["status"] == "failed"
    assert "RuntimeError: no engine today" in s["stages"]["phase"]["reason"]
    phase_rows = [r for r in s["rows"] if r["section"] == "phase"]
    assert phase_rows and all("no engine today" in r["activetissue"] for r in phase_rows)
    others = [r for r in s["rows"] if r["section"] == "tracks"]
    assert all(r["activetissue"].startswith("not run: not selected") for r in others)
    assert (tmp_path / "report.md").is_file() and (tmp_path / "report.html").is_file()


def test_agreement_rule():
    assert agreement(1.0, 0.1, 1.15, 0.05) == (True, "yes")  # 0.15 <= 2 * 0.112
    ok, text = agreement(2.0, 0.1, 1.0, 0.1)
    assert not ok and text == "no (2×)"
    assert agreement(0.05, 0.0, None, ref_range=(0.03, 0.08))[0] is True
    assert agreement(None, None, 1.0) == (None, "—")
    # agreeing only through an error as large as the value decides nothing
    ok, text = agreement(128.0, 160.0, 20.0)
    assert ok is None and text.startswith("not decided")


def test_stage_sizes_scale_and_check():
    s = stage_sizes("quick", cells=50, time_scale=0.5)
    assert s["tracks"]["cells"] == 50 and s["fusion"]["cells"] == 50
    assert s["compression"]["hold_time"] == pytest.approx(
        0.5 * rep.SIZES["quick"]["compression"]["hold_time"]
    )
    assert s["tracks"]["transient"] <= 0.5 * s["tracks"]["duration"]
    assert stage_sizes("full")["compression"]["cells"] == 1000
    with pytest.raises(UserError):
        stage_sizes("medium")
    with pytest.raises(UserError):
        stage_sizes("quick", cells=5)
    assert math.isclose(rep.snap(0.032), 0.03)


FLUID_PRESET = """[fluid]
description = "the paper's Table 1 with unit-variance ξ: a fluid tissue (t_c ≈ 8 τ)"
source = "tests"
[fluid.model]
xi_normalization = "unit_variance"
adhesion = 0.04
active_force = 0.88
persistence_time = 0.07
[fluid.units]
time_unit_s = { value = 4.0 }
length_unit_um = { value = 8.0 }
force_unit_dyn = { value = 3e-4 }
"""


def _fluid_preset(folder) -> str:
    """A preset file of a fluid point (41x the paper's D), so that small droplets relax and
    fuse within the quick hold and run."""
    path = folder / "fluid.toml"
    path.write_text(FLUID_PRESET, encoding="utf-8")
    return str(path)


def test_compression_stage_reaches_a_plateau_and_gives_gamma_with_units(tmp_path):
    # 150-cell droplets, the quick hold (200 τ), 3 seeds, both plates closing. Near the
    # jamming line the force is still falling after 200 τ (docs/reproduction.md); a fluid
    # point relaxes within it.
    preset = _fluid_preset(tmp_path)
    s = reproduce(tmp_path / "r", stages=["compression"], cells=150, time_scale=1.0, preset=preset)
    rec = s["stages"]["compression"]
    assert rec["status"] == "ok", rec.get("reason")
    c = rec["result"]["combined"]
    assert c["runs"] == 3
    assert c["plateau_reached"] >= 2, [r["plateau"]["reason"] for r in rec["result"]["runs"]]
    f = c["F_eq"]
    assert f["value"] > 0 and f["unit"] == "K*R" and f["physical"]["unit"] == "dyn"
    gammas = [c[k] for k in ("surface_tension", "surface_tension_R3") if c[k]["value"] is not None]
    assert gammas and all(g["value"] > 0 and g["unit"] == "K" for g in gammas)
    assert all(g["physical"]["unit"] == "dyn/cm" for g in gammas)
    assert c["relaxation_time"]["physical"]["unit"] == "min"
    assert c["young_modulus"]["physical"]["unit"] == "Pa"
    row = next(r for r in s["rows"] if r["claim"].startswith("γ, R3 alternative"))
    if c["surface_tension_R3"]["value"] is not None:
        assert " K = " in row["activetissue"] and row["claim"].endswith("(dyn/cm)")
    # Both plates close, and the report says whether their loads balance.
    assert c["closing"] == ["both"] and len(c["force_balance"]) == 3
    row = next(r for r in s["rows"] if r["claim"].startswith("the plates' forces balance"))
    assert "runs within 3 SE" in row["activetissue"] and "closing: both" in row["activetissue"]
    # The cap form is combined over the seeds; without the slab its row says what it needs.
    assert c["surface_tension_cap"]["unit"] == "K"
    row = next(r for r in s["rows"] if "squeeze's cap" in r["claim"])
    assert row["activetissue"].startswith("needs both the tension and compression stages")


def test_fusion_stage_reduces_the_aspect_ratio_of_a_fluid_tissue(tmp_path):
    # Two 50-cell droplets at a fluid point for 600 τ: small droplets fuse fast.
    preset = _fluid_preset(tmp_path)
    s = reproduce(tmp_path / "r", stages=["fusion"], cells=50, time_scale=0.6, preset=preset)
    rec = s["stages"]["fusion"]
    assert rec["status"] == "ok", rec.get("reason")
    r = rec["result"]
    ar = np.asarray(r["series"]["aspect_ratio"])
    k = max(1, len(ar) // 10)
    assert ar[-k:].mean() < ar[:k].mean() - 0.2
    g = r["geometry"]
    assert g["centre_distance"][-1] < g["centre_distance"][0]
    assert r["classification"]["verdict"] == "fusion"
    assert (tmp_path / "r" / "figures" / "fig5f_fusion.png").is_file()
    # no compression stage ran: the rescaling says why instead of inventing γ
    assert r["rescaled_decay_time"]["value"] is None
    assert r["rescaled_decay_time"]["note"]


def test_tension_stage_reports_the_slab_gamma_with_units(tmp_path):
    s = reproduce(tmp_path, stages=["tension"], cells=200, time_scale=0.2)
    rec = s["stages"]["tension"]
    assert rec["status"] == "ok", rec.get("reason")
    g = rec["result"]["surface_tension"]
    assert g["unit"] == "K" and g["physical"]["unit"] == "dyn/cm" and g["error"] > 0
    row = next(r for r in s["rows"] if r["claim"].startswith("γ, slab"))
    assert " K = " in row["activetissue"] and row["section"] == "tension"
