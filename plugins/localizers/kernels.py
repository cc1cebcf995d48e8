"""The compiled path of Monte-Carlo localization (numba).

``sample_motion`` moves the particles, ``log_likelihood`` scores them, ``weigh`` normalises their new
weights and ``resample`` draws the new set (``low_variance``). ``log_likelihood`` is one loop over the
particles for every built-in measurement model and the map prior at once: each particle's pose and the
``cos, sin`` of its heading are read and computed once, for all of them. It has a slot per model, each
the model's packed arguments (its ``kernel_args``) or None, which compiles that model out (numba
specialises on it): ``bearings`` (``measurement.LandmarkBearings``), ``bumpers``
(``measurement.IRBumpers``), ``laser`` (``measurement.LaserLikelihoodField``) and ``prior`` (the wall
prior of ``mcl.MonteCarloLocalizer``).

Each kernel computes what its numpy twin computes (``motion_model``, ``measurement``, ``mcl``,
``resampling``) in the same order of operations, so the two paths give the same numbers
(tests/motion/test_mcl.py checks them against each other), but for the order of some sums, which moves
the last bits: numpy sums an array pairwise where ``weigh`` and ``_laser`` sum in order, and the models'
terms are added in the slots' order rather than the localizer's. Random numbers are drawn with numpy's
Generator outside and passed in: the kernels draw nothing. No ``fastmath``: it would reorder the rest.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi
SLOTS = ("bearings", "bumpers", "laser", "prior")  # log_likelihood's, in its order


@njit(cache=True, inline="always")
def _wrap(angle):
    return (angle + math.pi) % TWO_PI - math.pi


@njit(cache=True, inline="always")
def field_at(values, x0, y0, inv_res, x, y, outside):
    """The field's value at ``(x, y)`` (nearest cell), ``outside`` beyond the grid."""
    fx, fy = (x - x0) * inv_res, (y - y0) * inv_res
    h, w = values.shape
    if not (fx >= 0.0 and fx < w and fy >= 0.0 and fy < h):  # also rejects NaN
        return outside
    return values[int(fy), int(fx)]  # truncation = floor for non-negative values, and faster


@njit(cache=True)
def sample_motion(particles, rot1, trans, rot2, s_rot1, s_trans, s_rot2, noise):
    """``OdometryMotionModel.sample`` in place."""
    for m in range(particles.shape[0]):
        r1 = rot1 + s_rot1 * noise[m, 0]
        t = trans + s_trans * noise[m, 1]
        r2 = rot2 + s_rot2 * noise[m, 2]
        heading = particles[m, 2] + r1
        particles[m, 0] += t * math.cos(heading)
        particles[m, 1] += t * math.sin(heading)
        particles[m, 2] = _wrap(heading + r2)


@njit(cache=True, inline="always")
def _bearings(x, y, c, s, model):
    """``LandmarkBearings.log_likelihood`` of one particle (``c, s``: cos, sin of its heading)."""
    (
        offset_x,
        offset_y,
        landmark_x,
        landmark_y,
        landmark_channel,
        seen,
        cos_z,
        sin_z,
        kappa,
        floor,
        miss,
        cos_half_fov,
        max_range,
        visible,
        vx0,
        vy0,
        v_inv_res,
    ) = model
    _, vh, vw = visible.shape
    cx = x + c * offset_x - s * offset_y
    cy = y + s * offset_x + c * offset_y
    product = 1.0
    for k in range(seen.shape[0]):
        # the bearing's direction in the world frame for this particle's heading
        ux, uy = c * cos_z[k] - s * sin_z[k], s * cos_z[k] + c * sin_z[k]
        best = 0.0
        for i in range(landmark_x.shape[0]):
            if landmark_channel[i] != k:
                continue
            dx, dy = landmark_x[i] - cx, landmark_y[i] - cy
            distance = math.sqrt(dx * dx + dy * dy)
            if seen[k]:
                best = max(best, math.exp(kappa * ((dx * ux + dy * uy) / distance - 1.0)))
            elif dx * c + dy * s >= cos_half_fov * distance and distance <= max_range:
                fx, fy = (cx - vx0) * v_inv_res, (cy - vy0) * v_inv_res
                if fx >= 0.0 and fx < vw and fy >= 0.0 and fy < vh and visible[i, int(fy), int(fx)]:
                    product *= miss
        if seen[k]:
            product *= floor + (1.0 - floor) * best
    return math.log(product)


@njit(cache=True, inline="always")
def _bumpers(x, y, th, c, s, model):
    """``IRBumpers.log_likelihood`` of one particle (``bits, n_dirs``: ``ContactTable.bits, directions``)."""
    sensor_x, sensor_y, sensor_angle, bumped, bits, n_dirs, x0, y0, inv_res, false_rate = model
    h, w = bits.shape
    per_radian = n_dirs / TWO_PI
    product = 1.0
    for k in range(sensor_x.shape[0]):
        fx = (x + c * sensor_x[k] - s * sensor_y[k] - x0) * inv_res
        fy = (y + s * sensor_x[k] + c * sensor_y[k] - y0) * inv_res
        expected = True  # off the map: a wall
        if fx >= 0.0 and fx < w and fy >= 0.0 and fy < h:
            # + 2 n_dirs keeps the direction index positive, so truncation is its floor
            d = int((th + sensor_angle[k]) * per_radian + 0.5 + 2 * n_dirs)
            while d >= n_dirs:  # d % n_dirs without a division (d < 3 n_dirs for wrapped angles): 7 % faster
                d -= n_dirs
            expected = (bits[int(fy), int(fx)] >> np.uint64(d)) & np.uint64(1) != 0
        product *= 1.0 - false_rate if expected == bumped[k] else false_rate
    return math.log(product)


@njit(cache=True, inline="always")
def _laser(x, y, c, s, model):
    """``LaserLikelihoodField.log_likelihood`` of one particle (``beam``: log p of an end point per cell)."""
    offset_x, offset_y, cos_a, sin_a, ranges, max_range, beam, x0, y0, inv_res, outside = model
    lx = x + c * offset_x - s * offset_y
    ly = y + s * offset_x + c * offset_y
    total = 0.0
    for k in range(ranges.shape[0]):
        r = ranges[k]
        if r >= max_range:
            continue
        total += field_at(
            beam,
            x0,
            y0,
            inv_res,
            lx + r * (cos_a[k] * c - sin_a[k] * s),
            ly + r * (sin_a[k] * c + cos_a[k] * s),
            outside,
        )
    return total


@njit(cache=True)
def log_likelihood(particles, bearings, bumpers, laser, prior, out):
    """Every given model's log-likelihood of each particle, summed in the slots' order, added to ``out[M]``;
    ``prior`` = ``(distance values, x0, y0, inv_res, radius, log_penalty)``: ``log_penalty`` where the
    body overlaps a wall."""
    for m in range(particles.shape[0]):
        x, y, th = particles[m, 0], particles[m, 1], particles[m, 2]
        c, s = math.cos(th), math.sin(th)
        total = 0.0
        if bearings is not None:
            total += _bearings(x, y, c, s, bearings)
        if bumpers is not None:
            total += _bumpers(x, y, th, c, s, bumpers)
        if laser is not None:
            total += _laser(x, y, c, s, laser)
        if prior is not None:
            values, x0, y0, inv_res, radius, log_penalty = prior
            if field_at(values, x0, y0, inv_res, x, y, 0.0) < radius:
                total += log_penalty
        out[m] += total


def add_log_likelihood(particles, packed, out) -> None:
    """``log_likelihood`` with the slots of ``packed`` (slot name -> packed arguments), the others None."""
    log_likelihood(particles, *[packed.get(slot) for slot in SLOTS], out)


@njit(cache=True)
def weigh(log_weights, log_likelihood, new_log_weights, weights):
    """``MonteCarloLocalizer.weigh``: ``new_log_weights`` = ``log_weights + log_likelihood``, normalised, and
    ``weights`` their exp; returns the log of the weights' total before normalising (NaN where that total
    is 0 or not finite: no particle explains the readings) and the sum of the squared weights."""
    n = log_weights.shape[0]
    top = -np.inf
    for m in range(n):
        value = log_weights[m] + log_likelihood[m]
        if math.isnan(value):
            return np.nan, 0.0
        new_log_weights[m] = value
        top = max(top, value)
    if not math.isfinite(top):
        return np.nan, 0.0
    total = 0.0
    for m in range(n):
        weights[m] = math.exp(new_log_weights[m] - top)
        total += weights[m]
    if not (total > 0.0 and math.isfinite(total)):
        return np.nan, 0.0
    log_total = top + math.log(total)
    square_sum = 0.0
    for m in range(n):
        new_log_weights[m] -= log_total
        weights[m] /= total
        square_sum += weights[m] * weights[m]
    return log_total, square_sum


@njit(cache=True)
def resample(particles, weights, u, n):
    """``particles[low_variance(weights, u, n)]``."""
    index = low_variance(weights, u, n)
    out = np.empty((n, particles.shape[1]))
    for j in range(n):
        for axis in range(particles.shape[1]):
            out[j, axis] = particles[index[j], axis]
    return out


@njit(cache=True)
def low_variance(weights, u, n):
    """``resampling.low_variance`` (normalised ``weights``, ``u`` in [0, 1), ``n`` draws)."""
    cumulative = np.cumsum(weights)
    last = weights.shape[0] - 1
    out = np.empty(n, np.int64)
    i = 0
    for j in range(n):
        position = (u + j) / n
        while i < last and cumulative[i] < position:
            i += 1
        out[j] = i
    return out
