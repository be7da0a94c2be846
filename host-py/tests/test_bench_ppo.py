"""host-py/bench_ppo.py, the NumPy PPO baseline: its gradient against finite differences, its
GAE against a per-sample loop, one update from scratch, and the script end to end (NumPy only)."""

import importlib.util
import math
import pathlib
import subprocess
import sys

import numpy as np

SCRIPT = pathlib.Path(__file__).resolve().parents[1] / "bench_ppo.py"
spec = importlib.util.spec_from_file_location("bench_ppo", SCRIPT)
B = importlib.util.module_from_spec(spec)
spec.loader.exec_module(B)


def test_gradient_matches_finite_differences():
    rng = np.random.default_rng(0)
    net = B.Mlp(rng, sizes=(B.OBS, 16, 16, B.OUTPUTS), dtype=np.float64)  # small: fast
    b = 32
    x = rng.normal(size=(b, B.OBS))
    a = rng.integers(0, 2, (b, B.HEADS)).astype(np.float64)
    d, _ = B.head_stats(net.forward(x)[0])
    # Old log-probabilities spread so that some ratios are clipped and some are not.
    logp_old = B.log_prob(d, a) + rng.normal(scale=0.3, size=b)
    adv, ret = rng.normal(size=b), rng.normal(size=b)
    _, gout, acts, stats = B.minibatch_loss(net, x, a, logp_old, adv, ret)
    assert 0.05 < stats[4] < 0.95
    net.backward(acts, gout)
    grad = net.grad.copy()
    h = 1e-6
    for i in rng.choice(net.n, 60, replace=False):
        p = net.flat[i]
        net.flat[i] = p + h
        up = B.minibatch_loss(net, x, a, logp_old, adv, ret)[0]
        net.flat[i] = p - h
        down = B.minibatch_loss(net, x, a, logp_old, adv, ret)[0]
        net.flat[i] = p
        assert abs((up - down) / (2 * h) - grad[i]) <= 1e-5 * (abs(grad[i]) + 1e-4)


def test_gae_matches_a_per_sample_loop():
    rng = np.random.default_rng(1)
    t, e = 6, 4
    f = np.float32
    rew = rng.normal(size=(t, e)).astype(f)
    val = rng.normal(size=(t, e)).astype(f)
    term = rng.random((t, e)) < 0.2
    trunc = rng.random((t, e)) < 0.2
    final = np.where(trunc & ~term, rng.normal(size=(t, e)), 0).astype(f)
    last = rng.normal(size=e).astype(f)
    adv, ret = B.gae(rew, val, term, trunc, final, last)
    for c in range(e):
        a = 0.0
        for s in range(t - 1, -1, -1):
            if term[s, c]:
                delta, a = rew[s, c] - val[s, c], 0.0
            elif trunc[s, c]:
                delta, a = rew[s, c] + B.GAMMA * final[s, c] - val[s, c], 0.0
            else:
                v_next = last[c] if s == t - 1 else val[s + 1, c]
                delta = rew[s, c] + B.GAMMA * v_next - val[s, c]
            a = delta + B.GAMMA * B.LAMBDA * a
            assert math.isclose(adv[s, c], a, rel_tol=1e-5, abs_tol=1e-5)
            assert math.isclose(ret[s, c], a + val[s, c], rel_tol=1e-5, abs_tol=1e-5)


def test_one_update_from_scratch():
    r = B.spawn_numpy(1, 1, seed=3, warmup=0)  # one BLAS thread: two are slow on a busy machine
    assert r["steps"] == 2048 and r["steps_per_s"] > 0
    (row,) = r["rows"]
    pl, vl, ent, kl, clip = row["stats"]
    # A fresh network: nearly uniform heads, small steps.
    assert abs(ent - 3 * math.log(2)) < 0.05
    assert 0 <= kl < 0.05 and 0 <= clip < 0.5
    assert all(map(math.isfinite, (pl, vl)))
    assert min(row["wins"], row["draws"], row["losses"]) >= 0


def test_script_runs_and_reads_soccerlab_reports():
    p = subprocess.run(
        [sys.executable, str(SCRIPT), "--updates", "1", "--threads", "1", "--no-soccerlab",
         "--learn-updates", "0"],
        capture_output=True, text=True, timeout=60,
    )
    assert p.returncode == 0, p.stderr
    assert "| 1 |" in p.stdout
    line = "This process: 40960 steps in 2.3 s (17629 steps/s, rollouts and updates)."
    m = B.REPORT_LINE.search(line)
    assert m and (m[1], m[2], m[3]) == ("40960", "2.3", "17629")
