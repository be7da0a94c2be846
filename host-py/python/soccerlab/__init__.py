"""soccerlab: soccer environments for reinforcement learning on a deterministic Rust core.

Three systems, one engine (see the repository's README):

- ``grid``  — Grid Soccer (Desai 2015; Grid Soccer Simulator rules),
- ``pen``   — Pen Football (the 2-player side-view physics game, its bots and drills),
- ``pitch`` — the 4-vs-8 attack on the Google Research Football geometry.

``soccerlab.Env`` and ``soccerlab.VecEnv`` are the core's environments as they are (every
agent's action each step, NumPy rewards and observations). ``soccerlab.Policy`` loads a
trained Pen Football policy (``soccerlab pen train`` writes them) and acts on NumPy
observations; ``soccerlab.QNet`` loads a trained pitch Q-network (``soccerlab pitch train``
writes ``qnet.slq``) and acts greedily on pitch observations, and ``soccerlab.pitch_eval`` scores
an agent as ``soccerlab pitch eval`` does (the paper's KL divergences, goals, shooting distance);
``soccerlab.Elo`` rates players. ``soccerlab.PenRun`` and ``soccerlab.PenWorker`` split a
Pen Football PPO run into its learner and its logical workers, for distributed drivers
(``soccerlab.ray`` runs the workers as Ray actors) with ``soccerlab pen train``'s bits;
``soccerlab.PenLeague`` holds a run's league apart from its learner and
``soccerlab.PenEloIncremental`` rates its snapshots as ``soccerlab pen elo`` rates saved policies. ``soccerlab.gym`` has Gymnasium
environments for the single-agent settings and ``soccerlab.pettingzoo`` PettingZoo parallel
environments for the multi-agent ones; both are imported lazily, so NumPy is the only
required dependency. Importing ``soccerlab`` registers the Gymnasium ids (``soccerlab/...``)
when Gymnasium is installed.

Same seed, same actions: the same states, bit for bit, on every platform — the digests of
``Env.digest()`` are those of the golden fixtures.
"""

from ._core import (
    Elo,
    Env,
    PenEloIncremental,
    PenLeague,
    PenRun,
    PenWorker,
    Policy,
    QNet,
    VecEnv,
    __version__,
    copy_root,
    derive_seed,
    elo_expected,
    episode_seed,
    fixtures,
    load_trajectory,
    pen_elo_apply,
    pen_elo_jobs,
    pen_elo_play,
    pitch_eval,
)

__all__ = [
    "Elo",
    "Env",
    "PenEloIncremental",
    "PenLeague",
    "PenRun",
    "PenWorker",
    "Policy",
    "QNet",
    "VecEnv",
    "__version__",
    "copy_root",
    "derive_seed",
    "elo_expected",
    "episode_seed",
    "fixtures",
    "load_trajectory",
    "pen_elo_apply",
    "pen_elo_jobs",
    "pen_elo_play",
    "pitch_eval",
]


def _register() -> None:
    try:
        import gymnasium
    except ImportError:
        return
    from .gym import IDS

    for env_id, kwargs in IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point="soccerlab.gym:SoccerEnv", kwargs=kwargs)


_register()
