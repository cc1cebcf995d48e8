"""World engines (kind ``world``): ``batched`` and ``box2d``, behind one ``World`` interface.

A ``conf/world`` option selects the engine with ``engine:`` and its node's ``plugin`` follows it
(``plugin: ${.engine}``), so ``world.engine=box2d`` on the command line switches the engine of any
experiment. The engines are ``batched.py`` (numba kernels in ``kernels.py``) and ``box2d.py``; they
share ``framework.world.base.ArenaWorld``. Pictures are ``render.py``.

``MAPS_DIR`` (``maps/`` here, the ROS maps shipped with the project) is the folder both engines search
last for an arena's ``map:`` (``ArenaWorld.maps_dirs``); an arena file's own folder and the current
directory come first (``framework.world.arena``).

Loading this plugin imports neither numba nor Box2D nor matplotlib: an engine's module is imported
when a world of it is first built.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from framework.errors import ConfigError
from framework.hookspecs import hookimpl
from framework.schema import bounded
from framework.world.base import COLLISION_MODES, START_MODES

MAPS_DIR = Path(__file__).resolve().parent / "maps"


@dataclass
class WorldConfig:
    """The ranges and choices ``framework.world.base.ArenaWorld`` accepts, checked with the config (and there
    again for a world built directly)."""

    arena: Any = None  # an arena mapping (conf/world/*.yaml), an arena YAML path or a ROS map YAML
    engine: str = "batched"  # batched or box2d; the node's plugin follows it
    name: str = ""  # the arena's name, used in messages (conf/world/<name>.yaml)
    dt: float = bounded(0.032, gt=0, le=3600)  # s; thesis 1.4: "One simulation step took 32 ms"
    collision: str = "stop"  # stop: a crashed robot keeps its position (it still turns); slide: pushed out
    start: str = "listed"  # listed, choice or random (framework.world.base.ArenaWorld)
    clearance: float = bounded(0.01, ge=0, le=1e3)  # m from walls and other robots for random start poses
    scale: float = bounded(10.0, gt=0)  # box2d only: Box2D units per metre
    light_height: float = bounded(0.03, ge=-1e3, le=1e3)  # m, a robot's bulb (thesis 1.5: 3 cm)
    light_intensity: float = bounded(1.0, ge=0, le=1e6)

    def __post_init__(self):
        for name, choices in (("engine", tuple(ENGINES)), ("collision", COLLISION_MODES), ("start", START_MODES)):
            if getattr(self, name) not in choices:
                raise ConfigError(f"{name}: one of {', '.join(choices)}, got {getattr(self, name)!r}")
        for name in ("dt", "clearance", "light_height", "light_intensity"):
            if not math.isfinite(getattr(self, name)):
                raise ConfigError(f"{name}: must be a finite number, got {getattr(self, name)!r}")


# (module, class, first line of its docstring): imported only when a world of that engine is built
ENGINES = {
    "batched": (
        "plugins.worlds.batched",
        "BatchedWorld",
        "B episodes of R differential-drive robots as array operations (numba kernels, one thread).",
    ),
    "box2d": (
        "plugins.worlds.box2d",
        "Box2DWorld",
        "One Box2D world per episode; slow (Python per body and per ray) but physically faithful.",
    ),
}


def engine_class(engine: str) -> type:
    """The engine's ``ArenaWorld`` subclass, importing its module."""
    module, cls, _ = ENGINES[engine]
    return getattr(importlib.import_module(module), cls)


def _make(own: str):
    module, cls_name, doc = ENGINES[own]

    def make(config: WorldConfig, *, body=None, n_envs: int = 1, n_robots: int = 1, mounted_lights=()):
        """``config``: the validated world node; ``body`` (the robot's), ``n_envs``, ``n_robots`` and
        ``mounted_lights``: the run's."""
        c = config
        if c.engine != own:
            raise ConfigError(
                f"world: engine '{c.engine}' but the node's plugin is '{own}'; set both or use plugin: ${{.engine}}"
            )
        if c.arena is None:
            raise ConfigError(f"world{' ' + c.name if c.name else ''}: no arena given (world.arena)")
        if body is None:
            raise ConfigError("world: needs the robot's body (build it with body=robot.body)")
        where = f"conf/world/{c.name}.yaml" if c.name else "world"
        extra = {"scale": c.scale} if own == "box2d" else {}
        return engine_class(own)(
            c.arena,
            body,
            n_envs=n_envs,
            n_robots=n_robots,
            dt=c.dt,
            collision=c.collision,
            start=c.start,
            clearance=c.clearance,
            light_height=c.light_height,
            light_intensity=c.light_intensity,
            mounted_lights=mounted_lights,
            where=where,
            **extra,
        )

    make.__doc__ = doc
    make.__module__ = module
    make.__name__ = make.__qualname__ = cls_name
    return make


# Not named ``batched``/``box2d``: importing the submodules of those names sets them on this package.
make_batched = _make("batched")
make_box2d = _make("box2d")


@hookimpl
def register_components(register):
    register("world", "batched", make_batched, WorldConfig)
    register("world", "box2d", make_box2d, WorldConfig)
