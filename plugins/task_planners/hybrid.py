"""The fastest exact planner: the subset DP where it fits, else local search then the CP-SAT circuit.

* DP (``dp.py``) when its ``2^K K cap`` states fit in ``max_states`` and it should finish within
  half the limit: 14 wastes with cap 3 take about 25 ms, proven optimal.
* Otherwise the iterated local search (``local_search.py``) runs for ``ls_share`` of the limit from
  the greedy plan. Then, where ``2^K K cap <= proof_max_states`` and it should fit the time left,
  the DP runs again bounded by that route's cost (states that cannot beat it are pruned): it either
  proves the route optimal or returns a better, optimal one (20 wastes, cap 7: 3-6 s, 1.2 GB).
  Else the CP-SAT circuit model (``cpsat_circuit.py``) gets the rest with the best route as its
  hint, to improve it further or prove it optimal. Above ``ls_only_above`` wastes CP-SAT neither
  proves nor improves much in seconds, so the local search keeps the whole limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from framework.routing import RoutingInstance
from framework.schema import bounded
from plugins.task_planners.anytime import AnytimeRecorder
from plugins.task_planners.common import MAX_RESOLUTION, AnytimePlanner
from plugins.task_planners.cpsat_base import MAX_WORKERS
from plugins.task_planners.cpsat_circuit import CircuitPlanner
from plugins.task_planners.dp import ALLOC_SECONDS_PER_STATE, MAX_STATES, DpTimeout, dp_route
from plugins.task_planners.local_search import iterated_local_search

#: Seconds per DP transition (state x next waste), measured with the numba kernel; used only to choose.
DP_SECONDS_PER_TRANSITION = 3e-9
#: The same for the bounded DP, whose pruning skips about half the work on 20 + 3 instances.
BOUNDED_DP_SECONDS_PER_TRANSITION = 1.5e-9


@dataclass
class HybridConfig:
    max_states: float = bounded(2e7, ge=0, le=MAX_STATES)  # the DP's memory bound (2e7 float64 states = 160 MB)
    proof_max_states: float = bounded(2e8, ge=0, le=MAX_STATES)  # the bounded DP's (2e8 states = 1.6 GB); 0: never
    ls_share: float = bounded(0.2, ge=0, le=1)  # share of the limit for the local search before CP-SAT
    ls_only_above: int = bounded(30, ge=0)  # more wastes than this: local search only
    num_workers: int = bounded(1, ge=1, le=MAX_WORKERS)  # CP-SAT workers of the circuit model
    resolution: float = bounded(100000.0, ge=1, lt=MAX_RESOLUTION)


class HybridPlanner(AnytimePlanner):
    """Subset DP when it fits, else iterated local search then the CP-SAT circuit model (anytime)."""

    label, family, exact = "hybrid", "hybrid", True

    def __init__(self, config: HybridConfig, *, rng: np.random.Generator):
        c = self.config = config
        self.max_states, self.ls_share, self.ls_only_above = c.max_states, c.ls_share, c.ls_only_above
        self.proof_max_states = c.proof_max_states
        local, circuit = rng.spawn(2)
        self.seed = int(local.integers(0, 2**31 - 1))  # the local search's kicks, the same in every solve
        self.circuit = CircuitPlanner(num_workers=c.num_workers, resolution=float(c.resolution), log=False, rng=circuit)

    def describe(self) -> dict:
        return {**super().describe(), "parts": ["dp", "local_search", self.circuit.label]}

    @staticmethod
    def states(instance: RoutingInstance) -> int:
        k = instance.n_wastes
        return (1 << k) * k * min(instance.cap, k)

    def use_dp(self, instance: RoutingInstance, time_limit: float) -> bool:
        states = self.states(instance)
        seconds = states * (instance.n_wastes * DP_SECONDS_PER_TRANSITION + ALLOC_SECONDS_PER_STATE)
        return states <= self.max_states and seconds <= 0.5 * time_limit

    def use_bounded_dp(self, instance: RoutingInstance, seconds: float) -> bool:
        states = self.states(instance)
        needed = states * (instance.n_wastes * BOUNDED_DP_SECONDS_PER_TRANSITION + ALLOC_SECONDS_PER_STATE)
        return states <= self.proof_max_states and needed <= seconds

    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        deadline = recorder.deadline(time_limit)
        if self.use_dp(instance, time_limit):
            try:
                recorder.offer(dp_route(instance, self.max_states, deadline=deadline))
                return True
            except DpTimeout:  # slower than estimated (a loaded machine): go on from the incumbent
                recorder.note("hybrid: the subset DP did not finish in the time it was given")
        share = 1.0 if instance.n_wastes > self.ls_only_above else self.ls_share
        best = recorder.best_indices()
        iterated_local_search(
            instance,
            best,
            min(deadline, recorder.started + share * time_limit),
            recorder.offer,
            rng=np.random.default_rng(self.seed),
        )
        if share >= 1.0 or recorder.remaining(time_limit) <= 0:
            return False
        if self.use_bounded_dp(instance, recorder.remaining(time_limit)):
            try:
                better = dp_route(
                    instance, self.proof_max_states, bound=recorder.best_cost * (1 + 1e-9), deadline=deadline
                )
            except DpTimeout:
                recorder.note("hybrid: the bounded DP proof did not finish within the time limit")
                return False
            if better is not None:
                recorder.offer(better)
            return True
        return self.circuit.improve(instance, recorder, time_limit)
