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
from framework.routing import RoutingInstance
from plugins.task_planners.anytime import AnytimeRecorder

END = -1  # the dummy destination D of an arc (c, END): the route ends at collector c


def greedy_route(instance: RoutingInstance) -> list[int]:
    """The thesis' search order (3.2.1): from the start go to the nearest waste; from a waste go to the
    nearest unvisited waste while the robot has room, else to the nearest collector; from a collector
    to the nearest waste; after the last waste, to the nearest collector. Ties: the lowest index."""
    d, k, cap = instance.distance, instance.n_wastes, instance.cap
    to_waste = np.array(d[:, 1 : k + 1])  # writable copy; a collected waste's column becomes inf
    nearest_collector = k + 1 + np.argmin(d[:, k + 1 :], axis=1)
    collected = np.zeros(k, dtype=bool)
    route, here, load = [], 0, 0
    for _ in range(k):
        if load == cap:
            here = int(nearest_collector[here])
            route.append(here)
            load = 0
        nxt = int(np.argmin(to_waste[here]))
        if collected[nxt]:  # only where real distances are inf too: never pick a collected waste twice
            nxt = int(np.flatnonzero(~collected)[0])
        to_waste[:, nxt] = np.inf
        collected[nxt] = True
        here = nxt + 1
        route.append(here)
        load += 1
    route.append(int(nearest_collector[here]))
    return route


def route_arcs(route: Sequence[int]) -> list[tuple[int, int]]:
    """Arcs of a route from the start, closed by ``(last collector, END)``."""
    path = [0, *route]
    return list(zip(path, path[1:])) + [(path[-1], END)]


#: Longest time limit accepted (seconds, about 11.6 days): beyond it solvers' own clocks overflow
#: (MiniZinc's ``timedelta``), and no experiment here needs it.
MAX_TIME_LIMIT = 1e6


def check_time_limit(time_limit: float, where: str = "time_limit") -> float:
    """Seconds as a float; ``UserError`` unless a finite number in ``[0, MAX_TIME_LIMIT]`` (not a bool or string)."""
    ok = isinstance(time_limit, (int, float, np.integer, np.floating)) and not isinstance(time_limit, (bool, np.bool_))
    try:
        seconds = float(time_limit) if ok else math.nan
    except OverflowError:
        seconds = math.inf
    if not math.isfinite(seconds) or seconds < 0:
        raise UserError(f"{where} must be a non-negative number of seconds, got {time_limit!r}")
    if seconds > MAX_TIME_LIMIT:
        raise UserError(
            f"{where} = {seconds:.3g} s is more than the {MAX_TIME_LIMIT:g} s (11.6 days) a planner may be given"
        )
    return seconds


def solve_seed(rng: np.random.Generator) -> int:
    """The seed of every solve of a planner, drawn once from the generator ``build`` gives it (spawned
    from the run's seed by the planner's config path): two solves of one instance search alike, and
    another run seed searches differently. 31 bits, as CP-SAT's ``random_seed`` takes."""
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy Generator, got {type(rng).__name__}")
    return int(rng.integers(0, 2**31 - 1))


#: The integer solvers' resolution (the longest arc in units) lies in ``[1, MAX_RESOLUTION)``: at 0 every arc
#: would cost 0 and any route would be "proven" optimal; above it integer costs overflow.
MAX_RESOLUTION = 1e12


def check_resolution(resolution: float) -> float:
    """``ConfigError`` unless the integer solvers' resolution is in ``[1, MAX_RESOLUTION)`` (a schema that
    declares ``bounded(ge=1, lt=MAX_RESOLUTION)`` needs no call)."""
    if isinstance(resolution, bool) or not isinstance(resolution, (int, float)) or not 1 <= resolution < MAX_RESOLUTION:
        raise ConfigError(f"resolution must be a number of integer units in [1, 1e12), got {resolution!r}")
    return float(resolution)


def require_symmetric_wastes(cost: np.ndarray, k: int, planner: str) -> None:
    """``UserError`` unless waste-to-waste costs are symmetric: the flow models' waste edges are undirected."""
    sub = cost[1 : k + 1, 1 : k + 1]
    if not np.array_equal(sub, sub.T):
        raise UserError(
            f"{planner}: the network-flow model has undirected edges between wastes and needs "
            "symmetric waste-to-waste distances; use cpsat_circuit, cpsat_automaton or dp instead"
        )


class AnytimePlanner(TaskPlanner):
    """The anytime contract in one place: the greedy plan first, then ``improve`` until the limit.

    ``time_limit == 0`` returns the greedy plan marked not optimal. Subclasses implement ``improve``,
    which offers routes to the recorder and returns True only when it proved the best one optimal.
    ``improve`` keeps to ``recorder.deadline(time_limit)`` with everything it does, building models
    included; what it gave up for lack of time it says with ``recorder.note`` (the plan's ``notes``).
    """

    def solve(
        self, instance: RoutingInstance, time_limit: float, on_solution: Callable[[Plan], None] | None = None
    ) -> Plan:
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
