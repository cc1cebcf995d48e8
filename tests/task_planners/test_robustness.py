"""Bad numbers, bad files and time limits: refused in one line, or kept, never a traceback or an overrun."""

import json
import math
import random
import time

import numpy as np
import pytest

from framework.build import build
from framework.errors import ComponentError, UserError
from framework.routing import RoutingInstance, check_route, plan_notes, route_cost
from plugins.task_planners.common import greedy_route
from plugins.task_planners.instances import (
    MAX_FILE_BYTES,
    generate_instance,
    instance_from_dict,
    instance_to_dict,
    load_instance,
)
from tests.conftest import ROOT, run_cli
from tests.task_planners.conftest import needs_minizinc

INSTANCES = ROOT / "conf" / "instances"
W100 = INSTANCES / "w100_c5_cap10.json"
GOOD = {
    "name": "t",
    "arena": [10, 10],
    "start": [0, 0],
    "wastes": [[1, 0], [2, 0], [3, 0]],
    "collectors": [[4, 0]],
    "cap": 2,
}
PLANNERS = [
    "greedy",
    "dp",
    "cpsat_flow",
    "cpsat_automaton",
    "cpsat_circuit",
    "hybrid",
    "lns",
    "minizinc_flow",
    "minizinc_automaton",
]


def planner(name, **params):
    return build("task_planner", {"plugin": name, **params}, seed=0)


def one_line_error(error: UserError, source: str) -> None:
    message = str(error)
    assert "\n" not in message and source in message and len(message) < 400, message


# ---------------------------------------------------------------------------------------- numbers
@pytest.mark.parametrize(
    "change, message",
    [
        ({"wastes": [[1e308, 1e308]]}, "outside the sane range"),
        ({"wastes": [[1, 0], [2e6, 0]]}, "outside the sane range"),
        ({"start": [10**400, 0]}, "non-finite"),
        ({"start": ["1", 0]}, "must be a number, got str"),
        ({"start": "12"}, "pair of numbers"),
        ({"start": [True, 0]}, "must be a number, got bool"),
        ({"wastes": [[1, False]]}, "must be a number, got bool"),
        ({"collectors": [[4, 0, 0]]}, "pair of numbers"),
        ({"collectors": {"x": 4, "y": 0}}, "list of [x, y] points"),
        ({"cap": True}, "'cap' must be an integer"),
        ({"cap": "2"}, "'cap' must be an integer"),
        ({"cap": 10**12}, "at most"),
        ({"distances": [[0, 1e300, 1, 1, 1]] * 5}, "above the sane bound"),
        ({"distances": [[0, "1", 1, 1, 1]] * 5}, "must be a number, got str"),
        ({"distances": [[0, True, 1, 1, 1]] * 5}, "must be a number, got bool"),
        ({"distances": [[0, 1, 1, 1]] * 5}, "has shape 5x4"),
        ({"distances": [[0, 1, 1, 1, 1]] * 4 + [5]}, "expected 5x5"),
        ({"name": ["not", "a", "name"]}, "'name' must be a printable string"),
        ({"wastes": [[0, 0]] * 1_000_000}, "more than the"),
    ],
)
def test_absurd_numbers_are_refused_in_one_line(change, message):
    with pytest.raises(UserError) as info:
        instance_from_dict({**GOOD, **change}, source="bad.json")
    assert message in str(info.value)
    one_line_error(info.value, "bad.json")


def test_a_million_wastes_are_refused_before_anything_is_allocated(monkeypatch):
    import plugins.task_planners.instances as routing

    def no_allocation(*args, **kwargs):
        raise AssertionError("the points were converted before their count was checked")

    monkeypatch.setattr(routing, "_point", no_allocation)
    started = time.perf_counter()
    with pytest.raises(UserError, match="1000000 wastes, more than the"):
        instance_from_dict({**GOOD, "wastes": [[0, 0]] * 1_000_000}, source="big.json")
    assert time.perf_counter() - started < 1.0  # far under the seconds a matrix of 1e12 entries would take


def test_largest_coordinates_accepted_give_finite_plans_from_every_planner():
    # Every accepted number keeps every route length finite: corners of the sane range, far apart.
    d = {
        "start": [-1e6, -1e6],
        "wastes": [[1e6, 1e6], [-1e6, 1e6], [1e6, -1e6], [0.5, -0.5]],
        "collectors": [[1e6, 0], [-1e6, 0]],
        "cap": 2,
    }
    inst = instance_from_dict(d)
    for name in PLANNERS[:6] + ["lns"]:
        plan = planner(name).solve(inst, 2)
        assert math.isfinite(plan.cost) and len(set(plan.route)) >= inst.n_wastes


@pytest.mark.parametrize("name", PLANNERS)
def test_a_huge_cap_is_the_same_as_a_cap_of_k(name):
    # No model, table or DP is sized by the cap itself (a load above K never occurs).
    if name.startswith("minizinc") and not __import__("shutil").which("minizinc"):
        pytest.skip("MiniZinc is not installed")
    spec = instance_to_dict(generate_instance(6, 2, 6, seed=2))
    huge, k = instance_from_dict({**spec, "cap": 10**6}), instance_from_dict(spec)
    params = {"path_length": 100, "diversify": False} if name == "lns" else {}  # exact, so it stops early
    plan = planner(name, **params).solve(huge, 10)
    assert math.isclose(plan.cost, planner(name, **params).solve(k, 10).cost, rel_tol=1e-4)


def test_tiny_distances_do_not_overflow_the_integer_scaling():
    inst = instance_from_dict({"start": [0, 0], "wastes": [[5e-324, 0], [0, 5e-324]], "collectors": [[0, 0]], "cap": 1})
    for name in ("cpsat_flow", "cpsat_circuit", "cpsat_automaton"):
        plan = planner(name).solve(inst, 5)
        assert plan.cost < 1e-300


def test_oversized_and_unreadable_files_are_one_line(tmp_path):
    big = tmp_path / "big.json"
    with big.open("w") as f:  # a sparse file: the size is refused before a byte is read
        f.seek(MAX_FILE_BYTES + 1)
        f.write("]")
    with pytest.raises(UserError, match="MB, more than the 20 MB") as info:
        load_instance(big)
    one_line_error(info.value, "big.json")
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(UserError, match="nested too deeply") as info:
        load_instance(deep)
    one_line_error(info.value, "deep.json")
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe{\x00")
    with pytest.raises(UserError, match="not UTF-8") as info:
        load_instance(binary)
    with pytest.raises(UserError, match="is not a file"):
        load_instance(tmp_path)


# ------------------------------------------------------------------------------------------- fuzz
def _mutations(rng: random.Random, base: dict) -> list[tuple[str, object]]:
    """(label, instance document or raw text): truncations, wrong types, extreme numbers, huge counts."""
    text = json.dumps(base)
    odd = [
        None,
        True,
        False,
        "x",
        "1e3",
        "",
        [],
        {},
        [1],
        [1, 2, 3],
        float("nan"),
        float("inf"),
        -float("inf"),
        1e308,
        -1e308,
        10**30,
        5e-324,
        -1,
        0,
        2.5,
        [[1, 2]],
        "NaN",
        [True, 1],
    ]
    cases: list[tuple[str, object]] = []
    for i in range(12):
        cases.append((f"truncated{i}", text[: rng.randrange(1, len(text))]))
    for key in ("start", "wastes", "collectors", "cap", "arena", "name", "distances"):
        for _ in range(4):
            cases.append((f"{key}=odd", {**base, key: rng.choice(odd)}))
    for _ in range(10):  # one coordinate of one point replaced
        doc = json.loads(text)
        group = rng.choice(["wastes", "collectors"])
        doc[group][rng.randrange(len(doc[group]))][rng.randrange(2)] = rng.choice(odd)
        cases.append((f"{group}[.]=odd", doc))
    for count in (200_000, 3000):
        cases.append((f"{count} wastes", {**base, "wastes": [[1.0, 1.0]] * count}))
    cases.append(("missing cap", {k: v for k, v in base.items() if k != "cap"}))
    cases.append(("not an object", [base]))
    cases.append(("NaN literal", text.replace(json.dumps(base["start"][0]), "NaN", 1)))
    cases.append(("Infinity literal", text.replace(json.dumps(base["start"][0]), "Infinity", 1)))
    cases.append(("huge integer literal", text.replace(json.dumps(base["start"][0]), "9" * 5000, 1)))
    cases.append(("valid", base))
    edge = json.loads(text)  # extreme but sane: accepted, and every plan stays finite
    edge["wastes"][0], edge["wastes"][1], edge["start"] = [1e6, -1e6], [5e-324, 0], [-1e6, 1e6]
    cases += [("edge coordinates", edge), ("cap 1e6", {**base, "cap": 10**6}), ("cap 2.0", {**base, "cap": 2.0})]
    return cases


def test_fuzzed_instance_files_are_valid_instances_or_one_line_user_errors(tmp_path):
    rng = random.Random(20240601)
    base = instance_to_dict(generate_instance(6, 2, 2, seed=1))
    cases = _mutations(rng, base)
    assert len(cases) >= 50
    outcomes = {"valid": 0, "refused": 0}
    for number, (label, doc) in enumerate(cases):
        path = tmp_path / f"case{number}.json"
        path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
        try:
            inst = load_instance(path)
        except UserError as error:
            one_line_error(error, path.name)
            outcomes["refused"] += 1
            continue
        # Accepted: every number is usable, and the plans cannot overflow or repeat a waste.
        assert isinstance(inst, RoutingInstance) and np.isfinite(inst.distance).all(), label
        assert (inst.distance >= 0).all() and inst.distance.max() < 1e10, label
        route = [inst.vertex_name(v) for v in greedy_route(inst)]
        check_route(inst, route)
        assert math.isfinite(route_cost(inst, route)), label
        outcomes["valid"] += 1
    assert outcomes["valid"] >= 5 and outcomes["refused"] >= 40, outcomes


def _strict_json(path):
    def refuse(constant):
        raise ValueError(f"{path.name} holds {constant}, which is not JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.mark.parametrize(
    "doc, code",
    [
        ({"start": [0, 0], "wastes": [[1e308, 1e308], [1, 1]], "collectors": [[0, 1]], "cap": 2}, 2),
        ({"start": [0, 0], "wastes": [[1, "2"]], "collectors": [[0, 1]], "cap": 2}, 2),
        ({"start": [0, 0], "wastes": [[1e6, 1e6], [-1e6, 3], [2, 2]], "collectors": [[0, 1]], "cap": 2}, 0),
    ],
    ids=["1e308", "string", "extreme-but-sane"],
)
def test_cli_on_bad_and_extreme_files_exits_0_with_strict_json_or_2_with_one_line(tmp_path, doc, code):
    here = tmp_path / "cwd"
    here.mkdir()
    instance = tmp_path / "instance.json"
    instance.write_text(json.dumps(doc))
    run = tmp_path / "run"
    result = run_cli(
        "experiment=route",
        f"instance={instance}",
        "time_limit=1",
        "task_planner=cpsat_flow",
        f"hydra.run.dir={run}",
        cwd=here,
        env={"PYTHONPATH": str(ROOT)},
    )
    assert result.returncode == code, result
    if code == 2:
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and "instance.json" in lines[0] and "Traceback" not in result.stderr, result
    else:
        for name in ("plan.json", "metrics.json", "timings.json", "status.json"):
            _strict_json(run / name)
        assert _strict_json(run / "status.json")["status"] == "COMPLETED"
    assert list(here.iterdir()) == [], "files written outside the run folder"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["cwd", "instance.json"] + (["run"] if run.exists() else [])
    )


# ------------------------------------------------------------------------------------- time limits
@pytest.mark.parametrize("bad", [1e300, float("inf"), float("nan"), -1, True, "5", None, 10**400])
@pytest.mark.parametrize("name", PLANNERS)
def test_time_limits_must_be_finite_non_negative_and_sane(name, bad):
    if name.startswith("minizinc"):  # checked before MiniZinc is looked for, so no skip is needed
        pass
    inst = generate_instance(3, 1, 2, seed=0)
    with pytest.raises(UserError, match="time_limit") as info:
        planner(name).solve(inst, bad)
    assert "\n" not in str(info.value)


@needs_minizinc
def test_cli_refuses_an_absurd_time_limit_in_one_line(tmp_path):
    result = run_cli(
        "experiment=route",
        f"instance={INSTANCES / 'w7_c3.json'}",
        "task_planner=minizinc_flow",
        "time_limit=1e300",
        f"hydra.run.dir={tmp_path}",
    )
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == 2 and len(lines) == 1 and "time_limit" in lines[0], result


def timed(name, inst, limit, **params):
    p = planner(name, **params)
    # compiled kernels and imports warm; the hybrid's above its ls_only_above (30 wastes), so that its
    # local search is compiled too (with an empty numba cache that takes seconds, which no limit holds)
    p.solve(generate_instance(35 if name == "hybrid" else 5, 2, 5 if name == "hybrid" else 2, seed=0), 0.3)
    started = time.perf_counter()
    plan = p.solve(inst, limit)
    return plan, time.perf_counter() - started


TOLERANCE = 0.35  # seconds: one slice of a compiled kernel, one uninterruptible CP-SAT call


@pytest.mark.parametrize("name", ["cpsat_flow", "lns"])
def test_a_model_that_cannot_be_built_in_time_keeps_the_limit_and_says_so(name):
    # The flow model of 100 wastes is about 500 000 constraints (eq. 3.9): seconds to build. It used
    # to be built whatever the limit (2-11 s for time_limit=1, before the solver even started).
    inst = load_instance(W100)
    plan, seconds = timed(name, inst, 0.3)
    assert seconds < 0.3 + TOLERANCE, seconds
    assert plan.route == [inst.vertex_name(v) for v in greedy_route(inst)] and not plan.optimal
    assert any("not be built" in note for note in plan_notes(plan)), plan_notes(plan)


@pytest.mark.parametrize(
    "name, params",
    [
        ("cpsat_flow", {}),
        ("lns", {}),
        ("cpsat_circuit", {}),
        ("cpsat_automaton", {}),
        ("hybrid", {}),
        ("lns", {"inner": {"plugin": "cpsat_circuit"}}),
    ],
    ids=str,
)
def test_every_planner_keeps_a_one_second_limit_on_100_wastes(name, params):
    plan, seconds = timed(name, load_instance(W100), 1.0, **params)
    assert seconds < 1.0 + TOLERANCE, seconds
    check_route(load_instance(W100), plan.route)


def test_the_dp_keeps_its_limit_and_says_when_it_did_not_finish():
    inst = generate_instance(18, 3, 3, seed=0)  # 1.4e7 states: about a second of DP
    plan, seconds = timed("dp", inst, 0.1)
    assert seconds < 0.1 + TOLERANCE and not plan.optimal
    assert any("did not finish" in note for note in plan_notes(plan))


@needs_minizinc
@pytest.mark.parametrize("name", ["minizinc_flow", "minizinc_automaton"])
def test_minizinc_keeps_its_limit(name):
    plan, seconds = timed(name, load_instance(INSTANCES / "w40_c3_cap7.json"), 1.0)
    assert seconds < 1.0 + TOLERANCE, seconds


def test_a_past_deadline_stops_the_model_build_at_once():
    from plugins.task_planners.cpsat_base import ModelTimeout

    inst = generate_instance(30, 3, 5, seed=0)
    for name in ("cpsat_flow", "cpsat_circuit", "cpsat_automaton"):
        with pytest.raises(ModelTimeout):
            planner(name).build(inst, None, deadline=time.perf_counter() - 1)


def test_cp_sat_statuses_other_than_a_result_are_errors(monkeypatch):
    from plugins.task_planners import cpsat_circuit

    inst = generate_instance(4, 2, 2, seed=0)
    p = planner("cpsat_circuit")
    original = cpsat_circuit.CircuitPlanner.build

    def invalid(self, instance, move=None, deadline=float("inf")):
        built = original(self, instance, move, deadline)
        x = built.model.NewIntVar(0, 10, "x")
        built.model.Add(x * 2**62 + x * 2**62 >= 1)  # an integer overflow: CP-SAT answers MODEL_INVALID
        return built

    monkeypatch.setattr(cpsat_circuit.CircuitPlanner, "build", invalid)
    with pytest.raises(ComponentError, match="MODEL_INVALID"):
        p.solve(inst, 5)
