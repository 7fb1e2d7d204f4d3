"""Seeds for chains: one root ``SeedSequence``, children addressed by key."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["child_seed", "root_seed"]


def root_seed(seed: Any) -> np.random.SeedSequence:
    """The root ``SeedSequence`` of ``seed`` (an int, None or a SeedSequence).

    Generators are refused: their state would make results depend on what the caller
    drew before.
    """
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, np.random.Generator | np.random.RandomState):
        raise ValueError("seed: pass an int or a SeedSequence, not a generator")
    return np.random.SeedSequence(seed)


def child_seed(root: np.random.SeedSequence, key: int) -> np.random.SeedSequence:
    """Child ``key`` of ``root``, built directly rather than by ``root.spawn()`` so that
    it does not depend on how often ``root`` was spawned before."""
    return np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, key))
