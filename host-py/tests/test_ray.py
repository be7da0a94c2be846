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


@pytest.mark.parametrize("kill", [False, True])
def test_the_league_actor_rates_snapshots_as_pen_elo_rates_saved_policies(local_ray, tmp_path,
                                                                          kill):
    # A league run on Ray with its pool and Elo table in the league actor: the run is the
    # CLI's (its policy and state bytes), and the snapshots' ratings, from rating games run
    # as Ray tasks while training went on, are `pen elo`'s for the policies `pen train
    # --save-every` (= snapshot_every) saved.
    import subprocess
    from pathlib import Path

    config = tiny(league="pfsp", pool=2, snapshot_every=144, seed=4, eval_games=0)
    root = Path(__file__).resolve().parents[2]
    cli = root / "target" / "release" / "soccerlab"
    if not cli.exists():
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "soccerlab-cli"], cwd=root,
                       check=True)
    (tmp_path / "config.json").write_text(json.dumps(config))
    subprocess.run([str(cli), "pen", "train", "--config", str(tmp_path / "config.json"),
                    "--out", str(tmp_path / "cli"), "--save-every", "144", "--quiet"],
                   check=True, capture_output=True)
    subprocess.run([str(cli), "pen", "elo", str(tmp_path / "cli"), "--out", str(tmp_path / "elo"),
                    "--pool-games", "4", "--games", "6", "--cap", "200", "--seed", "3",
                    "--threads", "1"], check=True, capture_output=True)
    want = [line.split(",")[1:] for line in
            (tmp_path / "elo" / "ratings.csv").read_text().splitlines()[1:]]
    want_pool = [line.split(",")[1] for line in
                 (tmp_path / "elo" / "pool.csv").read_text().splitlines()[1:]]
    rating = dict(pool_games=4, games=6, cap=200, seed=3, tasks=2)

    def kill_league(driver, update):
        # With kill: the league actor dies while update 2's rollouts are out, after a copy
        # of the league at update 1 (a sync every 2 updates) and two snapshots.
        if kill and update == 2:
            ray.kill(driver.league, no_restart=True)

    d = slray.Driver(config, actors=2, actor_options={"num_cpus": 0.5}, rating=rating,
                     on_submitted=kill_league)
    d.league_sync_every = 2
    try:
        assert d.run.league_away
        d.train(out=str(tmp_path / "ray"))
        table = d.ratings()
    finally:
        d.shutdown()
    assert not d.run.league_away
    assert d.league_restarts == (1 if kill else 0)
    for name in ["state.slrun", "policy.slpol"]:
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    got = [[str(s["steps"]), f"{s['rating']:.1f}", f"{s['score']:.3f}"] for s in table["snapshots"]]
    assert got == want and len(got) == 4
    assert [f"{r:.1f}" for r in table["pool"].values()] == want_pool
    with pytest.raises(ValueError, match="no league"):
        slray.Driver(tiny(), actors=1, rating=rating)
    with pytest.raises(ValueError, match="unknown rating settings"):
        slray.Driver(config, actors=1, rating={"gmaes": 3})
    with pytest.raises(ValueError, match="alien"):
        slray.Driver(config, actors=1, rating={"pool": ["atul", "alien"]})


def test_elo_runs_on_ray_gives_pen_elo_s_tables(local_ray, tmp_path):
    # Two runs' saved policies rated incrementally (pen elo's order, the pool moving from run
    # to run), every game a Ray task: pen elo's pool.csv and ratings.csv, number for number.
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    cli = root / "target" / "release" / "soccerlab"
    if not cli.exists():
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "soccerlab-cli"], cwd=root,
                       check=True)
    runs = []
    for seed in [1, 2]:
        out = tmp_path / f"run{seed}"
        subprocess.run(
            [str(cli), "pen", "train", "--out", str(out), "--steps", "1536", "--workers", "2",
             "--copies", "4", "--horizon", "8", "--hidden", "16,16", "--minibatch", "32",
             "--epochs", "1", "--eval-games", "0", "--save-every", "512", "--seed", str(seed),
             "--quiet"], check=True, capture_output=True)
        runs.append(str(out))
    subprocess.run([str(cli), "pen", "elo", *runs, "--out", str(tmp_path / "elo"),
                    "--pool-games", "4", "--games", "5", "--cap", "150", "--seed", "2",
                    "--threads", "1"], check=True, capture_output=True)
    got = slray.elo_runs(runs, pool_games=4, games=5, cap=150, seed=2, tasks=3)
    pool = [line.split(",") for line in (tmp_path / "elo" / "pool.csv").read_text().splitlines()[1:]]
    assert [[n, f"{r:.1f}"] for n, r in got["pool"].items()] == pool
    rows = [line.split(",") for line in (tmp_path / "elo" / "ratings.csv").read_text().splitlines()[1:]]
    mine = [[run, str(p["steps"]), f"{p['rating']:.1f}", f"{p['score']:.3f}"]
            for run, rated in zip(runs, got["runs"]) for p in rated]
    assert mine == rows and len(rows) == 6
    with pytest.raises(ValueError, match="no saved policies|does not exist"):
        slray.elo_runs([str(tmp_path)])
