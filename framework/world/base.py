"""What every engine shares: the arena, start poses, zones, light sources, line of sight, odometers.

An engine subclasses ``ArenaWorld`` and provides only the moving parts: ``poses``, ``_place(poses)``,
``step`` and ``cast_rays``. Two class attributes adapt the rest: ``geometry_class`` (the implementation
of the static queries, ``framework.world.geometry.StaticGeometry`` or a faster subclass) and
``maps_dirs`` (the folders searched last for an arena's ``map:``, see ``framework.world.arena``).
Everything here is vectorised over episodes and robots.

The world's parameters (``dt``, ``collision``, ``start``, ``clearance``, ``light_height``,
``light_intensity``) have no defaults here: the world plugin's dataclass schema is the one place they live.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np

from framework.errors import UserError
from framework.interfaces import RobotBody, World
from framework.world.arena import Arena, load_arena
from framework.world.geometry import StaticGeometry

START_MODES = ("listed", "choice", "random")
COLLISION_MODES = ("stop", "slide")


class ArenaWorld(World):
    """``n_envs`` episodes of ``n_robots`` robots of one body in one arena.

    ``start``: ``listed`` gives robot r of episode b the start pose ``(b * R + r) mod P``; ``choice`` draws
    one of the listed poses per robot with the generator (distinct within an episode where possible);
    ``random`` draws poses uniformly in free space with ``clearance`` (m) to every wall and robot.
    ``mounted_lights`` are the robot indices (within each episode) that carry a light bulb of
    ``light_intensity`` at ``light_height`` m (the Khepera team leader, thesis section 1.5).
    """

    geometry_class: type[StaticGeometry] = StaticGeometry
    maps_dirs: Sequence[str | os.PathLike] = ()

    def __init__(
        self,
        arena: Arena | str | dict,
        body: RobotBody,
        *,
        n_envs: int = 1,
        n_robots: int = 1,
        dt: float,
        collision: str,
        start: str,
        clearance: float,
        light_height: float,
        light_intensity: float,
        mounted_lights: Sequence[int] = (),
        where: str = "world",
    ):
        self.arena = (
            arena if isinstance(arena, Arena) else load_arena(arena, where=f"{where}: arena", maps_dirs=self.maps_dirs)
        )
        self.where = where
        if n_envs < 1 or n_robots < 1:
            raise UserError(f"{where}: n_envs and n_robots must be at least 1, got {n_envs}, {n_robots}")
        for key, value, low, high in (
            ("dt", dt, 0.0, 3600.0),
            ("clearance", clearance, 0.0, 1e3),
            ("light_height", light_height, -1e3, 1e3),
            ("light_intensity", light_intensity, 0.0, 1e6),
        ):
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
                or not low <= value <= high
                or (key == "dt" and value == 0)
            ):
                raise UserError(
                    f"{where}: {key} must be a finite number in {'(' if key == 'dt' else '['}{low:g}, "
                    f"{high:g}], got {value!r}"
                )
        if collision not in COLLISION_MODES:
            raise UserError(f"{where}: collision must be one of {', '.join(COLLISION_MODES)}, got '{collision}'")
        if start not in START_MODES:
            raise UserError(f"{where}: start must be one of {', '.join(START_MODES)}, got '{start}'")
        self.n_envs, self.n_robots, self.dt = int(n_envs), int(n_robots), float(dt)
        self.body = body
        self.robot_radius = float(body.radius)
        self.axle = float(body.axle)
        self.collision, self.start, self.clearance = collision, start, float(clearance)
        width, height = self.arena.size
        if 2 * self.robot_radius >= min(width, height):
            raise UserError(
                f"{self.arena.source}: a robot of diameter {2 * self.robot_radius:.3f} m does not fit in the "
                f"{width:.3f} x {height:.3f} m arena"
            )
        bad = [i for i in mounted_lights if not 0 <= int(i) < self.n_robots]
        if bad:
            raise UserError(f"{where}: mounted_lights {bad} name robots outside 0..{self.n_robots - 1}")
        self.mounted_lights = np.array([int(i) for i in mounted_lights], dtype=np.int64)
        self.light_height, self.light_intensity = float(light_height), float(light_intensity)
        self.geometry = self.geometry_class(self.arena)
        self._check_listed_starts()
        self.zone_names = [z.name for z in self.arena.zones]
        self._zone_centres = np.zeros((self.n_envs, len(self.arena.zones), 2))
        self._odometer = np.zeros((self.n_envs, self.n_robots, 2))

    # ----------------------------------------------------------------------------------- episodes
    def _check_listed_starts(self) -> None:
        starts = self.arena.start_poses
        if len(starts) == 0:
            return
        gap = self.geometry.clearance(starts[:, :2]) - self.robot_radius
        inside = (gap < 0) | self.geometry.inside_solid(starts[:, :2])
        if inside.any():
            i = int(np.argmax(inside))
            raise UserError(
                f"{self.arena.source}: start pose {i} {np.round(starts[i], 3).tolist()} puts the robot "
                f"(radius {self.robot_radius} m) inside a wall or obstacle"
            )

    def _validate_poses(self, poses: np.ndarray, what: str) -> np.ndarray:
        poses = np.asarray(poses, dtype=np.float64)
        if poses.shape != (self.n_envs, self.n_robots, 3):
            raise UserError(f"{what}: poses must have shape {(self.n_envs, self.n_robots, 3)}, got {poses.shape}")
        if not np.isfinite(poses).all():
            raise UserError(f"{what}: poses must be finite")
        gap = self.geometry.clearance(poses[..., :2]) - self.robot_radius
        bad = (gap < -1e-9) | self.geometry.inside_solid(poses[..., :2])
        if bad.any():
            b, r = np.argwhere(bad)[0]
            raise UserError(
                f"{what}: pose {np.round(poses[b, r], 3).tolist()} of robot {r} in episode {b} is inside a wall "
                f"or obstacle of {self.arena.source}"
            )
        return poses

    def _free_points(
        self, rng: np.random.Generator, n: int, margin: float, avoid: np.ndarray | None = None, min_gap: float = 0.0
    ) -> np.ndarray:
        """``n`` points uniformly in free space, each ``margin`` from walls (and ``min_gap`` from ``avoid[n, k, 2]``)."""
        x0, y0, x1, y1 = self.arena.bounds
        out = np.full((n, 2), np.nan)
        todo = np.arange(n)
        for _ in range(200):
            cand = rng.uniform((x0, y0), (x1, y1), size=(len(todo), 2))
            ok = (self.geometry.clearance(cand) >= margin) & ~self.geometry.inside_solid(cand)
            if avoid is not None and avoid.shape[1]:
                ok &= (np.linalg.norm(avoid[todo] - cand[:, None, :], axis=-1) >= min_gap).all(axis=1)
            out[todo[ok]] = cand[ok]
            todo = todo[~ok]
            if len(todo) == 0:
                return out
        raise UserError(
            f"{self.arena.source}: found no free place {margin:.3f} m clear of the walls (a robot of "
            f"radius {self.robot_radius} m plus clearance, or a random zone) in 200 tries"
        )

    def draw_start_poses(self, rng: np.random.Generator) -> np.ndarray:
        """Start poses ``[B, R, 3]`` by the ``start`` rule (see the class docstring)."""
        B, R = self.n_envs, self.n_robots
        listed = self.arena.start_poses
        if self.start != "random" and len(listed) == 0:
            raise UserError(
                f"{self.arena.source}: start '{self.start}' needs start_poses in the arena (or start: random)"
            )
        if self.start == "listed":
            poses = listed[(np.arange(B)[:, None] * R + np.arange(R)[None, :]) % len(listed)].copy()
        elif self.start == "choice":
            keys = rng.random((B, len(listed)))
            order = np.argsort(keys, axis=1)
            poses = listed[order[:, np.arange(R) % len(listed)]].copy()
        else:
            poses = np.zeros((B, R, 3))
            margin = self.robot_radius + self.clearance
            for r in range(R):  # robots one after another, each clear of the ones already placed
                poses[:, r, :2] = self._free_points(rng, B, margin, poses[:, :r, :2], 2 * margin)
            poses[..., 2] = np.nan
        heading = np.isnan(poses[..., 2])
        poses[..., 2] = np.where(heading, rng.uniform(-np.pi, np.pi, size=(B, R)), poses[..., 2])
        return poses

    def reset(self, rng: np.random.Generator, poses: np.ndarray | None = None) -> None:
        """Start every episode at ``poses [B, R, 3]`` or at drawn start poses; redraw random zones."""
        poses = self.draw_start_poses(rng) if poses is None else self._validate_poses(poses, self.where)
        self._draw_zones(rng)
        self._odometer[:] = 0.0
        self._place(poses)

    def _draw_zones(self, rng: np.random.Generator) -> None:
        for z, zone in enumerate(self.arena.zones):
            if zone.random:
                self._zone_centres[:, z] = self._free_points(rng, self.n_envs, zone.radius)
            else:
                self._zone_centres[:, z] = zone.center

    def share_random_zones(self, groups: np.ndarray) -> None:
        """Give every episode the random zones drawn for the first episode of its group
        (``groups[B]`` ints): e.g. the policies of a generation meeting the same zone in the same trial."""
        groups = np.asarray(groups)
        if groups.shape != (self.n_envs,):
            raise ValueError(f"share_random_zones: groups must be [{self.n_envs}], got {list(groups.shape)}")
        _, first = np.unique(groups, return_index=True)
        lookup = dict(zip(groups[first].tolist(), first.tolist()))
        source = np.array([lookup[g] for g in groups.tolist()])
        random = [z for z, zone in enumerate(self.arena.zones) if zone.random]
        self._zone_centres[:, random] = self._zone_centres[source][:, random]

    def _place(self, poses: np.ndarray) -> None:  # pragma: no cover - engines implement it
        raise NotImplementedError

    # ----------------------------------------------------------------------------------- queries
    @property
    def odometer(self) -> np.ndarray:
        return self._odometer

    @property
    def zone_centres(self) -> np.ndarray:
        """Zone centres ``[B, Z, 2]`` (m) of this episode (random zones move between episodes)."""
        return self._zone_centres

    def in_zones(self, points: np.ndarray | None = None) -> np.ndarray:
        """``bool[B, R, Z]``: whether each robot's centre (or ``points [B, R, 2]``) lies in each zone."""
        p = self.poses[..., :2] if points is None else np.asarray(points)
        return self._inside(p)

    def _inside(self, p: np.ndarray) -> np.ndarray:
        """``bool[B, ..., Z]`` for points ``p [B, ..., 2]``."""
        zones = self.arena.zones
        out = np.zeros(p.shape[:-1] + (len(zones),), dtype=bool)
        extra = (1,) * (p.ndim - 2)
        for z, zone in enumerate(zones):
            if zone.rect is not None:
                x0, y0, x1, y1 = zone.rect
                out[..., z] = (p[..., 0] >= x0) & (p[..., 0] <= x1) & (p[..., 1] >= y0) & (p[..., 1] <= y1)
            else:
                c = self._zone_centres[:, z].reshape((self.n_envs,) + extra + (2,))
                out[..., z] = ((p - c) ** 2).sum(-1) <= zone.radius**2
        return out

    def on_floor(self, offsets: np.ndarray) -> np.ndarray:
        """``bool[B, R, K]``: whether points at ``offsets [K, 2]`` (robot frame) lie in a floor zone."""
        floor = np.array([z.floor for z in self.arena.zones], dtype=bool)
        if not floor.any():
            return np.zeros((self.n_envs, self.n_robots, len(offsets)), dtype=bool)
        return self._inside(self.sensor_points(offsets))[..., floor].any(axis=-1)

    def light_sources(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(positions [B, Q, 3] m (x, y, height), intensities [Q], carrier [Q])``.

        The arena's fixed lights first (carrier -1), then the bulbs on robots (carrier = robot index).
        """
        fixed = self.arena.lights
        pos = np.broadcast_to(fixed[None, :, :3], (self.n_envs, len(fixed), 3))
        carried = self.poses[:, self.mounted_lights, :2]
        carried = np.concatenate([carried, np.full(carried.shape[:-1] + (1,), self.light_height)], axis=-1)
        positions = np.concatenate([pos, carried], axis=1)
        intensity = np.concatenate([fixed[:, 3], np.full(len(self.mounted_lights), self.light_intensity)])
        carrier = np.concatenate([np.full(len(fixed), -1), self.mounted_lights])
        return positions, intensity, carrier

    def line_of_sight(self, origins: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """Whether nothing static (wall, cylinder) lies between each origin and target ``[..., 2]`` (m)."""
        return ~self.geometry.blocked(origins, targets)
