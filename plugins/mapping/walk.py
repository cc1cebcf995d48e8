"""A controller's random walk that maps an arena at the true poses (thesis 2.2: known poses, no SLAM): the
``build_map`` runner's tour, and the map ``localization`` builds before Table 2.1's runs."""

from __future__ import annotations

import numpy as np


def random_walk(ctx, robot, world, controller, loop, mapper, sensor: str, steps: int, map_every: int, who: str):
    """Drive ``controller`` (loaded with its initial parameters in every episode) through ``loop`` in ``world``
    for ``steps`` steps from a reset by the run's ``world`` and ``robot`` generators, integrating ``sensor``'s
    readings into ``mapper`` every ``map_every`` steps; ``mapper.occupancy_grid()`` is then the map. The true
    positions driven, ``[steps + 1, B, 2]``."""
    controller.load(np.repeat(np.asarray(controller.initial_params(), np.float64)[None], world.n_envs, axis=0))
    reader = robot.sensors[sensor]
    mapper.start(world.arena.bounds, reader)
    world.reset(ctx.rng("world"))
    robot.reset(ctx.rng("robot"))
    controller.reset()
    trajectory = np.zeros((steps + 1, world.n_envs, 2))
    trajectory[0] = world.poses[:, 0, :2]
    for t in ctx.progress(range(steps), total=steps, desc="mapping walk"):
        if t % map_every == 0:
            mapper.update(world.poses, reader.read(world))
        obs, _ = loop.observe(world, check=t == 0)
        loop.drive(world, controller.act(obs), who=who)
        trajectory[t + 1] = world.poses[:, 0, :2]
    return trajectory
