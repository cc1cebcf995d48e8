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
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # framework.routing imports Plan from here; the annotation is a string at run time
    from framework.routing import RoutingInstance


# --------------------------------------------------------------------------------------- bodies and senses
@dataclass(frozen=True)
class SensorSpec:
    """What a sensor reports: ``channels`` values per robot, each within ``[low, high]`` in ``units``.

    Readings are ``float32[B, R, channels]`` and finite; ``simulate`` checks the first step's readings
    of every sensor against its spec and names the sensor when they do not fit.
    """

    name: str
    channels: int
    low: float
    high: float
    units: str


@dataclass(frozen=True, eq=False)
class Mount:
    """Where one kind of sensor sits on a robot, and the robot-specific numbers of that kind.

    ``positions[K, 2]`` (m, robot frame: x forward, y left) and ``directions[K]`` (rad, counter-clockwise
    from the heading) of its K units; ``properties`` holds what else is specific to this robot's
    hardware of that kind (the IR response table, the camera's field of view and resolution, ...);
    ``source`` says where the numbers come from.
    """

    positions: np.ndarray
    directions: np.ndarray
    properties: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""

    def __post_init__(self):
        import types

        positions = np.array(self.positions, dtype=np.float64).reshape(-1, 2)
        directions = np.array(self.directions, dtype=np.float64).reshape(-1)
        if len(positions) != len(directions):
            raise ValueError(f"a mount needs one direction per position, got {len(positions)} and {len(directions)}")
        positions.flags.writeable = directions.flags.writeable = False
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "directions", directions)
        object.__setattr__(self, "properties", types.MappingProxyType(dict(self.properties)))


@dataclass(frozen=True, eq=False)
class RobotHardware:
    """A robot's hardware description, handed to every sensor it carries (``Sensor.mount``).

    ``name`` is the robot model (``"epuck"``), ``body`` its body, and ``mounts`` maps a sensor kind the
    robot physically has (``"ir"``, ``"light"``, ``"camera"``, ``"ground"``, ``"laser"``; any name a
    sensor asks for) to its ``Mount``. A sensor takes what it needs from here, so any sensor can be put
    on any robot: one whose mount is missing either gets its positions from its own parameters or says
    how to give them (``require``).
    """

    name: str
    body: RobotBody
    mounts: Mapping[str, Mount] = field(default_factory=dict)

    def __post_init__(self):
        import types

        object.__setattr__(self, "mounts", types.MappingProxyType(dict(self.mounts)))

    def require(self, kind: str, sensor: str, explicit: str) -> Mount:
        """The mount ``kind``, or a one-line ``ConfigError`` naming the robot, the sensor and ``explicit``
        (the sensor's parameters that give the positions instead, e.g. ``"positions=[[x, y], ...]"``)."""
        from framework.errors import ConfigError

        if kind not in self.mounts:
            has = ", ".join(sorted(self.mounts)) or "none"
            article = "an" if kind[:1].lower() in "aeiou" else "a"
            raise ConfigError(
                f"sensor '{sensor}' needs {article} '{kind}' mount, which robot '{self.name}' does "
                f"not have (its mounts: {has}); give the sensor {explicit}"
            )
        return self.mounts[kind]


class Sensor(ABC):
    """A response model on top of the world's batched geometric queries.

    Its robot calls ``mount(hardware)`` once, before anything else: the sensor takes its positions and
    robot-specific numbers from the ``RobotHardware`` (or from its own parameters, which win), and
    ``spec`` is known from then on. ``read(world)`` returns ``float32[B, R, spec.channels]``. Noise comes
    only from the generator given to ``reset``, so a seeded episode reads the same values every time;
    drawing noise before ``reset`` raises.
    """

    spec: SensorSpec

    def mount(self, hardware: RobotHardware) -> None:
        """Take this robot's hardware description and set ``spec``.

        The default keeps ``hardware`` and expects ``spec`` to be set already (a sensor that needs no
        mount, such as a compass). A sensor that needs a mount the robot lacks raises the
        ``ConfigError`` of ``hardware.require``.
        """
        self.hardware = hardware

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
class Kernel:
    """A component's compiled implementation, which its numpy-facing method (``read``, ``__call__``,
    ``act``, ``wheel_speeds``, ``reward``) calls and a learning loop composes into compiled blocks of
    many steps (``plugins.tasks.blocks``): ``function`` a module-level numba ``njit`` function, called as
    ``function(<the role's arguments>, *state)``; ``draws(shape)`` its random numbers for ``shape``
    (``shape[0]`` steps' worth at once are the draws of that many calls one after another), from
    ``source`` (the object whose stream they advance: a ``plugins.noise.Draws``, or a numpy generator);
    ``rays`` ``(angles, offsets, max_range, group)`` for a sensor whose input is a ray cast;
    ``query(world)`` for a sensor whose input is another of a ``CompiledWorld``'s queries: ``(the world's
    query kernel, the arrays it fills)`` or None where the world has no such query, and then
    ``function(*arrays, noise, out, *state)``."""

    function: Any
    state: tuple = ()
    draws: Callable[[tuple[int, ...]], np.ndarray] | None = None
    source: Any = None
    rays: tuple | None = None
    query: Callable[[Any], tuple["Kernel", tuple] | None] | None = None


class Compiled(ABC):
    """A component with a ``Kernel``; ``kernel()`` gives it as configured now (its state arrays are the
    component's own, shared, not copies), or None where this instance has none (then the loop runs per
    step). A subclass that changes the numpy-facing method must override ``kernel`` too."""

    @abstractmethod
    def kernel(self) -> Kernel | None: ...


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


def check_readings(values: Any, spec: SensorSpec, n_envs: int, n_robots: int, who: str) -> np.ndarray:
    """``values`` if they fit ``spec`` (shape ``[n_envs, n_robots, channels]``, float32, finite, within
    ``[low, high]``); otherwise a ``ComponentError`` naming ``who`` (e.g. ``"sensor 'ir_proximity'
    (robot.sensors.ir)"``) and what is wrong."""
    from framework.errors import ComponentError

    shape = (n_envs, n_robots, spec.channels)
    if not isinstance(values, np.ndarray):
        raise ComponentError(f"{who}: read returned {type(values).__name__}, not a numpy array {list(shape)}")
    if values.shape != shape:
        raise ComponentError(
            f"{who}: read returned shape {list(values.shape)}, its spec says {list(shape)} "
            f"([B, R, channels={spec.channels}])"
        )
    if values.dtype != np.float32:
        raise ComponentError(f"{who}: read returned {values.dtype}, the contract is float32")
    if not np.isfinite(values).all():
        raise ComponentError(f"{who}: read returned NaN or infinite values")
    if (values < spec.low).any() or (values > spec.high).any():
        raise ComponentError(
            f"{who}: readings in [{values.min():g}, {values.max():g}] are outside its spec's "
            f"[{spec.low:g}, {spec.high:g}] {spec.units}"
        )
    return values


class Robot(ABC):
    """A body with mounted sensors; turns motor commands into wheel speeds.

    ``hardware`` is the robot's hardware description (its body and mounts), which it hands to every
    sensor it carries (``Sensor.mount``) when it is built. ``sensors`` maps a name to a mounted
    ``Sensor``; ``observe`` concatenates their readings in that order, so a controller's input size
    follows from the mounted sensors' specs (``channels``). ``mounted_lights`` are the indices of the
    robots of an episode that carry a light bulb (thesis 1.5's leader), which the world lights up.
    """

    body: RobotBody
    hardware: RobotHardware
    sensors: Mapping[str, Sensor]
    mounted_lights: Sequence[int] = ()

    @abstractmethod
    def wheel_speeds(self, commands: np.ndarray, source: str | None = None) -> np.ndarray:
        """``commands[B, R, 2]`` (left, right) in motor units -> wheel-surface speeds ``[B, R, 2]`` m/s.

        Raises ``ValueError`` (a ``framework.errors.ComponentError`` too: whoever sent them broke its
        contract) on NaN, on a wrong shape, or on commands outside ``[-max_wheel_speed,
        max_wheel_speed]``; ``source`` (e.g. ``"controller 'mlp'"``) names who sent them.
        """

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: sensor ``name`` gets ``framework.seeding.child(rng, "sensors.<name>")``, so
        adding or removing one sensor changes no other's noise."""
        from framework.seeding import child

        for name, sensor in self.sensors.items():
            sensor.reset(child(rng, f"sensors.{name}"))

    def channels(self, names: Sequence[str] | None = None) -> int:
        """Width of ``observe(world, names)``: the sum of the sensors' ``spec.channels``."""
        return sum(self.sensors[n].spec.channels for n in (self.sensors if names is None else names))

    def observe(self, world: World, names: Sequence[str] | None = None, check: bool = False) -> np.ndarray:
        """The named sensors' readings (all, for None) side by side: ``float32[B, R, channels(names)]``.

        With ``check``, each sensor's readings are checked against its spec first (``check_readings``).
        """
        names = list(self.sensors) if names is None else list(names)
        values = [self.sensors[n].read(world) for n in names]
        if check:
            values = [
                check_readings(
                    v,
                    self.sensors[n].spec,
                    world.n_envs,
                    world.n_robots,
                    f"sensor '{self.sensors[n].spec.name}' (robot.sensors.{n})",
                )
                for n, v in zip(names, values)
            ]
        return np.concatenate(values, axis=-1)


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
        ox, oy = np.asarray(offsets, dtype=np.float64).T
        points = np.empty(poses.shape[:-1] + (len(ox), 2))
        points[..., 0] = poses[..., 0:1] + ox * c - oy * s
        points[..., 1] = poses[..., 1:2] + ox * s + oy * c
        return points


class CompiledWorld(ABC):
    """A world whose step and ray casts are compiled kernels that a learning loop calls inside its
    compiled blocks. Its flat arrays hold robot ``r`` of episode ``b`` at index ``r * B + b``."""

    @abstractmethod
    def ray_kernel(
        self, angles: np.ndarray, offsets: np.ndarray, max_range: float, group: int = 1
    ) -> tuple[Kernel, np.ndarray]:
        """``(kernel, out)``: ``kernel.function(*kernel.state)`` casts ``cast_rays``' rays into ``out``,
        ``float32[K // group, R * B]``."""

    @abstractmethod
    def step_kernel(self) -> tuple[Kernel, np.ndarray, np.ndarray]:
        """``(kernel, left, right)``: ``kernel.function(*kernel.state)`` is ``step`` with the wheel speeds
        written into ``left`` and ``right`` (``float32[R * B]`` each, m/s), the crash flags left in
        ``flat_state()[3]``."""

    @abstractmethod
    def flat_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(x, y, theta, crashed)``, ``[R * B]`` each: the world's own arrays, as the kernels leave them."""

    def floor_kernel(self, offsets: np.ndarray) -> tuple[Kernel, tuple[np.ndarray]] | None:
        """``(kernel, (on_floor,))``: ``kernel.function(*kernel.state)`` fills ``on_floor[B, R, K]`` as
        ``on_floor(offsets)`` gives it; None: no compiled floor query (a ground sensor runs per step)."""
        return None

    def light_kernel(self, offsets: np.ndarray, max_range: float) -> tuple[Kernel, tuple] | None:
        """``(kernel, (points, headings, sources, intensity, carrier, visible))``: the kernel fills the
        sensor points ``[B, R, K, 2]`` (``sensor_points``), the robots' headings ``[B, R]``, the
        ``light_sources`` (positions ``[B, Q, 3]``; intensities and carriers fixed) and ``visible[B, R,
        K, Q]``, the ``line_of_sight`` from each point to each source less than ``max_range`` away in
        the plane (False beyond); None: no compiled light query (a light sensor runs per step)."""
        return None


# ------------------------------------------------------------------------------------------- behaviour
class Controller(ABC):
    """A batch of ``B`` policies with one parameter vector each.

    ``load(params[B, n_params])`` installs them; ``act(obs[B, n_inputs]) -> commands[B, n_outputs]``
    runs row b with policy b. Stateful controllers (Elman) keep their state per row; ``reset(mask)``
    clears it for the rows where ``mask`` is true (all rows when ``mask`` is None).

    Policies and episodes: a policy belongs to one episode and is shared by all of that episode's
    robots, unless the experiment configures one policy per robot (``simulate``'s ``policy:
    per_robot``). A runner with ``E`` episodes of ``R`` robots therefore loads one row per robot, in
    episode-major order (row ``e * R + r``): the episode's parameter vector repeated ``R`` times, or
    ``E * R`` distinct vectors per robot; each robot keeps its own state row either way.
    ``initial_params()`` is one policy's parameter vector as the controller is configured (a
    Braitenberg vehicle's weights); a runner loads it into every row unless parameters are given
    (``simulate``'s ``params=<file>``, a learner's result). The default, zeros, suits controllers whose
    parameters are offsets from their configured behaviour.
    """

    n_inputs: int
    n_outputs: int

    @property
    @abstractmethod
    def n_params(self) -> int:
        """Length of one policy's parameter vector."""

    @abstractmethod
    def load(self, params: np.ndarray) -> None:
        """Install ``params[B, n_params]``; also resets every row's state. A wrong shape is the caller's
        bug: raise ``ValueError`` naming the expected and the given shape."""

    def initial_params(self) -> np.ndarray:
        """``float[n_params]``: one policy's parameters as configured (default: zeros)."""
        return np.zeros(self.n_params)

    @abstractmethod
    def reset(self, mask: np.ndarray | None = None) -> None:
        """Clear internal state for rows where ``mask[B]`` is true (all rows for None)."""

    @abstractmethod
    def act(self, obs: np.ndarray) -> np.ndarray:
        """``obs[B, n_inputs]`` -> ``commands[B, n_outputs]`` (float)."""


class TabularController(Controller):
    """A controller whose parameters are a value table over discrete states and actions (thesis 1.2):
    what an ``OnlineLearner`` updates in place (runner ``q_learning``).

    ``table[B, n_states, n_actions]`` holds row b's values; ``actions[n_actions, n_outputs]`` the
    command of each action; ``state_index(obs[B, n_inputs]) -> int[B]`` the state of each row.
    """

    table: np.ndarray
    actions: np.ndarray

    @abstractmethod
    def state_index(self, obs: np.ndarray) -> np.ndarray:
        """``int[B]``: the state of each row's observation."""

    @abstractmethod
    def greedy(self, states: np.ndarray) -> np.ndarray:
        """``int[B]``: each row's best action in ``states[B]`` (ties broken as the controller defines)."""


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


class EpisodicTask(Task):
    """A task of whole episodes in a world, which runner ``evolve`` learns, re-evaluates and reports on:
    each loaded policy runs ``trials`` episodes of ``steps`` steps with ``n_robots`` robots.

    ``run`` and ``diagnostics`` return per-policy results ``name -> float[B]`` (``fitness`` at least;
    ``diagnostics`` adds the trials' traces its figures draw); ``success`` says which policies did what
    the task asks; ``evaluations`` names further test conditions (``name -> world overrides``).
    """

    trials: int
    steps: int
    n_robots: int
    n_inputs: int

    @property
    def evaluations(self) -> dict[str, dict[str, Any]]:
        return {}

    @abstractmethod
    def world(self, n_envs: int, **overrides: Any) -> World:
        """The world of ``n_envs`` episodes the task runs in (with ``overrides`` of its node)."""

    @abstractmethod
    def run(self, controller: Controller, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """Every loaded policy's episodes: per-policy results, ``fitness`` among them."""

    @abstractmethod
    def diagnostics(
        self,
        controller: Controller,
        rng: np.random.Generator,
        episode: int = 0,
        world_overrides: Mapping[str, Any] | None = None,
    ) -> dict[str, np.ndarray]:
        """``run`` with episode ``episode``'s trials traced (poses, inputs, commands) for the figures."""

    @abstractmethod
    def success(self, result: Mapping[str, np.ndarray]) -> np.ndarray:
        """``bool[B]``: which policies of ``result`` did what the task asks."""


@dataclass
class LearnResult:
    """What a Learner found: the best parameter vector, its fitness, and per-generation statistics;
    a population-based learner adds its last evaluated population and that population's fitness."""

    best_params: np.ndarray
    best_fitness: float
    history: list[dict[str, float]] = field(default_factory=list)
    final_population: np.ndarray | None = None
    final_fitness: np.ndarray | None = None


class Learner(ABC):
    """Anything that learns controller parameters, and can stop and continue: the state needed to
    continue is ``state_dict()`` (numbers, strings, arrays and lists or mappings of them) and is
    restored by ``load_state_dict``. A learner is one of the two kinds below; a runner says which it needs."""

    @abstractmethod
    def state_dict(self) -> dict[str, Any]: ...

    @abstractmethod
    def load_state_dict(self, state: dict[str, Any]) -> None: ...


class EpisodicLearner(Learner):
    """Searches parameters by scoring whole episodes (``task.evaluate``): a GA, CMA-ES, random search
    (runner ``evolve``).

    ``fit`` calls ``callback(generation, stats)`` after every generation and, when given,
    ``checkpoint(generation, learner)`` once the learner's state for continuing after that generation is
    in place (the runner saves ``learner.state_dict()`` there). ``generations`` is the number of
    generations a fit runs, ``population`` the policies evaluated per generation (for progress and rates).
    """

    generations: int
    population: int

    def check_state(self, n_params: int) -> None:
        """Raise ``ValueError`` when the state loaded by ``load_state_dict`` does not fit a controller of
        ``n_params`` parameters (runner ``evolve`` refuses that checkpoint, naming the file)."""

    @abstractmethod
    def fit(
        self,
        task: Task,
        controller: Controller,
        rng: np.random.Generator,
        callback: Callable[[int, dict[str, float]], None] | None = None,
        checkpoint: Callable[[int, EpisodicLearner], None] | None = None,
    ) -> LearnResult: ...


class OnlineLearner(Learner):
    """Learns step by step from rewards, updating a ``TabularController``'s table in place: Q-learning
    (thesis Algorithm 7; runner ``q_learning``, which owns the episode loop)."""

    @abstractmethod
    def update(
        self,
        table: np.ndarray,
        states: np.ndarray,
        actions: np.ndarray,
        rewards: np.ndarray,
        next_states: np.ndarray,
        done: np.ndarray,
        mask: np.ndarray | None = None,
    ) -> np.ndarray:
        """``table[B, S, A]`` after one update per row (rows where ``mask`` is false unchanged)."""

    @abstractmethod
    def greedy(self, values: np.ndarray) -> np.ndarray:
        """``int[B]``: the best action of each row's action values ``values[B, A]``."""

    @abstractmethod
    def explore(self, greedy: np.ndarray, n_actions: int, progress: np.ndarray | None = None) -> np.ndarray:
        """``int[B]``: the actions taken, given the greedy ones and each row's progress through the run."""

    @abstractmethod
    def reward(
        self, commands: np.ndarray, crashed: np.ndarray, obs: np.ndarray | None = None, n_levels: int = 7
    ) -> np.ndarray:
        """``float[B]``: the reward of one step's ``commands[B, 2]`` and ``crashed[B]``."""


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

    def replan(self, previous: ValueFunction, grid: Any, goals: np.ndarray, budget: int | None = None) -> ValueFunction:
        """Values for new ``goals`` on the same ``grid`` as ``previous``, which a planner may reuse (its
        prepared grid, its values as a warm start); by default it plans afresh."""
        return self.plan(grid, goals, budget=budget)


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

    ``solve`` returns the best plan found within ``time_limit`` seconds (everything counted, model
    building included) and calls ``on_solution`` with every improving plan as it is found. A
    ``time_limit`` of zero returns the greedy plan. A planner that draws random numbers takes an
    ``rng`` constructor parameter (``build`` passes the generator of its config path).

    A planner says what it is, so that runners and reports never guess it from a registry name:

    - ``label``: its short name in tables and figures (``"cpsat_flow"``, ``"lns(cpsat_flow)"``;
      empty: the class name);
    - ``family``: ``"heuristic"``, ``"dp"``, ``"cp"`` (a constraint model searched by a solver),
      ``"lns"``, ``"hybrid"``, or a new word for a new kind;
    - ``formulation``: the model it searches (``"flow"``, ``"automaton"``, ``"circuit"``), or None;
    - ``backend``: the solver underneath (``"cp-sat"``, ``"gecode"``), or None;
    - ``exact``: True when it can prove a plan optimal.

    ``describe()`` returns these as a JSON-serialisable mapping (a composite adds its parts there).
    """

    label: str = ""
    family: str = "other"
    formulation: str | None = None
    backend: str | None = None
    exact: bool = False

    def describe(self) -> dict[str, Any]:
        return {
            "label": self.label or type(self).__name__,
            "family": self.family,
            "formulation": self.formulation,
            "backend": self.backend,
            "exact": bool(self.exact),
        }

    @abstractmethod
    def solve(
        self,
        instance: RoutingInstance,
        time_limit: float,
        on_solution: Callable[[Plan], None] | None = None,
    ) -> Plan: ...


# ------------------------------------------------------------------------------------------------ agents
class Layer(ABC):
    """One layer of a hybrid agent: proposes a command or defers (returns None) to the layers below."""

    @abstractmethod
    def propose(self, observation: Mapping[str, Any]) -> np.ndarray | None: ...


class PlanFollowingLayer(Layer):
    """The layer that drives down a motion planner's value function (thesis Fig. 2.1's middle layer):
    the navigation stack hands it each new goal and replans through it.

    ``plan_to(goals)`` plans to the nearest of ``goals[G, 2]`` on ``grid`` and follows the result
    (``values``, None before the first plan; ``goals`` the last ones given); ``at_goal(pose)`` says
    whether the pose reached them. ``grid`` may be replaced (map updates), after which ``plan_to``
    plans on the new one.
    """

    grid: Any
    values: ValueFunction | None
    goals: np.ndarray | None

    @abstractmethod
    def plan_to(self, goals: np.ndarray, budget: int | None = None) -> ValueFunction: ...

    @abstractmethod
    def at_goal(self, pose: np.ndarray) -> bool: ...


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

    ``metric_names`` declares the top-level keys ``run`` may return (names, or ``fnmatch`` patterns such
    as ``"*_means"`` for keys a task names); an ``objective=`` whose first dotted part matches none is
    refused with the config, before anything runs. None (the default) declares nothing and is not checked.

    A run ends by naming what its folder holds (``framework.results.produced``): ``table.md`` with its
    sentence on agreement (its paragraph that starts with ``Agreement:``), the other ``*.md``
    reports and the figures (in the folder or under ``figures/``); a runner prints none of them itself.
    """

    metric_names: tuple[str, ...] | None = None

    @abstractmethod
    def run(self, ctx: Any) -> Mapping[str, Any]: ...


# The framework's roles: the registry kind each is registered under, and the class it must subclass.
# Plugins declare further kinds with their own bases through the ``register_kinds`` hook.
ROLES: dict[str, type] = {
    "robot": Robot,
    "sensor": Sensor,
    "world": World,
    "controller": Controller,
    "learner": Learner,
    "task": Task,
    "localizer": Localizer,
    "planner": Planner,
    "task_planner": TaskPlanner,
    "runner": Runner,
    "layer": Layer,
    "preprocessor": Preprocessor,
}
