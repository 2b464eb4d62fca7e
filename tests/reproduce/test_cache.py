"""Freshness and resume: one place decides when a stage or a run need not be done again."""

from __future__ import annotations

import json

from activetissue.reproduce import cache


def _summary(d, **content):
    d.mkdir(parents=True, exist_ok=True)
    (d / "summary.json").write_text(json.dumps(content))


def test_cached_result_needs_the_same_options_and_success(tmp_path):
    opts = {"seed": 1, "sizes": {"cells": 60, "duration": 12.0}}
    assert cache.cached_result(tmp_path, "phase", opts) is None
    rec = cache.save_result(tmp_path, "phase", {"status": "ok", "options": opts, "result": {}})
    assert cache.cached_result(tmp_path, "phase", opts) == rec
    assert cache.cached_result(tmp_path, "phase", {**opts, "seed": 2}) is None
    cache.save_result(tmp_path, "phase", {"status": "failed", "options": opts, "reason": "x"})
    assert cache.cached_result(tmp_path, "phase", opts) is None


def test_tensiometer_run_matches(tmp_path):
    want = {"hold_time": 20.0, "seed": 3, "cells": 60}
    d = tmp_path / "seed3"
    assert not cache.run_matches(d, want)
    done = {"status": "complete", "seed": 3, "droplet": {"cells": 60}}
    _summary(d, **done, options={"hold_time": 20.0, "closing": "both"})
    assert cache.run_matches(d, want)
    assert not cache.run_matches(d, {**want, "hold_time": 30.0})
    _summary(d, **done, options={"hold_time": 20.0})  # before both plates closed
    assert not cache.run_matches(d, want)
    _summary(d, **{**done, "status": "running"}, options={"hold_time": 20.0, "closing": "both"})
    assert not cache.run_matches(d, want)


def test_options_match_and_resumable(tmp_path):
    want = {"duration": 50.0, "cells": 60, "droplet_shape": "ball"}
    d = tmp_path / "run"
    assert not cache.options_match(d, want) and not cache.resumable(d)
    d.mkdir()
    (d / "checkpoint.npz").write_bytes(b"")
    assert cache.resumable(d)
    _summary(d, options={**want, "seed": 1})
    assert cache.options_match(d, want) and not cache.resumable(d)
    assert not cache.options_match(d, {**want, "cells": 80})


def test_file_stamp_follows_a_growing_run(tmp_path):
    assert cache.file_stamp(tmp_path) == {}
    f = tmp_path / "aspect_ratio.csv"
    f.write_text("time,aspect_ratio\n")
    first = cache.file_stamp(tmp_path)
    f.write_text("time,aspect_ratio\n0,2.3\n")
    assert cache.file_stamp(tmp_path) != first
