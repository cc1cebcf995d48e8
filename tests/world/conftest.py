"""Fixtures of the world tests: the registry, robot bodies, small arenas, config loading."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from framework.interfaces import RobotBody
from framework.registry import load_registry
from plugins.robots import hardware as hw

ROOT = Path(__file__).resolve().parents[2]
CONF = ROOT / "conf"

EPUCK_BODY = RobotBody(
    radius=hw.EPUCK_RADIUS,
    axle=hw.EPUCK_AXLE,
    wheel_radius=hw.EPUCK_WHEEL_RADIUS,
    max_wheel_speed=hw.EPUCK_MAX_STEPS,
    metres_per_unit=hw.EPUCK_METRES_PER_STEP,
    motor_units="steps/s",
)

# 1 x 1 m box with one inner wall and one cylinder; free space on the left half.
SMALL = {
    "units": "cm",
    "size": [100, 100],
    "walls": [[60, 0, 60, 70]],
    "circles": [[80, 80, 5]],
    "zones": [
        {"name": "home", "center": [20, 20], "radius": 10, "floor": True},
        {"name": "hidden", "rect": [30, 60, 50, 90]},
    ],
    "landmarks": [
        {"position": [2.5, 50], "size": 5, "colour": "red"},
        {"position": [50, 97.5], "size": 5, "colour": "green"},
    ],
    "lights": [{"position": [30, 30], "intensity": 1.0, "height": 3}],
    "start_poses": [[20, 50, 0], [40, 50, 180], [30, 20, 90]],
}


@pytest.fixture(scope="session")
def registry():
    return load_registry()


@pytest.fixture
def body():
    return EPUCK_BODY


def schema_defaults() -> dict:
    """The world schema's defaults (``plugins.worlds.WorldConfig``): the one place they live."""
    from plugins.worlds import WorldConfig

    return dataclasses.asdict(WorldConfig())


def world_node(name: str) -> dict:
    """A ``conf/world`` option as ``build`` gets it: the schema's defaults, then what the YAML states
    (its ``defaults:`` list, ``[base_<plugin>, _self_]``, names that schema)."""
    raw = OmegaConf.load(CONF / "world" / f"{name}.yaml")
    raw.pop("defaults", None)
    return OmegaConf.to_container(OmegaConf.merge(OmegaConf.create(schema_defaults()), raw), resolve=True)


def world_names() -> list[str]:
    return sorted(p.stem for p in (CONF / "world").glob("*.yaml"))


def make_world(engine: str, arena=SMALL, body=EPUCK_BODY, n_envs=2, n_robots=1, **kw):
    """An engine's world built directly, its parameters the schema's defaults unless ``kw`` sets them."""
    from plugins.worlds import engine_class

    params = {k: v for k, v in schema_defaults().items() if k not in ("arena", "engine", "name")}
    if engine != "box2d":
        params.pop("scale")
    return engine_class(engine)(arena, body, n_envs=n_envs, n_robots=n_robots, **{**params, **kw})


def poses(*rows, n_envs=None):
    """``[B, R, 3]`` from rows of (x m, y m, theta rad) per episode (one robot each)."""
    a = np.array(rows, dtype=np.float64).reshape(len(rows), -1, 3)
    return a if n_envs is None else np.repeat(a, n_envs, axis=0)
