"""Map updates of the navigation stack: obstacles the map does not have, burnt into the planning grid.

The reactive layer steers round a box standing in a corridor, but the field it hands back to still runs
through it: the robot backs off, returns and backs off again. ``MapUpdates`` decides when what the laser
sees off the map (``plugins.waste.obstacles.DiscoveredObstacles``) is to be burnt in: when at least
``min_hits`` unexplained end points lie within the planner's clearance of the next ``reach`` m of the path,
or when ``stuck_back_offs`` back-offs happened within ``stuck_radius`` of each other (then every hit seen).
Hits close to a point that must stay passable (``keep``: a goal's field starts in its cell) are never burnt,
nor hits that would cut those points off the robot or each other (more likely a mapped wall seen from a
wrong pose): those are ignored from then on. Nothing is looked at while the belief's position std exceeds
``margin``: seen from a pose that uncertain, a mapped wall is no evidence of a new obstacle.
"""

from __future__ import annotations

import numpy as np

from plugins.waste.obstacles import DiscoveredObstacles, connected


def nearest(points: np.ndarray, others: np.ndarray) -> np.ndarray:
    """Distance (m) from each of ``points[N, 2]`` to the nearest of ``others[M, 2]`` (M >= 1)."""
    return np.hypot(*(points[:, None, :] - others[None, :, :]).transpose(2, 0, 1)).min(axis=1)


class MapUpdates:
    """When to burn laser hits into the planning grid (module docstring); ``updates`` counts the burns."""

    def __init__(
        self,
        grid,
        mapped,
        laser,
        planner,
        robot_radius: float,
        *,
        reach: float,
        margin: float,
        min_hits: int,
        stuck_back_offs: int,
        stuck_radius: float,
    ):
        self.obstacles = DiscoveredObstacles(grid, mapped, laser, reach, margin)
        self.planner, self.resolution = planner, float(grid.resolution)
        self.margin, self.min_hits = float(margin), int(min_hits)
        self.stuck_back_offs, self.stuck_radius = int(stuck_back_offs), float(stuck_radius)
        # a hit this close to the path ahead blocks it: the planner keeps the robot's centre this far from walls
        self.blocking = max(float(getattr(planner, "clearance", 0.0)), float(robot_radius))
        self.ahead_cells = max(1, int(reach / grid.resolution))
        self.back_offs_at: list[np.ndarray] = []  # estimated positions of the back-offs since the last burn
        self.updates = 0

    def backed_off(self, pose) -> None:
        self.back_offs_at.append(np.asarray(pose)[:2].copy())

    def stuck(self) -> bool:
        recent = np.array(self.back_offs_at[-self.stuck_back_offs :]).reshape(-1, 2)
        return (
            self.stuck_back_offs > 0
            and len(recent) == self.stuck_back_offs
            and float(np.hypot(*(recent - recent.mean(0)).T).max()) <= self.stuck_radius
        )

    def in_the_way(self, pose, std: float, ranges, values, keep: np.ndarray) -> np.ndarray:
        """``[N, 2]`` hits to burn in, seen from ``pose`` (position std ``std``) with laser ``ranges``, on the path
        down ``values`` (the followed value function), sparing ``keep[M, 2]``; empty: nothing to burn."""
        none = np.zeros((0, 2))
        if std > self.margin:
            return none
        hits = self.obstacles.unexplained(pose, ranges)
        stuck = self.stuck()
        if len(hits) < (1 if stuck else self.min_hits):
            return none
        if not stuck:
            ahead = values.path(pose[:2], max_points=self.ahead_cells)
            if len(ahead) == 0 or np.count_nonzero(nearest(hits, ahead) < self.blocking) < self.min_hits:
                return none
        hits = hits[nearest(hits, keep) > self.blocking + self.resolution]
        self.back_offs_at.clear()
        if len(hits) == 0:
            return none
        if not connected(self.planner, self.obstacles.with_burnt(hits), np.array([pose[:2], *keep])):
            self.obstacles.ignore(hits)
            return none
        return hits
