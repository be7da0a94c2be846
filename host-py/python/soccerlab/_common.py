"""What the Gymnasium and PettingZoo faces share: spaces, render modes, episode seeds."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from ._core import Env, episode_seed

RENDER_MODES = ["ansi"]


def check_render_mode(render_mode: str | None) -> str | None:
    if render_mode not in (None, *RENDER_MODES):
        raise ValueError(f"render_mode {render_mode!r} not supported (known: ansi)")
    return render_mode


def observation_space(core: Env) -> spaces.Box:
    """A ``Box`` of the bounds the core proves for every observation component."""
    low, high = (np.asarray(b, dtype=np.float32) for b in core.observation_bounds)
    return spaces.Box(low, high, dtype=np.float32)


def check_action(a: Any, n: int, who: str) -> int:
    """An action as the core's index: an integer (Python or NumPy) in ``0..n``; floats and
    other types are refused rather than truncated."""
    if isinstance(a, (bool, np.bool_)) or not isinstance(a, (int, np.integer)):
        if isinstance(a, np.ndarray) and a.shape == () and np.issubdtype(a.dtype, np.integer):
            a = int(a)
        else:
            raise ValueError(f"action {a!r} of {who} is not an integer")
    a = int(a)
    if not 0 <= a < n:
        raise ValueError(f"action {a} of {who} is out of range (0..{n})")
    return a


class EpisodeSeeds:
    """The core's seed rule: ``reset(seed=s)`` plays episode 0 of the sequence rooted at
    ``s`` (seeded ``s`` itself); each reset without a seed plays the next episode,
    ``episode_seed(s, k)``, so a run is reproducible from its first seed alone."""

    def __init__(self) -> None:
        self._seed, self._episode = 0, 0

    def next(self, seed: int | None) -> int:
        if seed is not None:
            self._seed, self._episode = int(seed), 0
        else:
            self._episode += 1
        return episode_seed(self._seed, self._episode)
