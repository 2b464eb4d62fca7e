"""Calibration: targets, grid stage, response-surface refinement, unit conversion."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pandas as pd
import pytest

from activetissue.errors import UserError
from activetissue.sweep.calibrate import calibrate
from activetissue.sweep.refine import fit_quadratic, quadratic_gradient, quadratic_terms, time_unit
from activetissue.sweep.store import read_store, row_table
from activetissue.sweep.targets import experimental_targets

from .conftest import synthetic_rows, write_synthetic_store

TRUE = {"active_force": 0.9, "persistence_time": 0.075}


def model_observables(s: float, p: float) -> dict:
    """A smooth stand-in for the model: D ∝ σ^6.6 p^2.07, φ ∝ σ^0.36 p^-0.17 (the paper's)."""
    d = 2.1e-4 * (s / 0.88) ** 6.6 * (p / 0.07) ** 2.07
    t_c = 330.0 * (0.88 / s) ** 2
    phi = (s / 0.88) ** 0.36 * (p / 0.07) ** -0.17
    return {"D": d, "t_c": t_c, "tau_star": d * t_c, "phi": phi, "alpha": 1.0}


@pytest.fixture
def grid_store(tmp_path):
    sigma = np.round(np.arange(0.6, 1.21, 0.1), 3)
    points = [
        {"active_force": float(s), "persistence_time": p}
        for s, p in itertools.product(sigma, [0.04, 0.06, 0.08, 0.1, 0.12])
    ]

    def observe(m, k):
        return model_observables(m["active_force"], m["persistence_time"])

    rows = synthetic_rows(points, observe, base={"adhesion": 0.04})
    return write_synthetic_store(tmp_path / "grid", rows)


def _targets_for(point):
    """Experimental numbers (R = 8 µm, t_c = 20 min) whose τ* and φ are the model's at point."""
    o = model_observables(point["active_force"], point["persistence_time"])
    return {"D": o["tau_star"] * 64 / 20, "t_c": 20.0, "radius": 8.0, "phi": o["phi"]}


def test_paper_targets_and_time_unit():
    t = experimental_targets(tissue="ectoderm")
    assert t["tau_star"] == pytest.approx(0.22 * 20 / 64)
    rel = math.sqrt((0.05 / 0.22) ** 2 + (2 * 1 / 8) ** 2)
    assert t["tau_star_error"] == pytest.approx(t["tau_star"] * rel)
    assert t["phi"] == 1.0 and t["phi_error"] == pytest.approx(0.1)
    # The paper's conversion: D_sim = 2.1e-4 R²/τ, D_exp = 0.22 µm²/min, R = 8 µm → τ ≈ 3.7 s.
    tau = time_unit(2.1e-4, {}, t)
    assert tau["value"] == pytest.approx(2.1e-4 * 64 / 0.22 * 60)
    assert 3.5 < tau["value"] < 4.0
    meso = experimental_targets(tissue="mesendoderm", t_c="600s")
    assert meso["t_c"] == pytest.approx(10.0) and meso["D"] == 0.60
    with pytest.raises(UserError, match="radius"):
        experimental_targets(D=0.2, t_c=20)
    with pytest.raises(UserError, match="t_c: required"):
        experimental_targets(D=0.2, radius="8um")


def _brownian_tracks(path, rng, n, frames, dt, d):
    """Brownian tracks (µm, frames of ``dt`` min) spread over a tissue 400 µm across."""
    steps = rng.normal(0, math.sqrt(2 * d * dt), size=(n, frames, 3))
    pos = rng.uniform(-200, 200, size=(n, 1, 3)) + np.cumsum(steps, axis=1)
    table = pd.DataFrame(
        {
            "particle": np.repeat(np.arange(n), frames),
            "frame": np.tile(np.arange(frames), n),
            "x": pos[..., 0].ravel(),
            "y": pos[..., 1].ravel(),
            "z": pos[..., 2].ravel(),
        }
    )
    table.to_csv(path, index=False)
    return path


def test_targets_from_tracks(tmp_path):
    """Brownian tracks with D = 0.25 µm²/min: the pipeline's D comes back in µm²/min."""
    rng = np.random.default_rng(0)
    d = 0.25
    # 80 min: α₂ is noise that peaks at the last lags, t_c is "not resolved" and must be given.
    short = _brownian_tracks(tmp_path / "short.csv", rng, 200, 40, 2.0, d)
    with pytest.raises(UserError, match="t_c is not resolved"):
        experimental_targets(tracks=short, frame_interval="2min", length_unit="um", radius="8um")
    # 300 min: the cells move several radii.
    path = _brownian_tracks(tmp_path / "tracks.csv", rng, 200, 150, 2.0, d)
    t = experimental_targets(
        tracks=path, frame_interval="2min", length_unit="um", radius="8um", t_c="20min"
    )
    assert t["t_c"] == 20.0
    # D from the diffusive window (lags 60-100 min: 3 t_c to a third of the tracks), within
    # the bootstrap error the pipeline reports.
    assert 0 < t["D_error"] < 0.3 * d
    assert abs(t["D"] - d) < 3 * t["D_error"]
    assert t["curves"]["lag"].iloc[1] == pytest.approx(2.0)
    assert t["tau_star"] == pytest.approx(t["D"] * t["t_c"] / 64)


def test_grid_stage_recovers_known_parameters(grid_store, tmp_path):
    res = calibrate(
        **_targets_for(TRUE), D_error=0.01, radius_error=0.2, sweep_dir=grid_store,
        out_dir=tmp_path / "cal", refine=False, verify=False, progress=False,
    )  # fmt: skip
    best = res["grid"]["best"]
    assert res["grid"]["feasible"] and res["fit_axes"] == ["active_force", "persistence_time"]
    # Linear interpolation of a steep τ*: within a few % of the truth (grid steps 0.1, 0.02).
    assert best["active_force"] == pytest.approx(0.9, abs=0.01)
    assert best["persistence_time"] == pytest.approx(0.075, abs=0.002)
    assert res["parameters"]["adhesion"] == {"value": 0.04, "error": None, "fitted": False}
    assert res["model_reading"]["active_scope"] == "per_cell"  # the default reading
    assert res["mismatch"] == []
    saved = json.loads((tmp_path / "cal" / "calibration.json").read_text())
    assert saved["grid"]["best"] == pytest.approx(best)
    assert (tmp_path / "cal" / "calibration.png").stat().st_size > 10_000
    # A target only reachable where D < 1e-4 is reported, not silently matched.
    slow = {"active_force": 0.62, "persistence_time": 0.045}
    res2 = calibrate(
        **_targets_for(slow), sweep_dir=grid_store, out_dir=tmp_path / "cal2",
        refine=False, verify=False, progress=False,
    )  # fmt: skip
    assert res2["grid"]["best"]["active_force"] > 0.62
    assert any("tau_star" in m for m in res2["mismatch"])
    assert any("model reading used" in m for m in res2["mismatch"])


def test_a_held_time_unit_carries_an_error_into_the_preset(grid_store, tmp_path):
    # τ held without an error is still known only as well as D and R fix D_sim R²/D: the
    # preset's units, and every minute predicted from it, carry that relative error; an
    # error given with it is kept as given.
    from activetissue.presets import load_preset

    kw = dict(**_targets_for(TRUE), D_error=0.01, radius_error=0.2, sweep_dir=grid_store,
              refine=False, verify=False, progress=False)  # fmt: skip
    held = calibrate(**{**kw, "time_unit": 4.0}, out_dir=tmp_path / "held")
    tau = held["time_unit_s"]
    assert tau["value"] == 4.0 and tau["fitted_error"] > 0
    assert tau["error"] == pytest.approx(4.0 * tau["fitted_error"] / tau["fitted"])
    preset = load_preset(tmp_path / "held" / "preset.toml")
    assert preset.time_unit_s == 4.0
    assert preset.unit_error("time_unit_s") == pytest.approx(tau["error"])
    given = calibrate(**{**kw, "time_unit": 4.0, "time_unit_error": 0.5}, out_dir=tmp_path / "g")
    assert given["time_unit_s"]["error"] == 0.5


def test_quadratic_response_surface():
    u = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=2)))
    coef = np.array([1.0, 0.5, -0.2, 0.3, 0.1, -0.4])
    y = quadratic_terms(u) @ coef
    fit = fit_quadratic(u, y, np.ones(len(u)))
    assert np.allclose(fit, coef)
    g = quadratic_gradient(coef, np.array([0.2, -0.5]))
    assert g == pytest.approx([0.5 + 2 * 0.3 * 0.2 + 0.1 * -0.5, -0.2 + 0.1 * 0.2 - 0.8 * -0.5])


def test_refinement_recovers_parameters_from_noisy_runs(grid_store, tmp_path):
    rng = np.random.default_rng(1)
    calls = []

    def evaluate(points, name):
        calls.append((name, len(points)))

        def noisy(m, k):
            o = model_observables(m["active_force"], m["persistence_time"])
            f = 1 + 0.05 * rng.standard_normal()  # 5 % seed-to-seed scatter of D
            lag = np.geomspace(1.0, 500.0, 20)
            return {
                **o, "D": o["D"] * f, "tau_star": o["tau_star"] * f,
                "phi": o["phi"] + 0.01 * rng.standard_normal(),
                "curve_lag": lag.tolist(), "curve_msd": (6 * o["D"] * lag + 0.5).tolist(),
                "curve_alpha2": np.exp(-np.log(lag / o["t_c"]) ** 2).tolist(),
            }  # fmt: skip

        return row_table(
            synthetic_rows(points, noisy, seeds=3, base={"adhesion": 0.04})
        ).to_pandas()

    res = calibrate(
        **_targets_for(TRUE), D_error=0.01, radius_error=0.2, sweep_dir=grid_store,
        out_dir=tmp_path / "cal", refine=True, verify=True, evaluate=evaluate, progress=False,
    )  # fmt: skip
    assert calls[0] == ("refine1", 9) and calls[-1] == ("verify", 1)
    best = res["best"]
    assert best["active_force"] == pytest.approx(0.9, abs=0.015)
    assert best["persistence_time"] == pytest.approx(0.075, abs=0.003)
    err = res["refine"]["errors"]
    assert 0 < err["seed_scatter"]["active_force"] < err["combined"]["active_force"]
    assert res["verification"]["tau_star"]["n"] == 3
    assert res["time_unit_s"]["value"] == pytest.approx(
        res["verification"]["D"]["value"] * 64 / _targets_for(TRUE)["D"] * 60
    )
    assert (tmp_path / "cal" / "calibration.png").stat().st_size > 10_000
    assert "Gamma" in (tmp_path / "cal" / "calibration.txt").read_text()


def test_end_to_end_on_a_tiny_real_sweep(tiny_store, tmp_path):
    """Targets taken from one point of a real sweep: grid fit, verification runs, figure."""
    df = read_store(tiny_store)
    node = df[(df["model.active_force"] == 0.4) & (df["model.adhesion"] == 0.0)]
    tau, phi = float(node.tau_star.mean()), float(node.phi.mean())
    if not tau > 0:
        pytest.skip("tiny run gave no positive tau*")
    res = calibrate(
        D=tau * 64 / 20, t_c=20, radius=8, phi=phi, sweep_dir=tiny_store,
        out_dir=tmp_path / "cal", refine=False, verify=True, seeds=2, scheduler="serial",
        constraints={"D_min": -1.0}, progress=False,
    )  # fmt: skip
    assert res["grid"]["chi2"] <= res["grid"]["node"]["chi2"] + 1e-9
    assert res["verification"]["runs"] == 2
    assert (tmp_path / "cal" / "calibration.png").stat().st_size > 10_000
    assert set(res["parameters"]) == {"adhesion", "active_force", "persistence_time"}
    # a calibration is a preset file too, at the optimum the verification ran
    assert res["preset"] == str(tmp_path / "cal" / "preset.toml")
    from activetissue.presets import load_preset

    preset = load_preset(res["preset"])
    assert preset.model["active_force"] == res["best"]["active_force"]
    assert preset.calibration["stage"] == "grid" and preset.calibration["verified"]
    # without a sweep, the grid shipped with the package (or what to do without one)
    from activetissue.sweep.calibration_grid import shipped_grid

    if shipped_grid() is None:
        with pytest.raises(UserError, match="no calibration grid is installed"):
            calibrate(D=0.2, t_c=20, radius=8, out_dir=tmp_path / "x")


def test_constants_match_the_packaged_paper_values():
    """The paper's numbers used here agree with ``activetissue/data/paper-values.toml``."""
    import tomllib
    from importlib import resources

    from activetissue.sweep.calibrate import PAPER_TABLE1
    from activetissue.sweep.phase import DEFAULT_CONSTRAINTS, PAPER_BEST_FIT
    from activetissue.sweep.report import PAPER_SENSITIVITY
    from activetissue.sweep.targets import PAPER_EXPERIMENT

    pv = tomllib.loads(
        resources.files("activetissue").joinpath("data/paper-values.toml").read_text()
    )
    for tissue in ("ectoderm", "mesendoderm"):
        e = pv["experiment"][tissue]
        assert PAPER_EXPERIMENT[tissue]["D"] == e["D_um2_per_min"]["value"]
        assert PAPER_EXPERIMENT[tissue]["D_error"] == e["D_um2_per_min"]["error"]
        assert PAPER_EXPERIMENT[tissue]["t_c"] == e["crossover_time_min"]
        fit = pv["simulation"]["best_fit"][tissue]
        for k in ("adhesion", "active_force", "persistence_time"):
            assert PAPER_TABLE1[tissue][k] == fit[k]
    ecto = pv["experiment"]["ectoderm"]
    assert PAPER_EXPERIMENT["ectoderm"]["radius"] == ecto["cell_radius_um"]["value"]
    assert PAPER_EXPERIMENT["ectoderm"]["radius_error"] == ecto["cell_radius_um"]["error"]
    assert (
        PAPER_TABLE1["ectoderm"]["time_unit_s"]
        == pv["simulation"]["best_fit"]["ectoderm"]["time_unit_s"]
    )
    c = pv["simulation"]["constraints"]
    assert DEFAULT_CONSTRAINTS["phi_tolerance"] == c["packing_fraction_tolerance"]
    assert DEFAULT_CONSTRAINTS["D_min"] == c["jamming_D"]
    assert list(DEFAULT_CONSTRAINTS["tau_star_range"]) == c["tau_star_range"]
    s = pv["simulation"]["sensitivity"]
    assert PAPER_SENSITIVITY["D"] == s["D"]
    assert PAPER_SENSITIVITY["phi"] == s["packing_fraction"]
    assert (
        PAPER_BEST_FIT[0]["persistence_time"] == 0.07
        and PAPER_BEST_FIT[1]["persistence_time"] == 0.08
    )


@pytest.mark.slow
def test_refined_calibration_on_real_runs(tmp_path, droplet_file):
    """Grid, response-surface refinement and verification, all with real simulations."""
    from activetissue.sweep.execute import run_sweep

    from .conftest import write_sweep

    toml = write_sweep(
        tmp_path, droplet_file, duration=11.0, seeds=2,
        axes="model.active_force = [0.2, 0.35, 0.5]\nmodel.adhesion = [0.0, 0.04, 0.08]",
    )  # fmt: skip
    store = run_sweep(toml, tmp_path / "sweep", workers=2, progress=False)
    df = read_store(store)
    node = df[(df["model.active_force"] == 0.35) & (df["model.adhesion"] == 0.04)]
    res = calibrate(
        D=float(node.tau_star.mean()) * 64 / 20, t_c=20, radius=8, phi=float(node.phi.mean()),
        sweep_dir=store, out_dir=tmp_path / "cal", seeds=2, workers=2,
        constraints={"D_min": -1.0}, progress=False,
    )  # fmt: skip
    assert len(res["refine"]["rounds"]) >= 1 and res["verification"]["runs"] == 2
    for k, (lo, hi) in {"active_force": (0.2, 0.5), "adhesion": (0.0, 0.08)}.items():
        assert lo <= res["best"][k] <= hi
    assert (tmp_path / "cal" / "calibration.png").stat().st_size > 10_000


def test_design_points_snap_to_the_persistence_the_engine_runs():
    from activetissue.model.parameters import ModelParameters
    from activetissue.sweep.calibrate import effective_point

    # Deterministic renewal: a window is round(p_t/dt) steps, so 0.035 runs as 0.04.
    assert effective_point({"persistence_time": 0.035, "active_force": 0.7}, 0.01, None) == {
        "persistence_time": 0.04,
        "active_force": 0.7,
    }
    assert effective_point({"persistence_time": 0.031}, 0.01, "deterministic") == {
        "persistence_time": 0.03
    }
    assert effective_point({"persistence_time": 0.035}, 0.01, "poisson") == {
        "persistence_time": 0.035
    }
    for p_t in (0.031, 0.035, 0.04):
        snapped = effective_point({"persistence_time": p_t}, 0.01, None)["persistence_time"]
        steps = ModelParameters(persistence_time=p_t).renewal_steps(0.01)
        assert ModelParameters(persistence_time=snapped).renewal_steps(0.01) == steps


def test_a_second_calibration_in_the_folder_reads_only_its_own_runs(tiny_store, tmp_path):
    # Calibrating again into a folder (--force, another optimum) reuses its run folders:
    # the verification must read the runs at its own point, not the earlier optimum's too.
    from activetissue.sweep.calibrate import _make_evaluator, spec_of_store

    spec = spec_of_store(tiny_store)
    model = {"adhesion": 0.0, "persistence_time": 0.07}

    def verify(sigma: float) -> pd.DataFrame:
        evaluate = _make_evaluator(
            spec, model, tiny_store / "droplets", tmp_path, 2, "serial", None, False
        )
        return evaluate([{"active_force": sigma}], "verify")

    first = verify(0.4)
    second = verify(0.5)
    assert len(first) == len(second) == 2
    assert set(second["model.active_force"]) == {0.5}
    assert len(read_store(tmp_path / "01-verify")) == 4  # the earlier runs are kept


def test_the_options_object_and_the_keywords_are_the_same_calibration(grid_store, tmp_path):
    from activetissue.sweep.calibration_options import CalibrationOptions
    from activetissue.sweep.targets import CalibrationTargets

    # the two sets of keywords calibrate takes do not share a name
    assert not set(CalibrationOptions.field_names()) & set(CalibrationTargets.field_names())
    how = {"sweep_dir": grid_store, "refine": False, "verify": False, "fit": ["active_force"]}
    held = {"fixed": {"persistence_time": 0.08}}
    by_name = calibrate(**_targets_for(TRUE), **how, **held, out_dir=tmp_path / "a", progress=False)
    by_object = calibrate(
        CalibrationTargets(**_targets_for(TRUE)),
        CalibrationOptions(**how, **held),
        out_dir=tmp_path / "b",
        progress=False,
    )
    assert by_object["fit_axes"] == by_name["fit_axes"] == ["active_force"]
    assert by_object["fixed"]["persistence_time"] == 0.08
    a, b = (json.loads((tmp_path / d / "calibration.json").read_text()) for d in "ab")
    paths = ("figure", "json", "preset")
    assert {k: v for k, v in a.items() if k not in paths} == {
        k: v for k, v in b.items() if k not in paths
    }
    with pytest.raises(
        TypeError, match="calibrate\\(\\) got an unexpected keyword argument 'fits'"
    ):
        calibrate(**_targets_for(TRUE), fits=["x"], out_dir=tmp_path / "c")
    with pytest.raises(TypeError, match="options must be CalibrationOptions"):
        calibrate(CalibrationTargets(tissue="ectoderm"), {"refine": False}, out_dir=tmp_path)
    with pytest.raises(UserError, match="max_rounds: 0 out of range"):
        CalibrationOptions.from_overrides({"max_rounds": 0})


def test_the_calibration_options_import_no_numerics():
    import subprocess
    import sys

    code = (
        "import sys, activetissue.sweep.calibration_options as o; o.CalibrationOptions(); "
        "print(sorted(m for m in ('numpy', 'pandas', 'scipy', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_a_prediction_without_a_d_error_still_gives_the_time_unit_its_error():
    # the grid's interpolated D carries no error (NaN): τ's error is D_exp's and R's
    import math

    targets = {"radius": 8.0, "radius_error": 1.0, "D": 0.22, "D_error": 0.05}
    tau = time_unit(2.5e-4, {"D": {"value": 2.5e-4, "error": float("nan")}}, targets)
    rel = math.hypot(0.05 / 0.22, 2 * 1.0 / 8.0)
    assert tau["error"] == pytest.approx(tau["value"] * rel)
