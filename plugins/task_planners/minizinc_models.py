"""The thesis' two models in MiniZinc (``flow.mzn``, ``automaton.mzn`` beside this file), solved by Gecode.

Branch and bound as in the thesis: the greedy plan first, then ``obj < ub`` with ``ub`` its cost,
every intermediate solution of the solver recorded. The flow model's sub-tour cuts are data: after
a solve whose solutions had isolated loops, the loops become cuts and the model is solved again
below the best route so far. An UNSATISFIABLE answer below the incumbent proves it optimal.
Each model carries its section's search as an annotation: ``flow.mzn`` tries each edge at 1 first in
``cpsat_flow.thesis_flow_order`` (3.2.1: nearest waste, else nearest collector, unrolled along the
greedy route), ``automaton.mzn`` branches on ``Node`` by min-dom with values in order (3.2.2).
Each MiniZinc call costs about 0.1 s of compilation; these planners are for comparison, not speed.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import shutil
import signal
import threading
import warnings
from abc import abstractmethod
from dataclasses import dataclass
from datetime import timedelta
from pathlib import Path

import numpy as np

from framework.errors import UserError
from framework.routing import RoutingInstance
from plugins.task_planners.anytime import AnytimeRecorder, integer_distances
from plugins.task_planners.common import END, AnytimePlanner, check_resolution, require_symmetric_wastes
from plugins.task_planners.cpsat_automaton import capa_table, link_table, min_path_length
from plugins.task_planners.cpsat_flow import flow_loops, flow_route, thesis_flow_order

HERE = Path(__file__).resolve().parent
MISSING = (
    "MiniZinc is not installed (no `minizinc` executable on PATH): run `sudo apt-get install minizinc` "
    "(Gecode comes with it); the CP-SAT planners (cpsat_flow, cpsat_automaton, cpsat_circuit) work without it"
)


def gecode():
    """The Gecode solver of the MiniZinc installation, or ``UserError`` saying how to install it."""
    if shutil.which("minizinc") is None:
        raise UserError(MISSING)
    import minizinc

    try:
        return minizinc.Solver.lookup("gecode")
    except (LookupError, minizinc.error.MiniZincError) as error:
        raise UserError(f"MiniZinc has no Gecode solver ({error}): run `sudo apt-get install minizinc`") from None


class _TrackedDriver:
    """MiniZinc's driver, remembering the processes it starts, so that none outlives the solve."""

    @classmethod
    def wrapping(cls, driver):
        import minizinc

        tracked_cls = type("TrackedDriver", (cls, type(driver)), {})
        tracked = tracked_cls.__new__(tracked_cls)
        tracked.__dict__.update(driver.__dict__)  # no second `minizinc --version` call
        tracked.processes = []
        assert isinstance(tracked, minizinc.Driver)
        return tracked

    async def _create_process(self, args, solver=None):
        process = await super()._create_process(args, solver=solver)
        self.processes.append(process)
        return process

    def kill_all(self) -> None:
        """SIGTERM to every process still running (MiniZinc then stops its solver process too)."""
        for process in self.processes:
            if process.returncode is None:
                try:
                    process.terminate()
                except ProcessLookupError:
                    pass


@contextlib.contextmanager
def _children_die_with_us(driver: _TrackedDriver):
    """Whatever ends the solve, MiniZinc ends with it: an exception (Ctrl-C's KeyboardInterrupt, whatever
    a signal handler raises) kills its processes before propagating, never returning normally; a
    SIGTERM that would kill this process outright (no handler installed) kills them first, then this
    process as before (the handler restores the default and re-sends the signal)."""
    previous = None
    if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:

        def on_term(signum, frame):
            driver.kill_all()
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)

        previous = signal.signal(signal.SIGTERM, on_term)
    try:
        yield
    finally:
        driver.kill_all()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


@dataclass
class MiniZincConfig:
    resolution: float = 100000.0  # the longest arc in integer units


class MiniZincPlanner(AnytimePlanner):
    """A MiniZinc model solved by Gecode, anytime from the greedy plan."""

    model_file: str
    family, backend, exact = "cp", "gecode", True

    def __init__(self, resolution: float):
        self.resolution = check_resolution(resolution)

    @abstractmethod
    def data(self, instance: RoutingInstance, cost: np.ndarray) -> dict:
        """The model's data besides ``ub``."""

    @abstractmethod
    def decode(self, instance: RoutingInstance, solution) -> list[int] | None:
        """A route from one solution, or None (a flow solution with loops; its cuts are kept)."""

    def extra_rounds(self) -> bool:
        """True when rejected solutions added cuts, so another solve may find a route."""
        return False

    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        import minizinc

        solver = gecode()
        cost, _ = integer_distances(instance, self.resolution)
        model = minizinc.Model(HERE / self.model_file)
        self.reset()
        while recorder.remaining(time_limit) > 0.05:
            best = recorder.best_indices()
            ub = int(sum(cost[a, b] for a, b in zip([0, *best], best)))
            driver = _TrackedDriver.wrapping(minizinc.default_driver)
            mzn = minizinc.Instance(solver, model, driver)
            for key, value in {**self.data(instance, cost), "ub": ub}.items():
                mzn[key] = value
            if recorder.remaining(time_limit) <= 0.05:
                recorder.note(
                    f"{self.label}: the MiniZinc data could not be prepared within the time limit of "
                    f"{time_limit:g} s (the plan is the incumbent)"
                )
                return False
            with warnings.catch_warnings(), _children_die_with_us(driver):
                # Gecode's bundled globals trigger "overrides a global constraint" warnings: harmless.
                warnings.filterwarnings("ignore", message=".*overrides a global constraint.*")
                status = asyncio.run(self._run(instance, mzn, recorder, recorder.remaining(time_limit)))
            if status == minizinc.Status.UNSATISFIABLE:
                return True  # no route below the incumbent (cuts only remove non-routes)
            if status == minizinc.Status.OPTIMAL_SOLUTION and not self.extra_rounds():
                return True
            if not self.extra_rounds():
                return False
        return False

    async def _run(self, instance, mzn, recorder, seconds):
        status = None
        async for result in mzn.solutions(time_limit=timedelta(seconds=seconds), intermediate_solutions=True):
            status = result.status
            if result.solution is not None:
                route = self.decode(instance, result.solution)
                if route is not None:
                    recorder.offer(route)
        return status

    def reset(self) -> None:
        pass


def flow_layout(k: int, n_collectors: int) -> list[tuple[int, int]]:
    """The edges of ``flow.mzn``'s array ``X`` in its order (``cpsat_flow.flow_edge`` names)."""
    wastes, collectors = range(1, k + 1), range(k + 1, k + n_collectors + 1)
    return (
        [(0, w) for w in wastes]
        + [(u, v) for u in wastes for v in wastes if u < v]
        + [(w, c) for w in wastes for c in collectors]
        + [(c, w) for c in collectors for w in wastes]
        + [(c, END) for c in collectors]
    )


class MiniZincFlowPlanner(MiniZincPlanner):
    """The network-flow model (eq. 3.1-3.12) in MiniZinc/Gecode, sub-tour cuts added lazily."""

    model_file = "flow.mzn"
    label, formulation = "minizinc_flow", "flow"

    def reset(self) -> None:
        self.cuts: list[set[int]] = []
        self.new_cuts = False

    def data(self, instance, cost):
        require_symmetric_wastes(cost, instance.n_wastes, "minizinc_flow")
        self.new_cuts = False
        n = instance.n_vertices
        position = {arc: j for j, arc in enumerate(flow_layout(instance.n_wastes, instance.n_collectors), 1)}
        return {
            "K": instance.n_wastes,
            "L": instance.n_collectors,
            "cap": min(instance.cap, instance.n_wastes),
            "d": [[int(cost[a, b]) for b in range(n)] for a in range(n)],
            "n_cuts": len(self.cuts),
            "cuts": [set(c) for c in self.cuts],
            "order": [position[arc] for arc in thesis_flow_order(instance)],
        }

    def decode(self, instance, sol):
        k, L = instance.n_wastes, instance.n_collectors
        used = [(0, w + 1) for w in range(k) if sol.s[w]]
        used += [(u + 1, v + 1) for u in range(k) for v in range(k) if u < v and sol.e[u][v]]
        used += [(w + 1, k + 1 + c) for w in range(k) for c in range(L) if sol.o[w][c]]
        used += [(k + 1 + c, w + 1) for c in range(L) for w in range(k) if sol.i[c][w]]
        used += [(k + 1 + c, END) for c in range(L) if sol.z[c]]
        loops = flow_loops(used)
        if loops:
            for loop in loops:
                if loop not in self.cuts:
                    self.cuts.append(loop)
                    self.new_cuts = True
            return None
        return flow_route(k, used)

    def extra_rounds(self) -> bool:
        return self.new_cuts


class MiniZincAutomatonPlanner(MiniZincPlanner):
    """The automaton model (eq. 3.13-3.22) in MiniZinc/Gecode: global_cardinality, table, regular."""

    model_file = "automaton.mzn"
    label, formulation = "minizinc_automaton", "automaton"

    def data(self, instance, cost):
        k, L = instance.n_wastes, instance.n_collectors
        cap = min(instance.cap, k)  # a load above K never occurs; keeps the capa table K-sized
        return {
            "K": k,
            "L": L,
            "cap": cap,
            "min_length": min_path_length(k, cap),
            "d_start": [int(cost[0, w]) for w in range(1, k + 1)],
            "top": int(cost.max()),
            "link": [list(t) for t in link_table(cost, k, L)],
            "capa": [list(t) for t in capa_table(k, L, cap)],
        }

    def decode(self, instance, sol):
        nodes = [int(v) for v in sol.node]
        return nodes[: nodes.index(0)] if 0 in nodes else nodes  # the route ends where the dummies begin
