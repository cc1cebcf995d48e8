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
    return (
        np.ascontiguousarray(d[0, W]),
        np.ascontiguousarray(d[np.ix_(W, W)]),
        np.ascontiguousarray(through.min(1)),
        C[through.argmin(1)],
        np.ascontiguousarray(to_c.min(1)),
        C[to_c.argmin(1)],
    )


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
def _trial_of(order, trial, phase, i, j):
    """``trial`` = ``order`` with move ``(phase, i, j)``: 0 2-opt reverses ``order[i..j]``, 1 moves
    ``order[i]`` to position ``j``, 2 swaps ``order[i]`` and ``order[j]``."""
    n = order.shape[0]
    trial[:] = order
    if phase == 0:
        trial[i : j + 1] = order[i : j + 1][::-1]
    elif phase == 1:
        x = order[i]
        if i < j:
            trial[i:j] = order[i + 1 : j + 1]
            trial[j] = x
        else:
            trial[j] = x
            trial[j + 1 : i + 1] = order[j:i]
    else:
        trial[i], trial[j] = order[j], order[i]
    return n


@numba.njit(cache=True)
def _descend_some(order, start, direct, via, end, cap, state, cost, budget):
    """At most ``budget`` moves of the first-improvement descent (2-opt, relocation, swap, cyclically),
    resumed at ``state = [phase, i, j, clean]`` (``clean``: moves tried since the last improvement)
    with ``cost[0]`` the cost of ``order``; both are updated. True once a whole cycle of moves found
    no improvement (a local optimum). The moves tried do not depend on how the budget is split."""
    n = order.shape[0]
    f, g = np.empty(cap + 1), np.empty(cap + 1)
    trial = order.copy()
    cycle = 2 * n * (n - 1)  # moves in one cycle of the three neighbourhoods
    phase, i, j, clean = state[0], state[1], state[2], state[3]
    done = False
    for _ in range(budget):
        if clean >= cycle:
            done = True
            break
        _trial_of(order, trial, phase, i, j)
        c = split_cost(trial, start, direct, via, end, cap, f, g)
        if c < cost[0] - 1e-9:
            order[:] = trial
            cost[0] = c
            clean = 0
        else:
            clean += 1
        while True:  # the next move: (i, j) pairs in order, then the next neighbourhood
            j += 1
            if phase == 1:
                if j >= n:
                    i, j = i + 1, 0
                if i >= n:
                    phase, i, j = 2, 0, 1
                    break
                if i != j:
                    break
            else:
                if j >= n:
                    i += 1
                    j = i + 1
                if i >= n - 1:
                    if phase == 0:
                        phase, i, j = 1, 0, 1
                    else:
                        phase, i, j = 0, 0, 1
                break
    if clean >= cycle:
        done = True
    state[0], state[1], state[2], state[3] = phase, i, j, clean
    return done


def descend(order: np.ndarray, tables, cap: int, deadline: float = float("inf")) -> tuple[float, bool]:
    """First-improvement descent of ``order`` (in place) until a local optimum or ``deadline``
    (``time.perf_counter()``); ``(cost, reached a local optimum)``. The compiled kernel runs in
    slices of a few milliseconds, so the deadline (and Ctrl-C) is kept however large the instance."""
    start, direct, via, _, end, _ = tables
    n = order.shape[0]
    cost = np.array([split_cost(order, start, direct, via, end, cap, np.empty(cap + 1), np.empty(cap + 1))])
    if n < 2:
        return float(cost[0]), True
    state = np.array([0, 0, 1, 0], dtype=np.int64)
    budget = max(16, int(2e6 // (n * cap)))  # about 2e6 split steps, a few ms, per slice
    while not _descend_some(order, start, direct, via, end, cap, state, cost, budget):
        if time.perf_counter() >= deadline:
            return float(cost[0]), False
    return float(cost[0]), True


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


def iterated_local_search(
    instance: RoutingInstance,
    initial: list[int],
    deadline: float,
    on_route: Callable[[list[int]], object],
    rng: np.random.Generator,
) -> None:
    """Improve from ``initial`` (a route) until ``time.perf_counter() >= deadline``; every better
    route goes to ``on_route``. ``rng`` draws the kicks."""
    k, cap = instance.n_wastes, min(instance.cap, instance.n_wastes)
    if k < 2:
        return
    tables = reload_tables(instance)
    order = np.array([v - 1 for v in initial if 1 <= v <= k], dtype=np.int64)
    cost, _ = descend(order, tables, cap, deadline)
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
        c, _ = descend(trial, tables, cap, deadline)
        if c <= cost + 1e-9:
            order, cost = trial, c
        if c < best_cost - 1e-9:
            best, best_cost = trial.copy(), c
            on_route(split_route(best, tables, cap))
