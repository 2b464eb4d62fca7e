"""Tensiometer compression: wall forces by hand and by brute force, the protocol, and the
analysis of experimental curves."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest

from activetissue.analysis.tensiometry import hertz_force
from activetissue.assays.compression import (
    CompressionOptions,
    analyze_compression_curve,
    plate_setup,
    recorded_options,
    run_compression,
)
from activetissue.errors import UserError
from activetissue.io.trajectory import read_frame
from activetissue.model.state import Tissue
from activetissue.model.walls import Walls, cell_wall_forces, wall_force_on_cell
from activetissue.simulation import Simulation
from tests.assays.helpers import PARAMS, _one_thread, ball_droplet  # noqa: F401


@pytest.fixture(scope="module")
def droplet300() -> Tissue:
    return ball_droplet(300, 11)


def test_wall_force_law_by_hand():
    # One wall particle in reach (spacing 5 >> reach 1.5): a cell of radius 1 at distance
    # d = 1.45 straight below the site at the origin of a top wall at z = 0.
    for law, hand in (("inverse_cube", (1.5 / 1.45) ** 3 - 1.0), ("harmonic", 1.5 - 1.45)):
        w = Walls(-10.0, 0.0, radius=0.5, spacing=5.0, stiffness=2.0, law=law)
        f = wall_force_on_cell(0.0, 0.0, -1.45, 1.0, 0.0, 0.5, 5.0, 2.0, w.law_code)
        assert f == pytest.approx((0.0, 0.0, -2.0 * hand), abs=1e-12)
        brute = cell_wall_forces(np.array([[0.0, 0.0, -1.45]]), np.array([1.0]), w, 0.0)
        assert brute[0] == pytest.approx([0.0, 0.0, -2.0 * hand], abs=1e-12)
    # Off axis: along the line from the site to the cell, magnitude k[(d/reach)^-3 - 1].
    w = Walls(-10.0, 0.0, spacing=5.0)
    p = np.array([0.3, 0.2, -1.2])
    d = np.linalg.norm(p)
    hand = ((d / 1.5) ** -3 - 1.0) * p / d
    assert wall_force_on_cell(*p, 1.0, 0.0, 0.5, 5.0, 1.0, 0) == pytest.approx(tuple(hand))
    assert cell_wall_forces(p[None], np.array([1.0]), w, 0.0)[0] == pytest.approx(hand)
    # Out of reach: nothing.
    assert wall_force_on_cell(0.0, 0.0, -1.5, 1.0, 0.0, 0.5, 5.0, 1.0, 0) == (0.0, 0.0, 0.0)


def test_engine_wall_forces_equal_and_opposite_to_brute_force():
    # A droplet squeezed between close walls (default lattice, area fraction 1): the engine's
    # per-cell wall forces (with walls minus without) equal the sum over explicit wall sites,
    # and the logged force on each wall is minus their z-sum.
    tissue = ball_droplet(120, 3, relax=2.0)
    z = tissue.positions[:, 2]
    walls = Walls(float(z.min()) - 0.3, float(z.max()) + 0.4)
    with_walls = Simulation(tissue, PARAMS, seed=5, walls=walls)
    without = Simulation(tissue, PARAMS, seed=5)
    f_wall = with_walls.compute_forces() - without.compute_forces()
    top = cell_wall_forces(tissue.positions, tissue.radii, walls, walls.z_top)
    bottom = cell_wall_forces(tissue.positions, tissue.radii, walls, walls.z_bottom)
    assert np.abs(top).sum() > 1.0 and np.abs(bottom).sum() > 1.0  # both walls in contact
    np.testing.assert_allclose(f_wall, top + bottom, atol=1e-10)
    log = with_walls.advance(1)
    assert log[0, 0] == walls.z_top
    assert log[0, 1] == pytest.approx(-top[:, 2].sum(), rel=1e-10)
    assert log[0, 2] == pytest.approx(-bottom[:, 2].sum(), rel=1e-10)
    assert log[0, 1] > 0 > log[0, 2]


@pytest.mark.parametrize("closing", ["top", "both"])
def test_wall_stops_at_target(tmp_path, droplet300, closing):
    # The droplet comes from a GSD file, as from `activetissue droplet`.
    from activetissue.io.trajectory import TrajectoryWriter, make_frame

    droplet = tmp_path / "droplet.gsd"
    with TrajectoryWriter(droplet) as w:
        w.append(make_frame(droplet300.positions, droplet300.radii, step=0, time=0.0))
    s = run_compression(droplet, tmp_path, parameters=PARAMS, hold_time=3.0, bootstrap=0,
                        output_every=1.0, closing=closing, quiet=True)  # fmt: skip
    assert s["droplet"]["source"] == str(droplet) and s["droplet"]["cells"] == 300
    r = s["droplet"]["roundness"]
    assert r["ratio"] == pytest.approx(r["asphericity"] / r["ball"]) and r["gyration_ratio"] >= 1
    setup = s["setup"]
    assert setup["closing"] == closing and s["options"]["closing"] == closing
    # Strain: the gap between the wall surfaces ends at (2 - strain) r_z.
    gap = setup["z_top_target"] - setup["z_bottom_target"] - 2 * 0.5
    assert gap == pytest.approx(1.9 * setup["initial_z_radius"])
    table = pd.read_csv(tmp_path / "force.csv")
    z, zb = table["top_wall_z"].to_numpy(), table["bottom_wall_z"].to_numpy()
    assert z[0] == pytest.approx(setup["z_top_initial"]) and zb[0] == pytest.approx(
        setup["z_bottom"]
    )
    assert np.all(np.diff(z) <= 1e-12) and np.all(np.diff(zb) >= -1e-12)
    speed = 1.0 if closing == "top" else 0.5  # R/τ: the gap closes at 1 R/τ either way
    travel = setup["z_top_initial"] - setup["z_top_target"]
    n_top = math.ceil(travel / (speed * 0.01) - 1e-9)  # dt = 0.01
    assert np.allclose(z[n_top:], setup["z_top_target"], rtol=0, atol=1e-9)
    assert z[n_top - 1] > setup["z_top_target"] + 1e-9
    rise = setup["z_bottom_target"] - setup["z_bottom"]
    if closing == "top":
        assert rise == 0.0 and np.allclose(zb, setup["z_bottom"], rtol=0, atol=1e-9)
        n_bottom = 0
    else:  # the bottom wall rises as far below the middle as the top one falls above it
        middle = 0.5 * (setup["surface_top"] + setup["surface_bottom"])
        assert setup["z_top_target"] - middle == pytest.approx(middle - setup["z_bottom_target"])
        n_bottom = math.ceil(rise / (speed * 0.01) - 1e-9)
        assert np.allclose(zb[n_bottom:], setup["z_bottom_target"], rtol=0, atol=1e-9)
        assert zb[n_bottom - 1] < setup["z_bottom_target"] - 1e-9
    n_approach = max(n_top, n_bottom)
    assert setup["stop_time"] == pytest.approx(n_approach * 0.01)
    assert table["time"].iloc[-1] == pytest.approx((n_approach + 300) * 0.01)
    # Neither wall touches the droplet at the start; walls are in the trajectory.
    assert table["force_top"].iloc[0] == 0.0 and table["force_bottom"].iloc[0] == 0.0
    pos, _, params = read_frame(tmp_path / "trajectory.gsd", 0)
    assert len(pos) == 300 and params["seed"] == 1
    import gsd.hoomd

    with gsd.hoomd.open(str(tmp_path / "trajectory.gsd")) as traj:
        f = traj[-1]
        assert f.particles.types == ["cell", "wall"]
        wz = f.particles.position[f.particles.typeid == 1, 2].astype(float)
        levels = np.unique(np.round(wz, 3))
        want = [setup["z_bottom_target"], setup["z_top_target"]]
        assert levels == pytest.approx(want, abs=1e-3)


@pytest.mark.parametrize("closing", ["top", "both"])
def test_walls_move_the_droplet_by_their_net_force(tmp_path, droplet300, closing):
    # Conservation law: cell-cell forces, active pulls included, are pairwise, so with unit
    # friction N dz_cm/dt is the walls' net force on the cells. Closing the top wall alone
    # pushes the droplet down through the background; closing both leaves it in place.
    s = run_compression(droplet300, tmp_path, parameters=PARAMS, hold_time=20.0, bootstrap=0,
                        output_every=1.0, closing=closing, seed=3, quiet=True)  # fmt: skip
    table = pd.read_csv(tmp_path / "force.csv")
    net = table["force_top"].to_numpy() + table["force_bottom"].to_numpy()  # on the walls
    import gsd.hoomd

    with gsd.hoomd.open(str(tmp_path / "trajectory.gsd")) as traj:
        z = [f.particles.position[f.particles.typeid == 0, 2].astype(float) for f in traj]
        steps = [int(f.configuration.step) for f in traj]
    drift = z[-1].mean() - z[0].mean()
    assert steps[-1] == len(net)
    assert drift == pytest.approx(-0.01 * net.sum() / 300, abs=2e-4)
    # Seeds 3-5: top only, drifts of -0.15 to -0.17 R with a net force 0.90-0.97 of the top
    # wall's on the plateau; both walls, drifts of -0.010 to 0.014 R.
    if closing == "top":
        plateau = table["time"] >= s["setup"]["stop_time"] + 5.0
        assert drift < -0.07 and net[plateau].mean() > 0.5 * table["force_top"][plateau].mean()
    else:
        assert abs(drift) < 0.05


def test_small_compression_relaxes_to_positive_plateau(tmp_path, droplet300):
    s = run_compression(droplet300, tmp_path, parameters=PARAMS, hold_time=30.0, bootstrap=50,
                        output_every=2.0, seed=2, quiet=True, time_unit_s=4.0,
                        length_unit_um=8.0, force_unit_dyn=3e-4)  # fmt: skip
    table = pd.read_csv(tmp_path / "force.csv")
    f, t = table["force_top"].to_numpy(), table["time"].to_numpy()
    assert np.all(f >= 0.0) and np.all(table["force_bottom"] <= 0.0)
    t_stop = s["setup"]["stop_time"]
    early = f[(t >= t_stop) & (t < t_stop + 0.5)].mean()
    late = f[t > t_stop + 20.0].mean()
    assert early > 3 * late > 0.0  # relaxes, towards a positive plateau
    # Summary: seed, parameters, every measurement as {value, error, unit} + physical units.
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["seed"] == 2 and on_disk["parameters"] == PARAMS.to_dict()
    for key in ("relaxation_time", "F_eq", "R1", "R2", "R3", "surface_tension"):
        q = on_disk[key]
        assert {"value", "error", "unit", "physical"} <= set(q)
    if s["fit"]["converged"]:
        tau = s["relaxation_time"]
        assert tau["physical"]["value"] == pytest.approx(tau["value"] * 4 / 60)
        assert tau["physical"]["unit"] == "min"
        assert s["F_eq"]["value"] > 0
        assert s["F_eq"]["physical"]["value"] == pytest.approx(s["F_eq"]["value"] * 3e-4)
    else:
        assert s["fit"]["message"] and s["relaxation_time"]["value"] is None
    if s["R1"]["value"] is not None:
        assert s["R1"]["physical"]["value"] == pytest.approx(s["R1"]["value"] * 8.0)
    else:  # a 30 τ hold may leave the profile unfitted: then γ says why, it is not invented
        assert s["surface_tension"]["value"] is None and s["surface_tension"]["note"]
    assert s["R3"]["physical"]["value"] == pytest.approx(s["R3"]["value"] * 8.0)
    # The contact form with the squeeze's cap for R3: the same law, another disc.
    cap = s["surface_tension_cap"]
    assert "sqrt(d (2 R1 - d))" in cap["law"]
    if cap["value"] is not None:
        from activetissue.analysis.tensiometry import cap_radius, surface_tension_contact

        r1, r2 = s["R1"]["value"], s["R2"]["value"]
        r3 = cap_radius(r1, 0.5 * s["setup"]["compression"])
        assert s["R3_cap"]["value"] == pytest.approx(r3)
        assert cap["value"] == pytest.approx(
            surface_tension_contact(s["F_eq"]["value"], r1, r2, r3)
        )
    else:
        assert cap["note"].startswith("not computed")
    assert s["geometry"]["contacts_top_mean"] > 0
    assert (tmp_path / "force.png").stat().st_size > 10_000


def test_keyword_call_is_the_options_call(tmp_path, droplet300):
    # The old call form, the options object, and an object with overrides on top: one run.
    kw = {"hold_time": 2.0, "output_every": 1.0, "bootstrap": 0, "strain": 0.15}
    run = {"parameters": PARAMS, "seed": 3, "quiet": True}
    opts = CompressionOptions(**kw, record_every=3)
    a = run_compression(droplet300, tmp_path / "kw", **run, **kw, record_every=3)
    b = run_compression(droplet300, tmp_path / "opts", opts, **run)
    c = run_compression(droplet300, tmp_path / "mix", CompressionOptions(**kw), **run,
                        record_every=3)  # fmt: skip
    for name in ("force.csv", "summary.json", "trajectory.gsd"):
        made = (tmp_path / "kw" / name).read_bytes()
        assert made == (tmp_path / "opts" / name).read_bytes(), name
        assert made == (tmp_path / "mix" / name).read_bytes(), name
    assert len(pd.read_csv(tmp_path / "kw" / "force.csv")) < a["setup"]["steps"] / 2
    assert a["options"] == b["options"] == c["options"]
    # The summary records every option by its name; the object reads back from it.
    assert list(a["options"]) == [*CompressionOptions.field_names(), "quiet"]  # as before
    spacing = a["options"]["wall_spacing"]  # resolved: area fraction 1
    assert spacing == pytest.approx(0.5 * math.sqrt(2 * math.pi / 3**0.5))
    assert recorded_options(a) == dataclasses.replace(opts, wall_spacing=spacing)


def test_bad_input_is_a_user_error(tmp_path, droplet300):
    with pytest.raises(UserError, match="strain"):
        run_compression(droplet300, tmp_path / "new", parameters=PARAMS, strain=1.5)
    assert not (tmp_path / "new").exists()  # checked before the folder is made
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'hold_tme'"):
        run_compression(droplet300, tmp_path, parameters=PARAMS, hold_tme=3.0)
    with pytest.raises(UserError, match="wall_law"):
        run_compression(droplet300, tmp_path, parameters=PARAMS, wall_law="soft")
    with pytest.raises(UserError, match="record_every"):
        run_compression(droplet300, tmp_path, parameters=PARAMS, record_every=0)
    with pytest.raises(UserError, match="closing: 'bottom' is not one of both, top"):
        run_compression(droplet300, tmp_path, parameters=PARAMS, closing="bottom")
    with pytest.raises(UserError, match="no such GSD"):
        run_compression(tmp_path / "missing.gsd", tmp_path, parameters=PARAMS)


def test_plate_setup_ignores_a_protruding_cell(droplet300):
    pos = droplet300.positions - droplet300.positions.mean(axis=0)
    base = plate_setup(Tissue(pos, droplet300.radii), strain=0.1, wall_radius=0.5,
                       initial_gap=0.5, bottom_gap=0.05)  # fmt: skip
    poke = pos.copy()
    k = int(np.argmax(pos[:, 2] + droplet300.radii))
    poke[k, 2] += 2.0  # one cell sticking out by 2 R
    out = plate_setup(Tissue(poke, droplet300.radii), strain=0.1, wall_radius=0.5,
                      initial_gap=0.5, bottom_gap=0.05)  # fmt: skip
    # The robust z-radius moves by at most 1/8 (one sector of 8) of half the protrusion;
    # the top wall still starts clear of the protruding cell.
    assert abs(out["initial_z_radius"] - base["initial_z_radius"]) <= 2.0 / 8 / 2 + 1e-9
    assert out["z_top_initial"] == pytest.approx(base["z_top_initial"] + 2.0, abs=1e-9)


def _synthetic_curve(path, *, invert=False, noise=2e-4, seed=0):
    """A TST record: Hertz loading at 2 um/s for 10 s, then relaxation (tau 270 s)."""
    rng = np.random.default_rng(seed)
    R, E = 150e-4, 440.0  # cm, dyn/cm^2 (44 Pa)
    e_star = E / (1 - 0.25)
    t_load = np.arange(0.0, 10.0, 0.1)
    d = 2e-4 * t_load  # cm
    f_load = hertz_force(d, e_star, R, geometry="two_plates")
    f_peak = float(f_load[-1])
    t_hold = np.arange(10.0, 1800.0, 1.0)
    f_eq = 0.3 * f_peak
    f_hold = f_eq + (f_peak - f_eq) * np.exp(-(t_hold - 10.0) / 270.0)
    t = np.concatenate([t_load, t_hold])
    f = np.concatenate([f_load, f_hold]) + rng.normal(0, noise * f_peak, t.size)
    sign = -1.0 if invert else 1.0
    pd.DataFrame({"Time (s)": t, "Force (uN)": sign * f * 10.0}).to_csv(path, index=False)
    return {"F_eq": f_eq, "tau": 270.0, "E_Pa": 44.0, "t_stop": t_load[-1]}


def test_analyze_experimental_curve(tmp_path):
    csv = tmp_path / "tst.csv"
    truth = _synthetic_curve(csv, invert=True)
    s = analyze_compression_curve(csv, tmp_path / "out", R1="150um", R2="120um",
                                  force_unit="uN", plate_speed=2.0, bootstrap=50)  # fmt: skip
    assert s["force_inverted"] is True
    assert s["fit"]["converged"]
    tau = s["relaxation_time"]
    assert abs(tau["value"] - truth["tau"]) < 4 * tau["error"]
    assert tau["minutes"] == pytest.approx(tau["value"] / 60)
    F = s["F_eq"]
    assert abs(F["value"] - truth["F_eq"]) < 4 * F["error"]
    # Modified Laplace law by hand with the fitted F_eq: R1 = 150 um, R2 = 120 um.
    hand = F["value"] / (math.pi * 0.015**2 * (1 / 0.012 - 1 / 0.015))
    assert s["surface_tension"]["value"] == pytest.approx(hand, rel=1e-9)
    assert s["surface_tension"]["unit"] == "dyn/cm"
    assert s["young_modulus"]["value"] == pytest.approx(truth["E_Pa"], rel=0.05)
    assert "two plates" in s["young_modulus"]["convention"]
    assert (tmp_path / "out" / "force.png").exists()
    # Without radii or displacement, the summary says what is missing.
    s2 = analyze_compression_curve(csv, tmp_path / "out2", force_unit="uN", bootstrap=0)
    assert s2["surface_tension"]["value"] is None and s2["surface_tension"]["note"]
    assert s2["young_modulus"]["value"] is None and "plate_speed" in s2["young_modulus"]["note"]


def test_analyze_curve_bad_input(tmp_path):
    with pytest.raises(UserError, match="no such CSV"):
        analyze_compression_curve(tmp_path / "none.csv", tmp_path)
    bad = tmp_path / "bad.csv"
    bad.write_text("time,force\na,b\nc,d\n")
    with pytest.raises(UserError, match="numeric"):
        analyze_compression_curve(bad, tmp_path)
    csv = tmp_path / "tst.csv"
    _synthetic_curve(csv)
    with pytest.raises(UserError, match="force_column"):
        analyze_compression_curve(csv, tmp_path, force_column="nope")
    with pytest.raises(UserError, match="force_unit"):
        analyze_compression_curve(csv, tmp_path, force_unit="kg")


@pytest.mark.slow
def test_paper_size_compression(tmp_path):
    # The paper's protocol at full size: a prepared 1,000-cell droplet, 10 % strain at
    # 1 R/τ, 500 τ hold (~1e3 s on 2 cores). Paper: τ_r = 98 ± 14 τ, F = 1.45,
    # R1 = 8.9, R2 = 10.1, R3 = 5.3, γ ≈ 0.034 dyn/cm. Checks the physics that must hold
    # whatever the model reading gives, and prints the measurements for the record.
    from activetissue.assays.droplet.run import prepare_droplet

    tissue, _ = prepare_droplet(1000, seed=1)
    s = run_compression(tissue, tmp_path, parameters=PARAMS, quiet=True)
    table = pd.read_csv(tmp_path / "force.csv")
    f, t = table["force_top"].to_numpy(), table["time"].to_numpy()
    assert np.all(f >= 0.0)
    t_stop = s["setup"]["stop_time"]
    assert f[t > t_stop + 250].mean() > 0.0
    assert f[(t >= t_stop) & (t < t_stop + 1)].mean() > f[t > t_stop + 250].mean()
    keys = ("relaxation_time", "F_eq", "R1", "R2", "R3", "surface_tension")
    print(json.dumps({k: s[k] for k in keys}, indent=1))


def test_reanalysis_of_a_run_matches_and_adds_the_new_measurements(tmp_path, droplet300):
    from activetissue.analysis.compression import combine_seeds
    from activetissue.assays.compression import analyze_compression_run

    s = run_compression(droplet300, tmp_path, parameters=PARAMS, hold_time=30.0, bootstrap=0,
                        output_every=2.0, seed=2, quiet=True)  # fmt: skip
    for key in ("relaxation", "plateau", "preferred_model", "relaxation_time_fast",
                "relaxation_time_slow", "surface_tension_R3", "young_modulus"):  # fmt: skip
        assert key in s
    assert s["relaxation"]["comparison"]["preferred"] in ("single", "double", "none")
    assert "criterion" in s["plateau"] and isinstance(s["plateau"]["reached"], bool)
    assert s["young_modulus"]["unit"] == "K/R" and s["young_modulus"]["physical"]["unit"] == "Pa"
    r = analyze_compression_run(tmp_path, bootstrap=0)
    assert not any(key.startswith("_") for key in r)  # no private keys
    # the geometry rebuilt from the trajectory is the one sampled during the run
    for key in ("R1", "R2", "R3"):
        assert r[key]["value"] == pytest.approx(s[key]["value"], rel=1e-6, nan_ok=True)
    # force.csv keeps 12 significant digits
    assert r["F_eq"]["value"] == pytest.approx(s["F_eq"]["value"], rel=1e-6)
    assert r["seed"] == 2 and r["cells"] == 300
    both = combine_seeds([r, r])
    assert both["runs"] == 2 and both["R3"]["n"] == 2 and both["R3"]["error"] == 0.0
    assert both["R3"]["physical"]["unit"] == "um"
    assert r["closing"] == "both" and r["hold_time"] == 30.0 and r["strain"] == 0.1
    # A record an older version wrote: `quiet` among the options, no `closing` (then the
    # paper's top-only closing), the hold and fit delay as given: read back as the object.
    path = tmp_path / "summary.json"
    old = json.loads(path.read_text())
    old["options"] = {k: v for k, v in old["options"].items() if k != "closing"}
    old["options"].update(quiet=True, hold_time=30, fit_delay=1)
    path.write_text(json.dumps(old))
    assert recorded_options(old).closing == "top" and recorded_options(old).fit_delay == 1.0
    again = analyze_compression_run(tmp_path, bootstrap=0, geometry=False)
    assert again["closing"] == "top" and again["hold_time"] == 30.0
    assert again["fit"]["t0"] == pytest.approx(s["setup"]["stop_time"] + 1.0, abs=0.02)


def test_r1_r2_fitted_says_why_not():
    from activetissue.analysis.compression import r1_r2_fitted

    ok, why = r1_r2_fitted({"R1": 9.0, "R2": 8.0, "circle_points": 12, "errors": {"R2": 0.5}})
    assert ok and why == ""
    ok, why = r1_r2_fitted({"R1": 9.0, "R2": 80.0, "circle_points": 12, "errors": {}})
    assert not ok and "nearly flat" in why and "80" in why
    ok, why = r1_r2_fitted({"R1": 9.0, "R2": 8.0, "circle_points": 3, "errors": {}})
    assert not ok and "3 profile bins" in why
    ok, why = r1_r2_fitted({"R1": 9.0, "R2": 8.0, "circle_points": 9, "errors": {"R2": 6.0}})
    assert not ok and "not determined" in why
