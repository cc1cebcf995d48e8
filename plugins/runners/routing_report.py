"""What a sweep of routing runs reports (thesis 3.3): the figures and ``table.md`` of each experiment.

The runners (``plugins.runners.routing``) call these from their ``report_sweep``. Planners are told
apart by what they say they are (the ``planner_family``, ``planner_formulation`` and
``planner_backend`` metrics, from ``TaskPlanner.describe()``), never by their names; ``planner`` is
only the label shown.
"""

from __future__ import annotations

import math
import re
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from framework import results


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


def _file_part(label: str) -> str:
    """A label (``lns(cpsat_flow)``) as part of a file name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", label).strip("_") or "planner"


def _markdown(header: list[str], rows: list[list[Any]]) -> str:
    def cell(v):
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    return (
        "\n".join(
            [
                "| " + " | ".join(map(str, header)) + " |",
                "|" + "---|" * len(header),
                *("| " + " | ".join(cell(v) for v in r) + " |" for r in rows),
            ]
        )
        + "\n"
    )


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
    "large": "Section 3.3.3 (40 + 3): LS was not able to improve the automaton model's solution within 2 minutes.",
}


def _beside_thesis(keys: list[str], ours: list[str]) -> str:
    lines = ["\n## Beside the thesis\n", *(f"- Thesis: {THESIS[k]}" for k in keys), *(f"- Here: {o}" for o in ours)]
    return "\n".join(lines) + "\n"


def convergence(sweep) -> None:
    """Fig. 3.5: cost over time of each planner on one instance, with the DP optimum."""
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
        rows.append(
            [
                j["planner"],
                j["greedy_cost"],
                j["cost"],
                j["optimal"],
                j["proof_s"] or "-",
                j["best_plan_s"],
                gap6 if gap6 is not None else "-",
            ]
        )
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
    sweep.write_text(
        "table.md",
        f"# Convergence (Fig. 3.5) on {jobs[0]['instance']}, optimum {optimum}\n\n"
        + _markdown(["planner", "greedy", "final cost", "proven", "proof s", "best found at s", "gap % at 6 s"], rows)
        + _beside_thesis(["3.5"], ours),
    )


def lns_gap(sweep) -> None:
    """Fig. 3.6: mean relative gap of pure CP (family \"cp\") to the LNS (family \"lns\") over time."""
    import matplotlib.pyplot as plt

    jobs = _job_data(sweep)
    by = defaultdict(dict)
    for j in jobs:
        by[j["instance"]][j["planner"]] = j
    planners = sorted({j["planner"] for j in jobs})
    family = {j["planner"]: j.get("planner_family") for j in jobs}
    lns = [p for p in planners if family[p] == "lns"]
    cps = [p for p in planners if family[p] == "cp"]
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
            gaps = np.array(
                [
                    [
                        (_cost_at(a["solutions"], t) - _cost_at(b["solutions"], t)) / _cost_at(b["solutions"], t) * 100
                        for t in grid
                    ]
                    for a, b in pairs
                ]
            )
            ax.plot(grid, gaps.mean(0), label=f"{cp} vs {ls} (n={len(pairs)})")
            # the thesis' moments that the jobs reached; the last moment where every job ended within a second
            for t in [t for t in (1, 5, 10, 30, 60) if t <= horizon] or [horizon]:
                k = int(np.argmin(abs(grid - t)))
                rows.append(
                    [
                        cp,
                        ls,
                        len(pairs),
                        f"{grid[k]:.2g}",
                        float(gaps[:, k].mean()),
                        int((gaps[:, k] > 0).sum()),
                        int((gaps[:, k] < 0).sum()),
                    ]
                )
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("(CP - LNS) / LNS  (%)")
    ax.set_title("Pure CP versus LNS (positive: LNS better)")
    ax.legend(fontsize=8)
    sweep.save_figure(fig, "lns_gap.png")
    ours = [
        f"{r[0]} vs {r[1]} at {r[3]} s: {'LNS' if r[4] > 0 else 'CP'} ahead by {abs(r[4]):.1f} % on average"
        for r in rows
    ]
    sweep.write_text(
        "table.md",
        "# Pure CP versus LNS (Fig. 3.6)\n\nMean relative gap (CP - LNS)/LNS in %; "
        "positive means the LNS plan is shorter.\n\n"
        + _markdown(["CP", "LNS", "instances", "t (s)", "mean gap %", "LNS better", "CP better"], rows)
        + _beside_thesis(["3.6"], ours),
    )


def large(sweep) -> None:
    """Section 3.3.3: median gap to the best known cost over time, per planner and size."""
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
            gaps = np.array(
                [[(_cost_at(j["solutions"], t) / best[j["instance"]] - 1) * 100 for t in grid] for j in mine]
            )
            ax.plot(grid, np.median(gaps, 0), label=p)
            first = float(np.median([j["first_plan_s"] for j in mine]))
            rows.append(
                [
                    f"{k}+{n_col}",
                    p,
                    len(mine),
                    first * 1e3,
                    *(
                        float(np.median([(_cost_at(j["solutions"], t) / best[j["instance"]] - 1) * 100 for j in mine]))
                        for t in (1, 10, horizon)
                    ),
                ]
            )
        ax.set_xscale("log")
        ax.set_title(f"{k} wastes + {n_col} collectors")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("median gap to best known (%)")
        ax.legend(fontsize=8)
    sweep.save_figure(fig, "large.png")
    ours = [f"{r[0]}: {r[1]} ends {r[6]:.1f} % above the best known (median of {r[2]})" for r in rows]
    sweep.write_text(
        "table.md",
        "# Large instances: automaton model with and without LNS\n\nGap to the best cost "
        "any planner of this sweep found on the instance, median over instances.\n\n"
        + _markdown(["size", "planner", "instances", "first plan ms", "gap % 1 s", "gap % 10 s", "gap % end"], rows)
        + _beside_thesis(["large"], ours),
    )


def _trend(faster: np.ndarray, collectors: list[int], backend: str) -> str:
    """Whether Fig. 3.8's trend appears: the automaton ahead with the fewest collectors, the flow model
    with the most (``faster``: mean flow - automaton seconds per collector count, ascending)."""
    if len(collectors) < 2:
        return "the thesis' trend over collectors cannot be seen with one collector count"
    few, many = faster[0], faster[-1]
    if few > 0 > many:
        verdict = "appears"
    elif many >= 0 and few > many:
        verdict = "appears in part (the automaton is faster throughout, by less with more collectors)"
    elif few > many:
        verdict = "does not appear (the flow model is faster throughout, by more with more collectors)"
    else:
        verdict = "does not appear"
    return (
        f"the thesis' trend (automaton faster with few collectors, flow faster with many) {verdict} on "
        f"{backend}: {few:+.3g} s with {collectors[0]} collector(s), {many:+.3g} s with {collectors[-1]}"
    )


def scaling(sweep) -> None:
    """Fig. 3.4, 3.7, 3.8: seconds to prove optimality per size; flow minus automaton per backend."""
    import matplotlib.pyplot as plt

    cells = {}  # (planner, K, L) -> (mean seconds with timeouts at the limit, timeouts), the jobs' metrics
    kind = {}  # planner -> (formulation, backend), as the planner describes itself
    limit = None
    for row in sweep.rows:
        if row["status"] != "COMPLETED":
            continue
        m = row["metrics"]
        limit = m["time_limit"]
        cells[m["planner"], m["n_wastes"], m["n_collectors"]] = (m["mean_proof_s"], m["timeouts"])
        kind[m["planner"]] = (m.get("planner_formulation"), m.get("planner_backend"))
    if not cells:
        return
    planners = sorted({p for p, _, _ in cells})
    ks = sorted({k for _, k, _ in cells})
    ls = sorted({n for _, _, n in cells})

    def grid(p):
        g = np.full((len(ls), len(ks)), np.nan)
        t = np.zeros((len(ls), len(ks)), dtype=int)
        for (q, k, n), (s, to) in cells.items():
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
                label = f"{values[y, x]:.2g}" + (
                    f"\n{timeouts[y, x]} T/O" if timeouts is not None and timeouts[y, x] else ""
                )
                ax.text(x, y, label, ha="center", va="center", fontsize=7, color="w" if not center else "k")
        ax.set_xticks(range(len(ks)), ks)
        ax.set_yticks(range(len(ls)), ls)
        ax.set_xlabel("wastes")
        ax.set_ylabel("collectors")
        ax.set_title(title, fontsize=9)
        fig.colorbar(im, ax=ax, label="log10 seconds" if log else "seconds")
        sweep.save_figure(fig, path)

    lines = [
        f"# Runtime to prove optimality (Fig. 3.4, 3.7, 3.8)\n\nMean seconds over the instances of each size; "
        f"an instance not proven within {limit} s counts as {limit} s and is listed as a timeout (T/O). "
        "A thesis model whose label has no [portfolio] is searched as the thesis states (3.2.1: edges "
        "at 1 first, nearest waste, else nearest collector; 3.2.2: greedy first solution, then min-dom "
        "branch and bound); the thesis ran the flow model on Choco and the automaton on SICStus.\n"
    ]
    grids = {}
    for p in planners:
        g, t = grid(p)
        grids[p] = g
        heatmap(g, t, f"{p}: seconds to prove optimality (mean; T/O = timeouts)", f"runtime_{_file_part(p)}.png")
        header = ["collectors \\ wastes", *ks]
        body = [
            [
                n,
                *(
                    f"{g[y, x]:.3g}" + (f" ({t[y, x]} T/O)" if t[y, x] else "") if not np.isnan(g[y, x]) else "-"
                    for x in range(len(ks))
                ),
            ]
            for y, n in enumerate(ls)
        ]
        lines += [f"\n## {p}\n", _markdown(header, body)]
    # The thesis ran each formulation on its own solver (flow on Choco, the automaton on SICStus), so its
    # Fig. 3.8 mixes model and solver; here a difference is taken per backend that ran both, which
    # compares the formulations alone.
    pairs = []
    for backend in sorted({b for _, b in kind.values() if b is not None}):
        flow = next((p for p in planners if kind[p] == ("flow", backend)), None)
        automaton = next((p for p in planners if kind[p] == ("automaton", backend)), None)
        if flow and automaton:
            pairs.append((backend, flow, automaton))
    for number, (backend, flow, automaton) in enumerate(pairs):
        diff = grids[flow] - grids[automaton]
        name = "runtime_difference.png" if number == 0 else f"runtime_difference_{_file_part(backend)}.png"
        heatmap(
            diff,
            None,
            f"{flow} - {automaton} (s); positive: automaton faster",
            name,
            log=False,
            cmap="RdBu",
            center=True,
        )
        body = [
            [n, *(f"{diff[y, x]:+.3g}" if not np.isnan(diff[y, x]) else "-" for x in range(len(ks)))]
            for y, n in enumerate(ls)
        ]
        lines += [
            f"\n## Difference {flow} - {automaton} (s; positive: automaton faster)\n",
            _markdown(["collectors \\ wastes", *ks], body),
        ]
        faster = np.nanmean(diff, axis=1)  # by number of collectors
        lines.append(
            _beside_thesis(
                ["3.4", "3.8"],
                [
                    f"mean over wastes of {flow} - {automaton} by collectors: "
                    + ", ".join(f"{n}: {v:+.3g} s" for n, v in zip(ls, faster)),
                    f"the automaton model is faster in {int((diff > 0).sum())} of {int(np.isfinite(diff).sum())} cells",
                    _trend(faster, ls, backend),
                ],
            )
        )
    sweep.write_text("table.md", "\n".join(lines))
