"""Task ``collective_homing``: three Kheperas find a home area together, thesis section 1.5 (Fig. 1.12-1.14).

One network drives every robot of an episode. The leader (robot ``leader``) carries a light bulb
(``robot.light_bulb=[0]``) that the others can see with their passive light sensors up to about 20 cm;
the home is a floor zone placed at random in every trial, seen by the ground sensor. Per step k of
trial j:

    T = L * M_1 * ... (one M per follower)               in [0, 2]
    L = V (1 - sqrt(dV)) (1 - i) + Z                      the leader's 1.4.1 term (its wheels as fractions
                                                          of ``full_speed``, its IR) plus
                                                          Z = 1 while it is in the home area
    M_i = 1 - D(i, leader),  D = min(dist / follow_distance, 1)   (dist in m, 200 mm in the thesis)

``dist`` is measured between the bodies (``measure: surfaces``, the default): the thesis puts M in
[0, 1], which a distance between centres never gives (two 70 mm Kheperas touching are 70 mm apart,
so M <= 0.65 and a team parked at home scores at most ~211 of the 1000 per trial, against the
thesis' "above 400" for well-trained teams). ``measure: centres`` takes the centres' distance.

``S_j = sum_k T`` (0..1000 for 500 steps) and the fitness is ``sum_j S_j``. "As soon as any robot hits a
wall or another robot, simulation was stopped": an episode adds nothing after its first collision.

Inputs: the thesis' 17 = 8 IR + 8 light + 1 ground, each divided by its maximum ("17 values from
the interval [0, 1]"). The robots cannot tell who leads (a robot does not see its own bulb); with
``leader_bit`` an 18th input is 1 for the leader and 0 for the others (not in the thesis).

Start: every robot uniform in the free arena, as the world draws it ("the starting position of robots
was randomly chosen"); with ``group_start`` (m) the followers are instead drawn in a disc of that
radius around the leader, so that a trial starts with the team inside the 20 cm over which both the
light and M reach (with uniform starts both followers are within 20 cm of the leader in about 4 % of
the trials, and T is 0 until they find it).

``summarise`` gives each episode's mean distance from the followers to the leader over the steps
before the first collision (``distance_to_leader``), what the light-off test compares: the
``evaluations`` entry ``light_off`` rebuilds the world without the bulb (thesis Fig. 1.14 right).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import Kernel
from framework.schema import bounded
from plugins.tasks.base import SpeedScoredConfig, SpeedScoredTask, ZoneVisits
from plugins.tasks.kernels import flat_positions, homing_reward

MEASURES = ("surfaces", "centres")


@dataclass
class CollectiveHomingConfig(SpeedScoredConfig):
    trials: int = bounded(10, ge=1)  # "simulation was launched 10 times"
    steps: int = bounded(500, ge=1)  # "500 simulation steps"
    inputs: list[str] = field(default_factory=lambda: ["ir", "light", "ground"])  # 8 + 8 + 1 = 17
    normalise: bool = True  # every input into [0, 1]
    robots: int = bounded(3, ge=1)  # "the group consisted of three Khepera robots"
    leader: int = bounded(0, ge=0)  # the robot carrying the bulb (robot.light_bulb=[0]), below robots
    follow_distance: float = bounded(0.2, gt=0)  # m: D = 1 beyond 200 mm
    leader_bit: bool = False  # an 18th input, 1 for the leader (not in the thesis)
    zone: str = "home"  # the arena zone the leader should reach
    group_start: float | None = bounded(None, gt=0)  # m: followers start within this of the leader (None: all
    # uniform)
    measure: str = "surfaces"  # dist between the bodies ("surfaces") or their centres ("centres")

    def __post_init__(self):
        super().__post_init__()
        if self.leader >= self.robots:
            raise ConfigError(f"leader: a robot index below robots ({self.robots}), got {self.leader}")
        if self.measure not in MEASURES:
            raise ConfigError(f"measure: one of {', '.join(MEASURES)}, got {self.measure!r}")


class CollectiveHoming(SpeedScoredTask):
    """Thesis 1.5: T = L x M_1 x M_2 per step, stopped at the first collision; light-off test."""

    name = "collective_homing"
    stop_on_crash = True

    def __init__(self, config: CollectiveHomingConfig, **deps):
        self.n_robots, self.leader = int(config.robots), int(config.leader)
        self.follow_distance, self.zone = float(config.follow_distance), str(config.zone)
        self.group_start = None if config.group_start is None else float(config.group_start)
        self.measure = config.measure
        self.extra_inputs = 1 if config.leader_bit else 0
        super().__init__(config, **deps)
        self.followers = [r for r in range(self.n_robots) if r != self.leader]

    @property
    def evaluations(self):
        return {"light_off": {"mounted_lights": []}}

    def start_poses(self, world, rng):
        """Random, as the thesis: ``[trials, R, 3]`` drawn by the world (``start: random``), one draw per
        trial shared by every policy. With ``group_start`` each follower is then moved to a point drawn
        uniformly in the disc of that radius around the leader, clear of the walls and of the robots
        placed before it."""
        poses = world.draw_start_poses(rng)[: self.trials]
        if self.group_start is None:
            return poses
        margin = world.robot_radius + world.clearance
        for r in self.followers:
            others = [q for q in range(self.n_robots) if q < r or q == self.leader]
            todo = np.arange(len(poses))
            for _ in range(200):
                angle = rng.uniform(-np.pi, np.pi, len(todo))
                reach = self.group_start * np.sqrt(rng.uniform(0.0, 1.0, len(todo)))
                points = poses[todo, self.leader, :2] + reach[:, None] * np.stack([np.cos(angle), np.sin(angle)], -1)
                ok = (world.geometry.clearance(points) >= margin) & ~world.geometry.inside_solid(points)
                ok &= (np.linalg.norm(poses[todo][:, others, :2] - points[:, None], axis=-1) >= 2 * margin).all(axis=1)
                poses[todo[ok], r, :2] = points[ok]
                todo = todo[~ok]
                if len(todo) == 0:
                    break
            else:
                raise ConfigError(
                    f"task 'collective_homing': found no free start within group_start "
                    f"{self.group_start} m of the leader in 200 tries"
                )
        return poses

    def begin(self, world, rng, policies):
        if self.zone not in world.zone_names:
            raise ConfigError(
                f"task 'collective_homing': arena '{world.arena.name}' has no zone '{self.zone}'; "
                f"its zones: {world.zone_names}"
            )
        poses = self.start_poses(world, rng)
        if len(poses) < self.trials:
            raise ConfigError("task 'collective_homing': the world drew fewer start poses than trials")
        world.reset(rng, np.tile(poses, (policies, 1, 1)))
        world.share_random_zones(np.arange(world.n_envs) % self.trials)
        return {
            "zone": world.zone_names.index(self.zone),
            "home": ZoneVisits(world, self.leader),
            "distance": np.zeros(world.n_envs),
            "counted": np.zeros(world.n_envs),
            "alive": np.ones(world.n_envs, dtype=bool),
        }

    def extra(self, world):
        if not self.extra_inputs:
            return None
        bit = np.zeros((world.n_envs, self.n_robots, 1))
        bit[:, self.leader] = 1.0
        return bit.reshape(-1, 1)

    def reward_kernel(self, world, episode):
        """``homing_reward``: T = L x M_1 x ..., with the leader's zone visits, the followers' distances
        and the alive mask of ``episode`` updated in place."""
        x = flat_positions(world)[0]
        home = episode["home"]
        gap_offset = 2 * world.robot_radius if self.measure == "surfaces" else 0.0
        state = (self.leader, np.array(self.followers, dtype=np.int64), self.speed_scale)
        state += (x.dtype.type(gap_offset), x.dtype.type(self.follow_distance), episode["zone"])
        state += (*home.arguments(x), home.visited, episode["distance"], episode["counted"], episode["alive"])
        return Kernel(homing_reward, state)

    def summarise(self, world, episode):
        return {
            "distance_to_leader": episode["distance"] / np.maximum(episode["counted"], 1),
            "home_found": episode["home"].visited[:, episode["zone"]],
            "steps_alive": episode["counted"],
        }

    def success(self, result):
        """The leader reached home in every trial ("able to find the target area in all ten trials")."""
        return result["home_found"].all(axis=1)
