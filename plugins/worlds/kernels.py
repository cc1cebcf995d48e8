"""The batched engine's hot loops, compiled with numba.

Layout: every per-robot quantity is a flat float32 array of length ``N = R * B`` indexed
``i = r * B + b`` (robot ``r`` of episode ``b``), so the batch index is contiguous and ``step``'s
innermost loops run over consecutive robots. Static geometry is passed
as separate coordinate arrays (segments ``ax, ay, ex, ey`` = start and direction; circles ``cx, cy, cr``).

``step`` splits the batch into blocks of ``BLOCK`` episodes; each block does all of its segments while
its robots are hot in cache. ``cast_rays`` goes robot by robot instead, its rays the vectorised loop,
so that each robot tests only the walls within its rays' reach (measured on experiment 1's maze,
B = 2000, 24 IR rays: 515 -> 299 us per call; 1928 -> 459 us in the 110 x 100 cm test maze). ``step``
likewise skips the walls whose grown bounding box does not hold a robot (16.5 -> 13.2 us a step at
B = 200).

One thread: measured on the 2-core machine, the serial kernels reach 5-6M robot-steps/s at B = 1000
with ``bench/world.py``'s 8 rays, far above the target, and a ``parallel=True`` version costs ~3x at
B = 1 (thread launch per call), so there is no ``prange``.
``error_model="numpy"`` matters: Python's error model checks every division for zero, which stops
LLVM from vectorising the inner loops (3M instead of 18M robots x 8 rays per second, measured).

No ``fastmath`` flags that assume finite values (``nnan``/``ninf``): a ray parallel to a segment divides
by zero and the comparisons must reject the resulting inf/nan.
"""

from __future__ import annotations

import numpy as np
from numba import njit

BLOCK = 256
# Reassociation, reciprocal and fused multiply-add are safe here; nnan/ninf are not (see above).
FAST = {"nsz", "arcp", "contract", "afn", "reassoc"}
CULL_MARGIN = 1e-3  # m added to a ray's reach when choosing the walls to test (float32 rounding is far below)


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _circle_entry(fx, fy, dx, dy, r2, best):
    """``best`` lowered to where a ray (origin at ``(fx, fy)`` from a circle's centre, unit direction
    ``(dx, dy)``) enters the circle of squared radius ``r2``; 0 when the origin is inside."""
    bb = fx * dx + fy * dy
    cc = fx * fx + fy * fy - r2
    disc = bb * bb - cc
    t = -bb - np.sqrt(max(disc, np.float32(0.0)))
    t = np.float32(0.0) if cc < 0.0 else t
    hit = (disc >= 0.0) & (t >= 0.0) & (t < best)
    return t if hit else best


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _ray_block(px, py, dx, dy, best, n, sax, say, sex, sey, cx, cy, cr):
    """Nearest hit along n rays (origins p, unit directions d) against segments and circles; in place."""
    for s in range(sax.shape[0]):
        ax = sax[s]
        ay = say[s]
        ex = sex[s]
        ey = sey[s]
        for j in range(n):
            wx = ax - px[j]
            wy = ay - py[j]
            inv = np.float32(1.0) / (dx[j] * ey - dy[j] * ex)
            t = (wx * ey - wy * ex) * inv
            u = (wx * dy[j] - wy * dx[j]) * inv
            hit = (t >= 0.0) & (u >= 0.0) & (u <= 1.0) & (t < best[j])
            best[j] = t if hit else best[j]
    for c in range(cx.shape[0]):
        ccx = cx[c]
        ccy = cy[c]
        r2 = cr[c] * cr[c]
        for j in range(n):
            best[j] = _circle_entry(px[j] - ccx, py[j] - ccy, dx[j], dy[j], r2, best[j])


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _grid_ray(px, py, dx, dy, max_range, blocked, gx0, gy0, res):
    """Distance along one ray to the first blocked cell of an occupancy grid (Amanatides-Woo traversal);
    outside the grid counts as blocked. ``blocked[H, W]`` uint8 with row 0 at ``gy0``."""
    H, W = blocked.shape
    fx = (px - gx0) / res
    fy = (py - gy0) / res
    col = int(np.floor(fx))
    row = int(np.floor(fy))
    if row < 0 or row >= H or col < 0 or col >= W or blocked[row, col]:
        return np.float32(0.0)
    step_c = 1 if dx > 0 else -1
    step_r = 1 if dy > 0 else -1
    big = np.float32(3.0e38)
    adx = abs(dx)
    ady = abs(dy)
    t_dc = res / adx if adx > 0 else big
    t_dr = res / ady if ady > 0 else big
    t_c = ((col + 1 - fx) if dx > 0 else (fx - col)) * t_dc if adx > 0 else big
    t_r = ((row + 1 - fy) if dy > 0 else (fy - row)) * t_dr if ady > 0 else big
    t = np.float32(0.0)
    while t < max_range:
        if t_c < t_r:
            col += step_c
            t = t_c
            t_c += t_dc
        else:
            row += step_r
            t = t_r
            t_r += t_dr
        if row < 0 or row >= H or col < 0 or col >= W or blocked[row, col]:
            return min(t, max_range)
    return max_range


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _grown_boxes(sax, say, sex, sey, grow):
    """``[S, 4]`` float64: each segment's bounding box ``(x low, x high, y low, y high)`` grown by ``grow``
    on every side (a point outside it is farther than ``grow`` from the segment)."""
    boxes = np.empty((sax.shape[0], 4))
    for s in range(sax.shape[0]):
        boxes[s, 0] = min(sax[s], sax[s] + sex[s]) - grow
        boxes[s, 1] = max(sax[s], sax[s] + sex[s]) + grow
        boxes[s, 2] = min(say[s], say[s] + sey[s]) - grow
        boxes[s, 3] = max(say[s], say[s] + sey[s]) + grow
    return boxes


@njit(cache=True, fastmath=FAST, error_model="numpy")
def cast_rays(
    x,
    y,
    th,
    R,
    B,
    ray_cos,
    ray_sin,
    ray_ox,
    ray_oy,
    max_range,
    sax,
    say,
    sex,
    sey,
    cx,
    cy,
    cr,
    robot_radius,
    out,
    grid,
    gx0,
    gy0,
    res,
    use_grid,
    group,
):
    """Distances along K rays per robot, written to ``out[K // group, N]`` (float32, capped at max_range):
    with ``group`` > 1, the nearest hit of each run of ``group`` consecutive rays (a sensor's cone).

    ``x, y, th [N]`` robot poses; ``ray_cos, ray_sin [K]`` the rays' directions relative to the heading;
    ``ray_ox, ray_oy [K]`` their origins in the robot frame. Other robots of the same episode are
    circles of ``robot_radius``. With ``use_grid`` the rays also stop at the blocked cells of ``grid``
    (a map's walls, traversed cell by cell instead of testing tens of thousands of segments).

    One robot at a time, its K rays the vectorised loop: a robot is tested only against the walls whose
    bounding box, grown by the farthest a ray reaches from its centre, holds the centre (short-range IR
    sees one or two of a maze's walls). A wall left out could only be hit beyond ``max_range``, so the
    distances are those of testing every wall.
    """
    K = ray_cos.shape[0]
    S = sax.shape[0]
    reach = 0.0
    for k in range(K):
        reach = max(reach, np.sqrt(np.float64(ray_ox[k]) ** 2 + np.float64(ray_oy[k]) ** 2))
    reach += np.float64(max_range) + CULL_MARGIN
    boxes = _grown_boxes(sax, say, sex, sey, reach)
    near_ax = np.empty(S, np.float32)
    near_ay = np.empty(S, np.float32)
    near_ex = np.empty(S, np.float32)
    near_ey = np.empty(S, np.float32)
    px = np.empty(K, np.float32)
    py = np.empty(K, np.float32)
    dx = np.empty(K, np.float32)
    dy = np.empty(K, np.float32)
    best = np.empty(K, np.float32)
    r2 = robot_radius * robot_radius
    cones = K // group  # integer divisions hoisted out of the loops: one costs more than a cone's rays
    for r in range(R):
        for b in range(B):
            i = r * B + b
            xi = x[i]
            yi = y[i]
            c = np.cos(th[i])
            s = np.sin(th[i])
            m = 0
            for w in range(S):
                if boxes[w, 0] <= xi <= boxes[w, 1] and boxes[w, 2] <= yi <= boxes[w, 3]:
                    near_ax[m] = sax[w]
                    near_ay[m] = say[w]
                    near_ex[m] = sex[w]
                    near_ey[m] = sey[w]
                    m += 1
            for k in range(K):
                px[k] = xi + ray_ox[k] * c - ray_oy[k] * s
                py[k] = yi + ray_ox[k] * s + ray_oy[k] * c
                dx[k] = ray_cos[k] * c - ray_sin[k] * s
                dy[k] = ray_sin[k] * c + ray_cos[k] * s
                best[k] = max_range
            _ray_block(px, py, dx, dy, best, K, near_ax[:m], near_ay[:m], near_ex[:m], near_ey[:m], cx, cy, cr)
            if use_grid:
                for k in range(K):
                    best[k] = min(best[k], _grid_ray(px[k], py[k], dx[k], dy[k], best[k], grid, gx0, gy0, res))
            # the other robots of the same episode
            for q in range(R):
                if q == r:
                    continue
                xq = x[q * B + b]
                yq = y[q * B + b]
                for k in range(K):
                    best[k] = _circle_entry(px[k] - xq, py[k] - yq, dx[k], dy[k], r2, best[k])
            for cone in range(cones):
                k = cone * group
                nearest = best[k]
                for g in range(k + 1, k + group):
                    nearest = min(nearest, best[g])
                out[cone, i] = nearest


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _slide_off(px, py, qx, qy, d2, clearance):
    """The disc centre moved along ``(qx, qy)`` (from the nearest obstacle point, squared length
    ``d2``) until it is ``clearance`` away."""
    d = np.sqrt(d2) + np.float32(1e-9)
    push = (clearance - d) / d
    return px + qx * push, py + qy * push


@njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _push_out(px, py, radius, sax, say, sex, sey, sinv, boxes, cx, cy, cr, slide):
    """Overlap of one disc with the static geometry: returns (hit, corrected x, corrected y). ``boxes[s]``:
    segment s's bounding box grown by more than ``radius`` (a disc centred outside it cannot touch s)."""
    hit = False
    for s in range(sax.shape[0]):
        if not (boxes[s, 0] <= px <= boxes[s, 1] and boxes[s, 2] <= py <= boxes[s, 3]):
            continue
        wx = px - sax[s]
        wy = py - say[s]
        u = (wx * sex[s] + wy * sey[s]) * sinv[s]
        u = min(max(u, np.float32(0.0)), np.float32(1.0))
        qx = wx - u * sex[s]
        qy = wy - u * sey[s]
        d2 = qx * qx + qy * qy
        if d2 < radius * radius:
            hit = True
            if slide:
                px, py = _slide_off(px, py, qx, qy, d2, radius)
    for c in range(cx.shape[0]):
        qx = px - cx[c]
        qy = py - cy[c]
        d2 = qx * qx + qy * qy
        rr = radius + cr[c]
        if d2 < rr * rr:
            hit = True
            if slide:
                px, py = _slide_off(px, py, qx, qy, d2, rr)
    return hit, px, py


@njit(cache=True, fastmath=FAST, error_model="numpy")
def step(x, y, th, vl, vr, odo, R, B, dt, axle, radius, slide, sax, say, sex, sey, sinv, cx, cy, cr, crashed):
    """Advance every robot ``dt`` seconds; resolve collisions; in place.

    Kinematics are the thesis' dead-reckoning equations (section 2.3): ``ds = (sR + sL)/2``,
    ``dth = (sR - sL)/L``, the displacement along ``th + dth/2``. ``vl, vr [N]`` are wheel-surface speeds
    (m/s); ``odo [2, N]`` accumulates each wheel's travel (m, what an encoder counts, slipping or not).
    A robot overlapping a wall, a cylinder or another robot is ``crashed``; with ``slide`` it is pushed
    out of walls and cylinders along the contact normal, otherwise it keeps its previous position (its
    rotation still applies). Two robots that overlap are pushed apart by half the overlap each, in
    both modes.
    """
    boxes = _grown_boxes(sax, say, sex, sey, np.float64(radius) + CULL_MARGIN)
    n_blocks = (B + BLOCK - 1) // BLOCK
    for task in range(n_blocks):
        b0 = task * BLOCK
        n = min(BLOCK, B - b0)
        for r in range(R):
            i0 = r * B + b0
            for j in range(n):
                i = i0 + j
                sl = vl[i] * dt
                sr = vr[i] * dt
                odo[0, i] += sl
                odo[1, i] += sr
                ds = np.float32(0.5) * (sl + sr)
                dth = (sr - sl) / axle
                h = th[i] + np.float32(0.5) * dth
                nx = x[i] + ds * np.cos(h)
                ny = y[i] + ds * np.sin(h)
                hit, nx, ny = _push_out(nx, ny, radius, sax, say, sex, sey, sinv, boxes, cx, cy, cr, slide)
                crashed[i] = hit
                if slide or not hit:
                    x[i] = nx
                    y[i] = ny
                t = th[i] + dth
                # keep theta in (-pi, pi]
                if t > np.pi:
                    t -= np.float32(2.0 * np.pi)
                elif t <= -np.pi:
                    t += np.float32(2.0 * np.pi)
                th[i] = t
        # robot-robot contacts within each episode of the block
        two_r2 = np.float32(4.0) * radius * radius
        for r in range(R):
            for q in range(r + 1, R):
                for j in range(n):
                    i = r * B + b0 + j
                    k = q * B + b0 + j
                    qx = x[i] - x[k]
                    qy = y[i] - y[k]
                    d2 = qx * qx + qy * qy
                    if d2 < two_r2:
                        crashed[i] = True
                        crashed[k] = True
                        d = np.sqrt(d2) + np.float32(1e-9)
                        push = np.float32(0.5) * (np.float32(2.0) * radius - d) / d
                        x[i] += qx * push
                        y[i] += qy * push
                        x[k] -= qx * push
                        y[k] -= qy * push


@njit(cache=True, fastmath=FAST, error_model="numpy")
def clearance(px, py, sax, say, sex, sey, sinv, cx, cy, cr):
    """Distance (m) from each point ``px, py [M]`` to the nearest wall or cylinder surface (float64)."""
    M = px.shape[0]
    out = np.empty(M, np.float64)
    for m in range(M):
        best = np.inf
        for s in range(sax.shape[0]):
            wx = px[m] - sax[s]
            wy = py[m] - say[s]
            u = (wx * sex[s] + wy * sey[s]) * sinv[s]
            u = min(max(u, 0.0), 1.0)
            qx = wx - u * sex[s]
            qy = wy - u * sey[s]
            best = min(best, np.sqrt(qx * qx + qy * qy))
        for c in range(cx.shape[0]):
            qx = px[m] - cx[c]
            qy = py[m] - cy[c]
            best = min(best, np.sqrt(qx * qx + qy * qy) - cr[c])
        out[m] = best
    return out


@njit(cache=True, fastmath=FAST, error_model="numpy")
def blocked(ox, oy, tx, ty, sax, say, sex, sey, cx, cy, cr):
    """Whether the straight line from each origin ``o [M]`` to its target ``t [M]`` crosses a wall or
    cylinder (a line-of-sight test for light and landmarks)."""
    M = ox.shape[0]
    out = np.zeros(M, np.bool_)
    for m in range(M):
        dx = tx[m] - ox[m]
        dy = ty[m] - oy[m]
        for s in range(sax.shape[0]):
            wx = sax[s] - ox[m]
            wy = say[s] - oy[m]
            den = dx * sey[s] - dy * sex[s]
            if den == 0.0:
                continue
            t = (wx * sey[s] - wy * sex[s]) / den
            u = (wx * dy - wy * dx) / den
            if (t > 1e-6) & (t < 1.0 - 1e-6) & (u >= 0.0) & (u <= 1.0):
                out[m] = True
                break
        if out[m]:
            continue
        for c in range(cx.shape[0]):
            fx = ox[m] - cx[c]
            fy = oy[m] - cy[c]
            a = dx * dx + dy * dy
            bb = fx * dx + fy * dy
            cc = fx * fx + fy * fy - cr[c] * cr[c]
            disc = bb * bb - a * cc
            if disc < 0.0 or a == 0.0:
                continue
            t = (-bb - np.sqrt(disc)) / a
            if (t > 1e-6) & (t < 1.0 - 1e-6):
                out[m] = True
                break
    return out


@njit(cache=True, error_model="numpy", inline="always")
def in_zone(px, py, b, z, centres, is_rect, rects, radii2):
    """Whether the point ``px, py`` of episode ``b`` lies in zone ``z``, as ``ArenaWorld._inside`` tests
    it: a disc in float64, a rectangle in the positions' precision (``rects`` of their dtype)."""
    if is_rect[z]:
        return (px >= rects[z, 0]) & (px <= rects[z, 2]) & (py >= rects[z, 1]) & (py <= rects[z, 3])
    dx = np.float64(px) - centres[b, z, 0]
    dy = np.float64(py) - centres[b, z, 1]
    return dx * dx + dy * dy <= radii2[z]


@njit(cache=True, error_model="numpy")
def on_floor(x, y, th, R, B, ox, oy, centres, is_rect, rects, radii2, floor, out):
    """``out[b, r, k]``: whether the point at ``(ox[k], oy[k])`` in robot ``r``'s frame lies in a zone
    with ``floor[z]``, as ``ArenaWorld.on_floor`` computes it (the point in float64, ``in_zone``)."""
    K = ox.shape[0]
    for r in range(R):
        for b in range(B):
            i = r * B + b
            px0, py0 = np.float64(x[i]), np.float64(y[i])
            c, s = np.cos(np.float64(th[i])), np.sin(np.float64(th[i]))
            for k in range(K):
                px = px0 + ox[k] * c - oy[k] * s
                py = py0 + ox[k] * s + oy[k] * c
                hit = False
                for z in range(floor.shape[0]):
                    if floor[z] and in_zone(px, py, b, z, centres, is_rect, rects, radii2):
                        hit = True
                out[b, r, k] = hit


@njit(cache=True, error_model="numpy")
def light_geometry(
    x, y, th, R, B, ox, oy, lamps, carriers, light_height, max_range, sax, say, sex, sey, cx, cy, cr, points,
    headings, sources, visible,
):  # fmt: skip
    """``CompiledWorld.light_kernel``'s arrays, as ``sensor_points``, ``light_sources`` and
    ``line_of_sight`` give them: ``lamps[L, 3]`` the fixed lights, then a bulb at ``light_height`` on
    each robot of ``carriers``; ``visible`` tested (``blocked``) for the pairs within ``max_range`` in
    the plane only."""
    K = ox.shape[0]
    L = lamps.shape[0]
    Q = sources.shape[1]
    for b in range(B):
        for q in range(L):
            for a in range(3):
                sources[b, q, a] = lamps[q, a]
        for m in range(carriers.shape[0]):
            i = carriers[m] * B + b
            sources[b, L + m, 0] = np.float64(x[i])
            sources[b, L + m, 1] = np.float64(y[i])
            sources[b, L + m, 2] = light_height
    n = 0
    reach2 = max_range * max_range
    pair = np.empty(B * R * K * Q, np.int64)
    fx, fy, tx, ty = np.empty(pair.shape[0]), np.empty(pair.shape[0]), np.empty(pair.shape[0]), np.empty(pair.shape[0])
    for r in range(R):
        for b in range(B):
            i = r * B + b
            px0, py0 = np.float64(x[i]), np.float64(y[i])
            c, s = np.cos(np.float64(th[i])), np.sin(np.float64(th[i]))
            headings[b, r] = th[i]
            for k in range(K):
                px = px0 + ox[k] * c - oy[k] * s
                py = py0 + ox[k] * s + oy[k] * c
                points[b, r, k, 0] = px
                points[b, r, k, 1] = py
                for q in range(Q):
                    rx = sources[b, q, 0] - px
                    ry = sources[b, q, 1] - py
                    visible[b, r, k, q] = False
                    if rx * rx + ry * ry < reach2:
                        pair[n] = ((b * R + r) * K + k) * Q + q
                        fx[n], fy[n] = px, py
                        tx[n], ty[n] = sources[b, q, 0], sources[b, q, 1]
                        n += 1
    hidden = blocked(fx[:n], fy[:n], tx[:n], ty[:n], sax, say, sex, sey, cx, cy, cr)
    flat = visible.reshape(-1)
    for j in range(n):
        flat[pair[j]] = not hidden[j]
