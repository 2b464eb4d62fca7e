"""The one figure writer: a file named by its suffix, or a directory, a stem and formats."""

import hashlib

import numpy as np
import pytest

from activetissue.errors import UserError
from activetissue.plots import FORMATS, save_figure
from activetissue.plots.dynamics import plot_msd

LAG = np.arange(200.0) * 2.0
MSD = 6 * 0.2 * LAG + 1.0 - np.exp(-LAG / 4)


@pytest.fixture
def fig():
    return plot_msd(LAG, MSD, time_unit="s", length_unit="px")


def test_directory_stem_and_formats(tmp_path, fig):
    paths = save_figure(fig, tmp_path, "msd", ["png", "svg", ".PDF"])
    assert [p.name for p in paths] == ["msd.png", "msd.svg", "msd.pdf"]
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in paths[1].read_bytes()[:2000]
    assert paths[2].read_bytes()[:5] == b"%PDF-"
    assert all(p.stat().st_size > 3000 for p in paths)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["msd.pdf", "msd.png", "msd.svg"]
    with pytest.raises(UserError, match="format"):
        save_figure(fig, tmp_path, "msd", ["bmp"])
    assert set(FORMATS) == {"png", "svg", "pdf"}


def test_a_path_names_the_format(tmp_path, fig):
    (p,) = save_figure(fig, tmp_path / "a.b.png", dpi=50)
    assert p == tmp_path / "a.b.png" and p.read_bytes()[:4] == b"\x89PNG"
    (q,) = save_figure(fig, tmp_path, "a.b", ["png"], dpi=50)
    assert q == p  # a stem may hold a dot
    (r,) = save_figure(fig, tmp_path / "hi.png", dpi=100)  # the dpi is passed through
    assert r.stat().st_size > p.stat().st_size
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.b.png", "hi.png"]


def test_the_two_forms_write_the_same_bytes(tmp_path, fig):
    (tmp_path / "x").mkdir()
    (a,) = save_figure(fig, tmp_path / "x" / "f.png", dpi=80)
    (b,) = save_figure(fig, tmp_path, "f", dpi=80)
    assert hashlib.sha256(a.read_bytes()).digest() == hashlib.sha256(b.read_bytes()).digest()


def test_dpi_defaults_to_the_figure_s_own(tmp_path, fig):
    from matplotlib.image import imread

    (p,) = save_figure(fig, tmp_path / "own.png")
    h, w = imread(p).shape[:2]
    assert (w, h) == tuple(round(x * fig.dpi) for x in fig.get_size_inches())


def test_misuse_is_refused(tmp_path, fig):
    with pytest.raises(UserError, match="suffix"):
        save_figure(fig, tmp_path / "nosuffix")
    with pytest.raises(UserError, match="format"):
        save_figure(fig, tmp_path / "f.gif")
    with pytest.raises(TypeError, match="stem"):
        save_figure(fig, tmp_path / "f.png", formats=["svg"])
    assert not list(tmp_path.iterdir())
