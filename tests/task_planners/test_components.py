"""How the planners and routing runners are built: seeds from the run, nested inner planner, one source
for defaults, planners that say what they are, reports that use it."""

import dataclasses
import inspect
import json
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from framework.build import build, resolve
from framework.errors import ConfigError
from framework.interfaces import TaskPlanner
from framework.registry import default_registry
from plugins.task_planners.instances import generate_instance
from tests.conftest import ROOT, run_cli

ROUTING_RUNNERS = ["route", "routing_scaling", "routing_convergence", "routing_lns", "routing_large"]
FAMILIES = {"heuristic", "dp", "cp", "lns", "hybrid"}


def task_planners():
    return default_registry().components("task_planner")


# ------------------------------------------------------------------------------------------- seeds
def lns_cuts(seed, **params):
    lns = build(
        "task_planner",
        {"plugin": "lns", "inner": {"plugin": "cpsat_circuit"}, "max_moves": 3, "slice_s": 20, **params},
        seed=seed,
    )
    lns.solve(generate_instance(15, 3, 5, seed=0), 60)
    return lns.cuts


def test_the_run_seed_drives_the_lns():
    # It used to read only task_planner.seed: seeds 0, 1 and 99 gave byte-identical runs.
    runs = {seed: lns_cuts(seed) for seed in (0, 1, 99)}
    assert len({tuple(c) for c in runs.values()}) == 3, runs
    assert lns_cuts(1) == runs[1]  # and the same seed, the same run


def test_planners_draw_from_the_generator_of_their_config_path():
    from framework.seeding import component_rng

    lns = build("task_planner", {"plugin": "lns"}, seed=7, where="task_planner")
    assert (
        lns.inner.seed
        == build("task_planner", {"plugin": "cpsat_flow"}, rng=component_rng(7, "task_planner.inner")).seed
    )
    assert lns.inner.seed != build("task_planner", {"plugin": "cpsat_flow"}, seed=7, where="task_planner").seed
    seeds = {build("task_planner", {"plugin": name}, seed=s).seed for name in ("cpsat_flow", "hybrid") for s in (0, 1)}
    assert len(seeds) == 4


@pytest.mark.parametrize("name", ["cpsat_flow", "cpsat_circuit", "cpsat_automaton", "hybrid", "lns"])
def test_no_planner_has_a_seed_parameter_of_its_own(name):
    with pytest.raises(ConfigError, match="unknown parameter 'seed'"):
        build("task_planner", {"plugin": name, "seed": 3}, seed=0)


def test_the_lns_inner_planner_is_a_nested_component():
    lns = build(
        "task_planner", {"plugin": "lns", "inner": {"plugin": "cpsat_automaton", "search": "portfolio"}}, seed=0
    )
    assert type(lns.inner).__name__ == "AutomatonPlanner" and not lns.inner.thesis_search
    assert lns.label == "lns(cpsat_automaton[portfolio])"
    with pytest.raises(ConfigError, match=r"task_planner.inner.*serch"):
        build(
            "task_planner",
            {"plugin": "lns", "inner": {"plugin": "cpsat_automaton", "serch": "thesis"}},
            seed=0,
            where="task_planner",
        )
    assert "component" in dataclasses.fields(default_registry().get("task_planner", "lns").schema)[0].metadata


# -------------------------------------------------------------------------------- self-description
@pytest.mark.parametrize("component", task_planners(), ids=lambda c: c.name)
def test_every_planner_says_what_it_is(component):
    planner = build("task_planner", {"plugin": component.name}, seed=0)
    info = planner.describe()
    json.dumps(info)
    assert isinstance(planner, TaskPlanner) and info["family"] in FAMILIES
    assert info["label"] == (f"lns({planner.inner.label})" if component.name == "lns" else component.name)
    assert info["exact"] == (component.name not in ("greedy", "lns"))
    if info["family"] == "cp":
        assert info["formulation"] in ("flow", "automaton", "circuit") and info["backend"] in ("cp-sat", "gecode")


def test_reports_tell_planners_apart_by_what_they_say(tmp_path):
    # Labels that contain neither "lns" nor "flow": the reports must still find the LNS, the flow model
    # and the automaton model (they used to match substrings of the names).
    from framework.sweep import SweepReport
    from plugins.runners import routing_report

    def job(number, metrics, timing):
        folder = tmp_path / "jobs" / str(number)
        folder.mkdir(parents=True)
        (folder / "timings.json").write_text(json.dumps(timing))
        return {"job": number, "status": "COMPLETED", "metrics": metrics, "dir": str(folder)}

    cp = {"planner": "alpha", "planner_family": "cp", "planner_formulation": "circuit", "planner_backend": "cp-sat"}
    lns = {"planner": "beta", "planner_family": "lns", "planner_formulation": "circuit", "planner_backend": "cp-sat"}
    rows = []
    for i, (meta, cost) in enumerate([(cp, 10.0), (lns, 9.0), (cp, 12.0), (lns, 11.0)]):
        sol = [{"t": 0.001, "cost": cost + 1}, {"t": 0.5, "cost": cost}]
        rows.append(job(i, {**meta, "instance": f"i{i // 2}"}, {"seconds": 1.0, "solutions": sol}))
    sweep = SweepReport(tmp_path, rows, OmegaConf.create({}))
    routing_report.lns_gap(sweep)
    assert "| alpha | beta | 2 | 1 |" in (tmp_path / "table.md").read_text()
    for row in rows:  # every job ended within a second: one row, at the sweep's horizon
        path = Path(row["dir"]) / "timings.json"
        path.write_text(json.dumps({**json.loads(path.read_text()), "seconds": 0.6}))
    routing_report.lns_gap(SweepReport(tmp_path, rows, OmegaConf.create({})))
    assert "| alpha | beta | 2 | 0.6 |" in (tmp_path / "table.md").read_text()

    flow = {"planner": "one", "planner_formulation": "flow", "planner_backend": "cp-sat"}
    automaton = {"planner": "two", "planner_formulation": "automaton", "planner_backend": "cp-sat"}
    rows = [
        job(
            10 + i,
            {**meta, "n_wastes": 3, "n_collectors": n, "time_limit": 5, "mean_proof_s": s, "timeouts": 0},
            {},
        )
        for i, (meta, n, s) in enumerate([(flow, 1, 0.5), (automaton, 1, 0.2), (flow, 4, 0.1), (automaton, 4, 0.4)])
    ]
    routing_report.scaling(SweepReport(tmp_path, rows, OmegaConf.create({})))
    table = (tmp_path / "table.md").read_text()
    assert "## Difference one - two" in table and "| 1 | +0.3 |" in table and "| 4 | -0.3 |" in table
    assert "flow faster with many) appears on cp-sat: +0.3 s with 1 collector(s), -0.3 s with 4" in table
    assert (tmp_path / "runtime_difference.png").exists()


# ------------------------------------------------------------------------------- one source of defaults
def _components():
    registry = default_registry()
    return task_planners() + [registry.get("runner", name) for name in ROUTING_RUNNERS]


@pytest.mark.parametrize("component", _components(), ids=lambda c: f"{c.kind}:{c.name}")
def test_defaults_live_in_the_schema_only(component):
    fields = {f.name for f in dataclasses.fields(component.schema)}
    params = inspect.signature(component.cls).parameters
    with_defaults = [n for n, p in params.items() if n in fields and p.default is not inspect.Parameter.empty]
    assert not with_defaults, f"{component.cls.__name__} repeats schema defaults for {with_defaults}"
    if next(iter(params), None) != "config":  # a constructor taking ``config`` gets the validated schema instance
        assert fields <= set(params), f"schema fields the constructor does not take: {fields - set(params)}"


@pytest.mark.parametrize(
    "kind, node, message",
    [
        (
            "task_planner",
            {"plugin": "dp", "max_states": -1},
            "task_planner.max_states: must be >= 0, got -1.0 (task_planner 'dp')",
        ),
        (
            "task_planner",
            {"plugin": "hybrid", "ls_share": 1.5},
            "task_planner.ls_share: must be <= 1, got 1.5 (task_planner 'hybrid')",
        ),
        (
            "task_planner",
            {"plugin": "hybrid", "proof_max_states": 1e11},
            "task_planner.proof_max_states: must be <= 10000000000.0, got 100000000000.0 (task_planner 'hybrid')",
        ),
        (
            "task_planner",
            {"plugin": "cpsat_flow", "num_workers": 0},
            "task_planner.num_workers: must be >= 1, got 0 (task_planner 'cpsat_flow')",
        ),
        (
            "task_planner",
            {"plugin": "cpsat_circuit", "resolution": 0.5},
            "task_planner.resolution: must be >= 1, got 0.5 (task_planner 'cpsat_circuit')",
        ),
        (
            "task_planner",
            {"plugin": "lns", "cooling": 0},
            "task_planner.cooling: must be > 0, got 0.0 (task_planner 'lns')",
        ),
        (
            "task_planner",
            {"plugin": "lns", "max_moves": -1},
            "task_planner.max_moves: must be >= 0, got -1 (task_planner 'lns')",
        ),
        (
            "task_planner",
            {"plugin": "lns", "inner": {"plugin": "cpsat_automaton", "num_workers": 300}},
            "task_planner.inner.num_workers: must be <= 256, got 300 (task_planner 'cpsat_automaton')",
        ),
        (
            "runner",
            {"plugin": "route"},
            "runner.instance: none given; give an instance file, e.g. "
            "`embodied experiment=route instance=conf/instances/w7_c3.json` (runner 'route')",
        ),
        (
            "runner",
            {"plugin": "route", "instance": "x.json", "time_limit": 2e6},
            "runner.time_limit: must be <= 1000000.0, got 2000000.0 (runner 'route')",
        ),
        (
            "runner",
            {"plugin": "routing_scaling", "instances": 0},
            "runner.instances: must be >= 1, got 0 (runner 'routing_scaling')",
        ),
        ("runner", {"plugin": "routing_lns", "cap": 0}, "runner.cap: must be >= 1, got 0 (runner 'routing_lns')"),
        (
            "runner",
            {"plugin": "routing_large", "n_wastes": 2001},
            "runner.n_wastes: must be <= 2000, got 2001 (runner 'routing_large')",
        ),
    ],
)
def test_an_out_of_range_value_is_refused_with_the_config_in_one_line_naming_the_key(kind, node, message):
    """``resolve`` is what ``--cfg job`` runs: nothing is built, no folder exists."""
    with pytest.raises(ConfigError) as raised:
        resolve(kind, node, where=kind)
    assert str(raised.value) == message


def test_cfg_job_refuses_an_out_of_range_planner_value_in_one_line(tmp_path):
    result = run_cli(
        "--cfg",
        "job",
        "experiment=routing_lns",
        "task_planner=lns",
        "task_planner.slice_s=0",
        f"hydra.run.dir={tmp_path / 'run'}",
    )
    assert result.returncode == 2 and result.stderr.strip() == (
        "error: task_planner.slice_s: must be > 0, got 0.0 (task_planner 'lns')"
    ), result
    assert not (tmp_path / "run").exists()


GROUP_FILES = sorted((ROOT / "conf" / "task_planner").glob("*.yaml")) + sorted(
    p for p in (ROOT / "conf" / "runner").glob("*.yaml") if p.stem == "route" or p.stem.startswith("routing_")
)


@pytest.mark.parametrize("path", GROUP_FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_group_options_state_only_what_differs_from_the_schema(path: Path):
    node = OmegaConf.to_container(OmegaConf.load(path))
    kind = path.parent.name
    component = default_registry().get(kind, node["plugin"])
    assert node.pop("defaults") == [f"base_{component.name}", "_self_"]
    node.pop("plugin")
    defaults = {name: default for name, _, default in component.parameters()}
    for key, value in node.items():
        assert key in defaults, f"{path.name}: {key} is not a parameter of {component.name}"
        assert value != defaults[key], f"{path.name}: {key}: {value!r} repeats the schema default"


def test_a_planner_seed_on_the_command_line_is_one_line_and_exit_2(tmp_path):
    result = run_cli(
        "experiment=route",
        f"instance={ROOT / 'conf' / 'instances' / 'fig3_1.json'}",
        "task_planner=lns",
        "+task_planner.seed=3",
        f"hydra.run.dir={tmp_path}",
    )
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == 2 and len(lines) == 1 and "seed" in lines[0], result
