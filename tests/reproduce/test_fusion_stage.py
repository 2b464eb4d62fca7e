"""The reproduction's fusion stage takes a finished run's measurement from the summary the
assay wrote, and leaves a run still going to the assay's analysis of its record so far."""

from __future__ import annotations

import json

import pandas as pd

from activetissue.assays.fusion import FusionOptions
from activetissue.reproduce.stages.fusion import BOOTSTRAP, finished, fusion_options, measured_run

FIT = {"converged": True, "t0": 0.0, "plateau": 1.2, "amplitude": 1.1, "tau": 300.0}


def _summary(**extra):
    decay = {"value": 300.0, "error": 20.0, "unit": "tau"}
    return {
        "time": 100.0,
        "options": FusionOptions(duration=100.0, cells=50).to_dict(),
        "setup": {"cells_a": 50, "cells_b": 50, "outer_radius_a": 4.0, "outer_radius_b": 4.0},
        "units": {"length_um": 8.0},
        "aspect_ratio": {"initial": 2.3, "final": 1.9, "measurements": 11},
        "fit": FIT,
        "decay_time": decay,
        "AR_inf": {"value": 1.2, "error": 0.1, "unit": "1"},
        "projected": {"fit": FIT, "decay_time": decay, "AR_inf": {"value": None}},
        "geometry": {"time": [0.0, 100.0], "centre_distance": [8.0, 6.0]},
        "classification": {"verdict": "fusion", "reason": "AR falls"},
        **extra,
    }


def test_the_stage_asks_the_assay_for_its_bootstrap():
    from types import SimpleNamespace

    sizes = {"cells": 50, "duration": 100.0, "measure_every": 10.0}
    assert fusion_options(SimpleNamespace(seed=1), sizes).bootstrap == BOOTSTRAP


def test_a_summary_of_the_whole_record_is_a_finished_run():
    table = pd.DataFrame({"time": [10.0 * k for k in range(11)]})
    assert finished(_summary(), table)
    assert not finished(None, table)  # still running, no summary yet
    longer = pd.DataFrame({"time": [10.0 * k for k in range(13)]})
    assert not finished(_summary(), longer)  # resumed and running again
    old = _summary(aspect_ratio={"initial": 2.3})  # a summary without its count: the times
    assert finished(old, table) and not finished(old, longer)


def test_the_measurement_is_the_one_the_assay_wrote(tmp_path):
    summary = _summary()
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    result = measured_run(tmp_path, summary)
    assert result["finished"] and result["time"] == 100.0 and result["duration"] == 100.0
    assert result["cells"] == [50, 50] and result["source"] == str(tmp_path)
    assert result["hull"] == {k: summary[k] for k in ("fit", "decay_time", "AR_inf")}
    assert result["projected"]["fit"] == FIT and result["decay_time"] == summary["decay_time"]
    assert result["classification"]["verdict"] == "fusion"
    assert result["geometry"] == summary["geometry"]
    assert "rescaled_decay_time" not in result  # the stage rescales with the measured γ
