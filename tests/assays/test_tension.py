"""The slab tension protocol: a passive slab against its energy, files and units, size."""

import json

import numpy as np
import pytest

from activetissue.analysis.tension import normal_minus_tangential
from activetissue.assays.tension import prepare_slab, run_tension, slab_coordinates
from activetissue.errors import UserError
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.simulation import Simulation


def passive(box, adhesion=0.05):
    return ModelParameters(
        adhesion=adhesion,
        active_force=0.0,
        persistence_time=1.0,
        boundary="periodic",
        box_length=box,
    )


def test_passive_slab_tension_is_the_energy_per_area_of_a_surface_strain():
    # A static slab (passive, relaxed): γ by the virial equals dE/dA of the affine strain
    # that grows both surfaces at fixed volume, x, y × (1+e), z × (1+e)^-2, with the
    # periodic box stretched along (an independent computation from the energy alone).
    slab, side, _ = prepare_slab(200, seed=4)
    sim = Simulation(slab, passive(side), seed=1)
    sim.advance(3000)
    w = sim.virial()["contact"]
    gamma = normal_minus_tangential(w) / (2 * side**2)

    def energy(e):
        f = np.array([1 + e, 1 + e, (1 + e) ** -2])
        box = side * (1 + e)
        return Simulation(Tissue(sim.positions * f, sim.radii), passive(box)).contact_energy()

    h = 1e-6
    de = (energy(h) - energy(-h)) / (2 * h)
    area_rate = 2 * 2 * side**2  # d(2 A)/de at e = 0
    assert gamma == pytest.approx(de / area_rate, rel=1e-5)
    assert abs(gamma) > 1e-3  # a slab cut from a packing at φ = 1 carries surface stress


def test_run_tension_writes_summary_with_units_seed_and_parameters(tmp_path):
    s = run_tension(tmp_path / "t", cells=200, duration=40.0, equilibrate=5.0, seed=3)
    g = s["surface_tension"]
    assert g["unit"] == "K" and g["physical"]["unit"] == "dyn/cm"
    assert g["value"] == pytest.approx(g["contact"] + g["active"])
    assert g["error"] > 0 and s["seed"] == 3 and s["samples"] == 40
    assert s["parameters"]["boundary"] == "periodic" and s["reading"].startswith("per_cell")
    on_disk = json.loads((tmp_path / "t" / "summary.json").read_text())
    assert on_disk["surface_tension"]["value"] == pytest.approx(g["value"])
    for name in ("profile.csv", "tension.csv", "tension.png"):
        assert (tmp_path / "t" / name).is_file()
    # the options object is recorded and reads back as the one a call with it would pass
    from activetissue.assays.tension.options import TensionOptions

    opts = TensionOptions.from_dict(on_disk["options"])
    assert (opts.cells, opts.duration, opts.equilibrate) == (200, 40.0, 5.0)
    again = run_tension(None, opts, seed=3, quiet=True)
    assert again["surface_tension"]["value"] == g["value"]  # same run, bit for bit
    with pytest.raises(TypeError, match="unexpected keyword argument 'cell'"):
        run_tension(None, cell=200)


def test_bad_input_leaves_no_folder(tmp_path):
    with pytest.raises(UserError, match="cells"):
        run_tension(tmp_path / "small", cells=30)
    with pytest.raises(UserError, match="duration"):
        run_tension(tmp_path / "short", cells=200, duration=5.0)
    assert not (tmp_path / "small").exists() and not (tmp_path / "short").exists()


def test_slab_coordinates_follow_a_slab_across_the_box_edge():
    z = np.array([9.5, 9.8, 0.1, 0.4])  # a slab straddling z = 0 in a box of 10
    rel = slab_coordinates(z, 10.0)
    np.testing.assert_allclose(np.sort(rel), [-0.45, -0.15, 0.15, 0.45], atol=1e-12)


def _gamma(cells, duration, seed):
    s = run_tension(None, cells=cells, duration=duration, equilibrate=50.0, seed=seed, quiet=True)
    return s["surface_tension"]["value"], s["surface_tension"]["error"]


@pytest.mark.parametrize(
    ("small", "large", "duration"),
    [(250, 500, 150.0), pytest.param(500, 1000, 600.0, marks=pytest.mark.slow)],
)
def test_gamma_does_not_depend_on_slab_size(small, large, duration):
    # The same tissue in a slab twice the cells (thicker and wider by 2^(1/3)): γ agrees.
    a, da = _gamma(small, duration, 1)
    b, db = _gamma(large, duration, 2)
    assert abs(a - b) < 3.0 * np.hypot(da, db), (a, da, b, db)
    assert a > 0 and b > 0
