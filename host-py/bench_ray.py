"""Rollout throughput of the Ray driver (``soccerlab.ray``) with 1 and 2 rollout actor
processes, against the same logical workers stepped in this process without Ray, and what
crosses the network per update.

    python host-py/bench_ray.py --updates 8            (needs ray: pip install 'soccerlab[ray]')
    python host-py/bench_ray.py --address HEAD:6379    (an existing cluster: the actors ask
                                                         for one CPU each, so with one-CPU
                                                         nodes each lands on its own node)

The run is ``pen train``'s default shape (8 logical workers x 16 copies x 16 steps = 2,048
samples an update, a 12-128-128-7 network) against atul. "Rollout" time is from the weights'
``ray.put`` to the last rollout received (collection, GAE, serialisation, transfer); the
learner's update is timed apart; the actors' start-up is left out (``Driver.ready``). Every figure is measured here, none assumed."""

import argparse
import json
import os
import pickle
import time

import numpy as np

from soccerlab import PenRun, PenWorker


def config(updates, hidden):
    return dict(workers=8, copies=16, horizon=16, hidden=hidden, steps=updates * 2048,
                eval_games=0, seed=1)


def in_process(cfg):
    """The same logical workers one after another in this process: no Ray, no copies."""
    text = json.dumps(cfg)
    run = PenRun(text)
    workers = [PenWorker(text, w) for w in range(cfg["workers"])]
    rollout = learn = 0.0
    sample = None
    while not run.done:
        t0 = time.perf_counter()
        opp = run.begin_update()
        params = run.params()
        rs = [w.collect(run.updates, params, opp[i]) for i, w in enumerate(workers)]
        t1 = time.perf_counter()
        run.finish_update(rs)
        learn += time.perf_counter() - t1
        rollout += t1 - t0
        sample = rs[0]
    return run, rollout, learn, sample


def with_ray(cfg, actors):
    import soccerlab.ray as slray

    import ray

    d = slray.Driver(cfg, actors=actors, actor_options={"num_cpus": 1})
    try:
        d.ready()
        nodes = set(ray.get([x.node.remote() for x in d.actors]))
        run = d.train()
    finally:
        d.shutdown()
    return run, d.rollout_seconds, d.learn_seconds, len(nodes)


def overhead(cfg, calls=21):
    """Where one update's rollout time goes with one actor: the round trip of an actor call
    carrying the weights' reference, the whole collect call, and the part of it spent in the
    actor (the median of ``calls`` calls each)."""
    import ray

    text = json.dumps(cfg)

    @ray.remote(num_cpus=1)
    class Probe:
        def __init__(self):
            self.workers = [PenWorker(text, w) for w in range(cfg["workers"])]
            self.update = 0

        def noop(self, params):
            return 0

        def collect(self, params):
            t = time.perf_counter()
            out = [w.collect(self.update, params, None) for w in self.workers]
            self.update += 1
            return out, time.perf_counter() - t

    probe = Probe.remote()
    params = ray.put(PenRun(text).params())
    ray.get(probe.noop.remote(params))
    noop, whole, inside = [], [], []
    for _ in range(calls):
        t = time.perf_counter()
        ray.get(probe.noop.remote(params))
        noop.append(time.perf_counter() - t)
        t = time.perf_counter()
        _, inner = ray.get(probe.collect.remote(params))
        whole.append(time.perf_counter() - t)
        inside.append(inner)
    ray.kill(probe)
    med = lambda v: sorted(v)[len(v) // 2] * 1000  # noqa: E731
    print(f"one actor call: round trip {med(noop):.2f} ms; collecting the {cfg['workers']} "
          f"workers {med(whole):.2f} ms, {med(inside):.2f} ms of it in the actor (medians of "
          f"{calls})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=8)
    ap.add_argument("--hidden", default="128,128")
    ap.add_argument("--address", default=None,
                    help="an existing Ray cluster (default: a local ray.init with 2 CPUs)")
    ap.add_argument("--actors", default="1,2", help="actor counts to time, comma-separated")
    a = ap.parse_args()
    hidden = [int(x) for x in a.hidden.split(",")]
    cfg = config(a.updates, hidden)
    samples = a.updates * 2048
    run, rollout, learn, sample = in_process(cfg)
    params = run.params().size
    ref = run.policy_bytes()
    print(f"network 12-{'-'.join(map(str, hidden))}-7: {params} parameters, "
          f"{params * 4} bytes of weights")
    fields = {k: v.nbytes for k, v in sample.items() if isinstance(v, np.ndarray)}
    n = sample["logp"].size
    per_sample = sum(v for k, v in fields.items() if k != "last_values") / n
    learner_needs = sum(fields[k] for k in
                        ["obs", "actions", "logp", "values", "advantages", "returns"]) / n
    print(f"rollout dict of one worker ({n} samples): {len(pickle.dumps(sample, protocol=5))} "
          f"bytes pickled; arrays {per_sample:.0f} bytes/sample ({learner_needs:.0f} of them "
          f"read by the learner), worker state {len(sample['state'])} bytes")
    print(f"in process, no Ray: rollouts {samples / rollout:,.0f} steps/s, "
          f"learner {learn / a.updates * 1000:.0f} ms/update")
    import ray

    if a.address:
        ray.init(address=a.address, _node_ip_address=a.address.split(":")[0], log_to_driver=False)
        nodes = sum(1 for n in ray.nodes() if n["Alive"])
        print(f"cluster at {a.address}: {nodes} nodes, {ray.cluster_resources().get('CPU', 0):g} CPUs")
    else:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        overhead(cfg)
        for actors in [int(x) for x in a.actors.split(",")]:
            r, ro, le, nodes = with_ray(cfg, actors)
            same = r.policy_bytes() == ref
            where = f" on {nodes} node(s)"
            print(f"ray, {actors} actor process(es){where}: rollouts {samples / ro:,.0f} steps/s, "
                  f"learner {le / a.updates * 1000:.0f} ms/update, same weights: {same}")
    finally:
        ray.shutdown()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
