"""A Pen Football PPO run driven from Python one logical worker at a time (``PenWorker``
collects, ``PenRun`` learns) gives the weights of ``soccerlab pen train --workers W``, bit for
bit: the policy.slpol bytes are compared with the CLI's own run folder's."""

import json
import pathlib
import subprocess

import numpy as np
import pytest

import soccerlab
from soccerlab import PenRun, PenWorker

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli():
    """The release CLI (built by .ci/test before the Python tests; built here if not)."""
    exe = ROOT / "target" / "release" / "soccerlab"
    if not exe.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-q", "-p", "soccerlab-cli"], cwd=ROOT, check=True
        )
    return str(exe)


def tiny(**over):
    """Three workers of two copies, 24 steps each: 144 samples an update, 4 updates."""
    c = dict(hidden=[16, 16], workers=3, copies=2, horizon=24, epochs=2, minibatch=48,
             steps=4 * 144, max_ticks=60, eval_games=2, eval_every=2, reward_scale=0.01,
             seed=7)
    c.update(over)
    return c


def tiny_feudal(**over):
    """``tiny`` with a small feudal network: goals of 4, hidden 16, a window of 5 ticks."""
    return tiny(policy="feudal", feudal=dict(hidden=16, goal=4, horizon=5), **over)


def by_hand(config, restart_every_update=False):
    """The distributed driver's loop in one process: each worker collects with the frozen
    weights, the learner merges in worker order. With restarts, every worker is rebuilt
    from the learner's copy of its state before every update (what a lost worker gets)."""
    text = json.dumps(config)
    run = PenRun(text)
    workers = [PenWorker(text, w) for w in range(run.workers)]
    while not run.done:
        opponents = run.begin_update()
        params = run.params()
        rollouts = []
        for w, worker in enumerate(workers):
            if restart_every_update:
                worker = workers[w] = PenWorker(text, w, state=run.worker_state(w))
            rollouts.append(worker.collect(run.updates, params, opponents[w]))
        run.finish_update(rollouts)
    return run


def test_split_run_matches_the_cli_bit_for_bit(tmp_path):
    config = tiny()
    (tmp_path / "config.json").write_text(json.dumps(config))
    out = tmp_path / "cli"
    subprocess.run([cli(), "pen", "train", "--config", str(tmp_path / "config.json"),
                    "--out", str(out), "--quiet"], check=True, capture_output=True)
    cli_policy = (out / "policy.slpol").read_bytes()
    run = by_hand(config)
    assert run.updates == 4
    assert run.policy_bytes() == cli_policy
    # The same run through the CLI's driver in this process, and with workers rebuilt.
    same = PenRun(json.dumps(config))
    same.train(threads=2)
    assert same.policy_bytes() == cli_policy
    assert by_hand(config, restart_every_update=True).policy_bytes() == cli_policy
    # The run folder the split run writes is the CLI's: same state, resumable by the CLI.
    run.save(str(tmp_path / "split"))
    for name in ["state.slrun", "policy.slpol", "metrics.csv", "evals.csv"]:
        assert (tmp_path / "split" / name).read_bytes() == (out / name).read_bytes(), name
    assert json.loads(run.metrics_json()) == json.loads(same.metrics_json())


@pytest.mark.parametrize("league", ["recent", "pfsp"])
def test_split_league_runs_match_the_single_process_driver(league):
    config = tiny(league=league, pool=3, snapshot_every=144, seed=11)
    whole = PenRun(json.dumps(config))
    whole.train()
    split = by_hand(config)
    assert split.policy_bytes() == whole.policy_bytes()
    rows = json.loads(split.metrics_json())
    assert rows == json.loads(whole.metrics_json())
    # The league was played: snapshots or self-play were drawn after the first update.
    assert any(r["opponents"][0] + r["opponents"][1] > 0 for r in rows[1:]), rows


def league_apart(config):
    """The distributed driver's loop with the league taken out of the run, as the Ray
    driver's league actor holds it: the league draws, records and snapshots."""
    text = json.dumps(config)
    run = PenRun(text)
    league = soccerlab.PenLeague(text, run.take_league())
    workers = [PenWorker(text, w) for w in range(run.workers)]
    snapshots_taken = []
    while not run.done:
        choices = league.plan()
        assert run.begin_update(choices) is None
        params = run.params()
        opponents = [None if c is None else params if c == "self" else league.snapshot(c)
                     for c in choices]
        rollouts = [w.collect(run.updates, params, opponents[i]) for i, w in enumerate(workers)]
        run.finish_update(rollouts)
        slot = league.finish_update(choices, [r["tally"] for r in rollouts], run.steps,
                                    run.params())
        if slot is not None:
            snapshots_taken.append((slot, league.snapshot_steps(slot)))
    run.put_league(league.state())
    return run, league, snapshots_taken


@pytest.mark.parametrize("league", ["recent", "pfsp"])
def test_a_league_held_apart_gives_the_cli_s_run_folder(league, tmp_path):
    config = tiny(league=league, pool=2, snapshot_every=144, seed=5)
    (tmp_path / "config.json").write_text(json.dumps(config))
    out = tmp_path / "cli"
    subprocess.run([cli(), "pen", "train", "--config", str(tmp_path / "config.json"),
                    "--out", str(out), "--save-every", "144", "--quiet"],
                   check=True, capture_output=True)
    run, held, taken = league_apart(config)
    # Four snapshots into a pool of two: slots reused oldest first.
    assert taken == [(0, 144), (1, 288), (0, 432), (1, 576)]
    run.save(str(tmp_path / "apart"))
    for name in ["state.slrun", "policy.slpol", "metrics.csv"]:
        assert (tmp_path / "apart" / name).read_bytes() == (out / name).read_bytes(), name
    # A snapshot's policy bytes are the policy pen train saved at its steps.
    assert held.policy_bytes(1) == (out / "policies" / "step-000000000576.slpol").read_bytes()


def test_a_league_taken_out_is_refused_where_the_run_needs_it():
    text = json.dumps(tiny(league="recent", pool=2, snapshot_every=144))
    run = PenRun(text)
    with pytest.raises(ValueError, match="after take_league"):
        run.begin_update([None, None, None])
    with pytest.raises(ValueError, match="after take_league"):
        run.put_league(b"")
    state = run.take_league()
    assert run.league_away
    with pytest.raises(ValueError, match="pass the league's choices"):
        run.begin_update()
    with pytest.raises(ValueError, match="put it back"):
        run.save("/nonexistent/never-written")
    with pytest.raises(ValueError, match="put it back"):
        run.train()
    with pytest.raises(ValueError, match="3 workers"):
        run.begin_update([None])
    with pytest.raises(ValueError, match="slot 7"):
        run.begin_update([7, None, None])
    with pytest.raises(ValueError, match="an opponent is None"):
        run.begin_update(["me", None, None])
    with pytest.raises(ValueError, match="does not fit"):
        soccerlab.PenLeague(json.dumps(tiny(league="recent", pool=5, snapshot_every=144)), state)
    league = soccerlab.PenLeague(text, state)
    with pytest.raises(ValueError, match="no snapshot in slot 0"):
        league.snapshot(0)
    with pytest.raises(ValueError, match="the league"):
        run.put_league(b"garbage")
    run.put_league(league.state())
    assert not run.league_away


def test_a_different_seed_gives_different_weights():
    a = by_hand(tiny(steps=144))
    b = by_hand(tiny(steps=144, seed=8))
    assert a.policy_bytes() != b.policy_bytes()


def test_rollouts_are_numpy_buffers_of_the_worker_share():
    config = tiny()
    text = json.dumps(config)
    run = PenRun(text)
    opp = run.begin_update()
    assert opp == [None, None, None]
    r = PenWorker(text, 1).collect(0, run.params())
    n = config["copies"] * config["horizon"]
    assert r["worker"] == 1 and r["update"] == 0
    assert r["obs"].shape == (n, 12) and r["obs"].dtype == np.float32
    assert r["actions"].shape == (n, 3) and r["actions"].dtype == np.uint32
    assert set(np.unique(r["actions"])) <= {0, 1}
    for k in ["logp", "values", "rewards", "advantages", "returns", "final_values"]:
        assert r[k].shape == (n,) and r[k].dtype == np.float32 and np.isfinite(r[k]).all()
    assert r["last_values"].shape == (config["copies"],)
    assert np.all(r["logp"] <= 0.0)
    assert isinstance(r["state"], bytes)
    assert PenWorker(text, 1, state=r["state"]).update == 1


def test_bad_input_is_refused_with_value_error_and_changes_nothing():
    text = json.dumps(tiny())
    with pytest.raises(ValueError, match="unknown field"):
        PenRun(json.dumps({"wokers": 2}))
    with pytest.raises(ValueError, match="not a valid"):
        PenRun("[1, 2]")
    with pytest.raises(ValueError, match="does not exist"):
        PenWorker(text, 3)
    with pytest.raises(ValueError, match="PPO only.*previous update's weights"):
        PenWorker(json.dumps(tiny(algo="reinforce")), 0)
    run = PenRun(text)
    with pytest.raises(ValueError, match="no update begun"):
        run.finish_update([])
    params = run.params()
    run.begin_update()
    ws = [PenWorker(text, w) for w in range(3)]
    rs = [w.collect(0, params) for w in ws]
    with pytest.raises(ValueError, match="worker order"):
        run.finish_update([rs[1], rs[0], rs[2]])
    with pytest.raises(ValueError, match="expected 3 rollouts"):
        run.finish_update(rs[:2])
    bad = dict(rs[2], obs=rs[2]["obs"].astype(np.float64))
    with pytest.raises(ValueError, match="obs"):
        run.finish_update([rs[0], rs[1], bad])
    short = dict(rs[2], logp=rs[2]["logp"][:-1])
    with pytest.raises(ValueError, match="does not fit"):
        run.finish_update([rs[0], rs[1], short])
    with pytest.raises(ValueError, match="ready for update 1"):
        ws[0].collect(0, params)
    with pytest.raises(ValueError, match="parameters hold"):
        PenWorker(text, 0).collect(0, params[:-1])
    with pytest.raises(ValueError, match="not a soccerlab checkpoint"):
        PenWorker(text, 0, state=b"nonsense")
    with pytest.raises(ValueError, match="worker 0's, not worker 1's"):
        PenWorker(text, 1, state=run.worker_state(0))
    assert run.updates == 0 and np.array_equal(run.params(), params)
    run.finish_update(rs)
    assert run.updates == 1 and not np.array_equal(run.params(), params)
    assert soccerlab.PenRun is PenRun


def test_a_split_run_folder_resumes_with_the_cli(tmp_path):
    config = tiny()
    text = json.dumps(config)
    run = PenRun(text)
    workers = [PenWorker(text, w) for w in range(run.workers)]
    for _ in range(2):
        opp = run.begin_update()
        params = run.params()
        run.finish_update([w.collect(run.updates, params, opp[i]) for i, w in enumerate(workers)])
    folder = tmp_path / "half"
    run.save(str(folder))
    subprocess.run([cli(), "pen", "train", "--resume", "--out", str(folder), "--quiet"],
                   check=True, capture_output=True)
    whole = PenRun(text)
    whole.train()
    assert (folder / "policy.slpol").read_bytes() == whole.policy_bytes()
    assert PenRun.load(str(folder)).done


def test_split_feudal_run_matches_the_cli_bit_for_bit(tmp_path):
    config = tiny_feudal()
    (tmp_path / "config.json").write_text(json.dumps(config))
    out = tmp_path / "cli"
    subprocess.run([cli(), "pen", "train", "--config", str(tmp_path / "config.json"),
                    "--out", str(out), "--quiet"], check=True, capture_output=True)
    cli_policy = (out / "policy.slpol").read_bytes()
    run = by_hand(config)
    assert run.updates == 4
    assert run.policy_bytes() == cli_policy
    # Workers rebuilt from the learner's copy of their state (goal windows included).
    assert by_hand(config, restart_every_update=True).policy_bytes() == cli_policy
    run.save(str(tmp_path / "split"))
    for name in ["state.slrun", "policy.slpol", "metrics.csv", "evals.csv"]:
        assert (tmp_path / "split" / name).read_bytes() == (out / name).read_bytes(), name
    rows = json.loads(run.metrics_json())
    assert all(r["manager_entropy"] != 0.0 for r in rows), rows
    assert any(r["intrinsic"] != 0.0 for r in rows), rows


def test_split_feudal_league_run_matches_the_single_process_driver():
    config = tiny_feudal(league="recent", pool=3, snapshot_every=144, seed=11)
    whole = PenRun(json.dumps(config))
    whole.train()
    for restart in [False, True]:
        split = by_hand(config, restart_every_update=restart)
        assert split.policy_bytes() == whole.policy_bytes(), restart
        assert json.loads(split.metrics_json()) == json.loads(whole.metrics_json())
    rows = json.loads(whole.metrics_json())
    assert any(r["opponents"][0] + r["opponents"][1] > 0 for r in rows[1:]), rows


def test_feudal_rollouts_hold_the_manager_buffers_and_mlp_ones_do_not():
    config = tiny_feudal()
    text = json.dumps(config)
    run = PenRun(text)
    run.begin_update()
    params = run.params()
    rs = [PenWorker(text, w).collect(0, params) for w in range(3)]
    n, copies = config["copies"] * config["horizon"], config["copies"]
    r = rs[1]
    assert r["goals"].shape == (n, 4) and r["slices"].shape == (n, 4)
    for k in ["slice_logp", "manager_values", "manager_final_values", "intrinsic",
              "manager_advantages", "manager_returns"]:
        assert r[k].shape == (n,) and r[k].dtype == np.float32 and np.isfinite(r[k]).all(), k
    assert r["manager_last_values"].shape == (copies,)
    assert np.any(r["intrinsic"] != 0.0)
    # A rollout without its manager buffers does not fit a feudal run, and changes nothing.
    bare = {k: v for k, v in rs[2].items() if k != "manager_returns"}
    with pytest.raises(ValueError, match="does not fit"):
        run.finish_update([rs[0], rs[1], bare])
    assert run.updates == 0
    run.finish_update(rs)
    assert run.updates == 1
    mlp = json.dumps(tiny())
    m = PenWorker(mlp, 0).collect(0, PenRun(mlp).params())
    assert "goals" not in m and "manager_values" not in m
