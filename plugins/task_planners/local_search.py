"""Iterated local search over the order of the wastes, each order costed by an exact split.

A route is an order of the wastes plus the collector visits between them. For a fixed order the
best collector visits follow exactly from a small DP (``split``): between wastes ``u`` and ``v`` the
robot drives directly (if it has room) or through the collector minimising ``d(u, c) + d(c, v)``; it
ends through the collector nearest to the last waste. The search moves on orders alone: 2-opt,
relocation and swap to a local optimum (first improvement), then a random double-bridge kick,
keeping the kicked order when it is no worse (iterated local search). Numba kernels; no proof of
optimality, so it serves as the hint and incumbent of the exact planners on large instances.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numba
import numpy as np

from framework.routing import RoutingInstance


def reload_tables(instance: RoutingInstance):
    """``(start[K], direct[K, K], via[K, K], via_c[K, K], end[K], end_c[K])`` over 0-based wastes."""
    d, k = instance.distance, instance.n_wastes
    W, C = np.arange(1, k + 1), np.arange(k + 1, instance.n_vertices)
    through = d[W][:, C][:, :, None] + d[C][:, W][None, :, :]
    to_c = d[np.ix_(W, C)]
    return (np.ascontiguousarray(d[0, W]), np.ascontiguousarray(d[np.ix_(W, W)]),
            np.ascontiguousarray(through.min(1)), C[through.argmin(1)],
            np.ascontiguousarray(to_c.min(1)), C[to_c.argmin(1)])


@numba.njit(cache=True)
def split_cost(order, start, direct, via, end, cap, f, g):
    """Cost of the best collector visits for this order; ``f``, ``g`` are scratch ``[cap + 1]``."""
    n = order.shape[0]
    f[:] = np.inf
    f[1] = start[order[0]]
    for i in range(1, n):
        a, b = order[i - 1], order[i]
        best = np.inf
        for l in range(1, cap + 1):
            if f[l] < best:
                best = f[l]
        g[:] = np.inf
        g[1] = best + via[a, b]
        for l in range(1, cap):
            if f[l] < np.inf:
                g[l + 1] = f[l] + direct[a, b]
        f[:] = g
    best = np.inf
    for l in range(1, cap + 1):
        if f[l] < best:
            best = f[l]
    return best + end[order[n - 1]]


@numba.njit(cache=True)
def _descend(order, start, direct, via, end, cap):
    """First-improvement 2-opt, relocation and swap until no move improves; returns the cost."""
    n = order.shape[0]
    f, g = np.empty(cap + 1), np.empty(cap + 1)
    trial = order.copy()
    cost = split_cost(order, start, direct, via, end, cap, f, g)
    improved = True
    while improved:
        improved = False
        for i in range(n - 1):           # 2-opt: reverse order[i..j]
            for j in range(i + 1, n):
                trial[:] = order
                trial[i:j + 1] = order[i:j + 1][::-1]
                c = split_cost(trial, start, direct, via, end, cap, f, g)
                if c < cost - 1e-9:
                    order[:] = trial
                    cost, improved = c, True
        for i in range(n):               # relocation: move order[i] to position j
            for j in range(n):
                if i == j:
                    continue
                x = order[i]
                if i < j:
                    trial[:i] = order[:i]
                    trial[i:j] = order[i + 1:j + 1]
                    trial[j] = x
                    trial[j + 1:] = order[j + 1:]
                else:
                    trial[:j] = order[:j]
                    trial[j] = x
                    trial[j + 1:i + 1] = order[j:i]
                    trial[i + 1:] = order[i + 1:]
                c = split_cost(trial, start, direct, via, end, cap, f, g)
                if c < cost - 1e-9:
                    order[:] = trial
                    cost, improved = c, True
        for i in range(n - 1):           # swap
            for j in range(i + 1, n):
                trial[:] = order
                trial[i], trial[j] = order[j], order[i]
                c = split_cost(trial, start, direct, via, end, cap, f, g)
                if c < cost - 1e-9:
                    order[:] = trial
                    cost, improved = c, True
    return cost


def split_route(order: np.ndarray, tables, cap: int) -> list[int]:
    """The route (matrix indices) of an order with its optimal collector visits."""
    start, direct, via, via_c, end, end_c = tables
    n = len(order)
    f = np.full((n, cap + 1), np.inf)
    f[0, 1] = start[order[0]]
    for i in range(1, n):
        a, b = order[i - 1], order[i]
        f[i, 1] = f[i - 1, 1:].min() + via[a, b]
        f[i, 2:] = f[i - 1, 1:cap] + direct[a, b]
    l = int(np.argmin(f[n - 1, 1:])) + 1
    reversed_route = [int(end_c[order[-1]]), int(order[-1]) + 1]
    for i in range(n - 1, 0, -1):
        a = order[i - 1]
        if l == 1:  # arrived through a collector: the predecessor had its best load
            reversed_route.append(int(via_c[a, order[i]]))
            l = int(np.argmin(f[i - 1, 1:])) + 1
        else:
            l -= 1
        reversed_route.append(int(a) + 1)
    return reversed_route[::-1]


def iterated_local_search(instance: RoutingInstance, initial: list[int], deadline: float,
                          on_route: Callable[[list[int]], object], seed: int = 0) -> None:
    """Improve from ``initial`` (a route) until ``time.perf_counter() >= deadline``; every better
    route goes to ``on_route``."""
    k, cap = instance.n_wastes, min(instance.cap, instance.n_wastes)
    if k < 2:
        return
    tables = reload_tables(instance)
    start, direct, via, _, end, _ = tables
    rng = np.random.default_rng(seed)
    order = np.array([v - 1 for v in initial if 1 <= v <= k], dtype=np.int64)
    cost = _descend(order, start, direct, via, end, cap)
    best, best_cost = order.copy(), cost
    on_route(split_route(best, tables, cap))
    while time.perf_counter() < deadline:
        trial = order.copy()
        if k >= 8:  # double bridge: A B C D -> A C B D
            a, b, c = np.sort(rng.choice(np.arange(1, k), 3, replace=False))
            trial = np.concatenate([order[:a], order[b:c], order[a:b], order[c:]])
        else:
            i, j = rng.choice(k, 2, replace=False)
            trial[i], trial[j] = trial[j], trial[i]
        c = _descend(trial, start, direct, via, end, cap)
        if c <= cost + 1e-9:
            order, cost = trial, c
        if c < best_cost - 1e-9:
            best, best_cost = trial.copy(), c
            on_route(split_route(best, tables, cap))
