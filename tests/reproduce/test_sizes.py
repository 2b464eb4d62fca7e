"""The sizes of each mode, from the package's TOML file."""

from __future__ import annotations

import pytest

from activetissue.errors import UserError
from activetissue.reproduce import MODES, SIZES, load_sizes, snap, stage_sizes


def test_the_file_holds_both_modes_of_every_stage():
    sizes = load_sizes()
    assert tuple(sizes) == MODES
    for mode in MODES:
        assert set(sizes[mode]) == {"droplet", "tracks", "phase", "sensitivity", "tension",
                                    "compression", "fusion", "readings"}  # fmt: skip
    assert sizes == SIZES
    full = sizes["full"]
    assert full["tracks"]["cells"] == 1000 and isinstance(full["tracks"]["cells"], int)
    assert full["tracks"]["duration"] == 520.0 and isinstance(full["tracks"]["duration"], float)
    assert full["fusion"]["plateau_stop"] is True


def test_load_sizes_returns_a_copy():
    a = load_sizes()
    a["quick"]["tracks"]["cells"] = 1
    assert load_sizes()["quick"]["tracks"]["cells"] == 300
    assert stage_sizes("quick")["tracks"]["cells"] == 300


def test_cells_per_stage_and_time_scale():
    s = stage_sizes("quick", cells={"phase": 40}, time_scale=0.1)
    assert s["phase"]["cells"] == 40 and s["tracks"]["cells"] == 300
    assert s["fusion"]["duration"] == pytest.approx(100.0)
    assert s["droplet"]["max_rounding_time"] == pytest.approx(6.0)
    assert s["phase"]["transient"] == pytest.approx(6.0)  # at most half of the 12 τ run
    with pytest.raises(UserError, match="unknown stage"):
        stage_sizes("quick", cells={"droplet": 40})
    with pytest.raises(UserError, match="time_scale"):
        stage_sizes("quick", time_scale=0)


def test_snap_to_whole_steps():
    assert snap(0.032) == pytest.approx(0.03)
    assert snap(0.001) == pytest.approx(0.01)
