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
from plugins.task_planners.common import END, AnytimePlanner, check_resolution, route_arcs

Arc = tuple[int, int]
ValueFn = Callable[[cp_model.IntVar], int]


@dataclass
class CpSatConfig:
    num_workers: int = 1          # CP-SAT search workers; 1 is deterministic up to the time limit
    seed: int = 0                 # CP-SAT random seed
    resolution: float = 100000.0  # the longest arc in integer units (framework.routing.integer_distances)
    log: bool = False             # CP-SAT's search log on stdout


@dataclass(frozen=True)
class Neighbourhood:
    """An LNS move (3.2.3): ``route`` without the ``length`` consecutive arcs from arc ``cut`` on.

    Arcs are those of ``common.route_arcs`` (start first, ``(last collector, END)`` last); every
    other arc stays. ``prefix`` ends at the vertex before the gap, ``suffix`` starts after it.
    """

    route: tuple[int, ...]
    cut: int
    length: int

    @property
    def path(self) -> list[int]:
        return [0, *self.route, END]

    @property
    def kept_arcs(self) -> list[Arc]:
        arcs = route_arcs(self.route)
        return arcs[:self.cut] + arcs[self.cut + self.length:]

    @property
    def removed_arcs(self) -> list[Arc]:
        return route_arcs(self.route)[self.cut:self.cut + self.length]

    @property
    def prefix(self) -> list[int]:
        """The path from the start to the vertex before the gap (the start included)."""
        return self.path[:self.cut + 1]

    @property
    def suffix(self) -> list[int]:
        """The path from the vertex after the gap to END (END included)."""
        return self.path[self.cut + self.length:]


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

    @abstractmethod
    def arc_used(self, a: int, b: int) -> list[list]:
        """Conjunctions of literals, any of which true means the route uses arc ``(a, b)``."""

    def forbid_together(self, arcs: Sequence[Arc]) -> None:
        """The route may not use all of ``arcs`` (the LNS asks a repair to differ from the removed path)."""
        flags = []
        for a, b in arcs:
            flag = self.model.NewBoolVar(f"uses{a}_{b}")
            for conjunction in self.arc_used(a, b):
                self.model.AddBoolOr([lit.Not() for lit in conjunction] + [flag])
            flags.append(flag)
        if flags:
            self.model.AddBoolOr([flag.Not() for flag in flags])

    def cuts(self, value: ValueFn) -> int:
        """Add constraints excluding this (non-route) assignment; the number added. Flow model only."""
        return 0


class _Callback(cp_model.CpSolverSolutionCallback):
    def __init__(self, built: BuiltModel, on_route: Callable[[list[int]], object]):
        super().__init__()
        self.built, self.on_route = built, on_route
        self.error: BaseException | None = None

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
        self.num_workers, self.seed, self.log = num_workers, seed, log
        self.resolution = check_resolution(resolution)

    @abstractmethod
    def build(self, instance: RoutingInstance, move: Neighbourhood | None = None) -> BuiltModel:
        """The model of the instance, or of the completions of ``move`` (its kept arcs fixed)."""

    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        best = recorder.best_indices()
        return self.search(instance, lambda: recorder.remaining(time_limit), best, recorder.offer)

    def solver(self, time_limit: float) -> cp_model.CpSolver:
        solver = cp_model.CpSolver()
        solver.parameters.max_time_in_seconds = max(time_limit, 1e-3)
        solver.parameters.num_workers = self.num_workers
        solver.parameters.random_seed = self.seed
        solver.parameters.log_search_progress = self.log
        return solver

    def search(self, instance: RoutingInstance, remaining: Callable[[], float], hint: Sequence[int] | None,
               on_route: Callable[[list[int]], object], move: Neighbourhood | None = None,
               differ: bool = False) -> bool:
        """Solve (re-solving after cuts where the model needs them) while ``remaining() > 0``; every
        route found goes to ``on_route``. With ``move``, only its completions; with ``differ`` too,
        not the removed path itself (then ``hint`` should be None). True when the last solve proved
        its route optimal (within ``move``). False also when there is no such route."""
        built = self.build(instance, move)
        if move is not None and differ:
            built.forbid_together(move.removed_arcs)
        latest = [list(hint) if hint is not None else None]

        def found(route: list[int]) -> None:
            latest[0] = route
            on_route(route)

        while remaining() > 1e-3:
            hint = latest[0]
            built.model.ClearHints()
            if hint is not None:
                built.hint(hint)
            callback = _Callback(built, found)
            solver = self.solver(remaining())
            if move is not None:  # an LNS repair: most of the route is fixed, presolve probing costs more than it saves
                solver.parameters.cp_model_probing_level = 0
            status = solver.Solve(built.model, callback)
            if callback.error is not None:
                raise callback.error
            if status == cp_model.INFEASIBLE:
                return False  # only with fixed arcs that admit no route (never for a plain instance)
            if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
                return False
            route = built.decode(solver.Value)
            if route is not None:
                found(route)
                return status == cp_model.OPTIMAL
            if built.cuts(solver.Value) == 0:
                raise AssertionError("the model returned an assignment that is no route and adds no cut")
        return False
