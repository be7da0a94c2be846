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

Layout: ``_driver`` (rollout actors, the league actor, ``Driver``), ``_elo`` (Elo games as
tasks), ``_sweep`` (Pen sweeps on Tune, their tables and plots), ``_pitch`` (pitch sweeps),
``__main__`` (``python -m soccerlab.ray``).
"""

from __future__ import annotations

try:
    import ray  # noqa: F401
except ImportError as e:  # pragma: no cover - exercised only without ray
    raise ImportError(
        "soccerlab.ray needs Ray: pip install 'soccerlab[ray]' (or pip install ray)"
    ) from e

from ._driver import (
    Driver,
    LeagueActor,
    LeagueActorImpl,
    RolloutActor,
    RolloutActorImpl,
    assign_workers,
    train,
)
from ._elo import EloTable, elo_pool, elo_runs, run_policies
from ._pitch import PITCH_ALGOS, PITCH_METHODS, find_cli, pitch_sweep, pitch_trial_args
from ._sweep import sweep, trial_name

__all__ = [
    "Driver", "EloTable", "LeagueActor", "LeagueActorImpl", "PITCH_ALGOS", "PITCH_METHODS",
    "RolloutActor", "RolloutActorImpl", "assign_workers", "elo_pool", "elo_runs", "find_cli",
    "pitch_sweep", "pitch_trial_args", "run_policies", "sweep", "train", "trial_name",
]
