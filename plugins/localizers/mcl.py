"""Monte-Carlo localization (thesis Algorithm 8; Probabilistic Robotics, Table 8.2 and 8.3 and 8.4).

A belief over one robot's pose as ``M`` weighted particles ``(x, y, theta)``:

1. ``predict``: every particle moves by the odometry through the sampled motion model
   (``motion_model.OdometryMotionModel``, alpha1..alpha4);
2. ``update``: every particle's weight is multiplied by the likelihood of each sensor's reading
   (``measurements``: sensor name -> model of ``measurement.py``, fused by multiplication) and by the map
   prior (a particle whose body overlaps a wall or leaves the arena is unlikely: ``wall_weight``);
3. resampling, low-variance, when the effective sample size falls below ``resample_threshold * M``
   (1.0: every update, as Algorithm 8).

Beyond the thesis (and beyond ROS AMCL's fixed sample size):

- global localization: ``reset(pose=None)`` spreads the particles uniformly over the free space (every
  position where the robot's body fits, any heading);
- recovery from kidnapping (augmented MCL, Probabilistic Robotics Table 8.3): short- and long-term
  averages of the measurement likelihood, ``w_fast`` and ``w_slow`` (rates ``alpha_fast``, ``alpha_slow``;
  0 turns it off), and each resampled particle replaced by a uniform one with probability
  ``max(0, 1 - w_fast / w_slow)``;
- KLD-adaptive sample size (Fox 2003, ``resampling.kld_count``) with ``kld_epsilon`` > 0: at most
  ``particles``, at least ``min_particles``;
- tempering (``min_ess`` > 0), for global localization: the likelihood of an update raised to the
  largest power <= 1 that keeps the effective sample size at least ``min_ess * M``. A laser scan's
  beams are scored as independent, so one scan against a belief spread over a building puts every
  weight on a few particles, usually at a wrong place that fits some beams (no particle lies close
  enough to the true pose to fit all of them); tempered, the belief narrows over several scans while
  the robot moves (the annealing of sequential Monte Carlo);
- when every weight is zero (no particle explains the readings) the belief starts over uniformly
  (``recoveries`` counts it): never NaN.

Every random number comes from the generator of the last ``reset`` (the constructor's ``rng`` until
then). ``compiled`` runs each stage through the numba kernels of ``kernels.py``; the numpy path gives
the same numbers and runs any measurement model. With the built-in measurement models (each has a
slot of ``kernels.log_likelihood``) an update scores the particles in one compiled pass, every model and
the map prior together; a model without a slot (a third-party one) makes the compiled path score model
by model, each compiled where it can be.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.build import component_field
from framework.errors import ComponentError, ConfigError, UserError
from framework.interfaces import Localizer
from framework.schema import bounded, require_memory
from plugins.localizers import kernels
from plugins.localizers.distance_field import DistanceField, shared
from plugins.localizers.measurement import MeasurementModel
from plugins.localizers.motion_model import OdometryMotionModel, wrap
from plugins.localizers.resampling import effective_size, kld_count, low_variance

# Memory a particle takes at its largest: its pose, weight and log-likelihood, the resampling copies and
# a scan's per-beam likelihoods (30 beams) in float64, with numpy's temporaries: about 100 floats.
BYTES_PER_PARTICLE = 800


@dataclass
class MCLConfig:
    particles: int = bounded(2000, ge=1)  # thesis 2.5: "MCL algorithm worked with 2000 particles"
    # Motion noise (Probabilistic Robotics 5.4), sized for the E-puck's odometry errors of thesis Fig. 2.2
    # (conf/robot/epuck_measured_odometry.yaml: 1 % axle, 0.1 % wheel mismatch) at ~2 mm per 32-ms step:
    # a random walk of n small steps grows as sqrt(n), so it must be sqrt(n) ~ 30 times the per-step
    # drift, e.g. sqrt(alpha1) ~ 0.01 * 30 (the axle error on rotation).
    alpha1: float = 0.1  # rotation noise from rotation
    alpha2: float = 0.3  # rotation noise from translation (rad^2 / m^2)
    alpha3: float = 0.02  # translation noise from translation
    alpha4: float = 0.0001  # translation noise from rotation (m^2 / rad^2)
    measurements: dict[str, Any] = component_field(
        "measurement",
        default_factory=lambda: {"camera": {"plugin": "landmark_bearings"}, "ir": {"plugin": "ir_bumpers"}},
    )
    field_resolution: float = bounded(0.005, gt=0)  # m: cell of the distance field the models look up
    wall_weight: float = bounded(
        0.01, gt=0, le=1
    )  # likelihood factor of a particle whose body overlaps a wall (1: off)
    init_sigma: list[float] = bounded(factory=lambda: [0.005, 0.005, 0.02], ge=0)  # m, m, rad around a known pose
    resample_threshold: float = bounded(0.5, ge=0, le=1)  # resample when the effective sample size < this * M
    alpha_slow: float = 0.0  # augmented MCL: long-term likelihood average rate (0: off; Thrun: 0.001)
    alpha_fast: float = 0.0  # short-term rate (Thrun: 0.1)
    kld_epsilon: float = bounded(0.0, ge=0)  # KLD-sampling bound (0: fixed sample size; Fox: 0.05)
    kld_delta: float = bounded(0.01, gt=0, lt=1)  # ... with probability 1 - kld_delta
    kld_bins: list[float] = bounded(factory=lambda: [0.02, 0.02, 0.1], gt=0)  # m, m, rad
    min_particles: int = bounded(100, ge=1)  # KLD-sampling's lower bound
    min_ess: float = bounded(0.0, ge=0, lt=1)  # tempering: an update keeps the effective sample size >= this * M
    # (0: off)
    compiled: bool = True  # numba kernels (false: the numpy path, same numbers)

    def __post_init__(self):
        if self.min_particles > self.particles:
            raise ConfigError(f"min_particles: at most particles ({self.particles}), got {self.min_particles}")
        if not (
            0 <= self.alpha_slow < 1
            and 0 <= self.alpha_fast < 1
            and (self.alpha_slow == 0) == (self.alpha_fast == 0)
            and self.alpha_slow <= self.alpha_fast
        ):
            raise ConfigError(
                f"alpha_slow: augmented MCL needs 0 < alpha_slow <= alpha_fast < 1 (both 0: off), got "
                f"{self.alpha_slow} and {self.alpha_fast}"
            )
        for name in ("init_sigma", "kld_bins"):
            if len(getattr(self, name)) != 3:
                raise ConfigError(f"{name}: three values (m, m, rad), got {getattr(self, name)}")
        require_memory("particles", self.particles, self.particles * BYTES_PER_PARTICLE, "the particle arrays")


class MonteCarloLocalizer(Localizer):
    """A particle filter over one robot's pose in ``world``'s arena, with ``robot``'s sensors."""

    def __init__(
        self,
        *,
        particles,
        alpha1,
        alpha2,
        alpha3,
        alpha4,
        measurements: Mapping[str, MeasurementModel],
        field_resolution,
        wall_weight,
        init_sigma,
        resample_threshold,
        alpha_slow,
        alpha_fast,
        kld_epsilon,
        kld_delta,
        kld_bins,
        min_particles,
        min_ess,
        compiled,
        world,
        robot,
        rng: np.random.Generator,
    ):
        where = "localizer 'mcl'"
        self.min_ess = float(min_ess)
        self.max_particles, self.min_particles = int(particles), int(min_particles)
        self.motion = OdometryMotionModel(alpha1, alpha2, alpha3, alpha4, where)
        self.field = shared(
            world, ("distance", float(field_resolution)), lambda: DistanceField(world, field_resolution)
        )
        self.radius = float(world.robot_radius)
        self.log_wall = math.log(wall_weight)
        self.init_sigma = np.asarray(init_sigma, dtype=np.float64)
        self.resample_threshold = float(resample_threshold)
        self.alpha_slow, self.alpha_fast = float(alpha_slow), float(alpha_fast)
        self.kld_epsilon, self.kld_delta = float(kld_epsilon), float(kld_delta)
        self.kld_bins = np.asarray(kld_bins, dtype=np.float64)
        self.compiled = bool(compiled)
        self.measurements = dict(measurements)
        for name, model in self.measurements.items():
            if name not in robot.sensors:
                raise ConfigError(
                    f"localizer.measurements.{name}: the robot has no sensor '{name}' (its sensors: "
                    f"{', '.join(robot.sensors)}); remove it with localizer.measurements.{name}=null"
                )
            model.bind(robot.sensors[name], world, self.field, f"localizer.measurements.{name}")
        slots = [model.kernel for model in self.measurements.values()]
        # one compiled pass for every model and the prior, when each model has a slot of its own
        self.fused = self.compiled and None not in slots and len(set(slots)) == len(slots)
        self.prior = (*self.field.kernel_args(), self.radius, self.log_wall)  # the wall prior's kernel slot
        self.noise = np.empty((self.max_particles, 3))  # the motion model's draws, reused
        self.recoveries = 0
        self.reset(rng)

    # ------------------------------------------------------------------------------------ the belief
    def uniform(self, n: int) -> np.ndarray:
        """``n`` particles uniform over the free space (the body clear of every wall), any heading."""
        x0, y0, x1, y1 = self.field.bounds
        out = np.empty((n, 3))
        todo = np.arange(n)
        for _ in range(1000):
            candidates = self.rng.uniform((x0, y0), (x1, y1), size=(len(todo), 2))
            free = self.field.at(candidates[:, 0], candidates[:, 1]) >= self.radius
            out[todo[free], :2] = candidates[free]
            todo = todo[~free]
            if len(todo) == 0:
                out[:, 2] = self.rng.uniform(-np.pi, np.pi, n)
                return out
        raise UserError(
            f"localizer 'mcl': found no place in the arena where the robot (radius {self.radius} m) fits "
            "clear of the walls, for the uniform belief"
        )

    def reset(self, rng: np.random.Generator, pose: np.ndarray | None = None) -> None:
        self.rng = rng
        n = self.max_particles
        if pose is None:
            self.particles = self.uniform(n)
        else:
            pose = np.asarray(pose, dtype=np.float64).reshape(3)
            self.particles = pose + self.init_sigma * rng.standard_normal((n, 3))
            self.particles[:, 2] = wrap(self.particles[:, 2])
        self.log_weights = np.full(n, -math.log(n))
        self.log_w_slow = self.log_w_fast = None

    @property
    def weights(self) -> np.ndarray:
        return np.exp(self.log_weights)

    def estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """The weighted mean (circular for theta) and covariance of the particles."""
        w, p = self.weights, self.particles
        theta = math.atan2(float(w @ np.sin(p[:, 2])), float(w @ np.cos(p[:, 2])))
        mean = np.array([w @ p[:, 0], w @ p[:, 1], theta])
        d = np.column_stack([p[:, 0] - mean[0], p[:, 1] - mean[1], wrap(p[:, 2] - theta)])
        cov = (d * w[:, None]).T @ d
        return mean, (cov + cov.T) / 2

    # ------------------------------------------------------------------------------------ the filter
    def predict(self, odometry: np.ndarray) -> None:
        motion = self.motion.decompose(odometry)
        noise = self.rng.standard_normal(out=self.noise[: len(self.particles)])
        if self.compiled:
            kernels.sample_motion(self.particles, motion.rot1, motion.trans, motion.rot2, *motion.sigmas, noise)
        else:
            self.motion.sample(self.particles, motion, noise)

    def log_likelihood(self, observation: Mapping[str, Any]) -> np.ndarray:
        """``log p(observation | particle)`` of every particle, the map prior included."""
        out = np.zeros(len(self.particles))
        readings = {
            name: np.asarray(observation[name]).reshape(-1)
            for name in self.measurements
            if observation.get(name) is not None
        }
        if self.fused:
            packed = {
                self.measurements[name].kernel: self.measurements[name].kernel_args(self.particles, reading)
                for name, reading in readings.items()
            }
            kernels.add_log_likelihood(self.particles, {**packed, "prior": self.prior}, out)
            return out
        for name, reading in readings.items():
            self.measurements[name].log_likelihood(self.particles, reading, out, self.compiled)
        if self.compiled:
            kernels.add_log_likelihood(self.particles, {"prior": self.prior}, out)
        else:
            out += np.where(self.field.at(self.particles[:, 0], self.particles[:, 1]) < self.radius, self.log_wall, 0.0)
        return out

    def update(self, observation: Mapping[str, Any]) -> None:
        """Weigh by the readings of ``observation`` (sensor name -> that robot's reading); a model whose
        sensor is absent from it is skipped. Resample when the weights have degenerated."""
        if not isinstance(observation, Mapping):
            raise ComponentError(
                f"localizer 'mcl': update takes a mapping sensor name -> reading, got {type(observation).__name__}"
            )
        log_likelihood = self.log_likelihood(observation)
        if self.min_ess > 0:
            log_likelihood = self.temper(log_likelihood) * log_likelihood
        weighed = self.weigh(log_likelihood)
        if weighed is None:  # no particle explains the readings: start over, uniformly
            self.recoveries += 1
            self.reset(self.rng)
            return
        self.log_weights, weights, log_total, ess = weighed
        if self.alpha_slow > 0:
            self._track_likelihood(log_total)
        if ess < self.resample_threshold * len(self.particles):
            self.resample(weights)

    def weigh(self, log_likelihood: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float] | None:
        """The normalised log weights after ``log_likelihood``, the weights, the log of their total before
        normalising (the weighted mean likelihood: the old weights sum to 1) and their effective sample
        size; None when every weight is 0."""
        if self.compiled:
            log_weights, weights = np.empty(len(log_likelihood)), np.empty(len(log_likelihood))
            log_total, square_sum = kernels.weigh(self.log_weights, log_likelihood, log_weights, weights)
            return (log_weights, weights, log_total, 1.0 / square_sum) if math.isfinite(log_total) else None
        log_weights = self.log_weights + log_likelihood
        top = np.max(log_weights)
        weights = np.exp(log_weights - top) if np.isfinite(top) else None
        total = float(weights.sum()) if weights is not None else 0.0
        if not total > 0 or not math.isfinite(total):
            return None
        log_total = top + math.log(total)
        weights /= total
        return log_weights - log_total, weights, log_total, effective_size(weights)

    def temper(self, log_likelihood: np.ndarray) -> float:
        """The largest exponent ``beta`` in (0, 1] (to 1 %, by bisection) for which weighing by
        ``likelihood^beta`` keeps the effective sample size at least ``min_ess * M``."""
        target = self.min_ess * len(self.particles)

        def ess(beta: float) -> float:
            log_w = self.log_weights + beta * log_likelihood
            w = np.exp(log_w - np.max(log_w))
            return float(w.sum() ** 2 / (w @ w))

        if ess(1.0) >= target:
            return 1.0
        low, high = 0.0, 1.0
        while high - low > 0.01:
            mid = (low + high) / 2
            low, high = (mid, high) if ess(mid) >= target else (low, mid)
        return max(low, 0.01)

    def _track_likelihood(self, log_mean: float) -> None:
        if self.log_w_slow is None:
            self.log_w_slow = self.log_w_fast = log_mean
            return

        def smoothed(log_w: float, rate: float) -> float:  # w + rate * (mean - w), in logs
            return float(np.logaddexp(math.log1p(-rate) + log_w, math.log(rate) + log_mean))

        self.log_w_slow, self.log_w_fast = (
            smoothed(self.log_w_slow, self.alpha_slow),
            smoothed(self.log_w_fast, self.alpha_fast),
        )

    @property
    def injection_probability(self) -> float:
        """Augmented MCL's chance that a resampled particle is replaced by a uniform one."""
        if self.log_w_slow is None:
            return 0.0
        return max(0.0, 1.0 - math.exp(self.log_w_fast - self.log_w_slow))

    def resample(self, weights: np.ndarray) -> None:
        """Draw a new, equally weighted particle set in proportion to the normalised ``weights``."""
        n = self.max_particles
        u = self.rng.random()
        if self.compiled:
            particles = kernels.resample(self.particles, weights, u, n)
        else:
            particles = self.particles[low_variance(weights, u, n)]
        if self.kld_epsilon > 0:
            particles = particles[self.rng.permutation(n)]
            particles = particles[
                : kld_count(particles, self.kld_bins, self.kld_epsilon, self.kld_delta, self.min_particles)
            ]
        inject = self.injection_probability
        if inject > 0:
            fresh = self.rng.random(len(particles)) < inject
            particles[fresh] = self.uniform(int(fresh.sum()))
        self.particles = np.ascontiguousarray(particles)
        self.log_weights = np.full(len(particles), -math.log(len(particles)))
