"""The data contract of the TaskPlanner role: routing instances, plans, their checks and costs (thesis ch. 3).

A robot starts at ``I``, visits every waste exactly once, never carries more than ``cap`` wastes,
empties at a collector and ends at a collector. Vertices are numbered as in the distance matrix:
``0`` is the start, ``1..K`` the wastes ``w0..w{K-1}``, ``K+1..K+L`` the collectors ``c0..c{L-1}``.

A plan file is JSON: ``{"route": ["w2", "c0", ...], "cost": float, "optimal": bool,
"solutions": [{"t": s, "cost": c}, ...], "notes": [str, ...]}`` (``notes`` only where the planner
gave something up for lack of time: a model not built in time, a DP not finished). ``check_plan``
is the one judge of a plan; every planner's output goes through it.

What is not the contract lives with the task planners: reading, writing and generating instances
(``plugins.task_planners.instances``), the anytime recorder and integer distances of the solvers
(``plugins.task_planners.anytime``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from framework.interfaces import Plan, Solution

#: Relative tolerance of a plan's stated cost against the cost recomputed from the instance.
COST_RTOL = 1e-9


class PlanError(AssertionError):
    """A plan that violates the problem: always a planner bug, never a result."""


@dataclass(frozen=True, eq=False)
class RoutingInstance:
    """One waste-collection problem; ``distance`` is float64 ``[1+K+L, 1+K+L]`` over start, wastes, collectors."""

    name: str
    arena: tuple[float, float]
    start: tuple[float, float]
    wastes: tuple[tuple[float, float], ...]
    collectors: tuple[tuple[float, float], ...]
    cap: int
    distance: np.ndarray
    geodesic: bool = False  # True when ``distance`` came from the file rather than Euclid

    @property
    def n_wastes(self) -> int:
        return len(self.wastes)

    @property
    def n_collectors(self) -> int:
        return len(self.collectors)

    @property
    def n_vertices(self) -> int:
        return 1 + self.n_wastes + self.n_collectors

    def waste_index(self, i: int) -> int:
        """Matrix index of waste ``w{i}``."""
        return 1 + i

    def collector_index(self, j: int) -> int:
        """Matrix index of collector ``c{j}``."""
        return 1 + self.n_wastes + j

    def vertex_name(self, index: int) -> str:
        """``"w{i}"`` or ``"c{j}"`` for a matrix index (the start has no name in a route)."""
        k = self.n_wastes
        if 1 <= index <= k:
            return f"w{index - 1}"
        if k < index < self.n_vertices:
            return f"c{index - 1 - k}"
        raise ValueError(f"vertex index {index} is not a waste or a collector of {self.name}")

    def vertex_index(self, name: str) -> int:
        """Matrix index of ``"w{i}"`` / ``"c{j}"``; ``PlanError`` for anything else."""
        if not isinstance(name, str):
            raise PlanError(f"route vertex {name!r} is not a name like 'w0' or 'c1'")
        kind, number = name[:1], name[1:]
        if kind in ("w", "c") and number.isdigit():
            i = int(number)
            if kind == "w" and i < self.n_wastes:
                return self.waste_index(i)
            if kind == "c" and i < self.n_collectors:
                return self.collector_index(i)
        raise PlanError(
            f"unknown vertex '{name}' (instance {self.name} has w0..w{self.n_wastes - 1}, c0..c{self.n_collectors - 1})"
        )


# ------------------------------------------------------------------------------------------ plans
@dataclass
class RoutingPlan(Plan):
    """A ``Plan`` with ``notes``: what the planner could not do within its limit (a model it could not
    build in time, a DP that did not finish), so a plan that is only the incumbent says why."""

    notes: list[str] = field(default_factory=list)


def plan_notes(plan: Plan) -> list[str]:
    """The notes of a plan (none for a plain ``Plan`` of a third-party planner)."""
    return list(getattr(plan, "notes", None) or [])


def route_indices(instance: RoutingInstance, route: Sequence[str]) -> list[int]:
    return [instance.vertex_index(v) for v in route]


def route_names(instance: RoutingInstance, indices: Sequence[int]) -> list[str]:
    return [instance.vertex_name(int(i)) for i in indices]


def route_cost(instance: RoutingInstance, route: Sequence[str] | Sequence[int]) -> float:
    """Length of start -> route[0] -> ... -> route[-1] in float64 (names or matrix indices)."""
    idx = [0] + (route_indices(instance, route) if route and isinstance(route[0], str) else [int(i) for i in route])
    d = instance.distance
    return float(sum(d[a, b] for a, b in zip(idx, idx[1:])))


def check_route(instance: RoutingInstance, route: Sequence[str]) -> None:
    """``PlanError`` unless the route visits each waste once, respects ``cap`` and ends at a collector."""
    if not route:
        raise PlanError(f"empty route for {instance.name}: {instance.n_wastes} wastes are not collected")
    k, seen, load, previous = instance.n_wastes, set(), 0, 0
    for position, name in enumerate(route):
        v = instance.vertex_index(name)
        if v <= k:
            if v in seen:
                raise PlanError(f"waste {name} visited twice (position {position}) in {list(route)}")
            seen.add(v)
            load += 1
            if load > instance.cap:
                raise PlanError(f"capacity {instance.cap} exceeded at {name} (position {position}) in {list(route)}")
        else:
            if position == 0:
                raise PlanError(f"route starts at collector {name}: the robot has nothing to empty (no arc I -> C)")
            if previous > k:
                raise PlanError(f"two collectors in a row at position {position} in {list(route)}")
            load = 0
        previous = v
    missing = [instance.vertex_name(v) for v in range(1, k + 1) if v not in seen]
    if missing:
        raise PlanError(f"wastes never collected: {', '.join(missing)} in {list(route)}")
    if previous <= k:
        raise PlanError(f"route ends at waste {route[-1]}, not at a collector: {list(route)}")


def check_plan(instance: RoutingInstance, plan: Plan) -> None:
    """``PlanError`` on any violation: the route (``check_route``), a cost that is not the route's,
    or ``solutions`` that do not improve strictly in time order and end at the plan's cost."""
    check_route(instance, plan.route)
    cost = route_cost(instance, plan.route)
    if not math.isclose(plan.cost, cost, rel_tol=COST_RTOL, abs_tol=1e-9):
        raise PlanError(f"plan states cost {plan.cost!r} but its route costs {cost!r}")
    for a, b in zip(plan.solutions, plan.solutions[1:]):
        if not (b.t >= a.t and b.cost < a.cost):
            raise PlanError(f"solutions are not improving in time order: {a} then {b}")
    if plan.solutions and not math.isclose(plan.solutions[-1].cost, plan.cost, rel_tol=COST_RTOL, abs_tol=1e-9):
        raise PlanError(f"last solution costs {plan.solutions[-1].cost}, the plan {plan.cost}")


def plan_to_dict(plan: Plan) -> dict[str, Any]:
    out = {
        "route": list(plan.route),
        "cost": plan.cost,
        "optimal": plan.optimal,
        "solutions": [{"t": s.t, "cost": s.cost} for s in plan.solutions],
    }
    if plan_notes(plan):
        out["notes"] = plan_notes(plan)
    return out


def plan_from_dict(d: Mapping[str, Any]) -> RoutingPlan:
    return RoutingPlan(
        route=list(d["route"]),
        cost=float(d["cost"]),
        optimal=bool(d.get("optimal", False)),
        solutions=[Solution(float(s["t"]), float(s["cost"])) for s in d.get("solutions", [])],
        notes=[str(n) for n in d.get("notes", [])],
    )
