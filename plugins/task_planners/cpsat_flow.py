"""The thesis' network-flow model (3.2.1, eq. 3.1-3.12) in CP-SAT, with lazy sub-tour elimination.

Binary ``X_e`` per edge of the mixed graph: arcs I -> w, undirected edges {u, v} between wastes,
arcs w -> c and c -> w, arcs c -> D (weight 0). Capacity variables ``C_w`` in ``1..cap`` (3.11) are
tied to the edges by 3.8-3.10. With 3.9-3.10 a chain of wastes numbers its loads monotonically from
the end entered from a collector (3.8), which rules out loops made only of wastes and chains entered
from both ends; what remains are loops through collectors that never meet the start (Fig. 3.3).
Those are cut lazily (3.6-3.7): solve, find the components of the used edges that do not contain I,
add ``sum of edges leaving S1 >= 1`` for each, and solve again from the best route so far.

Search (3.2.1, "Search Procedure"): set to 1 the edge from the path's last vertex to the nearest
waste, else (capacity) to the nearest collector; the alternative branch sets it to 0; branch and
bound on the cost. CP-SAT and Gecode take only static variable orders, so ``thesis_flow_order``
unrolls that rule along the greedy route: on the first descent the solver takes exactly the thesis'
decisions (and finds the greedy plan); after backtracking it keeps the greedy route's order where the
thesis' Choco brancher chose the new path's end.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

from framework.routing import RoutingInstance
from plugins.task_planners.common import END, greedy_route, require_symmetric_wastes
from plugins.task_planners.cpsat_base import (
    Arc,
    BuiltModel,
    Neighbourhood,
    ThesisSearchConfig,
    ThesisSearchPlanner,
    ValueFn,
    cp_model,
)


def flow_edge(a: int, b: int, k: int) -> Arc:
    """The flow model's name of the arc a -> b: an undirected waste edge as ``(min, max)``."""
    return (min(a, b), max(a, b)) if 1 <= a <= k and 1 <= b <= k else (a, b)


def thesis_flow_order(instance: RoutingInstance) -> list[Arc]:
    """Every edge of the flow model (``flow_edge`` names, ``(c, END)`` for c -> D) in the order the
    thesis' search tries them, unrolled along the greedy route (``greedy_route``, the thesis' rule).

    A vertex prefers its nearest waste, then its nearest collector (the start: wastes only; a
    collector: wastes, then D); ties go to the lower index. Walking the greedy path, each vertex adds
    its preferences up to the edge the path takes, so the solver, trying each edge at 1 first and
    skipping those propagation has fixed, rebuilds the greedy path on its first descent; then every
    vertex's remaining edges follow in the same preference, start and wastes before collectors.
    """
    d, k = instance.distance, instance.n_wastes
    wastes, collectors = range(1, k + 1), range(k + 1, instance.n_vertices)

    def preference(u: int) -> list[Arc]:
        near = sorted((w for w in wastes if w != u), key=lambda w: d[u, w])  # stable: ties by index
        if u == 0:
            heads = near
        elif u <= k:
            heads = near + sorted(collectors, key=lambda c: d[u, c])
        else:
            heads = [*near, END]
        return [flow_edge(u, h, k) for h in heads]

    order: dict[Arc, None] = {}
    path = [0, *greedy_route(instance), END]
    for u, nxt in zip(path, path[1:]):
        taken = flow_edge(u, nxt, k)
        for arc in preference(u):
            order.setdefault(arc)
            if arc == taken:
                break
    for u in (0, *wastes, *collectors):
        for arc in preference(u):
            order.setdefault(arc)
    return list(order)


def flow_loops(used: Sequence[tuple[int, int]]) -> list[set[int]]:
    """Vertex sets (wastes and collectors) of the used-edge components that miss the start (0)."""
    parent: dict[int, int] = {}

    def find(v):
        while parent.setdefault(v, v) != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for a, b in used:
        parent[find(a)] = find(b)
    groups = defaultdict(set)
    for v in list(parent):
        groups[find(v)].add(v)
    root = find(0)
    return [g - {END} for r, g in groups.items() if r != root]


def flow_route(k: int, used: Sequence[tuple[int, int]]) -> list[int] | None:
    """The route of a flow solution's used edges, or None while it has isolated loops.

    Every chain of wastes is walked from the end entered from I or a collector (3.8 makes that end
    unique) to its exit collector and becomes one super-arc; an Euler path from I over the
    super-arcs (Hierholzer; every collector is balanced by 3.2) is the route.
    """
    if flow_loops(used):
        return None
    nbr = defaultdict(list)
    for a, b in used:
        if 1 <= a <= k and 1 <= b <= k:
            nbr[a].append(b)
            nbr[b].append(a)
    exit_of = {a: b for a, b in used if 1 <= a <= k and b > k}
    arcs = defaultdict(list)  # I or collector -> [(next collector or END, chain)]
    for a, b in used:
        if (a == 0 or a > k) and 1 <= b <= k:
            chain, prev = [b], None
            while chain[-1] not in exit_of:
                here = chain[-1]
                nxt = next(v for v in nbr[here] if v != prev)
                prev = here
                chain.append(nxt)
            arcs[a].append((exit_of[chain[-1]], chain))
        elif b == END:
            arcs[a].append((END, []))
    stack, path = [(0, [])], []
    while stack:
        v, _ = stack[-1]
        if arcs.get(v):
            stack.append(arcs[v].pop())
        else:
            path.append(stack.pop())
    path.reverse()
    route = []
    for v, chain in path[1:]:
        route += chain
        if v != END:
            route.append(v)
    return route


class FlowModel(BuiltModel):
    def __init__(
        self,
        instance: RoutingInstance,
        resolution: float,
        fixed_arcs: Sequence[Arc],
        deadline: float = float("inf"),
        thesis_search: bool = True,
    ):
        super().__init__(instance, resolution, deadline)
        m, c, k, cap = self.model, self.cost, instance.n_wastes, instance.cap
        require_symmetric_wastes(c, k, "cpsat_flow")
        self.k = k
        W, C = range(1, k + 1), range(k + 1, instance.n_vertices)
        self.start = {w: m.NewBoolVar(f"I_{w}") for w in W}
        self.edge = {(u, v): m.NewBoolVar(f"e{u}_{v}") for u in W for v in W if u < v}
        self.out = {(w, j): m.NewBoolVar(f"o{w}_{j}") for w in W for j in C}
        self.into = {(j, w): m.NewBoolVar(f"i{j}_{w}") for j in C for w in W}
        self.end = {j: m.NewBoolVar(f"D_{j}") for j in C}
        self.load = {w: m.NewIntVar(1, min(cap, k), f"C{w}") for w in W}  # (3.11)

        def incident(w):
            return [x for (u, v), x in self.edge.items() if w in (u, v)]

        m.AddExactlyOne(self.start.values())  # (3.1)
        m.AddExactlyOne(self.end.values())
        for j in C:  # (3.2)
            m.Add(sum(self.into[j, w] for w in W) + self.end[j] == sum(self.out[w, j] for w in W))
        for w in W:
            self.on_time()
            ins = [self.start[w], *(self.into[j, w] for j in C)]
            outs = [self.out[w, j] for j in C]
            m.Add(sum(ins) + sum(outs) + sum(incident(w)) == 2)  # (3.3)
            m.AddAtMostOne(outs)  # (3.4)
            m.AddAtMostOne(ins)  # (3.5)
            for lit in ins:  # (3.8)
                m.Add(self.load[w] == 1).OnlyEnforceIf(lit)
        for (u, v), x in self.edge.items():  # (3.10): |C_u - C_v| = 1
            if v == u + 1:
                self.on_time()
            up = m.NewBoolVar(f"up{u}_{v}")
            m.Add(self.load[v] == self.load[u] + 1).OnlyEnforceIf([x, up])
            m.Add(self.load[u] == self.load[v] + 1).OnlyEnforceIf([x, up.Not()])
        for w in W:  # (3.9): u and v on both sides of w
            for u in W:  # (about K^3 / 2: the bulk of the build)
                self.on_time()
                for v in W:
                    if u < v and w not in (u, v):
                        m.Add(self.load[u] != self.load[v]).OnlyEnforceIf([self._e(u, w), self._e(w, v)])
        self.on_time()
        terms = [(x, c[0, w]) for w, x in self.start.items()] + [(x, c[u, v]) for (u, v), x in self.edge.items()]
        terms += [(x, c[w, j]) for (w, j), x in self.out.items()] + [(x, c[j, w]) for (j, w), x in self.into.items()]
        m.Minimize(cp_model.LinearExpr.WeightedSum([x for x, _ in terms], [int(q) for _, q in terms]))  # (3.12)
        for a, b in fixed_arcs:
            m.Add(self._arc_var(a, b) == 1)
        if thesis_search:  # each edge at 1 first, the alternative 0; loads are left to inference (3.2.1)
            order = [self._arc_var(a, b) for a, b in thesis_flow_order(instance)]
            m.AddDecisionStrategy(order, cp_model.CHOOSE_FIRST, cp_model.SELECT_MAX_VALUE)
        self.on_time()

    def _e(self, u: int, v: int):
        return self.edge[flow_edge(u, v, self.k)]

    def _arc_var(self, a: int, b: int):
        if a == 0:
            return self.start[b]
        if b == END:
            return self.end[a]
        if a <= self.k and b <= self.k:
            return self._e(a, b)
        return self.out[a, b] if a <= self.k else self.into[a, b]

    def arc_used(self, a: int, b: int) -> list[list]:
        return [[self._arc_var(a, b)]]

    def _used(self, value: ValueFn) -> list[tuple[int, int]]:
        """Used edges as ``(a, b)`` (END for D; ``a < b`` for an undirected waste edge)."""
        used = [(0, w, x) for w, x in self.start.items()] + [(u, v, x) for (u, v), x in self.edge.items()]
        used += [(w, j, x) for (w, j), x in self.out.items()] + [(j, w, x) for (j, w), x in self.into.items()]
        used += [(j, END, x) for j, x in self.end.items()]
        return [(a, b) for a, b, x in used if value(x)]

    def cuts(self, value: ValueFn) -> int:
        loops = flow_loops(self._used(value))
        for s1 in loops:  # (3.7): some edge joins S1 to (W ∪ C) \ S1; edges at I and D do not count
            crossing = [x for (u, v), x in self.edge.items() if (u in s1) != (v in s1)]
            crossing += [x for (w, j), x in self.out.items() if (w in s1) != (j in s1)]
            crossing += [x for (j, w), x in self.into.items() if (w in s1) != (j in s1)]
            self.model.AddBoolOr(crossing)
        return len(loops)

    def decode(self, value: ValueFn) -> list[int] | None:
        return flow_route(self.k, self._used(value))

    def hint(self, route: Sequence[int]) -> None:
        m, k = self.model, self.k
        path = [0, *route]
        arcs = {flow_edge(a, b, k) for a, b in zip(path, path[1:])}
        arcs.add((route[-1], END))
        for w, x in self.start.items():
            m.AddHint(x, (0, w) in arcs)
        for key, x in self.edge.items():
            m.AddHint(x, key in arcs)
        for key, x in self.out.items():
            m.AddHint(x, key in arcs)
        for key, x in self.into.items():
            m.AddHint(x, key in arcs)
        for j, x in self.end.items():
            m.AddHint(x, (j, END) in arcs)
        load = 0
        for v in route:
            load = load + 1 if v <= k else 0
            if v <= k:
                m.AddHint(self.load[v], load)


class FlowPlanner(ThesisSearchPlanner):
    """The thesis' network-flow model (eq. 3.1-3.12) in CP-SAT with lazily added sub-tour cuts, searched
    as 3.2.1 states (``thesis_flow_order``) or by CP-SAT's portfolio."""

    model_name, formulation = "cpsat_flow", "flow"

    def build(
        self, instance: RoutingInstance, move: Neighbourhood | None = None, deadline: float = float("inf")
    ) -> FlowModel:
        return FlowModel(instance, self.resolution, move.kept_arcs if move else (), deadline, self.thesis_search)


FlowConfig = ThesisSearchConfig
