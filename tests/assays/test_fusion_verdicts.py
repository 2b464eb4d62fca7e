"""Fusion's honest verdicts (a τ_f only where the record measures one) and its minutes from
the model's own surface tension."""

from __future__ import annotations

import numpy as np
import pytest

from activetissue.analysis.fusion import fusion_verdict
from activetissue.analysis.shape import fit_aspect_ratio
from activetissue.assays.fusion import run_fusion
from activetissue.model.parameters import ModelParameters
from tests.assays.helpers import _one_thread  # noqa: F401


def _noisy(t: np.ndarray, tau: float, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return 1.2 + 0.8 * np.exp(-t / tau) + rng.normal(0.0, 0.01, len(t))


def test_a_record_of_a_few_decay_times_gives_tau_f():
    t = np.arange(0.0, 1000.0, 5.0)  # 10 τ_f
    y = _noisy(t, 100.0)
    fit = fusion_verdict(fit_aspect_ratio(t, y, t0=0.0, bootstrap=50), t, y)
    assert fit.converged, fit.message
    assert fit.tau == pytest.approx(100.0, abs=3 * fit.tau_error)


def test_a_record_shorter_than_a_few_decay_times_is_not_converged():
    # 150 τ of a 100 τ decay: the fit itself converges, the plateau is an extrapolation
    t = np.arange(0.0, 150.0, 1.0)
    y = _noisy(t, 100.0)
    raw = fit_aspect_ratio(t, y, t0=0.0, bootstrap=50)
    assert raw.converged  # what the fit alone says
    fit = fusion_verdict(raw, t, y)
    assert not fit.converged and "shorter than 3 decay times" in fit.message


def test_the_toy_fusion_of_the_tutorial_is_not_converged(tmp_path):
    # The predictions tutorial's earlier toy: a 100-cell droplet (a cube rounded for 10 τ)
    # fused with itself for 40 τ, measured every 2 τ. Its AR drops in the first 2 τ (the
    # pair settles where it was placed) and is noise after: the fit alone "converges" at
    # τ_f ≈ 3 τ with a plateau of 2.45, which is no fusion.
    from activetissue.assays.droplet.run import prepare_droplet

    # the preset of that tutorial (σ 0.69, p_t 0.04 under unit-variance ξ)
    params = ModelParameters(
        adhesion=0.04, active_force=0.69, persistence_time=0.04, xi_normalization="unit_variance"
    )
    rounding = ModelParameters(
        adhesion=0.04, active_force=1.0, persistence_time=0.1, xi_normalization="unit_variance"
    )
    droplet, _ = prepare_droplet(
        100, seed=1, initial_shape="cube", rounding=rounding, max_rounding_time=10.0
    )
    s = run_fusion(droplet, droplet, tmp_path, parameters=params, seed=1,
                   duration=40.0, measure_every=2.0, bootstrap=20, figures=False,
                   quiet=True)  # fmt: skip
    assert s["fit"]["converged"] is False
    assert s["decay_time"]["value"] is None
    note = s["decay_time"]["note"]
    assert "under 3 sampling intervals" in note or "shorter than 3 decay times" in note
    assert s["rescaled_decay_time"]["value"] is None


def test_fusion_minutes_say_which_tension_they_use(tmp_path, monkeypatch):
    # A measured τ_f of 100 τ rescaled: with the model's γ given, with the one the preset
    # records, with the paper's fixed ratio, or not at all (saying why).
    from types import SimpleNamespace

    from activetissue.analysis.tensiometry import preset_units
    from activetissue.assays.fusion.options import FusionOptions
    from activetissue.assays.fusion.write import rescaled

    t = np.arange(0.0, 1000.0, 5.0)
    fit = fusion_verdict(fit_aspect_ratio(t, _noisy(t, 100.0), t0=0.0, bootstrap=50), t,
                         _noisy(t, 100.0))  # fmt: skip
    assert fit.converged
    record = SimpleNamespace(setup={"outer_radius_a": 5.0, "outer_radius_b": 5.0})
    params = ModelParameters()  # the ectoderm preset: it records no γ
    u = preset_units(params)

    own = rescaled(fit, record, FusionOptions(surface_tension=0.02), params, u)
    assert own["tension_source"] == "the surface_tension option"
    gamma_dyn_per_cm = 0.02 * u.force_dyn / (u.length_um * 1e-4)
    assert own["tension_ratio"] == pytest.approx(0.8 / gamma_dyn_per_cm, rel=1e-9)
    radius_ratio = 160.0 / (5.0 * u.length_um)  # the paper's 160 µm aggregates
    expect = fit.tau * u.time_s / 60 * radius_ratio / own["tension_ratio"]
    assert own["value"] == pytest.approx(expect, rel=1e-9)
    # the units' errors are in it: τ · (K·R) / R²
    assert own["error"] > own["statistical_error"] > 0

    paper = rescaled(fit, record, FusionOptions(tension_ratio=23.0), params, u)
    assert "fixed ratio" in paper["tension_source"]
    assert paper["value"] == pytest.approx(fit.tau * u.time_s / 60 * 2 / 23, rel=1e-9)

    none = rescaled(fit, record, FusionOptions(), params, u)
    assert none["value"] is None and "no surface tension of the model" in none["note"]

    # a preset file that records γ: the default takes it, and says so
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.toml").write_text(
        "[p]\n[p.model]\nactive_force = 0.7\n[p.units]\ntime_unit_s = { value = 4.0 }\n"
        "length_unit_um = { value = 8.0 }\nforce_unit_dyn = { value = 3e-4 }\n"
        '[p.surface_tension]\nvalue = 0.02\nerror = 0.002\nsource = "a slab"\n'
    )
    with_gamma = ModelParameters.from_dict({"preset": "p.toml"})
    recorded = rescaled(fit, record, FusionOptions(), with_gamma, preset_units(with_gamma))
    assert recorded["tension_source"] == "preset p.toml: a slab"
    assert recorded["tension_ratio"] == pytest.approx(0.8 / (0.02 * 3e-4 / 8e-4), rel=1e-9)


def test_a_fusion_run_records_the_tension_it_used(tmp_path):
    from tests.assays.helpers import ball_droplet

    passive = ModelParameters(adhesion=0.04, active_force=0.0, persistence_time=1.0)
    a, b = ball_droplet(100, 1), ball_droplet(100, 2)
    s = run_fusion(a, b, tmp_path, parameters=passive, overlap=2.0, duration=5.0,
                   measure_every=0.5, bootstrap=0, figures=False, quiet=True,
                   surface_tension=0.02)  # fmt: skip
    q = s["rescaled_decay_time"]
    assert q["tension_source"] == "the surface_tension option" and q["gamma_sim"] == 0.02
    assert s["options"]["surface_tension"] == 0.02 and s["options"]["tension_ratio"] is None
