"""Measurement models p(z | x) of Monte-Carlo localization, one per sensor (kind ``measurement``).

A localizer's ``measurements`` maps a sensor name (a key of ``robot.sensors``) to one of these; the
localizer ``bind``s each to its mounted sensor (the geometry: camera offset, IR positions, laser
beams) and to the map (landmarks, the precomputed ``DistanceField``), then adds every model's
``log_likelihood`` of the sensor's reading to the particles' log weights: the readings are fused by
multiplying their likelihoods.

- ``landmark_bearings``: the camera's coloured landmarks, bearing only (thesis 2.5: the distance "turned
  out not to be reliable"). The bearing error ``e`` has the von Mises density ``exp(kappa (cos e - 1))``, the
  circular Gaussian (``kappa = 1 / sigma^2``: a Gaussian of ``sigma`` for small errors), computed from dot
  products without an arctangent; a floor covers misdetections; and negative information: a landmark that a particle should see (in its field of view, within range) but
  the camera does not report multiplies the weight by ``miss_likelihood`` (occlusion is not modelled,
  hence not 0). Without it a global belief takes hundreds of steps to leave the poses that see nothing.
- ``ir_bumpers``: IR sensors as bumpers (thesis 2.5: "eight infra-red distance sensors were used as
  bumpers only"): a reading above the sensor's response at ``contact_distance`` is a contact. A particle
  expects a contact where one of the sensor's cone rays (the sensor's own ``ray_angles``) meets a wall
  within ``contact_distance``, read from a precomputed ``ContactTable`` (one lookup per sensor); either answer may be wrong with
  ``false_rate``. (A direction-free version, "a wall within a ball ahead of the sensor", was measured
  to pull the belief ~1 cm away from a wall the robot runs along, and worse than dead reckoning.)
- ``laser_field``: the likelihood field of a range finder (Probabilistic Robotics, Table 6.3) for the
  Pioneer's laser: every ``beam_step``-th beam's end point is scored by its distance to the nearest wall.

Each model computes in numpy, or with the compiled kernels (``plugins.localizers.kernels``) when the
localizer asks for them; both give the same numbers. A model with a ``kernel`` slot packs its geometry
and a reading for it (``kernel_args``), so that the localizer weighs with every such model in one
compiled pass over the particles.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from framework.errors import ConfigError
from framework.schema import bounded
from plugins.localizers import kernels
from plugins.localizers.distance_field import ContactTable, DistanceField, shared


def _attribute(sensor, names: tuple[str, ...], model: str, where: str):
    missing = [n for n in names if not hasattr(sensor, n)]
    if missing:
        raise ConfigError(
            f"{where} ({model}): sensor {type(sensor).__name__} has no {', '.join(missing)}; "
            f"{model} needs a sensor that has"
        )
    return [getattr(sensor, n) for n in names]


class MeasurementModel(ABC):
    """One sensor's likelihood. ``bind`` once (before ``log_likelihood``) with the mounted sensor, the
    world (its arena) and the map's distance field; ``where`` names the config path in messages."""

    kernel: str | None = None  # its slot of kernels.log_likelihood (None: it has none)

    @abstractmethod
    def bind(self, sensor, world, field: DistanceField, where: str) -> None: ...

    @abstractmethod
    def log_likelihood(self, particles: np.ndarray, reading: np.ndarray, out: np.ndarray, compiled: bool) -> None:
        """Add ``log p(reading | particle)`` to ``out[M]`` for ``particles[M, 3]``."""

    def kernel_args(self, particles: np.ndarray, reading: np.ndarray) -> tuple:
        """The model and ``reading`` packed for its ``kernel`` slot, to weigh ``particles``."""
        raise NotImplementedError(f"{type(self).__name__} has no compiled kernel")


@dataclass
class LandmarkBearingsConfig:
    sigma: float = bounded(0.05, gt=0)  # rad (kappa = 1 / sigma^2); the camera's noise (0.02) and 0.018-rad pixel,
    # with margin
    floor: float = bounded(0.01, ge=0, lt=1)  # likelihood of a bearing no landmark explains (a misdetection)
    miss_likelihood: float = bounded(0.1, gt=0, le=1)  # factor for a landmark expected in view but not seen
    # (1: no negative information)
    visibility_resolution: float = bounded(0.02, gt=0)  # m: cells of the table of which landmarks a wall hides
    # from where


class LandmarkBearings(MeasurementModel):
    """Bearings to coloured landmarks (a ``camera`` reading: seen flags, then bearings, per colour)."""

    kernel = "bearings"

    def __init__(self, config: LandmarkBearingsConfig):
        self.sigma, self.floor = float(config.sigma), float(config.floor)
        self.visibility_resolution = float(config.visibility_resolution)
        self.kappa, self.miss = 1.0 / self.sigma**2, float(config.miss_likelihood)

    def bind(self, sensor, world, field, where):
        colours, offset, half_fov, max_range = _attribute(
            sensor, ("colours", "offset", "half_fov", "max_range"), "landmark_bearings", where
        )
        self.half_fov, self.max_range = float(half_fov), float(max_range)
        self.cos_half_fov = math.cos(self.half_fov)
        self.n = len(colours)
        self.offset = np.asarray(offset, dtype=np.float64).reshape(2)
        arena = world.arena
        channel = {colour: k for k, colour in enumerate(colours)}
        self.landmark_x = np.ascontiguousarray(arena.landmarks[:, 0], dtype=np.float64)
        self.landmark_y = np.ascontiguousarray(arena.landmarks[:, 1], dtype=np.float64)
        self.landmark_channel = np.array([channel.get(c, -1) for c in arena.landmark_colours], dtype=np.int64)
        self.visible = self.visibility(world)

    def visibility(self, world) -> np.ndarray:
        """``bool[L, H, W]``: whether landmark ``l`` is in line of sight from each cell's centre (a landmark that
        a wall hides is not missed when the camera does not report it; the camera checks the same line)."""
        x0, y0, x1, y1 = world.arena.bounds
        res = self.visibility_resolution
        w, h = math.ceil((x1 - x0) / res), math.ceil((y1 - y0) / res)
        self.visible_origin, self.visible_inv_res = (float(x0), float(y0)), 1.0 / res
        cols, rows = np.meshgrid(np.arange(w), np.arange(h))
        centres = np.stack([x0 + (cols + 0.5) * res, y0 + (rows + 0.5) * res], axis=-1).reshape(-1, 2)
        out = np.zeros((len(self.landmark_x), h, w), dtype=np.bool_)
        for i, target in enumerate(np.column_stack([self.landmark_x, self.landmark_y])):
            ray = target - centres
            short = target - 0.01 * ray / np.maximum(np.hypot(ray[:, 0], ray[:, 1]), 1e-9)[:, None]  # 1 cm short
            out[i] = world.line_of_sight(centres, short).reshape(h, w)
        return out

    def hidden(self, i: int, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        """Whether landmark ``i`` is out of sight from camera points ``(cx, cy)`` (off the table: hidden)."""
        _, h, w = self.visible.shape
        fx = (cx - self.visible_origin[0]) * self.visible_inv_res
        fy = (cy - self.visible_origin[1]) * self.visible_inv_res
        inside = (fx >= 0) & (fx < w) & (fy >= 0) & (fy < h)
        col, row = np.where(inside, fx, 0).astype(np.int64), np.where(inside, fy, 0).astype(np.int64)
        return ~inside | ~self.visible[i, row, col]

    def bearings(self, reading: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``seen`` flags and ``cos, sin`` of the bearings, per colour, of a camera ``reading``."""
        reading = np.asarray(reading, dtype=np.float64)
        bearing = reading[self.n : 2 * self.n]
        return reading[: self.n] > 0.5, np.cos(bearing), np.sin(bearing)

    def kernel_args(self, particles, reading):
        return (
            self.offset[0],
            self.offset[1],
            self.landmark_x,
            self.landmark_y,
            self.landmark_channel,
            *self.bearings(reading),
            self.kappa,
            self.floor,
            self.miss,
            self.cos_half_fov,
            self.max_range,
            self.visible,
            *self.visible_origin,
            self.visible_inv_res,
        )

    def log_likelihood(self, particles, reading, out, compiled):
        if compiled:
            kernels.add_log_likelihood(particles, {self.kernel: self.kernel_args(particles, reading)}, out)
            return
        seen, cos_z, sin_z = self.bearings(reading)
        c, s = np.cos(particles[:, 2]), np.sin(particles[:, 2])
        cx = particles[:, 0] + c * self.offset[0] - s * self.offset[1]
        cy = particles[:, 1] + s * self.offset[0] + c * self.offset[1]
        product = np.ones(len(particles))
        for k in range(self.n):
            ux, uy = c * cos_z[k] - s * sin_z[k], s * cos_z[k] + c * sin_z[k]
            best = np.zeros(len(particles))
            for i in np.flatnonzero(self.landmark_channel == k):
                dx, dy = self.landmark_x[i] - cx, self.landmark_y[i] - cy
                distance = np.sqrt(dx * dx + dy * dy)
                if seen[k]:
                    best = np.maximum(best, np.exp(self.kappa * ((dx * ux + dy * uy) / distance - 1.0)))
                else:
                    in_view = (dx * c + dy * s >= self.cos_half_fov * distance) & (distance <= self.max_range)
                    product *= np.where(in_view & ~self.hidden(i, cx, cy), self.miss, 1.0)
            if seen[k]:
                product *= self.floor + (1.0 - self.floor) * best
        out += np.log(product)


@dataclass
class IRBumpersConfig:
    contact_distance: float = bounded(0.03, gt=0)  # m: a reading above the response at this distance is a contact
    false_rate: float = bounded(0.05, ge=0, lt=0.5)  # probability that a contact is missed or imagined
    directions: int = bounded(64, ge=1, le=ContactTable.MAX_DIRECTIONS)  # headings of the precomputed contact
    # table (5.6 degrees apart)


class IRBumpers(MeasurementModel):
    """IR proximity sensors thresholded into contacts, against a precomputed contact table."""

    kernel = "bumpers"

    def __init__(self, config: IRBumpersConfig):
        self.contact_distance, self.false_rate = float(config.contact_distance), float(config.false_rate)
        self.directions = int(config.directions)

    def bind(self, sensor, world, field, where):
        offsets, angles, ray_angles, n_rays, response = _attribute(
            sensor, ("offsets", "angles", "ray_angles", "n_rays", "response"), "ir_bumpers", where
        )
        self.threshold = float(response(np.array([self.contact_distance]))[0])
        if not self.threshold > 0:
            raise ConfigError(
                f"{where}.contact_distance: {self.contact_distance} m is beyond the IR sensors' range "
                f"(their response there is 0)"
            )
        offsets = np.asarray(offsets, dtype=np.float64)
        self.sensor_x, self.sensor_y = np.ascontiguousarray(offsets[:, 0]), np.ascontiguousarray(offsets[:, 1])
        self.sensor_angle = np.ascontiguousarray(angles, dtype=np.float64)
        fan = np.asarray(ray_angles, dtype=np.float64)[: int(n_rays)] - self.sensor_angle[0]  # the cone's rays
        key = ("contact", field.resolution, self.contact_distance, self.directions, tuple(np.round(fan, 12)))
        self.table = shared(world, key, lambda: ContactTable(world, field, self.contact_distance, self.directions, fan))

    def contacts(self, reading: np.ndarray) -> np.ndarray:
        """Which sensors of an IR ``reading`` report a contact."""
        return np.asarray(reading, dtype=np.float64) >= self.threshold

    def kernel_args(self, particles, reading):
        return (
            self.sensor_x,
            self.sensor_y,
            self.sensor_angle,
            self.contacts(reading),
            *self.table.kernel_args(),
            self.false_rate,
        )

    def log_likelihood(self, particles, reading, out, compiled):
        if compiled:
            kernels.add_log_likelihood(particles, {self.kernel: self.kernel_args(particles, reading)}, out)
            return
        bumped = self.contacts(reading)
        th = particles[:, 2:3]
        c, s = np.cos(th), np.sin(th)
        expected = self.table.at(
            particles[:, 0:1] + c * self.sensor_x - s * self.sensor_y,
            particles[:, 1:2] + s * self.sensor_x + c * self.sensor_y,
            th + self.sensor_angle,
        )
        likelihood = np.where(expected == bumped, 1.0 - self.false_rate, self.false_rate)
        product = likelihood[:, 0].copy()
        for k in range(1, likelihood.shape[1]):  # in the kernel's order
            product *= likelihood[:, k]
        out += np.log(product)


@dataclass
class LaserFieldConfig:
    sigma: float = bounded(0.05, gt=0)  # m: spread of an end point around the nearest wall
    z_hit: float = bounded(0.95, gt=0)  # weight of the Gaussian around the wall
    z_random: float = bounded(0.05, gt=0)  # weight of a random reading (per beam, unnormalised)
    beam_step: int = bounded(10, ge=1)  # use every beam_step-th beam (neighbouring beams are not independent)
    anneal: float = bounded(0.0, ge=0)  # sigma at least anneal x the particles' position spread (0: sigma fixed)


class LaserLikelihoodField(MeasurementModel):
    """A laser scan's end points scored against the distance field (beams at maximum range are skipped).

    Annealing (``anneal`` > 0), for global localization: a belief spread over a building has no particle
    within a sigma of the true pose (30000 particles over Willow's free space are ~20 cm and 0.2 rad
    apart, and 0.2 rad moves a beam's end 2 m at 10 m), so a sharp model hands every weight to whichever
    wrong place fits a few beams best and the belief collapses there in one update (measured). The model
    is blurred instead to ``sigma * 2^k``, the smallest such at least ``anneal`` times the particles'
    position spread, so the belief narrows step by step as the evidence piles up. One precomputed table
    per level, the same for both paths.
    """

    MAX_LEVEL = 8  # sigma * 256 at most
    kernel = "laser"

    def __init__(self, config: LaserFieldConfig):
        self.sigma, self.z_hit, self.z_random = float(config.sigma), float(config.z_hit), float(config.z_random)
        self.beam_step, self.anneal = int(config.beam_step), float(config.anneal)

    def bind(self, sensor, world, field, where):
        angles, offsets, max_range = _attribute(sensor, ("angles", "offsets", "max_range"), "laser_field", where)
        self.used = np.arange(0, len(angles), self.beam_step)
        angles = np.asarray(angles, dtype=np.float64)[self.used]
        self.cos_a, self.sin_a = np.cos(angles), np.sin(angles)
        self.offset = np.asarray(offsets, dtype=np.float64).reshape(-1, 2)[0]
        self.max_range = float(max_range) * (1 - 1e-6)
        self.field, self.tables = field, {}
        self.outside = math.log(self.z_random)  # an end point off the map: a random reading

    def beam_log_likelihood(self, distance: np.ndarray, sigma: float) -> np.ndarray:
        """log p of an end point ``distance`` (m) from the nearest wall."""
        d = distance / sigma
        return np.log(self.z_hit * np.exp(-0.5 * d * d) + self.z_random)

    def level(self, particles: np.ndarray) -> int:
        """The blur level for ``particles``: 0 (``sigma``) unless annealing."""
        if self.anneal == 0:
            return 0
        spread = math.sqrt(float(particles[:, 0].var() + particles[:, 1].var()))
        wanted = self.anneal * spread / self.sigma
        return 0 if wanted <= 1 else min(self.MAX_LEVEL, math.ceil(math.log2(wanted)))

    def table(self, level: int) -> DistanceField:
        """log p of an end point per cell at ``sigma * 2^level``, computed once."""
        if level not in self.tables:
            self.tables[level] = self.field.map(lambda d: self.beam_log_likelihood(d, self.sigma * 2.0**level))
        return self.tables[level]

    def ranges(self, reading: np.ndarray) -> np.ndarray:
        """The used beams' ranges of a laser ``reading``."""
        return np.asarray(reading, dtype=np.float64)[self.used]

    def kernel_args(self, particles, reading):
        return (
            self.offset[0],
            self.offset[1],
            self.cos_a,
            self.sin_a,
            self.ranges(reading),
            self.max_range,
            *self.table(self.level(particles)).kernel_args(),
            self.outside,
        )

    def log_likelihood(self, particles, reading, out, compiled):
        if compiled:
            kernels.add_log_likelihood(particles, {self.kernel: self.kernel_args(particles, reading)}, out)
            return
        ranges = self.ranges(reading)
        beam = self.table(self.level(particles))
        keep = ranges < self.max_range
        r, cos_a, sin_a = ranges[keep], self.cos_a[keep], self.sin_a[keep]
        th = particles[:, 2:3]
        c, s = np.cos(th), np.sin(th)
        lx = particles[:, 0:1] + c * self.offset[0] - s * self.offset[1]
        ly = particles[:, 1:2] + s * self.offset[0] + c * self.offset[1]
        ex = lx + r * (cos_a * c - sin_a * s)
        ey = ly + r * (sin_a * c + cos_a * s)
        out += beam.at(ex, ey, outside=self.outside).sum(axis=1)
