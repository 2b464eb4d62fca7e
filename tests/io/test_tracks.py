"""Track tables: trackpy CSV/Parquet, TrackMate CSV/XML, repairs and one-line errors."""

import numpy as np
import pandas as pd
import pytest

from activetissue.errors import UserError
from activetissue.io.tracks import (
    DEFAULT_MIN_TRACK_LENGTH,
    read_tracks,
)
from activetissue.io.trajectory import Trajectory


def make_table(n_tracks=4, n_frames=12, dim=3, seed=0, first_frame=0):
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(n_tracks, n_frames, dim)).cumsum(axis=1) + 50.0
    rows = []
    for i in range(n_tracks):
        for k in range(n_frames):
            rows.append(
                {
                    "particle": 10 + i,
                    "frame": first_frame + k,
                    "x": pos[i, k, 0],
                    "y": pos[i, k, 1],
                    **({"z": pos[i, k, 2]} if dim == 3 else {}),
                }
            )
    return pd.DataFrame(rows), pos


def one_line_error(excinfo) -> str:
    msg = str(excinfo.value)
    assert "\n" not in msg
    return msg


# --------------------------------------------------------------------------- good tables


def test_trackpy_csv_round_trip(tmp_path):
    df, pos = make_table(first_frame=3)
    path = tmp_path / "tracks.csv"
    df.sample(frac=1.0, random_state=1).to_csv(path, index=False)  # rows shuffled
    tr = read_tracks(path, frame_interval="2min", length_unit="um")
    assert tr.positions.dtype == np.float64
    assert tr.positions.shape == (4, 12, 3)
    np.testing.assert_allclose(tr.positions, pos, rtol=1e-12)
    np.testing.assert_allclose(tr.times, 2.0 * np.arange(3, 15))
    assert (tr.time_unit, tr.length_unit, tr.frame_interval) == ("min", "um", 2.0)
    assert tr.track_ids.tolist() == [10, 11, 12, 13]
    assert any("sorted" in n for n in tr.notes)  # the repair is reported
    assert tr.n_dropped == 0


def test_sorted_by_frame_is_not_reported_as_unsorted(tmp_path):
    df, _ = make_table()
    path = tmp_path / "t.csv"
    df.sort_values(["frame", "particle"]).to_csv(path, index=False)  # as trackpy writes
    tr = read_tracks(path, frame_interval="30s", length_unit="um")
    assert not any("sorted" in n for n in tr.notes)
    assert tr.time_unit == "s"


def test_2d_parquet_and_defaults(tmp_path):
    df, pos = make_table(dim=2)
    path = tmp_path / "t.parquet"
    df.to_parquet(path)
    tr = read_tracks(path)
    assert tr.dim == 2
    np.testing.assert_allclose(tr.positions, pos)
    assert (tr.time_unit, tr.length_unit) == ("frame", "px")
    assert any("length unit not given" in n for n in tr.notes)
    assert any("frame interval not given" in n for n in tr.notes)
    assert tr.units_assumed == ("length", "time")
    assert tr.skip(2.0).drop_short(5).units_assumed == ("length", "time")  # kept on the way
    assert read_tracks(path, frame_interval="2min", length_unit="um").units_assumed == ()


def test_gaps_are_nan_and_short_tracks_are_dropped(tmp_path):
    df, _ = make_table(n_tracks=3, n_frames=20)
    df = df[~((df.particle == 10) & df.frame.isin([4, 5, 9]))]  # gaps in track 10
    df = df[~((df.particle == 12) & (df.frame >= 5))]  # track 12: 5 frames
    path = tmp_path / "t.csv"
    df.to_csv(path, index=False)
    tr = read_tracks(path, frame_interval="1min", length_unit="um")
    assert DEFAULT_MIN_TRACK_LENGTH == 10
    assert tr.n_tracks == 2 and tr.n_dropped == 1
    assert any("dropped 1 of 3 tracks" in n for n in tr.notes)
    assert np.isnan(tr.positions[0, [4, 5, 9]]).all()
    assert tr.track_lengths().tolist() == [17, 20]
    assert tr.n_frames == 20
    tr_all = read_tracks(path, frame_interval="1min", length_unit="um", min_track_length=1)
    assert tr_all.n_tracks == 3
    with pytest.raises(UserError) as exc:
        read_tracks(path, frame_interval="1min", min_track_length=50)
    assert "no track has at least 50" in one_line_error(exc)


def test_constant_z_is_treated_as_2d(tmp_path):
    df, _ = make_table()
    df["z"] = 0.0
    path = tmp_path / "t.csv"
    df.to_csv(path, index=False)
    tr = read_tracks(path, frame_interval="2min")
    assert tr.dim == 2
    assert any("constant" in n for n in tr.notes)


def test_skip_and_drop_short():
    traj = Trajectory(
        positions=np.random.default_rng(0).normal(size=(30, 5, 3)),
        times=20.0 + 0.5 * np.arange(30),
        steps=np.arange(30) * 50,
        radii=np.ones(5),
    )
    tr = traj.to_tracks(source="x.gsd")
    assert (tr.time_unit, tr.length_unit, tr.frame_interval) == ("tau", "R", 0.5)
    np.testing.assert_array_equal(tr.positions[:, 3], traj.positions[3])
    cut = tr.skip(5.0)
    assert cut.n_frames == 20 and cut.times[0] == 25.0
    with pytest.raises(UserError):
        tr.skip(100.0)
    gappy = cut.positions.copy()
    gappy[0, 5:] = np.nan
    gappy[1:, :3] = np.nan  # after dropping track 0, frames 0–2 are empty: cut off
    short = type(cut)(**{**cut.__dict__, "positions": gappy}).drop_short(10)
    assert short.n_tracks == 4 and short.n_dropped == 1
    assert short.track_ids.tolist() == [1, 2, 3, 4]
    assert short.n_frames == 17 and short.times[0] == cut.times[3]


def test_uneven_simulation_frames_are_an_error():
    times = np.array([0.0, 1.0, 2.0, 3.5])
    traj = Trajectory(np.zeros((4, 2, 3)), times, np.arange(4), np.ones(2))
    with pytest.raises(UserError) as exc:
        traj.to_tracks(source="run.gsd")
    assert "evenly spaced" in one_line_error(exc)


# --------------------------------------------------------------------------- TrackMate


def trackmate_csv(path, extra_header=True, with_units=True):
    rng = np.random.default_rng(4)
    lines = ["LABEL,ID,TRACK_ID,QUALITY,POSITION_X,POSITION_Y,POSITION_Z,POSITION_T,FRAME,RADIUS"]
    if extra_header:
        lines.append("Label,Spot ID,Track ID,Quality,X,Y,Z,T,Frame,Radius")
        lines.append("Label,Spot ID,Track ID,Quality,X,Y,Z,T,Frame,R")
        lines.append(
            ",,,(quality),(micron),(micron),(micron),(sec),," if with_units else ",,,,,,,,,"
        )
    spot = 0
    pos = np.zeros((3, 12, 3))
    for track in range(3):
        for frame in range(12):
            pos[track, frame] = rng.normal(size=3) + 10 * track
            x, y, z = pos[track, frame]
            lines.append(f"ID{spot},{spot},{track},1.0,{x},{y},{z},{120.0 * frame},{frame},4.0")
            spot += 1
    lines.append(f"ID{spot},{spot},,1.0,1,1,1,0.0,0,4.0")  # a spot in no track
    path.write_text("\n".join(lines) + "\n")
    return pos


def test_trackmate_csv_with_units_rows(tmp_path):
    path = tmp_path / "spots.csv"
    pos = trackmate_csv(path)
    tr = read_tracks(path)
    assert (tr.time_unit, tr.length_unit, tr.frame_interval) == ("s", "um", 120.0)
    assert tr.units_assumed == ()  # the file carries them
    np.testing.assert_allclose(tr.positions, pos)
    assert any("no track" in n for n in tr.notes)
    # A frame interval the user gives must agree with the file's.
    assert read_tracks(path, frame_interval="2min").frame_interval == 2.0
    with pytest.raises(UserError) as exc:
        read_tracks(path, frame_interval="3min")
    assert "disagrees" in one_line_error(exc)
    # Positions are converted to the unit the user asks for.
    tr_mm = read_tracks(path, length_unit="mm")
    np.testing.assert_allclose(tr_mm.positions, pos * 1e-3)


def test_trackmate_csv_single_header(tmp_path):
    path = tmp_path / "spots.csv"
    pos = trackmate_csv(path, extra_header=False)
    tr = read_tracks(path, frame_interval="2min", length_unit="um")
    assert (tr.time_unit, tr.frame_interval) == ("min", 2.0)
    np.testing.assert_allclose(tr.positions, pos)
    with pytest.raises(UserError) as exc:
        read_tracks(path, frame_interval=2.0)  # no unit anywhere
    assert "unit" in one_line_error(exc)
    # POSITION_T without a unit: time in frames, like the positions' px, is only assumed.
    assert read_tracks(path).units_assumed == ("length", "time")


def trackmate_xml(path, timeinterval=True):
    spots = []
    sid = 0
    ids = {}
    rng = np.random.default_rng(5)
    # Track 0: 12 frames, splits at frame 6 into two branches; track 1: 12 frames; track 2:
    # filtered out.
    layout = {
        0: [(f, 0) for f in range(12)] + [(f, 1) for f in range(7, 12)],
        1: [(f, 0) for f in range(12)],
        2: [(f, 0) for f in range(12)],
    }
    for track, items in layout.items():
        for frame, branch in items:
            ids[(track, frame, branch)] = sid
            x, y, z = rng.normal(size=3) + 20 * track
            spots.append((sid, frame, x, y, z))
            sid += 1
    spots.append((sid, 3, 0.0, 0.0, 0.0))  # unlinked spot
    by_frame = {}
    for s in spots:
        by_frame.setdefault(s[1], []).append(s)
    all_spots = "".join(
        f'<SpotsInFrame frame="{f}">'
        + "".join(
            f'<Spot ID="{s[0]}" name="ID{s[0]}" QUALITY="1.0" POSITION_T="{f * 2.0}" '
            f'FRAME="{f}" POSITION_X="{s[2]}" POSITION_Y="{s[3]}" POSITION_Z="{s[4]}"/>'
            for s in ss
        )
        + "</SpotsInFrame>"
        for f, ss in sorted(by_frame.items())
    )
    tracks = ""
    for track, items in layout.items():
        edges = []
        for frame, branch in items:
            prev = (
                (track, frame - 1, branch)
                if (track, frame - 1, branch) in ids
                else ((track, frame - 1, 0) if frame > 0 else None)
            )
            if prev is not None and prev in ids:
                edges.append((ids[prev], ids[(track, frame, branch)]))
        tracks += (
            f'<Track name="Track_{track}" TRACK_ID="{track}">'
            + "".join(f'<Edge SPOT_SOURCE_ID="{a}" SPOT_TARGET_ID="{b}"/>' for a, b in edges)
            + "</Track>"
        )
    settings = '<Settings><ImageData filename="x.tif" timeinterval="2.0" pixelwidth="0.86"/>'
    settings += "</Settings>" if timeinterval else ""
    xml = (
        '<?xml version="1.0" encoding="UTF-8"?><TrackMate version="7.11.1">'
        '<Model spatialunits="micron" timeunits="min">'
        f"<AllSpots>{all_spots}</AllSpots><AllTracks>{tracks}</AllTracks>"
        '<FilteredTracks><TrackID TRACK_ID="0"/><TrackID TRACK_ID="1"/></FilteredTracks>'
        f"</Model>{settings if timeinterval else ''}</TrackMate>"
    )
    path.write_text(xml)


def test_trackmate_xml(tmp_path):
    path = tmp_path / "model.xml"
    trackmate_xml(path)
    tr = read_tracks(path, min_track_length=1)
    assert (tr.time_unit, tr.length_unit, tr.frame_interval) == ("min", "um", 2.0)
    # Track 0 splits after frame 6: three unbranched segments; track 2 is filtered out.
    assert sorted(tr.track_ids.tolist()) == ["0.0", "0.1", "0.2", "1"]
    assert tr.track_lengths().sum() == 7 + 5 + 5 + 12
    assert any("split or merge" in n for n in tr.notes)
    assert any("filtered" in n for n in tr.notes)
    assert any("no track" in n for n in tr.notes)
    # Default minimum length keeps the 12-frame track only.
    assert read_tracks(path).n_tracks == 1


def test_trackmate_xml_interval_from_spot_times(tmp_path):
    path = tmp_path / "model.xml"
    trackmate_xml(path, timeinterval=False)
    assert read_tracks(path, min_track_length=1).frame_interval == pytest.approx(2.0)


def test_bad_xml(tmp_path):
    path = tmp_path / "bad.xml"
    path.write_text("<TrackMate><Model>")
    with pytest.raises(UserError) as exc:
        read_tracks(path)
    one_line_error(exc)
    path.write_text("<root/>")
    with pytest.raises(UserError, match="Model"):
        read_tracks(path)


# --------------------------------------------------------------------------- bad tables


def write(tmp_path, df, name="t.csv"):
    path = tmp_path / name
    df.to_csv(path, index=False)
    return path


def test_missing_column(tmp_path):
    df, _ = make_table()
    path = write(tmp_path, df.drop(columns=["frame"]))
    with pytest.raises(UserError) as exc:
        read_tracks(path, frame_interval="2min")
    assert "'frame'" in one_line_error(exc)


def test_non_numeric_value_names_column_and_line(tmp_path):
    df, _ = make_table()
    df["y"] = df["y"].astype(object)
    df.loc[5, "y"] = "abc"
    path = write(tmp_path, df)
    with pytest.raises(UserError) as exc:
        read_tracks(path, frame_interval="2min")
    msg = one_line_error(exc)
    assert "'y'" in msg and "line 7" in msg and "abc" in msg  # header is line 1


def test_nan_position_is_an_error_or_an_explicit_repair(tmp_path):
    df, _ = make_table()
    df.loc[3, "x"] = np.nan
    path = write(tmp_path, df)
    with pytest.raises(UserError) as exc:
        read_tracks(path, frame_interval="2min")
    msg = one_line_error(exc)
    assert "'x'" in msg and "line 5" in msg and "drop_nan" in msg
    tr = read_tracks(path, frame_interval="2min", drop_nan=True)
    assert any("dropped 1 rows" in n for n in tr.notes)
    assert np.isnan(tr.positions[0, 3]).all()


def test_duplicate_rows_are_an_error_or_an_explicit_repair(tmp_path):
    df, _ = make_table()
    dup = df.iloc[[7]].copy()
    dup["x"] += 1.0
    path = write(tmp_path, pd.concat([df, dup]))
    with pytest.raises(UserError) as exc:
        read_tracks(path, frame_interval="2min")
    msg = one_line_error(exc)
    assert "track 10 in frame 7" in msg and "lines 9 and 50" in msg
    first = read_tracks(path, frame_interval="2min", duplicates="first")
    mean = read_tracks(path, frame_interval="2min", duplicates="mean")
    assert first.positions[0, 7, 0] == pytest.approx(df.x.iloc[7])
    assert mean.positions[0, 7, 0] == pytest.approx(df.x.iloc[7] + 0.5)
    assert any("duplicate" in n for n in mean.notes)
    with pytest.raises(UserError):
        read_tracks(path, frame_interval="2min", duplicates="last")


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda d: d.assign(frame=d.frame + 0.5), "not an integer"),
        (lambda d: d.assign(z=np.where(d.index == 2, np.inf, d.z)), "infinite"),
        (lambda d: d.iloc[:0], "no rows"),
        (lambda d: d.assign(particle=np.where(d.index == 1, np.nan, d.particle)), "track id"),
    ],
)
def test_other_bad_values(tmp_path, change, expected):
    df, _ = make_table()
    path = write(tmp_path, change(df))
    with pytest.raises(UserError) as exc:
        read_tracks(path, frame_interval="2min")
    assert expected in one_line_error(exc)


def test_bad_files(tmp_path):
    with pytest.raises(UserError, match="no such file"):
        read_tracks(tmp_path / "missing.csv")
    (tmp_path / "t.txt").write_text("x")
    with pytest.raises(UserError, match="unknown track file type"):
        read_tracks(tmp_path / "t.txt")
    (tmp_path / "t.parquet").write_text("not parquet")
    with pytest.raises(UserError) as exc:
        read_tracks(tmp_path / "t.parquet")
    one_line_error(exc)
    df, _ = make_table()
    with pytest.raises(UserError, match="unknown unit"):
        read_tracks(write(tmp_path, df), frame_interval="2 fortnights")


def test_the_old_name_of_to_tracks_warns_and_gives_the_same_tracks():
    import activetissue.io.tracks as tracks_module

    traj = Trajectory(np.zeros((3, 2, 3)), np.arange(3.0), np.arange(3), np.ones(2))
    with pytest.warns(DeprecationWarning, match="to_tracks"):
        old = tracks_module.tracks_from_trajectory
    np.testing.assert_array_equal(old(traj, "a").positions, traj.to_tracks("a").positions)
