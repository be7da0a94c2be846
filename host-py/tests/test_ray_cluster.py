"""The Ray driver on a two-node Ray cluster on this machine (``ray start --head`` plus one
``ray start --address``, loopback addresses only): one rollout actor on each node, the same
weights as the single-process run.

The nodes take 127.0.0.2 and 127.0.0.3: Ray replaces 127.0.0.1 (and ``localhost``) by the
machine's outward address, while the rest of 127.0.0.0/8 is loopback it keeps. Ray 2.60's
token authentication is turned off for this loopback-only cluster (``RAY_AUTH_MODE=disabled``);
a real cluster keeps it.

Both nodes run ``ray start --block`` in their own process group, which the test ends (by
group id, SIGTERM then SIGKILL) in a ``finally``; ``ray stop`` is not used, since it would
end every Ray process of the machine's user, not only this test's. Every step is bounded in
time."""

import hashlib
import json
import os
import pathlib
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import pytest

pytest.importorskip(
    "ray", reason="ray is not installed (pip install 'soccerlab[ray]'); the Ray cluster is untested"
)

from soccerlab import PenRun  # noqa: E402

BIN = pathlib.Path(sys.executable).parent
CONFIG = dict(hidden=[16, 16], workers=4, copies=2, horizon=24, epochs=2, minibatch=48,
              steps=3 * 192, max_ticks=60, eval_games=2, eval_every=2, reward_scale=0.01,
              seed=21)

DRIVER = """
import hashlib, json, sys
import ray
import soccerlab.ray as slray

ray.init(address=sys.argv[1], _node_ip_address=sys.argv[1].split(":")[0], log_to_driver=False)
nodes = sorted(n["NodeID"] for n in ray.nodes() if n["Alive"])
assert len(nodes) == 2, nodes
d = slray.Driver(json.loads(sys.argv[2]), actors=2)
# One actor per node: each node has one CPU and each actor asks for one.
where = sorted(ray.get([a.node.remote() for a in d.actors]))
try:
    run = d.train()
finally:
    d.shutdown()
print(json.dumps({"nodes": nodes, "actors_on": where,
                  "policy": hashlib.sha256(run.policy_bytes()).hexdigest()}))
"""


def free_ports(n):
    socks = []
    try:
        for _ in range(n):
            s = socket.socket()
            s.bind(("127.0.0.1", 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def node_args(ip, ports):
    names = ["--node-manager-port", "--object-manager-port", "--dashboard-agent-listen-port",
             "--dashboard-agent-grpc-port", "--metrics-export-port", "--runtime-env-agent-port"]
    args = [f"{k}={p}" for k, p in zip(names, ports)]
    return args + [f"--node-ip-address={ip}", "--num-cpus=1",
                   "--object-store-memory=100000000", "--disable-usage-stats", "--block"]


def end_group(proc):
    for sig, wait in [(signal.SIGTERM, 15), (signal.SIGKILL, 5)]:
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def wait_for_nodes(address, n, deadline):
    probe = ("import ray, sys; ray.init(address=sys.argv[1], "
             "_node_ip_address=sys.argv[1].split(':')[0], log_to_driver=False); "
             "print(sum(1 for x in ray.nodes() if x['Alive']))")
    while time.monotonic() < deadline:
        r = subprocess.run([sys.executable, "-c", probe, address], capture_output=True,
                           text=True, timeout=max(5, deadline - time.monotonic()))
        if r.returncode == 0 and r.stdout.strip().splitlines()[-1:] == [str(n)]:
            return
        time.sleep(1)
    raise TimeoutError(f"the Ray cluster at {address} did not reach {n} nodes in time")


def test_two_node_loopback_cluster_matches_the_single_process_run():
    ports = free_ports(13)
    gcs = ports[0]
    address = f"127.0.0.2:{gcs}"
    # A short root: Ray's socket paths must stay under the 107-byte limit.
    temp = tempfile.mkdtemp(prefix="slray-", dir="/tmp")
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0", RAY_AUTH_MODE="disabled")
    procs = []
    log = pathlib.Path(temp) / "nodes.log"
    try:
        with open(log, "w") as out:
            procs.append(subprocess.Popen(
                [str(BIN / "ray"), "start", "--head", f"--port={gcs}", "--include-dashboard=false",
                 f"--temp-dir={temp}", *node_args("127.0.0.2", ports[1:7])],
                stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True))
            deadline = time.monotonic() + 120
            wait_for_nodes(address, 1, deadline)
            procs.append(subprocess.Popen(
                [str(BIN / "ray"), "start", f"--address={address}", *node_args("127.0.0.3", ports[7:13])],
                stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True))
            wait_for_nodes(address, 2, deadline)
            r = subprocess.run([sys.executable, "-c", DRIVER, address, json.dumps(CONFIG)],
                               capture_output=True, text=True, timeout=180, env=env)
        assert r.returncode == 0, r.stderr[-3000:]
        got = json.loads(r.stdout.strip().splitlines()[-1])
        assert got["actors_on"] == got["nodes"], "one rollout actor on each node"
        run = PenRun(json.dumps(CONFIG))
        run.train()
        assert got["policy"] == hashlib.sha256(run.policy_bytes()).hexdigest()
    except BaseException:
        print(log.read_text()[-3000:] if log.exists() else "(no node log)")
        raise
    finally:
        for p in reversed(procs):
            end_group(p)
        shutil.rmtree(temp, ignore_errors=True)
