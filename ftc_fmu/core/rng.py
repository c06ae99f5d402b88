"""Seeded random number generators: one ``numpy.random.default_rng(seed)`` per random block."""

from __future__ import annotations

import numpy as np

from .errors import ParameterError

MAX_SEED = 2**63 - 1


def make_rng(seed: int, owner: str = "") -> np.random.Generator:
    """A PCG64 generator for ``seed`` (an integer in [0, 2**63 - 1]).

    The generator is part of the owning block's state: ``Block.get_state`` copies it, so a
    restored block draws the same numbers again.
    """
    if isinstance(seed, bool) or int(seed) != seed or not 0 <= seed <= MAX_SEED:
        where = f"{owner}.seed" if owner else "seed"
        raise ParameterError(f"{where} = {seed!r} is not allowed: expected an integer in [0, {MAX_SEED}]")
    return np.random.default_rng(int(seed))
