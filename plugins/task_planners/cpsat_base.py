"""The CP-SAT side shared by the three CP-SAT models: the anytime search loop, hints, fixed arcs.

A model class turns an instance (and, for the LNS, a set of arcs that must stay in the route) into a
``BuiltModel``: a ``cp_model.CpModel`` whose objective is the integer-scaled route length, plus the
decoding of a solver assignment into a route. ``CpSatPlanner.search`` runs it anytime: the incumbent
route as a complete hint (so the first CP-SAT solution is never worse than the greedy plan), every
solution decoded, checked and offered, until the time limit or a proof of optimality.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ortools.sat.python import cp_model

from framework.routing import AnytimeRecorder, RoutingInstance, integer_distances
from plugins.task_planners.common import AnytimePlanner

Arc = tuple[int, int]
ValueFn = Callable[[cp_model.IntVar], int]


@dataclass
class CpSatConfig:
    num_workers: int = 1          # CP-SAT search workers; 1 is deterministic up to the time limit
    seed: int = 0                 # CP-SAT random seed
    resolution: float = 100000.0  # the longest arc in integer units (framework.routing.integer_distances)
    log: bool = False             # CP-SAT's search log on stdout


class BuiltModel:
    """A CP-SAT model of one instance: subclasses fill ``model`` and implement the three methods."""

    def __init__(self, instance: RoutingInstance, resolution: float):
        self.instance = instance
        self.cost, self.scale = integer_distances(instance, resolution)
        self.model = cp_model.CpModel()

    @abstractmethod
    def decode(self, value: ValueFn) -> list[int] | None:
        """The route of an assignment, or None where it is not one (a flow solution with loops)."""

    @abstractmethod
    def hint(self, route: Sequence[int]) -> None:
        """Add ``route`` as a complete solution hint."""

    def cuts(self, value: ValueFn) -> int:
        """Add constraints excluding this (non-route) assignment; the number added. Flow model only."""
        return 0


class _Callback(cp_model.CpSolverSolutionCallback):
    def __init__(self, built: BuiltModel, on_route: Callable[[list[int]], object]):
        super().__init__()
        self.built, self.on_route = built, on_route
        self.error: BaseException | None = None
        self.rejected: list[dict] = []  # assignments that are no route, kept for the flow model's cuts

    def on_solution_callback(self) -> None:
        try:
            route = self.built.decode(self.Value)
            if route is None:
                return
            self.on_route(route)
        except BaseException as error:  # re-raised after Solve: a bad route is a bug to report
            self.error = error
            self.StopSearch()


class CpSatPlanner(AnytimePlanner):
    """A CP-SAT model searched anytime from the greedy plan (``improve``) or inside the LNS (``search``)."""

    def __init__(self, num_workers: int = 1, seed: int = 0, resolution: float = 100000.0, log: bool = False):
        self.num_workers, self.seed, self.resolution, self.log = num_workers, seed, resolution, log

    @abstractmethod
    def build(self, instance: RoutingInstance, fixed_arcs: Sequence[Arc] = ()) -> BuiltModel:
        """The model, where every arc in ``fixed_arcs`` (route arcs, see ``common.route_arcs``) is kept."""

    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        best = [int(v) for v in map(instance.vertex_index, recorder.best_route)]
        return self.search(instance, lambda: recorder.remaining(time_limit), best, (), recorder.offer)

    def solver(self, time_limit: float) -> cp_model.CpSolver:
        solver = cp_model.CpSolver()
        solver.parameters.max_time_in_seconds = max(time_limit, 1e-3)
        solver.parameters.num_workers = self.num_workers
        solver.parameters.random_seed = self.seed
        solver.parameters.log_search_progress = self.log
        return solver

    def search(self, instance: RoutingInstance, remaining: Callable[[], float], hint: Sequence[int] | None,
               fixed_arcs: Sequence[Arc], on_route: Callable[[list[int]], object]) -> bool:
        """Solve (re-solving after cuts where the model needs them) while ``remaining() > 0``; every
        route found goes to ``on_route``. True when the last solve proved its route optimal."""
        built = self.build(instance, fixed_arcs)
        while remaining() > 1e-3:
            built.model.ClearHints()
            if hint is not None:
                built.hint(hint)
            callback = _Callback(built, on_route)
            solver = self.solver(remaining())
            status = solver.Solve(built.model, callback)
            if callback.error is not None:
                raise callback.error
            if status == cp_model.INFEASIBLE:
                return False  # only with fixed arcs that admit no route (never for a plain instance)
            if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
                return False
            route = built.decode(solver.Value)
            if route is not None:
                on_route(route)
                hint = route
                return status == cp_model.OPTIMAL
            if built.cuts(solver.Value) == 0:
                raise AssertionError("the model returned an assignment that is no route and adds no cut")
        return False
