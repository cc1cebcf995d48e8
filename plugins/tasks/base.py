"""``EpisodeTask``: what the chapter-1 tasks share. A task runs every policy loaded in a controller for
``trials`` episodes of ``steps`` steps in one batched world and sums a per-step reward into its fitness.

Batch layout: the ``P`` policies (the controller's ``params``) run ``B = P * trials`` episodes; episode
``e`` runs policy ``e // trials`` in trial ``j = e % trials``; every robot of an episode runs the same
policy (thesis 1.5: "all robots were guided by the same neural network"), controller row ``e * R + r``.
Trial ``j`` is the same for every policy: its start poses and its random zones (drawn once per trial;
``World.share_random_zones``). Sensor and motor noise, random poses and zones come from ``rng`` only, through a
generator seeded by four draws of it (fresh noise every generation, and a learner restored from a
checkpoint continues bit for bit). The controller is loaded back with its ``P`` rows afterwards.

A task subclass says what differs:

- ``start_poses(world, rng) -> [trials, R, 3]`` (default: the arena's listed pose ``j`` for trial
  ``j``, a listed heading of null drawn once per trial and shared by every policy);
- ``reward(world, episode, step) -> float[B]`` for one step (``episode`` is the task's per-episode
  state from ``begin``); the fitness of a policy is the sum over its trials of the rewards summed over
  steps (after the first crash only, with ``stop_on_crash``, nothing more is added);
- ``success(result) -> bool[P]`` and ``extra_inputs``/``extra(world)`` where the controller sees more
  than the sensors.

The same pieces make the single-robot tasks Gymnasium environments (``plugins.gym``).

Dependencies (not schema fields; the ``evolve`` runner passes them): ``robot`` (a built Robot) and
``make_world(n_envs, n_robots=R, **overrides) -> World`` (builds the run's world node with the robot's
body for ``n_envs`` episodes of ``R`` robots, the keyword arguments replacing the world's build
dependencies; worlds are cached per size and overrides).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from framework.build import component_field
from framework.errors import ComponentError, ConfigError
from framework.interfaces import Controller, EpisodicTask, Kernel, Preprocessor
from framework.schema import bounded
from plugins.tasks.blocks import PER_STEP, compose, run_blocks
from plugins.tasks.kernels import account, flat_positions, speed_and_zones, step_scores
from plugins.tasks.loop import SensorimotorLoop, Step
from plugins.tasks.zones import ZoneVisits  # noqa: F401 (the tasks import it from here)


@dataclass
class EpisodeTaskConfig:
    """The fields every episode task has; each task's schema subclasses it with its own defaults (a field
    given a new default is declared again, with its range: ``trials: int = bounded(5, ge=1)``)."""

    trials: int = bounded(1, ge=1)
    steps: int = bounded(500, ge=1)
    inputs: list[str] = field(default_factory=lambda: ["ir"])  # robot sensors the controller sees
    proximity: str = "ir"  # the sensor whose most active channel is the avoidance term i
    normalise: bool = False  # each input sensor divided by its maximum, into [0, 1]
    preprocess: list[Any] = component_field("preprocessor", default_factory=list)  # on the observations
    postprocess: list[Any] = component_field("preprocessor", default_factory=list)  # on the wheel commands
    fused: bool = True  # steps fused into compiled blocks where every part has a kernel (same numbers;
    # False: per step)

    def __post_init__(self):
        if not self.inputs:
            raise ConfigError("inputs: the controller sees no sensor; name at least one of the robot's sensors")


@dataclass
class SpeedScoredConfig(EpisodeTaskConfig):
    """The fields of a task scored by ``step_score``."""

    full_speed: Optional[float] = bounded(None, gt=0)  # motor units that count as V = 1 (None: the robot's
    # max_wheel_speed)


def step_score(left: np.ndarray, right: np.ndarray, proximity: np.ndarray) -> np.ndarray:
    """Thesis 1.4.1's ``T = V (1 - sqrt(dV)) (1 - i)`` in [0, 1] from speeds in [-1, 1] (fractions of the
    task's ``full_speed``: ``SpeedScoredTask.speeds``) and ``i`` in [0, 1]: ``V = (|l| + |r|) / 2`` and
    ``dV = |(l/2 + 0.5) - (r/2 + 0.5)|`` (each speed shifted into [0, 1]); the compiled
    ``plugins.tasks.kernels.step_score`` on every element."""
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (left, right, proximity)))
    flat = [np.ascontiguousarray(a).reshape(-1) for a in arrays]
    out = np.empty(len(flat[0]))
    step_scores(*flat, out)
    return out.reshape(arrays[0].shape)


class EpisodeTask(EpisodicTask):
    """Trials of batched episodes with a per-step reward; see the module docstring."""

    name = "episode_task"  # the registry name, for messages
    n_robots = 1
    stop_on_crash = False  # thesis 1.5: an episode ends at its first collision
    extra_inputs = 0  # controller inputs beyond the sensors (``extra``)

    def __init__(
        self,
        config: EpisodeTaskConfig,
        *,
        preprocess: list[Preprocessor],
        postprocess: list[Preprocessor],
        robot=None,
        make_world: Callable[..., Any] | None = None,
    ):
        """``config``: the task's validated schema; ``preprocess``, ``postprocess``: the built stages of its
        fields; ``robot``, ``make_world``: the run's (module docstring)."""
        if robot is None or make_world is None:
            raise ConfigError(f"task '{self.name}': needs robot= and make_world= (the evolve runner passes them)")
        self.trials, self.steps = int(config.trials), int(config.steps)
        self.robot, self.make_world = robot, make_world
        self.loop = SensorimotorLoop(
            robot,
            config.inputs,
            preprocess,
            postprocess,
            config.proximity,
            self.extra_inputs,
            config.normalise,
            where="task",
        )
        self.fused = bool(config.fused)
        self.path = PER_STEP  # the path the last run took: COMPILED or "per step (why)" (``blocks.compose``)
        self.n_inputs = self.loop.n_inputs
        self._worlds: dict[tuple, Any] = {}

    # ------------------------------------------------------------------------------------- contract
    def make_controller(self, build_controller: Callable[..., Controller]) -> Controller:
        return build_controller(n_inputs=self.n_inputs, n_outputs=2)

    def world(self, n_envs: int, **overrides: Any):
        key = (n_envs, *sorted((k, repr(v)) for k, v in overrides.items()))
        if key not in self._worlds:
            world = self.make_world(n_envs, **{"n_robots": self.n_robots, **overrides})
            if world.n_envs != n_envs or world.n_robots != self.n_robots:
                raise ComponentError(
                    f"task '{self.name}': make_world({n_envs}) gave {world.n_envs} episodes x "
                    f"{world.n_robots} robots, expected {n_envs} x {self.n_robots}"
                )
            self._worlds[key] = world
        return self._worlds[key]

    def evaluate(self, controller: Controller, rng: np.random.Generator) -> np.ndarray:
        return self.run(controller, rng)["fitness"]

    # ------------------------------------------------------------------------------ what differs
    def start_poses(self, world, rng: np.random.Generator) -> np.ndarray:
        """``[trials, R, 3]``: trial j starts at the arena's listed pose j (mod their number)."""
        listed = np.asarray(world.arena.start_poses, dtype=np.float64)
        if len(listed) < self.n_robots:
            raise ConfigError(
                f"task '{self.name}': arena '{world.arena.name}' lists {len(listed)} start_poses, "
                f"needs at least {self.n_robots}"
            )
        index = (np.arange(self.trials)[:, None] * self.n_robots + np.arange(self.n_robots)) % len(listed)
        poses = listed[index].copy()
        nan = np.isnan(poses[..., 2])
        poses[nan, 2] = rng.uniform(-np.pi, np.pi, nan.sum())
        return poses

    def begin(self, world, rng: np.random.Generator, policies: int) -> dict[str, Any]:
        """Place every episode's robots (``world.reset``) and return the per-episode state ``reward`` uses."""
        poses = np.tile(self.start_poses(world, rng), (policies, 1, 1))
        world.reset(rng, poses)
        world.share_random_zones(np.arange(world.n_envs) % self.trials)
        return {}

    def reward(self, world, episode: dict[str, Any], step: Step) -> np.ndarray:
        """This step's reward through ``reward_kernel`` (a task without one overrides this)."""
        kernel = self.reward_kernel(world, episode)
        if kernel is None:
            raise NotImplementedError(f"task '{self.name}': no reward and no reward_kernel")
        x, y = flat_positions(world)
        out = np.empty(world.n_envs)
        kernel.function(step.commands, step.proximity, step.crashed, x, y, out, *kernel.state)
        return out

    def reward_kernel(self, world, episode: dict[str, Any]) -> Kernel | None:
        """The compiled reward ``function(sent[B, R, 2], proximity[B, R], crashed[B, R], x[R * B],
        y[R * B], out[B], *state)`` (``plugins.tasks.blocks``; positions as ``plugins.tasks.kernels``
        has them), or None: then ``reward`` is the task's own and its episodes run per step."""
        return None

    @property
    def evaluations(self) -> dict[str, dict[str, Any]]:
        """Named re-evaluations of the best controllers in a differently built world (``run``'s
        ``world_overrides``), reported beside the training numbers."""
        return {}

    def extra(self, world) -> np.ndarray | None:
        """The ``extra_inputs`` columns ``[B * R, extra_inputs]`` (None when there are none)."""
        return None

    def success(self, result: dict[str, np.ndarray]) -> np.ndarray:
        """``bool[P]``: the policies that did what the task asks (for ``runs_successful``)."""
        return result["crash_steps"].sum(axis=1) == 0

    def summarise(self, world, episode: dict[str, Any]) -> dict[str, np.ndarray]:
        """Per-episode numbers ``[B, ...]`` for reports, beside ``fitness`` and ``crash_steps``."""
        return {}

    # ------------------------------------------------------------------------------------ episodes
    def run(
        self,
        controller: Controller,
        rng: np.random.Generator,
        trace: int | None = None,
        world_overrides: dict[str, Any] | None = None,
    ) -> dict[str, np.ndarray]:
        """Every loaded policy for ``trials`` episodes: ``fitness[P]``, per trial ``trial_fitness[P, J]``
        and ``crash_steps[P, J]`` (steps with any robot crashing), the task's ``summarise`` numbers as
        ``[P, J, ...]``; with ``trace=e`` also ``trajectory[steps + 1, R, 3]``, ``crashed[steps + 1, R]``,
        ``zone_centres[Z, 2]``, the controller's ``inputs[steps, R, n_inputs]`` and the ``commands[steps,
        R, 2]`` sent (fractions of the maximum) of episode e (a traced run goes per step).
        ``world_overrides`` build the world differently (e.g. the collective task's light-off test:
        ``mounted_lights=[]``). With ``fused``, the steps after the first run as compiled blocks where
        every part has a kernel (``plugins.tasks.blocks``), with the same numbers; ``path`` says which
        path ran, and why."""
        params = getattr(controller, "params", None)
        if params is None:
            raise ComponentError(
                f"task '{self.name}': controller {type(controller).__name__} exposes no "
                "`params` [P, n_params] to repeat per trial"
            )
        params = np.asarray(params, dtype=np.float64)
        P, J, R = len(params), self.trials, self.n_robots
        B = P * J
        world = self.world(B, **(world_overrides or {}))
        # A generator seeded from draws of ``rng``: it depends on rng's state only (the robot's
        # ``child`` streams use the seed sequence, which a generator restored from a checkpoint lacks).
        rng = np.random.default_rng(np.random.SeedSequence(rng.integers(0, 2**63, size=4).tolist()))
        episode = self.begin(world, rng, P)
        self.robot.reset(rng)
        controller.load(np.repeat(params, J * R, axis=0))
        controller.reset()
        total = np.zeros(B)
        crash_steps = np.zeros(B, dtype=np.int64)
        alive = np.ones(B, dtype=bool)
        extra = self.extra(world)
        if trace is not None:
            trajectory = np.zeros((self.steps + 1, R, 3))
            crashed_trace = np.zeros((self.steps + 1, R), dtype=bool)
            inputs = np.zeros((self.steps, R, self.n_inputs))
            commands = np.zeros((self.steps, R, 2))
            trajectory[0] = world.poses[trace]
        self.path = PER_STEP if trace is None else f"{PER_STEP} (a traced run)"
        try:
            for t in range(self.steps):
                moving = alive if self.stop_on_crash else None
                if t == 1 and trace is None and self.fused:
                    blocks, self.path = compose(self.loop, self, world, controller, episode)
                    if blocks is not None:
                        run_blocks(
                            blocks, self.loop, self, world, controller, episode, self.steps - 1, moving, extra,
                            total, crash_steps,
                        )  # fmt: skip
                        break
                step = self.loop.step(world, controller, moving, extra, check=t == 0)
                reward = np.asarray(self.reward(world, episode, step), dtype=np.float64)
                account(reward, np.asarray(step.crashed, dtype=np.bool_), self.stop_on_crash, alive, total, crash_steps)
                if trace is not None:
                    trajectory[t + 1] = world.poses[trace]
                    crashed_trace[t + 1] = step.crashed[trace]
                    inputs[t] = np.asarray(step.observations).reshape(B, R, -1)[trace]
                    commands[t] = step.commands[trace]
        finally:
            controller.load(params)
        result = {
            "fitness": total.reshape(P, J).sum(axis=1),
            "trial_fitness": total.reshape(P, J),
            "crash_steps": crash_steps.reshape(P, J),
        }
        for key, value in self.summarise(world, episode).items():
            result[key] = np.asarray(value).reshape(P, J, *np.shape(value)[1:])
        if trace is not None:
            result.update(
                trajectory=trajectory,
                crashed=crashed_trace,
                zone_centres=np.asarray(world.zone_centres[trace]),
                inputs=inputs,
                commands=commands,
            )
        return result

    def diagnostics(
        self,
        controller: Controller,
        rng: np.random.Generator,
        episode: int = 0,
        world_overrides: dict[str, Any] | None = None,
    ) -> dict[str, Any]:
        """``run`` with the trajectory of ``episode`` (policy ``episode // trials``, trial ``episode % trials``)."""
        return self.run(controller, rng, trace=episode, world_overrides=world_overrides)


class SpeedScoredTask(EpisodeTask):
    """An ``EpisodeTask`` whose reward holds thesis 1.4.1's ``step_score``, its speeds measured against
    ``full_speed`` (``SpeedScoredConfig``)."""

    def __init__(self, config: SpeedScoredConfig, **deps):
        super().__init__(config, **deps)
        limit = self.robot.body.max_wheel_speed
        self.full_speed = limit if config.full_speed is None else float(config.full_speed)
        self.speed_scale = limit / self.full_speed  # Step.commands (fractions of the limit) -> of full_speed

    def speed_zone_kernel(self, world, episode: dict[str, Any], divisor: float) -> Kernel:
        """The reward kernel ``step_score(speeds, i) / divisor`` of robot 0, summed into
        ``episode["score"]``, plus the zones of ``episode["zones"]`` entered."""
        zones = episode["zones"]
        state = (0, self.speed_scale, float(divisor), episode["score"])
        return Kernel(speed_and_zones, (*state, *zones.arguments(flat_positions(world)[0]), zones.visited))

    def speeds(self, step: Step, robot: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Robot ``robot``'s wheel commands of ``step`` as fractions of ``full_speed``, clipped to [-1, 1]:
        the ``l, r`` of ``step_score``."""
        commands = np.clip(step.commands[:, robot] * self.speed_scale, -1.0, 1.0)
        return commands[:, 0], commands[:, 1]
