"""Ray Tune sweeps of Pen Football runs: every trial an ordinary run folder, a summary table and plots."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import ray

from .._core import PenRun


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


def _mean_sd(vals: list) -> str:
    """A summary cell: mean ± sample standard deviation over the seeds' values (one value as
    it is; ``—`` for none)."""
    import statistics

    vals = [v for v in vals if v is not None]
    if not vals:
        return "—"
    if len(vals) == 1:
        return f"{vals[0]:.3f}"
    return f"{statistics.mean(vals):.3f} ± {statistics.stdev(vals):.3f}"


def _write_summary(out: str, keys: list[str], rows: list[dict]) -> None:
    import csv
    import os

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

    lines = [
        "| " + " | ".join(keys + ["seeds"] + figures) + " |",
        "|" + "---|" * (len(keys) + 1 + len(figures)),
    ]
    for arm, members in arms.items():
        seeds = ",".join(str(m["seed"]) for m in members)
        lines.append(
            "| " + " | ".join(list(arm) + [seeds] + [_mean_sd([m.get(k) for m in members]) for k in figures]) + " |"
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
