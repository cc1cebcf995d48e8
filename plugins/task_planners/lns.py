"""Large neighbourhood search over a CP model (thesis 3.2.3).

From the incumbent route, remove an induced path of ``path_length`` consecutive arcs, keep every other
arc fixed, and let the inner CP-SAT model complete the route optimally within ``slice_s`` seconds
(with ``diversify``, the default, the repair must differ from the removed path, so it can be worse;
without it the incumbent is the hint and a repair is never worse). The repaired route becomes the
current one by simplified simulated annealing: always when it is no worse, otherwise with probability
``exp(-delta / T)``, where ``T`` starts at ``temperature`` times the first cost and is multiplied by
``cooling`` after every move. The first route is the greedy one, the first solution of every model.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from framework.build import build
from framework.errors import ConfigError
from framework.routing import AnytimeRecorder, RoutingInstance, route_cost
from plugins.task_planners.common import AnytimePlanner
from plugins.task_planners.cpsat_base import CpSatPlanner, Neighbourhood


@dataclass
class LnsConfig:
    inner: dict[str, Any] = field(default_factory=lambda: {"plugin": "cpsat_flow"})  # the CP model repairing
    path_length: int = 5     # arcs removed per move (5 in the thesis)
    slice_s: float = 1.0     # seconds per repair (1 s in the thesis)
    temperature: float = 0.01  # initial temperature as a fraction of the first route's cost
    cooling: float = 0.95
    seed: int = 0
    diversify: bool = True   # a repair must differ from the removed path, so annealing can accept worse


class LnsPlanner(AnytimePlanner):
    """LNS: remove an induced path, repair it optimally with a CP model, accept by simulated annealing."""

    def __init__(self, inner: dict[str, Any] | None = None, path_length: int = 5, slice_s: float = 1.0,
                 temperature: float = 0.01, cooling: float = 0.95, seed: int = 0, diversify: bool = True):
        self.inner = build("task_planner", inner or {"plugin": "cpsat_flow"}, where="task_planner.inner")
        if not isinstance(self.inner, CpSatPlanner):
            raise ConfigError(f"task_planner.inner: the LNS repairs with a CP-SAT model (cpsat_flow, "
                              f"cpsat_automaton, cpsat_circuit), not {type(self.inner).__name__}")
        if path_length < 1 or slice_s <= 0 or not 0 < cooling <= 1 or temperature < 0:
            raise ConfigError("lns: need path_length >= 1, slice_s > 0, 0 < cooling <= 1, temperature >= 0")
        self.path_length, self.slice_s = path_length, slice_s
        self.temperature, self.cooling, self.seed = temperature, cooling, seed
        self.diversify = diversify
        self.moves = 0  # repairs done by the last solve (for reports)

    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        rng = np.random.default_rng(self.seed)
        current = recorder.best_indices()
        current_cost = route_cost(instance, current)
        temperature = self.temperature * current_cost
        self.moves = 0
        while recorder.remaining(time_limit) > 1e-3:
            n_arcs = len(current) + 1
            length = min(self.path_length, n_arcs)
            move = Neighbourhood(tuple(current), int(rng.integers(0, n_arcs - length + 1)), length)
            best = [None, math.inf]

            def repaired(route: list[int]) -> None:
                cost = route_cost(instance, route)
                recorder.offer(route)
                if cost < best[1]:
                    best[:] = [route, cost]

            deadline = time.perf_counter() + self.slice_s
            proven = self.inner.search(
                instance, lambda: min(deadline - time.perf_counter(), recorder.remaining(time_limit)),
                None if self.diversify else current, repaired, move, differ=self.diversify)
            self.moves += 1
            if proven and length == n_arcs and not self.diversify:
                return True  # the neighbourhood was the whole problem
            if best[0] is None:
                continue  # no other completion of this path (or no time to find one)
            delta = best[1] - current_cost
            if delta <= 0 or (temperature > 0 and rng.random() < math.exp(-delta / temperature)):
                current, current_cost = best
            temperature *= self.cooling
        return False
