"""Gymnasium environments for the single-agent settings of soccerlab.

``SoccerEnv`` wraps any core environment with exactly one agent: Grid Soccer 1 v 1 against a
built-in player, Pen Football against a bot (``mode="versus"``), its drills and curriculum.
Registered ids:

- ``soccerlab/GridSoccer-v0`` (1 v 1 against ``opponent``: ``hc``, GSS's hand-coded agent, by
  default, or ``random``; ``preset`` ``paper`` (Desai 2015) by default, or ``gss``)
- ``soccerlab/PenVersus-v0``  (red against ``opponent``: ``atul`` by default, ``random``, ``dummy``)
- ``soccerlab/PenDrill-v0``   (``drill`` by name: block, block_nobounce, shoot_left, shoot_right,
  hit_left_wall, hit_right_wall, volley, prepare)
- ``soccerlab/PenCurriculum-v0``

``gymnasium.make("soccerlab/PenVersus-v0", opponent="random")`` passes keyword arguments on to
``soccerlab.Env.pen``. Multi-agent settings (Grid Soccer, two-player Pen Football, the pitch)
are in ``soccerlab.pettingzoo``.

Seeding: ``reset(seed=s)`` starts the core episode from ``s``; ``reset()`` without a seed
continues a seed sequence derived from the last explicit seed (``derive_seed(s, k)`` for the
k-th following episode), so a run is reproducible from its first seed alone.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from ._core import Env, derive_seed

IDS: dict[str, dict[str, Any]] = {
    "soccerlab/GridSoccer-v0": {"system": "grid", "opponent": "hc"},
    "soccerlab/PenVersus-v0": {"system": "pen", "mode": "versus"},
    "soccerlab/PenDrill-v0": {"system": "pen", "mode": "drill"},
    "soccerlab/PenCurriculum-v0": {"system": "pen", "mode": "curriculum"},
}


def make_core(system: str, **kwargs: Any) -> Env:
    """The core environment of ``system`` (``grid``, ``pen`` or ``pitch``)."""
    if system == "grid":
        return Env.grid(**kwargs)
    if system == "pen":
        return Env.pen(**kwargs)
    if system == "pitch":
        return Env.pitch(**kwargs)
    raise ValueError(f"unknown system {system!r} (known: grid, pen, pitch)")


class SoccerEnv(gymnasium.Env):
    """A one-agent soccerlab environment as a Gymnasium ``Env``.

    Observations are the core's float32 vector, in a ``Box`` of the core's proven bounds
    where it has them (Grid Soccer, Pen Football) and ``Box(-inf, inf)`` otherwise; actions
    ``Discrete(n)``.
    """

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, system: str = "pen", render_mode: str | None = None, **kwargs: Any):
        self.core = make_core(system, **kwargs)
        if self.core.agents != 1:
            raise ValueError(
                f"{system} with {kwargs} has {self.core.agents} agents: "
                "use soccerlab.pettingzoo for multi-agent settings"
            )
        if render_mode not in (None, "ansi"):
            raise ValueError(f"render_mode {render_mode!r} not supported (known: ansi)")
        self.render_mode = render_mode
        n = self.core.observation_len
        bounds = self.core.observation_bounds
        if bounds is None:
            self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        else:
            low, high = (np.asarray(b, dtype=np.float32) for b in bounds)
            self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Discrete(self.core.action_counts[0])
        self._seed = 0
        self._episode = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._seed, self._episode = int(seed), 0
        else:
            self._episode += 1
        core_seed = derive_seed(self._seed, self._episode) if self._episode else self._seed
        self.core.reset(core_seed)
        return self.core.observe(0), {"digest": self.core.digest()}

    def step(self, action):
        rewards, terminated, truncated = self.core.step([int(action)])
        obs = self.core.observe(0)
        return obs, float(rewards[0]), terminated, truncated, {"digest": self.core.digest()}

    def render(self):
        if self.render_mode == "ansi":
            return self.core.render()
        return None
