"""`make cluster-test`: a two-node Ray cluster on this machine (tests/cluster/cluster.py) runs (a) the runs
of one experiment (`runner.workers=ray`) on both nodes with the metrics of local workers, (b) a sweep's
jobs (`hydra/launcher=ray_cluster`) on both nodes, and (c) the experiment again while its second node is killed:
the runs it held are retried on the head and the metrics are the same. Then the cluster stops and no
process of it is left. Each step prints which run or job ran on which node."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from tests.conftest import ROOT, read_json, run_cli

pytest.importorskip("ray", reason="the [ray] extra is not installed; `make cluster-test` builds .venv-ray")
pytestmark = pytest.mark.ray

from tests.cluster.cluster import NODES, LocalCluster  # noqa: E402 - only where Ray is installed

# Table 1.4's experiment at a reduced budget: two networks x two runs = four Ray tasks of a few seconds each,
# long enough that (c) finds one mid-run (at 6 x 10 a run took 0.5 s and CI's poll missed every one).
REDUCED = [
    "experiment=exploration_nn_comparison",
    "runner.runs=2",
    "runner.only=[mlp5,rbf5]",
    "learner.generations=60",
    "learner.population=30",
    "runner.figure=false",
]


@pytest.fixture(scope="module")
def cluster():
    started = time.monotonic()
    cluster = LocalCluster()
    try:
        cluster.start()
        print(f"\ncluster at {cluster.address} ({cluster.temp_dir}), up in {time.monotonic() - started:.0f} s:")
        for name in NODES:
            print(f"  node {name}: {cluster.nodes[name]}")
        yield cluster
    finally:
        left = cluster.stop()
        print(f"cluster stopped; processes left behind: {len(left)}")
        assert not left, f"processes of the cluster still running after it stopped: {left}"


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """metrics.json of the reduced experiment on two local worker processes (forked)."""
    out = tmp_path_factory.mktemp("local") / "run"
    started = time.monotonic()
    done = run_cli(*REDUCED, "runner.workers=2", f"hydra.run.dir={out}", timeout=600)
    assert done.returncode == 0, done
    print(f"\nreference: the reduced experiment on two local worker processes in {time.monotonic() - started:.0f} s")
    return read_json(out / "metrics.json")


def ray_run(cluster, out, **popen):
    args = [sys.executable, "-m", "framework.cli", *REDUCED, "runner.workers=ray", f"hydra.run.dir={out}"]
    return subprocess.Popen(args, cwd=ROOT, env={**cluster.env(), "EMBODIED_NO_PROGRESS": "1"}, text=True, **popen)


def attempts(out, cluster) -> dict[str, list[str]]:
    """{run: [the node of each attempt]} from the run's timings.json."""
    ran_on = read_json(out / "timings.json")["ran_on"]
    named = {node_id: name for name, node_id in cluster.nodes.items()}
    return {run: [named.get(place["node"], place["node"]) for place in places] for run, places in ran_on.items()}


def test_a_the_runs_of_one_experiment_go_to_both_nodes_with_the_metrics_of_local_workers(cluster, reference, tmp_path):
    out, started = tmp_path / "run", time.monotonic()
    run = ray_run(cluster, out, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    output, _ = run.communicate(timeout=600)
    assert run.returncode == 0, output
    where = attempts(out, cluster)
    print(
        f"\n(a) runner.workers=ray ({time.monotonic() - started:.0f} s):",
        ", ".join(f"{name} on {nodes[-1]}" for name, nodes in sorted(where.items())),
    )
    assert sorted(where) == ["mlp5/run0", "mlp5/run1", "rbf5/run0", "rbf5/run1"]
    assert all(len(nodes) == 1 for nodes in where.values()), where  # nothing died: one attempt each
    assert {nodes[0] for nodes in where.values()} == set(NODES)
    assert read_json(out / "metrics.json") == reference
    print("(a) metrics.json equals that of two local worker processes")


def test_b_a_sweep_with_the_ray_launcher_puts_its_jobs_on_both_nodes(cluster, tmp_path):
    sweep, started = tmp_path / "sweep", time.monotonic()
    done = run_cli(
        "-m",
        "experiment=obstacle_avoidance_rbf",
        "runner.runs=1",
        "learner.generations=3",
        "learner.population=6",
        "task.steps=60",
        "runner.figure=false",
        "runner.test_world=null",
        "runner.workers=1",
        "seed=range(2)",  # two jobs at once on two one-CPU nodes: one each
        "hydra/launcher=ray_cluster",  # conf/hydra/launcher/ray_cluster.yaml: address auto, the cluster's object store
        f"hydra.sweep.dir={sweep}",
        env=cluster.env(),
        timeout=600,
    )
    assert done.returncode == 0, done
    where = {job: attempts(sweep / str(job), cluster)["run0"][0] for job in range(2)}
    print(
        f"\n(b) hydra/launcher=ray_cluster ({time.monotonic() - started:.0f} s):",
        ", ".join(f"job {job} (seed={job}) on {node}" for job, node in where.items()),
    )
    assert [read_json(sweep / str(job) / "status.json")["status"] for job in range(2)] == ["COMPLETED"] * 2
    assert set(where.values()) == set(NODES)


def test_c_the_runs_of_a_node_killed_mid_run_are_retried_on_the_head_with_the_same_metrics(
    cluster, reference, tmp_path
):
    out, started = tmp_path / "run", time.monotonic()
    run = ray_run(cluster, out, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 300
        # A worker of the second node at a run, and still at it 2 s later: mid-run, its start recorded (a fresh
        # worker's first put into the inbox took over 0.5 s once, and the kill left no attempt on record).
        while True:
            assert run.poll() is None and time.monotonic() < deadline, "no run started on the second node"
            busy = cluster.running_job("second")
            time.sleep(2 if busy else 0.05)
            if busy and cluster.running_job("second") == busy:
                break
        cluster.kill_node("second")
        print(f"\n(c) killed node second (all its processes, SIGKILL) while its worker {busy} ran a run")
        output, _ = run.communicate(timeout=600)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 0, output
    where = attempts(out, cluster)
    print(
        f"(c) runner.workers=ray ({time.monotonic() - started:.0f} s):",
        ", ".join(f"{name} on {' then '.join(nodes)}" for name, nodes in sorted(where.items())),
    )
    retried = {name: nodes for name, nodes in where.items() if len(nodes) > 1}
    assert retried and all(nodes[0] == "second" and nodes[-1] == "head" for nodes in retried.values()), where
    assert read_json(out / "metrics.json") == reference
    print(f"(c) {len(retried)} run(s) retried on the head; metrics.json equals that of two local worker processes")
