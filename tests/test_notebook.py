"""The README's notebook path, through the top-level names only."""

from __future__ import annotations

import numpy as np
import pytest


def test_readme_notebook_example(tmp_path):
    import activetissue as at

    tissue, _report = at.prepare_droplet(150, seed=1, min_rounding_time=5, max_rounding_time=10)
    sim = at.Simulation(tissue, at.ModelParameters(), dt=0.01, seed=1)
    tracks = sim.run(4000, record_every=50).to_tracks()
    gd = at.GlassyDynamics(radius=1.0, remove_rotation=True).compute(tracks)
    msd_ax, alpha2_ax = gd.plot()
    assert msd_ax.get_xlabel().startswith("lag time") and alpha2_ax.get_lines()
    # 40 τ is far too short for the diffusive window: "not resolved", with a bound; the
    # paper's window (shown beside it) reads a number from the last lags regardless.
    d = gd.summary["D"]
    assert d["unit"] == "R^2/tau" and d["resolved"] is False and d["upper_bound"] > 0
    assert gd.D_paper > 0
    # A DataFrame round trip keeps every position and the units.
    df = tracks.to_dataframe()
    back = at.Tracks.from_dataframe(df)
    assert (back.time_unit, back.length_unit) == ("tau", "R")
    assert np.array_equal(back.positions, tracks.positions)
    again = at.GlassyDynamics(radius=1.0, remove_rotation=True).compute(back)
    assert again.D_paper == gd.D_paper and again.summary["D"] == d


def test_top_level_names_resolve_and_unknown_ones_do_not():
    import activetissue as at

    for name in at.__all__:
        assert getattr(at, name) is not None
    with pytest.raises(AttributeError):
        at.no_such_name  # noqa: B018
