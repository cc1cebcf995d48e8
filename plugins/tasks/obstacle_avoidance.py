"""Task ``obstacle_avoidance``: the E-puck maze experiment of thesis section 1.4.1.

Per step k of trial j, from the wheel commands actually sent (after ``postprocess``, e.g. motor
quantisation) scaled to [-1, 1] by the motors' maximum (``l``, ``r``) and the raw readings of the
``proximity`` sensor scaled to [0, 1] by its spec's maximum:

    V  = (|l| + |r|) / 2                    in [0, 1]  ("summing the absolute values ... between 0 and 1")
    dV = |(l/2 + 0.5) - (r/2 + 0.5)| = |l - r| / 2  in [0, 1]  (each speed shifted into [0, 1] first)
    i  = max over the sensor's channels      in [0, 1]
    T  = V (1 - sqrt(dV)) (1 - i)

``S_j`` is the mean of ``T`` over the ``steps`` steps, ``Delta_j`` the number of the arena's (hidden)
zones the robot's centre entered during the trial, and the fitness of a policy is
``sum_j (S_j + Delta_j)``: summed over trials as the thesis does (range 0 .. trials * (1 + zones), 0..8
for 2 trials and 3 zones), so that our numbers compare with its Fig. 1.6 (which shows 100 x fitness).

Batch layout: ``evaluate(controller, rng)`` takes the ``P`` policies loaded in the controller (its
``params``, the convention of the network controllers) and runs ``B = P * trials`` episodes in one
batched world; episode ``e`` runs policy ``e // trials`` and trial ``j = e % trials`` starts at the
arena's start pose ``j`` (mod the number of listed poses; a listed heading of null gets one heading
drawn per trial, shared by every policy). Sensor and motor noise come from ``rng`` only, through a
generator seeded by four draws of it (so fresh noise every generation, and a GA restored from a
checkpoint continues bit for bit). The
controller is loaded back with its ``P`` rows afterwards.

Dependencies (not schema fields; the ``evolve`` runner passes them): ``robot`` (a built Robot) and
``make_world(n_envs) -> World`` (builds the run's world node with the robot's body for ``n_envs``
single-robot episodes; worlds are cached per size).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from framework.build import component_field
from framework.errors import ComponentError, ConfigError
from framework.interfaces import Controller, Preprocessor, Task


@dataclass
class ObstacleAvoidanceConfig:
    trials: int = 2                      # N_T = 2: the two start poses at opposite ends of the maze
    steps: int = 800                     # N_S = 800 steps (of the world's dt, 32 ms)
    inputs: list[str] = field(default_factory=lambda: ["ir"])   # robot sensors the controller sees (8 IR)
    proximity: str = "ir"                # the sensor whose most active channel is i
    preprocess: list[Any] = component_field(   # Table 1.1 perceptions, then pairs (left, front, right): 3 inputs
        "preprocessor", default_factory=lambda: [{"plugin": "perception"}, {"plugin": "pairing"}])
    postprocess: list[Any] = component_field(  # wheel commands rounded to the 5 valid values
        "preprocessor", default_factory=lambda: [{"plugin": "motor_quantise"}])


def step_score(left: np.ndarray, right: np.ndarray, proximity: np.ndarray) -> np.ndarray:
    """Thesis 1.4.1's ``T = V (1 - sqrt(dV)) (1 - i)`` from speeds in [-1, 1] and ``i`` in [0, 1]."""
    left, right = np.asarray(left, np.float64), np.asarray(right, np.float64)
    v = (np.abs(left) + np.abs(right)) / 2.0
    dv = np.abs((left / 2 + 0.5) - (right / 2 + 0.5))
    return v * (1.0 - np.sqrt(dv)) * (1.0 - np.asarray(proximity, np.float64))


class ObstacleAvoidance(Task):
    """Thesis 1.4.1: E-puck maze, fitness sum over trials of mean V(1-sqrt dV)(1-i) + zones visited."""

    def __init__(self, *, trials, steps, inputs, proximity, preprocess, postprocess,
                 robot=None, make_world: Callable[[int], Any] | None = None):
        if int(trials) < 1 or int(steps) < 1:
            raise ConfigError(f"task 'obstacle_avoidance': trials and steps must be >= 1, got {trials} and {steps}")
        if robot is None or make_world is None:
            raise ConfigError("task 'obstacle_avoidance': needs robot= and make_world= (the evolve runner passes them)")
        self.trials, self.steps = int(trials), int(steps)
        self.robot, self.make_world = robot, make_world
        self.inputs = list(inputs) if inputs is not None else list(robot.sensors)
        missing = [n for n in [*self.inputs, proximity] if n not in robot.sensors]
        if missing:
            raise ConfigError(f"task.inputs/proximity: the robot has no sensor {missing}; it has {list(robot.sensors)}")
        self.proximity = proximity
        self.preprocess, self.postprocess = list(preprocess), list(postprocess)
        for stage in [*self.preprocess, *self.postprocess]:
            if not isinstance(stage, Preprocessor):
                raise ComponentError(f"task: expected a Preprocessor, got {type(stage).__name__}")
        size = robot.channels(self.inputs)
        for stage in self.preprocess:
            size = stage.size(size)
        self.n_inputs = size
        self._worlds: dict[int, Any] = {}
        self.last: dict[str, np.ndarray] | None = None

    # ------------------------------------------------------------------------------------- contract
    def make_controller(self, build_controller: Callable[..., Controller]) -> Controller:
        return build_controller(n_inputs=self.n_inputs, n_outputs=2)

    def world(self, n_envs: int):
        if n_envs not in self._worlds:
            world = self.make_world(n_envs)
            if world.n_envs != n_envs or world.n_robots != 1:
                raise ComponentError(f"task: make_world({n_envs}) gave {world.n_envs} x {world.n_robots} robots")
            self._worlds[n_envs] = world
        return self._worlds[n_envs]

    def start_poses(self, world, rng: np.random.Generator) -> np.ndarray:
        """``[trials, 3]``: trial j's start pose (listed pose j mod P)."""
        listed = np.asarray(world.arena.start_poses, dtype=np.float64)
        if len(listed) == 0:
            raise ConfigError(f"task: arena '{world.arena.name}' lists no start_poses")
        poses = listed[np.arange(self.trials) % len(listed)].copy()
        nan = np.isnan(poses[:, 2])
        poses[nan, 2] = rng.uniform(-np.pi, np.pi, nan.sum())
        return poses

    def evaluate(self, controller: Controller, rng: np.random.Generator) -> np.ndarray:
        return self.run(controller, rng)["fitness"]

    # ------------------------------------------------------------------------------------ episodes
    def run(self, controller: Controller, rng: np.random.Generator, trace: int | None = None) -> dict[str, np.ndarray]:
        """Every loaded policy for ``trials`` episodes; ``fitness[P]`` and per-trial ``score[P, trials]``
        (S_j), ``zones[P, trials]`` (Delta_j), ``visited[P, trials, Z]``, ``crash_steps[P, trials]``, and
        with ``trace=e`` the ``trajectory[steps + 1, 3]`` and ``crashed[steps + 1]`` of episode e."""
        params = getattr(controller, "params", None)
        if params is None:
            raise ComponentError(f"task 'obstacle_avoidance': controller {type(controller).__name__} exposes no "
                                 "`params` [P, n_params] to repeat per trial")
        params = np.asarray(params, dtype=np.float64)
        P, J = len(params), self.trials
        B = P * J
        world = self.world(B)
        # A generator seeded from draws of ``rng``: it depends on rng's state only (the robot's
        # ``child`` streams use the seed sequence, which a generator restored from a checkpoint lacks).
        rng = np.random.default_rng(np.random.SeedSequence(rng.integers(0, 2**63, size=4).tolist()))
        poses = np.tile(self.start_poses(world, rng), (P, 1))[:, None, :]
        world.reset(rng, poses)
        self.robot.reset(rng)
        controller.load(np.repeat(params, J, axis=0))
        controller.reset()
        limit = float(self.robot.body.max_wheel_speed)
        high = float(self.robot.sensors[self.proximity].spec.high)
        names = list(dict.fromkeys([*self.inputs, self.proximity]))
        width = {n: self.robot.sensors[n].spec.channels for n in names}
        start = np.cumsum([0, *width.values()])
        cols = dict(zip(names, [slice(a, b) for a, b in zip(start[:-1], start[1:])]))
        score = np.zeros(B)
        crash_steps = np.zeros(B, dtype=np.int64)
        visited = world.in_zones()[:, 0, :].copy()
        if trace is not None:
            trajectory = np.zeros((self.steps + 1, 3))
            crashed_trace = np.zeros(self.steps + 1, dtype=bool)
            trajectory[0] = world.poses[trace, 0]
        try:
            for t in range(self.steps):
                raw = self.robot.observe(world, names, check=t == 0).reshape(B, -1)
                obs = np.concatenate([raw[:, cols[n]] for n in self.inputs], axis=-1)
                for stage in self.preprocess:
                    obs = stage(obs)
                out = np.asarray(controller.act(obs), dtype=np.float64)
                if out.shape != (B, 2) or not np.isfinite(out).all():
                    raise ComponentError(f"controller {type(controller).__name__} returned wheel commands of shape "
                                         f"{list(out.shape)} or non-finite ones at step {t}")
                commands = out * limit
                for stage in self.postprocess:
                    commands = stage(commands)
                commands = np.asarray(commands, dtype=np.float64)
                speeds = self.robot.wheel_speeds(commands.reshape(B, 1, 2), source="task 'obstacle_avoidance'")
                i = np.clip(raw[:, cols[self.proximity]].max(axis=1) / high, 0.0, 1.0)
                unit = np.clip(commands / limit, -1.0, 1.0)
                score += step_score(unit[:, 0], unit[:, 1], i)
                crashed = world.step(speeds)[:, 0]
                crash_steps += crashed
                visited |= world.in_zones()[:, 0, :]
                if trace is not None:
                    trajectory[t + 1] = world.poses[trace, 0]
                    crashed_trace[t + 1] = crashed[trace]
        finally:
            controller.load(params)
        score /= self.steps
        zones = visited.sum(axis=1)
        result = {
            "fitness": (score + zones).reshape(P, J).sum(axis=1),
            "score": score.reshape(P, J),
            "zones": zones.reshape(P, J),
            "visited": visited.reshape(P, J, -1),
            "crash_steps": crash_steps.reshape(P, J),
        }
        if trace is not None:
            result.update(trajectory=trajectory, crashed=crashed_trace, zone_centres=np.asarray(world.zone_centres[trace]))
        return result

    def diagnostics(self, controller: Controller, rng: np.random.Generator, episode: int = 0) -> dict[str, Any]:
        """Per-trial numbers of every loaded policy (zones visited, crash steps, S_j) and the trajectory of
        ``episode`` (policy ``episode // trials``, trial ``episode % trials``), for reports."""
        return self.run(controller, rng, trace=episode)
