"""Learning hot loop speed: robot-steps per second of one GA generation through ``task.evaluate``.

One robot-step = one time step of one robot as a learning run spends it: sensors (ray casts, sensor
model, noise), preprocessing, controller, motor stages, world step and the task's per-step reward
(``EpisodeTask.run``). Measured on the same GA generation (the initial population of the ``ga``
learner, population 100) for each network of chapter 1, every task as its experiment builds it:

- RBF 5: experiment 1's task (thesis 1.4.1): ``obstacle_avoidance`` with its defaults (2 trials x 800
  steps: B = 200 episodes of one E-puck), Table 1.1 perceptions and pairing, motor quantisation,
  ``conf/world/epuck_training_maze.yaml``;
- MLP 5 and Elman 5: Table 1.4's task (thesis 1.4.4): ``exploration`` (Khepera, 4 trials x 500 steps:
  B = 400), ``conf/world/khepera_exploration_maze.yaml``;
- and, in the table only, thesis 1.5's team: ``collective_homing`` (3 Kheperas with IR, light and
  ground sensors, the leader's bulb, MLP 17-5-2; 10 trials x 500 steps: B = 1000),
  ``conf/world/collective_arena.yaml``.

Each runs in compiled blocks (``fused: true``, ``plugins.tasks.blocks``: after the first step, many
steps per compiled call composed from the parts' kernels) and per step (``fused: false``: the same
kernels called step by step through ``SensorimotorLoop.step``), side by side in this process, and the
bench checks that both give the same fitness. Then RBF on the box2d engine (per step, ``--box2d-steps``
steps per trial). The last four lines are ``GA robot-steps/s (population 100, <network>): N`` for RBF,
MLP and Elman (compiled blocks) and ``compiled/per-step ratio (RBF, MLP, Elman): X, Y, Z``. Run alone
with ``.venv/bin/python bench/learning.py``; about a minute (numba's cache warm). The speed of a shared
machine varies from minute to minute: compare rates from one run.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from framework.build import build  # noqa: E402
from framework.registry import load_registry  # noqa: E402

POPULATION = 100
REGISTRY = None


def make_task(task: str, robot: str | dict, world: str, controller: dict, engine: str = "batched", **fields):
    """``(task, controller)`` built as the evolve runner builds them (schema defaults plus ``fields``;
    ``robot`` a plugin name or a node)."""
    robot = build("robot", robot if isinstance(robot, dict) else {"plugin": robot}, registry=REGISTRY, seed=0)
    node = yaml.safe_load((ROOT / "conf" / "world" / f"{world}.yaml").read_text())
    node.pop("defaults")
    node["plugin"] = node["engine"] = engine

    def make_world(n_envs, n_robots=1, **overrides):
        return build(
            "world",
            {**node, **overrides},
            registry=REGISTRY,
            seed=0,
            body=robot.body,
            n_envs=n_envs,
            n_robots=n_robots,
            mounted_lights=robot.mounted_lights,
        )

    task = build("task", {"plugin": task, **fields}, registry=REGISTRY, robot=robot, make_world=make_world)
    net = task.make_controller(lambda **kw: build("controller", controller, registry=REGISTRY, **kw))
    return task, net


def generation(net) -> np.ndarray:
    """The GA's first population for this controller (what generation 0 of a run evaluates)."""
    ga = build("learner", {"plugin": "ga", "population": POPULATION}, registry=REGISTRY, seed=0)
    rng = np.random.default_rng(0)
    ga.start(net, rng)
    return ga.propose(rng)


def rate(task, net, population, repeats: int) -> tuple[float, np.ndarray]:
    """Best robot-steps/s of ``task.evaluate`` over ``repeats`` runs (after one untimed), and the fitness."""
    net.load(population)
    fitness = task.evaluate(net, np.random.default_rng(1))  # worlds built, kernels loaded
    best = np.inf
    for _ in range(repeats):
        net.load(population)
        started = time.perf_counter()
        again = task.evaluate(net, np.random.default_rng(1))
        best = min(best, time.perf_counter() - started)
        assert np.array_equal(again, fitness)
    return len(population) * task.trials * task.steps * task.n_robots / best, fitness


NETWORKS = {  # label: (task, robot, world, controller node)
    "RBF 5": ("obstacle_avoidance", "epuck", "epuck_training_maze", {"plugin": "rbf", "units": 5}),
    "MLP 5": ("exploration", "khepera", "khepera_exploration_maze", {"plugin": "mlp", "hidden": [5]}),
    "Elman 5": ("exploration", "khepera", "khepera_exploration_maze", {"plugin": "elman", "hidden": 5}),
}
# beside the three: thesis 1.5's team (3 Kheperas, IR + light + ground, MLP 17-5-2), in the table only
TEAM = {
    "MLP 17-5-2 x 3": (
        "collective_homing",
        {"plugin": "khepera", "light_bulb": [0]},
        "collective_arena",
        NETWORKS["MLP 5"][3],
    )
}


def main(argv=None) -> None:
    global REGISTRY
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed generations per cell (best counts)")
    parser.add_argument("--box2d-steps", type=int, default=20, help="steps per trial on the box2d engine")
    args = parser.parse_args(argv)
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    REGISTRY = load_registry([])
    print(
        f"One GA generation (population {POPULATION}) per network, {os.cpu_count()} CPUs, numba on one thread "
        "(the compiled blocks draw their noise on a second one)\n"
    )
    rows, compiled, ratios, same = [], {}, [], True
    for label, (task_name, robot, world, controller) in {**NETWORKS, **TEAM}.items():
        rates, fitness = {}, {}
        name = robot["plugin"] if isinstance(robot, dict) else robot
        for path in ("compiled", "per step"):
            task, net = make_task(task_name, robot, world, controller, fused=path == "compiled")
            rates[path], fitness[path] = rate(task, net, generation(net), args.repeats)
            rows.append((f"{task_name}, {name}, {label}" if path == "compiled" else "", task.path, rates[path]))
            rows[-1] += (task.trials * POPULATION, task.steps)
        equal = np.array_equal(fitness["compiled"], fitness["per step"])
        same &= equal
        if label in NETWORKS:
            compiled[label] = rates["compiled"]
            ratios.append(rates["compiled"] / rates["per step"])
        print(f"{label}: compiled blocks and per step give the same fitness: {'yes' if equal else 'NO'}")
    task_name, robot, world, controller = NETWORKS["RBF 5"]
    box2d_task, box2d_net = make_task(
        task_name, robot, world, controller, engine="box2d", fused=True, steps=args.box2d_steps
    )
    box2d, _ = rate(box2d_task, box2d_net, generation(box2d_net), 1)
    rows.append(("", f"box2d: {box2d_task.path}", box2d, box2d_task.trials * POPULATION, box2d_task.steps))
    print(f"\n{'task':<44} | {'path':<58} | {'B':>4} | {'steps':>5} | {'robot-steps/s':>13}")
    print("-" * 138)
    for task_label, path, value, episodes, steps in rows:
        print(f"{task_label:<44} | {path:<58} | {episodes:>4} | {steps:>5} | {value:>13,.0f}")
    print(f"\nfitness identical on both paths for every network: {'yes' if same else 'NO'}")
    for label, value in compiled.items():
        print(f"GA robot-steps/s (population {POPULATION}, {label}): {value:,.0f}")
    print(f"compiled/per-step ratio (RBF, MLP, Elman): {', '.join(f'{r:.1f}' for r in ratios)}")


if __name__ == "__main__":
    main()
