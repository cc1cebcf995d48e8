"""Building a run's task: what the ``evolve`` runner and the Gymnasium environments (``plugins.gym``) share."""

from __future__ import annotations


def build_task(ctx, robot, world_node, where: str):
    """The run's task node built with ``robot`` and a ``make_world`` of ``world_node`` (config path ``where``)."""

    def make_world(n_envs, **overrides):
        deps = {
            "body": robot.body,
            "n_envs": n_envs,
            "n_robots": 1,
            "mounted_lights": robot.mounted_lights,
            **overrides,
        }
        return ctx.build("world", world_node, where=where, **deps)

    return ctx.build("task", ctx.cfg.task, where="task", robot=robot, make_world=make_world)
