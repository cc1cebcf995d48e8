"""What the anytime solvers share: the recorder of one ``solve`` call's improving plans, and the integer
distances of integer solvers (CP-SAT, MiniZinc)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from framework.interfaces import Plan, Solution
from framework.routing import PlanError, RoutingInstance, RoutingPlan, check_plan, check_route, route_cost, route_names


@dataclass
class AnytimeRecorder:
    """Keeps the best plan of one ``solve`` call: checks each offered route, timestamps improvements,
    and calls ``on_solution`` with every improving ``Plan``.

    Times are seconds since the recorder was made (the start of ``solve``).
    """

    instance: RoutingInstance
    on_solution: Callable[[Plan], None] | None = None
    started: float = field(default_factory=time.perf_counter)
    best_route: list[str] | None = None
    best_cost: float = math.inf
    solutions: list[Solution] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def remaining(self, time_limit: float) -> float:
        return max(0.0, time_limit - self.elapsed())

    def deadline(self, time_limit: float) -> float:
        """The ``time.perf_counter()`` value at which ``time_limit`` seconds of this solve are spent."""
        return self.started + time_limit

    def note(self, message: str) -> None:
        """Record (once) something the planner could not do in time; the plan carries it."""
        if message not in self.notes:
            self.notes.append(message)

    def offer(self, route: Sequence[str] | Sequence[int]) -> bool:
        """Check ``route`` (names or matrix indices); record it if strictly better. True if recorded."""
        if route and not isinstance(route[0], str):
            route = route_names(self.instance, route)
        route = list(route)
        check_route(self.instance, route)
        cost = route_cost(self.instance, route)
        # Costs from integer-scaled solvers can tie the incumbent up to rounding: improvements only.
        if cost >= self.best_cost - 1e-9 * max(1.0, abs(self.best_cost)):
            return False
        self.best_route, self.best_cost = route, cost
        self.solutions.append(Solution(t=self.elapsed(), cost=cost))
        if self.on_solution is not None:
            self.on_solution(self.plan(optimal=False))
        return True

    def best_indices(self) -> list[int]:
        """The incumbent route as distance-matrix indices (what the solvers work with)."""
        return [self.instance.vertex_index(v) for v in self.best_route or ()]

    def plan(self, optimal: bool = False) -> Plan:
        if self.best_route is None:
            raise PlanError(f"no plan was found for {self.instance.name}")
        plan = RoutingPlan(
            route=list(self.best_route),
            cost=self.best_cost,
            optimal=optimal,
            solutions=list(self.solutions),
            notes=list(self.notes),
        )
        check_plan(self.instance, plan)
        return plan


def integer_distances(instance: RoutingInstance, resolution: float = 1e5) -> tuple[np.ndarray, float]:
    """Distances rounded to integers for integer solvers: ``(int64 matrix, scale)``, ``d_int ≈ d * scale``.

    The longest arc maps to ``resolution`` units, so a route of ``n`` arcs is costed within
    ``n / (2 * scale)`` of its true length; a solver's proof of optimality holds in this integer metric
    (the plan's own cost is always recomputed in float64).
    """
    top = float(instance.distance.max())
    # Below a nanometre every arc is 0 for any purpose; dividing by a subnormal would give inf.
    scale = resolution / top if top > 1e-9 else 1.0
    return np.rint(instance.distance * scale).astype(np.int64), scale
