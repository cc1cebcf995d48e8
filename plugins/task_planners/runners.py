"""Runners of the routing experiments (thesis 3.3): one instance per run, or one size of a scaling study.

Every job writes ``plan.json`` (or ``plans.json``) and ``timings.json`` (wall-clock: first plan, best
plan, proof, every improving solution); ``metrics.json`` keeps what does not depend on the clock
(instance size, greedy cost, the DP optimum where it is computed). A runner's classmethod
``report_sweep`` turns a finished sweep into the thesis' figure and ``table.md``.
"""

from __future__ import annotations

import math
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from framework import results
from framework.errors import ConfigError
from framework.interfaces import Plan, Runner
from framework.routing import (
    RoutingInstance, check_plan, generate_instance, instance_to_dict, load_instance, plan_to_dict, route_cost,
)
from plugins.task_planners.common import greedy_route

DEFAULT_PLANNER = {"plugin": "hybrid"}


def build_planner(ctx) -> Any:
    node = ctx.cfg.get("task_planner") or DEFAULT_PLANNER
    return ctx.build("task_planner", node, where="task_planner")


def planner_name(ctx) -> str:
    node = ctx.cfg.get("task_planner") or DEFAULT_PLANNER
    name = str(node["plugin"])
    if name == "lns":
        inner = node.get("inner") or {"plugin": "cpsat_flow"}
        name = f"lns({inner['plugin']})"
    return name


def solve_timed(planner, instance: RoutingInstance, time_limit: float) -> tuple[Plan, dict[str, Any]]:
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
        "solutions": [{"t": s.t, "cost": s.cost} for s in plan.solutions],
    }


def _dp_cost(instance: RoutingInstance, max_wastes: int) -> float | None:
    if instance.n_wastes > max_wastes:
        return None
    from plugins.task_planners.dp import dp_route

    return route_cost(instance, dp_route(instance, max_states=1e8))


# ------------------------------------------------------------------------------------------- route
@dataclass
class RouteConfig:
    instance: str = ""      # an instance JSON file (the experiment's `instance=PATH`)
    time_limit: float = 10.0


class RouteRunner(Runner):
    """Solve one instance file with the configured task planner (default: hybrid); write plan.json."""

    def __init__(self, instance: str, time_limit: float = 10.0):
        self.instance, self.time_limit = instance, time_limit

    def run(self, ctx) -> dict[str, Any]:
        if not self.instance:
            raise ConfigError("no instance file: give one, e.g. `embodied experiment=route instance=conf/instances/w7_c3.json`")
        instance = load_instance(Path(self.instance).expanduser())
        plan, timing = solve_timed(build_planner(ctx), instance, self.time_limit)
        ctx.write_json("plan.json", plan_to_dict(plan))
        ctx.write_json("timings.json", {k: v for k, v in timing.items() if k != "solutions"})
        ctx.log(f"{instance.name}: cost {plan.cost:.4f} ({'optimal' if plan.optimal else 'best found'}) "
                f"after {timing['seconds']:.3f} s -> {ctx.path('plan.json')}")
        return {"instance": instance.name, "planner": planner_name(ctx), "n_wastes": instance.n_wastes,
                "n_collectors": instance.n_collectors, "cap": instance.cap,
                "greedy_cost": route_cost(instance, greedy_route(instance))}


# ---------------------------------------------------------------------------- one generated instance
@dataclass
class GeneratedConfig:
    n_wastes: int = 7
    n_collectors: int = 3
    cap: int = 3
    instance_seed: int = 0
    time_limit: float = 10.0
    oracle_max_wastes: int = 14  # compute the DP optimum up to this size (for gaps)


class GeneratedRunner(Runner):
    """Solve one generated instance (section 3.3) and record the cost over time (the unit of a sweep)."""

    def __init__(self, n_wastes: int = 7, n_collectors: int = 3, cap: int = 3, instance_seed: int = 0,
                 time_limit: float = 10.0, oracle_max_wastes: int = 14):
        self.instance = generate_instance(n_wastes, n_collectors, cap, seed=instance_seed)
        self.time_limit, self.oracle_max_wastes = time_limit, oracle_max_wastes

    def run(self, ctx) -> dict[str, Any]:
        plan, timing = solve_timed(build_planner(ctx), self.instance, self.time_limit)
        ctx.write_json("instance.json", instance_to_dict(self.instance))
        ctx.write_json("plan.json", plan_to_dict(plan))
        ctx.write_json("timings.json", timing)
        optimum = _dp_cost(self.instance, self.oracle_max_wastes)
        return {"instance": self.instance.name, "planner": planner_name(ctx), "n_wastes": self.instance.n_wastes,
                "n_collectors": self.instance.n_collectors, "cap": self.instance.cap, "optimum": optimum,
                "greedy_cost": route_cost(self.instance, greedy_route(self.instance))}


def _job_data(sweep) -> list[dict[str, Any]]:
    """Completed jobs' metrics merged with their timings.json."""
    out = []
    for row in sweep.rows:
        if row["status"] != "COMPLETED":
            continue
        timing = results.read_json(Path(row["dir"]) / "timings.json", {})
        out.append({**row["metrics"], **timing, "job": row["job"]})
    return out


def _cost_at(solutions: list[dict], t: float) -> float:
    best = math.inf
    for s in solutions:
        if s["t"] <= t:
            best = s["cost"]
    return best


def _markdown(header: list[str], rows: list[list[Any]]) -> str:
    def cell(v):
        return f"{v:.4g}" if isinstance(v, float) else str(v)
    return "\n".join(["| " + " | ".join(map(str, header)) + " |", "|" + "---|" * len(header),
                      *("| " + " | ".join(cell(v) for v in r) + " |" for r in rows)]) + "\n"


# What the thesis reports for each figure (section 3.3; its figures carry no printed numbers, so its
# findings are quoted), set beside what this sweep measured.
THESIS = {
    "3.4": "Fig. 3.4 (network flow, Choco): runtime grows exponentially with the number of wastes and is "
           "not significantly affected by the number of collectors.",
    "3.5": "Fig. 3.5 (7 + 3): even the greedy heuristic does well; the difference from the optimum was "
           "less than 5 % within the first 6 seconds.",
    "3.6": "Fig. 3.6 (50 instances of 20 + 3, cap 7; remove 5 consecutive edges, 1 s repair): CP beat LS "
           "in the first seconds, LS performed better in the long run.",
    "3.8": "Fig. 3.8: the automaton model (SICStus) is visibly better for few collectors; the network-flow "
           "model is better when the number of collectors grows.",
    "large": "Section 3.3.3 (40 + 3): LS was not able to improve the automaton model's solution within "
             "2 minutes.",
}


def _beside_thesis(keys: list[str], ours: list[str]) -> str:
    lines = ["\n## Beside the thesis\n", *(f"- Thesis: {THESIS[k]}" for k in keys), *(f"- Here: {o}" for o in ours)]
    return "\n".join(lines) + "\n"


class ConvergenceRunner(GeneratedRunner):
    """Cost over time of each planner on one instance (Fig. 3.5)."""

    @classmethod
    def report_sweep(cls, sweep) -> None:
        import matplotlib.pyplot as plt

        jobs = _job_data(sweep)
        if not jobs:
            return
        optimum = next((j["optimum"] for j in jobs if j.get("optimum")), None)
        fig, ax = plt.subplots(figsize=(6, 4))
        rows = []
        for j in sorted(jobs, key=lambda j: j["planner"]):
            ts = [s["t"] for s in j["solutions"]] + [j["seconds"]]
            cs = [s["cost"] for s in j["solutions"]] + [j["solutions"][-1]["cost"]]
            ax.step(np.maximum(ts, 1e-5), cs, where="post", label=j["planner"])
            gap6 = (_cost_at(j["solutions"], 6.0) / optimum - 1) * 100 if optimum else None
            rows.append([j["planner"], j["greedy_cost"], j["cost"], j["optimal"], j["proof_s"] or "-",
                         j["best_plan_s"], gap6 if gap6 is not None else "-"])
        if optimum:
            ax.axhline(optimum, color="k", ls=":", label="optimum (DP)")
        ax.set_xscale("log")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("route length")
        ax.set_title(f"Convergence on {jobs[0]['instance']}")
        ax.legend(fontsize=8)
        sweep.save_figure(fig, "convergence.png")
        at6 = [(r[0], r[6]) for r in rows if r[6] != "-"]
        ours = ["gap to the optimum at 6 s: " + ", ".join(f"{p} {g:.1f} %" for p, g in at6)] if at6 else []
        greedy_gap = (jobs[0]["greedy_cost"] / optimum - 1) * 100 if optimum else None
        if greedy_gap is not None:
            ours.append(f"the greedy plan alone is {greedy_gap:.1f} % above the optimum")
        sweep.write_text("table.md", f"# Convergence (Fig. 3.5) on {jobs[0]['instance']}, optimum {optimum}\n\n" + _markdown(
            ["planner", "greedy", "final cost", "proven", "proof s", "best found at s", "gap % at 6 s"], rows)
            + _beside_thesis(["3.5"], ours))


class LnsRunner(GeneratedRunner):
    """Pure CP versus LNS on one instance; the sweep plots their mean relative gap over time (Fig. 3.6)."""

    @classmethod
    def report_sweep(cls, sweep) -> None:
        import matplotlib.pyplot as plt

        jobs = _job_data(sweep)
        by = defaultdict(dict)
        for j in jobs:
            by[j["instance"]][j["planner"]] = j
        planners = sorted({j["planner"] for j in jobs})
        lns = [p for p in planners if p.startswith("lns")]
        cps = [p for p in planners if not p.startswith("lns")]
        if not lns or not cps:
            return
        horizon = max(j["seconds"] for j in jobs)
        grid = np.geomspace(1e-2, horizon, 60)
        fig, ax = plt.subplots(figsize=(6, 4))
        rows = []
        for cp in cps:
            for ls in lns:
                pairs = [(v[cp], v[ls]) for v in by.values() if cp in v and ls in v]
                if not pairs:  # no instance finished under both planners
                    continue
                gaps = np.array([[(_cost_at(a["solutions"], t) - _cost_at(b["solutions"], t)) / _cost_at(b["solutions"], t)
                                  * 100 for t in grid] for a, b in pairs])
                ax.plot(grid, gaps.mean(0), label=f"{cp} vs {ls} (n={len(pairs)})")
                for t in (1, 5, 10, 30, 60):
                    if t <= horizon:
                        k = int(np.argmin(abs(grid - t)))
                        rows.append([cp, ls, len(pairs), f"{grid[k]:.2g}", float(gaps[:, k].mean()),
                                     int((gaps[:, k] > 0).sum()), int((gaps[:, k] < 0).sum())])
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xscale("log")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("(CP - LNS) / LNS  (%)")
        ax.set_title("Pure CP versus LNS (positive: LNS better)")
        ax.legend(fontsize=8)
        sweep.save_figure(fig, "lns_gap.png")
        ours = [f"{r[0]} vs {r[1]} at {r[3]} s: {'LNS' if r[4] > 0 else 'CP'} ahead by {abs(r[4]):.1f} % on average"
                for r in rows]
        sweep.write_text("table.md", "# Pure CP versus LNS (Fig. 3.6)\n\nMean relative gap (CP - LNS)/LNS in %; "
                         "positive means the LNS plan is shorter.\n\n" + _markdown(
                             ["CP", "LNS", "instances", "t (s)", "mean gap %", "LNS better", "CP better"], rows)
                         + _beside_thesis(["3.6"], ours))


class LargeRunner(GeneratedRunner):
    """A large instance, anytime; the sweep tabulates cost at several times per planner and size."""

    @classmethod
    def report_sweep(cls, sweep) -> None:
        import matplotlib.pyplot as plt

        jobs = _job_data(sweep)
        if not jobs:
            return
        sizes = sorted({(j["n_wastes"], j["n_collectors"]) for j in jobs})
        planners = sorted({j["planner"] for j in jobs})
        rows = []
        fig, axes = plt.subplots(1, len(sizes), figsize=(6 * len(sizes), 4), squeeze=False)
        for ax, (k, n_col) in zip(axes[0], sizes):
            here = [j for j in jobs if (j["n_wastes"], j["n_collectors"]) == (k, n_col)]
            best = defaultdict(lambda: math.inf)
            for j in here:
                best[j["instance"]] = min(best[j["instance"]], j["cost"])
            for p in planners:
                mine = [j for j in here if j["planner"] == p]
                if not mine:
                    continue
                horizon = max(j["seconds"] for j in mine)
                grid = np.geomspace(1e-3, horizon, 60)
                gaps = np.array([[(_cost_at(j["solutions"], t) / best[j["instance"]] - 1) * 100 for t in grid] for j in mine])
                ax.plot(grid, np.median(gaps, 0), label=p)
                first = float(np.median([j["first_plan_s"] for j in mine]))
                rows.append([f"{k}+{n_col}", p, len(mine), first * 1e3,
                             *(float(np.median([(_cost_at(j["solutions"], t) / best[j["instance"]] - 1) * 100 for j in mine]))
                               for t in (1, 10, horizon))])
            ax.set_xscale("log")
            ax.set_title(f"{k} wastes + {n_col} collectors")
            ax.set_xlabel("time (s)")
            ax.set_ylabel("median gap to best known (%)")
            ax.legend(fontsize=8)
        sweep.save_figure(fig, "large.png")
        ours = [f"{r[0]}: {r[1]} ends {r[6]:.1f} % above the best known (median of {r[2]})" for r in rows]
        sweep.write_text("table.md", "# Large instances: automaton model with and without LNS\n\nGap to the best cost "
                         "any planner of this sweep found on the instance, median over instances.\n\n" + _markdown(
                             ["size", "planner", "instances", "first plan ms", "gap % 1 s", "gap % 10 s", "gap % end"],
                             rows) + _beside_thesis(["large"], ours))


# ------------------------------------------------------------------------------------------- scaling
@dataclass
class ScalingConfig:
    n_wastes: int = 5
    n_collectors: int = 3
    cap: int = 3
    instances: int = 15
    time_limit: float = 10.0  # per instance; an instance not proven by then is a timeout


class ScalingRunner(Runner):
    """Runtime to prove optimality on ``instances`` generated instances of one size (Fig. 3.4, 3.7, 3.8)."""

    def __init__(self, n_wastes: int = 5, n_collectors: int = 3, cap: int = 3, instances: int = 15,
                 time_limit: float = 10.0):
        if instances < 1:
            raise ConfigError("runner.instances must be at least 1")
        self.n_wastes, self.n_collectors, self.cap = n_wastes, n_collectors, cap
        self.count, self.time_limit = instances, time_limit

    def run(self, ctx) -> dict[str, Any]:
        planner = build_planner(ctx)
        records = []
        for i in ctx.progress(range(self.count), total=self.count, desc=f"{self.n_wastes}+{self.n_collectors}"):
            seed = ctx.seed * 1_000_000 + self.n_wastes * 10_000 + self.n_collectors * 100 + i
            instance = generate_instance(self.n_wastes, self.n_collectors, self.cap, seed=seed)
            _, timing = solve_timed(planner, instance, self.time_limit)
            records.append({"instance": instance.name, **{k: v for k, v in timing.items() if k != "solutions"}})
        ctx.write_json("timings.json", {"instances": records, "time_limit": self.time_limit})
        return {"planner": planner_name(ctx), "n_wastes": self.n_wastes, "n_collectors": self.n_collectors,
                "cap": self.cap, "instances": self.count}

    @classmethod
    def report_sweep(cls, sweep) -> None:
        import matplotlib.pyplot as plt

        cells = {}  # (planner, K, L) -> (mean seconds with timeouts at the limit, timeouts, n)
        limit = None
        for row in sweep.rows:
            if row["status"] != "COMPLETED":
                continue
            m = row["metrics"]
            timing = results.read_json(Path(row["dir"]) / "timings.json", {})
            limit = timing.get("time_limit", limit)
            seconds = [r["seconds"] if r["optimal"] else timing["time_limit"] for r in timing["instances"]]
            timeouts = sum(not r["optimal"] for r in timing["instances"])
            cells[m["planner"], m["n_wastes"], m["n_collectors"]] = (float(np.mean(seconds)), timeouts, len(seconds))
        if not cells:
            return
        planners = sorted({p for p, _, _ in cells})
        ks = sorted({k for _, k, _ in cells})
        ls = sorted({n for _, _, n in cells})

        def grid(p):
            g = np.full((len(ls), len(ks)), np.nan)
            t = np.zeros((len(ls), len(ks)), dtype=int)
            for (q, k, n), (s, to, _) in cells.items():
                if q == p:
                    g[ls.index(n), ks.index(k)], t[ls.index(n), ks.index(k)] = s, to
            return g, t

        def heatmap(values, timeouts, title, path, log=True, cmap="viridis", center=False):
            fig, ax = plt.subplots(figsize=(1.0 + 0.8 * len(ks), 1.2 + 0.6 * len(ls)))
            shown = np.log10(np.maximum(values, 1e-4)) if log else values
            kw = {}
            if center:
                top = np.nanmax(abs(shown)) or 1.0
                kw = {"vmin": -top, "vmax": top}
            im = ax.imshow(shown, origin="lower", cmap=cmap, aspect="auto", **kw)
            for y in range(len(ls)):
                for x in range(len(ks)):
                    if np.isnan(values[y, x]):
                        continue
                    label = f"{values[y, x]:.2g}" + (f"\n{timeouts[y, x]} T/O" if timeouts is not None and timeouts[y, x] else "")
                    ax.text(x, y, label, ha="center", va="center", fontsize=7, color="w" if not center else "k")
            ax.set_xticks(range(len(ks)), ks)
            ax.set_yticks(range(len(ls)), ls)
            ax.set_xlabel("wastes")
            ax.set_ylabel("collectors")
            ax.set_title(title, fontsize=9)
            fig.colorbar(im, ax=ax, label="log10 seconds" if log else "seconds")
            sweep.save_figure(fig, path)

        lines = [f"# Runtime to prove optimality (Fig. 3.4, 3.7, 3.8)\n\nMean seconds over the instances of each size; "
                 f"an instance not proven within {limit} s counts as {limit} s and is listed as a timeout (T/O).\n"]
        grids = {}
        for p in planners:
            g, t = grid(p)
            grids[p] = g
            heatmap(g, t, f"{p}: seconds to prove optimality (mean; T/O = timeouts)", f"runtime_{p}.png")
            header = ["collectors \\ wastes", *ks]
            body = [[n, *(f"{g[y, x]:.3g}" + (f" ({t[y, x]} T/O)" if t[y, x] else "") if not np.isnan(g[y, x]) else "-"
                          for x in range(len(ks)))] for y, n in enumerate(ls)]
            lines += [f"\n## {p}\n", _markdown(header, body)]
        flow = next((p for p in planners if "flow" in p), None)
        automaton = next((p for p in planners if "automaton" in p), None)
        if flow and automaton:
            diff = grids[flow] - grids[automaton]
            heatmap(diff, None, f"{flow} - {automaton} (s); positive: automaton faster", "runtime_difference.png",
                    log=False, cmap="RdBu", center=True)
            body = [[n, *(f"{diff[y, x]:+.3g}" if not np.isnan(diff[y, x]) else "-" for x in range(len(ks)))]
                    for y, n in enumerate(ls)]
            lines += [f"\n## Difference {flow} - {automaton} (s; positive: automaton faster)\n",
                      _markdown(["collectors \\ wastes", *ks], body)]
            faster = np.nanmean(diff, axis=1)  # by number of collectors
            lines.append(_beside_thesis(["3.4", "3.8"], [
                f"mean over wastes of {flow} - {automaton} by collectors: "
                + ", ".join(f"{n}: {v:+.3g} s" for n, v in zip(ls, faster)),
                f"the automaton model is faster in {int((diff > 0).sum())} of {int(np.isfinite(diff).sum())} cells",
            ]))
        sweep.write_text("table.md", "\n".join(lines))


def register_runners(register) -> None:
    register("runner", "route", RouteRunner, RouteConfig)
    register("runner", "routing_scaling", ScalingRunner, ScalingConfig)
    register("runner", "routing_convergence", ConvergenceRunner, GeneratedConfig)
    register("runner", "routing_lns", LnsRunner, GeneratedConfig)
    register("runner", "routing_large", LargeRunner, GeneratedConfig)
