"""Speed of the value-iteration planner to exact convergence, beside scipy's Dijkstra and the naive numpy sweeps.

Three grids: the thesis' 1 x 0.75 m arena (conf/world/localization_arena.yaml) rasterised at 1 cm (100 x 75
cells) and at 2.5 mm (400 x 300), clearance 4 cm (an E-puck), and the Willow Garage map of the building
(conf/world/building.yaml, 1165 x 945 cells at 5 cm), clearance 0.25 m (a Pioneer-2). The goal is the
arena's route end (Fig. 2.6) and the building's start pose. Every time is the best of several runs on the
same prepared grid: the planner's numba sweeps from the thesis' initialisation until a sweep changes
nothing; scipy's ``csgraph.dijkstra`` on the same step graph (the graph built and timed separately), whose
values must equal the planner's; the plain numpy synchronous sweeps (``fused=false``), run to convergence on
the small grids and capped on Willow (it needs about as many sweeps as the longest path has cells).
Targets: 2 ms (100 x 75), 25 ms (400 x 300), 200 ms (Willow).

    .venv/bin/python bench/planning.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import yaml
from scipy.sparse import csgraph

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from framework.world.arena import load_arena  # noqa: E402
from framework.world.grid import read_map  # noqa: E402
from plugins.planners.value_iteration import ValueIterationConfig, ValueIterationPlanner, step_graph  # noqa: E402
from plugins.worlds import MAPS_DIR  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
NAIVE_CAP_S = 3.0  # the numpy sweeps stop after this long (whole sweeps) where they have not converged


def planner(resolution: float, clearance: float, fused: bool = True) -> ValueIterationPlanner:
    return ValueIterationPlanner(
        ValueIterationConfig(
            occupancy_weight=1.0,
            occupied_threshold=0.5,
            unknown_blocked=True,
            clearance=clearance,
            resolution=resolution,
            fused=fused,
        )
    )


def best_ms(run, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        run()
        times.append(time.perf_counter() - started)
    return 1e3 * min(times)


def bench(label: str, source, goal, resolution: float, clearance: float, repeats: int) -> tuple[float, float]:
    fast = planner(resolution, clearance)
    started = time.perf_counter()
    prepared = fast.prepare(source)
    prepare_ms = 1e3 * (time.perf_counter() - started)
    cells = fast.goal_cells(prepared, np.array([goal]))
    fast.solve(prepared, cells, None)  # compiles (or loads the cache) outside the timing
    ours = fast.solve(prepared, cells, None)
    ours_ms = best_ms(lambda: fast.solve(prepared, cells, None), repeats)

    started = time.perf_counter()
    graph = step_graph(prepared)
    graph_ms = 1e3 * (time.perf_counter() - started)
    w = prepared.blocked.shape[1]
    sources = cells[:, 0] * w + cells[:, 1]
    reference = csgraph.dijkstra(graph, indices=sources, min_only=True).reshape(prepared.blocked.shape)
    assert np.array_equal(reference, ours.values), f"{label}: the planner's values differ from Dijkstra's"
    dijkstra_ms = best_ms(lambda: csgraph.dijkstra(graph, indices=sources, min_only=True), repeats)

    slow = planner(resolution, clearance, fused=False)
    one_sweep_ms = best_ms(lambda: slow.solve(prepared, cells, 1), 2)
    cap = max(1, int(NAIVE_CAP_S * 1e3 / one_sweep_ms))
    started = time.perf_counter()
    naive = slow.solve(prepared, cells, cap)
    naive_ms = 1e3 * (time.perf_counter() - started)
    if naive.converged:
        assert np.array_equal(naive.values, ours.values), f"{label}: the numpy sweeps' values differ"
        naive_text = f"{naive_ms:9.1f} ms ({naive.sweeps} sweeps, {naive_ms / ours_ms:7.0f} x the planner)"
    else:
        naive_text = (
            f"capped at {naive.sweeps} sweeps, {naive_ms:.0f} ms, not converged (the planner's "
            f"{ours.sweeps} Gauss-Seidel sweeps are {naive_ms / ours_ms:.0f} x faster than even that)"
        )

    h, w = prepared.blocked.shape
    print(
        f"\n{label}: {w} x {h} cells, {int((~prepared.blocked).sum()):,} passable, grid prepared in "
        f"{prepare_ms:.1f} ms (map, inflation, padding)"
    )
    print(f"  planner (numba, {ours.sweeps} sweeps) {ours_ms:9.2f} ms")
    print(
        f"  scipy dijkstra                 {dijkstra_ms:9.2f} ms ({dijkstra_ms / ours_ms:.1f} x the planner; "
        f"graph built in {graph_ms:.0f} ms more)"
    )
    print(f"  numpy sweeps (fused=false)     {naive_text}")
    return ours_ms, dijkstra_ms


def main() -> None:
    arena_spec = yaml.safe_load((ROOT / "conf" / "world" / "localization_arena.yaml").read_text())["arena"]
    arena = load_arena(arena_spec, where="localization_arena")
    goal = arena.route[-1]
    targets = {"100x75": 2.0, "400x300": 25.0, "Willow 1165x945": 200.0}
    results = {
        "100x75": bench("arena at 1 cm (100x75)", arena, goal, 0.01, 0.04, repeats=50),
        "400x300": bench("arena at 2.5 mm (400x300)", arena, goal, 0.0025, 0.04, repeats=20),
        "Willow 1165x945": bench(
            "Willow map (1165x945)",
            read_map(MAPS_DIR / "willow-full-0.05.yaml"),
            np.array([22.0, 17.4]),
            0.05,
            0.25,
            repeats=5,
        ),
    }
    print()
    for name, (ours_ms, _) in results.items():
        verdict = "meets" if ours_ms <= targets[name] else "MISSES"
        print(f"{name}: planner {ours_ms:.2f} ms, {verdict} the {targets[name]:g} ms target")
    ours_ms, dijkstra_ms = results["Willow 1165x945"]
    print(f"planner ms (Willow 1165x945): {ours_ms:.1f}")
    print(f"scipy dijkstra ms (Willow 1165x945): {dijkstra_ms:.1f}")


if __name__ == "__main__":
    main()
