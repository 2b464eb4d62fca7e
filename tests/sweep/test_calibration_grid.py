"""The calibration grid: built from a real (tiny) sweep, checked, calibrated on, refined from,
and the shipped one checked against its record and the package's default reading."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pyarrow.parquet as pq
import pytest

from activetissue.errors import UserError
from activetissue.sweep.calibrate import calibrate
from activetissue.sweep.calibration_grid import (
    CURVE_POINTS,
    METADATA_KEY,
    build_calibration_grid,
    check_calibration_grid,
    load_calibration_grid,
    shipped_grid,
)
from activetissue.sweep.store import read_store

from .conftest import write_sweep

AXES = "model.active_force = [0.2, 0.4]\nmodel.persistence_time = [0.05, 0.1]"


@pytest.fixture(scope="module")
def seeded_store(tmp_path_factory):
    """A real 2 × 2 sweep (σ × p_t) of 80-cell droplets prepared from a seed, 2 seeds."""
    from activetissue.sweep.execute import run_sweep

    d = tmp_path_factory.mktemp("seeded")
    toml = write_sweep(d, None, axes=AXES, model="adhesion = 0.04", cells=80, duration=4.0)
    return run_sweep(toml, d / "out", scheduler="serial", progress=False)


@pytest.fixture(scope="module")
def grid_file(seeded_store, tmp_path_factory):
    return build_calibration_grid(seeded_store, tmp_path_factory.mktemp("g") / "grid.parquet")


def test_the_grid_is_the_store_compact_with_its_record(seeded_store, grid_file):
    store = read_store(seeded_store)
    grid = load_calibration_grid(grid_file)
    assert len(grid.rows) == len(store) == 8
    for column in ("D", "D_paper", "t_c", "tau_star", "phi", "model.active_force", "seed"):
        np.testing.assert_array_equal(grid.rows[column], store[column])
    assert max(len(c) for c in grid.rows["curve_msd"]) <= CURVE_POINTS
    r = grid.record
    assert r["reading"] == {
        "active_scope": "per_cell", "ring_point": "per_step",
        "xi_normalization": "chi", "renewal": "deterministic",
        "contact_law": "harmonic",
    }  # fmt: skip
    assert r["observables"]["estimator"] == "paper" and r["seeds"] == 2 and r["points"] == 4
    assert r["run"]["cells"] == 80 and r["run"]["duration"] == pytest.approx(4.0)
    assert r["axes"] == {"active_force": [0.2, 0.4], "persistence_time": [0.05, 0.1]}
    assert r["sweep"]["droplets"][0]["seed"] == 0  # what --refine prepares again
    from activetissue import __version__

    assert r["version"] == __version__
    assert grid_file.stat().st_size < 200_000


def test_check_finds_a_grid_that_does_not_match_its_record(grid_file, tmp_path):
    grid = load_calibration_grid(grid_file)
    # the tiny grid reads D by the paper's window; the package's default is the diffusive one
    assert check_calibration_grid(grid) == [
        "D read by 'paper', the package's default is 'diffusive'"
    ]
    # a row run under another reading than the record says
    table = pq.read_table(grid_file)
    frame = table.to_pandas()
    frame.loc[0, "model.ring_point"] = "persistent"
    import pyarrow as pa

    bad = pa.Table.from_pandas(frame, schema=table.schema, preserve_index=False)
    pq.write_table(bad, tmp_path / "bad.parquet")
    problems = check_calibration_grid(load_calibration_grid(tmp_path / "bad.parquet"))
    assert any("ring_point" in p for p in problems)
    # a record that says another version ran it
    meta = json.loads(table.schema.metadata[METADATA_KEY])
    meta["version"] = "0.0.1"
    old = table.replace_schema_metadata({**table.schema.metadata, METADATA_KEY: json.dumps(meta)})
    pq.write_table(old, tmp_path / "old.parquet")
    problems = check_calibration_grid(load_calibration_grid(tmp_path / "old.parquet"))
    assert any("rebuild it" in p for p in problems)


def test_a_grid_needs_droplets_prepared_from_seeds(tiny_store, tmp_path):
    # the conftest's tiny sweep starts from a droplet file: --refine could not make it again
    with pytest.raises(UserError, match="droplets are files"):
        build_calibration_grid(tiny_store, tmp_path / "g.parquet")
    assert not (tmp_path / "g.parquet").exists()
    with pytest.raises(UserError, match="not a calibration grid"):
        load_calibration_grid(tiny_store / "results.parquet")


def test_calibrate_on_a_grid_writes_a_preset_that_records_it(grid_file, tmp_path, monkeypatch):
    store = load_calibration_grid(grid_file).rows
    node = store[(store["model.active_force"] == 0.4) & (store["model.persistence_time"] == 0.05)]
    tau, phi = float(node.tau_star.mean()), float(node.phi.mean())
    res = calibrate(D=tau * 64 / 20, D_error=0.1 * tau * 64 / 20, t_c=20, radius=8,
                    radius_error=1.0, phi=phi, grid=grid_file, out_dir=tmp_path / "cal",
                    constraints={"D_min": -1.0}, progress=False)  # fmt: skip
    assert res["stage"] == "grid" and not res["verified"]  # a grid is not refined unasked
    assert res["refine"] is None and not (tmp_path / "cal" / "droplets").exists()
    text = (tmp_path / "cal" / "preset.toml").read_text()
    (table,) = tomllib.loads(text).values()
    assert table["model"]["active_force"] == pytest.approx(res["best"]["active_force"])
    assert table["model"]["xi_normalization"] == "chi"  # the grid's reading
    assert table["model"]["adhesion"] == 0.04 and table["error"]["adhesion"] == 0.0
    tau_s = res["time_unit_s"]
    assert table["units"]["time_unit_s"] == {"value": tau_s["value"], "error": tau_s["error"]}
    assert table["units"]["length_unit_um"] == {"value": 8.0, "error": 1.0}
    # K·R = Y R² with the paper's Y = 44 ± 11 Pa: 2.8e-4 dyn ± 35 %
    force = table["units"]["force_unit_dyn"]
    assert force["value"] == pytest.approx(2.816e-4) and force["error"] / force["value"] == (
        pytest.approx(np.hypot(0.25, 0.25))
    )
    c = table["calibration"]
    assert c["grid"]["sha256"] == load_calibration_grid(grid_file).sha256
    assert c["grid"]["cells"] == 80 and c["estimator"] == "paper" and c["stage"] == "grid"
    assert c["targets"]["radius"] == 8.0 and c["measured"]["t_c"] == 20.0
    # the file is a preset: the parameters and the units come back from it
    from activetissue.model.parameters import ModelParameters

    monkeypatch.chdir(tmp_path)
    params = ModelParameters.from_dict({"preset": "cal/preset.toml"})
    assert params.active_force == pytest.approx(res["best"]["active_force"])
    assert params.preset() == "cal/preset.toml"


def test_refinement_from_a_grid_prepares_its_droplets_again(grid_file, seeded_store, tmp_path):
    store = read_store(seeded_store)
    node = store[(store["model.active_force"] == 0.4) & (store["model.persistence_time"] == 0.1)]
    res = calibrate(D=0.2, t_c=20, radius=8, phi=float(node.phi.mean()), grid=grid_file,
                    out_dir=tmp_path / "cal", refine=True, max_rounds=1, seeds=1,
                    scheduler="serial", constraints={"D_min": -1.0},
                    progress=False)  # fmt: skip
    assert res["stage"] == "refined" and res["verified"]
    assert len(res["refine"]["rounds"]) == 1
    droplets = sorted(p.name for p in (tmp_path / "cal" / "droplets").iterdir())
    assert droplets == sorted(p.name for p in (seeded_store / "droplets").iterdir())
    # the same droplet the grid's runs started from, prepared again from its seed
    from activetissue.io.trajectory import read_frame

    mine = read_frame(tmp_path / "cal" / "droplets" / droplets[0])[0]
    np.testing.assert_array_equal(mine, read_frame(seeded_store / "droplets" / droplets[0])[0])
    runs = read_store(tmp_path / "cal" / "01-refine1")
    assert set(runs["cells"]) == {80} and set(runs["duration"]) == {4.0}


def test_a_sweep_and_a_grid_are_one_choice(grid_file, seeded_store, tmp_path):
    with pytest.raises(UserError, match="either a sweep"):
        calibrate(tissue="ectoderm", sweep_dir=seeded_store, grid=grid_file, out_dir=tmp_path)


def test_the_shipped_grid_matches_its_record_and_the_default_reading():
    path = shipped_grid()
    if path is None:
        pytest.skip("no calibration grid is shipped yet (python tools/build_calibration_grid.py)")
    grid = load_calibration_grid()
    assert check_calibration_grid(grid) == []
    assert path.stat().st_size < 3_000_000


def test_without_a_shipped_grid_calibrate_says_how_to_make_one(tmp_path):
    if shipped_grid() is not None:
        pytest.skip("a grid is shipped")
    with pytest.raises(UserError, match="no calibration grid is installed") as err:
        calibrate(tissue="ectoderm", out_dir=tmp_path / "cal", progress=False)
    assert "build_calibration_grid.py" in str(err.value)
    assert not (tmp_path / "cal").exists()
