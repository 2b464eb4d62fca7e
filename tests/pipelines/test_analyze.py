"""The full analysis of a track CSV and of a GSD trajectory: files, units, values."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from activetissue.analysis.glassy import format_summary
from activetissue.analysis.structure import packing_fraction
from activetissue.errors import UserError
from activetissue.io.trajectory import TrajectoryWriter, make_frame
from activetissue.pipelines.analyze import UnitsNotGiven, analyze_path
from tests.analysis.walkers import caged_walkers


def strict_json(path):
    def no_nan(text):
        raise AssertionError(f"non-JSON constant {text}")

    return json.loads(path.read_text(), parse_constant=no_nan)


def check_outputs(out, figures):
    assert (out / "summary.json").is_file()
    msd = pd.read_csv(out / "msd.csv")
    for col in ("lag", "msd", "alpha", "alpha2", "n_pairs"):
        assert col in msd.columns
    for name in figures:
        data = (out / name).read_bytes()
        assert len(data) > 5000, name
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temp files left
    return strict_json(out / "summary.json"), msd


@pytest.fixture
def track_csv(tmp_path):
    # Caged cells in µm: R = 8 µm, cages of 0.8 µm, hops of 16 µm, frames every 2 min, spread
    # over an explant 480 µm across.
    pos, _ = caged_walkers(40, 120, cage=0.1, rate=0.01, jump=2.0, seed=3, ball=30.0)
    pos = 8.0 * pos + 100.0
    n, t, _ = pos.shape
    df = pd.DataFrame(
        {
            "particle": np.repeat(np.arange(n), t),
            "frame": np.tile(np.arange(t), n),
            "x": pos[..., 0].ravel(),
            "y": pos[..., 1].ravel(),
            "z": pos[..., 2].ravel(),
        }
    )
    df = df.drop(index=df.index[5::37])  # some gaps
    path = tmp_path / "tracks.csv"
    df.to_csv(path, index=False)
    return path


def test_track_csv(tmp_path, track_csv):
    out = tmp_path / "out"
    summary = analyze_path(
        track_csv,
        out,
        frame_interval="2min",
        length_unit="um",
        radius="8um",
        skip="4min",
        min_lag="4min",
        n_bootstrap=50,
        formats="png,svg",
    )
    saved, msd = check_outputs(out, ["msd.png", "alpha2.png", "msd.svg", "alpha2.svg"])
    assert saved == summary
    assert summary["n_tracks"] == 40 and summary["n_frames"] == 118  # 2 frames skipped
    assert summary["input"]["kind"] == "experiment"
    assert summary["D"]["unit"] == "um^2/min" and summary["t_c"]["unit"] == "min"
    for key in ("D", "D_paper", "alpha", "t_c", "tau_star"):
        assert summary[key]["value"] is not None and summary[key]["error"] is not None
    assert summary["window"]["estimator"] == "diffusive" and summary["window"]["unit"] == "min"
    assert summary["window"]["lag_min"] >= 3 * summary["t_c"]["value"]
    assert summary["t_c"]["value"] >= 4.0
    D, t_c = summary["D"]["value"], summary["t_c"]["value"]
    assert summary["tau_star"]["value"] == pytest.approx(D * t_c / 64.0)
    # Hops of 16 µm at a rate of 0.01 per 2-min frame: D = rate ℓ² / 6 per frame interval.
    assert summary["D"]["value"] == pytest.approx(0.01 * 16**2 / 6 / 2.0, rel=0.35)
    assert summary["phi"] is None
    assert summary["caging"]["n_events"] > 5
    assert (out / "events.csv").is_file()
    assert msd["lag"].iloc[1] == 2.0
    text = format_summary(summary)
    assert "um^2/min" in text and "tau*" in text and len(text.splitlines()) >= 5


def write_gsd(path, n=300, frames=140, diff=0.02, seed=0):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, size=(4 * n, 3))
    pts = pts[np.sum(pts**2, axis=1) < 1][:n] * n ** (1 / 3)
    radii = rng.triangular(0.95, 1.0, 1.05, size=n)
    params = {"seed": seed, "dt": 0.01}
    with TrajectoryWriter(path) as w:
        for k in range(frames):
            if k:
                pts = pts + rng.normal(0, math.sqrt(2 * diff * 1.0), size=pts.shape)
            w.append(make_frame(pts, radii, step=100 * k, time=1.0 * k, parameters=params))
    return pts.astype(np.float32).astype(np.float64), radii


def test_gsd_trajectory(tmp_path):
    gsd_path = tmp_path / "run.gsd"
    last, radii = write_gsd(gsd_path)
    out = tmp_path / "out"
    summary = analyze_path(gsd_path, out, n_bootstrap=20, formats=["png"])
    check_outputs(out, ["msd.png", "alpha2.png", "gofr.png"])
    assert summary["input"]["kind"] == "simulation"
    assert summary["simulation_parameters"] == {"seed": 0, "dt": 0.01}
    assert summary["n_tracks"] == 300 and summary["n_frames"] == 120  # first 20 tau skipped
    assert summary["D"]["unit"] == "R^2/tau"
    assert summary["D"]["value"] == pytest.approx(0.02, rel=0.25)
    assert summary["alpha"]["value"] == pytest.approx(1.0, abs=0.2)
    assert summary["arrested"] is False
    expected = packing_fraction(last, radii).phi
    assert summary["phi"]["value"] == pytest.approx(expected, rel=1e-6)
    assert summary["phi"]["error"] > 0 and "hull" in summary["phi"]["estimator"]
    gofr = pd.read_csv(out / "gofr.csv")
    assert len(gofr) > 10 and np.nanmax(gofr["g"]) > 0
    assert "phi" in format_summary(summary)


def test_unresolved_D_is_not_arrested(tmp_path):
    """Cells jittering in place: D is not resolved, so the verdict is "not decided"."""
    rng = np.random.default_rng(1)
    pts = rng.uniform(-4, 4, size=(120, 3))
    radii = np.ones(len(pts))
    path = tmp_path / "caged.gsd"
    with TrajectoryWriter(path) as w:
        for k in range(60):
            jitter = rng.normal(0, 0.05, size=pts.shape)
            w.append(make_frame(pts + jitter, radii, step=100 * k, time=1.0 * k, parameters={}))
    summary = analyze_path(path, tmp_path / "out", n_bootstrap=0, formats=["png"])
    assert summary["D"]["resolved"] is False
    assert summary["arrested"] is None
    assert summary["D"]["reason"] in summary["arrested_reason"]
    line = format_summary(summary).splitlines()[-1]
    assert line.startswith("arrested (D < 1e-4 R^2/tau): not decided: D not resolved (")
    assert "yes" not in line


def test_pipeline_errors(tmp_path, track_csv):
    gsd_path = tmp_path / "run.gsd"
    write_gsd(gsd_path, n=50, frames=30)
    with pytest.raises(UserError, match="disagrees"):
        analyze_path(gsd_path, tmp_path / "o", frame_interval="2tau")
    with pytest.raises(UserError, match="units of R"):
        analyze_path(gsd_path, tmp_path / "o", length_unit="um")
    with pytest.raises(UserError, match="unknown file type"):
        analyze_path(tmp_path / "x.txt", tmp_path / "o")
    units = {"frame_interval": "2min", "length_unit": "um"}
    with pytest.raises(UserError, match="leaves no frames"):
        analyze_path(track_csv, tmp_path / "o", **units, skip="10h")
    with pytest.raises(UserError, match="format"):
        analyze_path(track_csv, tmp_path / "o", **units, formats="gif")
    # A table without units in the file: refused, naming what to pass, unless assumed.
    with pytest.raises(UnitsNotGiven) as exc:
        analyze_path(track_csv, tmp_path / "refused", frame_interval="2min")
    assert "length_unit='um'" in str(exc.value) and "frame_interval" not in str(exc.value)
    assert "--length-unit um" in exc.value.cli_message()
    assert not (tmp_path / "refused").exists()


def test_options_object_and_keywords_agree(tmp_path, track_csv):
    """The same analysis from keywords and from an AnalysisOptions; the summary records it."""
    from activetissue.pipelines.analysis_options import AnalysisOptions

    given = {
        "frame_interval": "2min",
        "length_unit": "um",
        "radius": "8um",
        "skip": "4min",
        "max_lag": 80,
        "n_bootstrap": 10,
        "seed": 2,
    }
    by_keywords = analyze_path(track_csv, tmp_path / "k", **given)
    options = AnalysisOptions.from_overrides(given)
    by_object = analyze_path(track_csv, tmp_path / "o", options)
    assert by_object == by_keywords
    assert by_object["input"]["max_lag_frames"] == 80 and by_object["input"]["seed"] == 2
    assert pd.read_csv(tmp_path / "o" / "msd.csv")["lag_frames"].max() == 80  # of 117
    saved = strict_json(tmp_path / "o" / "summary.json")
    assert AnalysisOptions.from_dict(saved["options"]) == options
    # Keywords replace the object's fields.
    other = analyze_path(track_csv, tmp_path / "m", options, seed=5)
    assert other["options"]["seed"] == 5 and other["input"]["seed"] == 5


@pytest.mark.parametrize(
    ("keywords", "message"),
    [
        ({"n_bootstrap": -1}, "n_bootstrap: -1 out of range"),
        ({"min_track_length": "ten"}, "min_track_length: expected an integer"),
        ({"duplicates": "last"}, "duplicates: 'last' is not one of error, first, mean"),
        ({"remove_drift": "no"}, "remove_drift: expected true or false"),
        ({"radius": "8s"}, "radius: '8s' is not a length"),
        ({"g_r_max": 0}, "g_r_max: 0.0 must be > 0"),
        ({"formats": "gif"}, "formats: 'gif' is not one of"),
    ],
)
def test_a_bad_option_is_one_line_naming_it(tmp_path, track_csv, keywords, message):
    with pytest.raises(UserError) as exc:
        analyze_path(track_csv, tmp_path / "o", frame_interval="2min", **keywords)
    assert str(exc.value).startswith(message), str(exc.value)
    assert not (tmp_path / "o").exists()


def test_an_unknown_keyword_is_a_type_error(tmp_path, track_csv):
    with pytest.raises(TypeError, match="unexpected keyword argument 'n_boot'"):
        analyze_path(track_csv, tmp_path / "o", n_boot=3)


def test_the_default_track_length_is_the_readers():
    from activetissue.io.tracks import DEFAULT_MIN_TRACK_LENGTH
    from activetissue.pipelines.analysis_options import MIN_TRACK_LENGTH, AnalysisOptions

    assert MIN_TRACK_LENGTH == DEFAULT_MIN_TRACK_LENGTH
    assert AnalysisOptions().min_track_length == DEFAULT_MIN_TRACK_LENGTH


def test_the_estimator_defaults_are_the_analysis():
    from activetissue.analysis.dynamics import DiffusiveWindow
    from activetissue.analysis.glassy_options import DIFFUSIVE_WINDOW
    from activetissue.pipelines import analysis_options as ao

    assert DIFFUSIVE_WINDOW == DiffusiveWindow().to_dict()
    assert ao.AnalysisOptions().diffusive_window() == DiffusiveWindow()


def test_the_estimator_and_its_window_are_options(tmp_path, track_csv):
    common = dict(frame_interval="2min", length_unit="um", radius="8um", n_bootstrap=0)
    paper = analyze_path(track_csv, tmp_path / "p", estimator="paper", **common)
    assert paper["window"]["estimator"] == "paper"
    assert paper["D"]["value"] == paper["D_paper"]["value"]
    assert paper["options"]["estimator"] == "paper"
    narrow = analyze_path(track_csv, tmp_path / "n", diffusive_max_lag_fraction=0.2, **common)
    # 238 min of tracks: by a fifth of them (48 min) the cells have barely moved one radius.
    assert narrow["D"]["resolved"] is False and "less than 1 R" in narrow["D"]["reason"]
    assert narrow["window"]["rule"]["max_lag_fraction"] == 0.2
    with pytest.raises(UserError, match="diffusive_max_lag_tc"):
        analyze_path(track_csv, tmp_path / "x", diffusive_max_lag_tc=2.0, **common)
