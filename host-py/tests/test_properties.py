"""Properties over random play, for every system: whatever a caller sends, a refused step changes
nothing, observations stay within the spec's bounds, rewards are finite and episodes end within the
stated maximum. Seeded (numpy's PCG64 from a fixed seed), so a failure reproduces."""

import numpy as np
import pytest

from soccerlab import Env

ENVS = {
    "grid-paper": lambda: Env.grid(),
    "grid-gss-3v3": lambda: Env.grid(preset="gss", team_size=3, rows=10, cols=18),
    "pen-two-player": lambda: Env.pen(),
    "pen-versus-classic": lambda: Env.pen(mode="versus", preset="classic", opponent="random"),
    "pen-curriculum": lambda: Env.pen(mode="curriculum"),
    "pitch": lambda: Env.pitch(),
}


def bad_actions(rng, counts):
    """An action list the environment must refuse: wrong length or an action out of range."""
    n = len(counts)
    kind = rng.integers(3)
    if kind == 0:
        return [0] * (n + 1 + int(rng.integers(3)))
    if kind == 1 and n > 1:
        return [0] * (n - 1)
    a = [int(rng.integers(c)) for c in counts]
    k = int(rng.integers(n))
    a[k] = counts[k] + int(rng.integers(1000))
    return a


@pytest.mark.parametrize("name", list(ENVS))
def test_random_play_keeps_every_promise(name):
    rng = np.random.default_rng(20261217)
    env = ENVS[name]()
    counts = env.action_counts
    lo, hi = (np.asarray(b, dtype=np.float32) for b in env.observation_bounds)
    cap = env.max_episode_steps
    for episode in range(4):
        env.reset(int(rng.integers(2**63)))
        steps = 0
        while True:
            if rng.random() < 0.2:
                before = env.digest()
                with pytest.raises(ValueError):
                    env.step(bad_actions(rng, counts))
                assert env.digest() == before, f"{name}: a refused step changed the state"
                continue
            r, term, trunc = env.step([int(rng.integers(c)) for c in counts])
            steps += 1
            assert np.all(np.isfinite(r)), f"{name}: reward {r}"
            obs = env.observe_all()
            assert obs.shape == (len(counts), env.observation_len)
            assert np.all(obs >= lo) and np.all(obs <= hi), f"{name}: step {steps} out of bounds"
            assert steps <= cap, f"{name}: episode longer than {cap}"
            if term or trunc:
                assert env.is_over
                before = env.digest()
                with pytest.raises(ValueError):
                    env.step([0] * len(counts))
                assert env.digest() == before, f"{name}: a step after the end changed the state"
                break
