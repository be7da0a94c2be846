#!/usr/bin/env python3
"""Summarise the Pen Football experiments of experiments/pen/run.sh.

    python3 experiments/pen/summarize.py RUNS_DIR [--threshold 0.9]

For every group of runs (the run name without its "-sN" seed suffix) it prints, over the seeds:
the steps at which the policy first won at least the threshold share of its evaluation games
against the baseline bot on *both* sides (greedy, and sampled), how many seeds got there, and the
win rates at the end of training. Evaluation games start from jittered kick-offs (evals.csv,
written by `soccerlab pen train`). Wall-clock time to the threshold is the run's measured time
(times.csv) scaled by the share of its steps, so it includes evaluation overhead.
Only the standard library is used.
"""
import csv
import json
import os
import re
import statistics
import sys


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def first_reaching(rows, mode, threshold):
    for r in rows:
        n = int(r["games_per_side"])
        if (int(r[f"{mode}_wins_red"]) >= threshold * n
                and int(r[f"{mode}_wins_blue"]) >= threshold * n):
            return int(r["steps"])
    return None


def rate(r, mode):
    n = int(r["games_per_side"])
    return (int(r[f"{mode}_wins_red"]) + int(r[f"{mode}_wins_blue"])) / (2 * n)


def spread(values, fmt="{:.0f}"):
    if not values:
        return "-"
    if len(values) == 1:
        return fmt.format(values[0])
    return (fmt + " ± " + fmt).format(statistics.mean(values), statistics.stdev(values))


def main():
    args = sys.argv[1:]
    threshold = 0.9
    if "--threshold" in args:
        i = args.index("--threshold")
        threshold = float(args[i + 1])
        del args[i:i + 2]
    if len(args) != 1:
        sys.exit(__doc__)
    root = args[0]
    times = {}
    if os.path.exists(os.path.join(root, "times.csv")):
        with open(os.path.join(root, "times.csv")) as f:
            for line in f:
                name, secs = line.strip().split(",")
                times[name] = times.get(name, 0.0) + float(secs)
    groups = {}
    for name in sorted(os.listdir(root)):
        path = os.path.join(root, name, "evals.csv")
        if not os.path.exists(os.path.join(root, name, "report.md")) or not os.path.exists(path):
            continue
        m = re.fullmatch(r"(.*)-s(\d+)", name)
        group = m.group(1) if m else name
        rows = read_csv(path)
        config = json.load(open(os.path.join(root, name, "config.json")))
        groups.setdefault(group, []).append((name, rows, config))
    print(f"threshold: {threshold:.0%} of evaluation games on both sides\n")
    print("| group | seeds | steps | greedy reached | steps to greedy | seconds to greedy "
          "| sampled reached | steps to sampled | final greedy | final sampled |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for group, runs in groups.items():
        g_steps, s_steps, g_secs, finals_g, finals_s = [], [], [], [], []
        for name, rows, config in runs:
            total = config["steps"]
            g = first_reaching(rows, "greedy", threshold)
            s = first_reaching(rows, "sampled", threshold)
            if g is not None:
                g_steps.append(g)
                if name in times:
                    g_secs.append(times[name] * g / total)
            if s is not None:
                s_steps.append(s)
            finals_g.append(rate(rows[-1], "greedy"))
            finals_s.append(rate(rows[-1], "sampled"))
        n = len(runs)
        print(f"| {group} | {n} | {runs[0][2]['steps']:,} | {len(g_steps)}/{n} | "
              f"{spread(g_steps)} | {spread(g_secs, '{:.1f}')} | {len(s_steps)}/{n} | "
              f"{spread(s_steps)} | {spread(finals_g, '{:.2f}')} | {spread(finals_s, '{:.2f}')} |")
    print("\nper run (steps of the first greedy / sampled threshold crossing, final rates):")
    for group, runs in groups.items():
        for name, rows, config in runs:
            g = first_reaching(rows, "greedy", threshold)
            s = first_reaching(rows, "sampled", threshold)
            print(f"  {name}: greedy {g}, sampled {s}, final greedy {rate(rows[-1], 'greedy'):.2f},"
                  f" final sampled {rate(rows[-1], 'sampled'):.2f}")


if __name__ == "__main__":
    main()
