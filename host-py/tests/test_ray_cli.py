"""``python -m soccerlab.ray``: the Ray driver from the shell. Each command starts its own
local Ray (two CPUs here) in a subprocess and writes what the CLI writes: a train's run
folder is ``PenRun.train()``'s, an elo's tables are ``soccerlab pen elo``'s, byte for byte."""

import json
import pathlib
import subprocess
import sys

import pytest

pytest.importorskip(
    "ray", reason="ray is not installed (pip install 'soccerlab[ray]'); the Ray CLI is untested"
)

from soccerlab import PenRun  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
TINY = dict(hidden=[16, 16], workers=3, copies=2, horizon=24, epochs=2, minibatch=48,
            steps=4 * 144, max_ticks=60, eval_games=2, eval_every=2, reward_scale=0.01,
            seed=7, league="pfsp", pool=2, snapshot_every=144)


def cli():
    exe = ROOT / "target" / "release" / "soccerlab"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "soccerlab-cli"], cwd=ROOT,
                       check=True)
    return str(exe)


def slray(*args, check=True):
    r = subprocess.run([sys.executable, "-m", "soccerlab.ray", *args], capture_output=True,
                       text=True, timeout=300)
    if check:
        assert r.returncode == 0, r.stderr[-3000:]
    return r


def test_train_writes_the_single_process_run_folder_and_rates_its_snapshots(tmp_path):
    (tmp_path / "cfg.json").write_text(json.dumps(TINY))
    out = tmp_path / "run"
    r = slray("train", "--config", str(tmp_path / "cfg.json"), "--out", str(out), "--actors", "2",
              "--rating-games", "4", "--rating-pool-games", "2")
    assert "4 updates" in r.stdout and "update 4: 576 of 576 steps" in r.stderr
    whole = PenRun(json.dumps(TINY))
    whole.train()
    assert (out / "policy.slpol").read_bytes() == whole.policy_bytes()
    rows = (out / "ratings.csv").read_text().splitlines()
    assert rows[0] == "run,steps,rating,score" and len(rows) == 5
    assert [row.split(",")[1] for row in rows[1:]] == ["144", "288", "432", "576"]
    # An existing folder is refused before Ray starts; --resume of a complete run says so.
    r = slray("train", "--config", str(tmp_path / "cfg.json"), "--out", str(out), check=False)
    assert r.returncode == 2 and "exists" in r.stderr
    r = slray("train", "--resume", str(out), "--out", str(out), check=False)
    assert r.returncode == 2 and "complete" in r.stderr


def test_elo_writes_pen_elo_s_tables(tmp_path):
    runs = []
    for seed in [1, 2]:
        run = tmp_path / f"r{seed}"
        subprocess.run(
            [cli(), "pen", "train", "--out", str(run), "--steps", "1024", "--workers", "2",
             "--copies", "4", "--horizon", "8", "--hidden", "16,16", "--minibatch", "32",
             "--epochs", "1", "--eval-games", "0", "--save-every", "512", "--seed", str(seed),
             "--quiet"], check=True, capture_output=True)
        runs.append(str(run))
    flags = ["--games", "3", "--pool-games", "2", "--cap", "120", "--seed", "5"]
    subprocess.run([cli(), "pen", "elo", *runs, "--out", str(tmp_path / "cli"), *flags,
                    "--threads", "1"], check=True, capture_output=True)
    slray("elo", *runs, "--out", str(tmp_path / "ray"), *flags, "--tasks", "3")
    for name in ["pool.csv", "ratings.csv"]:
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()


def test_bad_input_is_refused_before_ray_starts(tmp_path):
    r = slray("sweep", "--grid", "league", "--out", str(tmp_path / "s"), check=False)
    assert r.returncode == 2 and "KEY=V1,V2" in r.stderr
    (tmp_path / "bad.json").write_text('{"workers": "many"}')
    r = slray("train", "--config", str(tmp_path / "bad.json"), "--out", str(tmp_path / "t"),
              check=False)
    assert r.returncode == 2 and "workers" in r.stderr
    r = slray("elo", str(tmp_path), "--out", str(tmp_path / "e"), check=False)
    assert r.returncode == 2 and "policies" in r.stderr
    assert not (tmp_path / "t").exists() and not (tmp_path / "e").exists()
