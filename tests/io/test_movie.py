"""4D movies: ImageJ and OME-TIFF metadata, folders of 3D stacks, atomic writing, bad input."""

import pickle

import numpy as np
import pytest
import tifffile

from activetissue.errors import UserError
from activetissue.io.movie import parse_interval, parse_lengths, read_movie, write_movie


def _movie(t=3, z=4, y=16, x=20, seed=0):
    rng = np.random.default_rng(seed)
    return rng.integers(0, 4000, size=(t, z, y, x), dtype=np.uint16)


def test_imagej_round_trip_keeps_data_voxel_size_and_interval(tmp_path):
    data = _movie()
    path = write_movie(tmp_path / "m.tif", data, voxel_size=(0.86, 0.86, 4.0), frame_interval=2.0)
    assert not list(tmp_path.glob(".*tmp"))  # the temporary file was renamed
    movie = read_movie(path)
    assert movie.shape == data.shape
    assert movie.voxel_size == pytest.approx((0.86, 0.86, 4.0), rel=1e-6)
    assert movie.frame_interval == pytest.approx(2.0)
    for t in range(3):
        np.testing.assert_array_equal(movie.frame(t), data[t])
    # picklable (worker processes open their own file)
    again = pickle.loads(pickle.dumps(movie))
    np.testing.assert_array_equal(again.frame(2), data[2])


def test_write_from_an_iterator_of_frames(tmp_path):
    data = _movie(t=4)
    write_movie(
        tmp_path / "m.tif",
        iter(data),
        voxel_size=(1, 1, 2),
        frame_interval=0.5,
        shape=data.shape,
    )
    movie = read_movie(tmp_path / "m.tif")
    np.testing.assert_array_equal(np.stack(list(movie.frames())), data)
    assert movie.frame_interval == pytest.approx(0.5)


def test_failed_write_leaves_no_file(tmp_path):
    def frames():
        yield np.zeros((2, 8, 8), np.uint16)
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError):
        write_movie(
            tmp_path / "m.tif", frames(), voxel_size=(1, 1, 1), frame_interval=1, shape=(3, 2, 8, 8)
        )
    assert list(tmp_path.iterdir()) == []


def test_ome_tiff_axes_units_and_channel(tmp_path):
    data = _movie(t=3, z=4)
    two = np.stack([data, data // 2 + 7], axis=2)  # T, Z, C, Y, X
    path = tmp_path / "m.ome.tif"
    tifffile.imwrite(
        path,
        two,
        metadata={
            "axes": "TZCYX",
            "PhysicalSizeX": 860.0,
            "PhysicalSizeXUnit": "nm",
            "PhysicalSizeY": 0.86,
            "PhysicalSizeZ": 4.0,
            "TimeIncrement": 120.0,
            "TimeIncrementUnit": "s",
        },
    )
    with pytest.raises(UserError, match="2 channels"):
        read_movie(path)
    movie = read_movie(path, channel=1)
    assert movie.shape == data.shape
    assert movie.voxel_size == pytest.approx((0.86, 0.86, 4.0))
    assert movie.frame_interval == pytest.approx(2.0)
    np.testing.assert_array_equal(movie.frame(2), data[2] // 2 + 7)
    with pytest.raises(UserError, match="channel=5"):
        read_movie(path, channel=5)


def test_user_values_override_metadata_with_a_note(tmp_path):
    path = write_movie(tmp_path / "m.tif", _movie(), voxel_size=(1, 1, 3), frame_interval=1.0)
    movie = read_movie(path, voxel_size=(0.5, 0.5, 2), frame_interval=3.0)
    assert movie.voxel_size == (0.5, 0.5, 2.0)
    assert movie.frame_interval == 3.0
    assert any("voxel size" in n for n in movie.notes)
    assert any("frame interval" in n for n in movie.notes)


def test_plain_tiff_needs_axes_and_has_no_voxel_size(tmp_path):
    data = _movie()
    tifffile.imwrite(tmp_path / "p.tif", data, photometric="minisblack")
    with pytest.raises(UserError, match="axes"):
        read_movie(tmp_path / "p.tif")
    movie = read_movie(tmp_path / "p.tif", axes="TZYX")
    assert movie.voxel_size is None and movie.frame_interval is None
    np.testing.assert_array_equal(movie.frame(1), data[1])
    with pytest.raises(UserError, match="axes='TZY'"):
        read_movie(tmp_path / "p.tif", axes="TZY")


def test_folder_and_glob_in_natural_order(tmp_path):
    data = _movie(t=11, z=3, y=8, x=9)
    folder = tmp_path / "stacks"
    folder.mkdir()
    for t in range(11):
        tifffile.imwrite(
            folder / f"t{t}.tif",
            data[t],
            imagej=True,
            resolution=(1 / 0.5, 1 / 0.5),
            metadata={"axes": "ZYX", "spacing": 2.0, "unit": "um"},
        )
    movie = read_movie(folder)
    assert movie.shape == data.shape
    assert movie.voxel_size == pytest.approx((0.5, 0.5, 2.0))
    assert movie.frame_interval is None
    np.testing.assert_array_equal(movie.frame(10), data[10])  # t10 after t9, not after t1
    np.testing.assert_array_equal(movie.frame(2), data[2])
    by_glob = read_movie(str(folder / "t1*.tif"))
    assert by_glob.n_frames == 2  # t1, t10
    np.testing.assert_array_equal(by_glob.frame(1), data[10])


def test_folder_of_plain_3d_tiffs_reads_pages_as_z(tmp_path):
    data = _movie(t=2, z=5, y=8, x=8)
    for t in range(2):
        tifffile.imwrite(tmp_path / f"frame_{t:03d}.tif", data[t], photometric="minisblack")
    movie = read_movie(tmp_path)
    assert movie.shape == data.shape
    np.testing.assert_array_equal(movie.frame(1), data[1])


def test_folder_files_must_agree_in_shape(tmp_path):
    tifffile.imwrite(tmp_path / "a1.tif", np.zeros((3, 8, 8), np.uint16), photometric="minisblack")
    tifffile.imwrite(tmp_path / "a2.tif", np.zeros((4, 8, 8), np.uint16), photometric="minisblack")
    with pytest.raises(UserError, match=r"a2\.tif: stack shape"):
        read_movie(tmp_path)


@pytest.mark.parametrize(
    ("shape", "axes", "message"),
    [
        ((4, 16, 20), "ZYX", "single 3D stack"),
        ((3, 16, 20), "TYX", "2D movie"),
        ((16, 20), "YX", "2D image"),
    ],
)
def test_not_4d_is_a_user_error(tmp_path, shape, axes, message):
    path = tmp_path / "x.tif"
    tifffile.imwrite(path, np.ones(shape, np.uint16), imagej=True, metadata={"axes": axes})
    with pytest.raises(UserError, match=message):
        read_movie(path)


def test_missing_or_unreadable_input(tmp_path):
    with pytest.raises(UserError, match="no such file"):
        read_movie(tmp_path / "nope.tif")
    (tmp_path / "bad.tif").write_bytes(b"not a tiff")
    with pytest.raises(UserError, match="not a readable TIFF"):
        read_movie(tmp_path / "bad.tif")
    (tmp_path / "m.czi").write_bytes(b"")
    with pytest.raises(UserError, match="OME-TIFF"):
        read_movie(tmp_path / "m.czi")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(UserError, match=r"no \.tif"):
        read_movie(empty)


def test_parse_lengths_and_interval():
    assert parse_lengths("0.86,0.86,4", what="v") == (0.86, 0.86, 4.0)
    assert parse_lengths("860,860,4000nm", what="v") == pytest.approx((0.86, 0.86, 4.0))
    assert parse_lengths("8um", what="d", counts=(1, 3)) == (8.0,)
    assert parse_lengths((1, 2, 3), what="v") == (1.0, 2.0, 3.0)
    with pytest.raises(UserError, match="voxel_size: expected 3"):
        parse_lengths("1,2", what="voxel_size")
    with pytest.raises(UserError, match="voxel_size"):
        parse_lengths("1,0,2", what="voxel_size")
    with pytest.raises(UserError, match="voxel_size"):
        parse_lengths("1,1,2min", what="voxel_size")
    assert parse_interval("2min") == 2.0
    assert parse_interval("90s") == 1.5
    assert parse_interval(3) == 3.0
    with pytest.raises(UserError, match="frame_interval"):
        parse_interval("2um")
