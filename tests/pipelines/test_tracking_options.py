"""TrackingOptions: units read at validation, overrides, one-line errors, and track_movie's
two call forms (keywords, or an options object) giving the same tracks."""

import json

import pandas as pd
import pytest

from activetissue.errors import UserError
from activetissue.pipelines.render import render_trajectory
from activetissue.pipelines.track import track_movie
from activetissue.pipelines.tracking_options import TrackingOptions
from tests.pipelines.test_track import jiggled_trajectory


def test_lengths_and_times_are_read_into_um_and_min_and_round_trip():
    opts = TrackingOptions.from_overrides(
        {
            "diameter": "8,8,12um",
            "separation": "0.006mm",
            "search_range": "5um",
            "expected_step": 2,
            "voxel_size": "0.86,0.86,4",
            "frame_interval": "120s",
            "minmass": 250,
        }
    )
    assert opts.diameter == (8.0, 8.0, 12.0)
    assert opts.separation == pytest.approx(6.0)
    assert opts.search_range == 5.0 and opts.expected_step == 2.0
    assert opts.voxel_size == (0.86, 0.86, 4.0)
    assert opts.frame_interval == pytest.approx(2.0)  # min
    assert opts.minmass == 250.0 and isinstance(opts.minmass, float)
    record = json.loads(json.dumps(opts.to_dict()))
    assert record["diameter"] == [8.0, 8.0, 12.0] and record["memory"] == 2
    assert TrackingOptions.from_dict(record) == opts
    assert opts.validate() == opts  # validating again changes nothing
    assert TrackingOptions.from_overrides({"diameter": "8um"}).diameter == 8.0


def test_set_texts_are_read_as_toml():
    opts = TrackingOptions.from_overrides(
        [
            "diameter=8,8,12um",
            "voxel_size=[0.86, 0.86, 4]",
            "memory=1",
            "aggregate=false",
            "edges=true",
            "refine=com",
            "threshold=12.5",
            "axes=TZYX",
            "channel=1",
        ]
    )
    assert opts.diameter == (8.0, 8.0, 12.0) and opts.voxel_size == (0.86, 0.86, 4.0)
    assert opts.memory == 1 and opts.aggregate is False and opts.edges is True
    assert opts.refine == "com" and opts.threshold == 12.5
    assert opts.axes == "TZYX" and opts.channel == 1
    base = TrackingOptions.from_overrides({"diameter": 10, "memory": 0})
    again = TrackingOptions.from_overrides(["search_range=6um"], base=base)
    assert (again.diameter, again.memory, again.search_range) == (10.0, 0, 6.0)


def test_unknown_keys_are_one_line_errors_naming_the_key():
    with pytest.raises(UserError, match=r"^--set diamter: unknown key \(one of diameter,"):
        TrackingOptions.from_overrides(["diamter=8um"])
    with pytest.raises(UserError, match=r"^diamter: unknown option"):
        TrackingOptions.from_dict({"diameter": 8.0, "diamter": 8.0})
    assert TrackingOptions.from_dict({"diameter": 8.0, "later": 1}, strict=False).diameter == 8.0


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("diameter", None),
        ("diameter", "8,8"),
        ("diameter", "-8um"),
        ("separation", "8s"),
        ("minmass", -3),
        ("minmass", "a lot"),
        ("threshold", float("nan")),
        ("refine", "best"),
        ("aggregate", "yes"),
        ("edges", 2),
        ("search_range", "0um"),
        ("expected_step", "1,2,3"),
        ("memory", -1),
        ("memory", 1.5),
        ("voxel_size", "0.86,4"),
        ("frame_interval", "3um"),
        ("channel", -1),
        ("axes", ""),
    ],
)
def test_a_bad_value_is_a_one_line_error_naming_the_field(key, value):
    overrides = {"diameter": "8,8,12um", key: value}
    with pytest.raises(UserError) as info:
        TrackingOptions.from_overrides(overrides)
    message = str(info.value)
    assert message.startswith(f"{key}:") and "\n" not in message


def test_search_range_rules():
    def srange(**kw):
        return TrackingOptions.from_overrides({"diameter": "8,8,12", **kw}).search_range_um()

    assert srange() == (8.0, "the smallest diameter")
    assert srange(search_range="20um", expected_step=1) == (20.0, "given")
    assert srange(expected_step=2)[0] == pytest.approx(6.0)
    assert srange(expected_step=0.5)[0] == pytest.approx(4.0)  # at least half the diameter
    assert srange(expected_step=5)[0] == pytest.approx(8.0)  # at most the diameter
    assert "expected step 2 um" in srange(expected_step=2)[1]


@pytest.fixture(scope="module")
def small_movie(tmp_path_factory, small_droplet):
    """A 5-frame rendered movie of the shared droplet, moving a little between frames."""
    d = tmp_path_factory.mktemp("small_movie")
    gsd = jiggled_trajectory(d / "t.gsd", small_droplet, 5, seed=4)
    render_trajectory(gsd, d / "movie.tif", seed=2)
    return d / "movie.tif"


def _outputs(out):
    record = json.loads((out / "track.json").read_text())
    return pd.read_parquet(out / "tracks.parquet"), record


def test_keyword_call_and_options_call_give_the_same_tracks(small_movie, tmp_path):
    settings = dict(minmass=300.0, memory=1, search_range=6.0, refine="com", edges=False)
    track_movie(small_movie, tmp_path / "kw", diameter="8,8,12um", **settings)
    opts = TrackingOptions(diameter=(8.0, 8.0, 12.0), **settings)
    track_movie(small_movie, tmp_path / "opts", opts)
    kw_tracks, kw_record = _outputs(tmp_path / "kw")
    opt_tracks, opt_record = _outputs(tmp_path / "opts")
    pd.testing.assert_frame_equal(kw_tracks, opt_tracks)
    assert kw_record == opt_record
    assert TrackingOptions.from_dict(opt_record["options"]) == opts.validate()
    assert opt_record["detection"]["refine"] == "com"
    assert opt_record["detection"]["edge_filter"] is False
    assert opt_record["linking"]["search_range"] == {"value": 6.0, "unit": "um", "rule": "given"}
    # keywords given with an options object change those fields only
    track_movie(small_movie, tmp_path / "both", opts, memory=0)
    both = _outputs(tmp_path / "both")[1]
    assert both["options"] == {**opt_record["options"], "memory": 0}


def test_python_call_errors(small_movie, tmp_path):
    with pytest.raises(TypeError, match="diamter"):
        track_movie(small_movie, tmp_path / "a", diamter="8um")
    with pytest.raises(UserError, match=r"^diameter: required"):
        track_movie(small_movie, tmp_path / "a")
    with pytest.raises(UserError, match=r"^memory:"):
        track_movie(small_movie, tmp_path / "a", diameter="8,8,12um", memory=-1)
    assert not (tmp_path / "a").exists()
