"""World engines (kind ``world``): ``batched`` and ``box2d``, behind one ``World`` interface.

A ``conf/world`` option selects the engine with ``engine:`` and its node's ``plugin`` follows it
(``plugin: ${.engine}``), so ``world.engine=box2d`` on the command line switches the engine of any
experiment. The engines themselves are in ``framework.world``; the ROS maps are in ``maps/`` here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from framework.errors import ConfigError
from framework.hookspecs import hookimpl
from framework.world.batched import BatchedWorld
from framework.world.box2d import Box2DWorld


@dataclass
class WorldConfig:
    arena: Any = None            # an arena mapping (conf/world/*.yaml), an arena YAML path or a ROS map YAML
    engine: str = "batched"      # batched or box2d; the node's plugin follows it
    name: str = ""               # the arena's name, used in messages (conf/world/<name>.yaml)
    dt: float = 0.032            # s; thesis 1.4: "One simulation step took 32 ms"
    collision: str = "stop"      # stop: a crashed robot keeps its position (it still turns); slide: pushed out
    start: str = "listed"        # listed, choice or random (framework.world.base.ArenaWorld)
    clearance: float = 0.01      # m from walls and other robots for random start poses
    scale: float = 10.0          # box2d only: Box2D units per metre
    light_height: float = 0.03   # m, a robot's bulb (thesis 1.5: 3 cm)
    light_intensity: float = 1.0


def _make(engine_cls, own: str):
    def make(engine: str = own, arena: Any = None, name: str = "", scale: float = 10.0, body=None,
             n_envs: int = 1, n_robots: int = 1, mounted_lights=(), **kwargs):
        if engine != own:
            raise ConfigError(f"world: engine '{engine}' but the node's plugin is '{own}'; set both or use "
                              "plugin: ${.engine}")
        if arena is None:
            raise ConfigError(f"world{' ' + name if name else ''}: no arena given (world.arena)")
        if body is None:
            raise ConfigError("world: needs the robot's body (build it with body=robot.body)")
        where = f"conf/world/{name}.yaml" if name else "world"
        extra = {"scale": scale} if engine_cls is Box2DWorld else {}
        return engine_cls(arena, body, n_envs=n_envs, n_robots=n_robots, mounted_lights=mounted_lights,
                          where=where, **kwargs, **extra)

    make.__doc__ = (engine_cls.__doc__ or "").strip().splitlines()[0]
    make.__module__ = engine_cls.__module__
    make.__name__ = make.__qualname__ = engine_cls.__name__
    return make


batched = _make(BatchedWorld, "batched")
box2d = _make(Box2DWorld, "box2d")


@hookimpl
def register_components(register):
    register("world", "batched", batched, WorldConfig)
    register("world", "box2d", box2d, WorldConfig)
