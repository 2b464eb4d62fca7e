"""Slab surface tension from virial samples: the estimator and its block errors."""

import numpy as np
import pytest

from activetissue.analysis.tension import block_error, normal_minus_tangential, slab_tension
from activetissue.errors import UserError


def test_gamma_of_a_known_virial_and_its_profile():
    # W = diag(-a, -a, 0) in each of 4 bins: γ = (2·0 + 2a)/(4A) = a/(2A) per bin... summed.
    rng = np.random.default_rng(1)
    samples, bins, area, a = 200, 4, 25.0, 3.0
    w = np.zeros((samples, bins, 3, 3))
    w[:, :, 0, 0] = w[:, :, 1, 1] = -a
    w += 0.01 * rng.normal(size=w.shape)
    res = slab_tension(w, np.zeros_like(w), area, edges=np.linspace(-4, 4, bins + 1))
    assert res.value == pytest.approx(bins * a / (2 * area), rel=1e-3)
    assert res.contact == pytest.approx(res.value) and res.active == 0.0
    # γ = ½ Σ (P_N − P_T) Δz
    assert 0.5 * np.sum(res.stress_difference * 2.0) == pytest.approx(res.value, rel=1e-12)
    assert res.error < 1e-3


def test_contact_and_active_parts_add_up():
    rng = np.random.default_rng(2)
    c = rng.normal(size=(100, 3, 3, 3))
    a = rng.normal(size=(100, 3, 3, 3))
    res = slab_tension(c, a, 10.0)
    both = slab_tension(c + a, np.zeros_like(a), 10.0)
    assert res.contact + res.active == pytest.approx(res.value)
    assert both.value == pytest.approx(res.value)
    np.testing.assert_allclose(normal_minus_tangential(np.eye(3)), 0.0)


def test_block_error_covers_correlated_noise():
    # AR(1) noise with correlation time ~20 samples: the naive error is ~6x too small, the
    # block error is not (over many repetitions its z scores have unit spread).
    rng = np.random.default_rng(3)
    z = []
    for _ in range(300):
        e = rng.normal(size=4000)
        x = np.empty_like(e)
        x[0] = e[0]
        for k in range(1, len(e)):
            x[k] = 0.95 * x[k - 1] + e[k]
        m, s = block_error(x, 10)
        z.append(m / s)
    assert 0.75 < np.std(z) < 1.35
    with pytest.raises(UserError, match="samples"):
        block_error(np.ones(5))


def test_bad_shapes_are_refused():
    with pytest.raises(UserError, match="virial profiles"):
        slab_tension(np.zeros((10, 3, 3)), np.zeros((10, 3, 3)), 1.0)
    with pytest.raises(UserError, match="area"):
        slab_tension(np.zeros((30, 1, 3, 3)), np.zeros((30, 1, 3, 3)), 0.0)
