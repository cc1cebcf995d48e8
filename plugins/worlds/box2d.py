"""The Box2D engine: one Box2D world per episode, real contacts, robots as dynamic bodies.

Each step sets every robot body's velocity from its wheel speeds (the heading at mid-step, as in the
batched engine's kinematics), lets Box2D resolve contacts (robots slide along walls and push each
other), and reports a robot as crashed while it touches a wall, a cylinder or another robot. With
``collision: stop`` a crashed robot is put back where it was. Rays are Box2D ray casts.

The arena's ``movables`` are dynamic discs that robots push (touching one is not a crash); floor
friction is modelled as linear and angular damping (``floor_damping``, 1/s).

Box2D is tuned for bodies of 0.1-10 units, so lengths are multiplied by ``scale`` (default 10: one
unit = 10 cm) inside Box2D; every value going in or out is in metres.

Box2D itself is imported when the first ``Box2DWorld`` is built, not with this module.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from framework.errors import UserError
from framework.world.base import ArenaWorld
from plugins.worlds import MAPS_DIR
from plugins.worlds.geometry import CompiledGeometry

_BOX2D: tuple | None = None  # (the Box2D module, the ray-cast callback class), once imported


def _box2d() -> tuple:
    """``(Box2D, _Closest)``, importing Box2D on first use."""
    global _BOX2D
    if _BOX2D is None:
        try:
            with warnings.catch_warnings():  # its SWIG bindings warn on import under Python 3.11+; nothing to act on
                warnings.simplefilter("ignore", DeprecationWarning)
                import Box2D
        except ImportError:  # pragma: no cover - box2d is a dependency; the message says how to get it
            raise UserError("world.engine=box2d needs the box2d package: pip install box2d") from None

        class _Closest(Box2D.b2RayCastCallback):
            """Ray-cast callback keeping the nearest hit, ignoring the casting robot's own body."""

            def __init__(self):
                super().__init__()
                self.fraction = 1.0
                self.ignore = None

            def ReportFixture(self, fixture, point, normal, fraction):  # noqa: N802 (Box2D's name)
                if fixture.body is self.ignore:
                    return -1.0
                self.fraction = fraction
                return fraction

        _BOX2D = (Box2D, _Closest)
    return _BOX2D


class Box2DWorld(ArenaWorld):
    """One Box2D world per episode; slow (Python per body and per ray) but physically faithful."""

    geometry_class = CompiledGeometry
    maps_dirs = (MAPS_DIR,)

    def __init__(self, *args, scale: float, floor_damping: float = 5.0, **kwargs):
        Box2D, closest = _box2d()
        super().__init__(*args, **kwargs)
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 1e-3 <= scale <= 1e6:
            raise UserError(
                f"{self.where}: scale (Box2D units per metre) must be a number in [0.001, 1e6], got {scale!r}"
            )
        self.scale = float(scale)
        s = self.scale
        area = math.pi * (self.robot_radius * s) ** 2
        robot_mass = float(self.body.mass)
        self._worlds, self._bodies, self._movables = [], [], []
        for _ in range(self.n_envs):
            world = Box2D.b2World(gravity=(0, 0), doSleep=False)
            static = world.CreateStaticBody()
            for x1, y1, x2, y2 in self.arena.segments:
                static.CreateEdgeFixture(vertices=[(x1 * s, y1 * s), (x2 * s, y2 * s)], friction=0.0)
            for x, y, r in self.arena.circles:
                static.CreateCircleFixture(radius=r * s, pos=(x * s, y * s), friction=0.0)
            movables = []
            for x, y, r, mass in self.arena.movables:
                obj = world.CreateDynamicBody(
                    position=(x * s, y * s),
                    linearDamping=floor_damping,
                    angularDamping=floor_damping,
                    userData="movable",
                )
                obj.CreateCircleFixture(radius=r * s, density=mass / (math.pi * (r * s) ** 2), friction=0.3)
                movables.append(obj)
            self._movables.append(movables)
            bodies = []
            for _ in range(self.n_robots):
                body = world.CreateDynamicBody(position=(0, 0), fixedRotation=False, bullet=True)
                body.CreateCircleFixture(radius=self.robot_radius * s, density=robot_mass / area, friction=0.0)
                bodies.append(body)
            self._worlds.append(world)
            self._bodies.append(bodies)
        self._crashed = np.zeros((self.n_envs, self.n_robots), dtype=bool)
        self._callback = closest()

    @property
    def movable_positions(self) -> np.ndarray:
        """Positions ``[B, M, 2]`` (m) of the pushable discs."""
        s = self.scale
        return np.array(
            [[(o.position[0] / s, o.position[1] / s) for o in objs] for objs in self._movables], dtype=np.float64
        ).reshape(self.n_envs, len(self.arena.movables), 2)

    def _place(self, poses: np.ndarray) -> None:
        s = self.scale
        for objs in self._movables:
            for obj, (x, y, _, _) in zip(objs, self.arena.movables):
                obj.transform = ((x * s, y * s), 0.0)
                obj.linearVelocity = (0, 0)
                obj.angularVelocity = 0.0
        for b, bodies in enumerate(self._bodies):
            for r, body in enumerate(bodies):
                x, y, th = poses[b, r]
                body.transform = ((x * s, y * s), float(math.atan2(math.sin(th), math.cos(th))))
                body.linearVelocity = (0, 0)
                body.angularVelocity = 0.0
        self._crashed[:] = False

    @property
    def poses(self) -> np.ndarray:
        s = self.scale
        out = np.empty((self.n_envs, self.n_robots, 3), dtype=np.float64)
        for b, bodies in enumerate(self._bodies):
            for r, body in enumerate(bodies):
                p = body.position
                out[b, r] = (p[0] / s, p[1] / s, math.atan2(math.sin(body.angle), math.cos(body.angle)))
        return out

    @property
    def crashed(self) -> np.ndarray:
        return self._crashed.copy()

    def step(self, wheel_speeds: np.ndarray) -> np.ndarray:
        ws = np.asarray(wheel_speeds, dtype=np.float64)
        v = 0.5 * (ws[..., 0] + ws[..., 1])
        omega = (ws[..., 1] - ws[..., 0]) / self.axle
        self._odometer += ws * self.dt
        s, dt = self.scale, self.dt
        before = self.poses if self.collision == "stop" else None
        for b, (world, bodies) in enumerate(zip(self._worlds, self._bodies)):
            for r, body in enumerate(bodies):
                heading = body.angle + 0.5 * omega[b, r] * dt
                body.linearVelocity = (v[b, r] * s * math.cos(heading), v[b, r] * s * math.sin(heading))
                body.angularVelocity = float(omega[b, r])
            world.Step(dt, 10, 8)
            for r, body in enumerate(bodies):
                self._crashed[b, r] = any(
                    edge.contact.touching and edge.other.userData != "movable" for edge in body.contacts
                )
        if before is not None and self._crashed.any():
            for b, r in np.argwhere(self._crashed):
                body = self._bodies[b][r]
                x, y, th = before[b, r]
                body.transform = ((x * s, y * s), float(body.angle))  # keeps the rotation, as the batched engine
                body.linearVelocity = (0, 0)
        return self.crashed

    def cast_rays(self, angles: np.ndarray, offsets: np.ndarray, max_range: float, group: int = 1) -> np.ndarray:
        angles = np.asarray(angles, dtype=np.float64).reshape(-1)
        offsets = np.asarray(offsets, dtype=np.float64).reshape(-1, 2)
        if group < 1 or len(angles) % group:
            raise ValueError(f"cast_rays: {len(angles)} rays do not split into groups of {group}")
        s = self.scale
        poses = self.poses
        out = np.full((self.n_envs, self.n_robots, len(angles)), max_range, dtype=np.float32)
        cb = self._callback
        for b, (world, bodies) in enumerate(zip(self._worlds, self._bodies)):
            for r, body in enumerate(bodies):
                x, y, th = poses[b, r]
                c, sn = math.cos(th), math.sin(th)
                cb.ignore = body
                for k, (a, (ox, oy)) in enumerate(zip(angles, offsets)):
                    px, py = x + ox * c - oy * sn, y + ox * sn + oy * c
                    dx, dy = math.cos(th + a), math.sin(th + a)
                    cb.fraction = 1.0
                    world.RayCast(cb, (px * s, py * s), ((px + dx * max_range) * s, (py + dy * max_range) * s))
                    out[b, r, k] = cb.fraction * max_range
        if group > 1:
            out = out.reshape(self.n_envs, self.n_robots, -1, group).min(axis=-1)
        return out
