"""Every planner against the DP oracle, the anytime contract, greedy's order, the LNS and MiniZinc."""

import dataclasses
import math
from datetime import timedelta

import numpy as np
import pytest

from framework.build import build
from framework.errors import UserError
from framework.routing import check_route, route_cost
from framework.testing import check_task_planner
from plugins.task_planners import minizinc_models
from plugins.task_planners.anytime import integer_distances
from plugins.task_planners.common import greedy_route, route_arcs
from plugins.task_planners.cpsat_flow import flow_edge, thesis_flow_order
from plugins.task_planners.dp import DpConfig, DpPlanner, dp_route
from plugins.task_planners.instances import generate_instance, instance_from_dict, instance_to_dict
from tests.task_planners.conftest import MEDIUM, SMALL, geodesic_instance, make, needs_minizinc

# Integer solvers round each arc to 1/scale with the longest arc = 1e5 units: a route of n <= 25 arcs
# is off by at most 25 * 0.5e-5 of the longest arc, so their optimum may differ from the DP's float64
# optimum by that much; 1e-4 relative is a safe bound for these instances.
RTOL = 1e-4

FAST_EXACT = ["cpsat_flow", "cpsat_circuit", "hybrid"]
SLOW_EXACT = ["cpsat_automaton"]
MINIZINC = ["minizinc_flow", "minizinc_automaton"]


def planner(name, seed=0, **params):
    return build("task_planner", {"plugin": name, **params}, seed=seed)


def oracle(instance):
    return route_cost(instance, dp_route(instance, max_states=1e8))


def fast(name, spec):
    """The planner as the tests of its optimality run it: on 12 wastes the flow model with CP-SAT's own
    search, which proves 12 + 3 in 2.3 s where the thesis' edge order takes 16.6 s (the thesis' search
    is proven on the smaller instances)."""
    return planner(name, search="portfolio") if name == "cpsat_flow" and spec[0] >= 12 else planner(name)


@pytest.mark.parametrize("spec", SMALL + MEDIUM[:2], ids=str)
@pytest.mark.parametrize("name", FAST_EXACT)
def test_fast_exact_planners_match_the_dp(name, spec):
    instance = make(spec)
    plan = check_task_planner(fast(name, spec), instance, time_limit=30, deterministic=True)
    assert plan.optimal
    assert math.isclose(plan.cost, oracle(instance), rel_tol=RTOL)


@pytest.mark.parametrize("name", [pytest.param("cpsat_flow", marks=pytest.mark.slow), "hybrid"])
def test_fast_exact_planners_prove_the_dp_optimum_on_12_wastes_and_5_collectors(name):
    # A CP-SAT proof takes 20-30 s here (hybrid's DP: 0.1 s): one solve, of the thesis' network-flow
    # model; cpsat_circuit proves the instances above, and the determinism of a second solve is shown there.
    instance = make(MEDIUM[2])
    plan = fast(name, MEDIUM[2]).solve(instance, 60)
    assert plan.optimal and math.isclose(plan.cost, oracle(instance), rel_tol=RTOL)


@pytest.mark.parametrize("spec", SMALL, ids=str)
@pytest.mark.parametrize("name", SLOW_EXACT)
def test_automaton_model_matches_the_dp(name, spec):
    instance = make(spec)
    plan = check_task_planner(planner(name), instance, time_limit=30)
    assert plan.optimal and math.isclose(plan.cost, oracle(instance), rel_tol=RTOL)


@pytest.mark.parametrize("name", ["cpsat_flow", "cpsat_automaton"])
def test_the_portfolio_variant_of_a_thesis_model_matches_the_dp(name):
    instance = make(SMALL[4])
    solver = planner(name, search="portfolio")
    plan = solver.solve(instance, 30)
    assert solver.label == f"{name}[portfolio]" and not solver.thesis_search
    assert plan.optimal and math.isclose(plan.cost, oracle(instance), rel_tol=RTOL)


def _edges(instance, route):
    """A route's edges as the flow model names them (it does not order a collector's visits)."""
    return sorted(flow_edge(a, b, instance.n_wastes) for a, b in route_arcs(route))


@pytest.mark.parametrize("spec", [(7, 2, 3, 24), (9, 4, 2, 19), (5, 1, 5, 3), (12, 3, 4, 0)], ids=str)
def test_cp_sat_follows_the_thesis_flow_search_to_the_greedy_plan_first(spec):
    # 3.2.1: the flow search's first descent is the greedy plan (nearest waste, else nearest collector).
    # CP-SAT told to follow only the model's strategy, with no hint, stops at its first solution; a
    # collector visited twice may be walked in another order (the flow model has no order), so the
    # edges are compared.
    from ortools.sat.python import cp_model

    from plugins.task_planners.cpsat_flow import FlowModel

    instance = make(spec)
    model = FlowModel(instance, 1e5, ())
    solver = planner("cpsat_flow").make_solver(10.0)
    assert solver.parameters.search_branching == cp_model.FIXED_SEARCH
    solver.parameters.stop_after_first_solution = True
    assert solver.Solve(model.model) == cp_model.FEASIBLE
    assert _edges(instance, model.decode(solver.Value)) == _edges(instance, greedy_route(instance))


def test_the_thesis_flow_order_names_every_edge_once_and_starts_as_greedy():
    instance = make((9, 4, 2, 19))
    k, order = instance.n_wastes, thesis_flow_order(instance)
    layout = minizinc_models.flow_layout(k, instance.n_collectors)
    assert sorted(order) == sorted(layout) and len(set(order)) == len(order)
    taken = [flow_edge(a, b, k) for a, b in route_arcs(greedy_route(instance))]
    assert [arc for arc in order if arc in taken][:2] == taken[:2]  # the start's arc, then the first waste's
    assert order[0] == min(((0, w) for w in range(1, k + 1)), key=lambda arc: instance.distance[arc])


@needs_minizinc
def test_gecode_follows_the_thesis_flow_search_to_the_greedy_plan_first():
    # The annotation of flow.mzn over its edge layout: Gecode's first solution, with no bound, is greedy.
    import asyncio

    import minizinc

    instance = make((7, 2, 3, 24))
    mzn_planner = planner("minizinc_flow")
    mzn_planner.reset()
    cost, _ = integer_distances(instance, 1e5)
    mzn = minizinc.Instance(minizinc_models.gecode(), minizinc.Model(minizinc_models.HERE / "flow.mzn"))
    for key, value in {**mzn_planner.data(instance, cost), "ub": int(cost.sum())}.items():
        mzn[key] = value

    async def first():
        async for result in mzn.solutions(intermediate_solutions=True, time_limit=timedelta(seconds=20)):
            if result.solution is not None:
                return result.solution

    route = mzn_planner.decode(instance, asyncio.run(first()))
    assert _edges(instance, route) == _edges(instance, greedy_route(instance))


@needs_minizinc
@pytest.mark.parametrize("spec", SMALL[:5], ids=str)
@pytest.mark.parametrize("name", MINIZINC)
def test_minizinc_models_match_the_dp(name, spec):
    instance = make(spec)
    plan = check_task_planner(planner(name), instance, time_limit=30)
    assert plan.optimal and math.isclose(plan.cost, oracle(instance), rel_tol=RTOL)


@pytest.mark.parametrize("name", ["dp", "cpsat_flow", "cpsat_automaton", "cpsat_circuit", "hybrid"])
def test_a_distance_matrix_is_used_instead_of_euclid(name):
    instance = geodesic_instance()
    assert instance.geodesic
    plan = planner(name).solve(instance, 30)
    assert plan.optimal and math.isclose(plan.cost, oracle(instance), rel_tol=RTOL)
    # The same points without the matrix have another optimum, so a planner (or loader) that fell
    # back to Euclidean distances could not pass the line above.
    euclidean = instance_from_dict({k: v for k, v in instance_to_dict(instance).items() if k != "distances"})
    assert not math.isclose(oracle(euclidean), oracle(instance), rel_tol=1e-3)


def test_dp_matches_brute_force_on_tiny_instances():
    import itertools

    for seed in range(4):
        inst = generate_instance(4, 2, 2, seed=seed)
        k, cols = inst.n_wastes, range(inst.n_wastes + 1, inst.n_vertices)
        best = math.inf
        for order in itertools.permutations(range(1, k + 1)):
            # after each waste but the last: go on, or reload at any collector; the last: any collector
            for gaps in itertools.product([None, *cols], repeat=k - 1):
                for last in cols:
                    route, load, ok = [], 0, True
                    for w, gap in zip(order, [*gaps, last]):
                        route.append(w)
                        load += 1
                        ok &= load <= inst.cap
                        if gap is not None:
                            route.append(gap)
                            load = 0
                    if ok:
                        best = min(best, route_cost(inst, route))
        assert math.isclose(oracle(inst), best, rel_tol=1e-12)


def test_greedy_follows_the_thesis_search_order():
    # On a line: start 0, wastes at 1, 2, 5, 6, collector at 3 and at 10; cap 2.
    inst = instance_from_dict(
        {"start": [0, 0], "wastes": [[5, 0], [1, 0], [6, 0], [2, 0]], "collectors": [[10, 0], [3, 0]], "cap": 2}
    )
    plan = check_task_planner(planner("greedy"), inst, deterministic=True)
    # nearest waste w1 (1), then w3 (2); full: nearest collector c1 (3); nearest waste w0 (5), w2 (6);
    # full: nearest collector c1 (3, nearer than 10).
    assert plan.route == ["w1", "w3", "c1", "w0", "w2", "c1"]
    assert not plan.optimal and len(plan.solutions) == 1


def reference_greedy(inst):
    """The thesis' search order (3.2.1) spelled out with plain loops, lowest index on ties."""
    d, k = inst.distance, inst.n_wastes
    collectors = range(k + 1, inst.n_vertices)
    route, here, load, left = [], 0, 0, list(range(1, k + 1))
    while left:
        if load == inst.cap:
            here = min(collectors, key=lambda c: (d[here, c], c))
            route.append(here)
            load = 0
        here = min(left, key=lambda w: (d[here, w], w))
        left.remove(here)
        route.append(here)
        load += 1
    return route + [min(collectors, key=lambda c: (d[here, c], c))]


@pytest.mark.parametrize("seed", range(4))
def test_greedy_is_the_thesis_order_on_large_instances(seed):
    # Its speed (first plan within about 1 ms for 100 + 5) is measured by bench/routing.py, not here.
    for spec in [(100, 5, 10), (60, 3, 1), (30, 2, 40)]:
        inst = generate_instance(*spec, seed=seed)
        assert greedy_route(inst) == reference_greedy(inst)


def test_greedy_never_visits_a_waste_twice_whatever_the_distances():
    # A matrix built in code (not loaded, so not validated) with equal and infinite entries: the
    # visited wastes are excluded by index, never by an inf marker that real entries could tie.
    base = generate_instance(6, 2, 2, seed=3)
    d = np.full_like(base.distance, np.inf)
    np.fill_diagonal(d, 0.0)
    inst = dataclasses.replace(base, distance=d)
    check_route(inst, [inst.vertex_name(v) for v in greedy_route(inst)])


@pytest.mark.parametrize("name", ["greedy", "dp", "cpsat_flow", "cpsat_automaton", "cpsat_circuit", "hybrid", "lns"])
def test_time_limit_zero_returns_the_greedy_plan(name):
    inst = make(SMALL[4])
    plan = planner(name).solve(inst, 0)
    assert not plan.optimal and plan.route == [inst.vertex_name(v) for v in greedy_route(inst)]
    with pytest.raises(UserError, match="non-negative"):
        planner(name).solve(inst, -1)
    with pytest.raises(UserError, match="non-negative"):
        planner(name).solve(inst, "soon")


def lns_ratio(inner, instance_seed, seed, moves=10):
    """Cost over greedy's after ``moves`` repairs, each proven within its (generous) slice: the same
    number on any machine, however loaded."""
    inst = generate_instance(20, 3, 7, seed=instance_seed)
    lns = planner("lns", seed=seed, inner={"plugin": inner}, max_moves=moves, slice_s=20)
    plan = check_task_planner(lns, inst, time_limit=120)
    assert lns.moves == moves and not plan.optimal
    return plan.cost / route_cost(inst, greedy_route(inst))


def test_lns_improves_on_greedy_on_20_wastes_over_instances_and_seeds():
    # 4 runs (2 instances x 2 run seeds) of 10 repairs: 0.93-0.99 of greedy, 0.96 on average.
    ratios = [lns_ratio("cpsat_circuit", i, seed) for i in (0, 1) for seed in (0, 1)]
    assert max(ratios) < 1 - 1e-6 and sum(ratios) / len(ratios) < 0.975, ratios


@pytest.mark.parametrize("inner", ["cpsat_flow", "cpsat_automaton"])
def test_lns_over_the_thesis_models_improves_on_greedy(inner):
    assert lns_ratio(inner, 0, 0) < 0.98  # 0.951 for both


@pytest.mark.parametrize("inner", ["cpsat_flow", "cpsat_automaton", "cpsat_circuit"])
def test_lns_whose_path_is_the_whole_route_is_the_exact_model(inner):
    # With the gap covering every arc, a repair is the full problem: it must reach the DP optimum.
    inst = make(SMALL[4])
    lns = planner("lns", inner={"plugin": inner}, path_length=100, slice_s=30, diversify=False)
    plan = lns.solve(inst, 30)
    assert plan.optimal and math.isclose(plan.cost, oracle(inst), rel_tol=RTOL)


def test_lns_needs_a_cp_sat_model():
    with pytest.raises(UserError, match="repairs with a CP-SAT model"):
        planner("lns", inner={"plugin": "greedy"})


def test_dp_refuses_instances_too_large_for_memory():
    with pytest.raises(UserError, match="states"):
        DpPlanner(DpConfig(max_states=1e5)).solve(generate_instance(14, 3, 3, seed=0), 5)


def test_hybrid_local_search_then_bounded_dp_proof_matches_the_dp():
    # max_states=0 forces the large-instance path: local search, then the DP bounded by its cost.
    for spec in MEDIUM:
        inst = make(spec)
        plan = check_task_planner(planner("hybrid", max_states=0, ls_share=0.05), inst, time_limit=20)
        assert plan.optimal and math.isclose(plan.cost, oracle(inst), rel_tol=1e-12)
    inst = make(MEDIUM[0])  # and the circuit model when the bounded DP is off
    plan = planner("hybrid", max_states=0, proof_max_states=0, ls_share=0.05).solve(inst, 30)
    assert plan.optimal and math.isclose(plan.cost, oracle(inst), rel_tol=RTOL)


def test_bounded_dp_prunes_only_what_cannot_beat_the_bound():
    inst = make(MEDIUM[1])
    best = oracle(inst)
    assert dp_route(inst, 1e8, bound=best * (1 - 1e-9)) is None
    assert math.isclose(route_cost(inst, dp_route(inst, 1e8, bound=best * (1 + 1e-9))), best, rel_tol=1e-12)


def test_split_is_exact_for_its_order():
    import numpy as np

    from plugins.task_planners.local_search import reload_tables, split_cost, split_route

    for seed in range(5):
        inst = generate_instance(9, 3, 3, seed=seed)
        tables = reload_tables(inst)
        order = np.random.default_rng(seed).permutation(9)
        route = split_route(order, tables, 3)
        start, direct, via, _, end, _ = tables
        cost = split_cost(order, start, direct, via, end, 3, np.empty(4), np.empty(4))
        assert math.isclose(route_cost(inst, route), cost, rel_tol=1e-12)
        assert [v - 1 for v in route if v <= 9] == list(order)


@pytest.mark.parametrize("seed", range(3))
def test_hybrid_is_anytime_beyond_the_dp(seed):
    from plugins.task_planners.local_search import descend, reload_tables, split_route

    inst = generate_instance(25, 3, 7, seed=seed)
    greedy = route_cost(inst, greedy_route(inst))
    # The local search starts with one descent from the greedy order: deterministic, a few ms, and
    # 7-15 % below greedy on these instances. The hybrid's plan can only be better than that.
    order = np.array([v - 1 for v in greedy_route(inst) if v <= inst.n_wastes])
    descent, converged = descend(order, reload_tables(inst), min(inst.cap, inst.n_wastes))
    assert converged and math.isclose(route_cost(inst, split_route(order, reload_tables(inst), 7)), descent)
    assert descent < 0.95 * greedy
    plan = check_task_planner(planner("hybrid", seed=seed), inst, time_limit=0.5)
    assert plan.solutions[0].cost == greedy and plan.cost <= descent + 1e-9 and not plan.optimal


def test_minizinc_missing_is_a_clear_error_and_cp_sat_still_runs(monkeypatch):
    monkeypatch.setattr(minizinc_models.shutil, "which", lambda name: None)
    inst = make(SMALL[2])
    with pytest.raises(UserError, match="apt-get install minizinc"):
        planner("minizinc_flow").solve(inst, 5)
    assert planner("cpsat_flow").solve(inst, 5).optimal


def test_flow_model_thesis_convergence_on_7_plus_3():
    # Thesis 3.3.1: on a 7 + 3 instance the flow model was within 5 % of the optimum within 6 s
    # (Choco, 2.5 GHz Xeon). CP-SAT proves it far sooner; 6 s and 5 % are the thesis' own numbers.
    inst = generate_instance(7, 3, 3, seed=7)
    plan = planner("cpsat_flow").solve(inst, 6)
    assert plan.cost <= 1.05 * oracle(inst)


def test_flow_model_refuses_asymmetric_waste_distances():
    # Its waste edges are undirected: with d(u, v) != d(v, u) a proof of optimality would be false.
    base = make(SMALL[2])
    d = base.distance.copy()
    d[1, 2] *= 2.0
    spec = {
        "start": list(base.start),
        "wastes": [list(p) for p in base.wastes],
        "collectors": [list(p) for p in base.collectors],
        "cap": base.cap,
        "distances": d.tolist(),
    }
    inst = instance_from_dict(spec)
    with pytest.raises(UserError, match="symmetric"):
        planner("cpsat_flow").solve(inst, 5)
    plan = planner("cpsat_circuit").solve(inst, 30)
    assert plan.optimal and math.isclose(plan.cost, oracle(inst), rel_tol=RTOL)


@pytest.mark.parametrize("name", ["cpsat_circuit", "hybrid", "minizinc_flow"])
def test_integer_solvers_refuse_a_resolution_below_one(name):
    # At resolution 0 every arc costs 0 and any route would be "proven" optimal.
    with pytest.raises(UserError, match="resolution"):
        planner(name, resolution=0)
