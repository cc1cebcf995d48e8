"""``FusedLoop``: ``SensorimotorLoop.step`` compiled for the built-in parts, with the same numbers.

The learning hot loop (a GA generation: ``B`` episodes x ``steps`` steps through ``EpisodeTask.run``)
spends its time in many small numpy calls per step. ``FusedLoop.step`` replaces them, for the parts
it knows, by a few compiled calls (numba, one thread):

1. the sensors' noise, drawn by their generators (numpy) into buffers;
2. the world's own ray kernel for every sensor (``BatchedWorld.cast_rays_flat``);
3. ``_sense_rbf`` / ``_sense_dense``: every sensor's response table, noise and clip, the proximity
   term, the observation pipeline (``normalise``, ``Perception``, ``Pairing``, ``extra_inputs``) and
   the controller's first layer up to its transcendental function;
4. numpy's own ``exp`` (RBF) or ``tanh`` (MLP, Elman) on that layer; ``_next_layer`` and ``tanh``
   again for every further layer;
5. ``_drive``: the controller outputs, ``MotorQuantise`` stages, the robot's checks and wheel
   conversion, the ``moving`` mask (the motor noise, drawn once the checks passed, applied by ``_wheels``),
   written as the world's float32 wheel speeds;
6. the world's own step kernel (``BatchedWorld.step_flat``).

It is taken only when every part is a built-in of exactly the class it knows (not a subclass): the
world a ``BatchedWorld``; every sensor in ``loop.names`` an ``IRProximity`` (with a response table of
finite slopes); every preprocessing stage a ``Perception`` or ``Pairing`` (``mean`` over at most two
inputs); every postprocessing stage a ``MotorQuantise``; the controller an ``RBF``, ``MLP`` or
``Elman`` with two outputs; a robot that keeps ``Robot.observe`` and
``DifferentialRobot.wheel_speeds``. Anything else, and the first step of an episode (``check=True``:
the contract checks of every component), goes through the generic ``SensorimotorLoop.step``, so
third-party plugins keep working unchanged. The decision and the packed setup are made once per
(world, controller) and cached.

Equality with the generic path: bit for bit (``tests/learning/test_fused.py`` compares steps, runs
and whole GA runs with ``assert_array_equal``). The compiled code does the generic path's
floating-point operations in the same order and precision: float32 where numpy computes in float32
(the readings; ``closest / high`` of the proximity term), float64 elsewhere, no fastmath (no fused
multiply-add, no reassociation); ``np.interp``, ``searchsorted``, ``clip`` and ``where`` with numpy's
case analysis; numpy's reductions in numpy's order: ``sum`` as its pairwise summation, ``einsum``
contractions over a contiguous axis as its two-lane SIMD accumulation, the RBF output contraction as
its per-element multiply-add. Those orders are numpy's x86-64 builds (an SSE2 baseline for
``einsum``); they are checked once per process against numpy itself, and the fused path is not taken
where one differs. ``exp`` and ``tanh`` are numpy's own (its SIMD versions differ from libm's in the
last bit), on arrays of the generic path's shapes. The ray casts and the world step are the world's
kernels, called as the generic path calls them (nothing of them is copied here, so an edit of
``plugins/worlds/kernels.py`` reaches both paths). Random numbers are the same draws from the same
generators: each sensor with noise ``standard_normal((B, R, K))`` from its own, in ``loop.names``
order, then, once the commands passed their checks, the robot's ``uniform(-m, m, (B, R, 2))``.
Elman's copy layer is left in the controller as its ``act`` leaves it, so fused and generic steps
can be mixed.

Episode blocks (``FusedLoop.rewarded_steps``, which ``EpisodeTask.run`` calls after the first step):
for a task that is exactly an ``ObstacleAvoidance`` (experiment 1) with an RBF controller, all the
remaining steps of its episodes run as ``_rbf_steps``, many steps per compiled call: the step above
with the units' ``exp`` compiled too (numba's, taken only where it gives numpy's on this machine:
``_compiled_exp_is_numpys``), then ``ObstacleAvoidance.reward`` and ``run``'s sums. Each block's
sensor and motor draws are made up front from the same generators (``K`` steps' draws of ``n``
values each are one draw of ``K * n``), on a second thread while the block before runs (numpy's
generators and the block release the GIL; the draws and their order are the same). A block calls the world's kernels inside its own compiled
code; that they give the world's numbers there is checked once per plan
(``_Plan._block_moves_as_the_world``), and the per-step path runs where it does not. ``tanh`` is
numpy's SIMD one, which numba does not reproduce, so MLP and Elman controllers stay per step.

``plugins.tasks.kernels``' ``step_scores`` and ``zone_entries`` are the compiled versions of
``plugins.tasks.base.step_score`` and ``ZoneVisits.update`` (on a ``BatchedWorld``), which those use and
this loop inlines; same operations, same numbers.
"""

from __future__ import annotations

import concurrent.futures
import functools
import os

import numpy as np
from numba import njit

from framework.interfaces import Robot
from plugins.controllers.elman import Elman
from plugins.controllers.mlp import MLP, MLPConfig
from plugins.controllers.networks import WIDTH_EPS
from plugins.controllers.rbf import RBF, RBFConfig
from plugins.robots.robot import DifferentialRobot
from plugins.sensors.ir import IRProximity
from plugins.sensors.preprocess import MotorQuantise, Pairing, Perception
from plugins.tasks.kernels import ZoneTest, _step_score, _zone_entries
from plugins.tasks.loop import SensorimotorLoop, Step, checked
from plugins.tasks.zones import ZoneVisits
from plugins.worlds import kernels as world_kernels
from plugins.worlds.batched import BatchedWorld

PERCEPTION, PAIRING_MAX, PAIRING_MEAN = 0, 1, 2  # preprocessing stage kinds in ``stages``
KIND_RBF, KIND_DENSE = 0, 1  # controller first layers
MAX_PAIRWISE = 128  # numpy's pairwise summation block: RBF inputs up to this need no recursion
BLOCK_DRAWS = 1 << 17  # sensor noise values drawn at a time by ``rewarded_steps`` (1 MiB)


# ------------------------------------------------------------------------ numpy's operations, one value
@njit(cache=True, error_model="numpy", inline="always")
def _clip(v, lo, hi):
    """``np.clip`` of one value (NaN stays NaN)."""
    if np.isnan(v):
        return v
    v = v if v > lo else lo
    return v if v < hi else hi


@njit(cache=True, error_model="numpy", inline="always")
def _interval(x, xp, n):
    """For ``np.interp(x, xp[:n], ...)``: -1 below ``xp[0]``, ``n`` above ``xp[n - 1]``, else the ``j``
    with ``xp[j] <= x < xp[j + 1]`` (``n - 1`` at ``xp[n - 1]`` itself)."""
    if x > xp[n - 1]:
        return n
    if x < xp[0]:
        return -1
    if x == xp[n - 1]:
        return n - 1
    j = 0
    for i in range(1, n - 1):  # a count, not a bisection: no unpredictable branches
        j += xp[i] <= x
    return j


@njit(cache=True, error_model="numpy", inline="always")
def _interp(x, j, xp, fp, slopes, n, right):
    """``np.interp(x, xp[:n], fp[:n], right=right)`` in ``_interval`` j, with numpy's case analysis and
    its precomputed ``slopes[j] = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])``. numpy retries a NaN
    result from the other end of the interval; with finite slopes (``_Plan`` requires them) and finite
    ``x`` there is none."""
    if j < 0:
        return fp[0]
    if j == n:
        return right
    if j == n - 1 or xp[j] == x:
        return fp[j]
    return slopes[j] * (x - xp[j]) + fp[j]


@njit(cache=True, error_model="numpy", inline="always")
def _pairwise(a, n):
    """numpy's pairwise sum of ``a[:n]`` (``n <= MAX_PAIRWISE``), added to the reduction's 0."""
    if n < 8:
        res = -0.0
        for i in range(n):
            res += a[i]
        return 0.0 + res
    r0, r1, r2, r3, r4, r5, r6, r7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    i = 8
    while i < n - n % 8:
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[i]
        i += 1
    return 0.0 + res


@njit(cache=True, error_model="numpy", inline="always")
def _dot(params, row, at, h, n):
    """``einsum`` over a contiguous axis of ``params[row, at:at + n] . h[row, :n]``: numpy's two-lane
    SIMD accumulation (four vectors at a time, then zero-padded vectors), lanes summed, added to 0."""
    acc0 = 0.0
    acc1 = 0.0
    k = 0
    count = n
    while count >= 8:
        acc0 = params[row, at + k] * h[row, k] + (
            params[row, at + k + 2] * h[row, k + 2]
            + (params[row, at + k + 4] * h[row, k + 4] + (params[row, at + k + 6] * h[row, k + 6] + acc0))
        )
        acc1 = params[row, at + k + 1] * h[row, k + 1] + (
            params[row, at + k + 3] * h[row, k + 3]
            + (params[row, at + k + 5] * h[row, k + 5] + (params[row, at + k + 7] * h[row, k + 7] + acc1))
        )
        k += 8
        count -= 8
    while count > 0:
        acc0 = params[row, at + k] * h[row, k] + acc0
        acc1 = (params[row, at + k + 1] * h[row, k + 1] if count > 1 else 0.0 * 0.0) + acc1
        k += 2
        count -= 2
    return 0.0 + (acc0 + acc1)


# ------------------------------------------------------------------------------------ the kernels
@njit(cache=True, error_model="numpy")
def _observe(
    dist,
    noise,
    sensors,
    sensor_values,
    tables,
    B,
    R,
    raw,
    proximity_columns,
    proximity_high,
    proximity,
    inputs,
    input_scale,
    stages,
    upper,
    extra,
    work,
    obs,
):
    """Sensor models -> ``raw[B * R, C]`` float32 (as ``IRProximity.read``), the proximity term and the
    observations ``obs[B * R, n_inputs]`` (as ``SensorimotorLoop.observe``), rows ``b * R + r``.

    ``dist[C, R * B]``: the ray distances per channel in the world's order; ``noise[s]``: sensor s's
    draws in (b, r, k) order; ``sensors[s] = (first column, channels)``; ``sensor_values[s] =
    (max_range as float32, noise_scale, max_value, table rows)``; ``tables[s] = (distances, values,
    sigmas, value slopes, sigma slopes)``. A reading at ``max_range`` or beyond is 0 whatever its noise
    (``0 + (sigma * 0) * z``), so its table lookups are skipped. ``stages[j] = (kind, count, stride,
    members...)``: a perception's ``count`` upper bounds are ``upper[j]``; a pairing's ``count`` groups
    are runs of ``stride`` members (-1 pads)."""
    N = B * R
    for s in range(sensors.shape[0]):
        col0, K = sensors[s, 0], sensors[s, 1]
        max_range = np.float32(sensor_values[s, 0])
        noise_scale, max_value, n = sensor_values[s, 1], sensor_values[s, 2], int(sensor_values[s, 3])
        xp, values, sigmas = tables[s, 0], tables[s, 1], tables[s, 2]
        value_slopes, sigma_slopes = tables[s, 3], tables[s, 4]
        for k in range(K):
            for r in range(R):
                for b in range(B):
                    row = b * R + r
                    d = dist[col0 + k, r * B + b]
                    if d >= max_range:
                        raw[row, col0 + k] = 0.0
                        continue
                    x = np.float64(d)
                    j = _interval(x, xp, n)
                    v = _interp(x, j, xp, values, value_slopes, n, 0.0)
                    if noise_scale > 0.0:
                        sigma = _interp(x, j, xp, sigmas, sigma_slopes, n, sigmas[n - 1]) * noise_scale * v
                        v = v + sigma * noise[s, row * K + k]
                    raw[row, col0 + k] = np.float32(_clip(v, 0.0, max_value))
    lo, hi = proximity_columns[0], proximity_columns[1]
    if hi > lo:
        for row in range(N):
            closest = raw[row, lo]
            for c in range(lo + 1, hi):
                if not closest >= raw[row, c]:
                    closest = raw[row, c]
            proximity[row] = _clip(closest / proximity_high, np.float32(0.0), np.float32(1.0))
    width = inputs.shape[0]
    for row in range(N):
        for c in range(width):
            v = np.float64(raw[row, inputs[c]])
            work[0, row, c] = v * input_scale[c] if input_scale.shape[0] else v
    at = 0
    for j in range(stages.shape[0]):
        kind, count = stages[j, 0], stages[j, 1]
        source, target = work[at], work[1 - at]
        if kind == PERCEPTION:
            for row in range(N):
                for c in range(width):
                    level = 0
                    for u in range(count):
                        if upper[j, u] < source[row, c]:
                            level += 1
                    target[row, c] = level
        else:
            stride = stages[j, 2]
            for row in range(N):
                for g in range(count):
                    v = source[row, stages[j, 3 + g * stride]]
                    size = 1
                    for m in range(1, stride):
                        c = stages[j, 3 + g * stride + m]
                        if c < 0:
                            break
                        if kind == PAIRING_MAX:
                            if not v >= source[row, c]:
                                v = source[row, c]
                        else:
                            v = v + source[row, c]
                        size += 1
                    if kind == PAIRING_MEAN:
                        v = v / size
                    target[row, g] = np.float32(v)
            width = count
        at = 1 - at
    for row in range(N):
        for c in range(width):
            obs[row, c] = work[at, row, c]
        for e in range(extra.shape[1]):
            obs[row, width + e] = extra[row, e]


@njit(cache=True, error_model="numpy")
def _sense_rbf(
    dist,
    noise,
    sensors,
    sensor_values,
    tables,
    B,
    R,
    raw,
    proximity_columns,
    proximity_high,
    proximity,
    inputs,
    input_scale,
    stages,
    upper,
    extra,
    work,
    obs,
    params,
    units,
    input_divisor,
    exponent,
):
    """``_observe``, then the argument of the RBF units' ``exp``: ``exponent[B * R, units] =
    -||x - c||^2 / (|b| + eps)^2`` (as ``RBF.hidden``)."""
    _observe(
        dist,
        noise,
        sensors,
        sensor_values,
        tables,
        B,
        R,
        raw,
        proximity_columns,
        proximity_high,
        proximity,
        inputs,
        input_scale,
        stages,
        upper,
        extra,
        work,
        obs,
    )
    n = obs.shape[1]
    block = n + 3  # centre, width, two output weights
    x = np.empty(n)
    squares = np.empty(n)
    for row in range(B * R):
        for i in range(n):
            x[i] = obs[row, i] / input_divisor
        for j in range(units):
            if n < 8:  # numpy's pairwise sum of so few is a plain one from -0.0
                d2 = -0.0
                for i in range(n):
                    d = x[i] - params[row, j * block + i]
                    d2 += d * d
                d2 = 0.0 + d2
            else:
                for i in range(n):
                    d = x[i] - params[row, j * block + i]
                    squares[i] = d * d
                d2 = _pairwise(squares, n)
            width = abs(params[row, j * block + n]) + WIDTH_EPS
            exponent[row, j] = -d2 / (width * width)


@njit(cache=True, error_model="numpy")
def _sense_dense(
    dist,
    noise,
    sensors,
    sensor_values,
    tables,
    B,
    R,
    raw,
    proximity_columns,
    proximity_high,
    proximity,
    inputs,
    input_scale,
    stages,
    upper,
    extra,
    work,
    obs,
    params,
    layer,
    input_divisor,
    steepness,
    context,
    x,
    net,
):
    """``_observe``, then the first dense layer's ``tanh`` argument ``net[B * R, n_out]`` (as
    ``MLP.act`` or ``Elman.act``; ``layer = (weights, biases, n_out, n_in, context weights or -1,
    hidden)``, offsets into a params row)."""
    _observe(
        dist,
        noise,
        sensors,
        sensor_values,
        tables,
        B,
        R,
        raw,
        proximity_columns,
        proximity_high,
        proximity,
        inputs,
        input_scale,
        stages,
        upper,
        extra,
        work,
        obs,
    )
    for row in range(B * R):
        for i in range(obs.shape[1]):
            x[row, i] = obs[row, i] / input_divisor
    _dense(params, layer, steepness, x, context, net)


@njit(cache=True, error_model="numpy")
def _dense(params, layer, steepness, h, context, net):
    """One dense layer's ``tanh`` argument from its inputs ``h``: ``0.5 * (net * t)`` for a hidden
    layer (``sigmoid``), ``(0.5 * t) * net`` for the outputs (``to_command``); ``net = einsum + b``, plus
    ``einsum(W_ctx, context)`` before the bias for Elman's hidden layer."""
    weights, biases, n_out, n_in, recurrent, hidden = layer[0], layer[1], layer[2], layer[3], layer[4], layer[5]
    half_steepness = 0.5 * steepness
    for row in range(h.shape[0]):
        for o in range(n_out):
            v = _dot(params, row, weights + o * n_in, h, n_in)
            if recurrent >= 0:
                v = v + _dot(params, row, recurrent + o * n_out, context, n_out)
            v = v + params[row, biases + o]
            net[row, o] = 0.5 * (v * steepness) if hidden else half_steepness * v


@njit(cache=True, error_model="numpy")
def _next_layer(activation, params, layer, steepness, hidden, net):
    """A hidden layer's ``sigmoid`` from its ``tanh`` -> ``hidden``, then the next layer's ``net``."""
    for row in range(activation.shape[0]):
        for j in range(activation.shape[1]):
            hidden[row, j] = 0.5 * (1.0 + activation[row, j])
    _dense(params, layer, steepness, hidden, hidden[:0], net)


@njit(cache=True, error_model="numpy")
def _drive(
    kind,
    activation,
    params,
    units,
    B,
    R,
    limit,
    levels,
    n_levels,
    metres_per_unit,
    out,
    commands,
    sent,
    speeds,
    moving,
    finish,
    no_noise,
    vl,
    vr,
):
    """Controller outputs ``out[B * R, 2]`` (RBF: ``clip(einsum(phi, w) + bias)`` from ``activation =
    phi``; dense: the ``tanh`` itself), checked as ``SensorimotorLoop.drive`` and
    ``DifferentialRobot.wheel_speeds`` do (returns 1: non-finite outputs, 2: commands the robot
    refuses; nothing else is done then); else ``commands`` (motor units, after the motor stages),
    ``sent[B, R, 2]`` (fractions in [-1, 1]) and ``speeds`` (m/s, before motor noise). With
    ``finish`` (no motor noise) also the ``moving`` mask and the world's float32 wheel speeds ``vl, vr``
    (``no_noise``: an empty array)."""
    N = B * R
    finite = True
    biases = params.shape[1] - 2  # RBF: the output biases, after every unit's block
    block = biases // max(units, 1)
    for row in range(N):
        for s in range(2):
            if kind == KIND_RBF:
                v = _clip(_rbf_output(params, row, activation, units, block, s) + params[row, biases + s], -1.0, 1.0)
            else:
                v = activation[row, s]
            out[row, s] = v
            finite &= np.isfinite(v)
    if not finite:
        return 1
    bound = limit * (1 + 1e-9)
    for row in range(N):
        for s in range(2):
            c = out[row, s] * limit
            for j in range(levels.shape[0]):
                c = _quantise(c, levels[j], n_levels[j])
            commands[row, s] = c
            if not (np.isfinite(c) and abs(c) <= bound):
                return 2
    for b in range(B):
        for r in range(R):
            row = b * R + r
            for s in range(2):
                sent[b, r, s] = _clip(commands[row, s] / limit, -1.0, 1.0)
                speeds[row, s] = commands[row, s] * metres_per_unit
    if finish:
        _wheels(speeds, no_noise, moving, B, R, vl, vr)
    return 0


@njit(cache=True, error_model="numpy", inline="always")
def _rbf_output(params, row, phi, units, block, s):
    """``einsum("bh,bhm->bm", phi, weights)[row, s]``: numpy's per-element multiply-add over the units
    (``block``: a unit's parameters, its two output weights last)."""
    v = 0.0
    for j in range(units):
        v = params[row, j * block + block - 2 + s] * phi[row, j] + v
    return v


@njit(cache=True, error_model="numpy", inline="always")
def _quantise(v, levels, n):
    """``MotorQuantise`` of one value: the nearest of the sorted ``levels[:n]`` (the lower on a tie)."""
    if n == 1:
        return levels[0]
    i = 0
    for k in range(n):  # searchsorted(levels, v): how many are below v
        i += levels[k] < v
    i = min(max(i, 1), n - 1)
    lo, hi = levels[i - 1], levels[i]
    return lo if abs(v - lo) <= abs(hi - v) else hi


@njit(cache=True, error_model="numpy")
def _wheels(speeds, noise, moving, B, R, vl, vr):
    """``speeds * (1 + noise)`` (motor noise, when drawn), times ``moving[b]`` (when given), as the
    world's float32 wheel speeds in its order (robot ``r`` of episode ``b`` at ``r * B + b``)."""
    for b in range(B):
        for r in range(R):
            row = b * R + r
            left, right = speeds[row, 0], speeds[row, 1]
            if noise.shape[0]:
                left = left * (1.0 + noise[2 * row])
                right = right * (1.0 + noise[2 * row + 1])
            if moving.shape[0]:
                left = left * np.float64(moving[b])
                right = right * np.float64(moving[b])
            vl[r * B + b] = np.float32(left)
            vr[r * B + b] = np.float32(right)


# Not cached (so compiled once per process, some seconds): it calls the world's kernels, which numba
# links into its code and optimises again there, fast-math operations included. A cached copy loaded
# after plugins/worlds/kernels.py had been recompiled was seen to cast rays that differ from the world's
# own kernel in the last bit; compiled in the process it matched on every build tried, and
# ``_Plan._block_moves_as_the_world`` checks that once per plan.
@njit(error_model="numpy", nogil=True)
def _rbf_steps(n_steps, noise, motor_noise, world, geometry, rays, sensing, rbf, motors, reward):
    """``n_steps`` whole steps of an RBF controller's episodes with the obstacle-avoidance reward, in
    one call (``_Plan.rewarded_steps``): per step the world's ray kernel for every sensor, ``_sense_rbf``,
    the units' ``exp``, ``_drive`` (and ``_wheels`` with motor noise), the world's step kernel, then
    ``EpisodeTask.run``'s bookkeeping of ``ObstacleAvoidance.reward``. ``noise[t]``: step t's sensor
    draws (as ``_observe`` takes them); ``motor_noise[t]``: its motor draws (no rows: no motor noise).
    Returns ``n_steps``, or the step whose commands failed ``_drive``'s checks (not taken)."""
    x, y, th, odo, crashed, R, B, dt, axle, radius, slide = world
    ax, ay, ex, ey, sinv, ray_ax, ray_ay, ray_ex, ray_ey, cx, cy, cr, grid, gx0, gy0, res, use_grid = geometry
    ray_cos, ray_sin, ray_ox, ray_oy, ray_bounds, dist_bounds, groups, max_ranges, dist = rays
    (
        sensor_columns,
        sensor_values,
        tables,
        raw,
        proximity_columns,
        proximity_high,
        proximity,
        inputs,
        input_scale,
        stages,
        upper,
        extra,
        work,
        obs,
    ) = sensing
    params, units, input_divisor, exponent, phi = rbf
    limit, levels, n_levels, metres_per_unit, out, commands, sent, speeds, nothing, vl, vr = motors
    steps, speed_scale, score, first, centres, is_rect, rects, radii2, visited, entered, total, crash_steps = reward
    finish = motor_noise.shape[0] == 0
    for t in range(n_steps):
        for s in range(groups.shape[0]):
            a, b = ray_bounds[s], ray_bounds[s + 1]
            world_kernels.cast_rays(
                x,
                y,
                th,
                R,
                B,
                ray_cos[a:b],
                ray_sin[a:b],
                ray_ox[a:b],
                ray_oy[a:b],
                max_ranges[s],
                ray_ax,
                ray_ay,
                ray_ex,
                ray_ey,
                cx,
                cy,
                cr,
                radius,
                dist[dist_bounds[s] : dist_bounds[s + 1]],
                grid,
                gx0,
                gy0,
                res,
                use_grid,
                groups[s],
            )
        _sense_rbf(
            dist,
            noise[t],
            sensor_columns,
            sensor_values,
            tables,
            B,
            R,
            raw,
            proximity_columns,
            proximity_high,
            proximity,
            inputs,
            input_scale,
            stages,
            upper,
            extra,
            work,
            obs,
            params,
            units,
            input_divisor,
            exponent,
        )
        for row in range(B * R):
            for j in range(units):
                phi[row, j] = np.exp(exponent[row, j])
        if _drive(
            KIND_RBF,
            phi,
            params,
            units,
            B,
            R,
            limit,
            levels,
            n_levels,
            metres_per_unit,
            out,
            commands,
            sent,
            speeds,
            nothing,
            finish,
            nothing,
            vl,
            vr,
        ):
            return t
        if not finish:
            _wheels(speeds, motor_noise[t], nothing, B, R, vl, vr)
        world_kernels.step(
            x, y, th, vl, vr, odo, R, B, dt, axle, radius, slide, ax, ay, ex, ey, sinv, cx, cy, cr, crashed
        )
        _zone_entries(x, y, first, centres, is_rect, rects, radii2, visited, entered)
        for b in range(B):  # score = step_score(speeds) / steps; episode score += score; total += score + entered
            left = _clip(sent[b, 0, 0] * speed_scale, -1.0, 1.0)
            right = _clip(sent[b, 0, 1] * speed_scale, -1.0, 1.0)
            value = _step_score(left, right, proximity[b * R]) / steps
            score[b] += value
            total[b] += value + entered[b]
            hit = False
            for r in range(R):
                hit |= crashed[r * B + b]
            crash_steps[b] += hit
    return n_steps


@njit(cache=True, error_model="numpy")
def _probe_exp(values, out):
    """numba's ``exp`` of every value (for ``_compiled_exp_is_numpys``)."""
    for i in range(values.shape[0]):
        out[i] = np.exp(values[i])


@njit(cache=True, error_model="numpy")
def _probe_dot(params, h):
    """``_dot`` of every row's first ``h.shape[1]`` params with ``h`` (for ``_numpy_orders_match``)."""
    out = np.empty(h.shape[0])
    for row in range(h.shape[0]):
        out[row] = _dot(params, row, 0, h, h.shape[1])
    return out


@njit(cache=True, error_model="numpy")
def _probe_rbf(squares, params, phi, units):
    """``_pairwise`` of every row of ``squares`` and ``_rbf_output`` (for ``_numpy_orders_match``)."""
    out = np.empty((squares.shape[0], 3))
    for row in range(squares.shape[0]):
        out[row, 0] = _pairwise(squares[row], squares.shape[1])
        out[row, 1] = _rbf_output(params, row, phi, units, (params.shape[1] - 2) // units, 0)
        out[row, 2] = _rbf_output(params, row, phi, units, (params.shape[1] - 2) // units, 1)
    return out


# ------------------------------------------------------------------------------------ the Python side
_ORDERS_CHECKED: dict[tuple, bool] = {}


@functools.cache
def _drawing_thread() -> concurrent.futures.ThreadPoolExecutor:
    """The one thread that draws episode blocks' random numbers ahead (``_Plan.rewarded_steps``)."""
    return concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="fused-draws")


# a forked worker process (``framework.workers``) has no copy of the parent's thread: it starts its own
os.register_at_fork(after_in_child=_drawing_thread.cache_clear)


def _numpy_orders_match(dot_lengths: tuple[int, ...] = (), rbf: tuple[int, int] | None = None) -> bool:
    """Whether this numpy sums and contracts in the orders the kernels emulate (its x86-64 builds do),
    for dense ``einsum`` contractions of ``dot_lengths`` and an RBF of ``(units, n_inputs)``; checked
    once per process on random rows against numpy itself."""
    key = (dot_lengths, rbf)
    if key not in _ORDERS_CHECKED:
        rng = np.random.default_rng(0)
        rows, ok = 64, True
        for n in dot_lengths:
            mlp = MLP(MLPConfig(hidden=[]), n_inputs=n, n_outputs=2)
            mlp.load(rng.normal(size=(rows, mlp.n_params)))
            h = rng.normal(size=(rows, n))
            ok &= np.array_equal(_probe_dot(mlp.params, h), np.einsum("boi,bi->bo", mlp.weights[0], h)[:, 0])
        if rbf is not None:
            units, n_inputs = rbf
            net = RBF(RBFConfig(units=units), n_inputs=n_inputs, n_outputs=2)
            net.load(rng.normal(size=(rows, net.n_params)))
            phi = rng.uniform(0.0, 1.0, (rows, units))
            squares = rng.uniform(0.0, 3.0, (rows, units, n_inputs)) ** 2
            mine = _probe_rbf(np.ascontiguousarray(squares[:, 0]), net.params, phi, units)
            ok &= np.array_equal(mine[:, 0], squares.sum(-1)[:, 0])
            ok &= np.array_equal(mine[:, 1:], np.einsum("bh,bhm->bm", phi, net.weights))
        _ORDERS_CHECKED[key] = bool(ok)
    return _ORDERS_CHECKED[key]


@functools.cache
def _compiled_exp_is_numpys() -> bool:
    """Whether numba's ``exp`` gives numpy's on this machine, checked once per process on arguments like
    the RBF units' (<= 0, over every scale). numpy's x86-64 builds without AVX-512 call libm's ``exp`` on
    float64, as numba does; its AVX-512 version differs in the last bit."""
    rng = np.random.default_rng(0)
    values = np.concatenate(
        [
            [0.0, -0.0, -745.2],
            rng.uniform(-746.0, 0.0, 20000),
            *[-rng.exponential(scale, 20000) for scale in (1e-6, 1e-2, 1.0, 10.0, 100.0)],
        ]
    )
    mine = np.empty_like(values)
    _probe_exp(values, mine)
    return np.array_equal(mine, np.exp(values))


class FusedLoop(SensorimotorLoop):
    """``SensorimotorLoop`` whose ``step`` takes the compiled path where it knows every part (see the
    module docstring); same numbers, same random draws."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._plans: dict[tuple[int, int], tuple] = {}

    def step(self, world, controller, moving=None, extra=None, check=False) -> Step:
        """``SensorimotorLoop.step``: compiled where this (world, controller) allows, generic otherwise."""
        if not check:
            plan = self._plan(world, controller)
            step = plan.step(moving, extra) if plan is not None else None
            if step is not None:
                return step
        return super().step(world, controller, moving, extra, check)

    def rewarded_steps(
        self, task, world, controller, episode: dict, steps: int, total: np.ndarray, crash_steps: np.ndarray
    ) -> bool:
        """``steps`` more steps of ``task.run``'s episodes, their rewards added to ``total`` and their crash
        steps to ``crash_steps`` as ``run`` adds them, in compiled blocks of many steps; False (nothing
        done) unless the task is exactly an ``ObstacleAvoidance`` and its controller an RBF, with the
        other parts the per-step fused path needs (see ``_Plan.rewarded_steps``)."""
        plan = self._plan(world, controller)
        return plan is not None and plan.rewarded_steps(task, episode, steps, total, crash_steps)

    def _plan(self, world, controller) -> _Plan | None:
        """The cached plan for this (world, controller), None where the generic path must run."""
        key = (id(world), id(controller))
        entry = self._plans.get(key)
        if entry is None or entry[0] is not world or entry[1] is not controller:
            if len(self._plans) >= 8:  # callers cycling through worlds: do not grow without bound
                self._plans.clear()
            entry = (world, controller, _Plan(self, world, controller) if _supported(self, world, controller) else None)
            self._plans[key] = entry
        return entry[2]


def _supported(loop: SensorimotorLoop, world, controller) -> bool:
    """Whether every part of this step is a built-in the kernels reproduce (exact classes)."""
    robot = loop.robot
    if (
        type(world) is not BatchedWorld
        or not isinstance(robot, DifferentialRobot)
        or type(robot).wheel_speeds is not DifferentialRobot.wheel_speeds
        or type(robot).observe is not Robot.observe
    ):
        return False
    for name in loop.names:
        sensor = robot.sensors[name]
        if type(sensor) is not IRProximity:
            return False
        with np.errstate(over="ignore"):
            slopes = np.diff([sensor.values, sensor.sigmas], axis=1) / np.diff(sensor.distances)
        if not np.isfinite(slopes).all():
            return False  # a table so steep that numpy's interpolation retries NaNs (see ``_interp``)
    for stage in loop.preprocess:
        if type(stage) is Pairing:
            if stage.reduce == "mean" and max(len(g) for g in stage.groups) > 2:
                return False  # numpy's float32 mean of more values sums in an order not emulated here
        elif type(stage) is not Perception:
            return False
    if any(type(stage) is not MotorQuantise for stage in loop.postprocess):
        return False
    if type(controller) not in (RBF, MLP, Elman) or controller.n_outputs != 2 or controller.n_inputs != loop.n_inputs:
        return False
    if type(controller) is RBF:
        return controller.n_inputs <= MAX_PAIRWISE and _numpy_orders_match(rbf=(controller.units, controller.n_inputs))
    lengths = {n_in for _, _, _, n_in, _, _ in _dense_layers(controller)}
    if type(controller) is Elman:
        lengths.add(controller.hidden)
    return _numpy_orders_match(tuple(sorted(lengths)))


def _dense_layers(controller) -> list[tuple[int, int, int, int, int, int]]:
    """``(weights, biases, n_out, n_in, context weights or -1, hidden)`` offsets of an MLP's or
    Elman's layers in a params row, in order."""
    if type(controller) is MLP:
        last = len(controller.layout) - 1
        return [
            (w.start, b.start, n_out, n_in, -1, int(i < last))
            for i, (w, b, (n_out, n_in)) in enumerate(controller.layout)
        ]
    layout = controller.layout
    h, n, m = controller.hidden, controller.n_inputs, controller.n_outputs
    return [
        (layout["w_in"][0].start, layout["b_h"][0].start, h, n, layout["w_ctx"][0].start, 1),
        (layout["w_out"][0].start, layout["b_out"][0].start, m, h, -1, 0),
    ]


class _Plan:
    """The packed setup and the buffers of one (loop, world, controller), and its fused ``step``.

    Everything about the components is read here, once: they are taken as configured (a sensor's
    ``noise_scale`` changed afterwards would not be seen; build a new loop instead)."""

    def __init__(self, loop: SensorimotorLoop, world: BatchedWorld, controller):
        robot = loop.robot
        B, R = world.n_envs, world.n_robots
        N = B * R
        self.loop, self.world, self.controller, self.robot = loop, world, controller, robot
        self.B, self.R, self.N = B, R, N
        self.who = f"controller {type(controller).__name__}"
        self.params_shape = (N, controller.n_params)
        # sensors, in loop.names order: their rays, columns of the raw readings, tables and noise
        self.sensors = sensors = [robot.sensors[name] for name in loop.names]
        widths = [sensor.spec.channels for sensor in sensors]
        self.casts = [
            (s.ray_angles, s.ray_offsets, s.max_range, s.n_rays, loop.columns[name])
            for name, s in zip(loop.names, sensors)
        ]
        self.sensor_columns = np.array(
            [[loop.columns[name].start, k] for name, k in zip(loop.names, widths)], dtype=np.int64
        )
        self.sensor_values = np.array(
            [[np.float32(s.max_range), s.noise_scale, s.max_value, len(s.distances)] for s in sensors], dtype=np.float64
        )
        self.tables = np.zeros((len(sensors), 5, max(len(s.distances) for s in sensors)))
        for i, s in enumerate(sensors):
            n, dx = len(s.distances), np.diff(s.distances)
            self.tables[i, :3, :n] = (s.distances, s.values, s.sigmas)
            self.tables[i, 3, : n - 1] = np.diff(s.values) / dx  # np.interp's slopes, the same division
            self.tables[i, 4, : n - 1] = np.diff(s.sigmas) / dx
        self.noise = np.zeros((len(sensors), N * max(widths)))
        self.noisy = [(s, self.noise[i, : N * k]) for i, (s, k) in enumerate(zip(sensors, widths)) if s.noise_scale > 0]
        self.dist = np.zeros((sum(widths), N), np.float32) if len(sensors) > 1 else None
        self.raw = np.zeros((N, sum(widths)), np.float32)
        columns = loop.columns[loop.proximity] if loop.proximity else slice(0, 0)
        self.proximity_columns = np.array([columns.start, columns.stop], dtype=np.int64)
        self.proximity_high = np.float32(loop.proximity_high)
        # the observation pipeline
        self.inputs = np.concatenate([np.arange(loop.columns[n].start, loop.columns[n].stop) for n in loop.inputs])
        self.input_scale = np.asarray(loop.input_scale if loop.normalise else np.zeros(0), dtype=np.float64)
        self.stages, self.upper = _pack_stages(loop.preprocess)
        self.work = np.zeros((2, N, max(loop.sizes)))
        self.obs = np.zeros((N, loop.n_inputs))
        self.no_extra = np.zeros((N, 0))
        # the controller
        self.kind = KIND_RBF if type(controller) is RBF else KIND_DENSE
        self.units = controller.units if self.kind == KIND_RBF else 0
        if self.kind == KIND_RBF:
            self.exponent, self.phi = np.zeros((N, self.units)), np.zeros((N, self.units))
        else:
            self.layers = [np.array(layer, dtype=np.int64) for layer in _dense_layers(controller)]
            self.recurrent = type(controller) is Elman
            self.x = np.zeros((N, controller.n_inputs))
            self.nets = [np.zeros((N, int(layer[2]))) for layer in self.layers]
            self.activations = [np.zeros_like(net) for net in self.nets]
            self.hidden = [np.zeros_like(net) for net in self.nets[:-1]]
        # the motors
        self.limit = loop.limit
        levels = [stage.levels for stage in loop.postprocess]
        self.n_levels = np.array([len(each) for each in levels], dtype=np.int64)
        self.levels = np.zeros((len(levels), max([1, *self.n_levels])))
        for i, each in enumerate(levels):
            self.levels[i, : len(each)] = each
        self.metres_per_unit, self.motor_noise = robot.body.metres_per_unit, robot.motor_noise
        self.out, self.commands, self.speeds = np.zeros((N, 2)), np.zeros((N, 2)), np.zeros((N, 2))
        self.vl, self.vr = np.zeros(N, np.float32), np.zeros(N, np.float32)
        self.nothing = np.zeros(0)  # no moving mask, no motor noise
        # rewarded_steps: its setup (made on first use), the zones entered per step, no motor draws
        self._block, self.entered, self.no_motor_noise = None, np.zeros(B), np.zeros((0, 0))

    def step(self, moving, extra) -> Step | None:
        """One fused step, or None where this call needs the generic path (the controller loaded with
        another number of rows, extra inputs or a ``moving`` mask of another shape)."""
        world, controller, B, R, N = self.world, self.controller, self.B, self.R, self.N
        params = controller.params
        if params.shape != self.params_shape or not params.flags.c_contiguous:
            return None
        if self.loop.extra_inputs:
            if extra is None or np.size(extra) != N * self.loop.extra_inputs:
                return None
            extra = np.ascontiguousarray(np.asarray(extra, dtype=np.float64).reshape(N, -1))
        else:
            extra = self.no_extra
        if moving is None:
            moving = self.nothing
        elif np.shape(moving) != (B,):
            return None
        if self.kind == KIND_DENSE and self.recurrent and controller.context.shape != (N, controller.hidden):
            return None
        for sensor, draws in self.noisy:
            sensor._rng().standard_normal(out=draws)
        dist = self.dist
        for angles, offsets, max_range, group, columns in self.casts:
            rays = world.cast_rays_flat(angles, offsets, max_range, group=group)
            if dist is None:
                dist = rays
            else:
                dist[columns] = rays
        proximity = np.empty(N, np.float32)
        sensing = (
            dist,
            self.noise,
            self.sensor_columns,
            self.sensor_values,
            self.tables,
            B,
            R,
            self.raw,
            self.proximity_columns,
            self.proximity_high,
            proximity,
            self.inputs,
            self.input_scale,
            self.stages,
            self.upper,
            extra,
            self.work,
            self.obs,
        )
        activation = self._controller(params, sensing)
        sent = np.empty((B, R, 2))
        finish = self.motor_noise == 0
        status = _drive(
            self.kind,
            activation,
            params,
            self.units,
            B,
            R,
            self.limit,
            self.levels,
            self.n_levels,
            self.metres_per_unit,
            self.out,
            self.commands,
            sent,
            self.speeds,
            moving,
            finish,
            self.nothing,
            self.vl,
            self.vr,
        )
        robot = self.robot
        if status == 1:
            checked(self.out.copy(), (N, 2), self.who, "wheel commands")  # raises as SensorimotorLoop.drive
        if status == 2 or (not finish and robot._motor_rng is None):
            robot.wheel_speeds(self.commands.reshape(B, R, 2).copy(), source=self.who)  # raises likewise
        if not finish:
            noise = robot._motor_rng.uniform(-self.motor_noise, self.motor_noise, (B, R, 2))
            _wheels(self.speeds, noise.reshape(-1), moving, B, R, self.vl, self.vr)
        crashed = np.asarray(world.step_flat(self.vl, self.vr), dtype=bool)
        return Step(sent, proximity.reshape(B, R) if self.loop.proximity else None, crashed)

    def rewarded_steps(self, task, episode: dict, steps: int, total: np.ndarray, crash_steps: np.ndarray) -> bool:
        """``FusedLoop.rewarded_steps``: ``_rbf_steps`` on blocks of steps, each block's random numbers drawn
        up front from the same generators in the same order (``K`` consecutive draws of ``n`` values are
        one draw of ``K * n``). Where a block's commands fail their checks at some step, the generators
        are set back to that step and the generic step raises its error there."""
        world, controller, robot, N = self.world, self.controller, self.robot, self.N
        zones = episode.get("zones")
        # the reward compiled is ObstacleAvoidance's own: a class declares it itself (a subclass does not inherit it)
        if (
            self.kind != KIND_RBF
            or vars(type(task)).get("fused_reward") != "obstacle_avoidance"
            or type(zones) is not ZoneVisits
            or zones.robot != 0
            or zones._compiled[0] is not world
            or type(zones._compiled[1]) is not ZoneTest
            or controller.params.shape != self.params_shape
            or not controller.params.flags.c_contiguous
            or (self.motor_noise > 0 and robot._motor_rng is None)
            or not _compiled_exp_is_numpys()
        ):
            return False
        sensor_draws = [
            (i, sensor._rng(), N * sensor.spec.channels)
            for i, sensor in enumerate(self.sensors)
            if sensor.noise_scale > 0
        ]
        generators = [rng for _, rng, _ in sensor_draws] + ([robot._motor_rng] if self.motor_noise > 0 else [])
        if len({id(rng) for rng in generators}) != len(generators):
            return False  # a generator shared: the per-step order of its draws would interleave
        if self._block is None:
            setup = self._block_setup()
            self._block = setup if self._block_moves_as_the_world(setup) else False
        if not self._block:
            return False
        chunk, buffers, fixed, motors = self._block
        rbf = (controller.params, self.units, controller.input_scale, self.exponent, self.phi)
        reward = (
            task.steps,
            task.speed_scale,
            episode["score"],
            *zones._compiled[1].arguments(zones.visited),
            self.entered,
            total,
            crash_steps,
        )
        sizes = [min(chunk, steps - done) for done in range(0, steps, chunk)]

        def draw(block: int) -> tuple[list, np.ndarray]:
            """Block ``block``'s draws into its buffer; the generators' states before them, its motor draws."""
            k, noise = sizes[block], buffers[block % 2]
            started = [rng.bit_generator.state for rng in generators]
            for i, rng, n in sensor_draws:
                draws = noise[:k, i, :n]
                if draws.flags.c_contiguous:
                    rng.standard_normal(out=draws)
                else:
                    draws[...] = rng.standard_normal(draws.shape)
            motor = (
                robot._motor_rng.uniform(-self.motor_noise, self.motor_noise, (k, 2 * N))
                if self.motor_noise > 0
                else self.no_motor_noise
            )
            return started, motor

        # the next block's draws are made on a second thread while this block's compiled steps run
        # (numpy's generators and ``_rbf_steps`` release the GIL): the same draws in the same order
        drawn = _drawing_thread().submit(draw, 0)
        for block, k in enumerate(sizes):
            started, motor = drawn.result()
            if block + 1 < len(sizes):
                drawn = _drawing_thread().submit(draw, block + 1)
            ran = _rbf_steps(k, buffers[block % 2], motor, *fixed, rbf, motors, reward)
            if ran < k:
                if block + 1 < len(sizes):
                    drawn.result()
                for rng, state in zip(generators, started):
                    rng.bit_generator.state = state
                for _, rng, n in sensor_draws:
                    rng.standard_normal((ran, n))
                if self.motor_noise > 0:
                    robot._motor_rng.uniform(-self.motor_noise, self.motor_noise, (ran, 2 * N))
                SensorimotorLoop.step(self.loop, world, controller)  # raises the generic path's error
                raise RuntimeError("a fused step refused commands that the generic step took")
        return True

    def _block_moves_as_the_world(self, setup: tuple) -> bool:
        """Whether one step of ``_rbf_steps`` casts the rays and moves the robots as the world's kernels
        do when the world calls them, from the world's state now (on copies of it; no random draws).
        ``_rbf_steps`` links those kernels into its own code, where numba optimises their fast-math
        operations again: equal on every build tried, but a build that differed would change the numbers."""
        world, controller, B = self.world, self.controller, self.B
        _, (noise, _), (state, geometry, rays, sensing), motors = setup
        moved = tuple(a.copy() for a in state[:5])
        rbf = (controller.params, self.units, controller.input_scale, self.exponent, self.phi)
        zones = ZoneTest(world, 0).arguments(np.zeros((B, len(world.zone_names)), dtype=bool))
        reward = (1, 1.0, np.zeros(B), *zones, np.zeros(B), np.zeros(B), np.zeros(B, dtype=np.int64))
        ran = _rbf_steps(
            1,
            np.zeros_like(noise),
            self.no_motor_noise,
            (*moved, *state[5:]),
            geometry,
            rays,
            sensing,
            rbf,
            motors,
            reward,
        )
        dist, bounds = rays[-1], rays[5]
        for (angles, offsets, max_range, group, _), a, b in zip(self.casts, bounds[:-1], bounds[1:]):
            if not np.array_equal(world.cast_rays_flat(angles, offsets, max_range, group=group), dist[a:b]):
                return False
        x, y, th, odo, crashed, R, _, dt, axle, radius, slide = state
        stepped = tuple(a.copy() for a in (x, y, th, odo, crashed))
        ax, ay, ex, ey, sinv, *_, cx, cy, cr = geometry[:12]
        world_kernels.step(
            *stepped[:3],
            motors[-2],
            motors[-1],
            stepped[3],
            R,
            B,
            dt,
            axle,
            radius,
            slide,
            ax,
            ay,
            ex,
            ey,
            sinv,
            cx,
            cy,
            cr,
            stepped[4],
        )
        return ran == 0 or all(np.array_equal(a, b) for a, b in zip(moved, stepped))

    def _block_setup(self) -> tuple:
        """``(steps per block, the block's sensor noise buffer, _rbf_steps' arguments before the
        controller's, its motor arguments)``."""
        world, B, R, N = self.world, self.B, self.R, self.N
        setups = [world._ray_setup(angles, offsets, group) for angles, offsets, _, group, _ in self.casts]
        ray_bounds = np.cumsum([0, *[len(setup[0]) for setup in setups]])
        dist_bounds = np.array([0, *[columns.stop for *_, columns in self.casts]], dtype=np.int64)
        rays = (
            *[np.concatenate([setup[i] for setup in setups]) for i in range(4)],
            ray_bounds,
            dist_bounds,
            np.array([group for _, _, _, group, _ in self.casts], dtype=np.int64),
            np.array([max_range for _, _, max_range, _, _ in self.casts], dtype=np.float32),
            np.zeros((self.raw.shape[1], N), np.float32),
        )
        f, g = world._f32, world.geometry
        state = (
            world._x,
            world._y,
            world._th,
            world._odo,
            world._crashed,
            R,
            B,
            f["dt"],
            f["axle"],
            f["radius"],
            world.collision == "slide",
        )
        geometry = (
            g.ax,
            g.ay,
            g.ex,
            g.ey,
            g.sinv,
            *g.ray_walls,
            g.cx,
            g.cy,
            g.cr,
            g.grid,
            *g.grid_origin,
            g.grid_res,
            g.use_grid,
        )
        sensing = (
            self.sensor_columns,
            self.sensor_values,
            self.tables,
            self.raw,
            self.proximity_columns,
            self.proximity_high,
            np.empty(N, np.float32),
            self.inputs,
            self.input_scale,
            self.stages,
            self.upper,
            self.no_extra,
            self.work,
            self.obs,
        )
        motors = (
            self.limit,
            self.levels,
            self.n_levels,
            self.metres_per_unit,
            self.out,
            self.commands,
            np.empty((B, R, 2)),
            self.speeds,
            self.nothing,
            self.vl,
            self.vr,
        )
        chunk = max(1, BLOCK_DRAWS // (N * self.raw.shape[1]))
        buffers = tuple(np.zeros((chunk, *self.noise.shape)) for _ in range(2))  # one drawn while one is used
        return chunk, buffers, (state, geometry, rays, sensing), motors

    def _controller(self, params: np.ndarray, sensing: tuple) -> np.ndarray:
        """Observations and the controller up to its outputs' ``tanh`` (dense) or its units' ``exp``
        (RBF): the ``activation`` ``_drive`` takes. Elman's copy layer becomes its new hidden layer."""
        controller = self.controller
        if self.kind == KIND_RBF:
            _sense_rbf(*sensing, params, self.units, controller.input_scale, self.exponent)
            return np.exp(self.exponent, out=self.phi)
        steepness = controller.steepness
        context = np.ascontiguousarray(controller.context, dtype=np.float64) if self.recurrent else self.no_extra
        _sense_dense(*sensing, params, self.layers[0], controller.input_scale, steepness, context, self.x, self.nets[0])
        activation = np.tanh(self.nets[0], out=self.activations[0])
        for j in range(1, len(self.layers)):
            hidden = np.empty_like(self.hidden[j - 1]) if self.recurrent else self.hidden[j - 1]
            _next_layer(activation, params, self.layers[j], steepness, hidden, self.nets[j])
            if self.recurrent:
                controller.context = hidden  # as Elman.act leaves it: a new array
            activation = np.tanh(self.nets[j], out=self.activations[j])
        return activation


def _pack_stages(stages) -> tuple[np.ndarray, np.ndarray]:
    """``(stages[j] = (kind, count, stride, members...), upper[j])`` for ``_observe`` from the
    preprocessing stages (pairing groups padded with -1 to the largest group)."""
    stride = max([len(g) for stage in stages if type(stage) is Pairing for g in stage.groups] or [1])
    groups = max([len(stage.groups) for stage in stages if type(stage) is Pairing] or [0])
    packed = np.full((len(stages), 3 + groups * stride), -1, dtype=np.int64)
    upper = np.zeros((len(stages), max([len(stage.upper) for stage in stages if type(stage) is Perception] or [0])))
    for j, stage in enumerate(stages):
        if type(stage) is Perception:
            packed[j, :3] = (PERCEPTION, len(stage.upper), 0)
            upper[j, : len(stage.upper)] = stage.upper
        else:
            packed[j, :3] = (PAIRING_MAX if stage.reduce == "max" else PAIRING_MEAN, len(stage.groups), stride)
            for g, group in enumerate(stage.groups):
                packed[j, 3 + g * stride : 3 + g * stride + len(group)] = group
    return packed, upper
