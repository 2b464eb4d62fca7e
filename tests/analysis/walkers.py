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
    ball: float | None = None,
) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Walkers in harmonic traps whose centres hop by ``jump`` at rate ``rate`` per frame.

    Per frame x ← x − stiffness (x − c) + noise, with the noise chosen so that the stationary
    spread in a trap is ``cage`` per coordinate. In free space the long-time diffusion
    constant is exactly rate·jump²/6 per frame. With ``ball`` the trap centres start uniform
    in a ball of that radius about the origin and a hop that would leave it is refused: a
    finite aggregate. Returns positions (n, t, 3) and the planted hops as (walker, frame)
    pairs (refused hops are not listed).
    """
    rng = np.random.default_rng(seed)
    noise = cage * np.sqrt(2 * stiffness - stiffness**2)
    centre = np.zeros((n, 3))
    if ball is not None:
        u = rng.normal(size=(n, 3))
        centre = ball * u / np.linalg.norm(u, axis=1, keepdims=True) * rng.random((n, 1)) ** (1 / 3)
    x = centre + rng.normal(0.0, cage, (n, 3))
    pos = np.empty((n, t, 3))
    hops = []
    for k in range(t):
        hop = rng.random(n) < rate
        if hop.any():
            u = rng.normal(size=(int(hop.sum()), 3))
            new = centre[hop] + jump * u / np.linalg.norm(u, axis=1, keepdims=True)
            which = np.flatnonzero(hop)
            if ball is not None:
                inside = np.linalg.norm(new, axis=1) <= ball
                which, new = which[inside], new[inside]
            centre[which] = new
            hops.extend((int(i), k) for i in which)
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
