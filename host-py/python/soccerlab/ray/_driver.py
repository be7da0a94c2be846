"""The Ray driver of a Pen Football PPO run: rollout actors, the league actor, the driver loop."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from typing import Any

import ray

from .._core import (
    PenEloIncremental,
    PenLeague,
    PenRun,
    PenWorker,
    pen_elo_apply,
    pen_elo_jobs,
)
from ._elo import _rating_settings, _submit_games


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
        """The actor's process id (the fault test kills that process's actor)."""
        import os

        return os.getpid()


RolloutActor = ray.remote(max_restarts=0, max_task_retries=0)(RolloutActorImpl)


class LeagueActorImpl:
    """The body of the league actor: a run's opponent pool (``soccerlab.PenLeague``) and,
    with ``rating``, the Elo table of its snapshots.

    ``rating`` (a dict, every key optional) rates each snapshot as it enters the pool, as
    ``soccerlab pen elo RUN`` rates a run's saved policies (``pen train --save-every`` equal
    to the run's ``snapshot_every`` saves the same policies): ``pool`` (agent names, default
    ``["atul", "random", "dummy"]``, the first pinned at 1,500), ``pool_games`` (100),
    ``games`` (100 per snapshot), ``seed`` (1), ``cap`` (500), ``preset`` (``"default"``),
    ``tag`` (0xE10, ``pen elo``'s first run), ``tasks`` (2: Ray tasks per batch of games),
    ``cpus`` (0: the CPUs each rating task reserves; with 0 they run beside rollout actors that
    hold every CPU, which would otherwise keep them waiting until the run ends).
    The pool's round robin starts at once; a snapshot's games start when it enters, and the
    results are applied in snapshot order (each rating starts from the previous one's).

    The snapshots' parameters are objects the driver owns (the learner's weights, put once
    per update), so the rollout actors read them whatever becomes of this actor; the actor
    holds the league's state, which its driver can rebuild (``Driver``)."""

    def __init__(self, config: str, state: bytes, rating: Mapping[str, Any] | None = None,
                 rerate: list | None = None):
        self.league = PenLeague(config, state)
        self.rating = None
        if rating is not None:
            r = _rating_settings(rating)
            jobs = pen_elo_jobs(len(r["pool"]), r["pool_games"], r["seed"])
            self.rating = r
            self.pool_jobs = jobs
            self.pool_refs = _submit_games(r["pool"], jobs, r["preset"], r["cap"], r["tasks"],
                                           r["cpus"])
            self.pool_ratings: list[float] | None = None
            # Games are drawn by one object (they depend on the pool's size only) and rated by
            # another, made once the round robin is in (the ratings start from its result):
            # the actor never waits for games while the run goes on.
            self.draw = PenEloIncremental([0.0] * len(r["pool"]), r["games"], r["seed"], r["tag"])
            self.incremental: PenEloIncremental | None = None
            # (steps, jobs, refs) of the snapshots whose results are not applied yet.
            self.pending: list[tuple[int, list, list]] = []
            self.rated: list[dict] = []
            # A replacement actor first rates again the snapshots its league state no longer
            # shows (taken before it), in order: (steps, [parameters' reference]).
            for steps, box in rerate or []:
                self._rate(steps, self.league.policy_file(ray.get(box[0]), steps))

    def plan(self) -> list:
        """Every worker's opponent of the next update: ``None``, ``"self"`` or a slot."""
        return self.league.plan()

    def finish_update(self, choices: list, tallies: list[dict], steps: int, box: list):
        """The update's games recorded and the snapshot taken when due; ``box`` holds the
        reference of the learner's new parameters (in a list, so that Ray hands over the
        reference, owned by the driver). Returns the snapshot's slot."""
        slot = self.league.finish_update(choices, tallies, steps, ray.get(box[0]))
        if slot is not None and self.rating is not None:
            self._rate(self.league.snapshot_steps(slot), self.league.policy_bytes(slot))
        return slot

    def _rate(self, steps: int, policy: bytes) -> None:
        r = self.rating
        jobs = self.draw.jobs()
        refs = _submit_games(list(r["pool"]) + [policy], jobs, r["preset"], r["cap"], r["tasks"],
                             r["cpus"])
        self.pending.append((steps, jobs, refs))
        self._apply(wait=False)

    def _pool_in(self, wait: bool) -> bool:
        """Whether the round robin's ratings are in (waiting for them with ``wait``)."""
        if self.pool_ratings is None:
            if not wait:
                ready, _ = ray.wait(self.pool_refs, num_returns=len(self.pool_refs), timeout=0)
                if len(ready) < len(self.pool_refs):
                    return False
            scores = [v for part in ray.get(self.pool_refs) for v in part]
            r = self.rating
            self.pool_ratings = pen_elo_apply(len(r["pool"]), self.pool_jobs, scores)
            self.incremental = PenEloIncremental(self.pool_ratings, r["games"], r["seed"], r["tag"])
        return True

    def _apply(self, wait: bool) -> None:
        while self.pending and self._pool_in(wait):
            steps, jobs, refs = self.pending[0]
            if not wait:
                ready, _ = ray.wait(refs, num_returns=len(refs), timeout=0)
                if len(ready) < len(refs):
                    return
            scores = [v for part in ray.get(refs) for v in part]
            if self.incremental.jobs() != jobs:
                raise RuntimeError("a snapshot's games were drawn differently twice (a bug)")
            rating, score = self.incremental.apply(steps, jobs, scores)
            self.rated.append({"steps": steps, "rating": rating, "score": score})
            self.pending.pop(0)

    def ratings(self) -> dict:
        """The Elo table once every rating game is in: ``pool`` (the round robin's ratings,
        by name), ``pool_now`` (the pool's ratings after the snapshots' games) and
        ``snapshots`` (``steps``, ``rating``, ``score`` per snapshot, in order)."""
        if self.rating is None:
            raise ValueError("the league was started without rating")
        self._pool_in(wait=True)
        self._apply(wait=True)
        names = list(self.rating["pool"])
        now = self.incremental.pool
        return {"pool": dict(zip(names, self.pool_ratings)), "pool_now": dict(zip(names, now)),
                "snapshots": list(self.rated)}

    def state(self) -> bytes:
        """The league as bytes (``PenRun.put_league``)."""
        return self.league.state()


LeagueActor = ray.remote(max_restarts=0, max_task_retries=0)(LeagueActorImpl)


class Driver:
    """A Pen Football PPO run with its logical workers on ``actors`` Ray actors.

    ``config`` is ``pen train``'s configuration (a dict or JSON text; ``workers`` is the
    number of logical workers, which the result depends on), or ``run`` an existing
    ``PenRun`` (e.g. ``PenRun.load(folder)`` to continue a run). ``threads`` is the
    learner's (it never changes a bit). ``actor_options`` go to ``RolloutActor.options``
    (``num_cpus``, ``resources``, scheduling strategy). ``on_submitted(driver, update)`` is
    called after every update's rollouts are sent, before they are awaited (the fault test
    kills an actor there). ``max_restarts`` bounds how many dead actors one update replaces.

    A run with a league keeps it in a ``LeagueActor`` (started with ``league_options``, by
    default ``{"num_cpus": 0}``: it mostly waits); ``rating`` (see ``LeagueActorImpl``)
    rates its snapshots there, and ``ratings()`` returns the table. ``self.run`` holds the
    league again after ``train`` and ``save``. A dead league actor is replaced by one rebuilt
    from the driver's last copy of the league and the updates since (``league_restarts``
    counts them); with ``rating`` the new actor rates every snapshot again, so the table is
    the same.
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
        rating: Mapping[str, Any] | None = None,
        league_options: Mapping[str, Any] | None = None,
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
        # (update, actor) of every replaced actor, in order.
        self.restart_log: list[tuple[int, int]] = []
        self.rollout_seconds = 0.0
        self.learn_seconds = 0.0
        self.league = None
        # Whether the run's league is held by a league actor (self.league, None while a
        # dead one awaits its replacement).
        self._league_held = False
        self.league_restarts = 0
        # Updates between two copies of the league's state in the driver (the base a lost
        # league actor is rebuilt from).
        self.league_sync_every = 16
        # The object holding the learner's current parameters, when one was put already.
        self._params_ref = None
        if rating is not None:
            rating = _rating_settings(rating)
        if PenLeague(self.config).capacity > 0:
            state = self.run.take_league()
            self._rating = rating
            self._league_options = dict(league_options or {"num_cpus": 0})
            # The league's state at the last copy, the updates since (choices, tallies, steps,
            # the new weights' reference), the snapshots before it (for rating again), the
            # choices of the update in progress, and the snapshots' objects by slot.
            self._league_base = state
            self._journal: list[tuple[list, list, int, Any]] = []
            self._rated_before: list[tuple[int, list]] = []
            # With rating: every snapshot this driver took, (steps, [reference]).
            self._snapshots: list[tuple[int, list]] = []
            self._planned: list | None = None
            held = PenLeague(self.config, state)
            self._snapshot_refs = {k: ray.put(held.snapshot(k)) for k in range(held.len)}
            self._league_held = True
            try:
                self.league = self._new_league([])
                ray.get(self.league.state.remote())
            except Exception:
                self._league_held = False
                self.run.put_league(state)
                raise
        elif rating is not None:
            raise ValueError("rating rates a league's snapshots: this run has no league")
        self.actors = [self._start(a) for a in range(len(self.blocks))]

    def _start(self, a: int):
        states = {w: self.run.worker_state(w) for w in self.blocks[a]}
        return RolloutActor.options(**self.actor_options).remote(self.config, states)

    def ready(self) -> list[int]:
        """Waits until every rollout actor has started (its process up, its workers built)
        and returns their process ids; timing that should leave start-up out starts after."""
        return ray.get([a.pid.remote() for a in self.actors])

    def _new_league(self, rerate: list):
        return LeagueActor.options(**self._league_options).remote(
            self.config, self._league_base, self._rating, rerate)

    def _league_do(self, method: str, *args):
        """Calls the league actor; a dead one is replaced (at most ``max_restarts`` times a
        call) by one rebuilt from the last copy of the league and the updates since, drawn
        and recorded again in order: the same league, bit for bit, and with ``rating`` the
        same Elo table (every snapshot rated again)."""
        failures = 0
        while True:
            try:
                if self.league is None:
                    self._rebuild_league()
                return ray.get(getattr(self.league, method).remote(*args))
            except ray.exceptions.RayActorError as e:
                failures += 1
                self.league = None
                if failures > self.max_restarts:
                    raise RuntimeError(
                        f"the league actor died {failures} times in one call; giving up (the "
                        "last saved run folder continues the run)"
                    ) from e

    def _rebuild_league(self) -> None:
        self.league_restarts += 1
        league = self._new_league(self._rated_before)
        for choices, tallies, steps, ref in self._journal:
            if ray.get(league.plan.remote()) != choices:
                raise RuntimeError("the rebuilt league drew other opponents (a bug)")
            ray.get(league.finish_update.remote(choices, tallies, steps, [ref]))
        if self._planned is not None and ray.get(league.plan.remote()) != self._planned:
            raise RuntimeError("the rebuilt league drew other opponents (a bug)")
        self.league = league

    def _opponents(self, update: int):
        """The update's opponents as object references (``None`` for the bot) and the
        learner's parameters' reference; the league's choices with a league actor."""
        if self._league_held:
            if not self.run.league_away:
                self.run.take_league()  # the actor holds the same league (see save)
            choices = self._league_do("plan")
            self._planned = choices
            self.run.begin_update(choices)
            params = self._params_ref if self._params_ref is not None else ray.put(self.run.params())
            refs = {w: params if c == "self" else None if c is None else self._snapshot_refs[c]
                    for w, c in enumerate(choices)}
            return params, refs, choices
        opponents = self.run.begin_update()
        weights = self.run.params()
        params = ray.put(weights)
        # One object per distinct network: self-play sends the learner's weights again and
        # several workers often draw the same snapshot; equal bytes are one object.
        by_content = {weights.tobytes(): params}
        refs = {}
        for w, o in enumerate(opponents):
            if o is not None:
                key = o.tobytes()
                if key not in by_content:
                    by_content[key] = ray.put(o)
                refs[w] = by_content[key]
            else:
                refs[w] = None
        return params, refs, None

    def step(self) -> None:
        """One update: opponents drawn, weights out, rollouts in (redone where an actor
        died), the learner's update on the rollouts in worker order, then the league's
        records and snapshot."""
        t0 = time.perf_counter()
        update = self.run.updates
        params, opp_refs, choices = self._opponents(update)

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
                self.restart_log.append((update, a))
                self.actors[a] = self._start(a)
                pending[a] = submit(a)
        rollouts = [r for a in range(len(self.actors)) for r in results[a]]
        t1 = time.perf_counter()
        self.run.finish_update(rollouts, threads=self.threads)
        self._params_ref = None
        if self._league_held:
            self._params_ref = ray.put(self.run.params())
            tallies = [r["tally"] for r in rollouts]
            steps = self.run.steps
            slot = self._league_do("finish_update", choices, tallies, steps, [self._params_ref])
            self._planned = None
            if slot is not None:
                self._snapshot_refs[slot] = self._params_ref
                if self._rating is not None:
                    self._snapshots.append((steps, [self._params_ref]))
            self._journal.append((choices, tallies, steps, self._params_ref))
            if len(self._journal) >= self.league_sync_every:
                self._sync_league()
        self.rollout_seconds += t1 - t0
        self.learn_seconds += time.perf_counter() - t1

    def _sync_league(self) -> None:
        """A fresh copy of the league's state in the driver: the base of a rebuild."""
        self._league_base = self._league_do("state")
        self._journal = []
        self._rated_before = list(self._snapshots)

    def _league_home(self) -> None:
        """Puts the league actor's league into ``self.run`` (the actor keeps its own copy;
        the next update takes the run's out again)."""
        if self.run.league_away:
            self.run.put_league(self._league_do("state"))

    def save(self, out: str) -> None:
        """Writes the run folder (``config.json``, ``state.slrun``, ``policy.slpol``,
        ``metrics.csv``, ``evals.csv``: ``soccerlab pen train --resume --out`` continues it),
        the league included."""
        self._league_home()
        self.run.save(out)

    def ratings(self) -> dict:
        """The league actor's Elo table (``LeagueActorImpl.ratings``), once every rating
        game is in."""
        if not self._league_held:
            raise ValueError("this run has no league, so no ratings")
        return self._league_do("ratings")

    def train(self, max_updates: int | None = None, out: str | None = None,
              progress: bool = False) -> PenRun:
        """Updates until the run is done (or ``max_updates`` more); with ``out``, writes the
        run folder at the end (``save``). The returned run holds its league. With
        ``progress``, a line on stderr every 10 seconds and at the end: steps, rate, the
        split between rollouts and learner, the last evaluation."""
        import sys

        n = 0
        t0 = last = time.perf_counter()
        steps0 = self.run.steps
        total = json.loads(self.config)["steps"]
        while not self.run.done and (max_updates is None or n < max_updates):
            self.step()
            n += 1
            now = time.perf_counter()
            if progress and (now - last >= 10 or self.run.done):
                last = now
                evals = json.loads(self.run.evals_json())
                ev = "-"
                if evals:
                    e = evals[-1]
                    g = max(1, e["per_side"])
                    ev = f"{100 * e['greedy'][0] / g:.0f}%/{100 * e['greedy'][1] / g:.0f}%"
                print(f"update {self.run.updates}: {self.run.steps:,} of {total:,} steps, "
                      f"{(self.run.steps - steps0) / (now - t0):,.0f} steps/s (rollouts "
                      f"{self.rollout_seconds:.1f} s, learner {self.learn_seconds:.1f} s), greedy "
                      f"red/blue {ev}", file=sys.stderr, flush=True)
        if out is not None:
            self.save(out)
        self._league_home()
        return self.run

    def shutdown(self) -> None:
        """Ends the rollout actors and the league actor (the run keeps its league when the
        actor still answers)."""
        if self._league_held:
            try:
                self._league_home()
            except RuntimeError:
                pass
            if self.league is not None:
                ray.kill(self.league)
            self.league = None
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
