"""Trained policies, rewards, Elo and recordings from Python: the same games and actions as
the CLI, read with the CLI's own code."""

import os
import pathlib
import subprocess

import gymnasium
import numpy as np
import pytest

import soccerlab
from soccerlab import Elo, Env, Policy

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli():
    """The release CLI (built by .ci/test before the Python tests; built here if not)."""
    exe = ROOT / "target" / "release" / "soccerlab"
    if not exe.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-q", "-p", "soccerlab-cli"], cwd=ROOT, check=True
        )
    return str(exe)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A tiny policy trained by the CLI (a few updates: it plays, it is not good)."""
    out = tmp_path_factory.mktemp("run") / "pen"
    subprocess.run(
        [cli(), "pen", "train", "--out", str(out), "--steps", "4096", "--workers", "2",
         "--copies", "4", "--horizon", "8", "--hidden", "16,16", "--minibatch", "32",
         "--epochs", "2", "--eval-games", "0",
         "--quiet"],
        check=True, capture_output=True,
    )
    return out


def test_the_cli_and_python_play_the_same_game_from_the_same_seed(tmp_path):
    # The CLI records blue's random bot against a do-nothing red; Python's versus
    # environment seats the same bot on blue with the same seed: every digest agrees with the
    # two-player game driven by the recorded keys.
    t = tmp_path / "g.slpt"
    subprocess.run(
        [cli(), "pen", "watch", "--red", "dummy", "--blue", "random", "--seed", "5",
         "--preset", "default", "--first-goal", "--ticks", "400", "--out",
         str(tmp_path / "g.gif"), "--trajectory", str(t)],
        check=True, capture_output=True,
    )
    rec = soccerlab.load_trajectory(str(t))
    assert rec["seed"] == 5 and rec["blue"] == "random" and rec["keys"].shape[1] == 2
    versus = Env.pen(mode="versus", opponent="random", preset="default", max_ticks=400)
    two = Env.pen(mode="two_player", preset="default", max_ticks=400)
    versus.reset(5)
    two.reset(5)
    for k, (red, blue) in enumerate(rec["keys"]):
        assert red == 0
        # Game keys to blue's own frame: left and right swap.
        own = (blue & 4) | ((blue & 1) << 1) | ((blue & 2) >> 1)
        _, t1, u1 = versus.step([0])
        _, t2, u2 = two.step([0, int(own)])
        assert (t1, u1) == (t2, u2), k
        assert versus.observe_all()[0].tolist() == two.observe(0).tolist(), k
    assert versus.is_over and two.is_over


def test_a_trained_policy_acts_as_the_cli_plays_it(trained, tmp_path):
    t = tmp_path / "p.slpt"
    subprocess.run(
        [cli(), "pen", "watch", "--red", f"net:{trained}", "--blue", "atul", "--seed", "2",
         "--preset", "default", "--first-goal", "--ticks", "300", "--out",
         str(tmp_path / "p.gif"), "--trajectory", str(t)],
        check=True, capture_output=True,
    )
    keys = soccerlab.load_trajectory(str(t))["keys"]
    pol = Policy.load(str(trained))
    assert pol.hidden == [16, 16] and pol.steps == 4096
    env = Env.pen(mode="versus", opponent="atul", preset="default", max_ticks=300)
    env.reset(2)
    seen = []
    for red, _ in keys:
        obs = env.observe(0)
        a = pol.act(obs)
        assert a == red  # red's keys are its own frame
        seen.append(obs)
        env.step([a])
    # A batch gives the same actions as one observation at a time.
    batch = np.stack(seen)
    assert pol.act_batch(batch).tolist() == [int(k) for k in keys[:, 0]]
    out = pol.outputs(seen[0])
    assert out.shape == (7,) and np.all(np.isfinite(out))


@pytest.fixture(scope="module")
def feudal(tmp_path_factory):
    """A tiny feudal policy trained by the CLI (a few updates)."""
    out = tmp_path_factory.mktemp("run") / "feudal"
    subprocess.run(
        [cli(), "pen", "train", "--policy", "feudal", "--out", str(out), "--steps", "4096",
         "--workers", "2", "--copies", "4", "--horizon", "8", "--hidden", "16",
         "--goal-dim", "4", "--minibatch", "32", "--epochs", "2", "--eval-games", "0",
         "--quiet"],
        check=True, capture_output=True,
    )
    return out


def test_a_feudal_policy_acts_as_the_cli_plays_it(feudal, tmp_path):
    t = tmp_path / "f.slpt"
    subprocess.run(
        [cli(), "pen", "watch", "--red", f"net:{feudal}", "--blue", "atul", "--seed", "4",
         "--preset", "default", "--first-goal", "--ticks", "300", "--out",
         str(tmp_path / "f.gif"), "--trajectory", str(t)],
        check=True, capture_output=True,
    )
    keys = soccerlab.load_trajectory(str(t))["keys"]
    pol = Policy.load(str(feudal))
    assert pol.kind == "feudal" and pol.hidden == [16, 4, 10, 0] and pol.steps == 4096
    env = Env.pen(mode="versus", opponent="atul", preset="default", max_ticks=300)
    env.reset(4)
    seen = []
    for red, _ in keys:
        obs = env.observe(0)
        a = pol.act(obs)  # the goal window moves on with every call
        assert a == red
        seen.append(obs)
        env.step([a])
    # A batch of one row at a time keeps its own window: the same actions again.
    got = [int(pol.act_batch(o[None, :])[0]) for o in seen]
    assert got == [int(k) for k in keys[:, 0]]
    # reset() empties the windows: the game replays from its start.
    pol.reset()
    assert [pol.act(o) for o in seen] == got
    assert pol.outputs(seen[0]).shape == (4 + 5 + 6 * 4 + 7,)
    # A feudal checkpoint is an opponent like any agent.
    env = gymnasium.make("soccerlab/PenVersus-v0", opponent=f"sample:{feudal}")
    env.reset(seed=1)
    for _ in range(30):
        env.step(env.action_space.sample())
    with pytest.raises(ValueError, match="NaN"):
        pol.act(np.full(12, np.nan, dtype=np.float32))


def test_a_policy_can_be_the_gymnasium_opponent(trained):
    env = gymnasium.make("soccerlab/PenVersus-v0", opponent=f"sample:{trained}")
    obs, _ = env.reset(seed=3)
    for _ in range(50):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            break
    assert env.unwrapped.core.opponent == "net"


def test_bad_policies_and_observations_are_refused(trained, tmp_path):
    with pytest.raises(ValueError, match="not a soccerlab checkpoint|No such file|nonexistent"):
        Policy.load(str(tmp_path / "nonexistent.slpol"))
    bad = tmp_path / "bad.slpol"
    bad.write_bytes(b"SLCK" + bytes(40))
    with pytest.raises(ValueError):
        Policy.load(str(bad))
    pol = Policy.load(str(trained), mode="sample", seed=1)
    with pytest.raises(ValueError, match="NaN"):
        pol.act(np.full(12, np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="12"):
        pol.act(np.zeros(11, dtype=np.float32))
    with pytest.raises(ValueError, match="row 1"):
        obs = np.zeros((3, 12), dtype=np.float32)
        obs[1, 4] = np.inf
        pol.act_batch(obs)
    with pytest.raises(ValueError, match="mode"):
        Policy.load(str(trained), mode="argmax")
    with pytest.raises(ValueError, match="unknown pen opponent"):
        Env.pen(mode="versus", opponent="messi")


def test_every_reward_option_is_offered():
    def goal_reward(**kw):
        env = Env.pen(mode="two_player", preset="classic", **kw)
        env.reset(3)
        # atul against atul in classic: blue scores at tick 76.
        total = np.zeros(2)
        for _ in range(76):
            r, term, trunc = env.step([0, 0])
            total += r
        return total

    assert goal_reward(reward="score").tolist() == [0.0, 0.0]
    paper = Env.pen(reward="paper")
    weights = Env.pen(reward=(100.0, 10.0, 0.1, 1.0))
    paper.reset(1)
    weights.reset(1)
    rng = np.random.default_rng(0)
    for _ in range(300):
        a = [int(x) for x in rng.integers(0, 8, size=2)]
        r1, *_ = paper.step(a)
        r2, *_ = weights.step(a)
        assert np.array_equal(r1, r2)
    for name in ["score", "misc", "v1", "paper"]:
        Env.pen(mode="versus", reward=name)
    with pytest.raises(ValueError, match="unknown pen reward"):
        Env.pen(reward="goals")
    with pytest.raises(ValueError, match="drills have their own"):
        Env.pen(mode="drill", drill="volley", reward="paper")


def test_elo_follows_the_core():
    assert soccerlab.elo_expected(1500.0, 1500.0) == 0.5
    elo = Elo(3, k=16.0, pinned=0)
    elo.game(1, 0, 1.0)
    elo.game(2, 1, 0.5)
    r = elo.ratings
    assert r[0] == 1500.0 and r[1] > 1500.0
    with pytest.raises(ValueError):
        elo.game(0, 5, 1.0)
    with pytest.raises(ValueError):
        elo.game(0, 1, 0.7)


def test_a_trained_pitch_q_network_acts_on_pitch_observations(tmp_path):
    # A tiny DDQN run by the CLI (default start, a few hundred steps), loaded from Python:
    # its greedy actions are the argmax of its Q-values on the environment's observations.
    cfg = {
        "algo": "ddqn", "steps": 300, "seed": 1, "hidden": [16], "batch": 16, "lr": 1e-3,
        "gamma": 0.99, "n_step": 4, "warmup": 50, "epsilon_start": 1.0, "epsilon_end": 0.1,
        "epsilon_steps": 200, "target_every": 100, "update_every": 2, "capacity": 2000,
        "alpha": 0.6, "beta0": 0.4, "lambda1": 0.04, "lambda2": 1.0,
        "checkpoint_every": 100, "weights": None,
    }
    c = tmp_path / "cfg.json"
    c.write_text(__import__("json").dumps(cfg))
    out = tmp_path / "run"
    subprocess.run(
        [cli(), "pitch", "train", "--algo", "ddqn", "--out", str(out), "--steps", "300",
         "--config", str(c)],
        check=True, capture_output=True,
    )
    q = soccerlab.QNet.load(str(out))
    assert q.algo == "ddqn" and q.hidden == [16] and q.steps >= 300
    assert len(q.weights) == 4 and all(len(w) == 26 for w in q.weights)
    env = Env.pitch()
    env.reset(3)
    obs = env.observe_all()
    acts = q.act_batch(obs)
    for k in range(4):
        values = q.q_values(obs[k])
        assert values.shape == (12,)
        assert acts[k] == int(np.argmax(values)) == q.act(obs[k])
    with pytest.raises(ValueError):
        q.act(np.zeros(60, dtype=np.float32))
    with pytest.raises(ValueError):
        soccerlab.QNet.load(str(tmp_path / "cfg.json"))


def test_pitch_eval_gives_the_cli_numbers(tmp_path):
    # Demonstrations of five GRF built-in games (the fifth is the test split's), a tiny
    # DDQN run on them; soccerlab.pitch_eval and `soccerlab pitch eval` score it the same.
    import json
    import shutil

    data = ROOT.parent / "shared" / "data" / "grf-builtin"
    for g in ["Game_1", "Game_2", "Game_3", "Game_4", "Game_5"]:
        shutil.copytree(data / g, tmp_path / "data" / g)
    subprocess.run(
        [cli(), "pitch", "demos", "--data", str(tmp_path / "data"), "--out",
         str(tmp_path / "demos"), "--mapping", "grf", "--trajectories", "0"],
        check=True, capture_output=True,
    )
    demos = str(tmp_path / "demos" / "demos.sldm")
    cfg = {
        "algo": "ddqn", "steps": 300, "seed": 1, "hidden": [16], "batch": 16, "lr": 1e-3,
        "gamma": 0.99, "n_step": 4, "warmup": 50, "epsilon_start": 1.0, "epsilon_end": 0.1,
        "epsilon_steps": 200, "target_every": 100, "update_every": 2, "capacity": 2000,
        "alpha": 0.6, "beta0": 0.4, "lambda1": 0.04, "lambda2": 1.0,
        "checkpoint_every": 100, "weights": None,
    }
    (tmp_path / "cfg.json").write_text(json.dumps(cfg))
    run = tmp_path / "run"
    subprocess.run(
        [cli(), "pitch", "train", "--algo", "ddqn", "--demos", demos, "--out", str(run),
         "--steps", "300", "--config", str(tmp_path / "cfg.json")],
        check=True, capture_output=True,
    )
    subprocess.run(
        [cli(), "pitch", "eval", "--demos", demos, "--agent", f"DDQN={run}", "--repeats", "2",
         "--seed", "5", "--no-baselines", "--trajectories", "0", "--out",
         str(tmp_path / "eval")],
        check=True, capture_output=True,
    )
    want = json.loads((tmp_path / "eval" / "eval.json").read_text())["methods"][0]
    got = soccerlab.pitch_eval(demos, str(run), repeats=2, seed=5)
    assert got["position_kl"] == want["position_kl"][0]
    assert got["action_kl"] == want["action_kl"][0]
    assert got["goals_per_episode"] == want["goals_per_episode"][0]
    assert got["episodes"] == want["episodes"][0] > 0
    base = soccerlab.pitch_eval(demos, "heuristic", repeats=1)
    assert all(v >= 0.0 for v in base["position_kl"] + base["action_kl"])
    with pytest.raises(ValueError, match="does not exist"):
        soccerlab.pitch_eval(demos, str(tmp_path / "nothing"))
    with pytest.raises(ValueError, match="smoothing"):
        soccerlab.pitch_eval(demos, "random", smoothing=0.0)
