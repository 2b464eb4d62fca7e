"""Sensitivity analysis: central differences against known answers, and a tiny real run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from activetissue.errors import UserError
from activetissue.sweep.sensitivity import design_points, sensitivity
from activetissue.sweep.store import row_table

from .conftest import synthetic_rows, write_sweep

AT = {"adhesion": 0.04, "active_force": 0.88, "persistence_time": 0.07}
POWERS = {"D": {"adhesion": 0.95, "active_force": 6.6, "persistence_time": 2.07},
          "phi": {"adhesion": 0.04, "active_force": 0.36, "persistence_time": -0.17}}  # fmt: skip


def power_law(noise: float = 0.0, seed: int = 0):
    """An evaluator whose observables are power laws of the parameters (the paper's exponents)."""
    rng = np.random.default_rng(seed)

    def evaluate(spec, out):
        points = spec.point_values()

        def observe(m, k):
            out = {}
            for o, powers in POWERS.items():
                v = np.prod([(m[x] / AT[x]) ** a for x, a in powers.items()])
                out[o] = float(v * (1 + noise * rng.standard_normal()))
            out["D"] *= 2.1e-4
            return out

        rows = synthetic_rows(points, observe, seeds=spec.seeds)
        return row_table(rows).to_pandas()

    return evaluate


def test_design_points():
    pts = design_points(AT, ["active_force", "adhesion"], 0.1)
    assert [p["role"] for p in pts] == [
        "center",
        "active_force+",
        "active_force-",
        "adhesion+",
        "adhesion-",
    ]
    assert pts[1]["active_force"] == pytest.approx(0.968) and pts[2][
        "active_force"
    ] == pytest.approx(0.792)
    assert pts[3]["adhesion"] == pytest.approx(0.044) and pts[3]["active_force"] == 0.88
    with pytest.raises(UserError, match="step"):
        design_points(AT, ["adhesion"], 1.5)


def test_design_points_run_persistence_times_as_the_engine_does():
    # 0.07 ± 10 % is 0.077 and 0.063: at dt 0.01 τ the engine runs 8 and 6 steps.
    pts = design_points(AT, ["persistence_time"], 0.1, dt=0.01)
    assert [p["persistence_time"] for p in pts] == [0.07, 0.08, 0.06]
    pts = design_points({**AT, "persistence_time": 0.047}, ["active_force"], 0.1, dt=0.01)
    assert {p["persistence_time"] for p in pts} == {0.05}  # the centre as it runs
    with pytest.raises(UserError, match="less than one time step"):
        design_points({**AT, "persistence_time": 0.04}, ["persistence_time"], 0.1, dt=0.02)


def test_central_differences_known_answer(tmp_path):
    res = sensitivity(AT, seeds=2, step=0.1, out_dir=tmp_path, evaluate=power_law(), progress=False)
    for o, powers in POWERS.items():
        for x, a in powers.items():
            s = res["sensitivity"][o][x]
            # Linear central difference of x^a, exactly, over the step run (p_t: 0.06-0.08).
            hi, lo = (8 / 7, 6 / 7) if x == "persistence_time" else (1.1, 0.9)
            assert s["value"] == pytest.approx((hi**a - lo**a) / (hi - lo), rel=1e-9)
            assert s["log_estimate"] == pytest.approx(a, rel=1e-9)
            assert s["error"] == pytest.approx(0.0, abs=1e-12)  # no seed scatter
    assert res["center"]["D"]["value"] == pytest.approx(2.1e-4)
    saved = json.loads((tmp_path / "sensitivity.json").read_text())
    assert saved["paper"]["D"]["active_force"] == 6.6
    text = (tmp_path / "sensitivity.txt").read_text()
    assert "6.6" in text and "sigma" in text


# p_t(1 ± 0.1) = 0.077 and 0.063 are not whole numbers of steps of 0.01 τ: the power-law
# evaluator answers at the values asked, the engine would run 0.08 and 0.06.
@pytest.mark.rounds_persistence
def test_error_bars_from_seed_scatter():
    res = sensitivity(AT, seeds=8, evaluate=power_law(noise=0.05, seed=3), progress=False)
    s = res["sensitivity"]["D"]["active_force"]
    assert 0.1 < s["error"] < 2.0  # ≈ √2 · 0.05/√8 / 0.2 · 1 ≈ 0.13 and more from the centre
    assert abs(s["value"] - (1.1**6.6 - 0.9**6.6) / 0.2) < 4 * s["error"]
    with pytest.raises(UserError, match=r"at\.viscosity"):
        sensitivity({"viscosity": 1.0}, evaluate=power_law(), progress=False)


def test_tiny_real_run(tmp_path, droplet_file):
    toml = write_sweep(tmp_path, droplet_file, duration=3.0)
    res = sensitivity(
        {"adhesion": 0.04, "active_force": 0.3, "persistence_time": 0.1},
        seeds=2, parameters=["active_force"], sweep_toml=toml, out_dir=tmp_path / "sens",
        scheduler="serial", progress=False,
    )  # fmt: skip
    assert len(res["points"]) == 3 and all(p["runs"] == 2 for p in res["points"])
    assert res["run"]["steps"] == 300 and res["model_reading"]["active_scope"] == "per_cell"
    assert set(res["sensitivity"]) == {"D", "phi"}
    phi = res["sensitivity"]["phi"]["active_force"]
    assert phi["value"] is not None and np.isfinite(phi["value"])
    assert (tmp_path / "sens" / "sensitivity.json").is_file()


def test_common_droplet_scatter_cancels_in_paired_differences():
    """Scatter shared by replicate k of every point (its droplet) drops out of the error."""

    def evaluate(spec, out):
        def observe(m, k):
            shift = 0.2 * (k - 1.5)  # the same for every point: replicate k's droplet
            return {"D": 2.1e-4 * (m["active_force"] / 0.88) ** 6.6 * (1 + shift),
                    "phi": 1.0 + 0.36 * (m["active_force"] - 0.88) / 0.88 + shift}  # fmt: skip

        return row_table(synthetic_rows(spec.point_values(), observe, seeds=spec.seeds)).to_pandas()

    res = sensitivity(AT, seeds=4, parameters=["active_force"], evaluate=evaluate, progress=False)
    phi = res["sensitivity"]["phi"]["active_force"]
    assert phi["errors_from"] == "paired differences"
    assert phi["value"] == pytest.approx(0.36, rel=1e-9)
    # Only the centre's scatter remains (δO₀/O₀ ≈ 0.26/√4 / 1), not the ±0.2 droplet shifts.
    assert phi["error"] == pytest.approx(0.36 * res["center"]["phi"]["error"], rel=1e-6)


def test_its_files_are_written_atomically(tmp_path, monkeypatch):
    from tests.io.test_jsonio import record_atomic_writes

    written = record_atomic_writes(monkeypatch)
    sensitivity(AT, seeds=1, step=0.1, out_dir=tmp_path, evaluate=power_law(), progress=False)
    assert {"sensitivity.json", "sensitivity.txt"} <= set(written)


def test_the_options_object_and_the_keywords_are_the_same_design(tmp_path):
    from activetissue.sweep.sensitivity_options import SensitivityOptions

    given = {"seeds": 3, "step": 0.2, "parameters": ["active_force"], "droplets": 2}
    by_name = sensitivity(AT, out_dir=tmp_path / "a", evaluate=power_law(), progress=False, **given)
    options = SensitivityOptions(**given)
    by_object = sensitivity(
        AT, options, out_dir=tmp_path / "b", evaluate=power_law(), progress=False
    )
    assert by_name == by_object
    a, b = ((tmp_path / d / "sensitivity.json").read_text() for d in "ab")
    assert a == b
    # the record keeps its keys: the design as lists and numbers
    saved = json.loads(a)
    assert (saved["parameters"], saved["observables"]) == (["active_force"], ["D", "phi"])
    assert (saved["step"], saved["seeds"]) == (0.2, 3)
    with pytest.raises(TypeError, match="sensitivity\\(\\) got an unexpected keyword"):
        sensitivity(AT, sedes=2, evaluate=power_law(), progress=False)
    with pytest.raises(UserError, match=r"step: 1.5 out of range \(a relative step in \(0, 1\)\)"):
        sensitivity(AT, step=1.5, evaluate=power_law(), progress=False)
    with pytest.raises(UserError, match="seeds: 0 out of range"):
        SensitivityOptions.from_overrides(["seeds=0"])


def test_the_sensitivity_options_import_no_numerics():
    import subprocess
    import sys

    code = (
        "import sys, activetissue.sweep.sensitivity_options as o; o.SensitivityOptions(); "
        "print(sorted(m for m in ('numpy', 'pandas', 'scipy', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
