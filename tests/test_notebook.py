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
    assert gd.summary["D"]["unit"] == "R^2/tau" and gd.D > 0
    # A DataFrame round trip keeps every position and the units.
    df = tracks.to_dataframe()
    back = at.Tracks.from_dataframe(df)
    assert (back.time_unit, back.length_unit) == ("tau", "R")
    assert np.array_equal(back.positions, tracks.positions)
    assert at.GlassyDynamics(radius=1.0, remove_rotation=True).compute(back).D == gd.D


def test_top_level_names_resolve_and_unknown_ones_do_not():
    import activetissue as at

    for name in at.__all__:
        assert getattr(at, name) is not None
    with pytest.raises(AttributeError):
        at.no_such_name  # noqa: B018
