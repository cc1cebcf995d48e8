"""What every task planner shares: the greedy search order, the anytime solve skeleton, route arcs.

Routes inside planners are lists of matrix indices (``framework.routing``: 0 start, 1..K wastes,
K+1..K+L collectors); ``END`` stands for the thesis' dummy destination D in arc lists.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Callable, Sequence

import numpy as np

from framework.errors import ConfigError, UserError
from framework.interfaces import Plan, TaskPlanner
from framework.routing import AnytimeRecorder, RoutingInstance

END = -1  # the dummy destination D of an arc (c, END): the route ends at collector c


def greedy_route(instance: RoutingInstance) -> list[int]:
    """The thesis' search order (3.2.1): from the start go to the nearest waste; from a waste go to the
    nearest unvisited waste while the robot has room, else to the nearest collector; from a collector
    to the nearest waste; after the last waste, to the nearest collector. Ties: the lowest index."""
    d, k, cap = instance.distance, instance.n_wastes, instance.cap
    to_waste = np.array(d[:, 1:k + 1])  # writable copy; a visited waste's column becomes inf
    nearest_collector = k + 1 + np.argmin(d[:, k + 1:], axis=1)
    route, here, load = [], 0, 0
    for _ in range(k):
        if load == cap:
            here = int(nearest_collector[here])
            route.append(here)
            load = 0
        nxt = int(np.argmin(to_waste[here]))
        to_waste[:, nxt] = np.inf
        here = nxt + 1
        route.append(here)
        load += 1
    route.append(int(nearest_collector[here]))
    return route


def route_arcs(route: Sequence[int]) -> list[tuple[int, int]]:
    """Arcs of a route from the start, closed by ``(last collector, END)``."""
    path = [0, *route]
    return list(zip(path, path[1:])) + [(path[-1], END)]


def check_time_limit(time_limit: float) -> float:
    try:
        seconds = float(time_limit)
    except (TypeError, ValueError):
        seconds = math.nan
    if isinstance(time_limit, bool) or not math.isfinite(seconds) or seconds < 0:
        raise UserError(f"time_limit must be a non-negative number of seconds, got {time_limit!r}")
    return seconds



def check_resolution(resolution: float) -> float:
    """``ConfigError`` unless the integer solvers' resolution (the longest arc in units) is at least 1:
    at 0 every arc would cost 0 and any route would be "proven" optimal."""
    if isinstance(resolution, bool) or not isinstance(resolution, (int, float)) or not 1 <= resolution < 1e12:
        raise ConfigError(f"resolution must be a number of integer units in [1, 1e12), got {resolution!r}")
    return float(resolution)


def require_symmetric_wastes(cost: np.ndarray, k: int, planner: str) -> None:
    """``UserError`` unless waste-to-waste costs are symmetric: the flow models' waste edges are undirected."""
    sub = cost[1:k + 1, 1:k + 1]
    if not np.array_equal(sub, sub.T):
        raise UserError(f"{planner}: the network-flow model has undirected edges between wastes and needs "
                        "symmetric waste-to-waste distances; use cpsat_circuit, cpsat_automaton or dp instead")


class AnytimePlanner(TaskPlanner):
    """The anytime contract in one place: the greedy plan first, then ``improve`` until the limit.

    ``time_limit == 0`` returns the greedy plan marked not optimal. Subclasses implement ``improve``,
    which offers routes to the recorder and returns True only when it proved the best one optimal.
    """

    def solve(self, instance: RoutingInstance, time_limit: float,
              on_solution: Callable[[Plan], None] | None = None) -> Plan:
        time_limit = check_time_limit(time_limit)
        recorder = AnytimeRecorder(instance, on_solution)
        recorder.offer(greedy_route(instance))
        optimal = False
        if time_limit > 0:
            optimal = bool(self.improve(instance, recorder, time_limit))
        return recorder.plan(optimal=optimal)

    @abstractmethod
    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        """Offer better routes to ``recorder`` within ``recorder.remaining(time_limit)``; True if the
        recorder's best is proven optimal."""
