"""The CP-SAT side shared by the three CP-SAT models: the anytime search loop, hints, fixed arcs.

A model class turns an instance (and, for the LNS, a set of arcs that must stay in the route) into a
``BuiltModel``: a ``cp_model.CpModel`` whose objective is the integer-scaled route length, plus the
decoding of a solver assignment into a route. ``CpSatPlanner.search`` runs it anytime: the incumbent
route as a complete hint (so the first CP-SAT solution is never worse than the greedy plan), every
solution decoded, checked and offered, until the time limit or a proof of optimality.

Time: a model is built against the same deadline as the search (``BuiltModel.on_time`` in its loops
raises ``ModelTimeout``), so a model too large to build in time leaves the incumbent and a note in
the plan instead of overrunning the limit. Interrupts: every solver is created with
``catch_sigint_signal = False`` and runs in a worker thread while the calling thread waits
(``run_solver``); a Ctrl-C or SIGTERM stops the search, which ends before the interrupt is raised in
the caller, so CP-SAT never turns it into a normal, cut-short result and never runs on at exit.
"""

from __future__ import annotations

import functools
import threading
import time
from abc import abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from framework import interrupts
from framework.errors import ComponentError, ConfigError
from framework.imports import lazy_module
from framework.routing import RoutingInstance
from framework.schema import bounded
from plugins.task_planners.anytime import AnytimeRecorder, integer_distances
from plugins.task_planners.common import (
    END,
    MAX_RESOLUTION,
    AnytimePlanner,
    route_arcs,
    solve_seed,
)

cp_model = lazy_module("ortools.sat.python.cp_model")  # loaded when a planner is built (framework.imports)

Arc = tuple[int, int]
ValueFn = Callable[["cp_model.IntVar"], int]

#: Seconds CP-SAT spends loading and presolving one constraint before it first looks at its clock
#: (measured 5-15 us on the models here, up to 27 us on a loaded machine): a solve that could not even
#: load in the time left is not started, since CP-SAT would overrun its ``max_time_in_seconds``.
LOAD_SECONDS_PER_CONSTRAINT = 1.5e-5
#: The same per row of a table constraint (the automaton model; 100 + 5 wastes: 2.2M rows, 27-45 s).
TABLE_LOAD_SECONDS_PER_ROW = 1.5e-5
#: Seconds an interrupted search is given to stop before the interrupt is raised anyway.
STOP_GRACE_S = 2.0
#: Most CP-SAT search workers a config may ask for.
MAX_WORKERS = 256


@dataclass
class CpSatConfig:
    num_workers: int = bounded(
        1, ge=1, le=MAX_WORKERS
    )  # CP-SAT search workers; 1 is deterministic up to the time limit
    resolution: float = bounded(100000.0, ge=1, lt=MAX_RESOLUTION)  # the longest arc in integer units
    # (framework.routing.integer_distances)
    log: bool = False  # CP-SAT's search log on stdout


#: How a thesis model is searched: ``thesis``, CP-SAT follows only the model's decision strategy (the
#: search its section of the thesis states; ``search_branching = FIXED_SEARCH``); ``portfolio``, CP-SAT's
#: own search from the greedy hint, no decision strategy (a variant beyond the thesis).
SEARCHES = ("thesis", "portfolio")


@dataclass
class ThesisSearchConfig(CpSatConfig):
    search: str = "thesis"  # thesis (the model's own search, followed alone) or portfolio (CP-SAT's)

    def __post_init__(self):
        if self.search not in SEARCHES:
            raise ConfigError(f"search: '{self.search}' is not one of {', '.join(SEARCHES)}")


class ModelTimeout(Exception):
    """The model could not be built before its deadline (the caller keeps its incumbent and says so)."""


def run_solver(
    solver: cp_model.CpSolver, model: cp_model.CpModel, callback: cp_model.CpSolverSolutionCallback | None = None
):
    """``solver.Solve(model, callback)`` in a worker thread, the caller waiting interruptibly.

    CP-SAT holds the calling thread inside C++ for the whole search, where Python cannot raise
    ``KeyboardInterrupt``. Here the caller waits on an event instead. Under the ``embodied`` command
    (``framework.interrupts``) a signal stops the search (``StopSearch``) from the handler and is
    raised once ``Solve`` has returned; elsewhere an exception raised while waiting (the default
    Ctrl-C handler) stops the search the same way before it is re-raised. Either way the search has
    ended before the caller goes on: a process that exits while CP-SAT still runs in its thread is
    aborted by C++ ("terminate called without an active exception"). (Not ``Thread.join``: an
    exception interrupting it marks the live thread as stopped.)
    """
    outcome: dict[str, object] = {}
    done = threading.Event()

    def target() -> None:
        try:
            with interrupts.native_call():
                outcome["status"] = solver.Solve(model, callback)
        except BaseException as error:  # re-raised in the caller
            outcome["error"] = error
        finally:
            done.set()

    def stop(_signum: int = 0) -> None:
        solver.StopSearch()

    worker = threading.Thread(target=target, name="cp-sat", daemon=True)
    with interrupts.stoppable(stop), interrupts.deferred():
        try:
            worker.start()
            asked: float | None = None
            while not done.wait(0.05):
                if interrupts.requested() is not None:  # a StopSearch before Solve started is lost: repeat
                    asked = asked or time.monotonic()
                    if time.monotonic() - asked > STOP_GRACE_S:
                        break  # a phase CP-SAT cannot leave (loading a huge table): the interrupt comes first
                    stop()
        except BaseException:  # an exception raised while waiting (no framework.interrupts handler)
            grace = time.monotonic() + STOP_GRACE_S
            while not done.wait(0.05) and time.monotonic() < grace:
                stop()
            raise
    if "error" in outcome:
        raise outcome["error"]  # type: ignore[misc]
    return outcome["status"]  # type: ignore[return-value]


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
        return arcs[: self.cut] + arcs[self.cut + self.length :]

    @property
    def removed_arcs(self) -> list[Arc]:
        return route_arcs(self.route)[self.cut : self.cut + self.length]

    @property
    def prefix(self) -> list[int]:
        """The path from the start to the vertex before the gap (the start included)."""
        return self.path[: self.cut + 1]

    @property
    def suffix(self) -> list[int]:
        """The path from the vertex after the gap to END (END included)."""
        return self.path[self.cut + self.length :]


class BuiltModel:
    """A CP-SAT model of one instance: subclasses fill ``model`` and implement the three methods.

    Their constructors call ``on_time()`` inside every loop that grows with the instance, so that a
    model whose building would outlast ``deadline`` (a ``time.perf_counter()`` value) stops early.
    """

    def __init__(self, instance: RoutingInstance, resolution: float, deadline: float = float("inf")):
        self.instance = instance
        self.deadline = deadline
        self.cost, self.scale = integer_distances(instance, resolution)
        self.model = cp_model.CpModel()

    table_rows = 0  # rows of its table constraints, for load_seconds

    def on_time(self) -> None:
        """``ModelTimeout`` once the deadline has passed."""
        if time.perf_counter() > self.deadline:
            raise ModelTimeout(f"{type(self).__name__} of {self.instance.n_wastes} wastes was not built in time")

    def load_seconds(self) -> float:
        """About how long CP-SAT takes to load this model before its time limit applies."""
        return (
            LOAD_SECONDS_PER_CONSTRAINT * len(self.model.Proto().constraints)
            + TABLE_LOAD_SECONDS_PER_ROW * self.table_rows
        )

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


@functools.cache
def _callback_class() -> type:
    """The solution callback, a ``cp_model`` subclass, defined when a solve first needs it (``cp_model`` is lazy)."""

    class Callback(cp_model.CpSolverSolutionCallback):
        def __init__(self, built: BuiltModel, on_route: Callable[[list[int]], object]):
            super().__init__()
            self.built, self.on_route = built, on_route
            self.error: BaseException | None = None

        def on_solution_callback(self) -> None:
            if interrupts.requested() is not None:  # the run is being interrupted: no more routes
                self.StopSearch()
                return
            try:
                route = self.built.decode(self.Value)
                if route is None:
                    return
                self.on_route(route)
            except BaseException as error:  # re-raised after Solve: a bad route is a bug to report
                self.error = error
                self.StopSearch()

    return Callback


class CpSatPlanner(AnytimePlanner):
    """A CP-SAT model searched anytime from the greedy plan (``improve``) or inside the LNS (``search``)."""

    family, backend, exact = "cp", "cp-sat", True

    def __init__(self, num_workers: int, resolution: float, log: bool, rng: np.random.Generator):
        # num_workers and resolution are checked by CpSatConfig with the config; a planner built in code
        # (hybrid's circuit model) passes values checked by its own schema
        self.num_workers, self.log = int(num_workers), bool(log)
        self.resolution = float(resolution)
        self.seed = solve_seed(rng)  # CP-SAT's random_seed in every solve
        _ = cp_model.CpSolver  # load OR-Tools now: a solve's time limit must not pay for the import

    @abstractmethod
    def build(
        self, instance: RoutingInstance, move: Neighbourhood | None = None, deadline: float = float("inf")
    ) -> BuiltModel:
        """The model of the instance, or of the completions of ``move`` (its kept arcs fixed);
        ``ModelTimeout`` where it cannot be built before ``deadline``."""

    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        best = recorder.best_indices()
        try:
            return self.search(
                instance,
                lambda: recorder.remaining(time_limit),
                best,
                recorder.offer,
                deadline=recorder.deadline(time_limit),
            )
        except ModelTimeout:
            recorder.note(
                f"{self.label}: the model could not be built and loaded within the time limit of "
                f"{time_limit:g} s (the plan is the incumbent)"
            )
            return False

    def make_solver(self, time_limit: float) -> cp_model.CpSolver:
        solver = cp_model.CpSolver()
        solver.parameters.max_time_in_seconds = max(time_limit, 1e-3)
        solver.parameters.num_workers = self.num_workers
        solver.parameters.random_seed = self.seed
        solver.parameters.log_search_progress = self.log
        solver.parameters.catch_sigint_signal = False  # Ctrl-C is the caller's (run_solver), never a result
        return solver

    def search(
        self,
        instance: RoutingInstance,
        remaining: Callable[[], float],
        hint: Sequence[int] | None,
        on_route: Callable[[list[int]], object],
        move: Neighbourhood | None = None,
        differ: bool = False,
        deadline: float | None = None,
    ) -> bool:
        """Solve (re-solving after cuts where the model needs them) while ``remaining() > 0``; every
        route found goes to ``on_route``. With ``move``, only its completions; with ``differ`` too,
        not the removed path itself (then ``hint`` should be None). True when the last solve proved
        its route optimal (within ``move``). False also when there is no such route, or no solution
        within the time. ``ModelTimeout`` when the model cannot be built before ``deadline`` (by
        default ``remaining()`` from now); ``ComponentError`` when CP-SAT calls the model invalid."""
        if deadline is None:
            deadline = time.perf_counter() + remaining()
        built = self.build(instance, move, deadline)
        if move is not None and differ:
            built.forbid_together(move.removed_arcs)
        latest = [list(hint) if hint is not None else None]

        def found(route: list[int]) -> None:
            latest[0] = route
            on_route(route)

        while remaining() > 1e-3:
            if remaining() < built.load_seconds():
                raise ModelTimeout(f"no time left to load the model of {instance.n_wastes} wastes into CP-SAT")
            hint = latest[0]
            built.model.ClearHints()
            if hint is not None:
                built.hint(hint)
            built.on_time()
            callback = _callback_class()(built, found)
            solver = self.make_solver(remaining())
            if move is not None:  # an LNS repair: most of the route is fixed, presolve probing costs more than it saves
                solver.parameters.cp_model_probing_level = 0
            status = run_solver(solver, built.model, callback)
            if callback.error is not None:
                raise callback.error
            if status == cp_model.INFEASIBLE:
                return False  # only with fixed arcs that admit no route (never for a plain instance)
            if status == cp_model.UNKNOWN:
                return False  # the time ran out before a solution (a short LNS slice, a large model)
            if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
                why = built.model.Validate() or solver.SolutionInfo() or "no reason given"
                raise ComponentError(
                    f"{self.label}: CP-SAT answered {solver.StatusName(status)} for the model of "
                    f"{instance.name} ({why}); a bug in the model, not in the instance"
                )
            route = built.decode(solver.Value)
            if route is not None:
                found(route)
                return status == cp_model.OPTIMAL
            if built.cuts(solver.Value) == 0:
                raise AssertionError("the model returned an assignment that is no route and adds no cut")
        return False


class ThesisSearchPlanner(CpSatPlanner):
    """A thesis model (flow or automaton) whose decision strategy CP-SAT follows alone (``search=thesis``)
    or not at all (``search=portfolio``); ``build`` gives the model the strategy where ``thesis_search``."""

    model_name: str  # the label of the thesis' search; the portfolio variant's adds [portfolio]

    def __init__(self, num_workers: int, resolution: float, log: bool, search: str, rng: np.random.Generator):
        super().__init__(num_workers, resolution, log, rng)
        self.search_kind = search  # checked by ThesisSearchConfig

    @property
    def thesis_search(self) -> bool:
        return self.search_kind == "thesis"

    @property
    def label(self) -> str:  # the variant is named in every table: cpsat_flow, cpsat_flow[portfolio]
        return self.model_name if self.thesis_search else f"{self.model_name}[{self.search_kind}]"

    def describe(self) -> dict:
        return {**super().describe(), "search": self.search_kind}

    def make_solver(self, time_limit: float) -> cp_model.CpSolver:
        solver = super().make_solver(time_limit)
        if self.thesis_search:  # every decision from the model's strategy, none from CP-SAT's heuristics
            solver.parameters.search_branching = cp_model.FIXED_SEARCH
        return solver
