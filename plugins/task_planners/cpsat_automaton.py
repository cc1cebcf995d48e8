"""The thesis' finite-state-automaton model (3.2.2, eq. 3.13-3.22) in CP-SAT.

Positions ``i = 0..N-1`` with ``N = 2K + 1`` (the longest route: I, then waste and collector
alternately). ``Node[0]`` is the start; ``Node[i]`` for ``i >= 1`` takes ``0`` (the absorbing dummy
vertex), ``1..K`` (wastes) or ``K+1..K+L`` (collectors) — the matrix indices of framework.routing.
``Cap[i]`` is the load after ``Node[i]``, ``Cost[i]`` the cost of the arc leaving it.

* occurrence (3.15): a global cardinality over ``Node`` — each waste exactly once, the dummy ``D``
  times — posted through one indicator Boolean per (position, value), as CP-SAT has no gcc;
* redundant (3.16-3.17): ``Node[N-1-D] > 0`` (an element constraint) and ``D <= N - MinPathLength``;
* link (3.19-3.20) and capa (3.21-3.22): table constraints over ``(Node[i], Cost[i], Node[i+1])``
  and ``(Cap[i], Node[i+1], Cap[i+1])``;
* search: the greedy route as the first solution (a complete hint) and the thesis' min-dom variable
  choice over ``Node`` with values in order (wastes before collectors); ``fixed_search`` makes CP-SAT
  follow that strategy alone instead of its portfolio.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ortools.sat.python import cp_model

from framework.routing import RoutingInstance
from plugins.task_planners.common import END
from plugins.task_planners.cpsat_base import Arc, BuiltModel, CpSatPlanner, ValueFn


class AutomatonModel(BuiltModel):
    def __init__(self, instance: RoutingInstance, resolution: float, fixed_arcs: Sequence[Arc]):
        super().__init__(instance, resolution)
        m, c = self.model, self.cost
        k, n_col, cap = instance.n_wastes, instance.n_collectors, instance.cap
        self.k, self.n = k, 2 * k + 1
        N, V = self.n, k + n_col  # values 0..V
        wastes, collectors = range(1, k + 1), range(k + 1, V + 1)
        top = int(c.max())

        self.node = [m.NewConstant(0)] + [m.NewIntVar(0, V, f"node{i}") for i in range(1, N)]
        m.Add(self.node[1] >= 1)
        m.Add(self.node[1] <= k)
        self.cap = [m.NewConstant(0)] + [m.NewIntVar(0, min(cap, k), f"cap{i}") for i in range(1, N)]
        self.cost_var = [m.NewIntVar(0, top, f"cost{i}") for i in range(N - 1)] + [m.NewConstant(0)]
        m.AddElement(self.node[1], [0, *(int(c[0, w]) for w in range(1, V + 1))], self.cost_var[0])

        link = [(p, int(c[p, r]), r) for p in wastes for r in range(1, V + 1) if r != p]
        link += [(p, int(c[p, r]), r) for p in collectors for r in wastes]
        link += [(p, 0, 0) for p in (0, *collectors)]
        for i in range(1, N - 1):
            m.AddAllowedAssignments([self.node[i], self.cost_var[i], self.node[i + 1]], link)
        capa = [(p, q, 0) for p in range(cap + 1) for q in (0, *collectors)]
        capa += [(p, q, p + 1) for p in range(cap) for q in wastes]
        for i in range(N - 1):
            m.AddAllowedAssignments([self.cap[i], self.node[i + 1], self.cap[i + 1]], capa)

        # Occurrence (3.15) through indicators is[i][v] <=> Node[i] == v.
        self.is_ = [None] + [[m.NewBoolVar(f"is{i}_{v}") for v in range(V + 1)] for i in range(1, N)]
        for i in range(1, N):
            m.AddExactlyOne(self.is_[i])
            for v in range(V + 1):
                m.Add(self.node[i] == v).OnlyEnforceIf(self.is_[i][v])
        for w in wastes:
            m.AddExactlyOne([self.is_[i][w] for i in range(1, N)])
        min_length = 1 + k + -(-k // cap)  # I, every waste, at least ceil(K / cap) collector visits
        self.dummies = m.NewIntVar(0, N - min_length, "D")  # (3.17)
        m.Add(self.dummies == sum(self.is_[i][0] for i in range(1, N)))
        last_index, self.last_node = m.NewIntVar(0, N - 1, "last"), m.NewIntVar(k + 1, V, "last_node")
        m.Add(last_index == N - 1 - self.dummies)
        m.AddElement(last_index, self.node, self.last_node)  # (3.16), and it is a collector

        m.Minimize(sum(self.cost_var))  # (3.18)
        m.AddDecisionStrategy(self.node[1:], cp_model.CHOOSE_MIN_DOMAIN_SIZE, cp_model.SELECT_MIN_VALUE)
        self._fix(fixed_arcs)

    def _fix(self, fixed_arcs: Sequence[Arc]) -> None:
        """Kept arcs as implications between positions ("forbid the other edges", 3.2.3)."""
        m, k, N = self.model, self.k, self.n
        for a, b in fixed_arcs:
            if a == 0:
                m.Add(self.node[1] == b)
            elif b == END:
                m.Add(self.last_node == a)
            elif a <= k:
                for i in range(1, N - 1):
                    m.Add(self.node[i + 1] == b).OnlyEnforceIf(self.is_[i][a])
                m.Add(self.is_[N - 1][a] == 0)
            else:
                for i in range(1, N - 1):
                    m.Add(self.node[i] == a).OnlyEnforceIf(self.is_[i + 1][b])

    def decode(self, value: ValueFn) -> list[int]:
        route = []
        for var in self.node[1:]:
            v = value(var)
            if v == 0:
                break
            route.append(int(v))
        return route

    def hint(self, route: Sequence[int]) -> None:
        m, N = self.model, self.n
        nodes = [0, *route] + [0] * (N - 1 - len(route))
        load = 0
        for i in range(1, N):
            v = nodes[i]
            m.AddHint(self.node[i], v)
            load = load + 1 if 1 <= v <= self.k else 0
            m.AddHint(self.cap[i], load)
            for u, var in enumerate(self.is_[i]):
                m.AddHint(var, u == v)
        for i in range(N - 1):
            nxt = nodes[i + 1]
            m.AddHint(self.cost_var[i], int(self.cost[nodes[i], nxt]) if nxt else 0)
        m.AddHint(self.dummies, N - 1 - len(route))
        m.AddHint(self.last_node, route[-1])


@dataclass
class AutomatonConfig:
    num_workers: int = 1
    seed: int = 0
    resolution: float = 100000.0
    log: bool = False
    fixed_search: bool = False  # follow only the thesis' min-dom search (no CP-SAT portfolio)


class AutomatonPlanner(CpSatPlanner):
    """The thesis' automaton model (eq. 3.13-3.22) in CP-SAT: tables, cardinality, min-dom search."""

    def __init__(self, num_workers: int = 1, seed: int = 0, resolution: float = 100000.0, log: bool = False,
                 fixed_search: bool = False):
        super().__init__(num_workers, seed, resolution, log)
        self.fixed_search = fixed_search

    def build(self, instance: RoutingInstance, fixed_arcs: Sequence[Arc] = ()) -> AutomatonModel:
        return AutomatonModel(instance, self.resolution, fixed_arcs)

    def solver(self, time_limit: float) -> cp_model.CpSolver:
        solver = super().solver(time_limit)
        if self.fixed_search:
            solver.parameters.search_branching = cp_model.FIXED_SEARCH
        return solver
