"""The tasks' compiled kernels: thesis 1.4.1's step score, the zone bookkeeping, the speed-and-zones
reward of ``obstacle_avoidance`` and ``exploration``, the rewards of ``wall_cylinder`` and
``collective_homing``, and ``EpisodeTask.run``'s per-step sums. The per-step path (``EpisodeTask.run`` step by step, ``reward``) and the compiled blocks
(``plugins.tasks.blocks``) call the same kernels.

Positions are the world's flat ``x, y [R * B]`` (robot ``r`` of episode ``b`` at ``r * B + b``):
a ``CompiledWorld``'s own arrays, or ``flat_positions`` of any other world's poses.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from framework.interfaces import CompiledWorld
from plugins.worlds.kernels import clearance, in_zone


def flat_positions(world) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)``, ``[R * B]`` each, in the kernels' order."""
    if isinstance(world, CompiledWorld):
        return world.flat_state()[:2]
    poses = np.asarray(world.poses)
    return np.ascontiguousarray(poses[..., 0].T).reshape(-1), np.ascontiguousarray(poses[..., 1].T).reshape(-1)


@njit(cache=True, error_model="numpy", inline="always")
def step_score(left, right, proximity):
    """``plugins.tasks.base.step_score`` of one robot's speeds and proximity term."""
    v = (abs(left) + abs(right)) / 2.0
    dv = abs((left / 2 + 0.5) - (right / 2 + 0.5))
    return v * (1.0 - np.sqrt(dv)) * (1.0 - np.float64(proximity))


@njit(cache=True, error_model="numpy")
def step_scores(left, right, proximity, out):
    for i in range(left.shape[0]):
        out[i] = step_score(left[i], right[i], proximity[i])


@njit(cache=True, error_model="numpy")
def zone_entries(x, y, first, centres, is_rect, rects, radii2, visited, out):
    """``ZoneVisits.update``: robot ``first + b`` of the flat positions against each zone (``in_zone``),
    ``visited[B, Z]`` updated in place; ``out[b]``: the zones entered for the first time."""
    B, Z = visited.shape
    for b in range(B):
        px, py = x[first + b], y[first + b]
        entered = 0
        for z in range(Z):
            inside = in_zone(px, py, b, z, centres, is_rect, rects, radii2)
            if inside and not visited[b, z]:
                entered += 1
                visited[b, z] = True
        out[b] = entered


@njit(cache=True, error_model="numpy")
def speed_and_zones(
    sent, proximity, crashed, x, y, out, robot, scale, divisor, score, centres, is_rect, rects, radii2, visited
):
    """The reward of ``obstacle_avoidance`` and ``exploration``: robot ``robot``'s step score from its
    commands ``sent[B, R, 2]`` as fractions of ``full_speed`` (``sent * scale`` clipped to [-1, 1]) and
    ``proximity[B, R]``, over ``divisor``, added to ``score[B]``, plus the zones entered for the first
    time (``zone_entries``)."""
    B = out.shape[0]
    zone_entries(x, y, robot * B, centres, is_rect, rects, radii2, visited, out)
    for b in range(B):
        left = min(max(sent[b, robot, 0] * scale, -1.0), 1.0)
        right = min(max(sent[b, robot, 1] * scale, -1.0), 1.0)
        value = step_score(left, right, proximity[b, robot]) / divisor
        score[b] += value
        out[b] = value + out[b]


@njit(cache=True, error_model="numpy")
def account(reward, crashed, stop_on_crash, alive, total, crash_steps):
    """``EpisodeTask.run``'s sums of one step: ``total += reward`` and one crash step per episode with a
    robot crashed (``crashed[B, R]``); with ``stop_on_crash`` only while ``alive``, which the crash ends."""
    for b in range(total.shape[0]):
        hit = False
        for r in range(crashed.shape[1]):
            hit |= crashed[b, r]
        if stop_on_crash:
            if alive[b]:
                total[b] += reward[b]
                crash_steps[b] += hit
            alive[b] &= not hit
        else:
            total[b] += reward[b]
            crash_steps[b] += hit


@njit(cache=True, error_model="numpy")
def wall_cylinder_reward(
    sent, proximity, crashed, x, y, out, zone, centres, is_rect, rects, radii2, walls, circles, radius, wall_distance,
    cylinder_reward, wall_reward, near_cylinder, last_near,
):  # fmt: skip
    """The reward of ``wall_cylinder`` (thesis 1.6) for robot 0: ``cylinder_reward`` with its centre in
    zone ``zone`` (counted in ``near_cylinder[B]``, this step's in ``last_near[B]``), else ``wall_reward``
    with its body at most ``wall_distance`` from a wall or cylinder (``clearance`` on ``walls`` and
    ``circles``, the world geometry's float64 segments and circles), else 0."""
    B = out.shape[0]
    px = np.empty(B)
    py = np.empty(B)
    for b in range(B):
        px[b] = np.float64(x[b])
        py[b] = np.float64(y[b])
    sax, say, sex, sey, sinv = walls
    cx, cy, cr = circles
    gaps = clearance(px, py, sax, say, sex, sey, sinv, cx, cy, cr)
    for b in range(B):
        near = in_zone(x[b], y[b], b, zone, centres, is_rect, rects, radii2)
        last_near[b] = near
        if near:
            near_cylinder[b] += 1
            out[b] = cylinder_reward
        elif gaps[b] - radius <= wall_distance:
            out[b] = wall_reward
        else:
            out[b] = 0.0


@njit(cache=True, error_model="numpy")
def homing_reward(
    sent, proximity, crashed, x, y, out, leader, followers, scale, gap_offset, follow_distance, zone, centres,
    is_rect, rects, radii2, visited, distance, counted, alive,
):  # fmt: skip
    """The reward of ``collective_homing`` (thesis 1.5): ``L * M_1 * ...`` with ``L`` the leader's step
    score (``sent * scale`` clipped) plus 1 in zone ``zone``, ``M = 1 - min(max(gap - gap_offset, 0) /
    follow_distance, 1)`` per follower, the gaps between centres in the positions' float32 as numpy takes
    them. Updates the leader's zone visits (``visited``), the followers' mean gap summed into
    ``distance`` and the steps into ``counted`` while ``alive``, and ``alive`` (ended by a crash)."""
    B = out.shape[0]
    entered = np.empty(B)
    zone_entries(x, y, leader * B, centres, is_rect, rects, radii2, visited, entered)
    n_followers = np.float32(followers.shape[0])
    for b in range(B):
        i = leader * B + b
        left = min(max(sent[b, leader, 0] * scale, -1.0), 1.0)
        right = min(max(sent[b, leader, 1] * scale, -1.0), 1.0)
        home = 1.0 if in_zone(x[i], y[i], b, zone, centres, is_rect, rects, radii2) else 0.0
        lead = step_score(left, right, proximity[b, leader]) + home
        follow = np.float32(1.0)
        gaps = np.float32(0.0)
        for f in followers:
            dx = x[f * B + b] - x[i]
            dy = y[f * B + b] - y[i]
            gap = np.sqrt(dx * dx + dy * dy)
            gaps += gap
            near = max(gap - gap_offset, np.float32(0.0))
            follow *= np.float32(1.0) - min(near / follow_distance, np.float32(1.0))
        if followers.shape[0] and alive[b]:
            distance[b] += gaps / n_followers
        counted[b] += alive[b]
        hit = False
        for r in range(crashed.shape[1]):
            hit |= crashed[b, r]
        alive[b] &= not hit
        out[b] = lead * np.float64(follow)
