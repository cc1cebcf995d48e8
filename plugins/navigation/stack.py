"""``NavigationStack``: localize, plan, follow, avoid, recover and update the map, for one robot.

One step of a runner that navigates::

    readings = nav.sense()            # read the sensors, weigh the belief: nav.pose, nav.cov, nav.std
    ... the mission: nav.go_to(goals), nav.arrived(), nav.obstacles_in_the_way(keep), nav.add_obstacles(...)
    crashed = nav.step(localized)     # the layers act (the wandering ones until localized), BackOff over
                                      # them; one world step; the odometry moves the belief

``nav.trajectory`` holds the true poses, the estimates and the belief's position std of every step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from framework.errors import ConfigError, UserError
from framework.interfaces import PlanFollowingLayer
from plugins.agents.stack import build_agent
from plugins.navigation.map_updates import MapUpdates
from plugins.navigation.recovery import back_off_for
from plugins.tasks.loop import SensorimotorLoop


def one_robot(ctx, runner: str, sensors: list[str]):
    """``(robot, world)`` of a localizing runner: one robot in one episode, carrying ``sensors`` and odometry."""
    cfg = ctx.cfg
    ctx.require(runner, "robot", "world", "localizer", "planner")
    robot = ctx.build("robot", cfg.robot, where="robot")
    missing = [n for n in [*sensors, "odometry"] if n not in robot.sensors]
    if missing:
        raise ConfigError(f"runner.sensors: the robot has no sensor {missing}; it has {list(robot.sensors)}")
    world = ctx.build(
        "world", cfg.world, where="world", body=robot.body, n_envs=1, n_robots=1, mounted_lights=robot.mounted_lights
    )
    return robot, world


def plan_follower(agent) -> PlanFollowingLayer:
    """The agent's layer that follows a plan, or a ``ConfigError`` naming ``runner.layers``."""
    follower = next((layer for layer in agent.layers if isinstance(layer, PlanFollowingLayer)), None)
    if follower is None:
        raise ConfigError("runner.layers: no layer follows a plan (a PlanFollowingLayer: add {plugin: follow_plan})")
    return follower


def position_std(cov: np.ndarray) -> float:
    """The belief's position standard deviation (m): the square root of the larger eigenvalue of the x-y covariance."""
    return float(np.sqrt(max(np.linalg.eigvalsh(np.asarray(cov)[:2, :2]).max(), 0.0)))


def particles(localizer) -> np.ndarray | None:
    """``[N, 2]`` particle positions of a particle filter; None for another localizer."""
    cloud = getattr(localizer, "particles", None)
    return None if cloud is None else np.array(cloud, dtype=np.float64)[:, :2]


@dataclass
class Trajectory:
    true: list = field(default_factory=list)  # true poses [x, y, theta]
    estimate: list = field(default_factory=list)  # the belief's mean poses
    std: list = field(default_factory=list)  # the belief's position std (m)


@dataclass
class Discovery:
    """Map updates' parameters (``MapUpdates``); ``reach`` m of laser and path ahead."""

    reach: float
    margin: float
    min_hits: int
    stuck_back_offs: int
    stuck_radius: float


class NavigationStack:
    """The localizer, the motion planner and the ``layers`` (one of which plans: ``follow_plan``) of one robot,
    the ``localize_layers`` that drive until the belief is localized, the ``BackOff`` recovery and, with
    ``discovery``, the map updates (module docstring)."""

    def __init__(
        self,
        *,
        robot,
        world,
        localizer,
        planner,
        agent,
        wander,
        sensors: Sequence[str],
        back_off=None,
        map_updates: MapUpdates | None = None,
    ):
        self.follower = plan_follower(agent)
        self.robot, self.world, self.localizer, self.planner = robot, world, localizer, planner
        self.agent, self.wander, self.sensors = agent, wander, list(sensors)
        self.back_off, self.map_updates = back_off, map_updates
        self.loop = SensorimotorLoop(robot, self.sensors, [], [], where="runner")
        self.odometry = robot.sensors["odometry"]
        laser = ["laser"] if back_off is not None or map_updates is not None else []
        self.names = list(
            dict.fromkeys(
                [*self.sensors, *(s for layer in agent.layers for s in [getattr(layer, "sensor", None)] if s), *laser]
            )
        )
        self.readings: dict = {}
        self.pose = self.cov = None
        self.trajectory = Trajectory()

    @classmethod
    def build(
        cls,
        ctx,
        robot,
        world,
        *,
        sensors: Sequence[str],
        layers,
        localize_layers,
        back_off_distance: float,
        back_off_steps: int,
        localizer_world=None,
        grid=None,
        mapped=None,
        discovery: Discovery | None = None,
    ) -> NavigationStack:
        """The stack of the run's ``localizer`` and ``planner`` on ``robot`` in ``world``. The localizer weighs
        scans against ``localizer_world`` (default ``world``), the planner plans on ``grid`` (default the
        world's arena); ``discovery`` needs ``mapped`` (the map's geometry) and a laser."""
        cfg = ctx.cfg
        localizer = ctx.build(
            "localizer", cfg.localizer, where="localizer", world=localizer_world or world, robot=robot
        )
        planner = ctx.build("planner", cfg.planner, where="planner")
        grid = world.arena if grid is None else grid
        agent = build_agent(ctx, layers, "runner.layers", robot=robot, planner=planner, grid=grid)
        wander = build_agent(ctx, localize_layers, "runner.localize_layers", robot=robot)
        back_off = back_off_for(robot, world, back_off_distance, back_off_steps)
        updates = None
        if discovery is not None and "laser" in robot.sensors:
            updates = MapUpdates(
                grid,
                mapped,
                robot.sensors["laser"],
                planner,
                world.robot_radius,
                reach=discovery.reach,
                margin=discovery.margin,
                min_hits=discovery.min_hits,
                stuck_back_offs=discovery.stuck_back_offs,
                stuck_radius=discovery.stuck_radius,
            )
        return cls(
            robot=robot,
            world=world,
            localizer=localizer,
            planner=planner,
            agent=agent,
            wander=wander,
            sensors=sensors,
            back_off=back_off,
            map_updates=updates,
        )

    # ------------------------------------------------------------------------------------------ a run
    def reset(self, ctx, known_start: bool = False) -> np.ndarray:
        """Start an episode: the world and the robot from the run's generators, the belief around the true pose
        (``known_start``) or global; the odometry counts from here. The true start pose."""
        self.world.reset(ctx.rng("world"))
        self.robot.reset(ctx.rng("robot"))
        start = self.world.poses[0, 0].copy()
        self.localizer.reset(ctx.rng("localizer"), pose=start.copy() if known_start else None)
        self.odometry.read(self.world)  # starts the encoders' count here
        self.pose, self.cov = self.localizer.estimate()
        self.trajectory = Trajectory([start], [self.pose], [position_std(self.cov)])
        return start

    @property
    def std(self) -> float:
        """The belief's position standard deviation (m)."""
        return position_std(self.cov)

    @property
    def true_pose(self) -> np.ndarray:
        return self.world.poses[0, 0]

    def sense(self, withhold: Sequence[str] = ()) -> dict:
        """Read the sensors and weigh the belief with the ``sensors`` not in ``withhold``; the readings."""
        self.readings = {n: self.robot.sensors[n].read(self.world)[0, 0] for n in self.names}
        self.localizer.update({n: self.readings[n] for n in self.sensors if n not in withhold})
        self.pose, self.cov = self.localizer.estimate()
        return self.readings

    def go_to(self, goals: np.ndarray):
        """Plan to the nearest of ``goals[N, 2]`` (m); the value function followed."""
        return self.follower.plan_to(goals)

    def arrived(self) -> bool:
        """Whether the belief's mean is within the follower's reach of a goal."""
        return self.follower.at_goal(self.pose)

    def step(self, localized: bool = True) -> bool:
        """Act on the last ``sense``: the layers (``localize_layers`` until ``localized``), ``BackOff`` over them;
        one world step; the odometry moves the belief. Whether the robot touched something."""
        observation = {"pose": self.pose, **self.readings}
        command = np.asarray((self.agent if localized else self.wander).act(observation), dtype=np.float64)
        if self.back_off is not None:
            before = self.back_off.count
            command = self.back_off.command(self.readings["laser"], command.reshape(2))
            if self.back_off.count > before and self.map_updates is not None:
                self.map_updates.backed_off(self.pose)
        _, crashed = self.loop.drive(self.world, np.asarray(command, dtype=np.float64).reshape(1, 2))
        self.localizer.predict(np.asarray(self.odometry.read(self.world)[0, 0], dtype=np.float64))
        estimate, cov = self.localizer.estimate()
        self.trajectory.true.append(self.world.poses[0, 0].copy())
        self.trajectory.estimate.append(estimate)
        self.trajectory.std.append(position_std(cov))
        return bool(crashed.any())

    @property
    def back_offs(self) -> int:
        return 0 if self.back_off is None else self.back_off.count

    # ------------------------------------------------------------------------------------ map updates
    @property
    def planning_map(self):
        """The robot's map with the obstacles burnt in so far (the planner's grid before any update)."""
        return self.map_updates.obstacles.grid if self.map_updates is not None else self.follower.grid

    def obstacles_in_the_way(self, keep: np.ndarray) -> np.ndarray:
        """``[N, 2]`` laser hits off the map that block the path ahead (or all those seen, when stuck), sparing
        the points ``keep[M, 2]`` that must stay passable; empty without map updates or when nothing blocks."""
        if self.map_updates is None or self.follower.values is None:
            return np.zeros((0, 2))
        return self.map_updates.in_the_way(self.pose, self.std, self.readings["laser"], self.follower.values, keep)

    def add_obstacles(self, hits: np.ndarray, replan: Callable[[object], None]) -> bool:
        """Burn ``hits`` into the planning grid and follow it, planning afresh at the next ``go_to``. First
        ``replan(grid)`` (the mission re-plans on the updated grid) runs; where it raises ``UserError`` the
        stack keeps the old grid, re-plans to its goals, ignores the hits from then on, and returns False."""
        obstacles = self.map_updates.obstacles
        previous, grid = obstacles.grid, obstacles.with_burnt(hits)
        self.follower.grid, self.follower.values = grid, None
        try:
            replan(grid)
        except UserError:
            self.follower.grid, self.follower.values = previous, None
            self.follower.plan_to(self.follower.goals)
            obstacles.ignore(hits)
            return False
        obstacles.burn(hits)
        self.map_updates.updates += 1
        return True

    @property
    def grid_updates(self) -> int:
        return 0 if self.map_updates is None else self.map_updates.updates

    @property
    def obstacle_cells(self) -> int:
        return 0 if self.map_updates is None else self.map_updates.obstacles.cells_burnt

    def obstacles_found(self) -> np.ndarray:
        """``[N, 2]`` centres (m) of the cells burnt in."""
        return np.zeros((0, 2)) if self.map_updates is None else self.map_updates.obstacles.found()
