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
    with pytest.raises(ValueError, match="out of range"):
        env.step([0, 0, 0, -1])
    with pytest.raises(ValueError):
        env.observe(4)
    assert env.digest() == before
    with pytest.raises(ValueError, match="unknown pen mode"):
        Env.pen(mode="three_player")
    with pytest.raises(ValueError, match="unknown pen opponent"):
        Env.pen(mode="versus", opponent="messi")
    with pytest.raises(ValueError, match="does not apply"):
        Env.pen(opponent="alien")  # two-player mode has no opponent
    with pytest.raises(ValueError, match="does not apply"):
        Env.pen(mode="versus", par=0.3)
    with pytest.raises(ValueError, match="kickoff"):
        Env.grid(kickoff="penalties")
    with pytest.raises(ValueError, match=r"\.\.\. \(1000000 bytes\)"):
        Env.pen(preset="x" * 1_000_000)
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


def test_vec_env_equals_separate_envs_under_the_seed_rule():
    base = Env.pen(mode="drill", drill="block")  # short episodes: resets happen
    n, seed = 8, 11
    vec = VecEnv(base, n)
    obs = vec.reset(seed)
    singles = [base.copy() for _ in range(n)]
    episodes = [0] * n
    roots = [soccerlab.copy_root(seed, i) for i in range(n)]
    assert roots[0] == seed and roots[3] == seed + 3
    for i, e in enumerate(singles):
        e.reset(soccerlab.episode_seed(roots[i], 0))
    assert obs.shape == (n, 1, base.observation_len)
    rng = np.random.default_rng(1)
    for _ in range(300):
        acts = rng.integers(0, base.action_counts[0], size=(n, 1))
        obs, rew, term, trunc = vec.step(acts)
        final = vec.final_observations()
        for i, e in enumerate(singles):
            r, t, u = e.step(acts[i].tolist())
            assert (t, u) == (bool(term[i]), bool(trunc[i]))
            assert np.array_equal(r, rew[i])
            assert np.array_equal(e.observe_all(), final[i])
            if t or u:
                episodes[i] += 1
                e.reset(soccerlab.episode_seed(roots[i], episodes[i]))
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
    # Sizes past the stated limits are refused before anything is allocated.
    with pytest.raises(ValueError, match="copies"):
        VecEnv(Env.grid(), 2**40)
    with pytest.raises(MemoryError, match="limit"):
        VecEnv(Env.pitch(), 2**20)
    with pytest.raises(ValueError, match="threads"):
        VecEnv(Env.grid(), 4, threads=100_000)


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


def test_the_spec_names_agents_and_actions_and_bounds_every_component():
    g = Env.grid(preset="gss", team_size=2)
    assert g.agent_names == ["left_0", "left_1", "right_0", "right_1"]
    assert g.action_names(0) == ["hold", "E", "S", "W", "N", "pass_1"]
    assert g.max_episode_steps == 1000
    p = Env.pen(mode="versus", side="blue")
    assert p.agent_names == ["blue"] and p.opponent == "atul"
    assert p.action_names(0)[6] == "right+jump"
    assert Env.pen(mode="drill", drill="prepare").max_episode_steps == 60
    pitch = Env.pitch(max_steps=40)
    assert pitch.max_episode_steps == 40 and pitch.action_names(0)[11] == "shot"
    low, high = pitch.observation_bounds
    assert len(low) == 61 and all(lo < hi < float("inf") for lo, hi in zip(low, high))


def test_kickoff_rules_and_home_cells_are_options():
    # The paper's rule: the team that conceded kicks off the next episode.
    env = Env.grid(kickoff="conceding", opponent="random")
    rng = np.random.default_rng(4)
    conceded = None
    kicks = []
    for ep in range(60):
        env.reset(ep)
        mine = env.observe(0)[4] == 1.0  # "I own the ball" at kick-off
        kicks.append(mine)
        if conceded is not None:
            assert mine == conceded, ep
        while True:
            r, term, trunc = env.step([int(rng.integers(0, 5))])
            if term:
                conceded = r[0] < 50  # strategy 3 pays +100 for a goal
            if term or trunc:
                break
    assert any(kicks) and not all(kicks), "both sides kicked off"
    left = Env.grid(kickoff="left", opponent="hc")
    for ep in range(5):
        left.reset(ep)
        assert left.observe(0)[4] == 1.0
    a = Env.grid(preset="gss", team_size=3, homes=("gss", "random"))
    b = Env.grid(preset="gss", team_size=3, homes=("hc", "hc"))
    a.reset(1)
    b.reset(1)
    assert not np.array_equal(a.observe_all(), b.observe_all())
    with pytest.raises(ValueError, match="home set"):
        Env.grid(homes=("gss", "alien"))
