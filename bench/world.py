"""World engine speed: robot-steps per second with 8 IR rays in the E-puck training maze (100 x 60 cm).

One robot-step = one time step of one robot (kinematics and collisions) plus casting its 8 IR rays,
i.e. what a learning run spends per robot and step. Measured for B = 1, 100, 1000, 10000 episodes of
one robot, batched and box2d side by side in this process, each for about ``SECONDS`` seconds:

- ``batched``: ``step_flat`` + ``cast_rays_flat``, the engine's own layout (one call each per step);
- ``batched (API)``: ``step`` + ``cast_rays`` through the ``World`` interface ([B, R, ...] arrays);
- ``box2d``: one Box2D world per episode, Box2D ray casts.

Also: a whole control loop at B = 1000 (sensor model, controller, step), memory of the batched engine at B = 10000 and the first-call time with an empty numba cache
(measured in a child process). Run alone with ``.venv/bin/python bench/world.py``; a few minutes at most.
``--quick`` measures B = 1, 1000 and 10000 for ~0.3 s each (box2d at B = 1 only) and skips the child processes:
about half a minute, for a check after touching the kernels (expect 5-6M robot-steps/s at B = 1000 on
the 2-core machine: the ray cast goes robot by robot since design note 21, which halves the time of the
built-in sensors' 24 rays and costs these 8 single rays about 14 %).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from omegaconf import OmegaConf  # noqa: E402

from framework.interfaces import RobotBody  # noqa: E402
from framework.world.arena import load_arena  # noqa: E402
from plugins.robots import hardware as hw  # noqa: E402
from plugins.worlds.batched import BatchedWorld  # noqa: E402
from plugins.worlds.box2d import Box2DWorld  # noqa: E402

SECONDS = 1.5
BATCHES = (1, 100, 1000, 10000)
ARENA = ROOT / "conf" / "world" / "epuck_training_maze.yaml"
ANGLES = np.deg2rad(np.array(hw.EPUCK_IR.directions_deg))
OFFSETS = hw.EPUCK_IR.offsets
BODY = RobotBody(
    radius=hw.EPUCK_RADIUS,
    axle=hw.EPUCK_AXLE,
    wheel_radius=hw.EPUCK_WHEEL_RADIUS,
    max_wheel_speed=hw.EPUCK_MAX_STEPS,
    metres_per_unit=hw.EPUCK_METRES_PER_STEP,
    motor_units="steps/s",
)


def arena():
    return load_arena(OmegaConf.to_container(OmegaConf.load(ARENA))["arena"], where=str(ARENA))


def make(cls, B):
    from plugins.worlds import WorldConfig

    params = dict(dt=WorldConfig.dt, light_height=WorldConfig.light_height, light_intensity=WorldConfig.light_intensity)
    if cls is Box2DWorld:
        params["scale"] = WorldConfig.scale
    world = cls(arena(), BODY, n_envs=B, n_robots=1, collision="slide", start="random", clearance=0.02, **params)
    world.reset(np.random.default_rng(0))
    return world


def timed(step, B, min_steps=3):
    """Robot-steps/s of ``step()`` repeated for about SECONDS."""
    step()  # warm-up (compiled kernels load here)
    n, started = 0, time.perf_counter()
    while n < min_steps or time.perf_counter() - started < SECONDS:
        step()
        n += 1
    return n * B / (time.perf_counter() - started)


def bench_batched(B):
    world = make(BatchedWorld, B)
    rng = np.random.default_rng(1)
    vl = rng.uniform(0.05, 0.12, B * 1).astype(np.float32)
    vr = rng.uniform(0.05, 0.12, B * 1).astype(np.float32)

    def flat():
        world.step_flat(vl, vr)
        world.cast_rays_flat(ANGLES, OFFSETS, 0.08)

    speeds = np.stack([vl, vr], axis=-1).reshape(B, 1, 2)

    def api():
        world.step(speeds)
        world.cast_rays(ANGLES, OFFSETS, 0.08)

    return timed(flat, B), timed(api, B)


def bench_box2d(B):
    started = time.perf_counter()
    world = make(Box2DWorld, B)
    build = time.perf_counter() - started
    speeds = np.random.default_rng(1).uniform(0.05, 0.12, (B, 1, 2))

    def step():
        world.step(speeds)
        world.cast_rays(ANGLES, OFFSETS, 0.08)

    return timed(step, B, min_steps=2), build


def batched_memory(B=10000):
    """Bytes the batched engine allocates for B episodes (state, buffers) and one step with 8 rays."""
    tracemalloc.start()
    world = make(BatchedWorld, B)
    world.step(np.full((B, 1, 2), 0.1))
    world.cast_rays(ANGLES, OFFSETS, 0.08)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del world
    return peak


def bench_full_loop(B=1000):
    """A whole control step as a learning run does it: the E-puck IR sensor (8 sensors x 3 rays, lookup
    table, noise), a Braitenberg controller, motor conversion and the engine step."""
    from framework.build import build

    world = make(BatchedWorld, B)
    robot = build("robot", {"plugin": "epuck", "sensors": {"ir": {"plugin": "ir_proximity"}}})
    ir = robot.sensors["ir"]
    controller = build("controller", {"plugin": "braitenberg"}, n_inputs=8, n_outputs=2)
    controller.load(np.repeat(controller.initial_params()[None], B, axis=0))
    robot.reset(np.random.default_rng(0))

    def step():
        commands = controller.act(ir.read(world)[:, 0]) * hw.EPUCK_MAX_STEPS
        world.step(robot.wheel_speeds(commands[:, None, :]))

    return timed(step, B)


COLD = """
import time, numpy as np, sys
sys.path.insert(0, {root!r})
t = time.perf_counter()
from bench.world import make, ANGLES, OFFSETS
from plugins.worlds.batched import BatchedWorld
w = make(BatchedWorld, 1)
w.step(np.full((1, 1, 2), 0.1)); w.cast_rays(ANGLES, OFFSETS, 0.08)
print(time.perf_counter() - t)
"""


def first_call_seconds(cache_dir: str | None) -> float:
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run(
        [sys.executable, "-c", COLD.format(root=str(ROOT))],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    return float(out.stdout.strip().splitlines()[-1]) if out.returncode == 0 else float("nan")


def main(argv=None) -> None:
    global SECONDS
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="B = 1, 1000, 10000 for ~0.3 s each; box2d at B = 1 only; no child processes (about half a minute)",
    )
    parser.add_argument("--seconds", type=float, default=None, help=f"seconds per cell (default {SECONDS})")
    args = parser.parse_args(argv)
    SECONDS = args.seconds or (0.3 if args.quick else SECONDS)
    batches = (1, 1000, 10000) if args.quick else BATCHES
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    print(
        f"World engines: E-puck training maze 100 x 60 cm ({len(arena().segments)} wall segments), "
        f"8 IR rays, one robot per episode, {os.cpu_count()} CPUs, one thread; ~{SECONDS} s per cell\n"
    )
    rows = []
    for B in batches:
        flat, api = bench_batched(B)
        rows.append([B, flat, api])
    rss_after_batched = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    mem = batched_memory()
    for row in rows:
        b2, build = bench_box2d(row[0]) if not args.quick or row[0] == 1 else (float("nan"), float("nan"))
        row += [b2, build]
    print(f"{'B':>6} | {'batched':>14} | {'batched (API)':>14} | {'box2d':>10} | {'ratio':>7} | box2d build s")
    print("-" * 80)
    for B, flat, api, b2, build in rows:
        print(f"{B:>6} | {flat:>14,.0f} | {api:>14,.0f} | {b2:>10,.0f} | {flat / b2:>7,.0f} | {build:.2f}")
    print("(robot-steps per second)\n")
    try:
        loop = f"{bench_full_loop():,.0f} robot-steps/s"
    except Exception as error:  # the sensor and controller plugins' API may change under this bench
        loop = f"not measured ({type(error).__name__}: {error})"
    print(f"full control loop at B=1000 (IR sensor 8 x 3 rays + noise, Braitenberg, step): {loop}")
    print(
        f"batched memory at B=10000: {mem / 2**20:.1f} MiB allocated by the engine "
        f"(process peak RSS after the batched runs {rss_after_batched:.0f} MiB)"
    )
    if not args.quick:
        with tempfile.TemporaryDirectory() as empty:
            cold = first_call_seconds(empty)
        warm = first_call_seconds(None)
        print(
            f"first call (import + build + first step and rays): {cold:.1f} s with an empty numba cache, "
            f"{warm:.1f} s with the cache"
        )
    at = {B: (flat, b2) for B, flat, _, b2, _ in rows}
    flat, b2 = at[1000]
    print(f"batched robot-steps/s at B=1000: {flat:,.0f}")
    if not args.quick:
        print(f"batched/box2d speed ratio at B=1000: {flat / b2:,.0f}")


if __name__ == "__main__":
    main()
