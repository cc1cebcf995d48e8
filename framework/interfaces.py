"""The abstract roles of an embodied-agent experiment.

Units everywhere: metres, seconds, radians; poses are ``(x, y, theta)`` with theta measured
counter-clockwise from the +x axis. Anything evaluated many times is batch first: ``B`` is the number
of independent episodes (or policies), ``R`` the robots in one episode, ``K`` rays, ``C`` channels.
Arrays are numpy unless a role says otherwise; implementations may use torch or numba inside.

Concrete implementations live in ``plugins/``; ``framework/testing.py`` holds the conformance checks
each of them must pass.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np


# --------------------------------------------------------------------------------------- bodies and senses
@dataclass(frozen=True)
class SensorSpec:
    """What a sensor reports: ``channels`` values per robot, each within ``[low, high]`` in ``units``."""

    name: str
    channels: int
    low: float
    high: float
    units: str


class Sensor(ABC):
    """A response model on top of the world's batched geometric queries.

    ``read(world)`` returns ``float32[B, R, spec.channels]``. Noise comes only from the generator given
    to ``reset``, so a seeded episode reads the same values every time.
    """

    spec: SensorSpec

    @abstractmethod
    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: take the generator that drives this sensor's noise."""

    @abstractmethod
    def read(self, world: World) -> np.ndarray:
        """Current readings, ``float32[B, R, spec.channels]`` within ``[spec.low, spec.high]``."""


class Preprocessor(ABC):
    """A fixed transform between sensors and a controller (or a controller and the motors).

    ``__call__(values[..., n_in]) -> [..., size(n_in)]``; no state, no noise (thesis section 1.4's
    perception table, sensor pairing, motor quantisation).
    """

    @abstractmethod
    def size(self, n_in: int) -> int:
        """Output width for ``n_in`` input channels (raises ``ConfigError`` if it cannot take them)."""

    @abstractmethod
    def __call__(self, values: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class RobotBody:
    """A differential-drive body.

    ``max_wheel_speed`` is in the robot's own motor units (E-puck: steps/s); ``metres_per_unit``
    converts one motor unit to wheel-surface speed in m/s.
    """

    radius: float
    axle: float
    wheel_radius: float
    max_wheel_speed: float
    metres_per_unit: float
    motor_units: str
    mass: float = 0.1  # kg (the physics engine's bodies)


class Robot(ABC):
    """A body with mounted sensors; turns motor commands into wheel speeds.

    ``sensors`` maps a name to a ``Sensor``; ``observe`` concatenates their readings in that order.
    """

    body: RobotBody
    sensors: Mapping[str, Sensor]

    @abstractmethod
    def wheel_speeds(self, commands: np.ndarray, source: str | None = None) -> np.ndarray:
        """``commands[B, R, 2]`` (left, right) in motor units -> wheel-surface speeds ``[B, R, 2]`` m/s.

        Raises ``ValueError`` (a ``UserError`` too) on NaN or on commands outside
        ``[-max_wheel_speed, max_wheel_speed]``; ``source`` (e.g. ``"controller 'mlp'"``) names who sent them.
        """

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: every sensor gets its own generator spawned from ``rng`` (in sensor order)."""
        for sensor, child in zip(self.sensors.values(), rng.spawn(len(self.sensors))):
            sensor.reset(child)

    def observe(self, world: World) -> np.ndarray:
        """All sensor readings side by side: ``float32[B, R, sum(channels)]``."""
        return np.concatenate([s.read(world) for s in self.sensors.values()], axis=-1)


class World(ABC):
    """``n_envs`` (B) independent episodes of ``n_robots`` (R) robots in one static arena.

    The world owns the expensive batched geometry (ray casts, zones, light); sensors only shape its
    answers. ``poses`` is ``float[B, R, 3]``.
    """

    n_envs: int
    n_robots: int
    dt: float

    @property
    @abstractmethod
    def poses(self) -> np.ndarray:
        """Current poses ``[B, R, 3]`` (x m, y m, theta rad)."""

    @abstractmethod
    def reset(self, rng: np.random.Generator, poses: np.ndarray | None = None) -> None:
        """Start every episode: the given poses ``[B, R, 3]``, or start poses drawn with ``rng``."""

    @abstractmethod
    def step(self, wheel_speeds: np.ndarray) -> np.ndarray:
        """Advance ``dt`` seconds with wheel speeds ``[B, R, 2]`` m/s; return ``crashed: bool[B, R]``."""

    @abstractmethod
    def cast_rays(self, angles: np.ndarray, offsets: np.ndarray, max_range: float, group: int = 1) -> np.ndarray:
        """Distances ``float32[B, R, K]`` (m, capped at ``max_range``) along K rays per robot.

        ``angles[K]`` are relative to each robot's heading; ``offsets[K, 2]`` are the rays' origins in
        the robot frame (x forward, y left). With ``group`` > 1 the result is ``[B, R, K // group]``: the
        nearest hit of each run of ``group`` consecutive rays (the cone of one sensor).
        """

    # The queries below serve the sensors beyond rays (``framework.world.base.ArenaWorld`` implements
    # them once for every engine). ``arena`` is the static ``framework.world.arena.Arena``.
    arena: Any
    robot_radius: float

    @property
    @abstractmethod
    def odometer(self) -> np.ndarray:
        """Cumulative wheel travel ``[B, R, 2]`` (left, right; m) since ``reset``, as the encoders count it
        (the commanded wheel turns, whether the robot moved or was stopped by a wall)."""

    @abstractmethod
    def in_zones(self, points: np.ndarray | None = None) -> np.ndarray:
        """``bool[B, R, Z]``: each robot's centre (or ``points[B, R, 2]``) inside each arena zone."""

    @abstractmethod
    def on_floor(self, offsets: np.ndarray) -> np.ndarray:
        """``bool[B, R, K]``: points at ``offsets[K, 2]`` (robot frame, m) inside a zone painted on the floor."""

    @abstractmethod
    def light_sources(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(positions[B, Q, 3] (x, y, height; m), intensities[Q], carrier[Q])``; carrier is the robot
        index carrying the bulb, -1 for a fixed light."""

    @abstractmethod
    def line_of_sight(self, origins: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """``bool[...]``: no wall or obstacle between each origin and target ``[..., 2]`` (m)."""

    def sensor_points(self, offsets: np.ndarray) -> np.ndarray:
        """World coordinates ``[B, R, K, 2]`` (m) of points at ``offsets[K, 2]`` in each robot's frame."""
        poses = np.asarray(self.poses, dtype=np.float64)
        c, s = np.cos(poses[..., 2:3]), np.sin(poses[..., 2:3])
        ox, oy = np.asarray(offsets, dtype=np.float64)[:, 0], np.asarray(offsets, dtype=np.float64)[:, 1]
        return np.stack([poses[..., 0:1] + ox * c - oy * s, poses[..., 1:2] + ox * s + oy * c], axis=-1)


# ------------------------------------------------------------------------------------------- behaviour
class Controller(ABC):
    """A batch of ``B`` policies with one parameter vector each.

    ``load(params[B, n_params])`` installs them; ``act(obs[B, n_inputs]) -> commands[B, n_outputs]``
    runs row b with policy b. Stateful controllers (Elman) keep their state per row; ``reset(mask)``
    clears it for the rows where ``mask`` is true (all rows when ``mask`` is None).
    """

    n_inputs: int
    n_outputs: int

    @property
    @abstractmethod
    def n_params(self) -> int:
        """Length of one policy's parameter vector."""

    @abstractmethod
    def load(self, params: np.ndarray) -> None:
        """Install ``params[B, n_params]``; also resets every row's state."""

    @abstractmethod
    def reset(self, mask: np.ndarray | None = None) -> None:
        """Clear internal state for rows where ``mask[B]`` is true (all rows for None)."""

    @abstractmethod
    def act(self, obs: np.ndarray) -> np.ndarray:
        """``obs[B, n_inputs]`` -> ``commands[B, n_outputs]`` (float)."""


class Task(ABC):
    """An arena, robots, trials, steps and a fitness: the Problem a Learner searches.

    ``evaluate(controller)`` runs every loaded policy for ``trials`` episodes and returns its fitness
    ``float[B]`` (higher is better), deterministically for a given generator.
    """

    @abstractmethod
    def make_controller(self, build_controller: Callable[..., Controller]) -> Controller:
        """Build the controller for this task's observation and command sizes."""

    @abstractmethod
    def evaluate(self, controller: Controller, rng: np.random.Generator) -> np.ndarray:
        """Fitness ``float[B]`` of the ``B`` policies loaded in ``controller``."""


@dataclass
class LearnResult:
    """What a Learner found: the best parameter vector, its fitness, and per-generation statistics."""

    best_params: np.ndarray
    best_fitness: float
    history: list[dict[str, float]] = field(default_factory=list)


class Learner(ABC):
    """Searches controller parameters for a task.

    ``fit`` calls ``callback(generation, stats)`` after every generation (or episode block); the state
    needed to continue a search is ``state_dict()`` and is restored by ``load_state_dict``.
    """

    @abstractmethod
    def fit(
        self,
        task: Task,
        controller: Controller,
        rng: np.random.Generator,
        callback: Callable[[int, dict[str, float]], None] | None = None,
    ) -> LearnResult: ...

    @abstractmethod
    def state_dict(self) -> dict[str, Any]: ...

    @abstractmethod
    def load_state_dict(self, state: dict[str, Any]) -> None: ...


# --------------------------------------------------------------------------------- localization, planning
class Localizer(ABC):
    """A belief over one robot's pose ``(x, y, theta)``.

    ``reset(pose=None)`` starts from a known pose or, for None, from the uniform belief over the free
    space (global localization). ``predict`` applies odometry ``(d_forward m, d_left m, d_theta rad)``
    in the robot frame; ``update`` weighs the belief by an observation.
    """

    @abstractmethod
    def reset(self, rng: np.random.Generator, pose: np.ndarray | None = None) -> None: ...

    @abstractmethod
    def predict(self, odometry: np.ndarray) -> None: ...

    @abstractmethod
    def update(self, observation: Any) -> None: ...

    @abstractmethod
    def estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean pose ``[3]`` and its covariance ``[3, 3]``."""


class ValueFunction(ABC):
    """Cost-to-go over a grid; ``next_waypoint`` descends it from a pose."""

    values: np.ndarray

    @abstractmethod
    def next_waypoint(self, pose: np.ndarray) -> np.ndarray | None:
        """The next point ``[2]`` (m) on the steepest-descent path, or None at a goal or if unreachable."""


class Planner(ABC):
    """Motion planning on an occupancy grid to the nearest of several goals (anytime)."""

    @abstractmethod
    def plan(self, grid: Any, goals: np.ndarray, budget: int | None = None) -> ValueFunction:
        """Value function for ``goals[G, 2]`` (m) on ``grid``; ``budget`` caps the sweeps (None: converge)."""


@dataclass(frozen=True)
class Solution:
    """One improving plan found by an anytime task planner: its cost and the seconds since the start."""

    t: float
    cost: float


@dataclass
class Plan:
    """A route through a routing instance.

    ``route`` lists the vertices after the start as ``"w<i>"`` (a waste) or ``"c<j>"`` (a collector);
    ``cost`` is recomputed from the instance; ``optimal`` is true only where the solver proved it;
    ``solutions`` are every improving plan in the order found.
    """

    route: list[str]
    cost: float
    optimal: bool = False
    solutions: list[Solution] = field(default_factory=list)


class TaskPlanner(ABC):
    """Anytime planner for the waste-collection routing task (thesis chapter 3).

    ``solve`` returns the best plan found within ``time_limit`` seconds and calls ``on_solution`` with
    every improving plan as it is found. A ``time_limit`` of zero returns the greedy plan.
    """

    @abstractmethod
    def solve(
        self,
        instance: Any,
        time_limit: float,
        on_solution: Callable[[Plan], None] | None = None,
    ) -> Plan: ...


# ------------------------------------------------------------------------------------------------ agents
class Layer(ABC):
    """One layer of a hybrid agent: proposes a command or defers (returns None) to the layers below."""

    @abstractmethod
    def propose(self, observation: Mapping[str, Any]) -> np.ndarray | None: ...


class Agent:
    """Layers composed by priority (thesis Fig. 2.1): the first layer that proposes a command wins.

    A typical stack is reactive obstacle avoidance over the motion planner over the task planner.
    """

    def __init__(self, layers: Sequence[Layer]):
        if not layers:
            raise ValueError("an Agent needs at least one layer")
        self.layers = list(layers)

    def act(self, observation: Mapping[str, Any]) -> np.ndarray:
        for layer in self.layers:
            command = layer.propose(observation)
            if command is not None:
                return command
        raise RuntimeError("no layer of the agent proposed a command; the lowest layer must always act")


# ------------------------------------------------------------------------------------------ experiments
class Runner(ABC):
    """What an experiment does: builds its parts through the context, runs, and returns metrics.

    ``run`` returns a mapping of JSON-serialisable metrics (the same config and seed must give the same
    metrics; wall-clock timings belong in a file of their own); figures and tables are written through
    the context so that every file lands atomically in the run directory. A runner class may define a
    classmethod ``report_sweep(sweep: framework.sweep.SweepReport)``: it is called when a multirun of it
    ends, to aggregate the jobs into tables and figures of the sweep folder.
    """

    @abstractmethod
    def run(self, ctx: Any) -> Mapping[str, Any]: ...
