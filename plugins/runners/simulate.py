"""Runner ``simulate``: a robot with a controller in a world for a number of steps; metrics and pictures.

Builds ``robot``, ``world`` and ``controller`` from the experiment's config; the controller sees the
chosen sensors (``inputs``) through the ``preprocess`` chain and its outputs (fractions of the maximum
wheel speed, in [-1, 1]) are turned into motor units and passed through ``postprocess`` (e.g. motor
quantisation). Writes ``figures/trajectory.png`` and ``trajectories.npz`` (episode ``episode``, for the report's
replay) and, with ``gif: true``,
``figures/episode.gif``; returns distance travelled, crashes and zone visits (the wall-clock speed goes
to ``timings.json``).

Policies (the contract of ``framework.interfaces.Controller``): with ``policy: per_episode`` the
``n_envs`` episodes have one policy each, shared by the episode's ``n_robots`` robots; with
``policy: per_robot`` every robot has its own (``n_envs * n_robots`` policies). The controller gets
one row per robot (row ``e * n_robots + r``) and is loaded with its own ``initial_params()`` in
every policy, or with ``params``: a ``.npy`` or ``.json`` file holding ``[n_params]`` (every policy)
or ``[policies, n_params]``.

The first step checks every sensor's readings against its spec, every preprocessor's output against
its size, and the controller's commands (shape ``[n_envs * n_robots, 2]``, finite): a component that
breaks its contract is a ``ComponentError`` naming it (exit 1), not bad input.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from framework.build import component_field
from framework.errors import ComponentError, ConfigError, UserError
from framework.hookspecs import hookimpl
from framework.interfaces import Preprocessor, Runner
from framework.schema import bounded
from plugins.controllers.params import load_params
from plugins.tasks.loop import SensorimotorLoop

POLICIES = ("per_episode", "per_robot")


@dataclass
class SimulateConfig:
    steps: int = bounded(800, ge=0)  # thesis 1.4: N_S = 800 simulation steps per trial
    n_envs: int = bounded(1, ge=1)  # independent episodes run side by side
    n_robots: int = bounded(1, ge=1)  # robots per episode
    policy: str = "per_episode"  # per_episode: the episode's robots share one policy; per_robot
    params: Optional[str] = None  # .npy/.json of [n_params] or [policies, n_params]; None: the
    # controller's own (initial_params)
    inputs: Optional[list[str]] = None  # robot sensors the controller sees (None: all, in order)
    preprocess: list[Any] = component_field("preprocessor", default_factory=list)  # on the observations
    postprocess: list[Any] = component_field("preprocessor", default_factory=list)  # on the motor commands
    stop_on_crash: bool = False  # freeze an episode at its first crash (thesis 1.5)
    figure: bool = True
    gif: bool = False
    gif_every: int = bounded(4, ge=1)  # one GIF frame per this many steps
    episode: int = 0  # which episode the pictures show

    def __post_init__(self):
        if self.policy not in POLICIES:
            raise ConfigError(f"policy: '{self.policy}' is not one of {', '.join(POLICIES)}")


def read_params(path: str, n_params: int, policies: int, where: str = "runner.params") -> np.ndarray:
    """``float[policies, n_params]`` from a file of ``[n_params]`` (broadcast) or ``[policies, n_params]``."""
    values = load_params(path, n_params, where, rows=str(policies))
    if len(values) not in (1, policies):
        raise UserError(
            f"{where}: {path} has {len(values)} parameter rows; this run has {policies} policies "
            f"([{n_params}] or [{policies}, {n_params}])"
        )
    return np.broadcast_to(values, (policies, n_params)).copy()


class Simulate(Runner):
    """Run a controller on a robot in a world and record trajectories, crashes and zone visits."""

    metric_names = (
        "engine",
        "arena",
        "steps",
        "episodes",
        "robots",
        "policies",
        "controller_inputs",
        "distance_m",
        "distance_m_per_episode",
        "crash_steps",
        "episodes_with_crash",
        "zones",
        "zone_visits_mean",
        "final_pose",
    )

    def __init__(self, config: SimulateConfig, *, preprocess: list[Preprocessor], postprocess: list[Preprocessor]):
        c = self.config = config
        self.steps, self.n_envs, self.n_robots, self.policy, self.params = (
            c.steps,
            c.n_envs,
            c.n_robots,
            c.policy,
            c.params,
        )
        self.inputs = None if c.inputs is None else list(c.inputs)
        self.preprocess, self.postprocess = list(preprocess), list(postprocess)
        self.stop_on_crash, self.figure, self.gif, self.gif_every, self.episode = (
            c.stop_on_crash,
            c.figure,
            c.gif,
            c.gif_every,
            c.episode,
        )

    @property
    def policies(self) -> int:
        """Number of distinct policies: one per episode, or one per robot (``policy: per_robot``)."""
        return self.n_envs * (self.n_robots if self.policy == "per_robot" else 1)

    def setup(self, ctx):
        """``(robot, world, controller)`` built from the config, the controller loaded; ``self.loop`` the
        sensorimotor loop around it."""
        cfg = ctx.cfg
        ctx.require("simulate", "robot", "world", "controller")
        robot = ctx.build("robot", cfg.robot, where="robot")
        world = ctx.build(
            "world",
            cfg.world,
            where="world",
            body=robot.body,
            n_envs=self.n_envs,
            n_robots=self.n_robots,
            mounted_lights=robot.mounted_lights,
        )
        self.loop = SensorimotorLoop(robot, self.inputs, self.preprocess, self.postprocess, where="runner")
        controller = ctx.build(
            "controller", cfg.controller, where="controller", n_inputs=self.loop.n_inputs, n_outputs=2
        )
        self.controller_name = f"controller '{cfg.controller.get('plugin')}'"
        controller.load(self.policy_rows(controller))
        return robot, world, controller

    def policy_rows(self, controller) -> np.ndarray:
        """``[n_envs * n_robots, n_params]``: each robot's row of its policy's parameters."""
        n = int(controller.n_params)
        if self.params is not None:
            params = read_params(self.params, n, self.policies)
        else:
            initial = np.asarray(controller.initial_params(), dtype=np.float64)
            if initial.shape != (n,):
                raise ComponentError(
                    f"{self.controller_name}: initial_params() returned shape {list(initial.shape)}, "
                    f"expected [{n}] (n_params)"
                )
            params = np.broadcast_to(initial, (self.policies, n))
        return params if self.policy == "per_robot" else np.repeat(params, self.n_robots, axis=0)

    def run(self, ctx):
        robot, world, controller = self.setup(ctx)
        name = self.controller_name
        B, R = world.n_envs, world.n_robots
        world.reset(ctx.rng("world"))
        robot.reset(ctx.rng("robot"))
        controller.reset()
        e = min(max(self.episode, 0), B - 1)
        trajectory = np.zeros((self.steps + 1, R, 3))
        crash_trace = np.zeros((self.steps + 1, R), dtype=bool)
        trajectory[0] = world.poses[e]
        distance = np.zeros((B, R))
        crash_steps = np.zeros((B, R), dtype=np.int64)
        visited = world.in_zones()
        alive = np.ones(B, dtype=bool)
        started = time.perf_counter()
        last = world.poses[..., :2]
        for t in ctx.progress(range(self.steps), total=self.steps, desc="simulate"):
            obs, _ = self.loop.observe(world, check=t == 0)
            _, crashed = self.loop.drive(world, controller.act(obs), alive if self.stop_on_crash else None, name)
            poses = world.poses
            distance += np.hypot(*(poses[..., :2] - last).transpose(2, 0, 1))
            last = poses[..., :2]
            crash_steps += crashed
            if self.stop_on_crash:
                alive &= ~crashed.any(axis=1)
            visited |= world.in_zones()
            trajectory[t + 1] = poses[e]
            crash_trace[t + 1] = crashed[e]
        seconds = time.perf_counter() - started
        metrics = {
            "engine": ctx.cfg.world.get("engine", "?"),
            "arena": world.arena.name,
            "steps": self.steps,
            "episodes": B,
            "robots": R,
            "policies": self.policies,
            "controller_inputs": int(controller.n_inputs),
            "distance_m": float(distance.mean()),
            "distance_m_per_episode": distance.sum(axis=1).tolist() if B <= 16 else None,
            "crash_steps": int(crash_steps.sum()),
            "episodes_with_crash": int((crash_steps.sum(axis=1) > 0).sum()),
            "zones": world.zone_names,
            "zone_visits_mean": float(visited.any(axis=1).sum(axis=-1).mean()) if world.zone_names else 0.0,
            "final_pose": np.round(world.poses[e], 4).tolist(),
        }
        # Wall-clock speed varies from run to run, so it stays out of the (deterministic) metrics.
        ctx.write_json(
            "timings.json", {"seconds": seconds, "robot_steps_per_s": B * R * self.steps / max(seconds, 1e-9)}
        )
        if self.figure:
            from plugins.worlds.render import trajectory_figure

            title = f"{world.arena.name}: {ctx.cfg.controller.get('plugin')} ({metrics['engine']}, {self.steps} steps)"
            fig = trajectory_figure(
                world.arena,
                trajectory,
                robot.body.radius,
                world.zone_centres[e],
                crash_trace,
                title,
                bulbs=robot.mounted_lights,
            )
            ctx.save_figure(fig, "figures/trajectory.png")
            from plugins.worlds.replay import save_trajectories

            save_trajectories(
                ctx,
                world.arena,
                {"robot" if R == 1 else "robots": trajectory},
                dt=world.dt,
                radius=robot.body.radius,
                title=title,
                zone_centres=world.zone_centres[e],
            )
        if self.gif:
            from plugins.worlds.render import episode_gif

            episode_gif(
                world.arena,
                trajectory,
                robot.body.radius,
                ctx.path("figures/episode.gif"),
                every=self.gif_every,
                zone_centres=world.zone_centres[e],
                bulbs=robot.mounted_lights,
            )
        return {k: v for k, v in metrics.items() if v is not None}


@hookimpl
def register_components(register):
    register("runner", "simulate", Simulate, SimulateConfig)
