"""Large neighbourhood search over a CP model (thesis 3.2.3).

From the incumbent route, remove an induced path of ``path_length`` consecutive arcs, keep every other
arc fixed, and let the inner CP-SAT model complete the route optimally within ``slice_s`` seconds
(with ``diversify``, the default, the repair must differ from the removed path, so it can be worse;
without it the incumbent is the hint and a repair is never worse). The repaired route becomes the
current one by simplified simulated annealing: always when it is no worse, otherwise with probability
``exp(-delta / T)``, where ``T`` starts at ``temperature`` times the first cost and is multiplied by
``cooling`` after every move. The first route is the greedy one, the first solution of every model.

The inner model is a nested component (``framework.build.component_field``): ``build`` makes it at
``task_planner.inner`` through the run's registry, with its own generator. The LNS's cuts and
annealing draws come from the generator of ``task_planner``, so the run seed decides them. With
``max_moves`` and a slice long enough to prove each repair, a run does not depend on machine speed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.build import component_field
from framework.errors import ConfigError
from framework.routing import RoutingInstance, route_cost
from framework.schema import bounded
from plugins.task_planners.anytime import AnytimeRecorder
from plugins.task_planners.common import MAX_TIME_LIMIT, AnytimePlanner, solve_seed
from plugins.task_planners.cpsat_base import CpSatPlanner, ModelTimeout, Neighbourhood


@dataclass
class LnsConfig:
    # The CP model repairing (cpsat_flow, cpsat_automaton or cpsat_circuit, with its parameters): a
    # nested component, built by framework.build at task_planner.inner with its own seeded generator.
    inner: Any = component_field("task_planner", default_factory=lambda: {"plugin": "cpsat_flow"})
    path_length: int = bounded(5, ge=1)  # arcs removed per move (5 in the thesis)
    slice_s: float = bounded(
        1.0, gt=0, le=MAX_TIME_LIMIT
    )  # seconds per repair (1 s in the thesis), model building included
    temperature: float = bounded(0.01, ge=0, lt=math.inf)  # initial temperature as a fraction of the first route's cost
    cooling: float = bounded(0.95, gt=0, le=1)
    diversify: bool = True  # a repair must differ from the removed path, so annealing can accept worse
    max_moves: int = bounded(0, ge=0)  # stop after this many repairs (0: at the time limit only); with slices long
    # enough to prove each repair, a run is then the same on any machine


class LnsPlanner(AnytimePlanner):
    """LNS: remove an induced path, repair it optimally with a CP model, accept by simulated annealing."""

    family, exact = "lns", False

    def __init__(self, config: LnsConfig, *, inner: Any, rng: np.random.Generator):
        # inner: the nested model built by framework.build; what it is is known once it is built
        if not isinstance(inner, CpSatPlanner):
            raise ConfigError(
                f"task_planner.inner: the LNS repairs with a CP-SAT model (cpsat_flow, "
                f"cpsat_automaton, cpsat_circuit), not {type(inner).__name__}"
            )
        c = self.config = config
        self.max_moves, self.inner = c.max_moves, inner
        self.path_length, self.slice_s = c.path_length, c.slice_s
        self.temperature, self.cooling = c.temperature, c.cooling
        self.diversify = c.diversify
        self.seed = solve_seed(rng)  # the cuts and the annealing draws, the same in every solve
        self.moves = 0  # repairs done by the last solve (for reports)
        self.cuts: list[int] = []  # where each move of the last solve cut the route

    @property
    def label(self) -> str:
        return f"lns({self.inner.describe()['label']})"

    @property
    def formulation(self) -> str | None:
        return self.inner.formulation

    @property
    def backend(self) -> str | None:
        return self.inner.backend

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "inner": self.inner.describe()}

    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        rng = np.random.default_rng(self.seed)
        current = recorder.best_indices()
        current_cost = route_cost(instance, current)
        temperature = self.temperature * current_cost
        self.moves, self.cuts, unbuilt = 0, [], 0
        end = recorder.deadline(time_limit)
        while recorder.remaining(time_limit) > 1e-3 and not (self.max_moves and self.moves >= self.max_moves):
            n_arcs = len(current) + 1
            length = min(self.path_length, n_arcs)
            move = Neighbourhood(tuple(current), int(rng.integers(0, n_arcs - length + 1)), length)
            self.cuts.append(move.cut)
            best = [None, math.inf]

            def repaired(route: list[int]) -> None:
                cost = route_cost(instance, route)
                recorder.offer(route)
                if cost < best[1]:
                    best[:] = [route, cost]

            deadline = min(time.perf_counter() + self.slice_s, end)
            try:
                proven = self.inner.search(
                    instance,
                    lambda: deadline - time.perf_counter(),
                    None if self.diversify else current,
                    repaired,
                    move,
                    differ=self.diversify,
                    deadline=deadline,
                )
            except ModelTimeout:  # counted where the model had its whole slice (not cut short by the limit)
                proven, unbuilt = False, unbuilt + (deadline < end or self.moves == 0)
            self.moves += 1
            if proven and length == n_arcs and not self.diversify:
                return True  # the neighbourhood was the whole problem
            if best[0] is None:
                continue  # no other completion of this path (or no time to find one)
            delta = best[1] - current_cost
            if delta <= 0 or (temperature > 0 and rng.random() < math.exp(-delta / temperature)):
                current, current_cost = best
            temperature *= self.cooling
        if unbuilt:
            recorder.note(
                f"{self.label}: {unbuilt} of {self.moves} repair models could not be built and loaded "
                f"within their {min(self.slice_s, time_limit):g} s slice"
            )
        return False
