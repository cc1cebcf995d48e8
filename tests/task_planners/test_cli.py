"""The routing experiments end to end, through the `embodied` command as a user runs them."""

import json

import pytest
from omegaconf import OmegaConf

from framework.routing import check_plan, plan_from_dict
from plugins.runners.routing import ConvergenceRunner, RouteRunner, ScalingRunner
from plugins.task_planners.instances import load_instance
from tests.conftest import ROOT, read_json, run_cli

FIG = ROOT / "conf" / "instances" / "fig3_1.json"


def test_route_writes_a_valid_plan_with_the_default_exact_planner(tmp_path):
    result = run_cli("experiment=route", f"instance={FIG}", f"hydra.run.dir={tmp_path}")
    assert result.returncode == 0, result
    plan = plan_from_dict(read_json(tmp_path / "plan.json"))
    check_plan(load_instance(FIG), plan)
    metrics = read_json(tmp_path / "metrics.json")
    assert plan.optimal and metrics["planner"] == "hybrid"
    # the plan's headline numbers are metrics (objective=cost), every one declared by the runner
    assert set(metrics) == set(RouteRunner.metric_names)
    assert metrics["cost"] == plan.cost and metrics["optimal"] is True
    assert metrics["first_plan_s"] == plan.solutions[0].t and metrics["best_plan_s"] == plan.solutions[-1].t
    assert metrics["proof_s"] >= metrics["best_plan_s"] >= metrics["first_plan_s"] >= 0


def test_route_with_a_named_planner_and_zero_time_gives_greedy(tmp_path):
    result = run_cli(
        "experiment=route", f"instance={FIG}", "task_planner=cpsat_flow", "time_limit=0", f"hydra.run.dir={tmp_path}"
    )
    assert result.returncode == 0, result
    plan = read_json(tmp_path / "plan.json")
    assert plan["optimal"] is False and len(plan["solutions"]) == 1


def test_a_bad_instance_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**json.loads(FIG.read_text()), "cap": 0}))
    result = run_cli("experiment=route", f"instance={bad}", f"hydra.run.dir={tmp_path / 'run'}")
    assert result.returncode == 2, result
    assert "'cap' must be at least 1" in result.stderr and "Traceback" not in result.stderr


def test_route_without_an_instance_says_how_to_give_one(tmp_path):
    result = run_cli("experiment=route", f"hydra.run.dir={tmp_path}")
    assert result.returncode == 2 and "instance=" in result.stderr, result


@pytest.mark.campaign  # a long end-to-end run: make test-campaign (make test stays under 10 minutes)
@pytest.mark.slow
def test_sweep_over_instances_and_scaling_report(tmp_path):
    other = ROOT / "conf" / "instances" / "w7_c3.json"
    result = run_cli(
        "-m",
        "experiment=route",
        f"instance={FIG},{other}",
        "task_planner=greedy",
        f"hydra.sweep.dir={tmp_path / 'route'}",
    )
    assert result.returncode == 0, result
    assert (tmp_path / "route" / "0" / "plan.json").exists() and (tmp_path / "route" / "1" / "plan.json").exists()

    result = run_cli(
        "-m",
        "experiment=routing_scaling",
        "runner.n_wastes=2,3",
        "runner.n_collectors=1",
        "runner.instances=2",
        "runner.time_limit=5",
        f"hydra.sweep.dir={tmp_path / 'scaling'}",
    )
    assert result.returncode == 0, result
    table = (tmp_path / "scaling" / "table.md").read_text()
    assert "cpsat_flow" in table and "cpsat_automaton" in table and "Difference" in table
    assert "searched as the thesis states" in table and "the thesis' trend" in table
    for job in (tmp_path / "scaling").glob("[0-9]*"):
        metrics, timings = read_json(job / "metrics.json"), read_json(job / "timings.json")
        assert set(metrics) == set(ScalingRunner.metric_names)
        assert OmegaConf.load(job / ".hydra" / "config.yaml").task_planner.search == "thesis"  # 3.2.1, 3.2.2
        proofs = [r["proof_s"] if r["optimal"] else 5 for r in timings["instances"]]
        assert metrics["mean_proof_s"] == pytest.approx(sum(proofs) / 2)
    for name in ("runtime_cpsat_flow.png", "runtime_cpsat_automaton.png", "runtime_difference.png"):
        assert (tmp_path / "scaling" / name).exists()


@pytest.mark.campaign  # 30 s of three sweeps: make test stays under 10 minutes; CI runs it in make test-campaign
def test_convergence_lns_and_large_sweeps_write_their_figures(tmp_path):
    small = ["runner.n_wastes=8", "runner.n_collectors=2", "runner.cap=3", "runner.time_limit=1"]
    result = run_cli(
        "-m",
        "experiment=routing_convergence",
        "task_planner=greedy,cpsat_flow",
        *small,
        f"hydra.sweep.dir={tmp_path / 'conv'}",
    )
    assert result.returncode == 0, result
    assert (tmp_path / "conv" / "table.md").exists(), result
    assert "cpsat_flow" in (tmp_path / "conv" / "table.md").read_text()
    assert (tmp_path / "conv" / "convergence.png").exists()
    for job in (tmp_path / "conv").glob("[0-9]*"):
        metrics, plan = read_json(job / "metrics.json"), read_json(job / "plan.json")
        assert set(metrics) == set(ConvergenceRunner.metric_names) and metrics["cost"] == plan["cost"]

    lns = ["task_planner=cpsat_flow,lns", "runner.instance_seed=0,1"]
    result = run_cli("-m", "experiment=routing_lns", *lns, *small, f"hydra.sweep.dir={tmp_path / 'lns'}")
    assert result.returncode == 0, result
    assert (tmp_path / "lns" / "table.md").exists(), result
    assert "lns(cpsat_flow)" in (tmp_path / "lns" / "table.md").read_text()
    assert (tmp_path / "lns" / "lns_gap.png").exists()

    result = run_cli(
        "-m",
        "experiment=routing_large",
        "task_planner=greedy,hybrid",
        "runner.instance_seed=0",
        *small,
        f"hydra.sweep.dir={tmp_path / 'large'}",
    )
    assert result.returncode == 0, result
    assert (tmp_path / "large" / "table.md").exists(), result
    assert "hybrid" in (tmp_path / "large" / "table.md").read_text()
