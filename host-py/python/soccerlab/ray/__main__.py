"""``python -m soccerlab.ray train|sweep|pitch-sweep|elo``: the Ray driver from the shell."""

from __future__ import annotations

import json
from typing import Any

import ray

from .._core import PenRun
from ._driver import Driver
from ._elo import elo_runs, run_policies
from ._pitch import pitch_sweep
from ._sweep import sweep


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
    """``python -m soccerlab.ray train|sweep|pitch-sweep|elo ...``: the Ray driver from the
    shell; returns the exit status (2 for refused input)."""
    import argparse
    import os
    import sys

    ap = argparse.ArgumentParser(
        prog="python -m soccerlab.ray",
        description="soccerlab on a Ray cluster: Pen Football runs bit-identical to soccerlab "
                    "pen train, Tune sweeps of Pen and of the pitch's methods, Elo ratings.")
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
    ps = sub.add_parser("pitch-sweep",
                        help="Ray Tune over the pitch's DDQN, DDQN_IRL and DQAAS, then pitch eval")
    ps.add_argument("--demos", required=True, help="demos.sldm of soccerlab pitch demos")
    ps.add_argument("--out", required=True, help="sweep folder (trials, eval, summaries)")
    ps.add_argument("--algos", default="ddqn,ddqn-irl,dqaas",
                    help="comma-separated methods (default ddqn,ddqn-irl,dqaas)")
    ps.add_argument("--seeds", default="1,2,3", help="comma-separated seeds (default 1,2,3)")
    ps.add_argument("--steps", type=int, default=20_000, help="steps per trial (default 20,000)")
    ps.add_argument("--irl-weights", action="append", default=[], metavar="SEED=FILE",
                    help="ddqn-irl's weights.json (or pitch irl folder) for a seed (repeatable)")
    ps.add_argument("--config", help="pitch train's JSON configuration for every trial")
    ps.add_argument("--paper-l2", action="store_true",
                    help="DQAAS with the paper's summed L2 (default: the mean, see the README)")
    ps.add_argument("--eval-arg", action="append", default=[], metavar="ARG",
                    help="an argument for pitch eval (repeatable, e.g. --eval-arg=--repeats "
                         "--eval-arg=2)")
    ps.add_argument("--cpus-per-trial", type=float, default=1)
    ps.add_argument("--cli", help="the soccerlab binary (default: $SOCCERLAB_CLI, PATH, the build)")
    mode = ps.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true", help="continue an interrupted sweep")
    mode.add_argument("--force", action="store_true", help="replace existing trials")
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
        elif a.command == "pitch-sweep":
            algos = a.algos.split(",")
            seeds = [int(x) for x in a.seeds.split(",")]
            weights = {}
            for w in a.irl_weights:
                seed, sep, path = w.partition("=")
                if not sep or not path:
                    return fail(f"--irl-weights {w!r}: write SEED=FILE (e.g. 1=runs/irl-s1)")
                weights[int(seed)] = path
            extra = ["--config", a.config] if a.config else []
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
        elif a.command == "pitch-sweep":
            res = pitch_sweep(a.demos, a.out, algos=algos, seeds=seeds, steps=a.steps,
                              irl_weights=weights or None, l2_mean=not a.paper_l2,
                              extra_args=extra, eval_args=a.eval_arg, cli=a.cli,
                              cpus_per_trial=a.cpus_per_trial, force=a.force, resume=a.resume)
            print(f"wrote {a.out}: {len(res['rows'])} trials, eval/, summary.csv, summary.md, "
                  "summary.svg")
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

    sys.exit(main())
