"""The infomax_sweep experiment through the `embodied` command on a tiny budget: each job writes the
infomax_head outputs, the sweep its behaviour table (one CLI call: starting one costs seconds)."""

import pytest

from framework.build import build, resolve
from framework.config import registry_for
from framework.errors import ConfigError
from tests.conftest import read_json, run_cli

TINY_BUDGET = [
    "runner.rooms=6",
    "runner.steps=30",
    "runner.tiny_rooms=3",
    "runner.tiny_steps=12",
    "runner.gif_frames=6",
    "runner.dp_sizes=[[3,1,1],[8,3,2]]",
    "runner.policies.learned.iterations=2",
    "runner.policies.learned.rooms=8",
    "runner.policies.learned.steps=20",
    "runner.policies.learned.discount=0.8",
]


def test_the_sweep_writes_each_jobs_outputs_and_the_behaviours_per_job(tmp_path):
    result = run_cli(
        "-m",
        "experiment=infomax_sweep",
        *TINY_BUDGET,
        "runner.room.miss_rate=0.1",
        "runner.room.arrival_rate=0.01,0.05",
        f"hydra.sweep.dir={tmp_path}",
    )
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


@pytest.mark.parametrize(
    "node, message",
    [
        ({"plugin": "infomax", "tiny_steps": 0}, "runner.tiny_steps: must be >= 1, got 0 (runner 'infomax')"),
        ({"plugin": "infomax", "gif_frames": -1}, "runner.gif_frames: must be >= 0, got -1 (runner 'infomax')"),
        (
            {"plugin": "infomax", "policies": {"dp": None}},
            "runner.policies: empty; name at least one, e.g. {learned: {plugin: nac}} (runner 'infomax')",
        ),
        (
            {"plugin": "infomax", "dp_sizes": [[3, 1]]},
            "runner.dp_sizes[0]: each entry is [locations, fov, expressions], got [3, 1] (runner 'infomax')",
        ),
        (
            {"plugin": "infomax", "dp_sizes": [[3, 1, 1], [3, 4, 1]]},
            "runner.dp_sizes[1]=[3, 4, 1]: fov: at most locations (3), got 4 (runner 'infomax')",
        ),
        (
            {"plugin": "infomax", "policies": {"dp": {"plugin": "dp", "discount": 1.5}}},
            "runner.policies.dp.discount: must be <= 1, got 1.5 (head_policy 'dp')",
        ),
        (
            {"plugin": "infomax", "policies": {"learned": {"plugin": "nac", "discount": 1.0}}},
            "runner.policies.learned.discount: must be < 1, got 1.0 (head_policy 'nac')",
        ),
        (
            {"plugin": "infomax", "policies": {"learned": {"plugin": "nac", "steps": 10}}},
            "runner.policies.learned.steps: 10 must exceed 29, the steps whose return a discount of 0.9 leaves incomplete "
            "(raise steps or lower discount) (head_policy 'nac')",
        ),
    ],
)
def test_an_out_of_range_runner_or_policy_value_is_refused_with_the_config(node, message):
    """``resolve`` is what ``--cfg job`` runs: nothing is fitted, no folder exists."""
    with pytest.raises(ConfigError) as raised:
        resolve("runner", node, registry_for(None), "runner")
    assert str(raised.value) == message


def test_cfg_job_refuses_an_out_of_range_policy_value_in_one_line(tmp_path):
    result = run_cli(
        "--cfg",
        "job",
        "experiment=infomax_head",
        "runner.policies.learned.step_kl=0",
        f"hydra.run.dir={tmp_path / 'run'}",
    )
    assert result.returncode == 2 and result.stderr.strip() == (
        "error: runner.policies.learned.step_kl: must be > 0, got 0.0 (head_policy 'nac')"
    ), result
    assert not (tmp_path / "run").exists()
