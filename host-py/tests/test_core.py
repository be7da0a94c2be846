"""The core environments through the Python host: fixture digests, seeding, VecEnv, errors."""

import pathlib

import numpy as np
import pytest

import soccerlab
from soccerlab import Env, VecEnv

FIXTURES = pathlib.Path(__file__).resolve().parents[2] / "fixtures"


def read_fixture(name: str):
    """(seed, initial digest, [(actions, rewards, status, digest, reset seed)]) of a text fixture."""
    system = name.split("-")[0]
    text = (FIXTURES / system / f"{name}.txt").read_text().splitlines()
    head = next(line for line in text if line.startswith("# seed "))
    words = head.split()
    seed, initial = int(words[2]), int(words[words.index("digest") + 1], 16)
    steps = []
    for line in text:
        if not line.startswith("t "):
            continue
        acts = [int(a) for a in line[line.index("a [") + 3 : line.index("]")].split()]
        rest = line[line.index("r [") + 3 :]
        rews = [float(r) for r in rest[: rest.index("]")].split()]
        words = rest[rest.index("]") + 1 :].split()
        status, digest = words[0], int(words[1], 16)
        reset = int(words[3], 16) if len(words) > 3 and words[2] == "reset" else None
        steps.append((acts, rews, status, digest, reset))
    return seed, initial, steps


@pytest.mark.parametrize("name", soccerlab.fixtures())
def test_replaying_a_fixture_reproduces_its_digests(name):
    seed, initial, steps = read_fixture(name)
    env = Env.fixture(name)
    env.reset(seed)
    assert env.digest() == initial
    for t, (acts, rews, status, digest, reset) in enumerate(steps):
        r, term, trunc = env.step(acts)
        assert env.digest() == digest, f"{name}: step {t}"
        # Rewards are printed with one decimal: compare at that precision.
        assert np.allclose(r, rews, atol=0.051), f"{name}: step {t}: {r} vs {rews}"
        assert status == ("terminated" if term else "truncated" if trunc else "-"), t
        if reset is not None:
            env.reset(reset)


def test_every_play_scenario_is_offered():
    names = soccerlab.fixtures()
    assert "pitch-default-forward" in names and "grid-gss-1v1-random" in names
    assert "grid-paper-train-vs-hc" not in names  # a training scenario, not an environment
    with pytest.raises(ValueError, match="training scenario"):
        Env.fixture("grid-paper-train-vs-hc")
    with pytest.raises(ValueError, match="no fixture scenario"):
        Env.fixture("nonesuch")


def test_same_seed_same_episode_and_copies_are_independent():
    a, b = Env.pitch(), Env.pitch()
    a.reset(5)
    b.reset(5)
    c = a.copy()
    rng = np.random.default_rng(0)
    for _ in range(50):
        acts = rng.integers(0, 12, size=4).tolist()
        ra, ta, ua = a.step(acts)
        rb, tb, ub = b.step(acts)
        assert a.digest() == b.digest() and (ta, ua) == (tb, ub) and np.array_equal(ra, rb)
        if ta or ua:
            break
    assert c.digest() != a.digest()  # the copy stayed at the start


def test_shapes_and_dtypes():
    for env, agents, obs_len in [
        (Env.grid(), 2, None),
        (Env.grid(opponent="hc"), 1, None),
        (Env.pen(), 2, None),
        (Env.pen(mode="versus"), 1, None),
        (Env.pitch(), 4, 61),
    ]:
        env.reset(1)
        assert env.agents == agents
        assert len(env.action_counts) == agents
        if obs_len is not None:
            assert env.observation_len == obs_len
        o = env.observe_all()
        assert o.shape == (agents, env.observation_len) and o.dtype == np.float32
        assert np.array_equal(o[0], env.observe(0))
        r, term, trunc = env.step([0] * agents)
        assert r.shape == (agents,) and r.dtype == np.float32
        assert isinstance(term, bool) and isinstance(trunc, bool)
        assert isinstance(env.render(), str) and env.render()


def test_bad_input_is_refused_with_a_message_and_changes_nothing():
    env = Env.pitch()
    env.reset(3)
    before = env.digest()
    with pytest.raises(ValueError, match="action"):
        env.step([0, 0, 0])
    with pytest.raises(ValueError):
        env.step([0, 0, 0, 12])
    with pytest.raises(ValueError, match="negative"):
        env.step([0, 0, 0, -1])
    with pytest.raises(ValueError):
        env.observe(4)
    assert env.digest() == before
    with pytest.raises(ValueError, match="unknown pen mode"):
        Env.pen(mode="three_player")
    with pytest.raises(ValueError, match="unknown pen opponent"):
        Env.pen(mode="versus", opponent="messi")
    with pytest.raises(ValueError):
        Env.pen(mode="drill", drill="nonesuch")
    with pytest.raises(ValueError):
        Env.grid(preset="nonesuch")
    with pytest.raises(ValueError, match="unknown grid opponent"):
        Env.grid(opponent="dp")
    with pytest.raises(ValueError):
        Env.grid(team_size=0)
    with pytest.raises(ValueError):
        Env.pitch(difficulty=2.0)


def test_vec_env_equals_separate_envs_with_derived_seeds():
    base = Env.pen(mode="drill", drill="block")  # short episodes: resets happen
    n, seed = 8, 11
    vec = VecEnv(base, n)
    obs = vec.reset(seed)
    singles = [base.copy() for _ in range(n)]
    episodes = [0] * n
    for i, e in enumerate(singles):
        e.reset(soccerlab.derive_seed(seed, i))
    assert obs.shape == (n, 1, base.observation_len)
    rng = np.random.default_rng(1)
    for _ in range(300):
        acts = rng.integers(0, base.action_counts[0], size=(n, 1))
        obs, rew, term, trunc = vec.step(acts)
        for i, e in enumerate(singles):
            r, t, u = e.step(acts[i].tolist())
            assert (t, u) == (bool(term[i]), bool(trunc[i]))
            assert np.array_equal(r, rew[i])
            if t or u:
                episodes[i] += 1
                e.reset(soccerlab.derive_seed(soccerlab.derive_seed(seed, i), episodes[i]))
            assert np.array_equal(e.observe_all(), obs[i])
        assert vec.digests() == [e.digest() for e in singles]
    assert sum(episodes) > 0


def test_vec_env_refuses_bad_actions_before_stepping():
    vec = VecEnv(Env.grid(), 3)
    vec.reset(0)
    before = vec.digests()
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((3, 1), dtype=np.int64))
    bad = np.zeros((3, 2), dtype=np.int64)
    bad[2, 1] = 99
    with pytest.raises(ValueError, match="out of range"):
        vec.step(bad)
    assert vec.digests() == before
    with pytest.raises(ValueError):
        VecEnv(Env.grid(), 0)


@pytest.mark.parametrize("threads", [2, 3, 0])
def test_vec_env_results_do_not_depend_on_the_thread_count(threads):
    for base in [Env.pitch(), Env.pen(mode="drill", drill="volley"), Env.grid(preset="gss")]:
        one = VecEnv(base, 7, threads=1)
        many = VecEnv(base, 7, threads=threads)
        assert many.threads >= 1
        assert np.array_equal(one.reset(21), many.reset(21))
        rng = np.random.default_rng(2)
        for _ in range(150):
            acts = rng.integers(0, min(base.action_counts), size=(7, base.agents))
            a, b = one.step(acts), many.step(acts)
            for x, y in zip(a, b):
                assert np.array_equal(x, y)
            assert one.digests() == many.digests()
