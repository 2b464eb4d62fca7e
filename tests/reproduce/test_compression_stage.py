"""The reproduction's compression stage gives the assay its options as the options object,
keeps a run already made under them, whichever version wrote that run's summary, and takes
each run's measurement from the summary the assay wrote."""

from __future__ import annotations

import json

import pytest

from activetissue.assays.compression import CompressionOptions
from activetissue.errors import UserError
from activetissue.reproduce.stages.compression import (
    BOOTSTRAP,
    measured_run,
    reusable,
    stage_options,
)

SIZES = {"seeds": 2, "cells": 60, "hold_time": 200, "output_every": 2.0}


def _run(d, **options):
    d.mkdir(parents=True, exist_ok=True)
    summary = {"status": "complete", "seed": 3, "droplet": {"cells": 60}, "options": options}
    (d / "summary.json").write_text(json.dumps(summary))


def test_stage_options_are_the_assays_typed_options():
    opts = stage_options(SIZES)
    assert opts == CompressionOptions(hold_time=200.0, output_every=2.0, bootstrap=BOOTSTRAP)
    with pytest.raises(UserError, match="output_every: 150 leaves no frame"):
        stage_options({**SIZES, "output_every": 150})


def test_a_compatible_run_is_reused(tmp_path):
    opts = stage_options(SIZES)
    d = tmp_path / "seed3"
    assert not reusable(d, opts, 3, 60)
    _run(d, **opts.to_dict())  # written now
    assert reusable(d, opts, 3, 60)
    assert not reusable(d, opts, 4, 60) and not reusable(d, opts, 3, 80)
    assert not reusable(d, stage_options({**SIZES, "hold_time": 300}), 3, 60)
    # Written before the options were an object: the hold as given, `quiet` among them.
    _run(d, hold_time=200, closing="both", output_every=2, bootstrap=0, quiet=True)
    assert reusable(d, opts, 3, 60)
    _run(d, hold_time=200)  # before both plates closed: other options
    assert not reusable(d, opts, 3, 60)


def _measured(d):
    """A finished run's folder as the assay writes it: summary.json with its measurements
    and force.csv."""
    d.mkdir(parents=True)
    q = {"value": 9.0, "error": 0.5, "unit": "tau", "physical": {"value": 0.9, "unit": "min"}}
    summary = {
        "status": "complete",
        "seed": 3,
        "droplet": {"cells": 60},
        "options": {"hold_time": 20.0, "closing": "both", "strain": 0.1},
        "setup": {"stop_time": 1.0},
        "units": {"length_um": 8.0},
        "force_balance": {"balanced": True},
        "geometry": {"contacts_top_mean": 2.0, "contacts_bottom_mean": 1.5, "profile_z": [0.0]},
        "fit": {"converged": True, "t0": 1.0, "plateau": 0.4, "amplitude": 2.0, "tau": 9.0},
        "relaxation_time": q,
        "F_eq": {"value": 0.4, "error": 0.01, "unit": "K*R"},
    }
    (d / "summary.json").write_text(json.dumps(summary))
    times = [0.5 * k for k in range(50)]
    force = "\n".join(f"{t},{2.0 if t <= 1.0 else 0.4 + 1 / t}" for t in times)
    (d / "force.csv").write_text("time,force_top\n" + force + "\n")
    return summary


def test_the_measurement_is_the_one_the_assay_wrote(tmp_path, monkeypatch):
    import activetissue.assays.compression as compression

    def refit(*args, **kwargs):
        raise AssertionError("the stage measures the run a second time")

    monkeypatch.setattr(compression, "analyze_compression_run", refit)
    summary = _measured(tmp_path / "seed3")
    run = measured_run(tmp_path / "seed3")
    assert run["relaxation_time"] == summary["relaxation_time"]
    assert run["F_eq"] == summary["F_eq"] and run["fit"] == summary["fit"]
    assert "geometry" not in run and "plates" not in run  # the record, not a measurement
    assert (run["seed"], run["cells"], run["closing"], run["hold_time"]) == (3, 60, "both", 20.0)
    assert run["contacts"]["top_mean"] == 2.0 and run["contacts"]["bottom_mean"] == 1.5
    assert run["single_fit"] == {"t0": 1.0, "plateau": 0.4, "amplitude": 2.0, "tau": 9.0,
                                 "converged": True}  # fmt: skip
    assert run["duration"] == 24.5 and run["curve"]["stop_time"] == 1.0
    assert min(run["curve"]["time"]) > 1.0  # the force after the stop, for the figure


def test_a_run_without_a_measurement_is_refused(tmp_path):
    with pytest.raises(UserError, match=r"no summary\.json"):
        measured_run(tmp_path)
    _run(tmp_path / "unstable", hold_time=20.0)
    with pytest.raises(UserError, match="holds no measurement"):
        measured_run(tmp_path / "unstable")
