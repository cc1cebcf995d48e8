"""Monte-Carlo localization speed: one full MCL update (motion model + 2 landmark bearings + 8 IR bumpers
+ the map prior + low-variance resampling) for 2000 and 100000 particles, and the laser likelihood
field for 2000 particles x 181 beams, the numpy path and the numba path side by side.

The E-puck stands in the localization arena (thesis Fig. 2.5) where two landmarks are in view and
three IR sensors feel the wall; every update resamples (``resample_threshold=1``). The numba path
scores every model and the map prior in one compiled pass (``MonteCarloLocalizer.fused``). Both paths
get the same generator, and the bench checks that they end with the same particles. Each case is timed
for ``REPEATS`` updates after one warm-up; the median is reported. Targets (the issue): 2000 particles
<= 1 ms, 100000 <= 50 ms, laser 2000 x 181 <= 5 ms. Run alone with ``.venv/bin/python
bench/localization.py`` (about a minute); the last two lines are the numba path's medians.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np
import yaml

from framework.build import build
from framework.registry import load_registry

REPEATS = 30
REGISTRY = load_registry([])
POSE = np.array([0.95, 0.45, 2.7])  # the red and the green landmark in view
NEAR_WALL = np.array([0.05, 0.45, 1.57])  # the left-side IR sensors on the wall


def world_for(robot, arena=None):
    node = yaml.safe_load((ROOT / "conf" / "world" / "localization_arena.yaml").read_text())
    node.pop("defaults")
    node.update(plugin="batched", **({"arena": arena} if arena else {}))
    return build("world", node, registry=REGISTRY, seed=0, body=robot.body, n_envs=1, n_robots=1, mounted_lights=())


def reading(robot, world, pose, sensor):
    world.reset(np.random.default_rng(0), pose.reshape(1, 1, 3))
    robot.reset(np.random.default_rng(1))
    return robot.sensors[sensor].read(world)[0, 0]


def median_ms(step) -> float:
    step()
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        step()
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def mcl_update(particles: int) -> dict[str, float]:
    robot = build("robot", {"plugin": "epuck"}, registry=REGISTRY, seed=0)
    world = world_for(robot)
    observation = {"camera": reading(robot, world, POSE, "camera"), "ir": reading(robot, world, NEAR_WALL, "ir")}
    assert observation["camera"][:3].sum() == 2 and (observation["ir"] > 235).sum() >= 2, observation
    odometry = np.array([0.002, 0.0001, 0.01])
    out, ends = {}, {}
    for path, compiled in (("numpy", False), ("numba", True)):
        loc = build(
            "localizer",
            {"plugin": "mcl", "particles": particles, "compiled": compiled, "resample_threshold": 1.0},
            registry=REGISTRY,
            seed=0,
            world=world,
            robot=robot,
        )
        loc.reset(np.random.default_rng(7), POSE)
        assert loc.fused == compiled

        def step(loc=loc):
            loc.predict(odometry)
            loc.update(observation)

        out[path] = median_ms(step)
        ends[path] = loc.particles
    assert np.allclose(ends["numpy"], ends["numba"], rtol=0, atol=1e-9), "numpy and numba paths differ"
    return out


def laser_update(particles: int = 2000, beams: int = 181) -> dict[str, float]:
    robot = build(
        "robot",
        {"plugin": "pioneer2", "sensors": {"laser": {"plugin": "laser", "beams": beams}}},
        registry=REGISTRY,
        seed=0,
    )
    world = world_for(robot, {"size": [10, 8], "boxes": [[3, 2, 2, 1.5], [6, 5, 1, 2]]})
    pose = np.array([2.0, 4.0, 0.3])
    scan = reading(robot, world, pose, "laser")
    node = {
        "plugin": "mcl",
        "particles": particles,
        "field_resolution": 0.05,
        "measurements": {"camera": None, "ir": None, "laser": {"plugin": "laser_field", "beam_step": 1}},
    }
    out, scores = {}, {}
    for path, compiled in (("numpy", False), ("numba", True)):
        loc = build("localizer", {**node, "compiled": compiled}, registry=REGISTRY, seed=0, world=world, robot=robot)
        loc.reset(np.random.default_rng(7), pose)
        model, score = loc.measurements["laser"], np.zeros(particles)
        out[path] = median_ms(lambda m=model, p=loc.particles, z=score, c=compiled: m.log_likelihood(p, scan, z, c))
        scores[path] = score / (REPEATS + 1)
    assert np.allclose(scores["numpy"], scores["numba"], rtol=1e-9), "numpy and numba laser scores differ"
    return out


def main() -> None:
    print(f"median of {REPEATS} updates, ms          numpy     numba")
    results = {}
    for n in (2000, 100000):
        results[n] = mcl_update(n)
        print(f"MCL update, {n:6d} particles        {results[n]['numpy']:8.2f}  {results[n]['numba']:8.2f}")
    laser = laser_update()
    print(f"laser field, 2000 x 181 beams        {laser['numpy']:8.2f}  {laser['numba']:8.2f}")
    for n in (2000, 100000):
        print(f"MCL update ms ({n} particles): {results[n]['numba']:.2f}")


if __name__ == "__main__":
    main()
