"""The guided mapping tour that comes before a mission (thesis 2.2: "To obtain the map, the robot is manually
guided by a human to explore the whole environment"; 2.6: "As a very first step, the whole environment ... is
mapped and obtained measurements ... are integrated into the occupancy grid").

The guide knows the building: it leads the robot to each of its ``places`` in turn down the value-iteration
field of the building's own map, steering by the true pose, and the mapper integrates the robot's range sensor
at the true poses every ``map_every`` steps (known poses, no SLAM, as in the thesis). A place the field cannot
reach from where the robot stands is skipped. The world of the tour is the building as it was mapped: what a
runner sets down later (boxes in a corridor) is not in it, so it is not on the robot's map either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from framework.world.grid import OccupancyGrid
from plugins.tasks.loop import SensorimotorLoop

STALL_STEPS, STALL_M = 300, 0.3  # a robot that moved less than 0.3 m in 300 steps is stuck (30 s at the Pioneer's dt)


@dataclass
class Tour:
    grid: OccupancyGrid  # the built map
    path: np.ndarray  # [T, 2] the true positions driven
    places_reached: int
    steps: int
    given_up: list  # [[x, y], ...] the places skipped (unreachable from where the robot stood) or stalled on


def guided_tour(
    robot, world, agent, follower, mapper, sensor: str, places, steps: int, map_every: int, progress, back_off=None
):
    """Drive ``robot`` (one, in ``world``'s one episode) through ``places [N, 2]`` with ``agent``, whose
    ``follower`` (a ``PlanFollowingLayer`` on the building's map) plans to each, for at most ``steps`` steps,
    integrating ``sensor``'s readings into ``mapper`` (already ``start``-ed); ``progress`` wraps the step loop;
    ``back_off`` (a ``BackOff`` on the laser) reverses the robot out of what it is about to hit, as on a mission.
    A place is skipped when the plan to it has no way from where the robot stands (``next_waypoint`` None:
    a robot in a cell the clearance blocks still has one, to the nearest reachable cell), and given up when
    the robot has not moved ``STALL_M`` in ``STALL_STEPS`` steps towards it."""
    layers = [s for layer in agent.layers for s in [getattr(layer, "sensor", None)] if s]
    names = list(dict.fromkeys([sensor, *layers, *(["laser"] if back_off is not None else [])]))
    loop = SensorimotorLoop(robot, [sensor], [], [], where="runner.tour")
    queue = list(np.asarray(places, dtype=np.float64).reshape(-1, 2))
    path, reached, target, since, given_up = [world.poses[0, 0, :2].copy()], 0, None, 0, []
    for t in progress(range(steps)):
        while target is None and queue:
            place = queue.pop(0)
            descent = follower.plan_to(place[None, :])
            if follower.at_goal(world.poses[0, 0]):
                reached += 1
            elif descent.next_waypoint(world.poses[0, 0]) is not None:  # from a blocked cell too: its way out
                target, since = place, t
            else:  # the guide cannot lead the robot there from here
                given_up.append(place.tolist())
        if target is None:
            break
        full = {n: robot.sensors[n].read(world) for n in names}
        if t % map_every == 0:
            mapper.update(world.poses, full[sensor])
        observation = {"pose": world.poses[0, 0].copy(), **{n: r[0, 0] for n, r in full.items()}}
        command = np.asarray(agent.act(observation), dtype=np.float64).reshape(2)
        if back_off is not None:
            command = back_off.command(full["laser"][0, 0], command)
        loop.drive(world, command.reshape(1, 2), who="runner.tour")
        path.append(world.poses[0, 0, :2].copy())
        if follower.at_goal(world.poses[0, 0]):
            reached, target = reached + 1, None
        elif t - since >= STALL_STEPS and np.hypot(*(path[-1] - path[-STALL_STEPS])) < STALL_M:
            given_up.append(target.tolist())
            target = None
    given_up += [place.tolist() for place in ([target] if target is not None else []) + queue]  # out of steps
    return Tour(mapper.occupancy_grid(), np.array(path), reached, len(path) - 1, given_up)
