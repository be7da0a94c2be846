"""Throughput of the Python host (a benchmark, not a test): environment steps per second
driven from Python, one environment at a time and through VecEnv, on one core.

    python host-py/bench.py [--seconds S] [--envs N]

Each figure steps random actions for at least S seconds; the VecEnv ratio is against the
one-at-a-time loop measured in the same run, the all-cores one (`threads=0`) against one
thread.
"""

import argparse
import time

import numpy as np

import soccerlab


def single(make, seconds):
    env = make()
    env.reset(1)
    counts = env.action_counts
    rng = np.random.default_rng(0)
    acts = rng.integers(0, min(counts), size=(4096, env.agents)).tolist()
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for a in acts:
            _, term, trunc = env.step(a)
            if term or trunc:
                env.reset(steps)
            steps += 1
    return steps / (time.perf_counter() - t0)


def vectorised(make, seconds, n, threads=1):
    vec = soccerlab.VecEnv(make(), n, threads=threads)
    vec.reset(1)
    env = make()
    rng = np.random.default_rng(0)
    batches = [rng.integers(0, min(env.action_counts), size=(n, env.agents)) for _ in range(16)]
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for b in batches:
            vec.step(b)
            steps += n
    return steps / (time.perf_counter() - t0)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=1.0)
    p.add_argument("--envs", type=int, default=256)
    args = p.parse_args()
    systems = {
        "grid (paper 1v1)": lambda: soccerlab.Env.grid(),
        "pen (two-player)": lambda: soccerlab.Env.pen(),
        "pitch (4 v 8)": lambda: soccerlab.Env.pitch(),
    }
    for name, make in systems.items():
        one = single(make, args.seconds)
        many = vectorised(make, args.seconds, args.envs)
        par = vectorised(make, args.seconds, args.envs, threads=0)
        print(
            f"{name:<18} Env.step from Python {one / 1e3:8.1f} k steps/s   "
            f"VecEnv({args.envs}) {many / 1e6:6.2f} M env-steps/s ({many / one:4.1f}x)   "
            f"all cores {par / 1e6:6.2f} M ({par / many:4.2f}x one thread)"
        )


if __name__ == "__main__":
    main()
