"""Speed and quality of the task planners, side by side on the same generated instances.

Every planner runs once per instance with the longest time limit; its anytime trajectory gives the
cost at each shorter time. Besides our planners: OR-Tools' routing library (a capacity dimension
with reload nodes at the collectors) and PyVRP (HGS with reload depots; a bench-only extra). The
reference cost of an instance is the DP optimum where the DP fits, else the best cost any planner
of this run found. Printed per size: median time to the first plan, median time to proven
optimality (and how many proved), mean and worst gap to the reference at each time.

First, the wall-clock checks that are no tests (they depend on the machine): the greedy plan of
100 + 5 wastes (target: 1 ms) and every planner's overrun of ``time_limit=1`` on
``conf/instances/w100_c5_cap10.json`` (target: +0.3 s at most, model building included).

    .venv/bin/python bench/routing.py                       # the default budget: about 10 minutes
    .venv/bin/python bench/routing.py --timing-only         # the wall-clock checks alone (~20 s)
    .venv/bin/python bench/routing.py --sizes 10:3:3,14:3:3 --instances 5 --times 1,10
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from framework.build import build  # noqa: E402
from framework.routing import RoutingInstance, check_route, plan_notes, route_cost  # noqa: E402
from plugins.task_planners.anytime import integer_distances  # noqa: E402
from plugins.task_planners.common import greedy_route  # noqa: E402
from plugins.task_planners.dp import dp_route  # noqa: E402
from plugins.task_planners.instances import generate_instance, load_instance  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

OURS = [
    "greedy",
    "hybrid",
    "cpsat_circuit",
    "cpsat_flow",
    "cpsat_automaton",
    "lns",
    "minizinc_flow",
    "minizinc_automaton",
]  # lns_circuit (LNS over the circuit model) on request
OURS_NODES = {
    "lns": {"plugin": "lns", "inner": {"plugin": "cpsat_flow"}},
    "lns_circuit": {"plugin": "lns", "inner": {"plugin": "cpsat_circuit"}},
}
# Planners too slow to be worth their time beyond a size (they only time out there).
MAX_WASTES = {"cpsat_automaton": 40, "minizinc_flow": 14, "minizinc_automaton": 14, "cpsat_flow": 40}


def _end_collectors(instance: RoutingInstance, d: np.ndarray):
    k = instance.n_wastes
    cols = np.arange(k + 1, instance.n_vertices)
    sub = d[1 : k + 1][:, cols]
    return sub.min(1), cols[sub.argmin(1)]


# ----------------------------------------------------------------------------------------- OR-Tools
def ortools_routing(instance: RoutingInstance, time_limit: float):
    """OR-Tools routing: wastes with demand 1, ``ceil(K/cap)`` optional reload copies per collector
    (demand -cap, slack up to cap, so the load resets), the end via the nearest collector."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    d, _ = integer_distances(instance)
    k, cap = instance.n_wastes, instance.cap
    end_cost, end_c = _end_collectors(instance, d)
    copies = [c for c in range(k + 1, instance.n_vertices) for _ in range(-(-k // cap))]
    nodes = [0, *range(1, k + 1), *copies, -1]  # -1: the end
    n, big = len(nodes), 10**9

    def dist(a, b):
        u, v = nodes[a], nodes[b]
        if a == b:
            return 0
        if v == -1:
            return int(end_cost[u - 1]) if 1 <= u <= k else (0 if u > k else big)
        if u == -1 or v == 0 or (u == 0 and v > k) or (u > k and v > k):
            return big
        return int(d[u, v])

    matrix = [[dist(a, b) for b in range(n)] for a in range(n)]
    manager = pywrapcp.RoutingIndexManager(n, 1, [0], [n - 1])
    routing = pywrapcp.RoutingModel(manager)
    transit = routing.RegisterTransitCallback(lambda i, j: matrix[manager.IndexToNode(i)][manager.IndexToNode(j)])
    routing.SetArcCostEvaluatorOfAllVehicles(transit)
    demand = [0] + [1] * k + [-cap] * len(copies) + [0]
    dem = routing.RegisterUnaryTransitCallback(lambda i: demand[manager.IndexToNode(i)])
    routing.AddDimension(dem, cap, cap, True, "load")
    load = routing.GetDimensionOrDie("load")
    for a in range(1 + k, 1 + k + len(copies)):
        index = manager.NodeToIndex(a)
        routing.AddDisjunction([index], 0)
    for a in range(1 + k):
        load.SlackVar(manager.NodeToIndex(a)).SetValue(0)
    trajectory, started = [], time.perf_counter()

    def decode(assignment_value):
        index, route = routing.Start(0), []
        while not routing.IsEnd(index):
            index = assignment_value(routing.NextVar(index))
            node = manager.IndexToNode(index)
            if node != n - 1:
                route.append(nodes[node])
        if route[-1] <= k:
            route.append(int(end_c[route[-1] - 1]))
        return route

    def on_solution():
        route = decode(lambda var: var.Value())
        cost = route_cost(instance, route)
        if not trajectory or cost < trajectory[-1][1] - 1e-9:
            trajectory.append((time.perf_counter() - started, cost))

    routing.AddAtSolutionCallback(on_solution)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromMilliseconds(int(time_limit * 1000))
    solution = routing.SolveWithParameters(params)
    route = decode(solution.Value)
    check_route(instance, [instance.vertex_name(v) for v in route])
    return route, trajectory, False


# ------------------------------------------------------------------------------------------- PyVRP
def pyvrp_routing(instance: RoutingInstance, time_limit: float):
    """PyVRP: one vehicle from the start to an end depot (reached via the nearest collector), the
    collectors as reload depots."""
    from pyvrp import Model
    from pyvrp.stop import MaxRuntime

    d, _ = integer_distances(instance)
    k, n = instance.n_wastes, instance.n_vertices
    end_cost, end_c = _end_collectors(instance, d)
    m = Model()
    locs = [m.add_location(0, 0) for _ in range(n + 1)]  # matrix indices, then the end
    start, end = m.add_depot(locs[0]), m.add_depot(locs[n])
    collectors = [m.add_depot(locs[c]) for c in range(k + 1, n)]
    m.add_vehicle_type(1, capacity=instance.cap, start_depot=start, end_depot=end, reload_depots=collectors)
    for w in range(1, k + 1):
        m.add_client(locs[w], delivery=1)
    big = 10**9
    for a in range(n + 1):
        for b in range(n + 1):
            if a == b:
                continue
            if b == n:
                dist = int(end_cost[a - 1]) if 1 <= a <= k else (0 if k < a < n else big)
            elif a == n or b == 0 or (a == 0 and b > k) or (a > k and b > k):
                dist = big
            else:
                dist = int(d[a, b])
            m.add_edge(locs[a], locs[b], dist)
    result = m.solve(MaxRuntime(time_limit), display=False)

    def vertex(activity):  # ``idx`` counts within its kind: depots (start, end, collectors...) or clients
        if activity.is_client():
            return 1 + activity.idx
        return {0: 0, 1: -1}.get(activity.idx, k + 1 + activity.idx - 2)

    visits = [vertex(a) for a in result.best.routes()[0].schedule()]
    route = [v for v in visits if v not in (0, -1)]
    route = [v for i, v in enumerate(route) if not (v > k and i and route[i - 1] > k)]
    if route[-1] <= k:
        route.append(int(end_c[route[-1] - 1]))
    check_route(instance, [instance.vertex_name(v) for v in route])
    # Trajectory from the search statistics (penalised best cost, feasible best only), rescaled.
    scale = route_cost(instance, route) / max(result.cost(), 1)
    trajectory, t = [], 0.0
    for runtime, datum in zip(result.stats.runtimes, result.stats.data):
        t += runtime
        if datum.best_feas and (not trajectory or datum.best_cost * scale < trajectory[-1][1] - 1e-9):
            trajectory.append((t, datum.best_cost * scale))
    if trajectory:
        trajectory[-1] = (trajectory[-1][0], route_cost(instance, route))
    return route, trajectory, False


# --------------------------------------------------------------------------------------------- ours
def ours(name: str, seed: int = 0):
    planner = build("task_planner", OURS_NODES.get(name, {"plugin": name}), seed=seed)

    def run(instance, time_limit):
        plan = planner.solve(instance, time_limit)
        route = [instance.vertex_index(v) for v in plan.route]
        return route, [(s.t, s.cost) for s in plan.solutions], plan.optimal

    return run


def timing_checks(names: list[str], seed: int) -> None:
    """The greedy plan's speed and each planner's overrun of a 1 s limit on 100 + 5 wastes."""
    inst = generate_instance(100, 5, 10, seed=0)
    greedy_route(inst)
    t0 = time.perf_counter()
    for _ in range(50):
        greedy_route(inst)
    print(f"greedy plan of 100 + 5 wastes: {(time.perf_counter() - t0) / 50 * 1e3:.3f} ms (target 1 ms)")
    path = ROOT / "conf" / "instances" / "w100_c5_cap10.json"
    big, small = load_instance(path), generate_instance(5, 2, 2, seed=0)
    print(f"\ntime_limit=1 on {path.relative_to(ROOT)} (model building included; target <= 1.3 s):\n")
    print("| planner | seconds | notes |\n|---|---|---|")
    for name in names:
        if name in ("ortools", "pyvrp"):
            continue
        planner = build("task_planner", OURS_NODES.get(name, {"plugin": name}), seed=seed)
        try:
            planner.solve(small, 0.2)  # imports and compiled kernels warm, as in a run's second solve
            t0 = time.perf_counter()
            plan = planner.solve(big, 1.0)
            cells = [f"{time.perf_counter() - t0:.3f}", "; ".join(plan_notes(plan)) or "-"]
        except Exception as error:  # MiniZinc missing, DP too large: say so and go on
            cells = ["-", f"{type(error).__name__}: {str(error)[:80]}"]
        print(f"| {name} | " + " | ".join(cells) + " |")
    sys.stdout.flush()


def cost_at(trajectory, t):
    best = math.inf
    for s, c in trajectory:
        if s <= t:
            best = c
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--sizes", default="10:3:3,14:5:3,20:3:7,40:3:7,100:5:10", help="wastes:collectors:cap, comma-separated"
    )
    parser.add_argument("--instances", type=int, default=2, help="instances per size")
    parser.add_argument("--times", default="1,10", help="report the gap at these seconds; the largest is the limit")
    parser.add_argument(
        "--planners",
        default=",".join(OURS + ["ortools", "pyvrp"]),
        help="comma-separated; also lns_circuit (default: %(default)s)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dp-max-wastes", type=int, default=16)
    parser.add_argument("--timing-only", action="store_true", help="only the wall-clock checks")
    parser.add_argument("--skip-timing", action="store_true", help="no wall-clock checks")
    args = parser.parse_args(argv)
    times = sorted(float(t) for t in args.times.split(","))
    limit = times[-1]
    names = args.planners.split(",")
    runners = {"ortools": ortools_routing, "pyvrp": pyvrp_routing}
    for name in names:
        if name not in runners:
            runners[name] = ours(name, args.seed)
    dp_route(generate_instance(3, 1, 1, seed=0), max_states=1e8)  # load numba's cached kernel once, outside the timings
    if not args.skip_timing:
        timing_checks(names, args.seed)
        if args.timing_only:
            return 0
    started = time.perf_counter()
    print(
        f"bench/routing.py: {args.instances} instances per size, time limit {limit:g} s, "
        f"gaps at {', '.join(f'{t:g}' for t in times)} s"
    )
    for spec in args.sizes.split(","):
        k, n_col, cap = (int(v) for v in spec.split(":"))
        rows = {name: [] for name in names}
        references = []
        for i in range(args.instances):
            instance = generate_instance(k, n_col, cap, seed=args.seed * 1000 + i)
            runs = {}
            for name in names:
                if k > MAX_WASTES.get(name, 10**6):
                    continue
                t0 = time.perf_counter()
                route, trajectory, optimal = runners[name](instance, limit)
                seconds = time.perf_counter() - t0
                check_route(instance, [instance.vertex_name(v) for v in route])
                runs[name] = (trajectory, optimal, seconds, route_cost(instance, route))
            dp_t = None
            if k <= args.dp_max_wastes:
                t0 = time.perf_counter()
                reference = route_cost(instance, dp_route(instance, max_states=1e8))
                dp_t = time.perf_counter() - t0
                kind = "DP optimum"
            else:
                reference = min(r[3] for r in runs.values())
                kind = "best known in this run"
            references.append(reference)
            for name, (trajectory, optimal, seconds, final) in runs.items():
                rows[name].append(
                    {
                        "first": trajectory[0][0] if trajectory else math.nan,
                        "proof": seconds if optimal else None,
                        "gaps": [(cost_at(trajectory, t) / reference - 1) * 100 for t in times],
                        "reached": final <= reference * (1 + 1e-6),
                    }
                )
            if dp_t is not None:
                rows.setdefault("dp", []).append(
                    {"first": dp_t, "proof": dp_t, "gaps": [0.0] * len(times), "reached": True}
                )
        print(f"\n## {k} wastes + {n_col} collectors, cap {cap}  (reference: {kind}; {args.instances} instances)\n")
        header = [
            "planner",
            "first plan ms (median)",
            "proven",
            "proof s (median)",
            "reached ref",
            *(f"gap % @{t:g}s mean / worst" for t in times),
        ]
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for name, entries in rows.items():
            if not entries:
                continue
            proofs = [e["proof"] for e in entries if e["proof"] is not None]
            cells = [
                name,
                f"{np.median([e['first'] for e in entries]) * 1e3:.3g}",
                f"{len(proofs)}/{len(entries)}",
                f"{np.median(proofs):.3g}" if proofs else "-",
                f"{sum(e['reached'] for e in entries)}/{len(entries)}",
            ]
            for j in range(len(times)):
                gaps = np.array([e["gaps"][j] for e in entries])
                cells.append("no plan" if not np.isfinite(gaps).all() else f"{gaps.mean():.2f} / {gaps.max():.2f}")
            print("| " + " | ".join(cells) + " |")
        sys.stdout.flush()
    print(f"\n(total {time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
