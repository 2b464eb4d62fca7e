"""Droplet preparation: minimisation and rounding."""

import dataclasses

import numpy as np
import pytest

from activetissue.assays.droplet.measure import hull_shape, roundness
from activetissue.assays.droplet.run import prepare_droplet
from activetissue.assays.droplet.setup import minimize_fire, random_cube
from activetissue.model.parameters import ModelParameters, sample_radii
from activetissue.simulation import Simulation


def test_random_cube_has_packing_fraction_one():
    tissue, box = random_cube(300, seed=1)
    assert box**3 == np.sum(tissue.volumes).round(9) or np.isclose(box**3, tissue.volumes.sum())
    assert tissue.positions.min() >= 0 and tissue.positions.max() <= box


def test_radii_triangular_readings():
    rng = np.random.default_rng(0)
    full = sample_radii(100_000, rng, 0.1, "full")
    half = sample_radii(100_000, rng, 0.1, "half")
    assert 0.95 <= full.min() and full.max() <= 1.05
    assert 0.9 <= half.min() and half.max() <= 1.1 and half.min() < 0.93
    # symmetric triangular on [1-h, 1+h]: mean 1, variance h²/6
    assert abs(full.mean() - 1) < 1e-3 and np.isclose(full.var(), 0.05**2 / 6, rtol=0.03)


def test_fire_lowers_energy_and_leaves_small_overlaps():
    tissue, box = random_cube(200, seed=2)
    params = ModelParameters(
        adhesion=0.0, active_force=0.0, persistence_time=1.0, boundary="periodic", box_length=box
    )
    sim = Simulation(tissue, params)
    result = minimize_fire(sim)
    assert result.converged and result.max_force < 1e-6
    assert result.energy_final < 0.3 * result.energy_initial
    i, j = sim.contacts()
    d = sim.positions[j] - sim.positions[i]
    d -= box * np.rint(d / box)
    overlap = sim.radii[i] + sim.radii[j] - np.linalg.norm(d, axis=1)
    # soft spheres at φ = 1: typical overlaps are a fraction of a radius (~15 %)
    assert 0.05 < overlap.mean() < 0.3
    assert overlap.max() < 0.8


def test_rounding_lowers_asphericity_and_centres_droplet():
    tissue, report = prepare_droplet(300, seed=4, initial_shape="cube", max_rounding_time=20.0)
    assert report.minimisation["converged"]
    assert report.asphericity_final < report.asphericity_initial
    np.testing.assert_allclose(tissue.positions.mean(axis=0), 0.0, atol=1e-9)
    _, sphericity = hull_shape(tissue.positions)
    assert 1.0 - sphericity == pytest.approx(report.asphericity_final, abs=1e-9)


def test_hull_shape_of_cube_and_sphere():
    rng = np.random.default_rng(0)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    cube = np.vstack([corners, rng.uniform(-1, 1, size=(500, 3))])
    v, s = hull_shape(cube)
    assert np.isclose(v, 8.0) and np.isclose(s, (np.pi / 6) ** (1 / 3))  # cube: 0.806
    ball = rng.normal(size=(20_000, 3))
    ball /= np.linalg.norm(ball, axis=1)[:, None]
    assert np.isclose(hull_shape(ball)[1], 1.0, atol=0.01)


def test_a_stuck_cube_is_stationary_but_not_rounded():
    # Without active forces only the adhesion of the surface cells acts: the cube stays a cube.
    frozen = ModelParameters(adhesion=0.04, active_force=0.0, persistence_time=0.1)
    _, report = prepare_droplet(
        150, seed=1, initial_shape="cube", rounding=frozen, min_rounding_time=5.0
    )
    assert report.stationary and not report.rounded
    assert report.asphericity_final > report.asphericity_ball + 0.03


def test_ball_asphericity_falls_with_the_number_of_points():
    from activetissue.assays.droplet.measure import ball_asphericity

    small, large = ball_asphericity(100), ball_asphericity(2000)
    assert 0 < large < small < 1 - (np.pi / 6) ** (1 / 3)  # rounder than a cube


def test_roundness_of_a_ball_and_of_a_rod():
    from activetissue.assays.droplet.measure import roundness

    rng = np.random.default_rng(0)
    pts = rng.normal(size=(500, 3))
    pts *= (rng.uniform(size=500) ** (1 / 3) / np.linalg.norm(pts, axis=1))[:, None]
    ball = roundness(8.0 * pts)
    assert ball["round"] and ball["gyration_ratio"] < 1.2
    rod = roundness(8.0 * pts * [2.0, 1.0, 0.7])
    assert not rod["round"] and rod["gyration_ratio"] > 2.5


def test_a_carved_ball_is_round_where_a_cube_is_not():
    # With no activity nothing rounds the droplet: only the preparation decides its shape.
    frozen = ModelParameters(adhesion=0.04, active_force=0.0, persistence_time=0.1)
    kw = {"rounding": frozen, "min_rounding_time": 5.0, "max_rounding_time": 60.0}
    ball, rb = prepare_droplet(400, seed=3, initial_shape="ball", **kw)
    cube, rc = prepare_droplet(400, seed=3, initial_shape="cube", **kw)
    assert ball.n_cells == cube.n_cells == 400 and rb.initial_shape == "ball"
    assert roundness(ball.positions)["round"] and rb.rounded
    assert not roundness(cube.positions)["round"] and not rc.rounded
    # One compact piece, packed as densely as the cube: the same hull volume.
    assert hull_shape(ball.positions)[0] == pytest.approx(hull_shape(cube.positions)[0], rel=0.1)
    with pytest.raises(ValueError, match="initial_shape"):
        prepare_droplet(10, initial_shape="sphere")


def test_the_default_droplet_is_a_ball_settled_at_the_preset():
    # Every assay starts round unless the paper's cube is asked for: a ball carved from a
    # packing, its surface settled under the default preset (not the cube's rounding σ 1).
    tissue, report = prepare_droplet(150, seed=2, max_rounding_time=10.0)
    assert report.initial_shape == "ball"
    assert roundness(tissue.positions)["round"]
    assert report.rounding == ModelParameters().to_dict()
    _, cube = prepare_droplet(150, seed=2, initial_shape="cube", max_rounding_time=10.0)
    assert cube.initial_shape == "cube" and cube.rounding["active_force"] == 1.0


def test_the_droplet_command_makes_a_ball_unless_told(tmp_path):
    from activetissue.cli import main
    from activetissue.io.trajectory import read_frame

    argv = ["droplet", "--cells", "80", "--max-rounding-time", "5", "--quiet", "--out"]
    assert main([*argv, str(tmp_path / "ball")]) == 0
    assert read_frame(tmp_path / "ball" / "droplet.gsd")[2]["initial_shape"] == "ball"
    assert main([*argv, str(tmp_path / "cube"), "--shape", "cube"]) == 0
    assert read_frame(tmp_path / "cube" / "droplet.gsd")[2]["initial_shape"] == "cube"


def test_the_options_object_and_the_keywords_are_the_same_preparation():
    from activetissue.assays.droplet.options import DropletOptions

    given = {"initial_shape": "cube", "min_rounding_time": 1.0, "max_rounding_time": 2}
    by_name, report = prepare_droplet(80, 5, **given)
    by_object, again = prepare_droplet(80, 5, DropletOptions(**given))
    np.testing.assert_array_equal(by_name.positions, by_object.positions)
    assert report.to_dict() == again.to_dict() and report.initial_shape == "cube"
    # keywords replace the fields of the object they come with
    on_top, _ = prepare_droplet(80, 5, DropletOptions(initial_shape="ball"), **given)
    np.testing.assert_array_equal(on_top.positions, by_name.positions)
    with pytest.raises(TypeError, match="prepare_droplet\\(\\) got an unexpected keyword"):
        prepare_droplet(40, 5, max_round_time=2.0)
    with pytest.raises(TypeError, match="options must be DropletOptions"):
        prepare_droplet(40, 5, {"initial_shape": "cube"})


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("dt", 0, "dt: 0 must be > 0"),
        ("max_rounding_time", -1, "max_rounding_time: -1 must be >= 0"),
        ("window", 0, "window: 0 must be > 0"),
        ("radius_width", 1.0, "radius_width: 1.0 out of range"),
        ("radius_width_reading", "quarter", "radius_width_reading: 'quarter' is not one of"),
    ],
)
def test_a_bad_preparation_setting_names_its_field(key, value, message):
    from activetissue.errors import UserError

    with pytest.raises(UserError, match=message):
        prepare_droplet(40, 5, **{key: value})


def test_the_droplet_options_import_no_numerics():
    import subprocess
    import sys

    code = (
        "import sys, activetissue.assays.droplet.options as o; o.DropletOptions(); "
        "print(sorted(m for m in ('numpy', 'pandas', 'scipy', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_command_s_run_writes_the_droplet_and_returns_its_record(tmp_path):
    from activetissue.assays.droplet.run import run_droplet
    from activetissue.errors import UserError
    from activetissue.io.trajectory import read_frame

    out = tmp_path / "d"
    summary = run_droplet(out, cells=60, seed=3, max_rounding_time=2.0)
    _, _, log = read_frame(out / "droplet.gsd")
    assert summary == {k: log[k] for k in summary} and summary["protocol"] == "droplet"
    assert (summary["cells"], summary["seed"], summary["initial_shape"]) == (60, 3, "ball")
    with pytest.raises(UserError, match="a cube is rounded under the paper's"):
        run_droplet(None, initial_shape="cube", parameters=ModelParameters())
    with pytest.raises(UserError, match="cells: 1 out of range"):
        run_droplet(None, cells=1)


def test_the_verdict_is_the_measurement_s():
    from activetissue.assays.droplet.measure import ROUND_FACTOR, measure_droplet
    from activetissue.assays.droplet.record import DropletReport

    report = DropletReport(200, 1, 0.0, initial_shape="ball", stationary=True)
    judged = measure_droplet(dataclasses.replace(report, asphericity_final=0.0))
    assert judged.rounded and judged.asphericity_ball > 0 and not report.rounded
    too_rough = ROUND_FACTOR * judged.asphericity_ball * 1.01
    assert not measure_droplet(dataclasses.replace(report, asphericity_final=too_rough)).rounded


def test_the_old_paths_warn():
    import importlib
    import sys

    from activetissue.assays.droplet import options

    sys.modules.pop("activetissue.assays.droplet_options", None)
    with pytest.warns(DeprecationWarning, match="activetissue.assays.droplet.options"):
        assert importlib.import_module("activetissue.assays.droplet_options") is options
    import activetissue.assays.droplet as droplet

    with pytest.warns(DeprecationWarning, match="activetissue.model.parameters"):
        assert droplet.ModelParameters is ModelParameters
