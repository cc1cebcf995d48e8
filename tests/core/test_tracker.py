"""tracker=mlflow (framework/tracking.py): a sweep is a parent MLflow run, each job a child run with its
parameters, metrics, learning curve and files; a run's manifest names its MLflow run; a store that cannot
be written is a warning, never a failed run."""

from __future__ import annotations

import importlib.util
import os
import signal
import time

import pytest

from tests.conftest import read_json, run_cli

# Found, not imported: importing MLflow takes seconds, which collection would pay in every xdist worker.
pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("mlflow") is None,
    reason="the [mlflow] extra: pip install -e '.[mlflow]' (make setup does)",
)

# Two Q-learning runs side by side, 20 episodes of at most 50 steps: a curve of 20 points in seconds.
TINY_Q = ["experiment=obstacle_avoidance_q", "runner.runs=2", "runner.episodes=20", "runner.steps=50"]
TINY_Q += ["runner.figure=false", "tracker=mlflow"]


def _client(store):
    os.environ.setdefault("MLFLOW_ALLOW_FILE_STORE", "true")
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=store.resolve().as_uri())


def test_a_folder_is_logged_as_a_child_of_its_sweep_with_its_curves(tmp_path, monkeypatch):
    """The callback's own work, in this process, on a run folder laid out as a run leaves it."""
    import numpy as np
    from omegaconf import OmegaConf

    from framework.results import atomic_write_json
    from framework.tracking import PARENT_RUN, MlflowTracker

    monkeypatch.delenv(PARENT_RUN, raising=False)
    sweep, job = tmp_path / "sweep", tmp_path / "sweep" / "0"
    (job / ".hydra").mkdir(parents=True)
    (job / ".hydra" / "config.yaml").write_text("name: toy\nseed: 3\nrunner: {plugin: toy, steps: 7, tags: [a, b]}\n")
    atomic_write_json(job / "metrics.json", {"score": 1.5, "per_run": [1, 2], "arena": "maze", "v": {"mlp5+ga": 2}})
    atomic_write_json(job / "status.json", {"status": "COMPLETED"})
    atomic_write_json(job / "manifest.json", {"seed": 3})
    np.savez(job / "episodes.npz", lengths=np.array([[1.0, 3.0, 5.0], [3.0, 5.0, 7.0]]))
    (sweep / "summary.md").write_text("# the summary\n")
    tracker = MlflowTracker(str(tmp_path / "mlruns"))
    sweep_cfg = OmegaConf.create({"name": "toy", "hydra": {"sweep": {"dir": str(sweep)}}})
    tracker.on_multirun_start(sweep_cfg)
    tracker.on_job_end(OmegaConf.create({"name": "toy", "hydra": {"runtime": {"output_dir": str(job)}}}))
    tracker.on_multirun_end(sweep_cfg)

    client = _client(tmp_path / "mlruns")
    tracking = read_json(job / "manifest.json")["tracking"]
    run, parent = client.get_run(tracking["run_id"]), client.get_run(tracking["parent_run_id"])
    assert tracking["uri"] == (tmp_path / "mlruns").resolve().as_uri() and read_json(job / "manifest.json")["seed"] == 3
    assert parent.info.run_name == "sweep" and parent.info.status == "FINISHED"
    assert run.info.run_name == "sweep/0" and run.info.status == "FINISHED"
    assert run.data.tags["mlflow.parentRunId"] == parent.info.run_id and run.data.tags["metric.arena"] == "maze"
    assert run.data.params == {
        "name": "toy",
        "seed": "3",
        "runner.plugin": "toy",
        "runner.steps": "7",
        "runner.tags": '["a", "b"]',
    }
    assert run.data.metrics["score"] == 1.5 and run.data.metrics["v.mlp5_ga"] == 2  # '+' is not in MLflow's keys
    history = sorted(client.get_metric_history(run.info.run_id, "per_run"), key=lambda m: m.step)
    assert [(m.step, m.value) for m in history] == [(0, 1.0), (1, 2.0)]
    curve = sorted(client.get_metric_history(run.info.run_id, "episode_length.mean"), key=lambda m: m.step)
    assert [(m.step, m.value) for m in curve] == [(0, 2.0), (1, 4.0), (2, 6.0)]
    assert {a.path for a in client.list_artifacts(run.info.run_id)} == {
        ".hydra",
        "episodes.npz",
        "manifest.json",
        "metrics.json",
        "status.json",
    }
    assert [a.path for a in client.list_artifacts(parent.info.run_id)] == ["summary.md"]
    assert PARENT_RUN not in os.environ


@pytest.mark.campaign
def test_a_sweep_is_a_parent_run_whose_jobs_are_children_with_their_curves(tmp_path):
    result = run_cli("-m", *TINY_Q, "seed=0,1", cwd=tmp_path)
    assert result.returncode == 0, result
    assert "warning" not in result.stderr, result
    (sweep,) = (tmp_path / "outputs" / "sweeps").iterdir()
    client = _client(tmp_path / "outputs" / "mlruns")
    experiment = client.get_experiment_by_name("obstacle_avoidance_q")
    (parent,) = client.search_runs([experiment.experiment_id], "tags.`embodied.kind` = 'sweep'")
    assert parent.info.run_name == sweep.name and parent.info.status == "FINISHED"
    assert {"summary.md", "summary.csv", "multirun.yaml"} <= {a.path for a in client.list_artifacts(parent.info.run_id)}
    children = client.search_runs(
        [experiment.experiment_id], f"tags.mlflow.parentRunId = '{parent.info.run_id}'", order_by=["params.seed"]
    )
    assert [c.data.params["seed"] for c in children] == ["0", "1"]
    for job, child in enumerate(children):
        folder = sweep / str(job)
        metrics = read_json(folder / "metrics.json")
        assert child.info.status == "FINISHED" and child.info.run_name == f"{sweep.name}/{job}"
        assert read_json(folder / "manifest.json")["tracking"] == {
            "uri": (tmp_path / "outputs" / "mlruns").resolve().as_uri(),
            "run_id": child.info.run_id,
            "parent_run_id": parent.info.run_id,
        }
        assert child.data.params["runner.episodes"] == "20" and child.data.params["name"] == "obstacle_avoidance_q"
        assert child.data.metrics["test_length_learned"] == pytest.approx(metrics["test_length_learned"])
        assert child.data.tags["metric.arena"] == metrics["arena"]
        curve = client.get_metric_history(child.info.run_id, "episode_length.mean")
        assert [m.step for m in sorted(curve, key=lambda m: m.step)] == list(range(20))
        per_run = client.get_metric_history(child.info.run_id, "test_length_learned_per_run")
        assert [m.value for m in sorted(per_run, key=lambda m: m.step)] == metrics["test_length_learned_per_run"]
        files = {a.path for a in client.list_artifacts(child.info.run_id)}
        assert {"metrics.json", "episodes.npz", "table.md", ".hydra", "obstacle_avoidance_q.log"} <= files


@pytest.mark.campaign
def test_an_interrupted_sweep_ends_killed_with_its_summary_not_running(tmp_path):
    from tests.core.test_reliability import start, wait_for

    sweep = tmp_path / "sweep"
    slow = [a for a in TINY_Q if not a.startswith(("runner.episodes", "runner.steps"))]
    proc = start(
        "-m", *slow, "runner.episodes=2000", "runner.steps=200", "seed=0,1", f"hydra.sweep.dir={sweep}", cwd=tmp_path
    )
    wait_for(sweep / "0" / "status.json")
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=60) == 130, proc.stderr.read()
    client = _client(tmp_path / "outputs" / "mlruns")
    experiment = client.get_experiment_by_name("obstacle_avoidance_q")
    (parent,) = client.search_runs([experiment.experiment_id], "tags.`embodied.kind` = 'sweep'")
    assert parent.info.status == "KILLED"
    assert "summary.md" in {a.path for a in client.list_artifacts(parent.info.run_id)}


@pytest.mark.campaign
def test_a_run_is_tracked_and_a_store_that_cannot_be_written_is_a_warning(tmp_path):
    result = run_cli(*TINY_Q, cwd=tmp_path)
    assert result.returncode == 0, result
    (run,) = (tmp_path / "outputs" / "runs").iterdir()
    tracking = read_json(run / "manifest.json")["tracking"]
    assert tracking["parent_run_id"] is None
    tracked = _client(tmp_path / "outputs" / "mlruns").get_run(tracking["run_id"])
    assert tracked.info.status == "FINISHED" and tracked.data.params["seed"] == "0"

    (tmp_path / "blocked").write_text("a file where the store's folder would go\n")
    result = run_cli(*TINY_Q, "seed=1", "hydra.callbacks.tracker.store=blocked/mlruns", cwd=tmp_path)
    assert result.returncode == 0, result
    assert "warning: tracker=mlflow:" in result.stderr and "is not tracked" in result.stderr, result
    (run,) = set((tmp_path / "outputs" / "runs").iterdir()) - {run}
    assert read_json(run / "status.json")["status"] == "COMPLETED" and (run / "metrics.json").is_file()
    assert "tracking" not in read_json(run / "manifest.json")
