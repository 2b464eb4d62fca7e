"""Synthetic microscopy: geometry, the stated SNR, bleaching, attenuation, seeds, bad input."""

import numpy as np
import pytest

from activetissue.errors import UserError
from activetissue.imaging.render import (
    RenderSettings,
    fit_volume,
    iter_render,
    render_signal,
    render_stack,
)

VOXEL = (0.86, 0.86, 4.0)


def test_a_nucleus_peaks_at_its_position_with_the_stated_amplitude():
    s = RenderSettings(voxel_size=VOXEL, snr=10, background=100, read_noise=5)
    centre = np.array([[20 * 0.86, 15 * 0.86, 3 * 4.0]])  # the centre of voxel (3, 15, 20)
    signal = render_signal(centre, (7, 32, 40), s)
    assert np.unravel_index(np.argmax(signal), signal.shape) == (3, 15, 20)
    assert signal.max() == pytest.approx(s.peak, rel=1e-5)
    assert s.peak == pytest.approx(10 * np.sqrt(100 + 25))
    # anisotropic: the blob is wider along z (PSF) in µm, narrower in voxels
    sx, _, sz = s.sigma
    assert sz > sx
    # total signal = peak × the Gaussian's volume in voxels (within the voxel averaging)
    volume = np.prod([np.sqrt(2 * np.pi) * sg / v for sg, v in zip(s.sigma, VOXEL, strict=True)])
    norm = np.prod(
        [
            float(np.mean(np.exp(-0.5 * (np.linspace(-0.5, 0.5, 2001) * v / sg) ** 2)))
            for sg, v in zip(s.sigma, VOXEL, strict=True)
        ]
    )
    assert signal.sum() == pytest.approx(s.peak * volume / norm, rel=1e-3)


def test_noise_and_snr_as_stated():
    s = RenderSettings(voxel_size=VOXEL, snr=5, background=200, read_noise=10, offset=100)
    pos = np.array([[[30 * 0.86, 30 * 0.86, 4 * 4.0]]])
    stack = render_stack(pos, (9, 61, 61), s, seed=3)[0].astype(float)
    corner = stack[:, :10, :10]
    assert corner.mean() == pytest.approx(100 + 200, abs=2)
    assert corner.std() == pytest.approx(np.sqrt(200 + 100), rel=0.1)
    assert stack[4, 30, 30] - corner.mean() == pytest.approx(s.peak, abs=4 * corner.std())


def test_bleaching_and_attenuation():
    s = RenderSettings(voxel_size=VOXEL, snr=20, bleaching=0.1, brightness_spread=0)
    pos = np.repeat(np.array([[[10 * 0.86, 10 * 0.86, 2 * 4.0]]]), 4, axis=0)
    stack = render_stack(pos, (5, 21, 21), s, seed=0, frames=[0, 3]).astype(float)
    ratio = (stack[1, 2, 10, 10] - 100 - 100) / (stack[0, 2, 10, 10] - 100 - 100)
    assert ratio == pytest.approx(0.9**3, abs=0.1)
    deep = RenderSettings(voxel_size=VOXEL, attenuation_length=8.0, brightness_spread=0)
    top = render_signal(np.array([[8.6, 8.6, 0.0]]), (5, 21, 21), deep)
    assert top.max() == pytest.approx(deep.peak)  # render_signal itself has no attenuation
    frames = list(
        iter_render(np.array([[[8.6, 8.6, 0.0], [8.6, 8.6, 16.0]]]), (5, 21, 21), deep, seed=0)
    )
    img = frames[0].astype(float) - 200
    assert img[4, 10, 10] / img[0, 10, 10] == pytest.approx(np.exp(-16 / 8), rel=0.2)


def test_seeded_and_independent_of_the_frame_subset():
    rng = np.random.default_rng(0)
    pos = rng.uniform(5, 25, size=(4, 6, 3))
    s = RenderSettings(voxel_size=(1, 1, 2))
    full = render_stack(pos, (16, 30, 30), s, seed=7)
    again = render_stack(pos, (16, 30, 30), s, seed=7)
    part = render_stack(pos, (16, 30, 30), s, seed=7, frames=[2, 3])
    other = render_stack(pos, (16, 30, 30), s, seed=8)
    assert full.dtype == np.uint16 and full.shape == (4, 16, 30, 30)
    np.testing.assert_array_equal(full, again)
    np.testing.assert_array_equal(full[2:], part)
    assert not np.array_equal(full, other)


def test_fit_volume_margin_and_centring():
    pos = np.array([[[-10.0, 0.0, 5.0], [10.0, 4.0, -5.0]]])
    shifted, shape, offset = fit_volume(pos, (1.0, 1.0, 2.0), margin=3.0)
    lo = shifted.reshape(-1, 3).min(axis=0)
    hi = shifted.reshape(-1, 3).max(axis=0)
    np.testing.assert_allclose(lo, 3.0)
    extent = (np.array(shape[::-1]) - 1) * np.array([1.0, 1.0, 2.0])
    assert np.all(extent - hi >= 3.0 - 1e-9)
    np.testing.assert_allclose(shifted - pos, np.broadcast_to(offset, pos.shape))
    centred, shape2, _ = fit_volume(pos, (1.0, 1.0, 2.0), margin=0, shape=(20, 40, 50))
    assert shape2 == (20, 40, 50)
    mid = 0.5 * (centred.reshape(-1, 3).min(axis=0) + centred.reshape(-1, 3).max(axis=0))
    np.testing.assert_allclose(mid, [24.5, 19.5, 19.0])


def test_nuclei_outside_the_stack_and_nan_are_skipped():
    s = RenderSettings(voxel_size=(1, 1, 1))
    sig = render_signal(np.array([[-50.0, 5, 5], [np.nan, 1, 1]]), (8, 8, 8), s)
    assert sig.max() == 0


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("snr", 0),
        ("bleaching", 1.0),
        ("voxel_size", (1, 1)),
        ("attenuation_length", -1),
        ("nucleus_sigma", float("nan")),
    ],
)
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(UserError, match=field):
        RenderSettings(**{field: value})


def test_bad_positions_and_frames():
    s = RenderSettings()
    with pytest.raises(UserError, match="positions"):
        render_stack(np.zeros((3, 3)), (4, 4, 4), s, seed=0)
    with pytest.raises(UserError, match="frames"):
        render_stack(np.zeros((2, 1, 3)), (4, 8, 8), s, seed=0, frames=[2])
