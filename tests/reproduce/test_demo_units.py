"""The demo's physical column carries the preset's unit errors beside the run's own."""

import math

import pytest

from activetissue.presets import load_preset
from activetissue.reproduce.demo import comparison


def test_the_demo_diffusion_constant_and_crossover_carry_the_units_errors():
    # D in µm²/min is D_sim R²/τ: its relative error adds √((2 δR/R)² + (δτ/τ)²) to the
    # run's own (at R 8 ± 1 µm, τ 3.7 ± 1.3 s: 43 %, so 0.41 ± 0.031 becomes ± 0.18);
    # t_c in min is t_c τ: δτ/τ.
    p = load_preset("ectoderm")
    r, dr = p.length_unit_um, p.unit_error("length_unit_um")
    tau, dtau = p.time_unit_s, p.unit_error("time_unit_s")
    assert dr > 0 and dtau > 0
    summary = {
        "D": {"value": 3.9e-4, "error": 0.3e-4, "unit": "R^2/tau"},
        "t_c": {"value": 87.0, "error": 10.0, "unit": "tau"},
    }
    rows = {row["quantity"]: row for row in comparison(summary, "ectoderm")}
    d, t = rows["D"]["physical"], rows["t_c"]["physical"]
    factor = r**2 / (tau / 60)
    assert d["value"] == pytest.approx(3.9e-4 * factor)
    assert d["statistical_error"] == pytest.approx(0.3e-4 * factor)
    units = math.hypot(2 * dr / r, dtau / tau)
    assert d["error"] == pytest.approx(math.hypot(0.3e-4 * factor, 3.9e-4 * factor * units))
    assert t["error"] == pytest.approx(math.hypot(10 * tau / 60, 87 * dtau / 60))
    # a value the run does not resolve keeps its bound and gets no error
    bound = comparison({"D": {"value": None, "upper_bound": 1e-4, "resolved": False}})
    assert "error" not in bound[0]["physical"] and bound[0]["physical"]["upper_bound"] > 0
