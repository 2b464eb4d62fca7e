"""The renderer's options as one typed object: defaults, keywords and object agree."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from activetissue.errors import UserError
from activetissue.pipelines.render import render_trajectory
from activetissue.pipelines.render_options import RENDER_SETTINGS, RenderOptions


@pytest.fixture(scope="module")
def trajectory(tmp_path_factory):
    from activetissue.io.trajectory import TrajectoryWriter, make_frame

    rng = np.random.default_rng(0)
    start = rng.uniform(-3, 3, size=(30, 3))
    path = tmp_path_factory.mktemp("render") / "t.gsd"
    with TrajectoryWriter(path) as w:
        for k in range(4):
            moved = start + rng.normal(0, 0.05 * k, start.shape)
            w.append(make_frame(moved, np.ones(30), step=154 * k, time=1.54 * k))
    return path


def test_the_optics_defaults_are_those_of_the_render_settings():
    from activetissue.imaging.render import RenderSettings

    settings = {f.name: f.default for f in dataclasses.fields(RenderSettings)}
    options = RenderOptions()
    assert set(RENDER_SETTINGS) == set(settings) - {"voxel_size"}
    for name in (*RENDER_SETTINGS, "voxel_size"):
        assert getattr(options, name) == settings[name], name


def test_keywords_and_the_object_are_the_same_movie(trajectory, tmp_path):
    given = {"voxel_size": "1,1,3", "radius": "6um", "frames": "0:4:2", "snr": 8, "gain": 2.0}
    by_name = render_trajectory(trajectory, tmp_path / "a.tif", seed=3, **given)
    by_object = render_trajectory(trajectory, tmp_path / "b.tif", RenderOptions(**given), seed=3)
    assert {k: v for k, v in by_name.items() if k not in ("movie", "truth")} == {
        k: v for k, v in by_object.items() if k not in ("movie", "truth")
    }
    assert by_name["settings"]["snr"] == 8 and by_name["settings"]["gain"] == 2.0
    assert (tmp_path / "a.tif").read_bytes() == (tmp_path / "b.tif").read_bytes()
    with pytest.raises(TypeError, match="render_trajectory\\(\\) got an unexpected keyword"):
        render_trajectory(trajectory, tmp_path / "c.tif", brightness=3)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("voxel_size", "1,1", "voxel_size"),
        ("radius", -8, "radius"),
        ("frame_interval", "2um", "frame_interval"),
        ("shape", "10,10", "shape="),
        ("snr", 0, "snr: 0 must be > 0"),
        ("bleaching", 1.0, "bleaching: 1.0 out of range"),
        ("offset", 70000, "offset: 70000 out of range"),
        ("attenuation_length", 0, "attenuation_length: 0 must be > 0"),
    ],
)
def test_a_bad_value_names_its_field(key, value, message):
    with pytest.raises(UserError, match=message):
        RenderOptions.from_overrides({key: value})


def test_values_are_kept_as_given():
    opts = RenderOptions.from_overrides({"voxel_size": "0.5,0.5,2", "snr": 8, "radius": "6um"})
    assert (opts.voxel_size, opts.snr, opts.radius) == ("0.5,0.5,2", 8, "6um")


def test_the_render_options_import_no_numerics():
    code = (
        "import sys, activetissue.pipelines.render_options as o; o.RenderOptions(); "
        "print(sorted(m for m in ('numpy', 'pandas', 'scipy', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
