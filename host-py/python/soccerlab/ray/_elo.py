"""Elo ratings on Ray: ``soccerlab pen elo``'s games as Ray tasks, its tables applied in game order."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import ray

from .._core import (
    PenEloIncremental,
    pen_elo_apply,
    pen_elo_jobs,
    pen_elo_play,
)


def _rating_settings(rating: Mapping[str, Any]) -> dict:
    """A league actor's rating settings with their defaults (``LeagueActorImpl``), checked:
    unknown keys, a pool of fewer than two players or an unknown agent are errors."""
    known = {"pool", "pool_games", "games", "seed", "cap", "preset", "tag", "tasks", "cpus"}
    unknown = sorted(set(rating) - known)
    if unknown:
        raise ValueError(f"unknown rating settings {unknown} (known: {sorted(known)})")
    r = dict(pool=["atul", "random", "dummy"], pool_games=100, games=100, seed=1, cap=500,
             preset="default", tag=0xE10, tasks=2, cpus=0)
    r.update(rating)
    if len(r["pool"]) < 2:
        raise ValueError("the rating pool needs at least two players")
    for key in ["pool_games", "games", "cap", "tasks"]:
        if not isinstance(r[key], int) or r[key] < 1:
            raise ValueError(f"rating {key} must be a positive integer, got {r[key]!r}")
    if not isinstance(r["cpus"], (int, float)) or r["cpus"] < 0:
        raise ValueError(f"rating cpus must be a number >= 0, got {r['cpus']!r}")
    # Every agent is loaded once here, before any game starts.
    pen_elo_play(r["pool"], [], preset=r["preset"], cap=r["cap"])
    return r


@ray.remote
def _elo_games(specs: list, jobs: list, preset: str, cap: int) -> list[float]:
    """A Ray task: plays a slice of a tournament's games (each depends only on its job)."""
    return pen_elo_play(specs, jobs, preset=preset, cap=cap)


def _submit_games(specs: list, jobs: list, preset: str, cap: int, tasks: int,
                  cpus: float = 1) -> list:
    """``jobs`` cut into at most ``tasks`` slices in order, each a ``_elo_games`` task asking
    for ``cpus`` CPUs; the tasks' references in slice order."""
    if not isinstance(tasks, int) or tasks < 1:
        raise ValueError(f"tasks must be a positive integer, got {tasks!r}")
    size = max(1, -(-len(jobs) // tasks))
    task = _elo_games.options(num_cpus=cpus)
    return [task.remote(specs, jobs[i : i + size], preset, cap)
            for i in range(0, len(jobs), size)]


@ray.remote
class EloTable:
    """The Elo table of a pool in one actor: results arrive in any order, keyed by the index
    of their slice, and are applied in game order once every slice is in (Elo's sequential
    updates depend on the order, so the table, not the tasks, fixes it)."""

    def __init__(self, players: int, jobs: list):
        self.players, self.jobs = players, jobs
        self.parts: dict[int, list[float]] = {}
        self.ratings: list[float] | None = None

    def put(self, part: int, scores: list[float]) -> None:
        self.parts[part] = scores

    def rate(self, parts: int) -> list[float]:
        missing = [p for p in range(parts) if p not in self.parts]
        if missing:
            raise ValueError(f"results of game slices {missing} have not arrived")
        scores = [v for p in range(parts) for v in self.parts[p]]
        self.ratings = pen_elo_apply(self.players, self.jobs, scores)
        return self.ratings


def elo_pool(
    specs: list[str],
    *,
    pool_games: int = 100,
    seed: int = 1,
    preset: str = "default",
    cap: int = 500,
    tasks: int = 4,
) -> list[float]:
    """The ratings of the pool ``specs`` (``atul``, ``random``, ``dummy``, ``net:FILE``,
    ``sample:FILE``; the first is pinned at 1,500) after ``soccerlab pen elo``'s round robin
    (``pool_games`` per pair, sides alternating, cut at ``cap`` ticks, K 16): its games cut
    into ``tasks`` slices played as Ray tasks, the results applied in game order by one
    ``EloTable`` actor. The same numbers as ``pen elo --pool-games N --seed S`` prints in
    ``pool.csv`` for the same players (tested). Ray must be initialised."""
    if not ray.is_initialized():
        raise ValueError("Ray is not initialised: call ray.init(...) first")
    if len(specs) < 2:
        raise ValueError("a pool needs at least two players")
    if not isinstance(tasks, int) or tasks < 1:
        raise ValueError(f"tasks must be a positive integer, got {tasks!r}")
    # Every agent is checked here, before any task starts.
    pen_elo_play(specs, [], preset=preset, cap=cap)
    jobs = pen_elo_jobs(len(specs), pool_games, seed)
    table = EloTable.remote(len(specs), jobs)
    refs = {ref: k for k, ref in enumerate(_submit_games(specs, jobs, preset, cap, tasks))}
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        ray.get(table.put.remote(refs[done[0]], ray.get(done[0])))
    return ray.get(table.rate.remote(len(refs)))


def run_policies(folder: str) -> list[tuple[int, bytes]]:
    """A ``pen train`` run folder's saved policies (``policies/step-N.slpol``) in training
    order, as ``(steps, file bytes)``."""
    import os
    import re

    pdir = os.path.join(folder, "policies")
    if not os.path.isdir(pdir):
        raise ValueError(f"{pdir} does not exist (is {folder} a pen train run folder?)")
    out = []
    for name in os.listdir(pdir):
        m = re.fullmatch(r"step-(\d+)\.slpol", name)
        if m:
            with open(os.path.join(pdir, name), "rb") as f:
                out.append((int(m.group(1)), f.read()))
    if not out:
        raise ValueError(f"{pdir} holds no saved policies (step-N.slpol)")
    return sorted(out, key=lambda p: p[0])


def elo_runs(
    runs: list[str],
    *,
    pool: list[str] | None = None,
    pool_games: int = 100,
    games: int = 100,
    seed: int = 1,
    preset: str = "default",
    cap: int = 500,
    tasks: int = 4,
) -> dict:
    """``soccerlab pen elo RUN...`` on Ray: the pool's round robin (``pool``, default atul,
    random, dummy; the first pinned at 1,500), then every run's saved policies rated
    incrementally against it, run after run (the k-th with ``pen elo``'s tag 0xE10 + k). All
    games are Ray tasks started at once (a game depends only on its job); the results are
    applied in ``pen elo``'s order in this process. Returns ``pool`` (name: rating after the
    round robin) and ``runs`` (per run, ``steps``, ``rating``, ``score`` per policy): the
    numbers of ``pen elo``'s ``pool.csv`` and ``ratings.csv`` (tested). The policies travel
    as bytes, so the tasks need no shared file system."""
    if not ray.is_initialized():
        raise ValueError("Ray is not initialised: call ray.init(...) first")
    r = _rating_settings(dict(pool=pool or ["atul", "random", "dummy"], pool_games=pool_games,
                              games=games, seed=seed, preset=preset, cap=cap, tasks=tasks))
    policies = [run_policies(folder) for folder in runs]
    names = list(r["pool"])
    pool_jobs = pen_elo_jobs(len(names), pool_games, seed)
    pool_refs = _submit_games(names, pool_jobs, preset, cap, tasks)
    # Every policy's games drawn and started now; applied below in order.
    work = []
    for k, pols in enumerate(policies):
        inc = PenEloIncremental([0.0] * len(names), games, seed, 0xE10 + k)
        for steps, file in pols:
            jobs = inc.jobs()
            work.append((k, steps, jobs, _submit_games(names + [file], jobs, preset, cap, tasks)))
    scores = [v for part in ray.get(pool_refs) for v in part]
    ratings = pen_elo_apply(len(names), pool_jobs, scores)
    out = {"pool": dict(zip(names, ratings)), "runs": [[] for _ in runs]}
    now, current, inc = ratings, None, None
    for k, steps, jobs, refs in work:
        if k != current:
            # A run starts from the pool's ratings as the runs before it left them, as in
            # `pen elo`; its games were drawn above with the same seed and tag.
            if inc is not None:
                now = inc.pool
            current, inc = k, PenEloIncremental(now, games, seed, 0xE10 + k)
        if inc.jobs() != jobs:
            raise RuntimeError("a policy's games were drawn differently twice (a bug)")
        rating, score = inc.apply(steps, jobs, [v for part in ray.get(refs) for v in part])
        out["runs"][k].append({"steps": steps, "rating": rating, "score": score})
    return out
