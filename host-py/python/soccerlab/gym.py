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

Seeding follows the core's one rule: ``reset(seed=s)`` plays the episode of seed ``s``;
``reset()`` without a seed plays the next episode of the sequence rooted at the last explicit
seed (``episode_seed(s, k)`` for the k-th following one), so a run is reproducible from its
first seed alone, and ``soccerlab.VecEnv`` copy 0 reset with ``s`` plays the same episodes.
"""

from __future__ import annotations

from typing import Any

import gymnasium
from gymnasium import spaces

from ._common import RENDER_MODES, EpisodeSeeds, check_action, check_render_mode, observation_space
from ._core import Env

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

    Observations are the core's float32 vector, in a ``Box`` of the bounds the core proves
    (its environment spec); actions ``Discrete(n)``; ``spec.max_episode_steps`` the core's
    longest episode.
    """

    metadata = {"render_modes": RENDER_MODES}

    def __init__(self, system: str = "pen", render_mode: str | None = None, **kwargs: Any):
        self.core = make_core(system, **kwargs)
        if self.core.agents != 1:
            raise ValueError(
                f"{system} with {kwargs} has {self.core.agents} agents: "
                "use soccerlab.pettingzoo for multi-agent settings"
            )
        self.render_mode = check_render_mode(render_mode)
        self.observation_space = observation_space(self.core)
        self.action_space = spaces.Discrete(self.core.action_counts[0])
        self._seeds = EpisodeSeeds()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.core.reset(self._seeds.next(seed))
        return self.core.observe(0), {"digest": self.core.digest()}

    def step(self, action):
        a = check_action(action, int(self.action_space.n), "the agent")
        rewards, terminated, truncated = self.core.step([a])
        obs = self.core.observe(0)
        return obs, float(rewards[0]), terminated, truncated, {"digest": self.core.digest()}

    def render(self):
        if self.render_mode == "ansi":
            return self.core.render()
        return None
