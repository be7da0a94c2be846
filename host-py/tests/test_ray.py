"""The Ray driver (``soccerlab.ray``): rollout workers as Ray actors give the single-process
run's weights bit for bit, also when an actor is killed mid-run. Local only: ``ray.init``
with two CPUs, no dashboard, loopback."""

import json

import pytest

ray = pytest.importorskip(
    "ray", reason="ray is not installed (pip install 'soccerlab[ray]'); the Ray driver is untested"
)

from soccerlab import PenRun  # noqa: E402
import soccerlab.ray as slray  # noqa: E402


def tiny(**over):
    c = dict(hidden=[16, 16], workers=3, copies=2, horizon=24, epochs=2, minibatch=48,
             steps=4 * 144, max_ticks=60, eval_games=2, eval_every=2, reward_scale=0.01,
             seed=7)
    c.update(over)
    return c


def reference(config):
    run = PenRun(json.dumps(config))
    run.train()
    return run.policy_bytes()


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
             _node_ip_address="127.0.0.1")
    try:
        yield
    finally:
        ray.shutdown()


def test_assign_workers_is_contiguous_and_refuses_bad_counts():
    assert slray.assign_workers(5, 2) == [[0, 1, 2], [3, 4]]
    assert slray.assign_workers(3, 3) == [[0], [1], [2]]
    with pytest.raises(ValueError, match="at least one worker"):
        slray.assign_workers(2, 3)
    with pytest.raises(ValueError, match="positive integer"):
        slray.assign_workers(2, 0)


def test_driver_needs_ray_initialised_and_one_of_config_and_run():
    if ray.is_initialized():
        pytest.skip("ray already initialised by another test")
    with pytest.raises(ValueError, match="ray.init"):
        slray.Driver(tiny())
    with pytest.raises(ValueError, match="exactly one"):
        slray.Driver()


@pytest.mark.parametrize("actors", [1, 2])
def test_ray_run_matches_the_single_process_run(local_ray, actors, tmp_path):
    config = tiny()
    d = slray.Driver(config, actors=actors, actor_options={"num_cpus": 0.5})
    try:
        run = d.train(out=str(tmp_path / "run"))
    finally:
        d.shutdown()
    assert run.updates == 4
    assert run.policy_bytes() == reference(config)
    assert (tmp_path / "run" / "policy.slpol").read_bytes() == run.policy_bytes()
    assert d.restarts == 0


def test_ray_league_run_matches_the_single_process_run(local_ray):
    config = tiny(league="pfsp", pool=3, snapshot_every=144, seed=3)
    run = slray.train(config, actors=2, actor_options={"num_cpus": 0.5})
    assert run.policy_bytes() == reference(config)


def test_ray_feudal_league_run_matches_the_single_process_run(local_ray):
    config = tiny(policy="feudal", feudal=dict(hidden=16, goal=4, horizon=5), league="recent",
                  pool=3, snapshot_every=144, seed=3)
    run = slray.train(config, actors=2, actor_options={"num_cpus": 0.5})
    assert run.updates == 4
    assert run.policy_bytes() == reference(config)
    assert any(r["manager_entropy"] != 0.0 for r in json.loads(run.metrics_json()))


def test_a_killed_actor_is_restarted_and_the_result_does_not_change(local_ray):
    config = tiny(steps=6 * 144, seed=9)
    pids, killed = [], []

    def kill_mid_rollout(driver, update):
        if update == 0:
            pids.append(ray.get(driver.actors[1].pid.remote()))
        # Update 2's rollouts are in flight: actor 1's process dies while it collects.
        if update == 2:
            ray.kill(driver.actors[1], no_restart=True)
            killed.append(pids[0])

    d = slray.Driver(config, actors=2, actor_options={"num_cpus": 0.5},
                     on_submitted=kill_mid_rollout)
    try:
        run = d.train()
        new_pid = ray.get(d.actors[1].pid.remote())
    finally:
        d.shutdown()
    assert killed and new_pid != killed[0]
    # Replaced once: at update 2 when the kill lands before the rollout is back, else at
    # update 3 (the dead actor's next call).
    assert d.restarts == 1 and d.restart_log[0][1] == 1 and d.restart_log[0][0] in (2, 3)
    assert run.updates == 6
    assert run.policy_bytes() == reference(config)


def test_a_ray_run_continues_from_its_run_folder(local_ray, tmp_path):
    config = tiny()
    d = slray.Driver(config, actors=2, actor_options={"num_cpus": 0.5})
    try:
        d.train(max_updates=2, out=str(tmp_path / "run"))
    finally:
        d.shutdown()
    d = slray.Driver(run=PenRun.load(str(tmp_path / "run")), actors=3,
                     actor_options={"num_cpus": 0.5})
    try:
        run = d.train()
    finally:
        d.shutdown()
    assert run.updates == 4
    assert run.policy_bytes() == reference(config)


def test_elo_pool_on_ray_gives_pen_elo_s_pool_ratings(local_ray, tmp_path):
    # `pen elo`'s pool of atul (pinned), random, dummy and a trained network; the same pool
    # rated with its games as Ray tasks (3 slices, results applied in game order by the
    # EloTable actor) gives the CLI's pool.csv, and the in-process pieces give the same bits.
    import subprocess
    from pathlib import Path

    import soccerlab

    root = Path(__file__).resolve().parents[2]
    cli = root / "target" / "release" / "soccerlab"
    if not cli.exists():
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "soccerlab-cli"], cwd=root,
                       check=True)
    run = tmp_path / "pen"
    subprocess.run(
        [str(cli), "pen", "train", "--out", str(run), "--steps", "2048", "--workers", "2",
         "--copies", "4", "--horizon", "8", "--hidden", "16,16", "--minibatch", "32",
         "--epochs", "2", "--eval-games", "0", "--save-every", "1024", "--quiet"],
        check=True, capture_output=True,
    )
    net = f"net:{run / 'policy.slpol'}"
    subprocess.run(
        [str(cli), "pen", "elo", str(run), "--out", str(tmp_path / "elo"), "--pool", net,
         "--pool-games", "6", "--games", "2", "--cap", "200", "--seed", "3", "--threads", "1"],
        check=True, capture_output=True,
    )
    lines = (tmp_path / "elo" / "pool.csv").read_text().splitlines()[1:]
    want = [float(line.split(",")[-1]) for line in lines]
    specs = ["atul", "random", "dummy", net]
    got = slray.elo_pool(specs, pool_games=6, seed=3, cap=200, tasks=3)
    assert [round(r, 1) for r in got] == want
    jobs = soccerlab.pen_elo_jobs(4, 6, seed=3)
    assert len(jobs) == 6 * 6
    local = soccerlab.pen_elo_apply(4, jobs, soccerlab.pen_elo_play(specs, jobs, cap=200))
    assert local == got
    with pytest.raises(ValueError, match="at least two"):
        slray.elo_pool(["atul"])
    with pytest.raises(ValueError, match="alien"):
        slray.elo_pool(["atul", "alien"])
    with pytest.raises(ValueError, match="score"):
        soccerlab.pen_elo_apply(4, jobs[:1], [0.7])
