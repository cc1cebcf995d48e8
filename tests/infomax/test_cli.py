"""The infomax_sweep experiment through the `embodied` command on a tiny budget: each job writes the
infomax_head outputs, the sweep its behaviour table (one CLI call: starting one costs seconds)."""

import pytest

from framework.build import build
from framework.config import registry_for
from framework.errors import ConfigError
from tests.conftest import read_json, run_cli

TINY_BUDGET = [
    "runner.rooms=6", "runner.steps=30", "runner.tiny_rooms=3", "runner.tiny_steps=12", "runner.gif_frames=6",
    "runner.dp_sizes=[[3,1,1],[8,3,2]]", "runner.policies.learned.iterations=2", "runner.policies.learned.rooms=8",
    "runner.policies.learned.steps=20", "runner.policies.learned.discount=0.8",
]


def test_the_sweep_writes_each_jobs_outputs_and_the_behaviours_per_job(tmp_path):
    result = run_cli("-m", "experiment=infomax_sweep", *TINY_BUDGET, "runner.room.miss_rate=0.1",
                     "runner.room.arrival_rate=0.01,0.05", f"hydra.sweep.dir={tmp_path}")
    assert result.returncode == 0, result
    job = tmp_path / "0"
    metrics = read_json(job / "metrics.json")
    assert set(metrics["entropy_mean"]) == {"random", "greedy", "learned"}
    assert set(metrics["tiny"]["entropy_mean"]) == {"random", "greedy", "dp", "learned"}
    assert metrics["dp_refused_belief_states"] > 1e5  # the sweep's max_beliefs
    assert {"dwell_s", "switches_per_min", "sound_latency_s"} <= set(metrics["behaviour"]["learned"])
    assert [row["feasible"] for row in metrics["dp_scaling"]] == [True, False]
    assert "refused" in (job / "dp_scaling.md").read_text()
    assert "seconds" not in str(metrics) and "dp_scaling" in read_json(job / "timings.json")
    for name in ("entropy.png", "learning.png", "belief.gif"):
        assert (job / "figures" / name).stat().st_size > 0
    summary = (tmp_path / "summary.md").read_text()
    assert "2 of 2 jobs completed" in summary and "behaviour.learned.dwell_s" in summary
    table = (tmp_path / "behaviours.md").read_text()
    assert "| 0.01 |" in table and "| 0.05 |" in table and "learned switches_per_min" in table


def test_a_bad_room_setting_in_the_runner_node_is_one_config_error():
    node = {"plugin": "infomax", "room": {"plugin": "social_room", "miss_rate": 2.0}}
    with pytest.raises(ConfigError, match=r"^runner.room.miss_rate: must be <= 1, got 2.0"):
        build("runner", node, registry=registry_for(None), seed=0)
