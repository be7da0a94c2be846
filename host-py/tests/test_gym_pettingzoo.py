"""The Gymnasium and PettingZoo faces pass those libraries' own API checks."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import soccerlab  # noqa: F401  (registers the ids)
import soccerlab.pettingzoo as spz


@pytest.mark.parametrize(
    "env_id, kwargs",
    [
        ("soccerlab/GridSoccer-v0", {}),
        ("soccerlab/GridSoccer-v0", {"opponent": "random", "preset": "gss"}),
        ("soccerlab/PenVersus-v0", {}),
        ("soccerlab/PenVersus-v0", {"opponent": "random", "preset": "classic"}),
        ("soccerlab/PenDrill-v0", {"drill": "block"}),
        ("soccerlab/PenCurriculum-v0", {}),
    ],
)
def test_gymnasium_envs_pass_check_env(env_id, kwargs):
    env = gymnasium.make(env_id, **kwargs)
    check_env(env.unwrapped, skip_render_check=True)


def test_gymnasium_seeding_is_reproducible():
    def run(seed):
        env = gymnasium.make("soccerlab/PenVersus-v0", opponent="random")
        obs, info = env.reset(seed=seed)
        digests = [info["digest"]]
        env.action_space.seed(seed)
        for _ in range(400):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            digests.append(info["digest"])
            if term or trunc:
                obs, info = env.reset()
                digests.append(info["digest"])
        return digests

    assert run(3) == run(3)
    assert run(3) != run(4)


def test_multi_agent_settings_are_refused_by_the_gymnasium_face():
    from soccerlab.gym import SoccerEnv

    with pytest.raises(ValueError, match="pettingzoo"):
        SoccerEnv(system="pitch")


@pytest.mark.parametrize(
    "make",
    [
        lambda: spz.grid(),
        lambda: spz.grid(preset="gss", team_size=3, rows=10, cols=18),
        lambda: spz.grid(preset="gss", team_size=2, opponent="hc"),
        lambda: spz.pen(),
        lambda: spz.pitch(),
    ],
)
def test_pettingzoo_envs_pass_the_parallel_api_test(make):
    parallel_api_test(make(), num_cycles=200)


def test_pettingzoo_names_and_episode_end():
    env = spz.pitch()
    obs, infos = env.reset(seed=2)
    assert env.agents == ["attacker_0", "attacker_1", "attacker_2", "attacker_3"]
    assert all(o.shape == (61,) for o in obs.values())
    for _ in range(200):
        obs, rew, term, trunc, infos = env.step({a: 0 for a in env.agents})
        if not env.agents:
            break
    assert not env.agents  # idle attackers: the episode ends (lost or truncated at 100)
    with pytest.raises(ValueError, match="reset"):
        env.step({})
    assert spz.grid().possible_agents == ["left_0", "right_0"]
    assert spz.grid(team_size=2, opponent="hc").possible_agents == ["left_0", "left_1"]
    assert spz.pen().possible_agents == ["red", "blue"]
    assert isinstance(spz.pen(render_mode="ansi").render(), (str, type(None)))
    np.testing.assert_equal(len(spz.grid(team_size=2).possible_agents), 4)


def test_observations_stay_inside_the_declared_bounds():
    # The bounds come from the core's derivations; random play (pen drills included, whose
    # starts are fast shots; grid with passes on the big field) must never leave them.
    for env in [
        soccerlab.Env.pen(mode="versus", opponent="random"),
        soccerlab.Env.pen(mode="versus", opponent="atul", preset="classic"),
        soccerlab.Env.pen(mode="curriculum"),
        soccerlab.Env.grid(preset="gss", team_size=3, rows=10, cols=18),
        soccerlab.Env.grid(opponent="hc"),
    ]:
        low, high = (np.asarray(b, dtype=np.float32) for b in env.observation_bounds)
        rng = np.random.default_rng(5)
        env.reset(9)
        for t in range(20_000):
            acts = [int(rng.integers(0, c)) for c in env.action_counts]
            _, term, trunc = env.step(acts)
            o = env.observe_all()
            assert np.all((low <= o) & (o <= high)), (env, t, o)
            if term or trunc:
                env.reset(t)
    pitch = soccerlab.Env.pitch()
    low, high = (np.asarray(b, dtype=np.float32) for b in pitch.observation_bounds)
    rng = np.random.default_rng(6)
    pitch.reset(1)
    for t in range(20_000):
        _, term, trunc = pitch.step([int(a) for a in rng.integers(0, 12, size=4)])
        o = pitch.observe_all()
        assert np.all((low <= o) & (o <= high)), (t, o)
        if term or trunc:
            pitch.reset(t)


def test_bad_actions_are_refused_not_truncated():
    env = gymnasium.make("soccerlab/PenVersus-v0")
    env.reset(seed=1)
    for bad in [2.7, "1", None, 8, -1, True]:
        with pytest.raises(ValueError):
            env.step(bad)
    env.step(np.int64(3))  # NumPy integers are integers
    par = spz.pen()
    par.reset(seed=1)
    with pytest.raises(ValueError, match="unknown agents"):
        par.step({"red": 0, "blue": 0, "green": 1})
    with pytest.raises(ValueError, match="not an integer"):
        par.step({"red": 0.5, "blue": 0})
