"""PettingZoo parallel environments for the multi-agent settings of soccerlab.

``SoccerParallelEnv`` wraps any core environment; agents carry the names of the core's
environment spec:

- Grid Soccer: ``left_0 … left_{n-1}``, ``right_0 …`` (``soccerlab.pettingzoo.grid(preset=...,
  team_size=...)``); with ``opponent="hc"`` or ``"random"`` only the left team,
- Pen Football two-player: ``red``, ``blue`` (``soccerlab.pettingzoo.pen()``),
- the pitch: ``attacker_0 … attacker_3`` against the rule-based defence
  (``soccerlab.pettingzoo.pitch(...)``).

All agents act every step and the episode ends for all at once (the core's ``terminated`` /
``truncated``), so ``agents`` empties after the last step. Seeding as in ``soccerlab.gym``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ._common import RENDER_MODES, EpisodeSeeds, check_action, check_render_mode, observation_space
from ._core import Env


class SoccerParallelEnv(ParallelEnv):
    """A soccerlab environment as a PettingZoo ``ParallelEnv``."""

    metadata = {"render_modes": RENDER_MODES, "name": "soccerlab_v0"}

    def __init__(self, core: Env, render_mode: str | None = None):
        self.core = core
        self.render_mode = check_render_mode(render_mode)
        self.possible_agents = list(core.agent_names)
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        counts = core.action_counts
        self._action_spaces = {a: spaces.Discrete(counts[i]) for a, i in self._index.items()}
        self._seeds = EpisodeSeeds()
        self._observation_space = observation_space(core)

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_spaces[agent]

    def _observations(self) -> dict[str, np.ndarray]:
        all_obs = self.core.observe_all()
        return {a: all_obs[i] for a, i in self._index.items()}

    def reset(self, seed: int | None = None, options: dict | None = None):
        self.core.reset(self._seeds.next(seed))
        self.agents = list(self.possible_agents)
        digest = self.core.digest()
        return self._observations(), {a: {"digest": digest} for a in self.agents}

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise ValueError("the episode is over: call reset()")
        missing = [a for a in self.possible_agents if a not in actions]
        if missing:
            raise ValueError(f"no action for {missing}: every agent acts every step")
        extra = [a for a in actions if a not in self._index]
        if extra:
            raise ValueError(f"actions for unknown agents {extra!r} (agents: {self.possible_agents})")
        rewards, terminated, truncated = self.core.step(
            [check_action(actions[a], self._action_spaces[a].n, a) for a in self.possible_agents]
        )
        obs = self._observations()
        digest = self.core.digest()
        agents = self.agents
        rew = {a: float(rewards[self._index[a]]) for a in agents}
        term = {a: bool(terminated) for a in agents}
        trunc = {a: bool(truncated) for a in agents}
        infos = {a: {"digest": digest} for a in agents}
        if terminated or truncated:
            self.agents = []
        return obs, rew, term, trunc, infos

    def render(self):
        if self.render_mode == "ansi":
            return self.core.render()
        return None

    def close(self):
        pass


def grid(render_mode: str | None = None, **kwargs: Any) -> SoccerParallelEnv:
    """Grid Soccer (keyword arguments of ``soccerlab.Env.grid``)."""
    return SoccerParallelEnv(Env.grid(**kwargs), render_mode)


def pen(render_mode: str | None = None, **kwargs: Any) -> SoccerParallelEnv:
    """Two-player Pen Football (keyword arguments of ``soccerlab.Env.pen``)."""
    kwargs.setdefault("mode", "two_player")
    return SoccerParallelEnv(Env.pen(**kwargs), render_mode)


def pitch(render_mode: str | None = None, **kwargs: Any) -> SoccerParallelEnv:
    """The pitch's 4 attackers (keyword arguments of ``soccerlab.Env.pitch``)."""
    return SoccerParallelEnv(Env.pitch(**kwargs), render_mode)
