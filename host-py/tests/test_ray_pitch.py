"""The pitch's three methods on Ray Tune (``soccerlab.ray.pitch_sweep``): every trial is the
run folder of ``soccerlab pitch train`` run by hand with the same arguments, and the summary
reads ``pitch eval``'s numbers per trial and per method."""

import csv
import json
import pathlib
import shutil
import subprocess
import time

import pytest

ray = pytest.importorskip(
    "ray", reason="ray is not installed (pip install 'soccerlab[ray]'); pitch sweeps are untested"
)
pytest.importorskip(
    "ray.tune", reason="Ray Tune's dependencies are missing (pip install 'ray[tune]')",
    exc_type=ImportError,
)

import soccerlab.ray as slray  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
# A tiny network: `pitch train --config` needs every field of the run configuration.
CFG = {
    "algo": "ddqn", "steps": 300, "seed": 1, "hidden": [16], "batch": 16, "lr": 1e-3,
    "gamma": 0.99, "n_step": 4, "warmup": 50, "epsilon_start": 1.0, "epsilon_end": 0.1,
    "epsilon_steps": 200, "target_every": 100, "update_every": 2, "capacity": 2000,
    "alpha": 0.6, "beta0": 0.4, "lambda1": 0.04, "lambda2": 1.0,
    "checkpoint_every": 100, "weights": None,
}
EVAL = ["--repeats", "1", "--no-baselines", "--trajectories", "0"]


def cli():
    exe = ROOT / "target" / "release" / "soccerlab"
    if not exe.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-q", "-p", "soccerlab-cli"], cwd=ROOT, check=True
        )
    return str(exe)


@pytest.fixture(scope="module")
def pitch_inputs(tmp_path_factory):
    """Demonstrations of five GRF games (the fifth is the test split's), the tiny network's
    configuration and the weights of a one-iteration `pitch irl` run on them."""
    tmp = tmp_path_factory.mktemp("pitch")
    data = ROOT.parent / "shared" / "data" / "grf-builtin"
    for g in ["Game_1", "Game_2", "Game_3", "Game_4", "Game_5"]:
        shutil.copytree(data / g, tmp / "data" / g)
    subprocess.run(
        [cli(), "pitch", "demos", "--data", str(tmp / "data"), "--out", str(tmp / "demos"),
         "--mapping", "grf", "--trajectories", "0"],
        check=True, capture_output=True,
    )
    (tmp / "cfg.json").write_text(json.dumps(CFG))
    subprocess.run(
        [cli(), "pitch", "irl", "--demos", str(tmp / "demos" / "demos.sldm"), "--out",
         str(tmp / "irl"), "--iterations", "1", "--steps", "200", "--config",
         str(tmp / "cfg.json")],
        check=True, capture_output=True,
    )
    return {"demos": str(tmp / "demos" / "demos.sldm"), "cfg": str(tmp / "cfg.json"),
            "weights": str(tmp / "irl" / "weights.json"), "tmp": tmp}


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()


def test_pitch_sweep_trials_are_the_clis_run_folders(local_ray, pitch_inputs, tmp_path):
    t0 = time.perf_counter()
    out = tmp_path / "sweep"
    res = slray.pitch_sweep(
        pitch_inputs["demos"], str(out), seeds=(1, 2), steps=300,
        irl_weights={1: pitch_inputs["weights"], 2: pitch_inputs["weights"]},
        extra_args=["--config", pitch_inputs["cfg"]], eval_args=EVAL, cli=cli(),
    )
    rows = res["rows"]
    assert [(r["method"], r["seed"]) for r in rows] == [
        ("DDQN", 1), ("DDQN", 2), ("DDQN_IRL", 1), ("DDQN_IRL", 2), ("DQAAS", 1), ("DQAAS", 2)]
    for r in rows:
        folder = pathlib.Path(r["folder"])
        assert folder == out / f"{r['algo']}-s{r['seed']}"
        for name in ["config.json", "state.slrun", "qnet.slq", "metrics.csv"]:
            assert (folder / name).exists(), name
        c = json.loads((folder / "config.json").read_text())
        assert c["seed"] == r["seed"] and c["steps"] == 300 and c["hidden"] == [16]
        assert r["episodes"] > 0 and r["position_kl"] >= 0 and r["action_kl"] >= 0
    assert json.loads((out / "dqaas-s1" / "config.json").read_text())["l2_mean"] is True
    # The same bytes as the command run by hand.
    direct = tmp_path / "direct"
    subprocess.run(
        [cli(), "pitch", "train", "--algo", "dqaas", "--demos", pitch_inputs["demos"], "--out",
         str(direct), "--steps", "300", "--seed", "2", "--l2-mean", "--config",
         pitch_inputs["cfg"]],
        check=True, capture_output=True,
    )
    assert (out / "dqaas-s2" / "qnet.slq").read_bytes() == (direct / "qnet.slq").read_bytes()
    assert (out / "ddqn-s1" / "qnet.slq").read_bytes() != (out / "ddqn-s2" / "qnet.slq").read_bytes()
    # eval.json is pitch eval's, one agent per seed, and the rows are its numbers.
    ev = json.loads((out / "eval" / "eval.json").read_text())
    assert res["eval"] == ev
    ddqn = next(m for m in ev["methods"] if m["method"] == "DDQN")
    assert len(ddqn["agents"]) == 2
    assert rows[1]["position_kl"] == ddqn["position_kl"][1][0]
    assert rows[1]["goals_per_episode"] == ddqn["goals_per_episode"][1]
    with open(out / "summary.csv") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 6 and table[0]["method"] == "DDQN" and table[0]["seed"] == "1"
    md = (out / "summary.md").read_text().splitlines()
    assert md[0].startswith("| method | seeds | position KL (all) |") and len(md) == 5
    assert md[3].startswith("| DDQN_IRL | 1,2 |") and "±" in md[2]
    svg = (out / "summary.svg").read_text()
    assert svg.count("<polyline") == 6 and "DQAAS, seed 2" in svg
    # A second sweep into the same folder is refused unless forced.
    with pytest.raises(ValueError, match="force=True"):
        slray.pitch_sweep(pitch_inputs["demos"], str(out), algos=["ddqn"], seeds=[1],
                          steps=300, cli=cli())
    print(f"pitch sweep test: {time.perf_counter() - t0:.1f} s")


def test_an_interrupted_pitch_sweep_resumes(local_ray, pitch_inputs, tmp_path):
    # Trial ddqn-s1 complete, ddqn-s2 killed after its first checkpoint: the resumed sweep
    # keeps the first, continues the second with `pitch train --resume`, and ends with the
    # bytes of the trial run by hand without interruption.
    out = tmp_path / "sweep"
    args = dict(algos=["ddqn"], steps=1500, extra_args=["--config", pitch_inputs["cfg"]],
                eval_args=EVAL, cli=cli())
    slray.pitch_sweep(pitch_inputs["demos"], str(out), seeds=[1], **args)
    done = (out / "ddqn-s1" / "qnet.slq").stat().st_mtime_ns
    cmd = slray.pitch_trial_args(cli(), pitch_inputs["demos"], str(out / "ddqn-s2"), "ddqn", 2,
                                 1500, extra_args=["--config", pitch_inputs["cfg"]])
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while time.time() < deadline and not (out / "ddqn-s2" / "state.slrun").exists():
        time.sleep(0.01)
    p.kill()
    p.wait()
    assert (out / "ddqn-s2" / "state.slrun").exists()
    with pytest.raises(ValueError, match="resume=True"):
        slray.pitch_sweep(pitch_inputs["demos"], str(out), seeds=[1, 2], **args)
    with pytest.raises(ValueError, match="exclude"):
        slray.pitch_sweep(pitch_inputs["demos"], str(out), seeds=[1, 2], force=True,
                          resume=True, **args)
    res = slray.pitch_sweep(pitch_inputs["demos"], str(out), seeds=[1, 2], resume=True, **args)
    assert res["resumed"] == {"ddqn-s1": "complete", "ddqn-s2": "partial"}
    assert (out / "ddqn-s1" / "qnet.slq").stat().st_mtime_ns == done
    direct = tmp_path / "direct"
    subprocess.run(slray.pitch_trial_args(cli(), pitch_inputs["demos"], str(direct), "ddqn", 2,
                                          1500, extra_args=["--config", pitch_inputs["cfg"]]),
                   check=True, capture_output=True)
    assert (out / "ddqn-s2" / "qnet.slq").read_bytes() == (direct / "qnet.slq").read_bytes()
    assert [r["seed"] for r in res["rows"]] == [1, 2]


def test_the_shell_command_runs_a_pitch_sweep(pitch_inputs, tmp_path):
    # python -m soccerlab.ray pitch-sweep in a process of its own (its own local Ray): the
    # trial is the CLI's run folder, byte for byte.
    import sys

    out = tmp_path / "sweep"
    r = subprocess.run(
        [sys.executable, "-m", "soccerlab.ray", "pitch-sweep", "--demos", pitch_inputs["demos"],
         "--out", str(out), "--algos", "dqaas", "--seeds", "2", "--steps", "300", "--config",
         pitch_inputs["cfg"], "--cli", cli(), *[f"--eval-arg={x}" for x in EVAL]],
        capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "1 trials" in r.stdout
    direct = tmp_path / "direct"
    subprocess.run(slray.pitch_trial_args(cli(), pitch_inputs["demos"], str(direct), "dqaas", 2,
                                          300, extra_args=["--config", pitch_inputs["cfg"]]),
                   check=True, capture_output=True)
    assert (out / "dqaas-s2" / "qnet.slq").read_bytes() == (direct / "qnet.slq").read_bytes()
    assert (out / "eval" / "eval.json").exists() and (out / "summary.md").exists()
    r = subprocess.run([sys.executable, "-m", "soccerlab.ray", "pitch-sweep", "--demos",
                        pitch_inputs["demos"], "--out", str(out), "--irl-weights", "one"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "SEED=FILE" in r.stderr


def test_pitch_sweep_names_a_failed_trial(local_ray, pitch_inputs, tmp_path):
    # --weight-norm is refused by `pitch train --algo ddqn`: the trial fails, its stderr shows.
    with pytest.raises(RuntimeError, match=r"(?s)trial ddqn-s3.*weight-norm is for --algo ddqn-irl"):
        slray.pitch_sweep(pitch_inputs["demos"], str(tmp_path / "bad"), algos=["ddqn"],
                          seeds=[3], steps=100, cli=cli(),
                          extra_args=["--config", pitch_inputs["cfg"], "--weight-norm", "0.5"])


def test_pitch_sweep_refuses_bad_input_before_any_trial(local_ray, pitch_inputs, tmp_path):
    d, exe = pitch_inputs["demos"], cli()
    cases = [
        (dict(algos=["ppo"]), "algos must be"),
        (dict(algos=[]), "algos must be"),
        (dict(seeds=[1, 1]), "seeds must be"),
        (dict(seeds=[-1]), "seeds must be"),
        (dict(steps=0), "steps must be"),
        (dict(algos=["ddqn-irl"]), "need irl_weights"),
        (dict(algos=["ddqn-irl"], seeds=[1, 2], irl_weights={1: pitch_inputs["weights"]}),
         r"no weights.json for seed\(s\) \[2\]"),
        (dict(extra_args=["--seed", "4"]), "may not set --seed"),
        (dict(extra_args="--config x"), "list of strings"),
        (dict(cli=str(tmp_path / "nothing")), "not an executable"),
    ]
    for kwargs, msg in cases:
        kwargs.setdefault("cli", exe)
        kwargs.setdefault("algos", ["ddqn"])
        with pytest.raises(ValueError, match=msg):
            slray.pitch_sweep(d, str(tmp_path / "out"), **kwargs)
    with pytest.raises(ValueError, match="is not a file"):
        slray.pitch_sweep(str(tmp_path / "none.sldm"), str(tmp_path / "out"), cli=exe)
    assert not (tmp_path / "out").exists()


def test_find_cli_order(tmp_path, monkeypatch):
    monkeypatch.setenv("SOCCERLAB_CLI", cli())
    assert slray.find_cli() == cli()
    monkeypatch.setenv("SOCCERLAB_CLI", str(tmp_path / "nope"))
    with pytest.raises(ValueError, match="SOCCERLAB_CLI"):
        slray.find_cli()
    assert slray.find_cli(cli()) == cli()
