"""The fastest exact formulation here: a CP-SAT circuit over the wastes with reload arcs.

Between two consecutive wastes the robot either drives directly or empties at the collector that
minimises ``d(u, c) + d(c, v)``; it ends via the collector nearest to its last waste. That choice is
independent of the rest of the route (there are no arcs between collectors), so the problem is one
Hamiltonian circuit over ``{hub} ∪ W`` (the hub is the start and the end) with one extra Boolean per
arc, "via a collector", and a load variable per waste (1 after a reload, +1 after a direct arc). The
circuit constraint removes sub-tours itself, so the model stays small (``K^2`` arcs) and CP-SAT's
LP relaxation of the circuit gives strong bounds.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from framework.routing import RoutingInstance
from plugins.task_planners.common import END
from plugins.task_planners.cpsat_base import (
    Arc,
    BuiltModel,
    CpSatConfig,
    CpSatPlanner,
    Neighbourhood,
    ValueFn,
    cp_model,
)


class CircuitModel(BuiltModel):
    def __init__(
        self, instance: RoutingInstance, resolution: float, fixed_arcs: Sequence[Arc], deadline: float = float("inf")
    ):
        super().__init__(instance, resolution, deadline)
        m, c, k, cap = self.model, self.cost, instance.n_wastes, instance.cap
        self.k = k
        W = range(1, k + 1)
        C = np.arange(k + 1, instance.n_vertices)
        through = c[1 : k + 1, C][:, :, None] + c[C][:, 1 : k + 1][None, :, :]
        self.via_cost, self.via_c = through.min(1), C[through.argmin(1)]  # [u-1, v-1]
        self.end_cost, self.end_c = c[1 : k + 1, C].min(1), C[c[1 : k + 1, C].argmin(1)]

        self.load = {w: m.NewIntVar(1, min(cap, k), f"load{w}") for w in W}
        self.first = {w: m.NewBoolVar(f"first{w}") for w in W}  # hub -> w
        self.last = {w: m.NewBoolVar(f"last{w}") for w in W}  # w -> collector -> end
        self.arc, self.via = {}, {}
        arcs, lits, weights = [], [], []
        for w in W:
            arcs += [(0, w, self.first[w]), (w, 0, self.last[w])]
            m.Add(self.load[w] == 1).OnlyEnforceIf(self.first[w])
            lits += [self.first[w], self.last[w]]
            weights += [int(c[0, w]), int(self.end_cost[w - 1])]
        for u in W:
            self.on_time()
            for v in W:
                if u == v:
                    continue
                x, y = m.NewBoolVar(f"x{u}_{v}"), m.NewBoolVar(f"y{u}_{v}")
                self.arc[u, v], self.via[u, v] = x, y
                arcs.append((u, v, x))
                m.AddImplication(y, x)
                m.Add(self.load[v] == 1).OnlyEnforceIf(y)
                m.Add(self.load[v] == self.load[u] + 1).OnlyEnforceIf([x, y.Not()])
                direct, via = int(c[u, v]), int(self.via_cost[u - 1, v - 1])
                lits += [x, y]
                weights += [direct, via - direct]
        self.on_time()
        m.AddCircuit(arcs)
        # Redundant: at least ceil(K / cap) trips, i.e. that many reloads counting the last one.
        m.Add(cp_model.LinearExpr.Sum(list(self.via.values())) + 1 >= -(-k // cap))
        m.Minimize(cp_model.LinearExpr.WeightedSum(lits, weights))
        self._fix(fixed_arcs)
        self.on_time()

    def _fix(self, fixed_arcs: Sequence[Arc]) -> None:
        k, m = self.k, self.model
        fixed = set(fixed_arcs)
        for a, b in fixed:
            if a == 0:
                m.Add(self.first[b] == 1)
            elif a <= k and 1 <= b <= k:
                m.Add(self.arc[a, b] == 1)
                m.Add(self.via[a, b] == 0)
            elif a <= k:  # waste -> collector: a reload or the end follows a
                m.AddExactlyOne([self.last[a], *(self.via[a, v] for v in range(1, k + 1) if v != a)])
            elif b == END:
                pass  # "ends at a collector" holds for every route of this model
            else:  # collector -> waste: b follows a reload
                m.AddExactlyOne([self.via[u, b] for u in range(1, k + 1) if u != b])

    def arc_used(self, a: int, b: int) -> list[list]:
        k, W = self.k, range(1, self.k + 1)
        if a == 0:
            return [[self.first[b]]]
        if 1 <= a <= k and 1 <= b <= k:
            return [[self.arc[a, b], self.via[a, b].Not()]]
        if b == END:
            return [[self.last[w]] for w in W if self.end_c[w - 1] == a]
        if a <= k:
            out = [[self.last[a]]] if self.end_c[a - 1] == b else []
            return out + [[self.via[a, v]] for v in W if v != a and self.via_c[a - 1, v - 1] == b]
        return [[self.via[u, b]] for u in W if u != b and self.via_c[u - 1, b - 1] == a]

    def decode(self, value: ValueFn) -> list[int]:
        k = self.k
        here = next(w for w in range(1, k + 1) if value(self.first[w]))
        route = [here]
        while not value(self.last[here]):
            nxt = next(v for v in range(1, k + 1) if v != here and value(self.arc[here, v]))
            if value(self.via[here, nxt]):
                route.append(int(self.via_c[here - 1, nxt - 1]))
            route.append(nxt)
            here = nxt
        route.append(int(self.end_c[here - 1]))
        return route

    def hint(self, route: Sequence[int]) -> None:
        k, m = self.k, self.model
        wastes = [v for v in route if v <= k]
        reload_after = {u for u, nxt in zip(route, route[1:]) if u <= k < nxt}
        for w in range(1, k + 1):
            m.AddHint(self.first[w], w == wastes[0])
            m.AddHint(self.last[w], w == wastes[-1])
        succ = dict(zip(wastes, wastes[1:]))
        load = 0
        for w in wastes:
            load = load + 1
            m.AddHint(self.load[w], load)
            if w in reload_after:
                load = 0
        for (u, v), x in self.arc.items():
            m.AddHint(x, succ.get(u) == v)
            m.AddHint(self.via[u, v], succ.get(u) == v and u in reload_after)


class CircuitPlanner(CpSatPlanner):
    """CP-SAT circuit over the wastes with best-collector reload arcs; exact, anytime (fastest exact)."""

    label, formulation = "cpsat_circuit", "circuit"

    def build(
        self, instance: RoutingInstance, move: Neighbourhood | None = None, deadline: float = float("inf")
    ) -> CircuitModel:
        return CircuitModel(instance, self.resolution, move.kept_arcs if move else (), deadline)


CircuitConfig = CpSatConfig
