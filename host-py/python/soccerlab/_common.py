"""What the Gymnasium and PettingZoo faces share: spaces, render modes, episode seeds."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ._core import Env, derive_seed

RENDER_MODES = ["ansi"]


def check_render_mode(render_mode: str | None) -> str | None:
    if render_mode not in (None, *RENDER_MODES):
        raise ValueError(f"render_mode {render_mode!r} not supported (known: ansi)")
    return render_mode


def observation_space(core: Env) -> spaces.Box:
    """The core's proven bounds where it has them, else ``Box(-inf, inf)``."""
    bounds = core.observation_bounds
    if bounds is None:
        n = core.observation_len
        return spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
    low, high = (np.asarray(b, dtype=np.float32) for b in bounds)
    return spaces.Box(low, high, dtype=np.float32)


class EpisodeSeeds:
    """``reset(seed=s)`` starts from ``s``; each reset without a seed continues with
    ``derive_seed(s, k)`` for the k-th following episode, so a run is reproducible from its
    first seed alone."""

    def __init__(self) -> None:
        self._seed, self._episode = 0, 0

    def next(self, seed: int | None) -> int:
        if seed is not None:
            self._seed, self._episode = int(seed), 0
            return self._seed
        self._episode += 1
        return derive_seed(self._seed, self._episode)
