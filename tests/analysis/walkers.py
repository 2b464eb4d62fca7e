"""Synthetic walkers with known statistics, shared by the analysis tests."""

import numpy as np


def caged_walkers(
    n: int,
    t: int,
    *,
    cage: float = 0.1,
    stiffness: float = 0.5,
    rate: float = 1e-3,
    jump: float = 2.0,
    seed: int = 0,
) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Walkers in harmonic traps whose centres hop by ``jump`` at rate ``rate`` per frame.

    Per frame x ← x − stiffness (x − c) + noise, with the noise chosen so that the stationary
    spread in a trap is ``cage`` per coordinate. Returns positions (n, t, 3) and the planted
    hops as (walker, frame) pairs.
    """
    rng = np.random.default_rng(seed)
    noise = cage * np.sqrt(2 * stiffness - stiffness**2)
    centre = np.zeros((n, 3))
    x = rng.normal(0.0, cage, (n, 3))
    pos = np.empty((n, t, 3))
    hops = []
    for k in range(t):
        hop = rng.random(n) < rate
        if hop.any():
            u = rng.normal(size=(int(hop.sum()), 3))
            centre[hop] += jump * u / np.linalg.norm(u, axis=1, keepdims=True)
            hops.extend((int(i), k) for i in np.flatnonzero(hop))
        x = x - stiffness * (x - centre) + rng.normal(0.0, noise, (n, 3))
        pos[:, k] = x
    return pos, hops


def caged_alpha2(lag: np.ndarray, *, cage: float, rate: float, jump: float) -> np.ndarray:
    """α₂(t) of Gaussian cage noise plus Poisson hops of fixed length (lags ≫ relaxation).

    With g = 6 cage² the cage part of ⟨Δr²⟩ and μ = rate·t hops on average,
    ⟨Δr²⟩ = g + μ ℓ² and ⟨Δr⁴⟩ = 5/3 (g + μ ℓ²)² + μ ℓ⁴, so
    α₂ = 3/5 μ ℓ⁴ / (g + μ ℓ²)², largest at μ = g / ℓ².
    """
    g = 6 * cage**2
    mu = rate * np.asarray(lag, dtype=np.float64)
    return 0.6 * mu * jump**4 / (g + mu * jump**2) ** 2
