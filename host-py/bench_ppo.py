"""PPO training throughput: soccerlab's own trainer against a plain NumPy PPO over the Python host.

    python host-py/bench_ppo.py [--updates 20] [--threads 1|2|both] [--repeats R]
                                [--learn-updates N] [--soccerlab PATH]

The baseline is what someone would write without soccerlab's trainer: soccerlab.VecEnv for the
environments, NumPy for everything else (no torch), the same algorithm and hyperparameters as
`soccerlab pen train`'s defaults (host-std/src/pen/train.rs `RunConfig::default()`, the loss of
core/src/learn/ppo.rs):

- network 12 -> 128 -> 128 -> 7 (ReLU), outputs the logits of three 2-way heads (left, right,
  jump) then one value; PyTorch's default init U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weights
  and biases; Adam (0.9, 0.999, eps 1e-8) at lr 3e-4, PyTorch's formula;
- Pen Football versus the atul bot, default preset, score reward (+-100 a goal), games cut at
  1,800 ticks; 128 copies (soccerlab's 8 workers x 16 copies), the learner on both sides as
  soccerlab's default `sides = both` (64 copies as red, 64 as blue), 16 steps a copy: 2,048
  samples an update; actions sampled per head (left | right << 1 | jump << 2);
- GAE gamma 0.99, lambda 0.95; a truncated game bootstraps from the value of its final
  observation (VecEnv.final_observations()), the last step of the rollout from the value of the
  observation after it; episodes run across rollouts;
- 10 epochs of shuffled minibatches of 256: clipped surrogate (0.2), 0.5 x mean (V - R)^2 (no
  1/2), entropy bonus 0.01 x mean of the entropy summed over heads; no advantage
  normalisation, no gradient clipping; the gradient written out by hand (the gradient of a
  `max` split between equal branches, as torch.max does).

Everything is batched: one forward for the 128 copies per step, one forward and one backward
per minibatch, Adam over one flat float32 array. Loops run over time steps, minibatches and
layers only, never over samples.

Throughput is learner environment steps per second, rollouts (environment steps, inference,
GAE) and updates included, over `--updates` updates after one warm-up update. Each NumPy run
is a fresh process with OPENBLAS_NUM_THREADS / OMP_NUM_THREADS / MKL_NUM_THREADS set to the
thread count before NumPy is imported (the count NumPy really uses is read back with
threadpoolctl when it is installed), and its VecEnv gets the same number of threads.
soccerlab's trainer is the release CLI (`target/release/soccerlab`, built with `cargo build
--release -p soccerlab-cli` when missing), run for the same number of steps with `--threads`
T, no evaluations and no saved policies; its figure is the report's "This process: N steps
in S s (R steps/s ...)" line, which includes its first update and its checkpoints (so it is,
if anything, a little low). soccerlab's rollout / update split is estimated from a second run
with `--epochs 1`. Runs alternate NumPy / soccerlab per thread count so that load from other
users of the machine falls on both, and ratios are taken per repeat.

Two more columns keep the comparison honest: soccerlab at T threads against the best NumPy run
at <= T threads (OpenBLAS with 2 threads is slower than with 1 at these sizes, 256 x 128
matrices, and collapses when the cores are shared), and steps per CPU-second (all threads of
the process), which other users of the machine disturb much less than steps per second.

The learning check trains the NumPy PPO for `--learn-updates` updates and prints its mean score
against atul (win 1, draw 1/2, loss 0, over the games that finished) in the first and the last
fifth of the updates, beside soccerlab's own run of the same length from its metrics.csv.
"""

import argparse
import csv
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

# RunConfig::default() of host-std/src/pen/train.rs.
OBS, HIDDEN, OUTPUTS, HEADS = 12, (128, 128), 7, 3
COPIES = 8 * 16  # workers x copies
HORIZON = 16
EPOCHS, MINIBATCH = 10, 256
LR, BETA1, BETA2, EPS = 3e-4, 0.9, 0.999, 1e-8
CLIP, VF_COEF, ENT_COEF = 0.2, 0.5, 0.01
GAMMA, LAMBDA = 0.99, 0.95

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")
F32 = np.float32


# ------------------------------------------------------------------------------------------
# The network and Adam.


class Mlp:
    """12-128-128-7 ReLU MLP with its parameters (and gradients) in one flat float32 array;
    weights stored (in, out) so a layer is x @ W + b."""

    def __init__(self, rng, sizes=(OBS, *HIDDEN, OUTPUTS), dtype=F32):
        self.sizes = sizes
        shapes = []
        for n_in, n_out in zip(sizes[:-1], sizes[1:]):
            shapes += [(n_in, n_out), (n_out,)]
        self.n = sum(int(np.prod(s)) for s in shapes)
        self.flat = np.empty(self.n, dtype)
        self.grad = np.zeros(self.n, dtype)
        self.params, self.grads = self._views(self.flat, shapes), self._views(self.grad, shapes)
        for k in range(len(sizes) - 1):
            bound = 1.0 / np.sqrt(sizes[k])
            for p in self.params[2 * k : 2 * k + 2]:
                p[...] = rng.uniform(-bound, bound, p.shape)

    @staticmethod
    def _views(flat, shapes):
        out, i = [], 0
        for s in shapes:
            k = int(np.prod(s))
            out.append(flat[i : i + k].reshape(s))
            i += k
        return out

    def forward(self, x):
        """Outputs and the activations backward() needs."""
        acts = [x]
        layers = len(self.sizes) - 1
        for k in range(layers):
            w, b = self.params[2 * k], self.params[2 * k + 1]
            h = x @ w
            h += b
            if k < layers - 1:
                np.maximum(h, 0, out=h)
                acts.append(h)
            x = h
        return x, acts

    def backward(self, acts, gout):
        """Gradient of the loss into self.grad, given d loss / d outputs."""
        g = gout
        for k in range(len(self.sizes) - 2, -1, -1):
            w = self.params[2 * k]
            np.matmul(acts[k].T, g, out=self.grads[2 * k])
            np.sum(g, axis=0, out=self.grads[2 * k + 1])
            if k > 0:
                g = g @ w.T
                g *= acts[k] > 0


class Adam:
    """torch.optim.Adam (no weight decay) over one flat array."""

    def __init__(self, n, lr=LR):
        self.m, self.v = np.zeros(n, F32), np.zeros(n, F32)
        self.t, self.lr = 0, lr
        self.tmp = np.empty(n, F32)

    def step(self, p, g):
        self.t += 1
        self.m += (1 - BETA1) * (g - self.m)
        self.v *= BETA2
        self.v += (1 - BETA2) * g * g
        step = self.lr / (1 - BETA1**self.t)
        bc2 = np.sqrt(1 - BETA2**self.t)
        d = self.tmp
        np.sqrt(self.v, out=d)
        d /= F32(bc2)
        d += F32(EPS)
        np.divide(self.m, d, out=d)
        d *= F32(-step)
        p += d


# ------------------------------------------------------------------------------------------
# Two-way heads: with d = z1 - z0, p(1) = sigmoid(d); this is log-softmax over each pair.


def head_stats(out):
    """d (B, 3) and p1 = P(pressed) (B, 3) from the outputs."""
    d = out[:, 1:6:2] - out[:, 0:6:2]
    p1 = 1.0 / (1.0 + np.exp(-d))
    return d, p1


def log_prob(d, a):
    """Sum over heads of log p(a_h); a in {0, 1}, (B, 3)."""
    s = 2 * a - 1
    return -np.logaddexp(0, -s * d).sum(axis=1)


# ------------------------------------------------------------------------------------------
# Rollouts.


class Rollouts:
    """128 copies of Pen Football versus atul: half with the learner as red, half as blue."""

    def __init__(self, seed, env_threads):
        import soccerlab

        half = COPIES // 2
        self.vecs = [
            soccerlab.VecEnv(
                soccerlab.Env.pen(mode="versus", opponent="atul", preset="default", side=side),
                half,
                threads=env_threads,
            )
            for side in ("red", "blue")
        ]
        self.half = half
        self.obs = np.concatenate(
            [v.reset(seed + i * half)[:, 0, :] for i, v in enumerate(self.vecs)]
        )
        self.rng = np.random.default_rng(seed)
        e, t = COPIES, HORIZON
        self.b_obs = np.empty((t, e, OBS), F32)
        self.b_act = np.empty((t, e, HEADS), F32)
        self.b_logp = np.empty((t, e), F32)
        self.b_val = np.empty((t, e), F32)
        self.b_rew = np.empty((t, e), F32)
        self.b_term = np.empty((t, e), bool)
        self.b_trunc = np.empty((t, e), bool)
        self.b_final = np.zeros((t, e), F32)

    def collect(self, net):
        """horizon steps of every copy; returns the flattened rollout and a tally."""
        wins = draws = losses = 0
        acts = np.empty((COPIES, 1), np.int64)
        for t in range(HORIZON):
            obs = self.obs
            out, _ = net.forward(obs)
            d, p1 = head_stats(out)
            a = (self.rng.random((COPIES, HEADS), dtype=F32) < p1).astype(F32)
            self.b_obs[t] = obs
            self.b_act[t] = a
            self.b_logp[t] = log_prob(d, a)
            self.b_val[t] = out[:, 6]
            ai = a.astype(np.int64)
            acts[:, 0] = ai[:, 0] | ai[:, 1] << 1 | ai[:, 2] << 2
            new_obs = np.empty_like(obs)
            for i, v in enumerate(self.vecs):
                sl = slice(i * self.half, (i + 1) * self.half)
                o, r, term, trunc = v.step(acts[sl])
                new_obs[sl] = o[:, 0, :]
                self.b_rew[t, sl] = r[:, 0]
                self.b_term[t, sl] = term
                self.b_trunc[t, sl] = trunc
                cut = trunc & ~term
                self.b_final[t, sl] = 0.0
                if cut.any():
                    fo = v.final_observations()[cut, 0, :]
                    self.b_final[t, sl][cut] = net.forward(fo)[0][:, 6]
            self.obs = new_obs
            done = self.b_term[t] | self.b_trunc[t]
            if done.any():
                r = self.b_rew[t][done]
                tm = self.b_term[t][done]
                wins += int((tm & (r > 0)).sum())
                losses += int((tm & (r < 0)).sum())
                draws += int(done.sum()) - int((tm & (r != 0)).sum())
        last = net.forward(self.obs)[0][:, 6]
        adv, ret = gae(self.b_rew, self.b_val, self.b_term, self.b_trunc, self.b_final, last)
        n = HORIZON * COPIES
        batch = (
            self.b_obs.reshape(n, OBS).copy(),
            self.b_act.reshape(n, HEADS).copy(),
            self.b_logp.reshape(n).copy(),
            adv.reshape(n),
            ret.reshape(n),
        )
        return batch, (wins, draws, losses)


def gae(rew, val, term, trunc, final, last):
    """Time-major (T, E) GAE (core/src/learn/gae.rs, truncation bootstrapped)."""
    t_len = rew.shape[0]
    done = term | trunc
    nxt = np.concatenate([val[1:], last[None]])
    v_next = np.where(done, np.where(trunc & ~term, final, F32(0)), nxt)
    delta = (rew + F32(GAMMA) * v_next) - val
    keep = F32(GAMMA * LAMBDA) * (~done)
    adv = np.empty_like(rew)
    a = np.zeros(rew.shape[1], F32)
    for t in range(t_len - 1, -1, -1):
        a = delta[t] + keep[t] * a
        adv[t] = a
    return adv, adv + val


# ------------------------------------------------------------------------------------------
# The PPO update.


def minibatch_loss(net, x, a, logp_old, A, R):
    """PPO loss of one minibatch (core/src/learn/ppo.rs), its gradient with respect to the
    outputs, the activations for backward, and (policy loss, value loss, entropy, approx kl,
    clip fraction)."""
    dt = net.flat.dtype.type
    b = x.shape[0]
    out, acts = net.forward(x)
    d, p1 = head_stats(out)
    logp = log_prob(d, a)
    ratio = np.exp(logp - logp_old)
    lo_c, hi_c = dt(1 - CLIP), dt(1 + CLIP)
    rc = np.clip(ratio, lo_c, hi_c)
    s1, s2 = -A * ratio, -A * rc
    # d max(s1, s2) / d ratio, split between equal branches as torch.max; clip passes the
    # gradient inside [1 - eps, 1 + eps], bounds included.
    w1 = (s1 > s2) + dt(0.5) * (s1 == s2)
    inside = (ratio >= lo_c) & (ratio <= hi_c)
    g_ratio = -A * (w1 + (1 - w1) * inside)
    g_logp = g_ratio * ratio / dt(b)
    # d log p / d d = a - p1; d H / d d = -d p1 (1 - p1) per head (d = z1 - z0).
    g_d = g_logp[:, None] * (a - p1) + dt(ENT_COEF / b) * d * (p1 * (1 - p1))
    gout = np.empty_like(out)
    gout[:, 1:6:2] = g_d
    gout[:, 0:6:2] = -g_d
    v = out[:, 6]
    gout[:, 6] = dt(2 * VF_COEF / b) * (v - R)
    ent = (p1 * np.logaddexp(0, -d) + (1 - p1) * np.logaddexp(0, d)).sum(axis=1)
    pl, vl, el = np.maximum(s1, s2).mean(), ((v - R) ** 2).mean(), ent.mean()
    loss = pl + VF_COEF * vl - ENT_COEF * el
    stats = (pl, vl, el, ((ratio - 1) - np.log(ratio)).mean(), (~inside).mean())
    return loss, gout, acts, stats


def ppo_update(net, opt, batch, rng):
    obs, act, logp_old, adv, ret = batch
    n = obs.shape[0]
    stats = np.zeros(5)  # policy loss, value loss, entropy, approx kl, clip fraction
    steps = 0
    for _ in range(EPOCHS):
        order = rng.permutation(n)
        for s in range(0, n, MINIBATCH):
            idx = order[s : s + MINIBATCH]
            mb = (obs[idx], act[idx], logp_old[idx], adv[idx], ret[idx])
            _, gout, acts, st = minibatch_loss(net, *mb)
            net.backward(acts, gout)
            opt.step(net.flat, net.grad)
            steps += 1
            stats += st
    return stats / steps


# ------------------------------------------------------------------------------------------
# One NumPy run (a child process whose BLAS threads were set before NumPy was imported).


def blas_threads():
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        env = {k: os.environ[k] for k in THREAD_VARS if k in os.environ}
        return None, f"threadpoolctl not installed; env {env or 'unset'}"
    info = [i for i in threadpool_info() if i.get("user_api") == "blas"]
    if not info:
        return None, "no BLAS found by threadpoolctl"
    return info[0]["num_threads"], f"{info[0]['internal_api']} {info[0].get('version', '')}".strip()


def numpy_run(updates, seed=1, env_threads=1, warmup=1):
    """Trains for warmup + updates updates; timings exclude the warm-up."""
    rng = np.random.default_rng(seed)
    net = Mlp(rng)
    opt = Adam(net.n)
    roll = Rollouts(seed, env_threads)
    shuffle = np.random.default_rng(seed + 1)
    t_roll = t_upd = cpu = 0.0
    rows = []
    for u in range(warmup + updates):
        c0 = time.process_time()
        t0 = time.perf_counter()
        batch, (w, d, l) = roll.collect(net)
        t1 = time.perf_counter()
        stats = ppo_update(net, opt, batch, shuffle)
        t2 = time.perf_counter()
        if not np.isfinite(net.flat).all():
            raise RuntimeError(f"NumPy PPO diverged at update {u + 1}")
        if u >= warmup:
            t_roll += t1 - t0
            t_upd += t2 - t1
            cpu += time.process_time() - c0
        rows.append({"update": u + 1, "wins": w, "draws": d, "losses": l, "stats": stats.tolist()})
    n, info = blas_threads()
    steps = updates * HORIZON * COPIES
    return {
        "steps": steps,
        "rollout_s": t_roll,
        "update_s": t_upd,
        "steps_per_s": steps / (t_roll + t_upd) if updates else 0.0,
        "steps_per_cpu_s": steps / cpu if cpu > 0 else float("nan"),
        "blas_threads": n,
        "blas": info,
        "env_threads": env_threads,
        "rows": rows,
    }


def spawn_numpy(updates, threads, seed, env_threads=1, warmup=1):
    """A NumPy run in a fresh process with `threads` BLAS threads (None: NumPy's default)."""
    env = dict(os.environ)
    if threads is not None:
        for k in THREAD_VARS:
            env[k] = str(threads)
    args = [sys.executable, os.path.abspath(__file__), "--_child", str(updates), str(seed),
            str(env_threads), str(warmup)]
    p = subprocess.run(args, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"NumPy run failed:\n{p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


# ------------------------------------------------------------------------------------------
# soccerlab's trainer.


def soccerlab_binary(path):
    if path is None:
        path = os.path.join(ROOT, "target", "release", "soccerlab")
        if not os.path.exists(path):
            print("building soccerlab-cli (cargo build --release -p soccerlab-cli) ...", flush=True)
            cmd = ["cargo", "build", "--release", "-p", "soccerlab-cli"]
            subprocess.run(cmd, cwd=ROOT, check=True)
    if not os.path.exists(path):
        sys.exit(f"no soccerlab binary at {path}")
    return path


REPORT_LINE = re.compile(r"This process: (\d+) steps in ([\d.]+) s \(([\d.]+) steps/s")


def soccerlab_run(binary, steps, threads, seed=1, epochs=EPOCHS):
    out = tempfile.mkdtemp(prefix="bench-ppo-")
    try:
        cmd = [binary, "pen", "train", "--out", out, "--force", "--steps", str(steps), "--quiet",
               "--threads", str(threads), "--eval-every", "0", "--eval-games", "0",
               "--save-every", "0", "--seed", str(seed), "--epochs", str(epochs)]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
        if p.returncode != 0:
            sys.exit(f"soccerlab pen train failed:\n{p.stderr}")
        with open(os.path.join(out, "report.md")) as f:
            m = REPORT_LINE.search(f.read())
        if not m:
            sys.exit("no 'This process: ...' line in soccerlab's report.md")
        with open(os.path.join(out, "metrics.csv")) as f:
            rows = [
                {
                    "update": int(r["update"]),
                    "wins": int(r["wins_red"]) + int(r["wins_blue"]),
                    "draws": int(r["draws_red"]) + int(r["draws_blue"]),
                    "losses": int(r["losses_red"]) + int(r["losses_blue"]),
                }
                for r in csv.DictReader(f)
            ]
        return {"steps": int(m[1]), "secs": float(m[2]), "steps_per_s": float(m[3]),
                "process_wall_s": wall,
                "steps_per_cpu_s": int(m[1]) / cpu if cpu > 0 else float("nan"),
                "rows": rows}
    finally:
        shutil.rmtree(out, ignore_errors=True)


# ------------------------------------------------------------------------------------------
# Reporting.


def score(rows):
    w = sum(r["wins"] for r in rows)
    d = sum(r["draws"] for r in rows)
    g = w + d + sum(r["losses"] for r in rows)
    return ((w + 0.5 * d) / g if g else float("nan")), g


def span(xs):
    xs = sorted(xs)
    med = xs[len(xs) // 2] if len(xs) % 2 else 0.5 * (xs[len(xs) // 2 - 1] + xs[len(xs) // 2])
    if len(xs) == 1:
        return f"{med:8.0f}"
    return f"{med:8.0f} ({xs[0]:.0f}-{xs[-1]:.0f})"


def learning_check(updates, binary, seed):
    print(f"\nLearning check: {updates} updates ({updates * HORIZON * COPIES} steps), mean score "
          "against atul (win 1, draw 1/2, loss 0) over the games finished in the first and the "
          "last fifth of the updates")
    k = max(1, updates // 5)
    runs = {"numpy PPO": spawn_numpy(updates, 1, seed, warmup=0)["rows"]}
    if binary:
        runs["soccerlab"] = soccerlab_run(binary, updates * HORIZON * COPIES, 0, seed)["rows"]
    for name, rows in runs.items():
        (s0, g0), (s1, g1) = score(rows[:k]), score(rows[-k:])
        line = (f"  {name:<10} updates 1-{k}: {s0:.3f} ({g0} games)   "
                f"updates {updates - k + 1}-{updates}: {s1:.3f} ({g1} games)")
        if "stats" in rows[-1]:
            line += f"   entropy {rows[0]['stats'][2]:.2f} -> {rows[-1]['stats'][2]:.2f}"
        print(line)


def ms(x):
    return f"{1e3 * x:.0f}"


def ratio_text(rs):
    rs = sorted(rs)
    med = rs[len(rs) // 2] if len(rs) % 2 else 0.5 * (rs[len(rs) // 2 - 1] + rs[len(rs) // 2])
    return f"{med:.2f}x" + (f" ({rs[0]:.2f}-{rs[-1]:.2f})" if len(rs) > 1 else "")


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--_child":
        updates, seed, env_threads, warmup = map(int, sys.argv[2:6])
        print(json.dumps(numpy_run(updates, seed, env_threads, warmup)))
        return
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog="See the module docstring (head of this file) for what is measured and how.",
    )
    p.add_argument("--updates", type=int, default=20,
                   help="timed updates per run, after 1 warm-up (default 20)")
    p.add_argument("--threads", choices=("1", "2", "both"), default="both",
                   help="BLAS threads of the NumPy PPO and --threads of soccerlab (default both)")
    p.add_argument("--env-threads", default="1",
                   help="VecEnv threads of the NumPy PPO: a number, or 'same' for the BLAS count "
                   "(default 1: VecEnv's default, and faster for 64 copies a VecEnv)")
    p.add_argument("--repeats", type=int, default=1,
                   help="runs per configuration; the table shows median (min-max)")
    p.add_argument("--learn-updates", type=int, default=100,
                   help="updates of the learning check (0: skip it; default 100)")
    p.add_argument("--soccerlab", metavar="PATH",
                   help="soccerlab CLI (default target/release/soccerlab, built when missing)")
    p.add_argument("--no-soccerlab", action="store_true", help="time the NumPy PPO only")
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    if args.updates < 1 or args.repeats < 1 or args.learn_updates < 0:
        p.error("--updates and --repeats must be at least 1, --learn-updates at least 0")
    if args.env_threads != "same" and not args.env_threads.isdigit():
        p.error("--env-threads takes a number or 'same'")

    binary = None if args.no_soccerlab else soccerlab_binary(args.soccerlab)
    threads = [1, 2] if args.threads == "both" else [int(args.threads)]
    samples = HORIZON * COPIES
    steps = args.updates * samples
    print(f"PPO throughput, {args.updates} updates x {samples} samples = {steps} learner steps "
          f"per run, {os.cpu_count()} cores, {args.repeats} repeat(s); load average "
          f"{os.getloadavg()[0]:.1f} at the start")
    res = {t: {"np": [], "sl": [], "sl1": []} for t in threads}
    for rep in range(args.repeats):
        for t in threads:
            et = t if args.env_threads == "same" else int(args.env_threads)
            r = spawn_numpy(args.updates, t, args.seed, env_threads=et)
            res[t]["np"].append(r)
            msg = (f"  [{rep + 1}] numpy T={t}: {r['steps_per_s']:6.0f} steps/s (BLAS threads "
                   f"{r['blas_threads']}, {r['blas']}; VecEnv threads {r['env_threads']})")
            if binary:
                sl = soccerlab_run(binary, steps, t, args.seed)
                # The same run with 1 epoch: t(10) - t(1) = 9 epochs of updates.
                sl1 = soccerlab_run(binary, steps, t, args.seed, epochs=1)
                res[t]["sl"].append(sl)
                res[t]["sl1"].append(sl1)
                msg += f"   soccerlab --threads {t}: {sl['steps_per_s']:6.0f} steps/s"
            print(msg, flush=True)

    print("\nsteps/s: median (min-max) over repeats; ms per update of 2,048 samples (medians); "
          "ratios per repeat (runs back to back), median (min-max)\n")
    head = "| threads | numpy PPO steps/s | numpy rollout ms | numpy update ms |"
    if binary:
        head += (" soccerlab steps/s | soccerlab rollout ms (est.) | soccerlab update ms (est.) "
                 "| soccerlab / numpy, same T | soccerlab / best numpy at <= T |")
    print(head)
    print("|" + "---|" * head.count(" |"))
    for t in threads:
        nps = [r["steps_per_s"] for r in res[t]["np"]]
        ro = np.median([r["rollout_s"] / args.updates for r in res[t]["np"]])
        up = np.median([r["update_s"] / args.updates for r in res[t]["np"]])
        row = f"| {t} | {span(nps)} | {ms(ro)} | {ms(up)} |"
        if binary:
            sls = [s["steps_per_s"] for s in res[t]["sl"]]
            t10 = np.array([samples / s["steps_per_s"] for s in res[t]["sl"]])
            t1 = np.array([samples / s["steps_per_s"] for s in res[t]["sl1"]])
            epoch = (t10 - t1) / (EPOCHS - 1)
            if all(u in threads for u in range(1, t + 1)):
                best = [max(res[u]["np"][k]["steps_per_s"] for u in range(1, t + 1))
                        for k in range(args.repeats)]
                best_text = ratio_text([s / b for s, b in zip(sls, best)])
            else:
                best_text = "- (needs --threads both)"
            row += (f" {span(sls)} | {ms(np.median(t1 - epoch))} | {ms(np.median(EPOCHS * epoch))} "
                    f"| {ratio_text([s / n for s, n in zip(sls, nps)])} | {best_text} |")
        print(row)
    if binary:
        print("\nsoccerlab's split is estimated from a second run with --epochs 1 "
              "(rollout = t(1) - epoch, update = 10 x epoch, epoch = (t(10) - t(1)) / 9); "
              "its rollout figure also holds its per-update bookkeeping and checkpoints.")
        # Steps per CPU-second suffer less from other users of the machine than steps per
        # second; soccerlab's count is its whole process (start-up, checkpoints, the plots
        # written at the end), the NumPy one only its timed updates.
        print("\nsteps per CPU-second (all threads; less sensitive to load from other users): "
              "median (min-max)\n")
        print("| threads | numpy PPO | soccerlab (whole process) | soccerlab / numpy |")
        print("|---|---|---|---|")
        for t in threads:
            nc = [r["steps_per_cpu_s"] for r in res[t]["np"]]
            sc = [s["steps_per_cpu_s"] for s in res[t]["sl"]]
            rs = ratio_text([s / n for s, n in zip(sc, nc)])
            print(f"| {t} | {span(nc)} | {span(sc)} | {rs} |")
    if args.learn_updates:
        learning_check(args.learn_updates, binary, args.seed)


if __name__ == "__main__":
    main()
