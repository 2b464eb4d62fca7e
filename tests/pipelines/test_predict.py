"""``predict``: from a preset to the tensiometer's, the fusion's and the slab's predictions in
physical units with the units' errors, beside the experiment, resumable."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from activetissue.errors import UserError
from activetissue.pipelines.predict import (
    predict,
    read_experiment,
    seed_mean,
    to_physical,
    verdict,
)
from activetissue.pipelines.predict_options import SIZES, PredictOptions

TOY = {
    "tension_cells": 200,
    "tension_equilibrate": 10.0,
    "tension_duration": 40.0,
    "compression_cells": 100,
    "hold_time": 20.0,
    "fusion_cells": 60,
    "fusion_duration": 60.0,
    "seeds": 2,
    "bootstrap": 10,
}
"""Toy sizes: seconds (the quick size is minutes)."""


@pytest.fixture(autouse=True)
def _one_thread():
    import numba

    old = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(old)


def test_seed_mean_is_the_mean_and_its_standard_error():
    q = seed_mean([{"value": 1.0, "error": 0.5}, {"value": 3.0}, {"value": None, "note": "x"}])
    assert (q["value"], q["n"], q["runs"]) == (2.0, 2, 3)
    assert q["error"] == pytest.approx(1.0)  # sd √2 over √2
    assert "x" in q["note"]
    one = seed_mean([{"value": 2.0, "error": 0.3}])
    assert (one["value"], one["error"], one["error_from"]) == (2.0, 0.3, "the one run's own error")
    none = seed_mean([{"value": None, "note": "not converged"}])
    assert none["value"] is None and none["note"] == "not converged"


def test_sampled_units_agree_with_propagated_ones_at_small_errors():
    from activetissue.analysis.tensiometry import SimulationUnits

    small = SimulationUnits(8.0, 4.0, 3e-4, 0.24, 0.12, 0.09e-4)  # 3 % each
    q = {"value": 0.05, "error": 0.002}
    p = to_physical(q, (-1, 0, 1), 1e4, "dyn/cm", small, "propagate")
    s = to_physical(q, (-1, 0, 1), 1e4, "dyn/cm", small, "sample")
    assert s["value"] == p["value"] == pytest.approx(0.05 * 3e-4 / 8 * 1e4)
    assert s["error"] == pytest.approx(p["error"], rel=0.03)
    lo, hi = s["interval_68"]
    assert lo < p["value"] < hi
    # at the presets' errors (τ ± 35 %) the log-normal interval is lopsided: the propagated
    # error is then the half-width, the interval says more
    wide = SimulationUnits(8.0, 3.7, 2.8e-4, 1.0, 1.3, 0.9e-4)
    t = to_physical({"value": 20.0, "error": 1.0}, (0, 1, 0), 1 / 60, "min", wide, "sample")
    lo, hi = t["interval_68"]
    assert hi - t["median"] > t["median"] - lo


def test_verdicts():
    exp = {"value": 4.5, "error": 0.8}
    assert verdict({"value": 4.0, "error": 1.0}, exp).startswith("agrees")
    assert verdict({"value": 0.5, "error": 0.1}, exp).startswith("differs (-5.0 σ")
    assert verdict({"value": 0.5, "error": 0.6}, exp).startswith("not decided")
    assert verdict({"value": None, "note": "not converged"}, exp) == "no prediction (not converged)"
    assert verdict({"value": 1.0, "error": 0.1}, None) == "—"


def test_an_experiment_file_is_read_in_canonical_units(tmp_path):
    csv = tmp_path / "exp.csv"
    csv.write_text(
        "quantity,value,error,unit\nrelaxation_time,270,48,s\nsurface_tension,0.8,0.2,mN/m\n"
        "fusion_time,3.45,0.4,h\nF_eq,2.0e-6,1e-7,N\n"
    )
    e = read_experiment(csv)
    assert e["relaxation_time"]["value"] == pytest.approx(4.5)
    assert e["relaxation_time"]["unit"] == "min"
    assert e["fusion_time"]["value"] == pytest.approx(207.0)
    assert e["F_eq"]["value"] == pytest.approx(0.2) and e["F_eq"]["unit"] == "dyn"
    assert read_experiment(None)["fusion_time"]["value"] == 207.0  # the paper's ectoderm
    bad = tmp_path / "bad.csv"
    bad.write_text("quantity,value,error,unit\nrelaxation_time,4.5,0.8,min\nviscosity,1,0,Pa\n")
    with pytest.raises(UserError, match=r"bad.csv:3: quantity 'viscosity' is not one of"):
        read_experiment(bad)
    bad.write_text("quantity,value,error,unit\nfusion_time,200,20,um\n")
    with pytest.raises(UserError, match=r"bad.csv:2: unit 'um' is not a unit of fusion_time"):
        read_experiment(bad)
    bad.write_text("quantity,value\nfusion_time,200\n")
    with pytest.raises(UserError, match="missing column"):
        read_experiment(bad)


def test_quick_and_full_sizes_fill_what_is_unset():
    assert PredictOptions().sizes() == SIZES["quick"]
    full = PredictOptions(size="full", hold_time=100.0).sizes()
    assert full["hold_time"] == 100.0 and full["fusion_cells"] == 1000


def test_a_toy_prediction_end_to_end_and_resumed(tmp_path):
    out = tmp_path / "pred"
    r = predict("ectoderm", out, PredictOptions(**TOY), seed=3)
    rows = r["predictions"]
    assert set(rows) == {
        "tensiometer_relaxation_time", "tensiometer_F_eq", "tensiometer_surface_tension",
        "slab_surface_tension", "fusion_decay_time", "fusion_time",
    }  # fmt: skip
    # the slab's γ in dyn/cm, its error the run's and the units'
    slab = rows["slab_surface_tension"]
    units = r["units"]
    k = units["force_dyn"] / (units["length_um"] * 1e-4)
    assert slab["physical"]["value"] == pytest.approx(slab["natural"]["value"] * k)
    rel_units = math.hypot(units["length_error_um"] / units["length_um"],
                           units["force_error_dyn"] / units["force_dyn"])  # fmt: skip
    assert slab["physical"]["units_relative_error"] == pytest.approx(rel_units)
    assert slab["physical"]["error"] > slab["physical"]["statistical_error"]
    assert slab["experiment"]["value"] == 0.8 and slab["verdict"] != "—"
    # τ_r: the mean over both seeds, in min with τ's error
    tau = rows["tensiometer_relaxation_time"]
    seeds = [c["relaxation_time"]["value"] for c in r["runs"]["compression"]]
    got = [v for v in seeds if v is not None]
    if got:
        assert tau["natural"]["value"] == pytest.approx(np.mean(got))
        assert tau["physical"]["value"] == pytest.approx(np.mean(got) * units["time_s"] / 60)
    # the fusion's minutes say which tension they use: the slab's, measured here
    assert rows["fusion_time"]["tension"] == "the slab measured here"
    for name in ("prediction.json", "prediction.txt", "prediction.png", "preset.toml"):
        assert (out / name).stat().st_size > 0, name
    assert (
        "fusion's minutes rescaled with the slab measured here"
        in (out / "prediction.txt").read_text()
    )
    # the preset it writes records the slab's γ, and takes the ectoderm's units
    from activetissue.presets import load_preset

    written = load_preset(out / "preset.toml")
    assert written.surface_tension["value"] == slab["natural"]["value"]
    assert written.units == load_preset("ectoderm").units
    # resumed: every run is the one already made (the same numbers, no new runs)
    stamps = {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("summary.json")}
    again = predict("ectoderm", out, PredictOptions(**TOY), seed=3, resume=True)
    assert {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("summary.json")} == stamps
    assert json.dumps(again["predictions"]) == json.dumps(r["predictions"])
    # with the preset's recorded γ the slab does not run
    out2 = tmp_path / "pred2"
    r2 = predict(out / "preset.toml", out2, PredictOptions(**TOY, tension="preset"), seed=3)
    assert not (out2 / "runs" / "tension").exists() and r2["runs"]["tension"] is None
    assert rows["fusion_time"].get("tension_ratio") == pytest.approx(
        r2["predictions"]["fusion_time"].get("tension_ratio")
    )


def test_bad_input_is_refused_before_any_run(tmp_path):
    out = tmp_path / "p"
    with pytest.raises(UserError, match="no such preset file"):
        predict("nowhere/preset.toml", out)
    with pytest.raises(UserError, match="records no surface tension"):
        predict("ectoderm", out, tension="preset")
    with pytest.raises(UserError, match=r"--experiment x\.csv: no such file"):
        predict("ectoderm", out, experiment="x.csv")
    with pytest.raises(UserError, match="hold_time"):
        predict("ectoderm", out, hold_time=-1.0)
    assert not out.exists()
