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
* search (3.2.2, "Search Procedure"): the greedy route first (the plan's first solution and a complete
  hint), then branch and bound over ``Node`` alone by the thesis' min-dom variable choice with values
  in the problem's order (wastes before collectors; the dummy 0 first, which the occurrence constraint
  refutes until every waste is placed), CP-SAT following only that strategy (``search=thesis``, its
  restarts included); ``search=portfolio`` leaves the search to CP-SAT.
"""

from __future__ import annotations

from collections.abc import Sequence

from framework.routing import RoutingInstance
from plugins.task_planners.common import END
from plugins.task_planners.cpsat_base import (
    TABLE_LOAD_SECONDS_PER_ROW,
    BuiltModel,
    Neighbourhood,
    ThesisSearchConfig,
    ThesisSearchPlanner,
    ValueFn,
    cp_model,
)


def link_table(cost, k: int, n_collectors: int) -> list[tuple[int, int, int]]:
    """(3.19): ``(p, q, r)`` where an arc p -> r costs q; the dummy 0 is entered from a collector and absorbs."""
    V = k + n_collectors
    wastes, collectors = range(1, k + 1), range(k + 1, V + 1)
    link = [(p, int(cost[p, r]), r) for p in wastes for r in range(1, V + 1) if r != p]
    link += [(p, int(cost[p, r]), r) for p in collectors for r in wastes]
    return link + [(p, 0, 0) for p in (0, *collectors)]


def capa_table(k: int, n_collectors: int, cap: int) -> list[tuple[int, int, int]]:
    """(3.21): ``(p, q, r)``: a collector or the dummy q empties the robot, a waste adds one."""
    empties = (0, *range(k + 1, k + n_collectors + 1))
    return [(p, q, 0) for p in range(cap + 1) for q in empties] + [
        (p, q, p + 1) for p in range(cap) for q in range(1, k + 1)
    ]


def min_path_length(k: int, cap: int) -> int:
    """I, every waste, and at least ceil(K / cap) collector visits (used by 3.17)."""
    return 1 + k + -(-k // cap)


def add_min_dom_search(model, nodes) -> None:
    """The thesis' automaton search (3.2.2): the Node variable of the smallest domain first, its smallest value first."""
    model.AddDecisionStrategy(nodes, cp_model.CHOOSE_MIN_DOMAIN_SIZE, cp_model.SELECT_MIN_VALUE)


class AutomatonModel(BuiltModel):
    def __init__(
        self, instance: RoutingInstance, resolution: float, deadline: float = float("inf"), thesis_search: bool = True
    ):
        super().__init__(instance, resolution, deadline)
        m, c = self.model, self.cost
        k, n_col = instance.n_wastes, instance.n_collectors
        cap = min(instance.cap, k)  # a load above K never occurs; keeps the capa table K-sized
        self.k, self.n = k, 2 * k + 1
        N, V = self.n, k + n_col  # values 0..V
        wastes = range(1, k + 1)
        top = int(c.max())

        self.node = [m.NewConstant(0)] + [m.NewIntVar(0, V, f"node{i}") for i in range(1, N)]
        m.Add(self.node[1] >= 1)
        m.Add(self.node[1] <= k)
        self.cap = [m.NewConstant(0)] + [m.NewIntVar(0, min(cap, k), f"cap{i}") for i in range(1, N)]
        self.cost_var = [m.NewIntVar(0, top, f"cost{i}") for i in range(N - 1)] + [m.NewConstant(0)]
        m.AddElement(self.node[1], [0, *(int(c[0, w]) for w in range(1, V + 1))], self.cost_var[0])

        link, capa = link_table(c, k, n_col), capa_table(k, n_col, cap)
        self.table_rows = (N - 2) * len(link) + (N - 1) * len(capa)
        self.on_time()
        for i in range(1, N - 1):
            m.AddAllowedAssignments([self.node[i], self.cost_var[i], self.node[i + 1]], link)
            self.on_time()
        for i in range(N - 1):
            m.AddAllowedAssignments([self.cap[i], self.node[i + 1], self.cap[i + 1]], capa)

        # Occurrence (3.15) through indicators is[i][v] <=> Node[i] == v.
        self.is_ = [None] + [[m.NewBoolVar(f"is{i}_{v}") for v in range(V + 1)] for i in range(1, N)]
        for i in range(1, N):
            self.on_time()
            m.AddExactlyOne(self.is_[i])
            for v in range(V + 1):
                m.Add(self.node[i] == v).OnlyEnforceIf(self.is_[i][v])
        for w in wastes:
            m.AddExactlyOne([self.is_[i][w] for i in range(1, N)])
        self.dummies = m.NewIntVar(0, N - min_path_length(k, cap), "D")  # (3.17)
        m.Add(self.dummies == sum(self.is_[i][0] for i in range(1, N)))
        self.last_index = last_index = m.NewIntVar(0, N - 1, "last")
        self.last_node = m.NewIntVar(k + 1, V, "last_node")
        m.Add(last_index == N - 1 - self.dummies)
        m.AddElement(last_index, self.node, self.last_node)  # (3.16), and it is a collector

        m.Minimize(cp_model.LinearExpr.Sum(self.cost_var))  # (3.18)
        if thesis_search:
            add_min_dom_search(m, self.node[1:])
        self.on_time()

    def arc_used(self, a: int, b: int) -> list[list]:
        N = self.n
        if a == 0:
            return [[self.is_[1][b]]]
        if b == END:
            return [[self.is_[i][a], self.is_[i + 1][0]] for i in range(1, N - 1)] + [[self.is_[N - 1][a]]]
        return [[self.is_[i][a], self.is_[i + 1][b]] for i in range(1, N - 1)]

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
        m.AddHint(self.last_index, len(route))


DUMMY, TARGET = -1, -2  # window-model values besides matrix indices (0 is the start there)


class WindowModel(BuiltModel):
    """The automaton model of one LNS gap (3.2.3): the route outside the gap is fixed, so only the
    path from the vertex before the gap (``Node[0]``, fixed) to the vertex after it (``TARGET``) is
    modelled, over the gap's wastes and every collector, with the same link / capa / occurrence
    structure and the load the fixed parts impose at both ends. Far smaller than the whole model.
    """

    def __init__(
        self,
        instance: RoutingInstance,
        resolution: float,
        move: Neighbourhood,
        deadline: float = float("inf"),
        thesis_search: bool = True,
    ):
        super().__init__(instance, resolution, deadline)
        m, c, k = self.model, self.cost, instance.n_wastes
        cap = min(instance.cap, k)
        self.move, self.k = move, k
        prefix, suffix = move.prefix, move.suffix
        p, s = prefix[-1], suffix[0]
        gap = move.path[move.cut + 1 : move.cut + move.length]
        R = [v for v in gap if 1 <= v <= k]
        C = list(range(k + 1, instance.n_vertices))
        load = 0
        for v in prefix[1:]:
            load = load + 1 if v <= k else 0
        room = cap  # load the robot may carry on arriving at s, given the suffix's first trip
        if s != END and s <= k:
            room = cap - next((i for i, v in enumerate(suffix) if v > k or v == END), len(suffix)) + 1

        def arcs_from(a):
            if a == 0:
                out = [(b, int(c[0, b])) for b in R] + ([(TARGET, int(c[0, s]))] if 1 <= s <= k else [])
            elif a <= k:
                out = [(b, int(c[a, b])) for b in R + C if b != a] + ([(TARGET, int(c[a, s]))] if s != END else [])
            else:
                out = [(b, int(c[a, b])) for b in R]
                out += [(TARGET, int(c[a, s]))] if s != END and s <= k else [(TARGET, 0)] if s == END else []
            return out

        sources = [p, *R, *C]
        link = [(a, q, b) for a in sources for b, q in arcs_from(a)] + [(TARGET, 0, DUMMY), (DUMMY, 0, DUMMY)]
        values = [*R, *C, TARGET, DUMMY]
        capa = [(l, v, l + 1) for l in range(cap) for v in R]
        capa += [(l, v, 0) for l in range(cap + 1) for v in [*C, DUMMY]]
        capa += (
            [(l, TARGET, l + 1) for l in range(room)]
            if s != END and s <= k
            else [(l, TARGET, 0) for l in range(cap + 1)]
        )
        M = 2 * len(R) + 2
        self.table_rows = M * (len(link) + len(capa))
        top = int(c.max())
        self.node = [m.NewConstant(p)] + [
            m.NewIntVarFromDomain(cp_model.Domain.FromValues(values), f"n{j}") for j in range(1, M + 1)
        ]
        self.load = [m.NewConstant(load)] + [m.NewIntVar(0, cap, f"l{j}") for j in range(1, M + 1)]
        self.cost_var = [m.NewIntVar(0, top, f"q{j}") for j in range(M)]
        for j in range(M):
            self.on_time()
            m.AddAllowedAssignments([self.node[j], self.cost_var[j], self.node[j + 1]], link)
            m.AddAllowedAssignments([self.load[j], self.node[j + 1], self.load[j + 1]], capa)
        self.values = values
        self.is_ = [None] + [{v: m.NewBoolVar(f"is{j}_{v}") for v in values} for j in range(1, M + 1)]
        for j in range(1, M + 1):
            m.AddExactlyOne(self.is_[j].values())
            for v, lit in self.is_[j].items():
                m.Add(self.node[j] == v).OnlyEnforceIf(lit)
        for v in [*R, TARGET]:
            m.AddExactlyOne([self.is_[j][v] for j in range(1, M + 1)])
        m.Minimize(cp_model.LinearExpr.Sum(self.cost_var))
        if thesis_search:
            add_min_dom_search(m, self.node[1:])
        self.gap_s = s
        self.on_time()

    def _inner(self, value: ValueFn) -> list[int]:
        out = []
        for var in self.node[1:]:
            v = value(var)
            if v == TARGET:
                break
            out.append(int(v))
        return out

    def decode(self, value: ValueFn) -> list[int]:
        return [*self.move.prefix[1:], *self._inner(value), *(v for v in self.move.suffix if v != END)]

    def hint(self, route: Sequence[int]) -> None:
        move = self.move
        if list(route) != list(move.route):
            return  # only the move's own route is a completion we can spell out
        inner = move.path[move.cut + 1 : move.cut + move.length]
        nodes = [move.prefix[-1], *inner, TARGET] + [DUMMY] * (len(self.node) - len(inner) - 2)
        for j in range(1, len(self.node)):
            self.model.AddHint(self.node[j], nodes[j])

    def arc_used(self, a: int, b: int) -> list[list]:
        M = len(self.node) - 1
        heads = [b] + ([TARGET] if b == self.gap_s or (b == END and self.gap_s == END) else [])
        heads = [h for h in heads if h in self.values]
        out = []
        if a == self.move.prefix[-1]:
            out += [[self.is_[1][h]] for h in heads]
        if a in self.values:
            out += [[self.is_[j][a], self.is_[j + 1][h]] for j in range(1, M) for h in heads]
        return out


class AutomatonPlanner(ThesisSearchPlanner):
    """The thesis' automaton model (eq. 3.13-3.22) in CP-SAT: tables, cardinality, min-dom search."""

    model_name, formulation = "cpsat_automaton", "automaton"

    def improve(self, instance: RoutingInstance, recorder, time_limit: float) -> bool:
        # CP-SAT expands the 2K link tables (about (K+L)^2 rows each) before it can be interrupted:
        # about 100+5 wastes take 30-45 s there. Where that alone would overrun the limit, keep greedy.
        rows = 2 * instance.n_wastes * (instance.n_wastes + instance.n_collectors) ** 2
        if rows * TABLE_LOAD_SECONDS_PER_ROW > recorder.remaining(time_limit):
            recorder.note(
                f"{self.label}: loading its {rows:.3g} table rows would take about "
                f"{rows * TABLE_LOAD_SECONDS_PER_ROW:.0f} s, more than the time limit of {time_limit:g} s; "
                "the model was not built (the plan is the incumbent)"
            )
            return False
        return super().improve(instance, recorder, time_limit)

    def build(
        self, instance: RoutingInstance, move: Neighbourhood | None = None, deadline: float = float("inf")
    ) -> BuiltModel:
        if move is None:
            return AutomatonModel(instance, self.resolution, deadline, self.thesis_search)
        return WindowModel(instance, self.resolution, move, deadline, self.thesis_search)


AutomatonConfig = ThesisSearchConfig
