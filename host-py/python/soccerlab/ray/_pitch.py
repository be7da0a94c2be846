"""Ray Tune over the pitch's three methods: every trial a ``soccerlab pitch train`` run folder, then ``pitch eval``."""

from __future__ import annotations

import json
import time
from collections.abc import Mapping

import ray

from ._sweep import _mean_sd, _svg_lines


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

    cols = ["method", "algo", "seed", "folder"] + _PITCH_SUMMARY + ["episodes"]
    with open(os.path.join(out, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if row[k] is None else row[k]) for k in cols})

    heads = ["position KL (all)", "action KL (all)", "goals per episode", "shooting distance (m)"]
    lines = ["| method | seeds | " + " | ".join(heads) + " |", "|" + "---|" * (2 + len(heads))]
    methods: dict[str, list[dict]] = {}
    for row in rows:
        methods.setdefault(row["method"], []).append(row)
    for method, members in methods.items():
        seeds = ",".join(str(m["seed"]) for m in members)
        lines.append(
            f"| {method} | {seeds} | "
            + " | ".join(_mean_sd([m[k] for m in members]) for k in _PITCH_SUMMARY) + " |"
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
