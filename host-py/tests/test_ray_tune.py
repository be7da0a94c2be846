"""Sweeps on Ray Tune (``soccerlab.ray.sweep``): every trial is an ordinary run folder with
the bits of the same configuration run alone, and the summary has a row per trial and per
arm."""

import csv
import json
import pathlib

import pytest

ray = pytest.importorskip(
    "ray", reason="ray is not installed (pip install 'soccerlab[ray]'); sweeps are untested"
)
pytest.importorskip(
    "ray.tune", reason="Ray Tune's dependencies are missing (pip install 'ray[tune]')",
    exc_type=ImportError,
)

from soccerlab import PenRun  # noqa: E402
import soccerlab.ray as slray  # noqa: E402

BASE = dict(hidden=[16, 16], workers=2, copies=2, horizon=24, epochs=2, minibatch=48,
            steps=3 * 96, max_ticks=60, eval_games=2, eval_every=0, reward_scale=0.01)


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()


def test_sweep_trials_are_run_folders_with_the_bits_of_a_lone_run(local_ray, tmp_path):
    out = tmp_path / "sweep"
    rows = slray.sweep(BASE, {"reward": ["score", "paper"]}, str(out), seeds=[1, 2],
                       report_every=2)
    assert [(r["reward"], r["seed"]) for r in rows] == [
        ("paper", 1), ("paper", 2), ("score", 1), ("score", 2)]
    for r in rows:
        folder = pathlib.Path(r["folder"])
        assert folder.name == f"reward={r['reward']}-seed={r['seed']}"
        for name in ["config.json", "state.slrun", "policy.slpol", "metrics.csv", "evals.csv"]:
            assert (folder / name).exists(), name
        alone = PenRun(json.dumps({**BASE, "reward": r["reward"], "seed": r["seed"]}))
        alone.train()
        assert (folder / "policy.slpol").read_bytes() == alone.policy_bytes()
        assert r["updates"] == 3 and r["steps"] == 3 * 96
        # A resumable run folder: PenRun reads it back.
        assert PenRun.load(str(folder)).policy_bytes() == alone.policy_bytes()
    with open(out / "summary.csv") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 4 and table[0]["reward"] == "paper"
    md = (out / "summary.md").read_text().splitlines()
    assert md[0].startswith("| reward | seeds |") and len(md) == 4
    assert "| paper | 1,2 |" in md[2]
    svg = (out / "summary.svg").read_text()
    assert svg.count("<polyline") == 4 and "reward=paper, seed 2" in svg
    # One evaluation per trial (at the end): one point per line, the win rate in [0, 1].
    evals = (out / "evals.svg").read_text()
    assert evals.count("<polyline") == 4 and "greedy win rate" in evals


def test_sweep_refuses_bad_grids_before_any_trial(local_ray, tmp_path):
    with pytest.raises(ValueError, match="unknown reward"):
        slray.sweep(BASE, {"reward": ["nope"]}, str(tmp_path), seeds=[1])
    with pytest.raises(ValueError, match="seeds go in seeds"):
        slray.sweep(BASE, {"seed": [1, 2]}, str(tmp_path))
    with pytest.raises(ValueError, match="non-empty lists"):
        slray.sweep(BASE, {"reward": []}, str(tmp_path))
    with pytest.raises(ValueError, match="non-negative integers"):
        slray.sweep(BASE, {"reward": ["score"]}, str(tmp_path), seeds=[-1])
    assert not (tmp_path / "summary.csv").exists()
