"""Cage-breaking events: planted hops are found, diffusion and cage noise give none."""

import numpy as np
import pytest

from activetissue.analysis.caging import EVENT_COLUMNS, cage_breaking_events

from .walkers import caged_walkers


def isolated_hops(hops, n_frames, margin):
    """Hops with no other hop of the same walker, nor a track end, within ``margin`` frames."""
    by_walker: dict[int, list[int]] = {}
    for i, k in hops:
        by_walker.setdefault(i, []).append(k)
    out = []
    for i, ks in by_walker.items():
        marks = [-(10**9), *sorted(ks), 10**9]
        for a, k, b in zip(marks[:-2], marks[1:-1], marks[2:], strict=True):
            if k - a >= margin and b - k >= margin and margin <= k <= n_frames - margin:
                out.append((i, k))
    return out


def test_planted_hops_are_found_and_nothing_else():
    n, t = 60, 1500
    pos, hops = caged_walkers(n, t, cage=0.1, rate=1.5e-3, jump=2.0, seed=21)
    times = 2.0 * np.arange(t)  # frames every 2 time units
    events = cage_breaking_events(pos, times, cage_radius=0.5, min_jump=1.0, min_stay=20.0)
    assert list(events.columns) == list(EVENT_COLUMNS)
    targets = isolated_hops(hops, t, margin=15)
    assert len(targets) > 60
    found = 0
    for i, k in targets:
        mine = events[events["track"] == i]
        hit = (mine["start_time"] <= times[k] + 2) & (mine["end_time"] >= times[k] - 2)
        found += bool(hit.any())
    assert found >= 0.95 * len(targets)
    # Every event is a planted hop (none from cage noise).
    for row in events.itertuples():
        ks = np.array([k for i, k in hops if i == row.track])
        assert np.any(np.abs(times[ks] - 0.5 * (row.start_time + row.end_time)) <= 10.0)
    # Two hops within one transit make one longer event; all others are one jump long.
    assert np.mean(np.abs(events["jump_length"] - 2.0) < 0.3) > 0.95
    assert (events["stay_before"] >= 20.0).all() and (events["stay_after"] >= 20.0).all()
    assert (events["end_time"] - events["start_time"] <= 20.0).all()


def test_gaps_and_track_ids():
    pos, _ = caged_walkers(3, 400, rate=0.0, seed=5)
    pos[1, 200:] += np.array([2.0, 0.0, 0.0])  # one planted hop at frame 200
    pos[1, 190:196] = np.nan  # a gap just before it
    events = cage_breaking_events(pos, np.arange(400.0), track_ids=np.array([7, 8, 9]))
    assert events["track"].tolist() == [8]
    assert events["start_time"].iloc[0] <= 200 <= events["end_time"].iloc[0]
    assert events["jump_length"].iloc[0] == pytest.approx(2.0, abs=0.05)


def test_slow_diffusion_is_not_caging():
    rng = np.random.default_rng(3)
    pos = np.cumsum(rng.normal(0, np.sqrt(2 * 0.002), size=(50, 1000, 3)), axis=1)
    events = cage_breaking_events(pos, np.arange(1000.0))
    # Segments of a diffusing walker end one after another, cage_radius apart: no jumps.
    assert len(events) <= 2


def test_a_jump_smaller_than_min_jump_is_not_an_event():
    pos, _ = caged_walkers(1, 300, rate=0.0, seed=6)
    pos[0, 150:] += np.array([0.8, 0.0, 0.0])
    assert len(cage_breaking_events(pos, np.arange(300.0))) == 0
    assert len(cage_breaking_events(pos, np.arange(300.0), min_jump=0.6)) == 1
