"""Pen Football PPO on a Ray cluster, bit-identical to ``soccerlab pen train`` on one machine.

Why this shape: the determinism contract says a run's result depends on its configuration
and its number of *logical* workers, never on where they run. So the Ray driver keeps the
single-machine run's decomposition and only moves the logical workers: each rollout actor
(a Ray actor, on any node) owns a block of logical workers (``soccerlab.PenWorker``: their
environment copies and random streams, stepping in Rust); the learner
(``soccerlab.PenRun``, in the driver process) sends the frozen weights out once per update
(one ``ray.put``), gathers the rollouts and merges them in worker order, whatever order the
actors finish in. A league run's opponent pool lives in one ``LeagueActor``
(``soccerlab.PenLeague``, taken out of the run): it draws every worker's opponent, holds the
snapshots in the object store for the rollout actors, records the games played against
them and takes the snapshots, in the order the single-process run does; with ``rating``, its
Elo table rates every snapshot as it enters (``soccerlab pen elo``'s incremental rating), the
rating games running as Ray tasks while training goes on. A run of ``W`` logical workers on
``A`` actors therefore writes the same ``policy.slpol`` as ``soccerlab pen train --workers
W``, for every ``A``.

Faults: every rollout hands back its workers' environment state (bytes), and the learner
keeps it in the run state, as a checkpoint does. When an actor dies (a killed process, a lost
node) the driver starts a new one from the learner's copy of its workers' states and redoes
their rollouts; the run's result does not change. Ray's own actor restart is not used: it
would rerun the constructor and start the workers' games over.

``ray`` is an optional dependency (``pip install 'soccerlab[ray]'``); importing this module
without it raises ImportError with that hint. PPO is split with either policy, the MLP or the
feudal manager/worker network (its workers' goal windows travel in their state bytes), and
with leagues (``recent``, ``pfsp``). REINFORCE is not: it plays one game and then updates,
so every game needs the previous update's weights and there are no parallel rollouts to
hand out; it runs with the CLI. A lost league actor is replaced too: the driver keeps a copy
of the league's state every ``league_sync_every`` updates and the updates since (their
choices, tallies and weights' references), and a new actor replays them in order; the
snapshots' objects are the driver's, so rollouts in flight do not lose them.

Elo on Ray: ``elo_pool`` rates a pool as ``soccerlab pen elo`` rates its baseline pool, with
the games played as Ray tasks and the Elo table in one actor (``EloTable``) that applies the
results in game order: the same ratings, bit for bit, whatever the tasks' order.

Sweeps on Ray Tune: ``sweep`` (Pen runs, in the trials' processes) and ``pitch_sweep`` (the
pitch's DDQN, DDQN_IRL and DQAAS over seeds, each trial a ``soccerlab pitch train`` process,
then ``pitch eval``).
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

from ._core import (
    PenEloIncremental,
    PenLeague,
    PenRun,
    PenWorker,
    pen_elo_apply,
    pen_elo_jobs,
    pen_elo_play,
)

__all__ = [
    "Driver", "EloTable", "LeagueActor", "RolloutActor", "assign_workers", "elo_pool", "elo_runs",
    "find_cli", "pitch_sweep", "pitch_trial_args", "run_policies", "sweep", "train", "trial_name",
]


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


# --- Sweeps on Ray Tune ------------------------------------------------------------------


def trial_name(params: Mapping[str, Any]) -> str:
    """A trial's folder name from its settings, keys in sorted order: ``reward=paper-seed=2``."""
    def text(v: Any) -> str:
        if isinstance(v, (list, tuple)):
            return "x".join(map(str, v))
        return str(v)

    parts = [f"{k}={text(params[k])}" for k in sorted(params)]
    name = "-".join(parts)
    return "".join(c if c.isalnum() or c in "=-_.x" else "_" for c in name)


def _pen_trial(params: dict) -> None:
    """One Tune trial: one ordinary Pen run, in the trial's process, written as a run folder
    (``PenRun.save``) at every report."""
    import os

    from ray import tune

    params = dict(params)
    base = params.pop("__base__")
    out = params.pop("__out__")
    every = params.pop("__report_every__")
    threads = params.pop("__threads__")
    run = PenRun(json.dumps({**base, **params}))
    folder = os.path.join(out, trial_name(params))
    while not run.done:
        run.train(threads=threads, max_updates=every)
        run.save(folder)
        tune.report(_trial_metrics(run, folder))


def _trial_metrics(run: PenRun, folder: str) -> dict:
    rows = json.loads(run.metrics_json())
    evals = json.loads(run.evals_json())
    last = rows[-10:]
    m = {
        "folder": folder,
        "updates": run.updates,
        "steps": run.steps,
        "mean_return_last10": sum(r["mean_return"] for r in last) / max(1, len(last)),
    }
    if evals:
        e = evals[-1]
        games = max(1, e["per_side"])
        m.update(
            greedy_red=e["greedy"][0] / games,
            greedy_blue=e["greedy"][1] / games,
            sampled_red=e["sampled"][0] / games,
            sampled_blue=e["sampled"][1] / games,
        )
    return m


def sweep(
    base: Mapping[str, Any],
    grid: Mapping[str, list],
    out: str,
    *,
    seeds: list[int] = (1, 2, 3),
    cpus_per_trial: float = 1,
    report_every: int = 10,
    threads: int = 1,
) -> list[dict]:
    """Ray Tune over seeds and hyperparameters: every combination of ``grid``'s values
    (``pen train`` configuration keys, e.g. ``{"reward": ["score", "paper"], "league":
    ["recent", "pfsp"]}``) with every seed, over ``base``. Each trial is one ordinary run,
    the same bits as ``soccerlab pen train`` with its configuration, written as a run folder
    ``out/<key=value-...>`` (``config.json``, ``state.slrun``, ``policy.slpol``,
    ``metrics.csv``, ``evals.csv``); Tune's own records go to ``out/_tune``. Writes
    ``out/summary.csv`` (one row a trial), ``out/summary.md`` (per arm: mean ± standard
    deviation over seeds), ``out/summary.svg`` (every trial's mean return against steps) and
    ``out/evals.svg`` (every trial's greedy win rate against the baseline bot at its evaluations),
    and returns the rows. Ray must be initialised."""
    import os

    from ray import tune

    if not ray.is_initialized():
        raise ValueError("Ray is not initialised: call ray.init(...) first")
    if not isinstance(grid, Mapping) or not all(
        isinstance(v, (list, tuple)) and len(v) > 0 for v in grid.values()
    ):
        raise ValueError("grid maps configuration keys to non-empty lists of values")
    if "seed" in grid:
        raise ValueError("seeds go in seeds=..., not in the grid")
    seeds = list(seeds)
    if not seeds or not all(isinstance(s, int) and s >= 0 for s in seeds):
        raise ValueError(f"seeds must be a non-empty list of non-negative integers, got {seeds!r}")
    out = os.path.abspath(out)
    # Every trial's configuration is checked here, before any trial starts.
    import itertools

    keys = sorted(grid)
    for values in itertools.product(*(grid[k] for k in keys)):
        PenRun(json.dumps({**dict(base), **dict(zip(keys, values)), "seed": seeds[0]}))
    space = {k: tune.grid_search(list(grid[k])) for k in keys}
    space["seed"] = tune.grid_search(seeds)
    space.update(
        __base__=dict(base), __out__=out, __report_every__=report_every, __threads__=threads
    )
    tuner = tune.Tuner(
        tune.with_resources(_pen_trial, {"cpu": cpus_per_trial}),
        param_space=space,
        run_config=tune.RunConfig(
            storage_path=os.path.join(out, "_tune"), name="pen", verbose=0
        ),
    )
    results = tuner.fit()
    rows = []
    for r in results:
        if r.error is not None:
            raise RuntimeError(f"a trial failed: {r.error}")
        cfg = {k: r.config[k] for k in keys + ["seed"]}
        rows.append({**cfg, **{k: v for k, v in r.metrics.items() if k in _SUMMARY}})
    rows.sort(key=lambda row: [str(row[k]) for k in keys + ["seed"]])
    _write_summary(out, keys, rows)
    _write_plot(out, keys, rows)
    return rows


_SUMMARY = [
    "folder", "updates", "steps", "mean_return_last10",
    "greedy_red", "greedy_blue", "sampled_red", "sampled_blue",
]


def _write_summary(out: str, keys: list[str], rows: list[dict]) -> None:
    import csv
    import os
    import statistics

    cols = keys + ["seed"] + _SUMMARY
    with open(os.path.join(out, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow(row)
    arms: dict[tuple, list[dict]] = {}
    for row in rows:
        arms.setdefault(tuple(str(row[k]) for k in keys), []).append(row)
    figures = [k for k in _SUMMARY if k not in ("folder", "updates", "steps")]

    def cell(vals: list) -> str:
        vals = [v for v in vals if v is not None]
        if not vals:
            return "—"
        if len(vals) == 1:
            return f"{vals[0]:.3f}"
        return f"{statistics.mean(vals):.3f} ± {statistics.stdev(vals):.3f}"

    lines = [
        "| " + " | ".join(keys + ["seeds"] + figures) + " |",
        "|" + "---|" * (len(keys) + 1 + len(figures)),
    ]
    for arm, members in arms.items():
        seeds = ",".join(str(m["seed"]) for m in members)
        lines.append(
            "| " + " | ".join(list(arm) + [seeds] + [cell([m.get(k) for m in members]) for k in figures]) + " |"
        )
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
            "#7f7f7f", "#bcbd22", "#17becf"]


def _write_plot(out: str, keys: list[str], rows: list[dict]) -> None:
    """``summary.svg``: every trial's mean return per update against its steps (from its
    ``metrics.csv``), one colour per arm, one line per seed; ``evals.svg``: every trial's
    greedy win rate against the baseline bot at its evaluations (``evals.csv``), when there
    are any. Plain SVG: no plotting library is needed."""
    import csv
    import os

    series = []
    for row in rows:
        with open(os.path.join(row["folder"], "metrics.csv")) as f:
            pts = [(int(r["steps"]), float(r["mean_return"])) for r in csv.DictReader(f)]
        arm = ", ".join(f"{k}={row[k]}" for k in keys) or "all"
        series.append((arm, row["seed"], pts))
    _svg_lines(os.path.join(out, "summary.svg"),
               "mean return of finished games per update, by trial", series)
    # The evaluations against the baseline bot (evals.csv), when the trials had any.
    evals = []
    for row, (arm, seed, _) in zip(rows, series):
        with open(os.path.join(row["folder"], "evals.csv")) as f:
            pts = [(int(r["steps"]),
                    (int(r["greedy_wins_red"]) + int(r["greedy_wins_blue"]))
                    / max(1, 2 * int(r["games_per_side"])))
                   for r in csv.DictReader(f)]
        if pts:
            evals.append((arm, seed, pts))
    if evals:
        _svg_lines(os.path.join(out, "evals.svg"),
                   "greedy win rate against the baseline bot (both sides), by trial", evals)


def _svg_lines(path: str, title: str, series: list[tuple[str, Any, list[tuple[int, float]]]]) -> None:
    """A line per (arm, seed, points), one colour per arm, x in steps."""
    import html

    arms = list(dict.fromkeys(a for a, _, _ in series))
    xs = [x for _, _, p in series for x, _ in p] or [0, 1]
    ys = [y for _, _, p in series for _, y in p] or [0, 1]
    x0, x1 = min(xs), max(xs) if max(xs) > min(xs) else min(xs) + 1
    y0, y1 = min(ys), max(ys) if max(ys) > min(ys) else min(ys) + 1
    w, h, left, right, top, bottom = 720, 420, 70, 200, 30, 50

    def px(x: float) -> float:
        return left + (x - x0) / (x1 - x0) * (w - left - right)

    def py(y: float) -> float:
        return h - bottom - (y - y0) / (y1 - y0) * (h - top - bottom)

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
        f'<rect width="{w}" height="{h}" fill="white"/>',
        f'<text x="{left}" y="18">{html.escape(title)}</text>',
        f'<line x1="{left}" y1="{h - bottom}" x2="{w - right}" y2="{h - bottom}" stroke="black"/>',
        f'<line x1="{left}" y1="{top}" x2="{left}" y2="{h - bottom}" stroke="black"/>',
        f'<text x="{left}" y="{h - bottom + 18}">{x0:,}</text>',
        f'<text x="{w - right}" y="{h - bottom + 18}" text-anchor="end">{x1:,} steps</text>',
        f'<text x="{left - 6}" y="{py(y0)}" text-anchor="end">{y0:.2f}</text>',
        f'<text x="{left - 6}" y="{py(y1) + 10}" text-anchor="end">{y1:.2f}</text>',
    ]
    for arm, seed, pts in series:
        colour = _COLOURS[arms.index(arm) % len(_COLOURS)]
        d = " ".join(f"{px(x):.1f},{py(y):.1f}" for x, y in pts)
        parts.append(
            f'<polyline fill="none" stroke="{colour}" stroke-width="1.5" points="{d}">'
            f"<title>{html.escape(arm)}, seed {seed}</title></polyline>"
        )
    for i, arm in enumerate(arms):
        y = top + 16 * i + 10
        colour = _COLOURS[i % len(_COLOURS)]
        parts.append(f'<rect x="{w - right + 12}" y="{y - 9}" width="12" height="10" fill="{colour}"/>')
        parts.append(f'<text x="{w - right + 30}" y="{y}">{html.escape(arm)}</text>')
    parts.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(parts) + "\n")


# --- The pitch's three methods on Ray Tune -------------------------------------------------

PITCH_ALGOS = ("ddqn", "ddqn-irl", "dqaas")
# `pitch eval`'s method names (the paper's): the tables print the paper's numbers beside them.
PITCH_METHODS = {"ddqn": "DDQN", "ddqn-irl": "DDQN_IRL", "dqaas": "DQAAS"}
# Flags pitch_sweep sets itself; extra_args may not repeat them.
_PITCH_OWN_FLAGS = ("--algo", "--demos", "--out", "--steps", "--seed", "--weights", "--l2-mean",
                    "--resume", "--force")


def find_cli(cli: str | None = None) -> str:
    """The ``soccerlab`` CLI binary: ``cli`` if given, else ``$SOCCERLAB_CLI``, else
    ``soccerlab`` on ``PATH``, else ``<repo>/target/release/soccerlab`` of a source checkout.
    Raises ValueError if none is an executable file."""
    import os
    import pathlib
    import shutil

    def usable(p: str) -> bool:
        return os.path.isfile(p) and os.access(p, os.X_OK)

    if cli is not None:
        p = shutil.which(cli) or cli
        if not usable(p):
            raise ValueError(f"cli={cli!r} is not an executable file")
        return os.path.abspath(p)
    env = os.environ.get("SOCCERLAB_CLI")
    if env:
        if not usable(env):
            raise ValueError(f"SOCCERLAB_CLI={env!r} is not an executable file")
        return os.path.abspath(env)
    on_path = shutil.which("soccerlab")
    if on_path is not None and usable(on_path):
        return os.path.abspath(on_path)
    repo = pathlib.Path(__file__).resolve().parents[3] / "target" / "release" / "soccerlab"
    if usable(str(repo)):
        return str(repo)
    raise ValueError(
        "cannot find the soccerlab CLI: pass cli=PATH, set SOCCERLAB_CLI, put `soccerlab` on "
        "PATH or build it (cargo build --release -p soccerlab-cli)"
    )


def pitch_trial_args(
    cli: str, demos: str, folder: str, algo: str, seed: int, steps: int, *,
    weights: str | None = None, l2_mean: bool = True, extra_args: list[str] = (),
    force: bool = False,
) -> list[str]:
    """The ``soccerlab pitch train`` command line of one pitch_sweep trial (run it by hand
    for the same run folder, byte for byte)."""
    args = [cli, "pitch", "train", "--algo", algo, "--demos", demos, "--out", folder,
            "--steps", str(steps), "--seed", str(seed)]
    if algo == "ddqn-irl":
        args += ["--weights", weights]
    if algo == "dqaas" and l2_mean:
        args.append("--l2-mean")
    args += list(extra_args)
    if force:
        args.append("--force")
    return args


def _tail(text: str, lines: int = 20) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


def _pitch_trial(params: dict) -> None:
    """One Tune trial: one ``soccerlab pitch train`` process writing its run folder."""
    import subprocess

    from ray import tune

    spec = params["__trials__"][f"{params['algo']}-s{params['seed']}"]
    t0 = time.perf_counter()
    if spec["args"] is None:  # complete already (a resumed sweep)
        tune.report({"folder": spec["folder"], "seconds": 0.0})
        return
    p = subprocess.run(spec["args"], capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(
            f"trial {spec['name']}: `soccerlab pitch train` exited with {p.returncode}; "
            f"stderr (tail):\n{_tail(p.stderr)}"
        )
    tune.report({"folder": spec["folder"], "seconds": time.perf_counter() - t0})


def _pitch_trial_state(folder: str) -> str | None:
    """A trial folder's state for a resumed sweep: ``"complete"`` (``progress.json`` at its
    target steps), ``"partial"`` (a checkpoint to continue), or ``None`` (nothing to
    continue: the trial starts again)."""
    import os

    try:
        with open(os.path.join(folder, "progress.json")) as f:
            p = json.load(f)
        if p["steps"] >= p["target_steps"] and os.path.exists(os.path.join(folder, "qnet.slq")):
            return "complete"
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return "partial" if os.path.exists(os.path.join(folder, "state.slrun")) else None


def pitch_sweep(
    demos: str,
    out: str,
    *,
    algos: tuple[str, ...] = PITCH_ALGOS,
    seeds: tuple[int, ...] = (1, 2, 3),
    steps: int = 20_000,
    irl_weights: Mapping[int, str] | None = None,
    l2_mean: bool = True,
    extra_args: list[str] | None = None,
    eval_args: list[str] | None = None,
    cli: str | None = None,
    cpus_per_trial: float = 1,
    force: bool = False,
    resume: bool = False,
) -> dict:
    """Ray Tune over the pitch's methods (``ddqn``, ``ddqn-irl``, ``dqaas``) × ``seeds``,
    then ``soccerlab pitch eval`` of all of them, one ``--agent`` per seed.

    Each trial is an ordinary ``soccerlab pitch train --algo ALGO --demos DEMOS --out
    out/ALGO-sSEED --steps STEPS --seed SEED`` run folder (``config.json``, ``state.slrun``,
    ``qnet.slq``, ``metrics.csv``, ...), the same bytes as that command run by hand (its
    command line: ``pitch_trial_args``). Why a subprocess: the pitch's training has no Python
    binding (only its policies load, ``soccerlab.QNet``), and the CLI is the engine that
    writes, checkpoints and resumes those run folders; running the binary keeps the trial's
    bits the CLI's by construction and leaves Tune only the scheduling. The binary is
    ``cli``, else ``$SOCCERLAB_CLI``, else ``soccerlab`` on ``PATH``, else
    ``<repo>/target/release/soccerlab`` (``find_cli``); every node running trials needs it at
    that path.

    ``ddqn-irl`` trials train on ``irl_weights[seed]`` (a ``weights.json`` of ``pitch irl``,
    passed as ``--weights``). ``dqaas`` trials pass ``--l2-mean`` unless ``l2_mean=False``:
    the paper's λ₂ = 1 on the *summed* squares flattens the network (see the README's pitch
    section). ``extra_args`` go to every ``pitch train`` (e.g. ``["--config", "cfg.json"]``),
    ``eval_args`` to ``pitch eval`` (e.g. ``["--repeats", "2", "--no-baselines"]``).
    ``force`` replaces existing trial folders (without it they are refused); ``resume``
    continues an interrupted sweep instead: a complete trial (its ``progress.json`` at its
    target steps) is kept, one with a checkpoint continues with ``pitch train --resume`` (bit
    for bit, the CLI's promise; its arguments must match), one without is started again, and
    the evaluation and summary are redone over all trials. Everything is
    checked before the first trial starts (ValueError); a failed trial raises RuntimeError
    naming it, with the CLI's stderr.

    Writes ``out/eval`` (``pitch eval``'s report, ``eval.json``), ``out/summary.csv`` (a row
    a trial: position and action KL [all], goals per episode, shooting distance, episodes),
    ``out/summary.md`` (per method: mean ± s.d. over seeds) and ``out/summary.svg`` (every
    trial's training goals per episode against steps); Tune's records go to
    ``out/_tune``. Returns ``{"eval": <eval.json>, "rows": [<a dict a trial>], "resumed":
    {trial: "complete" | "partial" | None}}``. Ray must be initialised."""
    import os
    import subprocess

    from ray import tune

    if not ray.is_initialized():
        raise ValueError("Ray is not initialised: call ray.init(...) first")
    algos = [algos] if isinstance(algos, str) else list(algos)
    if not algos or any(a not in PITCH_ALGOS for a in algos) or len(set(algos)) != len(algos):
        raise ValueError(
            f"algos must be distinct values of {', '.join(PITCH_ALGOS)}, got {algos!r}"
        )
    seeds = list(seeds)
    if (not seeds or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                             for s in seeds) or len(set(seeds)) != len(seeds)):
        raise ValueError(f"seeds must be distinct non-negative integers, got {seeds!r}")
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    if not os.path.isfile(demos):
        raise ValueError(f"demos {demos!r} is not a file (demos.sldm of `soccerlab pitch demos`)")
    demos = os.path.abspath(demos)
    extra_args = [] if extra_args is None else extra_args
    eval_args = [] if eval_args is None else eval_args
    for name, a in [("extra_args", extra_args), ("eval_args", eval_args)]:
        if isinstance(a, str) or not all(isinstance(x, str) for x in a):
            raise ValueError(f"{name} must be a list of strings, got {a!r}")
    extra_args, eval_args = list(extra_args), list(eval_args)
    own = [x for x in extra_args if x.split("=")[0] in _PITCH_OWN_FLAGS]
    if own:
        raise ValueError(
            f"extra_args may not set {', '.join(own)}: pitch_sweep sets them (algos, seeds, "
            "steps, irl_weights, l2_mean, force)"
        )
    own = [x for x in eval_args if x.split("=")[0] in ("--demos", "--agent", "--out", "--force")]
    if own:
        raise ValueError(f"eval_args may not set {', '.join(own)}: pitch_sweep sets them")
    weights: dict[int, str] = {}
    if "ddqn-irl" in algos:
        if not isinstance(irl_weights, Mapping):
            raise ValueError(
                "ddqn-irl trials need irl_weights: a mapping seed -> weights.json of `pitch irl`"
            )
        missing = [s for s in seeds if s not in irl_weights]
        if missing:
            raise ValueError(
                f"irl_weights has no weights.json for seed(s) {missing}: ddqn-irl trains on "
                "`pitch train --weights`"
            )
        for s in seeds:
            w = str(irl_weights[s])
            if os.path.isdir(w):
                w = os.path.join(w, "weights.json")
            if not os.path.isfile(w):
                raise ValueError(f"irl_weights[{s}] = {w!r} is not a file")
            weights[s] = os.path.abspath(w)
    if not isinstance(cpus_per_trial, (int, float)) or cpus_per_trial <= 0:
        raise ValueError(f"cpus_per_trial must be positive, got {cpus_per_trial!r}")
    if force and resume:
        raise ValueError("force and resume exclude each other: replace the trials or continue them")
    exe = find_cli(cli)
    out = os.path.abspath(out)
    trials = {}
    for algo in algos:
        for s in seeds:
            name = f"{algo}-s{s}"
            folder = os.path.join(out, name)
            exists = os.path.exists(folder)
            if exists and not (force or resume):
                raise ValueError(
                    f"{folder} exists: pass resume=True to continue the sweep or force=True to "
                    "replace the trial's run"
                )
            state = _pitch_trial_state(folder) if exists and resume else None
            args = None if state == "complete" else pitch_trial_args(
                exe, demos, folder, algo, s, steps, weights=weights.get(s), l2_mean=l2_mean,
                extra_args=extra_args, force=force or (exists and state is None))
            if state == "partial":
                # The checkpoint holds the trial's configuration: `--resume` takes only what
                # names the run (it refuses --config, --weights and disagreeing flags).
                args = [exe, "pitch", "train", "--algo", algo, "--demos", demos, "--out",
                        folder, "--steps", str(steps), "--seed", str(s), "--resume"]
            trials[name] = {"name": name, "folder": folder, "args": args, "resumed": state}
    os.makedirs(out, exist_ok=True)

    tuner = tune.Tuner(
        tune.with_resources(_pitch_trial, {"cpu": cpus_per_trial}),
        param_space={
            "algo": tune.grid_search(algos),
            "seed": tune.grid_search(seeds),
            "__trials__": trials,
        },
        run_config=tune.RunConfig(
            storage_path=os.path.join(out, "_tune"), name="pitch", verbose=0
        ),
    )
    results = tuner.fit()
    failed = [(f"{r.config['algo']}-s{r.config['seed']}", r.error) for r in results
              if r.error is not None]
    if failed:
        name, err = failed[0]
        others = f" (and {len(failed) - 1} more: {', '.join(n for n, _ in failed[1:])})" \
            if len(failed) > 1 else ""
        raise RuntimeError(f"pitch_sweep trial {name} failed{others}: {err}")

    eval_dir = os.path.join(out, "eval")
    cmd = [exe, "pitch", "eval", "--demos", demos]
    for algo in algos:
        for s in seeds:
            cmd += ["--agent", f"{PITCH_METHODS[algo]}={trials[f'{algo}-s{s}']['folder']}"]
    cmd += eval_args + ["--out", eval_dir, "--force"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(
            f"`soccerlab pitch eval` exited with {p.returncode}; stderr (tail):\n{_tail(p.stderr)}"
        )
    with open(os.path.join(eval_dir, "eval.json")) as f:
        ev = json.load(f)
    rows = _pitch_rows(ev, algos, seeds, trials)
    _write_pitch_summary(out, rows)
    _write_pitch_plot(out, rows)
    return {"eval": ev, "rows": rows,
            "resumed": {name: t["resumed"] for name, t in trials.items()}}


_PITCH_SUMMARY = ["position_kl", "action_kl", "goals_per_episode", "shooting_distance"]


def _pitch_rows(ev: dict, algos: list[str], seeds: list[int], trials: dict) -> list[dict]:
    """A row a trial from eval.json: each method's lists run in its --agent order (seeds)."""
    by_name = {m["method"]: m for m in ev["methods"]}
    rows = []
    for algo in algos:
        m = by_name[PITCH_METHODS[algo]]
        for i, s in enumerate(seeds):
            rows.append({
                "method": PITCH_METHODS[algo],
                "algo": algo,
                "seed": s,
                "folder": trials[f"{algo}-s{s}"]["folder"],
                "position_kl": m["position_kl"][i][0],
                "action_kl": m["action_kl"][i][0],
                "goals_per_episode": m["goals_per_episode"][i],
                "shooting_distance": m["shooting_distance"][i],
                "episodes": m["episodes"][i],
            })
    return rows


def _write_pitch_summary(out: str, rows: list[dict]) -> None:
    import csv
    import os
    import statistics

    cols = ["method", "algo", "seed", "folder"] + _PITCH_SUMMARY + ["episodes"]
    with open(os.path.join(out, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if row[k] is None else row[k]) for k in cols})

    def cell(vals: list) -> str:
        vals = [v for v in vals if v is not None]
        if not vals:
            return "—"
        if len(vals) == 1:
            return f"{vals[0]:.3f}"
        return f"{statistics.mean(vals):.3f} ± {statistics.stdev(vals):.3f}"

    heads = ["position KL (all)", "action KL (all)", "goals per episode", "shooting distance (m)"]
    lines = ["| method | seeds | " + " | ".join(heads) + " |", "|" + "---|" * (2 + len(heads))]
    methods: dict[str, list[dict]] = {}
    for row in rows:
        methods.setdefault(row["method"], []).append(row)
    for method, members in methods.items():
        seeds = ",".join(str(m["seed"]) for m in members)
        lines.append(
            f"| {method} | {seeds} | "
            + " | ".join(cell([m[k] for m in members]) for k in _PITCH_SUMMARY) + " |"
        )
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


def _write_pitch_plot(out: str, rows: list[dict]) -> None:
    """``summary.svg``: every trial's training goal rate (goals per episode of each
    ``metrics.csv`` row's window) against steps, one colour per method."""
    import csv
    import os

    series = []
    for row in rows:
        with open(os.path.join(row["folder"], "metrics.csv")) as f:
            pts = [(int(r["steps"]), int(r["goals"]) / max(1, int(r["episodes_in_row"])))
                   for r in csv.DictReader(f)]
        series.append((row["method"], row["seed"], pts))
    _svg_lines(os.path.join(out, "summary.svg"),
               "training goals per episode (metrics.csv windows), by trial", series)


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


# --- Command line: python -m soccerlab.ray ------------------------------------------------


def _grid_value(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return text


def _write_elo_tables(out: str, pool: dict, runs: list[str], rated: list[list[dict]]) -> None:
    """``pool.csv`` and ``ratings.csv`` as ``soccerlab pen elo`` writes them."""
    import os

    os.makedirs(out, exist_ok=True)
    pool_csv = "player,rating\n" + "".join(f"{n},{r:.1f}\n" for n, r in pool.items())
    ratings = "run,steps,rating,score\n" + "".join(
        f"{run},{p['steps']},{p['rating']:.1f},{p['score']:.3f}\n"
        for run, rs in zip(runs, rated) for p in rs)
    for name, text in [("pool.csv", pool_csv), ("ratings.csv", ratings)]:
        tmp = os.path.join(out, f".{name}.tmp")
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, os.path.join(out, name))


def main(argv: list[str] | None = None) -> int:
    """``python -m soccerlab.ray train|sweep|elo ...``: the Ray driver from the shell."""
    import argparse
    import os
    import sys

    ap = argparse.ArgumentParser(
        prog="python -m soccerlab.ray",
        description="Pen Football on a Ray cluster, bit-identical to soccerlab pen train.")
    ap.add_argument("--address", default=None,
                    help="an existing Ray cluster (HEAD:6379 or auto; default: a local Ray)")
    sub = ap.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="a PPO run with its logical workers on Ray actors")
    src = t.add_mutually_exclusive_group(required=True)
    src.add_argument("--config", help="pen train's JSON configuration (config.json)")
    src.add_argument("--resume", metavar="DIR", help="continue the run folder DIR (into --out)")
    t.add_argument("--out", required=True, help="run folder to write")
    t.add_argument("--actors", type=int, default=2, help="rollout actors (default 2)")
    t.add_argument("--threads", type=int, default=1, help="learner threads (bits do not change)")
    t.add_argument("--rating-games", type=int, default=0,
                   help="with a league: rate every snapshot in this many games (pen elo's way)")
    t.add_argument("--rating-pool-games", type=int, default=100,
                   help="games per pair of the rating pool's round robin (default 100)")
    t.add_argument("--force", action="store_true", help="replace an existing --out")
    t.add_argument("--quiet", action="store_true", help="no progress lines")
    sw = sub.add_parser("sweep", help="Ray Tune over pen train configurations and seeds")
    sw.add_argument("--base", help="pen train's JSON configuration under every trial")
    sw.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2",
                    help="a configuration key and its values (repeatable; values are JSON or text)")
    sw.add_argument("--seeds", default="1,2,3", help="comma-separated seeds (default 1,2,3)")
    sw.add_argument("--out", required=True, help="sweep folder (trials, summary.csv/md/svg)")
    sw.add_argument("--cpus-per-trial", type=float, default=1)
    el = sub.add_parser("elo", help="soccerlab pen elo with its games as Ray tasks")
    el.add_argument("runs", nargs="+", help="pen train run folders (their policies/)")
    el.add_argument("--out", required=True, help="folder for pool.csv and ratings.csv")
    el.add_argument("--pool", action="append", default=[],
                    help="extra pool players besides atul, random, dummy (net:FILE, sample:FILE)")
    el.add_argument("--games", type=int, default=100)
    el.add_argument("--pool-games", type=int, default=100)
    el.add_argument("--cap", type=int, default=500)
    el.add_argument("--preset", default="default")
    el.add_argument("--seed", type=int, default=1)
    el.add_argument("--tasks", type=int, default=4, help="Ray tasks per batch of games")
    a = ap.parse_args(argv)

    def fail(msg: str) -> int:
        print(f"error: {msg}", file=sys.stderr)
        return 2

    # Everything the shell gave is checked before Ray starts.
    try:
        if a.command == "train":
            if os.path.exists(a.out) and not a.force and (
                    a.resume is None or os.path.abspath(a.out) != os.path.abspath(a.resume)):
                return fail(f"{a.out} exists: pass --force to replace it, or --resume it")
            if a.config:
                with open(a.config) as f:
                    kwargs: dict = {"config": f.read()}
                PenRun(kwargs["config"])  # a bad configuration is refused here, by name
            else:
                kwargs = {"run": PenRun.load(a.resume)}
                if kwargs["run"].done:
                    return fail(f"{a.resume} is already complete ({kwargs['run'].steps:,} "
                                "steps); nothing to resume")
        elif a.command == "sweep":
            base = {}
            if a.base:
                with open(a.base) as f:
                    base = json.load(f)
            grid = {}
            for g in a.grid:
                key, sep, values = g.partition("=")
                if not sep or not key or not values:
                    return fail(f"--grid {g!r}: write KEY=V1,V2 (e.g. league=recent,pfsp)")
                grid[key] = [_grid_value(v) for v in values.split(",")]
            seeds = [int(x) for x in a.seeds.split(",")]
        else:
            for run in a.runs:
                run_policies(run)
    except (ValueError, OSError) as e:
        return fail(str(e))
    try:
        if a.address:
            ray.init(address=a.address, log_to_driver=False)
        else:
            ray.init(log_to_driver=False, include_dashboard=False)
        if a.command == "train":
            rating = None
            if a.rating_games:
                rating = {"games": a.rating_games, "pool_games": a.rating_pool_games}
            d = Driver(**kwargs, actors=a.actors, threads=a.threads, rating=rating)
            try:
                d.train(out=a.out, progress=not a.quiet)
                if rating is not None:
                    table = d.ratings()
                    _write_elo_tables(a.out, table["pool"], [a.out], [table["snapshots"]])
            finally:
                d.shutdown()
            print(f"wrote {a.out} ({d.run.steps:,} steps, {d.run.updates} updates, "
                  f"{d.restarts} rollout actor(s) and {d.league_restarts} league actor(s) "
                  "replaced)")
        elif a.command == "sweep":
            rows = sweep(base, grid, a.out, seeds=seeds, cpus_per_trial=a.cpus_per_trial)
            print(f"wrote {a.out}: {len(rows)} trials, summary.csv, summary.md, summary.svg")
        else:
            got = elo_runs(a.runs, pool=["atul", "random", "dummy", *a.pool],
                           pool_games=a.pool_games, games=a.games, seed=a.seed,
                           preset=a.preset, cap=a.cap, tasks=a.tasks)
            _write_elo_tables(a.out, got["pool"], a.runs, got["runs"])
            print(f"wrote {a.out}/pool.csv and {a.out}/ratings.csv")
    except (ValueError, OSError, RuntimeError) as e:
        return fail(str(e))
    finally:
        if ray.is_initialized():
            ray.shutdown()
    return 0


if __name__ == "__main__":
    import sys

    # The package's module, not this __main__ copy: its actors pickle by reference.
    from soccerlab.ray import main as _main

    sys.exit(_main())
