"""What the single and the vector environment share: an experiment composed as the ``embodied``
command composes it, its robot and task built by its runner as for a learner, the spaces of the
task's sensorimotor loop, and episodes that start at a chosen trial.

Composition: the command line ``experiment=NAME`` plus the overrides goes through the CLI's own
check (``framework.preflight.preflight``: the registry loaded, every schema in Hydra's ConfigStore,
one-line errors naming the key) and is then composed with Hydra's compose API from the project's
``conf``. Hydra's global state is set aside meanwhile, so an environment can be built inside a Hydra
app. A composition is cached per experiment and overrides (read-only), because building an
environment again (``SyncVectorEnv``, ``check_env``) is common and composing takes most of a second.

Building: the task is built as the ``evolve`` runner builds it (``plugins.tasks.building.build_task``),
so the environment's task, with its world cache and sensorimotor loop, is the one a learner is
scored on.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from gymnasium import spaces
from omegaconf import DictConfig, OmegaConf

from framework.errors import ComponentError, ConfigError
from framework.interfaces import Robot, World
from framework.registry import Registry
from plugins.sensors.preprocess import Pairing, Perception, Proximity
from plugins.tasks.base import EpisodeTask
from plugins.tasks.loop import SensorimotorLoop


@contextmanager
def hydra_set_aside() -> Iterator[None]:
    """Hydra's global state cleared for a composition of our own, and put back afterwards."""
    from hydra.core.global_hydra import GlobalHydra
    from hydra.initialize import get_gh_backup, restore_gh_from_backup

    backup = get_gh_backup()
    GlobalHydra.instance().clear()
    try:
        yield
    finally:
        restore_gh_from_backup(backup)


@functools.lru_cache(maxsize=32)
def composed(experiment: str, overrides: tuple[str, ...]) -> DictConfig:
    """The read-only config of ``embodied experiment=<experiment> <overrides>``; a one-line
    ``ConfigError`` for an unknown experiment or a bad override."""
    from hydra import compose, initialize_config_dir

    from framework.cli import CONF_DIR
    from framework.preflight import preflight

    argv = [f"experiment={experiment}", *overrides]
    with hydra_set_aside():
        error = preflight(argv, CONF_DIR)
        if error is not None:
            raise ConfigError(error)
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3", job_name="embodied"):
            cfg = compose(config_name="config", overrides=argv)
    OmegaConf.set_readonly(cfg, True)
    return cfg


@dataclass
class Experiment:
    """A composed experiment and what the environments take from it: its single-robot task and robot."""

    name: str
    cfg: DictConfig
    registry: Registry
    robot: Robot
    task: EpisodeTask


def build_experiment(experiment: str, overrides: Sequence[str] = ()) -> Experiment:
    """Compose ``experiment`` with ``overrides`` (Hydra override strings) and build its robot and task."""
    from framework.config import registry_for
    from framework.pipeline import RunContext
    from plugins.tasks.building import build_task

    if isinstance(overrides, str) or not all(isinstance(o, str) for o in overrides):
        raise ConfigError(f"overrides: a list of Hydra overrides such as ['task.steps=200'], got {overrides!r}")
    cfg = composed(str(experiment), tuple(overrides))
    # Nothing is written: a runner that tried would fail on the folder os.devnull.
    ctx = RunContext(cfg, Path(os.devnull), registry_for(cfg))
    for role in ("robot", "world", "task"):
        if cfg.get(role) is None:
            raise ConfigError(f"experiment '{experiment}' has no {role}: choose one, e.g. {role}=...")
    robot = ctx.build("robot", cfg.robot, where="robot")
    task = build_task(ctx, robot, cfg.world, "world")
    if not isinstance(task, EpisodeTask) or task.n_robots != 1:
        raise ConfigError(
            f"experiment '{experiment}': task '{cfg.task.plugin}' is not a single-robot episode "
            "task; the environments control one robot"
        )
    return Experiment(str(experiment), cfg, ctx.registry, robot, task)


# ----------------------------------------------------------------------------------------- spaces
def action_space() -> spaces.Box:
    """Left and right wheel commands as fractions of the maximum wheel speed."""
    return spaces.Box(-1.0, 1.0, (2,), np.float32)


def stage_bounds(stage, size: int, low: np.ndarray, high: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The range of each of the ``size`` outputs of a preprocessor whose inputs lie in ``[low, high]``;
    unbounded for a preprocessor whose range is not known here."""
    if isinstance(stage, Perception):
        return np.zeros(size), np.full(size, float(len(stage.upper)))
    if isinstance(stage, Pairing):
        reduce = np.max if stage.reduce == "max" else np.mean
        return np.array([reduce(low[g]) for g in stage.groups]), np.array([reduce(high[g]) for g in stage.groups])
    if isinstance(stage, Proximity):
        return np.zeros(size), np.ones(size)
    return np.full(size, -np.inf), np.full(size, np.inf)


def observation_space(loop: SensorimotorLoop) -> spaces.Box:
    """The rows of ``loop.observe``: the input sensors' spec ranges (over their maximum with
    ``normalise``) carried through the preprocessors; extra inputs unbounded."""
    specs = [loop.robot.sensors[name].spec for name in loop.inputs]
    low = np.concatenate([np.full(s.channels, float(s.low)) for s in specs])
    high = np.concatenate([np.full(s.channels, float(s.high)) for s in specs])
    if loop.normalise:
        low, high = low * loop.input_scale, high * loop.input_scale
    for stage, size in zip(loop.preprocess, loop.sizes[1:]):
        low, high = stage_bounds(stage, size, low, high)
    low = np.concatenate([low, np.full(loop.extra_inputs, -np.inf)])
    high = np.concatenate([high, np.full(loop.extra_inputs, np.inf)])
    return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)


def wheel_commands(actions, shape: tuple[int, ...]) -> np.ndarray:
    """The agent's actions as ``float64[B, 2]`` clipped to [-1, 1], as gymnasium's own continuous-control
    environments clip theirs; NaN is left for the loop to reject."""
    actions = np.asarray(actions, dtype=np.float64)
    if actions.shape != shape:
        raise ComponentError(
            f"the agent's actions have shape {list(actions.shape)}, the action space's is {list(shape)}"
        )
    return np.clip(actions, -1.0, 1.0).reshape(-1, 2)


# --------------------------------------------------------------------------------------- episodes
def episode_generator(np_random: np.random.Generator) -> np.random.Generator:
    """The generator of one batch of episodes, seeded by four draws of the environment's ``np_random``
    exactly as ``EpisodeTask.run`` seeds its own from the generator it is given; so an episode after
    ``reset(seed=s)`` draws what ``task.run(controller, np.random.default_rng(s))`` draws."""
    return np.random.default_rng(np.random.SeedSequence(np_random.integers(0, 2**63, size=4).tolist()))


class TrialStarts:
    """The world as ``EpisodeTask.begin`` sees it when episode row ``b`` runs trial ``trials[b]``:
    ``begin`` with one policy places the task's start poses ``[trials, R, 3]``, and ``reset`` puts row
    ``b`` at its trial's pose. Everything else is the world itself."""

    def __init__(self, world: World, trials: np.ndarray):
        self._world, self._trials = world, np.asarray(trials, dtype=np.int64)

    def reset(self, rng: np.random.Generator, poses: np.ndarray) -> None:
        self._world.reset(rng, np.asarray(poses)[self._trials])

    def __getattr__(self, name: str):
        return getattr(self._world, name)


def begin_episodes(task: EpisodeTask, world: World, trials: np.ndarray, rng: np.random.Generator):
    """Start every episode of ``world`` (row b at trial ``trials[b]``) as ``EpisodeTask.run`` starts
    them: ``(episode state, extra inputs, first observations, proximity)``."""
    episode = task.begin(TrialStarts(world, trials), rng, 1)
    task.robot.reset(rng)
    extra = task.extra(world)
    obs, proximity = task.loop.observe(world, extra, check=True)
    return episode, extra, obs, proximity
