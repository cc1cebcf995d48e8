"""Fill numba's cache once, at ``make setup``: ``python -m framework.warm``.

The compiled kernels (``cache=True``: the batched world, the sensors' rays, value iteration, MCL, the
occupancy mapper, the learning loop's kernels and its generated compiled blocks, the routing DP and local search) are compiled on their first call
and cached beside their source. Without this step the first run after installing pays for the
compilation, inside its own budget: the first ``route`` solve with ``time_limit=1`` took 5 s. The
routing runners also warm their kernels before their clock starts (``plugins.runners.routing``), so a
time limit holds with a cold cache too; this step makes that first call cheap.

Each warm-up is a tiny run of the experiment that calls the kernels, in a temporary folder; one that
fails is reported and skipped (it is a cache, not a check), and the command exits 0.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (what it warms, the ``embodied`` overrides of a tiny run that calls those kernels)
WARM_RUNS: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "routing DP and local search",
        ("experiment=route", f"instance={ROOT / 'conf/instances/w7_c3.json'}", "task_planner=hybrid", "time_limit=0.1"),
    ),
    ("batched world, IR rays", ("experiment=demo", "runner.steps=2")),
    ("laser rays, occupancy mapping", ("experiment=map_building", "runner.steps=2", "runner.n_envs=2")),
    ("MCL, value iteration, waste collection", ("experiment=waste_collection", "runner.steps=3")),
    (
        "compiled blocks and kernels of experiment 1 (RBF)",
        (
            "experiment=obstacle_avoidance_rbf",
            "runner.runs=1",
            "learner.generations=1",
            "learner.population=4",
            "task.steps=5",
        ),
    ),
    (
        "compiled blocks and kernels of Table 1.4 (MLP, Elman, RBF)",
        (
            "experiment=exploration_nn_comparison",
            "runner.runs=1",
            "learner.generations=1",
            "learner.population=4",
            "task.steps=5",
            "runner.figure=false",
        ),
    ),
    (
        "compiled blocks and kernels of Fig. 1.15 (MLP, Elman, RBF)",
        (
            "experiment=wall_cylinder",
            "runner.runs=1",
            "runner.only=[mlp5,elman5,rbf5]",
            "learner.generations=1",
            "learner.population=4",
            "task.steps=5",
            "runner.figure=false",
        ),
    ),
    (
        "compiled blocks and kernels of collective homing (light, ground)",
        (
            "experiment=collective_homing",
            "learner.generations=1",
            "learner.population=6",
            "task.steps=5",
            "runner.reselect=null",
            "runner.success_sets=1",
            "runner.figure=false",
        ),
    ),
)


def main() -> int:
    env = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
    with tempfile.TemporaryDirectory(prefix="embodied-warm-") as tmp:
        for i, (what, overrides) in enumerate(WARM_RUNS):
            started = time.perf_counter()
            command = [sys.executable, "-m", "framework.cli", *overrides, f"hydra.run.dir={tmp}/{i}"]
            try:
                done = subprocess.run(command, cwd=tmp, env=env, capture_output=True, text=True, timeout=600)
                outcome = (
                    ""
                    if done.returncode == 0
                    else (f" (skipped: exit {done.returncode}: {(done.stderr.strip().splitlines() or [''])[-1]})")
                )
            except subprocess.TimeoutExpired:
                outcome = " (skipped: over 600 s)"
            print(f"warming {what}: {time.perf_counter() - started:.1f} s{outcome}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
