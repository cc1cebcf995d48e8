"""Learning hot loop speed: robot-steps per second of one GA generation through ``task.evaluate``.

One robot-step = one time step of one robot as a learning run spends it: sensors (ray casts, sensor
model, noise), preprocessing, controller, motor stages, world step and the task's per-step reward
(``EpisodeTask.run``). Measured on the same GA generation (the initial population of the ``ga``
learner, population 100) of experiment 1's task, the thesis' section 1.4.1: ``obstacle_avoidance``
with its defaults (2 trials x 800 steps: B = 200 episodes of one E-puck), RBF 5 units, Table 1.1
perceptions and pairing, motor quantisation, ``conf/world/epuck_training_maze.yaml``:

- ``fused``: the task as the experiment builds it (``fused: true``, ``plugins.tasks.fused.FusedLoop``:
  after the first step, the episodes run in compiled blocks of many steps, reward included);
- ``generic``: the same task with ``fused: false`` (``SensorimotorLoop.step``), the same fitness;
- ``box2d``: world engine box2d (the generic path; the fused one needs the batched engine), only
  ``--box2d-steps`` steps per trial (default 20) since it is slow;
- ``exploration``: task ``exploration`` (Khepera, MLP 5, ``conf/world/khepera_exploration_maze.yaml``,
  4 trials: B = 400), ``--exploration-steps`` steps per trial (default 200), fused and generic.

Then a profile of one fused generation by part (cProfile for the compiled blocks and the glue, the
blocks' parts timed apart; see ``profile``). The
last two lines are ``GA robot-steps/s (fused, population 100): N`` and ``fused/generic speed
ratio: X``. Run alone with ``.venv/bin/python bench/learning.py``; about 15 s (numba's
cache warm). The speed of a shared machine varies from minute to minute: compare rates from one run,
and see ``bench/world.py --quick`` for the engine alone at the same moment.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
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


def make_task(task: str, robot: str, world: str, controller: str, engine: str = "batched", **fields):
    """``(task, controller)`` built as the evolve runner builds them (schema defaults plus ``fields``)."""
    robot = build("robot", {"plugin": robot}, registry=REGISTRY, seed=0)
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
    net = task.make_controller(lambda **kw: build("controller", {"plugin": controller}, registry=REGISTRY, **kw))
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


# cProfile entries (file name ending, function) of the compiled episode blocks; the rest of the time is glue
BLOCK_KERNEL = ("fused.py", "_rbf_steps")
RAYS = "ray casts (the world's kernel)"
STEP = "world step (the world's kernel)"
EXP = "RBF units' exp"
REST = "sensor model, preprocessing, RBF, motor stages, reward (the rest of the blocks)"
NOISE = "sensor noise draws (numpy, a block at a time, on a second thread while the blocks run)"
GLUE = "Python glue: EpisodeTask.run, block set-up, the first step (generic), waiting for draws, cProfile itself"


def timed_apart(call, times: int) -> float:
    """Seconds ``times`` calls of ``call`` take (parts of one compiled call, or numpy's C methods, which
    cProfile books to their caller)."""
    call()
    started = time.perf_counter()
    for _ in range(times):
        call()
    return time.perf_counter() - started


def profile(task, net, population) -> dict[str, float]:
    """Share of one fused generation's main-thread time per part, and the sensor noise draws' time as a
    share of it (they run on a second thread, ahead of the blocks). cProfile gives the compiled blocks'
    time and the rest; within the blocks, the world's kernels and the units' ``exp`` are timed apart (as
    many calls as the blocks make, on the world as the generation left it; their call overhead is
    counted with them), as are the noise draws."""
    net.load(population)
    profiler = cProfile.Profile()
    profiler.runcall(task.evaluate, net, np.random.default_rng(1))
    stats = pstats.Stats(profiler).stats
    blocks = sum(
        entry[2]
        for (filename, _, name), entry in stats.items()
        if filename.endswith(BLOCK_KERNEL[0]) and name == BLOCK_KERNEL[1]
    )  # the block kernel's own time
    total = sum(entry[2] for entry in stats.values())
    episodes, steps = len(population) * task.trials, task.steps - 1  # the first step is a generic one
    world, sensor = task.world(episodes), task.robot.sensors[task.loop.proximity]
    plan = task.loop._plan(world, net)
    shares = {
        RAYS: timed_apart(
            lambda: world.cast_rays_flat(sensor.ray_angles, sensor.ray_offsets, sensor.max_range, group=sensor.n_rays),
            steps,
        ),
        STEP: timed_apart(lambda: world.step_flat(plan.vl, plan.vr), steps),
    }
    net.load(np.repeat(population, task.trials * task.n_robots, axis=0))
    codes = np.random.default_rng(0).integers(0, 7, (len(net.params), net.n_inputs))  # Table 1.1 perceptions
    exponent = -((codes[:, None, :] - net.centres) ** 2).sum(-1) / (np.abs(net.widths) + 1e-6) ** 2
    phi = np.empty_like(exponent)
    shares[EXP] = timed_apart(lambda: np.exp(exponent, out=phi), steps)
    shares[REST] = max(0.0, blocks - sum(shares.values()))
    shares[GLUE] = max(0.0, total - blocks)
    main = {part: seconds / sum(shares.values()) for part, seconds in shares.items()}
    draws = np.empty(steps * episodes * task.n_robots * sensor.spec.channels)
    noise = np.random.default_rng(0)
    return main, timed_apart(lambda: noise.standard_normal(out=draws), 1) / sum(shares.values())


def main(argv=None) -> None:
    global REGISTRY
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed generations per batched cell (best counts)")
    parser.add_argument("--box2d-steps", type=int, default=20, help="steps per trial on the box2d engine")
    parser.add_argument("--exploration-steps", type=int, default=200, help="steps per trial of the exploration task")
    args = parser.parse_args(argv)
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    REGISTRY = load_registry([])
    experiment = dict(task="obstacle_avoidance", robot="epuck", world="epuck_training_maze", controller="rbf")
    fused_task, net = make_task(**experiment, fused=True)
    population = generation(net)
    print(
        f"One GA generation of experiment 1: population {POPULATION}, {fused_task.trials} trials x "
        f"{fused_task.steps} steps (B = {POPULATION * fused_task.trials} episodes), {os.cpu_count()} CPUs, "
        "numba on one thread (the fused path draws its noise on a second one)\n"
    )
    fused, fitness = rate(fused_task, net, population, args.repeats)
    generic_task, generic_net = make_task(**experiment, fused=False)
    generic, generic_fitness = rate(generic_task, generic_net, population, max(1, args.repeats - 1))
    box2d_task, box2d_net = make_task(**experiment, engine="box2d", fused=False, steps=args.box2d_steps)
    box2d, _ = rate(box2d_task, box2d_net, population, 1)
    explore = dict(
        task="exploration",
        robot="khepera",
        world="khepera_exploration_maze",
        controller="mlp",
        steps=args.exploration_steps,
    )
    rows = [
        ("obstacle_avoidance, E-puck, RBF 5 (experiment 1)", "fused", fused, fused_task.steps),
        ("", "generic", generic, generic_task.steps),
        ("", "box2d (generic)", box2d, box2d_task.steps),
    ]
    explore_rates = {}
    for label in ("fused", "generic"):
        task, mlp = make_task(**explore, fused=label == "fused")
        explore_rates[label], _ = rate(task, mlp, generation(mlp), 1)
        rows.append(
            ("exploration, Khepera, MLP 5" if label == "fused" else "", label, explore_rates[label], task.steps)
        )
    print(f"{'task':<50} | {'path':<15} | {'steps':>5} | {'robot-steps/s':>13}")
    print("-" * 93)
    for task_label, path, value, steps in rows:
        print(f"{task_label:<50} | {path:<15} | {steps:>5} | {value:>13,.0f}")
    same = np.array_equal(fitness, generic_fitness)
    print(
        f"\nfused and generic fitness identical: {'yes' if same else 'NO'}; fused/box2d: {fused / box2d:,.0f}x; "
        f"exploration fused/generic: {explore_rates['fused'] / explore_rates['generic']:.1f}x\n"
    )
    print("Where a fused generation's time goes (cProfile, experiment 1), on the main thread:")
    main, drawing = profile(fused_task, net, population)
    for part, share in main.items():
        print(f"  {share:6.1%}  {part}")
    print(f"and on the drawing thread, overlapped: {drawing:.1%} of that time, {NOISE}")
    print(f"\nGA robot-steps/s (fused, population {POPULATION}): {fused:,.0f}")
    print(f"fused/generic speed ratio: {fused / generic:.1f}")


if __name__ == "__main__":
    main()
