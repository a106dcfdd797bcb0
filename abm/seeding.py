"""Seeds: one helper that turns any seed into a ``numpy.random.SeedSequence``,
and children at fixed spawn-key paths (DESIGN.md section 4).

Every stochastic entry point of the toolkit takes one ``seed`` argument and
passes it through :func:`as_seed_sequence` (scikit-learn's habit); every
random stream below it is a :func:`child` at a documented key path, so a
result does not depend on process, worker count or call order. No numba
here: the GA and the analysis import this without compiling anything.
"""

from __future__ import annotations

import numpy as np

__all__ = ["as_seed_sequence", "child"]


def as_seed_sequence(seed) -> np.random.SeedSequence:
    """Normalise a seed (None, a non-negative int, or a SeedSequence) to a SeedSequence."""
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if seed is None:
        return np.random.SeedSequence()
    if isinstance(seed, (bool, float)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return np.random.SeedSequence(int(seed))


def child(ss: np.random.SeedSequence, *keys: int) -> np.random.SeedSequence:
    """The child of ``ss`` at spawn-key path ``keys``, without mutating ``ss``.

    ``child(ss, k)`` equals the k-th SeedSequence that ``ss.spawn`` would
    give, but the result does not depend on how often spawn was called.
    """
    return np.random.SeedSequence(
        entropy=ss.entropy, spawn_key=tuple(ss.spawn_key) + tuple(int(k) for k in keys),
        pool_size=ss.pool_size,
    )
