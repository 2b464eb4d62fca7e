"""FusionOptions: defaults, validation naming the field, --set text, a record read back."""

from __future__ import annotations

import inspect
import json
import subprocess
import sys
import warnings

import pytest

from activetissue.assays.fusion.options import FusionOptions
from activetissue.errors import UserError

OLD_DEFAULTS = {
    # run_fusion's keyword defaults before the options were an object
    "overlap": 0.5,
    "duration": 1000.0,
    "measure_every": 10.0,
    "output_every": None,
    "checkpoint_every": 500.0,
    "plateau_stop": False,
    "plateau_factor": 3.0,
    "cells": 1000,
    "droplet_seeds": (1, 2),
    "droplet_shape": "ball",
    "view_axis": 2,
    "decay_start": "contact",
    "bootstrap": 200,
    "surface_tension": None,  # new: the model's γ for Young's rescaling (the preset's)
    "surface_tension_error": None,
    "tension_ratio": None,  # was 23.0, the paper's ratio: now the model's own γ by default
    "radius_ratio": 2.0,
    "length_unit_um": None,
    "time_unit_s": None,
    "force_unit_dyn": None,
    "figures": True,
}

OLD_NAMES = [
    # every public name of the single module activetissue.assays.fusion was, but the
    # standard library's and third-party ones (json, np, pd, Path, Any, ...)
    "COLUMNS", "Every", "GSDWriter", "ModelParameters", "PAPER_FUSION", "PLATEAU_BOOTSTRAP",
    "PLATEAU_PRECISION", "Progress", "RelaxationFit", "Simulation", "SimulationUnits",
    "Tissue", "UserError", "analyze_fusion_movie", "analyze_fusion_run", "classify_fusion",
    "fit_aspect_ratio", "fusion_geometry", "fusion_geometry_series", "fusion_values",
    "hull_aspect_ratio", "load_checkpoint", "load_droplet", "load_resumable", "logger",
    "mask_aspect_ratio", "place_droplets", "plateau_check", "preset_units",
    "projected_aspect_ratio", "quantity_dict", "quantity_with_physical", "run_fusion",
    "save_checkpoint", "segment_aggregate", "to_unit", "truncate_after_step",
    "write_csv_atomic", "write_json", "young_rescaling",
]  # fmt: skip


def test_defaults_are_the_old_keywords_and_validate():
    assert FusionOptions().to_dict() == {
        k: list(v) if isinstance(v, tuple) else v for k, v in OLD_DEFAULTS.items()
    }
    assert FusionOptions().validate() == FusionOptions()
    assert all(unit for name, _, unit, _ in FusionOptions.help_rows() if name.endswith("_every"))


def test_round_trip_through_a_record():
    o = FusionOptions.from_overrides({"duration": 20, "droplet_seeds": [3, 4], "view_axis": 0})
    assert o.duration == 20.0 and isinstance(o.duration, float)  # int in, float out
    assert o.droplet_seeds == (3, 4)
    record = json.loads(json.dumps(o.to_dict()))  # as summary.json holds it
    assert FusionOptions.from_dict(record) == o
    # a summary's options also hold the call's resume and quiet: not options, ignored
    assert FusionOptions.from_dict({**record, "resume": True}, strict=False) == o
    with pytest.raises(UserError, match="resume: unknown option"):
        FusionOptions.from_dict({**record, "resume": True})


def test_set_text_is_read_as_toml():
    o = FusionOptions.from_overrides(
        ["duration=2000", "droplet_seeds=[7, 8]", "plateau_stop=true", 'droplet_shape="cube"',
         "output_every=50.0", "figures=false"]
    )  # fmt: skip
    assert (o.duration, o.droplet_seeds, o.plateau_stop) == (2000.0, (7, 8), True)
    assert (o.droplet_shape, o.output_every, o.figures) == ("cube", 50.0, False)
    base = FusionOptions(cells=80)
    assert FusionOptions.from_overrides(["bootstrap=0"], base=base).cells == 80


def test_unknown_key_is_one_line_naming_it():
    with pytest.raises(UserError) as info:
        FusionOptions.from_overrides(["durtion=5"])
    message = str(info.value)
    assert "\n" not in message and message.startswith("--set durtion: unknown key")
    assert "duration" in message  # the known keys are listed


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        # the messages run_fusion gave before the options were an object
        ("duration", -1.0, "duration: -1.0 must be > 0"),
        ("measure_every", 0, "measure_every: 0 must be > 0"),
        ("checkpoint_every", -5, "checkpoint_every: -5 must be > 0"),
        ("overlap", -0.1, "overlap: -0.1 must be >= 0"),
        ("plateau_factor", 0, "plateau_factor: 0 must be > 0"),
        ("view_axis", 3, "view_axis: 3 must be 0, 1 or 2"),
        ("droplet_shape", "disc", "droplet_shape: 'disc' must be 'ball' or 'cube'"),
        # fields that were not checked before
        ("output_every", -1.0, "output_every: -1.0 must be > 0"),
        ("cells", 0, "cells: 0 out of range"),
        ("cells", 80.5, "cells: expected an integer"),
        ("droplet_seeds", [1], "droplet_seeds: expected two integer seeds"),
        ("droplet_seeds", [1, "a"], "droplet_seeds[1]: expected an integer"),
        ("bootstrap", -1, "bootstrap: -1 out of range"),
        ("figures", "no", "figures: expected true or false, got 'no'"),
        ("plateau_stop", 2, "plateau_stop: expected true or false"),
        ("length_unit_um", 0.0, "length_unit_um: 0.0 must be > 0"),
        ("tension_ratio", 0, "tension_ratio: 0 must be > 0"),
    ],
)
def test_a_bad_value_names_its_field(key, value, message):
    with pytest.raises(UserError) as info:
        FusionOptions.from_overrides({key: value})
    assert str(info.value).startswith(message)


def test_numpy_integers_are_integers():
    np = pytest.importorskip("numpy")
    o = FusionOptions.from_overrides({"cells": np.int64(80), "droplet_seeds": np.array([3, 4])})
    assert o.cells == 80 and type(o.cells) is int and o.droplet_seeds == (3, 4)


def test_steps_round_frames_and_checkpoints_to_measurements():
    o = FusionOptions(measure_every=0.25, output_every=0.6, checkpoint_every=1.1, duration=3.0)
    assert o.steps(0.01) == (25, 50, 100, 300)
    assert FusionOptions(measure_every=10.0).steps(0.01)[1] == 10_000  # 10 × measure_every


def test_importing_the_options_loads_no_numpy():
    code = (
        "import sys; import activetissue.assays.fusion.options; "
        "print([m for m in ('numpy', 'pandas', 'scipy') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_old_name_is_still_importable():
    import activetissue.assays.fusion as fusion

    # the package's own names import quietly; those defined elsewhere still import, each
    # with a DeprecationWarning that names its home
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        missing = [name for name in OLD_NAMES if not hasattr(fusion, name)]
    assert missing == []
    warned = {str(w.message).split(" is ")[0].rsplit(".", 1)[1] for w in caught}
    assert all(w.category is DeprecationWarning for w in caught)
    assert warned == set(OLD_NAMES) - set(fusion.__all__)
    # ``measure`` is the package's module of the measurement now, no longer the old name
    # of aspect_ratio_row
    import activetissue.assays.fusion.measure as measure_module
    from activetissue.analysis.fusion import aspect_ratio_row
    from activetissue.simulation import Simulation

    assert fusion.measure is measure_module and aspect_ratio_row is not measure_module
    with pytest.warns(DeprecationWarning, match="activetissue.simulation.Simulation"):
        assert fusion.Simulation is Simulation
    assert set(dir(fusion)) >= set(fusion.__all__) and "Simulation" not in dir(fusion)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        fusion.nothing  # noqa: B018


def test_the_command_line_keys_are_run_fusion_s():
    from activetissue.assays.fusion import run_fusion
    from activetissue.cli._common import RunKeys

    signature = inspect.signature(run_fusion).parameters
    assert {n: signature[n].default for n in RunKeys.field_names()} == RunKeys().to_dict()
    assert not set(RunKeys.field_names()) & set(FusionOptions.field_names())


def test_set_keys_travel_to_run_fusion(tmp_path, monkeypatch, capsys):
    from activetissue.cli import main

    calls = []
    monkeypatch.setattr(
        "activetissue.assays.fusion.run_fusion",
        lambda *args, **kwargs: calls.append((args, kwargs)) or {},
    )
    out = str(tmp_path / "f")
    argv = ["fuse", "--out", out, "--quiet", "--seed", "3", "--set", "dt=0.005",
            "--set", "duration=20", "--set", "model.adhesion=0.05",
            "--set", "droplet_seeds=[7,8]"]  # fmt: skip
    assert main(argv) == 0
    (a, b, folder, options), kwargs = calls[-1]
    assert (a, b, folder) == (None, None, out)
    assert options == FusionOptions(duration=20.0, droplet_seeds=(7, 8))
    assert (kwargs["dt"], kwargs["seed"], kwargs["parameters"].adhesion) == (0.005, 3, 0.05)
    # a key given twice, by its flag and by --set, is refused (one rule for every command)
    assert main([*argv, "--set", "seed=9"]) == 2
    assert "--set seed: also given as --seed; give it once" in capsys.readouterr().err
    assert main([*argv[:4], *argv[6:], "--set", "seed=9"]) == 0  # without --seed 3
    assert calls[-1][1]["seed"] == 9
    assert main(["fuse", "--out", out, "--set", "durtion=5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--set durtion: unknown key" in err[0] and "dt" in err[0]
    assert main(["fuse", "--out", out, "--set", "dt=0"]) == 2
    assert "dt: 0 must be > 0" in capsys.readouterr().err


def test_the_reproduction_reuses_a_run_recorded_before(tmp_path):
    # A summary as run_fusion wrote it before the options were an object (an int
    # duration, the call's resume and quiet among the options) is the stage's run.
    from types import SimpleNamespace

    from activetissue.reproduce.stages.fusion import fusion_options, reusable

    recorded = {**FusionOptions().to_dict(), "duration": 600, "cells": 50, "bootstrap": 0,
                "figures": False, "resume": False, "quiet": True}  # fmt: skip
    (tmp_path / "summary.json").write_text(json.dumps({"options": recorded}))
    sizes = {"cells": 50, "duration": 600.0, "measure_every": 10.0}
    options = fusion_options(SimpleNamespace(seed=1), sizes)
    assert options.droplet_shape == "ball" and options.droplet_seeds == (1, 2)
    assert reusable(tmp_path, options)
    assert not reusable(tmp_path, fusion_options(SimpleNamespace(seed=1), {**sizes, "cells": 60}))
    del recorded["droplet_shape"]  # made before the droplets were balls: not this run
    (tmp_path / "summary.json").write_text(json.dumps({"options": recorded}))
    assert not reusable(tmp_path, options)


def test_output_every_zero_is_unset_as_it_always_was():
    assert FusionOptions.from_overrides(["output_every=0"]).output_every is None
    # and a summary written with it still reads back
    assert FusionOptions.from_record({"output_every": 0, "resume": False}).output_every is None
