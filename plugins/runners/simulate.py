"""Runner ``simulate``: a robot with a controller in a world for a number of steps; metrics and pictures.

Builds ``robot``, ``world`` and ``controller`` from the experiment's config; the controller sees the
chosen sensors (``inputs``) through the ``preprocess`` chain and its outputs (fractions of the maximum
wheel speed, in [-1, 1]) are turned into motor units and passed through ``postprocess`` (e.g. motor
quantisation). Writes ``figures/trajectory.png`` (episode ``episode``) and, with ``gif: true``,
``figures/episode.gif``; returns distance travelled, crashes and zone visits (the wall-clock speed goes
to ``timings.json``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from framework.errors import ConfigError, UserError
from framework.hookspecs import hookimpl
from framework.interfaces import Runner


@dataclass
class SimulateConfig:
    steps: int = 800                         # thesis 1.4: N_S = 800 simulation steps per trial
    n_envs: int = 1                          # independent episodes run side by side
    n_robots: int = 1                        # robots per episode (all driven by the same controller)
    inputs: Optional[list[str]] = None       # robot sensors the controller sees (None: all, in order)
    preprocess: list[Any] = field(default_factory=list)   # preprocessor nodes on the observations
    postprocess: list[Any] = field(default_factory=list)  # preprocessor nodes on the motor commands
    stop_on_crash: bool = False              # freeze an episode at its first crash (thesis 1.5)
    figure: bool = True
    gif: bool = False
    gif_every: int = 4                       # one GIF frame per this many steps
    episode: int = 0                         # which episode the pictures show


class Simulate(Runner):
    """Run a controller on a robot in a world and record trajectories, crashes and zone visits."""

    def __init__(self, **params):
        self.p = SimulateConfig(**params)

    def setup(self, ctx):
        """``(robot, world, controller, pre, post, inputs)`` built from the config."""
        p, cfg = self.p, ctx.cfg
        for role in ("robot", "world", "controller"):
            if cfg.get(role) is None:
                raise UserError(f"runner 'simulate' needs a {role}: choose one, e.g. {role}=...")
        robot = ctx.build("robot", cfg.robot, where="robot", build=ctx.build)
        world = ctx.build("world", cfg.world, where="world", body=robot.body, n_envs=p.n_envs,
                          n_robots=p.n_robots, mounted_lights=robot.mounted_lights)
        inputs = list(p.inputs) if p.inputs is not None else list(robot.sensors)
        missing = [n for n in inputs if n not in robot.sensors]
        if missing:
            raise ConfigError(f"runner.inputs: the robot has no sensor {missing}; it has {list(robot.sensors)}")
        if not inputs:
            raise ConfigError("runner.inputs: the controller sees no sensor; name at least one of the robot's "
                              f"sensors {list(robot.sensors)} (or give the robot sensors: robot.sensors)")
        pre = [ctx.build("preprocessor", n, where=f"runner.preprocess[{i}]") for i, n in enumerate(p.preprocess)]
        post = [ctx.build("preprocessor", n, where=f"runner.postprocess[{i}]") for i, n in enumerate(p.postprocess)]
        n_inputs = robot.channels(inputs)
        for stage in pre:
            n_inputs = stage.size(n_inputs)
        controller = ctx.build("controller", cfg.controller, where="controller", n_inputs=n_inputs, n_outputs=2)
        return robot, world, controller, pre, post, inputs

    def run(self, ctx):
        p = self.p
        robot, world, controller, pre, post, inputs = self.setup(ctx)
        name = f"controller '{ctx.cfg.controller.get('plugin')}'"
        B, R = world.n_envs, world.n_robots
        world.reset(ctx.rng("world"))
        robot.reset(ctx.rng("robot"))
        controller.reset()
        e = min(max(p.episode, 0), B - 1)
        trajectory = np.zeros((p.steps + 1, R, 3))
        crash_trace = np.zeros((p.steps + 1, R), dtype=bool)
        trajectory[0] = world.poses[e]
        distance = np.zeros((B, R))
        crash_steps = np.zeros((B, R), dtype=np.int64)
        visited = world.in_zones()
        alive = np.ones(B, dtype=bool)
        limit = robot.body.max_wheel_speed
        started = time.perf_counter()
        last = world.poses[..., :2]
        for t in ctx.progress(range(p.steps), total=p.steps, desc="simulate"):
            obs = robot.observe_some(world, inputs).reshape(B * R, -1)
            for stage in pre:
                obs = stage(obs)
            out = np.asarray(controller.act(obs), dtype=np.float64)
            if not np.isfinite(out).all():
                raise UserError(f"{name} returned NaN or infinite wheel commands at step {t}")
            commands = out * limit
            for stage in post:
                commands = stage(commands)
            speeds = robot.wheel_speeds(commands.reshape(B, R, 2), source=name)
            if p.stop_on_crash:
                speeds = speeds * alive[:, None, None]
            crashed = world.step(speeds)
            poses = world.poses
            distance += np.hypot(*(poses[..., :2] - last).transpose(2, 0, 1))
            last = poses[..., :2]
            crash_steps += crashed
            if p.stop_on_crash:
                alive &= ~crashed.any(axis=1)
            visited |= world.in_zones()
            trajectory[t + 1] = poses[e]
            crash_trace[t + 1] = crashed[e]
        seconds = time.perf_counter() - started
        metrics = {
            "engine": ctx.cfg.world.get("engine", "?"),
            "arena": world.arena.name,
            "steps": p.steps,
            "episodes": B,
            "robots": R,
            "distance_m": float(distance.mean()),
            "distance_m_per_episode": distance.sum(axis=1).tolist() if B <= 16 else None,
            "crash_steps": int(crash_steps.sum()),
            "episodes_with_crash": int((crash_steps.sum(axis=1) > 0).sum()),
            "zones": world.zone_names,
            "zone_visits_mean": float(visited.any(axis=1).sum(axis=-1).mean()) if world.zone_names else 0.0,
            "final_pose": np.round(world.poses[e], 4).tolist(),
        }
        # Wall-clock speed varies from run to run, so it stays out of the (deterministic) metrics.
        ctx.write_json("timings.json", {"seconds": seconds, "robot_steps_per_s": B * R * p.steps / max(seconds, 1e-9)})
        if p.figure:
            from framework.world.render import trajectory_figure

            title = f"{world.arena.name}: {ctx.cfg.controller.get('plugin')} ({metrics['engine']}, {p.steps} steps)"
            fig = trajectory_figure(world.arena, trajectory, robot.body.radius, world.zone_centres[e], crash_trace, title,
                                    bulbs=robot.mounted_lights)
            ctx.save_figure(fig, "figures/trajectory.png")
        if p.gif:
            from framework.world.render import episode_gif

            episode_gif(world.arena, trajectory, robot.body.radius, ctx.path("figures/episode.gif"),
                        every=p.gif_every, zone_centres=world.zone_centres[e], bulbs=robot.mounted_lights)
        return {k: v for k, v in metrics.items() if v is not None}


@hookimpl
def register_components(register):
    register("runner", "simulate", Simulate, SimulateConfig)
