"""Runners of the routing experiments (thesis 3.3): one instance per run, or one size of a scaling study.

Every job writes ``plan.json`` (or, for a scaling job, only ``timings.json``) and ``timings.json``
(wall-clock: first plan, best plan, proof, every improving solution). ``metrics.json`` holds the
instance size, the greedy cost, the DP optimum where it is computed, what the planner says it is
(``TaskPlanner.describe()``) and the headline numbers of the plan (``PLAN_METRICS``: its cost,
whether it is proven optimal, and the seconds to the first plan, the best plan and the proof), so
that a sweep can optimise them (``objective=cost``). Those depend on the clock wherever the time
limit cut the search short; the rest do not. Each runner declares its keys (``metric_names``). What
a sweep of them reports (figures, ``table.md``) lives in ``plugins.runners.routing_report``; each
runner's ``report_sweep`` hands over.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from framework.errors import ConfigError
from framework.hookspecs import hookimpl
from framework.interfaces import Plan, Runner, TaskPlanner
from framework.routing import RoutingInstance, check_plan, plan_notes, plan_to_dict, route_cost
from framework.schema import bounded
from plugins.runners import routing_report
from plugins.task_planners.common import MAX_TIME_LIMIT, greedy_route
from plugins.task_planners.instances import (
    MAX_CAP,
    MAX_COLLECTORS,
    MAX_WASTES,
    generate_instance,
    instance_to_dict,
    load_instance,
)
from plugins.task_planners.runs import PLANNER_METRICS, build_planner, planner_metrics

_KERNELS_WARM = False


def warm_kernels() -> None:
    """Load the routing planners' numba kernels (``dp``, ``local_search``) into this process, compiling
    them where numba's cache is cold, by one tiny solve each: ``solve_timed`` calls it before its clock
    starts, so a time limit is spent solving, not compiling (``python -m framework.warm`` fills the cache
    at ``make setup``). Once per process."""
    global _KERNELS_WARM
    if _KERNELS_WARM:
        return
    import numpy as np

    from plugins.task_planners.dp import dp_route
    from plugins.task_planners.local_search import iterated_local_search

    tiny = generate_instance(4, 2, 2, seed=0)
    route = dp_route(tiny, max_states=1e6)
    iterated_local_search(tiny, route, time.perf_counter() + 0.005, lambda _: None, np.random.default_rng(0))
    _KERNELS_WARM = True


#: The plan's headline numbers that ``solve_timed`` measures and the one-instance runners report as metrics.
PLAN_METRICS = ("cost", "optimal", "first_plan_s", "best_plan_s", "proof_s")
#: What every one-instance runner reports about its instance.
INSTANCE_METRICS = ("instance", "n_wastes", "n_collectors", "cap", "greedy_cost")


def solve_timed(planner: TaskPlanner, instance: RoutingInstance, time_limit: float) -> tuple[Plan, dict[str, Any]]:
    warm_kernels()  # not on the clock: compiling is not solving
    started = time.perf_counter()
    plan = planner.solve(instance, time_limit)
    seconds = time.perf_counter() - started
    check_plan(instance, plan)
    return plan, {
        "seconds": seconds,
        "first_plan_s": plan.solutions[0].t if plan.solutions else None,
        "best_plan_s": plan.solutions[-1].t if plan.solutions else None,
        "proof_s": seconds if plan.optimal else None,
        "cost": plan.cost,
        "optimal": plan.optimal,
        "notes": plan_notes(plan),
        "solutions": [{"t": s.t, "cost": s.cost} for s in plan.solutions],
    }


def dp_cost(instance: RoutingInstance, max_wastes: int) -> float | None:
    """The DP optimum of a small instance (the reference of the gaps), None above ``max_wastes``."""
    if instance.n_wastes > max_wastes:
        return None
    from plugins.task_planners.dp import dp_route

    return route_cost(instance, dp_route(instance, max_states=1e8))


# ------------------------------------------------------------------------------------------- route
@dataclass
class RouteConfig:
    instance: str = ""  # an instance JSON file (the experiment's `instance=PATH`)
    time_limit: float = bounded(10.0, ge=0, le=MAX_TIME_LIMIT)

    def __post_init__(self):
        if not self.instance:
            raise ConfigError(
                "instance: none given; give an instance file, e.g. "
                "`embodied experiment=route instance=conf/instances/w7_c3.json`"
            )


class RouteRunner(Runner):
    """Solve one instance file with the configured task planner (default: hybrid); write plan.json."""

    metric_names = (*INSTANCE_METRICS, *PLANNER_METRICS, *PLAN_METRICS)

    def __init__(self, config: RouteConfig):
        self.config = config
        self.instance, self.time_limit = config.instance, float(config.time_limit)

    def run(self, ctx) -> dict[str, Any]:
        instance = load_instance(Path(self.instance).expanduser())
        planner = build_planner(ctx)
        plan, timing = solve_timed(planner, instance, self.time_limit)
        ctx.write_json("plan.json", plan_to_dict(plan))
        ctx.write_json("timings.json", {k: v for k, v in timing.items() if k != "solutions"})
        for note in plan_notes(plan):
            ctx.log(f"note: {note}")
        ctx.log(
            f"{instance.name}: cost {plan.cost:.4f} ({'optimal' if plan.optimal else 'best found'}) "
            f"after {timing['seconds']:.3f} s -> {ctx.path('plan.json')}"
        )
        return {
            "instance": instance.name,
            **planner_metrics(planner),
            "n_wastes": instance.n_wastes,
            "n_collectors": instance.n_collectors,
            "cap": instance.cap,
            "greedy_cost": route_cost(instance, greedy_route(instance)),
            **{key: timing[key] for key in PLAN_METRICS},
        }


# ---------------------------------------------------------------------------- one generated instance
@dataclass
class GeneratedConfig:
    n_wastes: int = bounded(7, ge=1, le=MAX_WASTES)
    n_collectors: int = bounded(3, ge=1, le=MAX_COLLECTORS)
    cap: int = bounded(3, ge=1, le=MAX_CAP)
    instance_seed: int = bounded(0, ge=0)
    time_limit: float = bounded(10.0, ge=0, le=MAX_TIME_LIMIT)
    oracle_max_wastes: int = bounded(14, ge=0, le=20)  # compute the DP optimum up to this size (for gaps)


class GeneratedRunner(Runner):
    """Solve one generated instance (section 3.3) and record the cost over time (the unit of a sweep)."""

    metric_names = (*INSTANCE_METRICS, *PLANNER_METRICS, *PLAN_METRICS, "optimum")

    def __init__(self, config: GeneratedConfig):
        c = self.config = config
        self.instance = generate_instance(c.n_wastes, c.n_collectors, c.cap, seed=c.instance_seed)
        self.time_limit, self.oracle_max_wastes = float(c.time_limit), c.oracle_max_wastes

    def run(self, ctx) -> dict[str, Any]:
        planner = build_planner(ctx)
        plan, timing = solve_timed(planner, self.instance, self.time_limit)
        ctx.write_json("instance.json", instance_to_dict(self.instance))
        ctx.write_json("plan.json", plan_to_dict(plan))
        ctx.write_json("timings.json", timing)
        optimum = dp_cost(self.instance, self.oracle_max_wastes)
        return {
            "instance": self.instance.name,
            **planner_metrics(planner),
            "n_wastes": self.instance.n_wastes,
            "n_collectors": self.instance.n_collectors,
            "cap": self.instance.cap,
            "optimum": optimum,
            "greedy_cost": route_cost(self.instance, greedy_route(self.instance)),
            **{key: timing[key] for key in PLAN_METRICS},
        }


class ConvergenceRunner(GeneratedRunner):
    """Cost over time of each planner on one instance (Fig. 3.5)."""

    @classmethod
    def report_sweep(cls, sweep) -> None:
        routing_report.convergence(sweep)


class LnsRunner(GeneratedRunner):
    """Pure CP versus LNS on one instance; the sweep plots their mean relative gap over time (Fig. 3.6)."""

    @classmethod
    def report_sweep(cls, sweep) -> None:
        routing_report.lns_gap(sweep)


class LargeRunner(GeneratedRunner):
    """A large instance, anytime; the sweep tabulates cost at several times per planner and size."""

    @classmethod
    def report_sweep(cls, sweep) -> None:
        routing_report.large(sweep)


# ------------------------------------------------------------------------------------------- scaling
@dataclass
class ScalingConfig:
    n_wastes: int = bounded(5, ge=1, le=MAX_WASTES)
    n_collectors: int = bounded(3, ge=1, le=MAX_COLLECTORS)
    cap: int = bounded(3, ge=1, le=MAX_CAP)
    instances: int = bounded(15, ge=1, le=10_000)
    time_limit: float = bounded(
        10.0, ge=0, le=MAX_TIME_LIMIT
    )  # per instance; an instance not proven by then is a timeout


class ScalingRunner(Runner):
    """Runtime to prove optimality on ``instances`` generated instances of one size (Fig. 3.4, 3.7, 3.8).

    Its headline numbers (one cell of the figures) are ``mean_proof_s``, the mean seconds to prove an
    instance optimal with each timeout counted as ``time_limit``, and ``timeouts``."""

    metric_names = (
        *PLANNER_METRICS,
        "n_wastes",
        "n_collectors",
        "cap",
        "instances",
        "time_limit",
        "mean_proof_s",
        "timeouts",
    )

    def __init__(self, config: ScalingConfig):
        c = self.config = config
        self.count, self.n_wastes, self.n_collectors, self.cap = c.instances, c.n_wastes, c.n_collectors, c.cap
        self.time_limit = float(c.time_limit)

    def run(self, ctx) -> dict[str, Any]:
        planner = build_planner(ctx)
        records = []
        for i in ctx.progress(range(self.count), total=self.count, desc=f"{self.n_wastes}+{self.n_collectors}"):
            seed = ctx.seed * 1_000_000 + self.n_wastes * 10_000 + self.n_collectors * 100 + i
            instance = generate_instance(self.n_wastes, self.n_collectors, self.cap, seed=seed)
            _, timing = solve_timed(planner, instance, self.time_limit)
            records.append({"instance": instance.name, **{k: v for k, v in timing.items() if k != "solutions"}})
        ctx.write_json("timings.json", {"instances": records, "time_limit": self.time_limit})
        proof_s = [r["proof_s"] if r["optimal"] else self.time_limit for r in records]
        return {
            **planner_metrics(planner),
            "n_wastes": self.n_wastes,
            "n_collectors": self.n_collectors,
            "cap": self.cap,
            "instances": self.count,
            "time_limit": self.time_limit,
            "mean_proof_s": sum(proof_s) / len(proof_s),
            "timeouts": sum(not r["optimal"] for r in records),
        }

    @classmethod
    def report_sweep(cls, sweep) -> None:
        routing_report.scaling(sweep)


@hookimpl
def register_components(register):
    register("runner", "route", RouteRunner, RouteConfig)
    register("runner", "routing_scaling", ScalingRunner, ScalingConfig)
    register("runner", "routing_convergence", ConvergenceRunner, GeneratedConfig)
    register("runner", "routing_lns", LnsRunner, GeneratedConfig)
    register("runner", "routing_large", LargeRunner, GeneratedConfig)
