"""Exact dynamic program over subsets: the oracle of the tests (small instances only).

State ``(S, j, l)``: the wastes ``S`` are collected, the robot stands at waste ``j`` carrying ``l``
wastes. From there it goes to an uncollected waste ``k`` directly (``l < cap``, load ``l + 1``) or via
the collector that minimises ``d(j, c) + d(c, k)`` (load 1); it ends via the collector nearest to the
last waste. Visiting two collectors in a row never helps (there is no arc between collectors), so
this enumerates every route. Time ``O(2^K K^2 cap)``, memory ``2^K K cap`` float64.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numba
import numpy as np

from framework.errors import UserError
from framework.routing import RoutingInstance
from framework.schema import bounded
from plugins.task_planners.anytime import AnytimeRecorder
from plugins.task_planners.common import AnytimePlanner
from plugins.task_planners.local_search import reload_tables


@numba.njit(cache=True)
def _fill(f, s_from, s_to, direct, via, min_in, min_end, bound):
    """Expand the subsets ``s_from <= S < s_to`` of ``f[S, j, l-1]`` (every transition goes to a
    larger subset, so ranges in increasing order make the whole DP); states whose cost plus a lower
    bound on the rest reaches ``bound`` are not expanded (the bound is each uncollected waste's
    cheapest way in, plus the cheapest end), nor is a state dominated by the same ``(S, j)`` with a
    smaller load."""
    k, cap = f.shape[1], f.shape[2]
    total_in = 0.0
    for j in range(k):
        total_in += min_in[j]
    for s in range(s_from, s_to):
        rest = total_in
        for n in range(k):
            if (s >> n) & 1:
                rest -= min_in[n]
        for j in range(k):
            if not (s >> j) & 1:
                continue
            best_lower = np.inf
            for l in range(cap):
                v = f[s, j, l]
                if v >= best_lower or v + rest + min_end >= bound:
                    continue
                best_lower = v
                for n in range(k):
                    if (s >> n) & 1:
                        continue
                    t = s | (1 << n)
                    if l + 1 < cap:
                        c = v + direct[j, n]
                        if c < f[t, n, l + 1]:
                            f[t, n, l + 1] = c
                    c = v + via[j, n]
                    if c < f[t, n, 0]:
                        f[t, n, 0] = c


class DpTimeout(Exception):
    """The DP did not finish before its deadline."""


#: Transitions (state x next waste) per slice of the compiled fill between two looks at the clock.
SLICE_TRANSITIONS = 2_000_000
#: Seconds to allocate and fill one state (8 bytes; page faults included), which nothing can interrupt:
#: measured 1.2e-8 (2e7 states 0.27 s, 1e8 states 1.2 s).
ALLOC_SECONDS_PER_STATE = 1.2e-8
#: The largest ``max_states`` a config may set (a bound on the table, 8 bytes a state; not allocated up front).
MAX_STATES = 1e10


def dp_route(
    instance: RoutingInstance, max_states: float, bound: float = np.inf, deadline: float = np.inf
) -> list[int] | None:
    """An optimal route (matrix indices); ``UserError`` when ``2^K K cap`` exceeds ``max_states``.

    With a finite ``bound`` (the cost of a known route, slightly inflated), states that cannot lead
    below it are pruned: the result is an optimal route if one costs less than ``bound``, else None.
    ``DpTimeout`` once ``time.perf_counter()`` passes ``deadline`` (checked every few milliseconds).
    """
    k, cap = instance.n_wastes, instance.cap
    cap = min(cap, k)  # a load above K never occurs
    states = (1 << k) * k * cap
    if states > max_states:
        raise UserError(
            f"dp: {k} wastes with cap {cap} need {states:.3g} states (> max_states={max_states:.3g}); "
            "use an anytime planner such as cpsat_circuit for instances this large"
        )
    wastes = np.arange(1, k + 1)
    start, direct, via, via_c, end, end_c = reload_tables(instance)
    min_in = np.minimum(
        np.minimum(
            np.where(np.eye(k, dtype=bool), np.inf, direct).min(0), np.where(np.eye(k, dtype=bool), np.inf, via).min(0)
        ),
        start,
    )
    if time.perf_counter() + states * ALLOC_SECONDS_PER_STATE > deadline:
        raise DpTimeout  # the table alone could not be allocated in time
    f = np.full((1 << k, k, cap), np.inf)
    for j in range(k):
        f[1 << j, j, 0] = start[j]
    step = max(1, SLICE_TRANSITIONS // (k * k * cap))
    for s_from in range(1, 1 << k, step):
        if time.perf_counter() > deadline:
            raise DpTimeout
        _fill(f, s_from, min(s_from + step, 1 << k), direct, via, min_in, float(end.min()), float(bound))

    full = (1 << k) - 1
    totals = f[full] + end[:, None]
    j, l = np.unravel_index(int(np.argmin(totals)), totals.shape)
    if not totals[j, l] < bound:
        return None
    reversed_route = [int(end_c[j]), int(wastes[j])]
    s, value = full, f[full, j, l]
    while s != 1 << j:  # walk back: the predecessor whose value plus the arc equals this value exactly
        prev = s & ~(1 << j)
        found = False
        for i in range(k):
            if not (prev >> i) & 1:
                continue
            if l > 0 and f[prev, i, l - 1] + direct[i, j] == value:
                s, j, l, value, found = prev, i, l - 1, f[prev, i, l - 1], True
                reversed_route.append(int(wastes[i]))
                break
            if l == 0:
                lp = int(np.argmax(f[prev, i] + via[i, j] == value)) if (f[prev, i] + via[i, j] == value).any() else -1
                if lp >= 0:
                    reversed_route.extend([int(via_c[i, j]), int(wastes[i])])
                    s, j, l, value, found = prev, i, lp, f[prev, i, lp], True
                    break
        assert found, "dp back-tracking lost the optimal route"
    return reversed_route[::-1]


@dataclass
class DpConfig:
    max_states: float = bounded(2e7, ge=0, le=MAX_STATES)  # 2^K * K * cap; 2e7 states are 160 MB


class DpPlanner(AnytimePlanner):
    """Exact subset DP (numba): optimal for small instances; the greedy plan if it cannot finish in time."""

    label, family, backend, exact = "dp", "dp", "numba", True

    def __init__(self, config: DpConfig):
        self.config = config
        self.max_states = config.max_states

    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        try:
            route = dp_route(instance, self.max_states, deadline=recorder.deadline(time_limit))
        except DpTimeout:
            recorder.note(
                f"dp: the subset DP did not finish within the time limit of {time_limit:g} s "
                "(the plan is the greedy one)"
            )
            return False
        recorder.offer(route)
        return True
