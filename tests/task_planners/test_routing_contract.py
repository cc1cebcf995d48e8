"""framework.routing: instances (generator, files, bad input) and the plan checks."""

import json
import math

import numpy as np
import pytest

from framework.errors import UserError
from framework.interfaces import Plan, Solution
from framework.routing import PlanError, check_plan, plan_from_dict, plan_to_dict, route_cost
from plugins.task_planners.anytime import AnytimeRecorder
from plugins.task_planners.instances import generate_instance, instance_from_dict, instance_to_dict, load_instance

GOOD = {
    "name": "t",
    "arena": [10, 10],
    "start": [0, 0],
    "wastes": [[1, 0], [2, 0], [3, 0]],
    "collectors": [[4, 0]],
    "cap": 2,
}


def test_generator_is_seeded_and_follows_section_3_3():
    a, b = generate_instance(20, 5, 3, seed=4), generate_instance(20, 5, 3, seed=4)
    assert np.array_equal(a.distance, b.distance)
    assert not np.array_equal(a.distance, generate_instance(20, 5, 3, seed=5).distance)
    pts = np.array(a.wastes)
    assert ((pts >= 0) & (pts <= 10)).all()
    for x, y in a.collectors:  # on the boundary of the square
        assert min(abs(x), abs(x - 10), abs(y), abs(y - 10)) < 1e-9
    assert a.distance.shape == (26, 26) and a.distance.dtype == np.float64


def test_round_trip_through_a_file(tmp_path):
    inst = generate_instance(6, 2, 3, seed=1)
    path = tmp_path / "i.json"
    path.write_text(json.dumps(instance_to_dict(inst)))
    again = load_instance(path)
    assert np.allclose(again.distance, inst.distance) and again.cap == 3 and again.n_wastes == 6


@pytest.mark.parametrize(
    "change, message",
    [
        ({"cap": 0}, "'cap' must be at least 1"),
        ({"cap": 1.5}, "'cap' must be an integer"),
        ({"cap": float("inf")}, "'cap' must be an integer"),
        ({"cap": float("nan")}, "'cap' must be an integer"),
        ({"wastes": []}, "no wastes"),
        ({"collectors": []}, "no collectors"),
        ({"start": [float("nan"), 0]}, "non-finite coordinate"),
        ({"wastes": [[1, 0], [2]]}, "wastes[1] must be a pair of numbers"),
        ({"start": None}, "start must be a pair of numbers"),
        ({"distances": [[0, 1], [1, 0]]}, "'distances' has shape 2x2, expected 5x5"),
        ({"distances": (-np.ones((5, 5))).tolist()}, "negative entry"),
        ({"distances": np.full((5, 5), np.nan).tolist()}, "NaN or infinite"),
    ],
)
def test_bad_instances_are_user_errors_with_a_clear_message(change, message):
    with pytest.raises(UserError, match=None) as info:
        instance_from_dict({**GOOD, **change}, source="bad.json")
    assert message in str(info.value) and "bad.json" in str(info.value)


def test_missing_key_and_bad_files(tmp_path):
    with pytest.raises(UserError, match="missing key 'collectors'"):
        instance_from_dict({k: v for k, v in GOOD.items() if k != "collectors"})
    with pytest.raises(UserError, match="does not exist"):
        load_instance(tmp_path / "nope.json")
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(UserError, match="broken.json' is not valid JSON"):
        load_instance(tmp_path / "broken.json")


def _plan(inst, route):
    cost = route_cost(inst, route)
    return Plan(route, cost, False, [Solution(0.0, cost)])


@pytest.mark.parametrize(
    "route, message",
    [
        (["w0", "w1", "c0", "w2", "c0"], None),
        (["w0", "w1", "c0", "w9", "c0"], "unknown vertex 'w9'"),
        (["w0", "w1", "c0", "w1", "c0"], "visited twice"),
        (["w0", "w1", "c0"], "never collected: w2"),
        (["w0", "w1", "w2", "c0"], "capacity 2 exceeded at w2"),
        (["w0", "w1", "c0", "w2"], "not at a collector"),
        (["c0", "w0", "w1", "c0", "w2", "c0"], "starts at collector"),
        (["w0", "c0", "c0", "w1", "w2", "c0"], "two collectors in a row"),
        ([], "empty route"),
    ],
)
def test_check_plan_names_each_violation(route, message):
    inst = instance_from_dict(GOOD)
    plan = Plan(route, 0.0 if not route or message else route_cost(inst, route))
    if message is None:
        check_plan(inst, _plan(inst, route))
        return
    with pytest.raises(PlanError, match=message):
        check_plan(inst, plan)


def test_check_plan_recomputes_cost_and_checks_solutions():
    inst = instance_from_dict(GOOD)
    route = ["w0", "w1", "c0", "w2", "c0"]
    with pytest.raises(PlanError, match="states cost"):
        check_plan(inst, Plan(route, route_cost(inst, route) + 0.1))
    good = route_cost(inst, route)
    with pytest.raises(PlanError, match="not improving"):
        check_plan(inst, Plan(route, good, False, [Solution(0.0, good), Solution(1.0, good)]))
    assert math.isclose(good, 1 + 1 + 2 + 1 + 1)  # w0 w1 c0 w2 c0 on a line
    assert plan_from_dict(plan_to_dict(_plan(inst, route))).route == route


def test_recorder_keeps_improvements_only_and_rejects_bad_routes():
    inst = instance_from_dict(GOOD)
    seen = []
    rec = AnytimeRecorder(inst, seen.append)
    assert rec.offer(["w2", "c0", "w0", "w1", "c0"])
    assert not rec.offer(["w2", "c0", "w0", "w1", "c0"])
    assert rec.offer(["w0", "w1", "c0", "w2", "c0"])
    assert [p.cost for p in seen] == [s.cost for s in rec.solutions] and len(seen) == 2
    with pytest.raises(PlanError):
        rec.offer(["w0", "w1", "w2", "c0"])


def test_generator_refuses_negative_counts():
    with pytest.raises(UserError, match="cannot be negative"):
        generate_instance(-1, 2, 3, seed=0)
