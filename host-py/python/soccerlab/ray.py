"""Pen Football PPO on a Ray cluster, bit-identical to ``soccerlab pen train`` on one machine.

Why this shape: the determinism contract says a run's result depends on its configuration
and its number of *logical* workers, never on where they run. So the Ray driver keeps the
single-machine run's decomposition and only moves the logical workers: each rollout actor
(a Ray actor, on any node) owns a block of logical workers (``soccerlab.PenWorker``: their
environment copies and random streams, stepping in Rust); the learner
(``soccerlab.PenRun``, in the driver process) draws the league's opponents, sends the
frozen weights out once per update (one ``ray.put``), gathers the rollouts and merges them
in worker order, whatever order the actors finish in. A run of ``W`` logical workers on
``A`` actors therefore writes the same ``policy.slpol`` as ``soccerlab pen train --workers
W``, for every ``A``.

Faults: every rollout hands back its workers' environment state (bytes), and the learner
keeps it in the run state, as a checkpoint does. When an actor dies (a killed process, a lost
node) the driver starts a new one from the learner's copy of its workers' states and redoes
their rollouts; the run's result does not change. Ray's own actor restart is not used: it
would rerun the constructor and start the workers' games over.

``ray`` is an optional dependency (``pip install 'soccerlab[ray]'``); importing this module
without it raises ImportError with that hint. Only PPO with the MLP policy is split (the
feudal policy and REINFORCE run with the CLI); leagues (``recent``, ``pfsp``) are.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from typing import Any

try:
    import ray
except ImportError as e:  # pragma: no cover - exercised only without ray
    raise ImportError(
        "soccerlab.ray needs Ray: pip install 'soccerlab[ray]' (or pip install ray)"
    ) from e

from ._core import PenRun, PenWorker

__all__ = ["Driver", "RolloutActor", "train", "assign_workers"]


def _config_text(config: Mapping[str, Any] | str) -> str:
    if isinstance(config, str):
        return config
    if isinstance(config, Mapping):
        return json.dumps(dict(config))
    raise ValueError(
        f"config must be a dict of pen train's keys or its JSON text, not {type(config).__name__}"
    )


def assign_workers(workers: int, actors: int) -> list[list[int]]:
    """The logical workers each actor owns: contiguous blocks in worker order, as even as
    they divide (the first ``workers % actors`` actors take one more)."""
    if not isinstance(actors, int) or actors < 1:
        raise ValueError(f"actors must be a positive integer, got {actors!r}")
    if actors > workers:
        raise ValueError(
            f"{actors} actors for {workers} logical workers: an actor needs at least one worker "
            "(raise the run's workers, which changes its result, or use fewer actors)"
        )
    base, extra = divmod(workers, actors)
    blocks, start = [], 0
    for a in range(actors):
        n = base + (1 if a < extra else 0)
        blocks.append(list(range(start, start + n)))
        start += n
    return blocks


class RolloutActorImpl:
    """The body of a rollout actor: a block of logical workers of one run."""

    def __init__(self, config: str, states: Mapping[int, bytes | None]):
        self._workers = {
            w: PenWorker(config, w) if s is None else PenWorker(config, w, state=s)
            for w, s in states.items()
        }

    def collect(self, update: int, params, opponents: Mapping[int, Any]) -> list[dict]:
        """Every owned worker's rollout of ``update``, in worker order. ``params`` and the
        opponents' parameters arrive as object-store references (resolved here once)."""
        params = ray.get(params) if isinstance(params, ray.ObjectRef) else params
        out = []
        for w in sorted(self._workers):
            opp = opponents.get(w)
            if isinstance(opp, ray.ObjectRef):
                opp = ray.get(opp)
            out.append(self._workers[w].collect(update, params, opp))
        return out

    def node(self) -> str:
        """The node the actor runs on (for tests and reports)."""
        return ray.get_runtime_context().get_node_id()

    def pid(self) -> int:
        import os

        return os.getpid()


RolloutActor = ray.remote(max_restarts=0, max_task_retries=0)(RolloutActorImpl)


class Driver:
    """A Pen Football PPO run with its logical workers on ``actors`` Ray actors.

    ``config`` is ``pen train``'s configuration (a dict or JSON text; ``workers`` is the
    number of logical workers, which the result depends on), or ``run`` an existing
    ``PenRun`` (e.g. ``PenRun.load(folder)`` to continue a run). ``threads`` is the
    learner's (it never changes a bit). ``actor_options`` go to ``RolloutActor.options``
    (``num_cpus``, ``resources``, scheduling strategy). ``on_submitted(driver, update)`` is
    called after every update's rollouts are sent, before they are awaited (the fault test
    kills an actor there). ``max_restarts`` bounds how many dead actors one update replaces.
    """

    def __init__(
        self,
        config: Mapping[str, Any] | str | None = None,
        *,
        run: PenRun | None = None,
        actors: int = 2,
        threads: int = 1,
        actor_options: Mapping[str, Any] | None = None,
        on_submitted: Callable[[Driver, int], None] | None = None,
        max_restarts: int = 3,
    ):
        if (config is None) == (run is None):
            raise ValueError("give exactly one of config (a new run) and run (an existing PenRun)")
        if not ray.is_initialized():
            raise ValueError("Ray is not initialised: call ray.init(...) (or ray.init(address=...)) first")
        self.run = run if run is not None else PenRun(_config_text(config))
        self.config = self.run.config
        self.blocks = assign_workers(self.run.workers, actors)
        self.threads = threads
        self.actor_options = dict(actor_options or {"num_cpus": 1})
        self.on_submitted = on_submitted
        self.max_restarts = max_restarts
        self.restarts = 0
        self.rollout_seconds = 0.0
        self.learn_seconds = 0.0
        self.actors = [self._start(a) for a in range(len(self.blocks))]

    def _start(self, a: int):
        states = {w: self.run.worker_state(w) for w in self.blocks[a]}
        return RolloutActor.options(**self.actor_options).remote(self.config, states)

    def step(self) -> None:
        """One update: opponents drawn, weights out, rollouts in (redone where an actor
        died), the learner's update on the rollouts in worker order."""
        t0 = time.perf_counter()
        update = self.run.updates
        opponents = self.run.begin_update()
        params = ray.put(self.run.params())
        opp_refs = {w: (None if o is None else ray.put(o)) for w, o in enumerate(opponents)}

        def submit(a: int):
            mine = {w: opp_refs[w] for w in self.blocks[a]}
            return self.actors[a].collect.remote(update, params, mine)

        pending = {a: submit(a) for a in range(len(self.actors))}
        if self.on_submitted is not None:
            self.on_submitted(self, update)
        results: dict[int, list[dict]] = {}
        restarts_here = 0
        while pending:
            a, ref = next(iter(pending.items()))
            try:
                results[a] = ray.get(ref)
                del pending[a]
            except (ray.exceptions.RayActorError, ray.exceptions.ObjectLostError) as e:
                restarts_here += 1
                if restarts_here > self.max_restarts:
                    raise RuntimeError(
                        f"update {update}: rollout actors died {restarts_here} times; giving up"
                    ) from e
                # A new actor from the learner's copy of its workers' states: the rollout it
                # redoes is the lost one, bit for bit.
                self.restarts += 1
                self.actors[a] = self._start(a)
                pending[a] = submit(a)
        rollouts = [r for a in range(len(self.actors)) for r in results[a]]
        t1 = time.perf_counter()
        self.run.finish_update(rollouts, threads=self.threads)
        self.rollout_seconds += t1 - t0
        self.learn_seconds += time.perf_counter() - t1

    def train(self, max_updates: int | None = None, out: str | None = None) -> PenRun:
        """Updates until the run is done (or ``max_updates`` more); with ``out``, writes the
        run folder (``config.json``, ``state.slrun``, ``policy.slpol``: ``soccerlab pen train
        --resume --out`` continues it) at the end."""
        n = 0
        while not self.run.done and (max_updates is None or n < max_updates):
            self.step()
            n += 1
        if out is not None:
            self.run.save(out)
        return self.run

    def shutdown(self) -> None:
        """Ends the rollout actors."""
        for actor in self.actors:
            ray.kill(actor)
        self.actors = []


def train(
    config: Mapping[str, Any] | str,
    *,
    actors: int = 2,
    out: str | None = None,
    threads: int = 1,
    actor_options: Mapping[str, Any] | None = None,
) -> PenRun:
    """Trains ``config`` to the end on ``actors`` rollout actors (see ``Driver``)."""
    d = Driver(config, actors=actors, threads=threads, actor_options=actor_options)
    try:
        return d.train(out=out)
    finally:
        d.shutdown()
