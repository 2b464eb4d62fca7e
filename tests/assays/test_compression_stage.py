"""The reproduction's compression stage takes its protocol as the options object and keeps
a run already made under it, whichever version wrote that run's summary."""

from __future__ import annotations

import json

import pytest

from activetissue.assays.compression import CompressionOptions
from activetissue.errors import UserError
from activetissue.reproduce.stages.compression import reusable, stage_options

SIZES = {"seeds": 2, "cells": 60, "hold_time": 200, "output_every": 2.0}


def _run(d, **options):
    d.mkdir(parents=True, exist_ok=True)
    summary = {"status": "complete", "seed": 3, "droplet": {"cells": 60}, "options": options}
    (d / "summary.json").write_text(json.dumps(summary))


def test_stage_options_are_the_typed_protocol():
    opts = stage_options(SIZES)
    assert opts == CompressionOptions(hold_time=200.0, output_every=2.0, bootstrap=0)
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
    _run(d, hold_time=200)  # before both plates closed: another protocol
    assert not reusable(d, opts, 3, 60)
