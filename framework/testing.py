"""Conformance checks, one per role, in the manner of Gymnasium's ``check_env``.

Every built-in plugin's tests call the check of its role, and plugin authors can do the same::

    from framework.testing import check_controller, check_sensor, probe_hardware, probe_world
    check_controller(lambda: MyController(n_inputs=8, n_outputs=2))
    check_sensor(MySensor(...), probe_world(), hardware=probe_hardware())

A check raises ``ConformanceError`` (an ``AssertionError``) whose message says which part of the
contract in ``framework/interfaces.py`` was broken. It never lets another exception out of the component:
one raised by the component is reported as ``ConformanceError("act raised ValueError: ...")`` with the
original chained (``__cause__``). Factories are used where a check needs fresh objects (determinism,
reset semantics).

``probe_world`` and ``probe_hardware`` build what a sensor is checked against (a small world and a
robot's hardware description) through the registry, so a check needs nothing but the component.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from framework.errors import ComponentError, UserError
from framework.interfaces import (
    Controller,
    EpisodicLearner,
    LearnResult,
    Localizer,
    Plan,
    Planner,
    Robot,
    RobotBody,
    Sensor,
    SensorSpec,
    Task,
    TaskPlanner,
    ValueFunction,
    World,
)

# What a component may raise where its contract says it must refuse something (a wrong parameter length).
REJECTIONS = (ValueError, ComponentError, UserError)
LARGE = 1e3  # the magnitude of the "large" inputs a controller is probed with


class ConformanceError(AssertionError):
    pass


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ConformanceError(message)


def _same(a: np.ndarray, b: np.ndarray, what: str) -> None:
    _require(np.array_equal(np.asarray(a), np.asarray(b)), f"{what}: not deterministic (two identical runs differ)")


def _call(what: str, fn: Callable[..., Any], *args: Any, during: str = "", **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)``; an exception it raises becomes ``ConformanceError("<what> raised ...")``."""
    try:
        return fn(*args, **kwargs)
    except ConformanceError:
        raise
    except Exception as error:
        context = f" on {during}" if during else ""
        raise ConformanceError(f"{what} raised {type(error).__name__}{context}: {error}") from error


def _attribute(obj: Any, name: str, who: str) -> Any:
    """``obj.<name>``; a missing attribute or a property that raises is a ``ConformanceError``."""
    try:
        return getattr(obj, name)
    except AttributeError as error:
        raise ConformanceError(f"{who} has no attribute '{name}'") from error
    except Exception as error:
        raise ConformanceError(f"{who}.{name} raised {type(error).__name__}: {error}") from error


def _numbers(value: Any, what: str) -> np.ndarray:
    """``value`` as a real-valued numpy array, or a ``ConformanceError`` naming ``what``."""
    try:
        array = np.asarray(value)
    except Exception as error:
        raise ConformanceError(f"{what} is not an array: {type(error).__name__}: {error}") from error
    _require(array.dtype.kind in "fiub", f"{what} must be a real-valued array, got dtype {array.dtype}")
    return array.astype(np.float64)


def _is_int(value: Any, low: int = 0) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= low


# ------------------------------------------------------------------------------------------ controller
def _input_bounds(input_range: Any, n_inputs: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``(low[n_inputs], high[n_inputs])`` of ``check_controller``'s ``input_range``."""
    if input_range is None:
        return None
    items = list(input_range)
    if items and all(isinstance(s, SensorSpec) for s in items):
        low = np.concatenate([np.full(int(s.channels), float(s.low)) for s in items])
        high = np.concatenate([np.full(int(s.channels), float(s.high)) for s in items])
        if len(low) != n_inputs:
            raise ValueError(
                f"check_controller: the input_range specs give {len(low)} channels, but the controller "
                f"has n_inputs={n_inputs}"
            )
        return low, high
    if len(items) != 2:
        raise ValueError(f"check_controller: input_range is (low, high) or a list of SensorSpec, got {input_range!r}")
    low, high = (np.broadcast_to(np.asarray(v, dtype=np.float64), (n_inputs,)).copy() for v in items)
    return low, high


def check_controller(
    make: Callable[[], Controller], batch: int = 3, steps: int = 4, seed: int = 0, input_range: Any = None
) -> None:
    """A controller's contract, on fresh controllers from ``make``.

    - ``n_inputs`` and ``n_params`` are non-negative ints, ``n_outputs`` a positive one;
      ``initial_params()`` is a finite ``float[n_params]``;
    - ``load`` takes ``[B, n_params]`` (for ``B`` = ``batch`` and 1) and refuses a wrong length with a
      ``ValueError``, ``ComponentError`` or ``UserError``;
    - ``act`` returns finite ``[B, n_outputs]`` commands, for ``steps`` calls each, on all-zero inputs,
      on inputs at +-1000 (and alternating between them), at the finite ends of ``input_range``, on
      random inputs and along a random episode, with random parameters in every row but the last, which
      holds the initial ones;
    - row b does not depend on the other rows (a permuted batch and a batch of one agree with it);
    - two identical runs give the same commands;
    - ``reset(mask)`` restores the masked rows' initial state and leaves the others alone; ``reset()``
      and ``load`` restore every row's.

    ``input_range`` is what the controller will be fed in an experiment: ``(low, high)`` (numbers or
    arrays ``[n_inputs]``), or the specs of the sensors its inputs come from, in order
    (``[s.spec for s in robot.sensors.values()]``). Its finite ends are probed as well.
    """
    rng = np.random.default_rng(seed)
    first = _call("the controller factory", make)
    name = type(first).__name__
    _require(isinstance(first, Controller), f"{name} is not a Controller")
    n_inputs = _attribute(first, "n_inputs", name)
    n_outputs = _attribute(first, "n_outputs", name)
    n_params = _attribute(first, "n_params", name)
    _require(_is_int(n_inputs), f"n_inputs must be a non-negative int, got {n_inputs!r}")
    _require(_is_int(n_outputs, 1), f"n_outputs must be a positive int, got {n_outputs!r}")
    _require(_is_int(n_params), f"n_params must be a non-negative int, got {n_params!r}")
    n_inputs, n_outputs, n_params = int(n_inputs), int(n_outputs), int(n_params)
    bounds = _input_bounds(input_range, n_inputs)

    initial = _numbers(_call("initial_params", first.initial_params), "initial_params()")
    _require(
        initial.shape == (n_params,),
        f"initial_params returned shape {initial.shape}, expected ({n_params},) (float[n_params])",
    )
    _require(np.all(np.isfinite(initial)), "initial_params returned NaN or inf")
    params = np.concatenate([rng.normal(0.0, 1.0, (batch - 1, n_params)), initial[None, :]])

    for wrong in sorted({n_params - 1, n_params + 1} - {-1}):
        controller = _call("the controller factory", make)
        try:
            controller.load(rng.normal(0.0, 1.0, (batch, wrong)))
        except REJECTIONS:
            continue
        except Exception as error:
            raise ConformanceError(
                f"load raised {type(error).__name__} for params [{batch}, {wrong}] (n_params is "
                f"{n_params}); a wrong length must raise ValueError, ComponentError or "
                f"UserError: {error}"
            ) from error
        raise ConformanceError(
            f"load accepted params [{batch}, {wrong}] (n_params is {n_params}); a wrong length "
            "must raise ValueError, ComponentError or UserError"
        )

    def act(controller: Controller, obs: np.ndarray, during: str) -> np.ndarray:
        out = _numbers(_call("act", controller.act, obs, during=during), f"act's commands on {during}")
        expected = (len(obs), n_outputs)
        _require(out.shape == expected, f"act returned shape {out.shape} on {during}, expected {expected}")
        _require(np.all(np.isfinite(out)), f"act returned NaN or inf on {during}")
        return out

    def loaded(rows: Any = slice(None)) -> Controller:
        controller = _call("the controller factory", make)
        _call("load", controller.load, params[rows], during=f"params [{len(params[rows])}, {n_params}]")
        return controller

    shape = (batch, n_inputs)
    alternating = np.where((np.arange(batch)[:, None] + np.arange(n_inputs)[None, :]) % 2 == 0, LARGE, -LARGE)
    probes = [
        ("all-zero inputs", np.zeros(shape)),
        (f"inputs at +{LARGE:g}", np.full(shape, LARGE)),
        (f"inputs at -{LARGE:g}", np.full(shape, -LARGE)),
        (f"inputs alternating +-{LARGE:g}", alternating),
    ]
    if bounds is not None:
        low = np.where(np.isfinite(bounds[0]), bounds[0], -LARGE)
        high = np.where(np.isfinite(bounds[1]), bounds[1], LARGE)
        ends = np.where(alternating > 0, high, low)
        probes += [
            ("inputs at input_range's low end", np.broadcast_to(low, shape).copy()),
            ("inputs at input_range's high end", np.broadcast_to(high, shape).copy()),
            ("inputs alternating between input_range's ends", ends),
            ("random inputs within input_range", rng.uniform(low, high, shape)),
        ]
    probes += [
        (f"random inputs in [-{LARGE:g}, {LARGE:g}]", rng.uniform(-LARGE, LARGE, shape)),
        ("random normal inputs", rng.normal(0.0, 1.0, shape)),
    ]
    for during, obs in probes:
        controller = loaded()
        for _ in range(steps):
            act(controller, obs, during)

    observations = rng.uniform(-1.0, 1.0, (steps, batch, n_inputs))

    def rollout(
        event_at: int | None = None, event: Callable[[Controller], None] | None = None, rows: Any = slice(None)
    ) -> list[np.ndarray]:
        controller = loaded(rows)
        outputs = []
        for t, obs in enumerate(observations):
            if t == event_at:
                event(controller)
            outputs.append(act(controller, obs[rows], "a random episode"))
        return outputs

    outputs = rollout()
    for a, b in zip(outputs, rollout()):
        _same(a, b, "act")

    # Row b must not depend on the other rows: a permuted batch, and a batch of one, agree with it.
    order = np.roll(np.arange(batch), 1)
    for a, b, c in zip(outputs, rollout(rows=order), rollout(rows=slice(0, 1))):
        _require(
            np.allclose(a[order], b) and np.allclose(a[:1], c),
            "row b of act depends on other rows (policies must be independent)",
        )

    if steps >= 2:
        # Resetting row 0 mid-episode makes it act like a fresh controller on the remaining inputs,
        # while the other rows go on as if nothing happened.
        mask = np.zeros(batch, dtype=bool)
        mask[0] = True
        t = steps // 2
        fresh = loaded()
        fresh_out = [act(fresh, obs, "a random episode") for obs in observations[t:]]
        reset_outputs = rollout(t, lambda c: _call("reset", c.reset, mask, during="a mask"))
        for k in range(steps - t):
            _require(
                np.allclose(reset_outputs[t + k][0], fresh_out[k][0]),
                "reset(mask) did not restore the masked row's initial state",
            )
            _require(
                np.allclose(reset_outputs[t + k][1:], outputs[t + k][1:]), "reset(mask) changed rows outside the mask"
            )
        cleared = rollout(t, lambda c: _call("reset", c.reset, None, during="mask None"))
        reloaded = rollout(t, lambda c: _call("load", c.load, params))
        for k in range(steps - t):
            _require(
                np.allclose(cleared[t + k], fresh_out[k]),
                "reset() (mask None) did not restore every row's initial state",
            )
            _require(
                np.allclose(reloaded[t + k], fresh_out[k]),
                "load did not reset every row's state (acting after a second load differs from a fresh controller)",
            )


# --------------------------------------------------------------------------------- robot, sensor, world
def probe_hardware(robot: str = "epuck", registry: Any = None) -> Any:
    """The ``RobotHardware`` of the registered robot ``robot`` as configured by default (its body and
    mounts), built through the registry: ``build("robot", {"plugin": robot}).hardware``."""
    from framework.build import build

    return build("robot", {"plugin": robot}, registry=registry, where=f"probe_hardware({robot!r})").hardware


def probe_arena(radius: float = 0.035) -> dict[str, Any]:
    """The arena of ``probe_world`` as a mapping (``framework.world.arena``'s format, metres), laid out in
    units of the robot's ``radius`` so that any body fits: a walled ``24 r x 16 r`` rectangle with a box,
    a cylinder, a red, a green and a blue landmark on the walls, a light, a floor zone and a plain zone,
    and six start poses: in the floor zone, facing a wall, facing the light, beside the cylinder, facing
    the box and facing the green landmark (all within a few centimetres of something for an E-puck).
    """
    r = float(radius)
    width, height, size = 24 * r, 16 * r, 1.5 * r

    def m(*values: float) -> list[float]:
        return [round(float(v) * r, 9) for v in values]

    return {
        "name": "probe",
        "units": "m",
        "size": [width, height],
        "boxes": [m(16, 10, 4, 4)],
        "circles": [m(6, 11, 1.5)],
        "zones": [
            {"name": "floor", "center": m(4, 4), "radius": 2.5 * r, "floor": True},
            {"name": "corner", "rect": m(18, 1, 23, 6)},
        ],
        "landmarks": [
            {"position": [size / 2, 8 * r], "size": size, "colour": "red"},
            {"position": [12 * r, height - size / 2], "size": size, "colour": "green"},
            {"position": [width - size / 2, 4 * r], "size": size, "colour": "blue"},
        ],
        "lights": [{"position": m(12, 3.5), "intensity": 1.0, "height": 0.85 * r}],
        "start_poses": [
            [*m(4, 4), 45.0],
            [*m(22.4, 8), 0.0],
            [*m(12, 5.5), -90.0],
            [*m(6, 8), 90.0],
            [*m(14.4, 12), 0.0],
            [*m(9, 8.5), 90.0],
        ],
    }


def probe_world(
    n_envs: int = 6,
    n_robots: int = 1,
    arena: Any = None,
    body: RobotBody | None = None,
    *,
    engine: str = "batched",
    seed: int = 0,
    steps: int = 2,
    registry: Any = None,
    **options: Any,
) -> World:
    """A small world to check a sensor against, reset and stepped, built through the registry.

    ``build("world", {"plugin": engine, "engine": engine, "arena": arena}, body=body, n_envs=n_envs,
    n_robots=n_robots, **options)`` with ``arena`` defaulting to ``probe_arena(body.radius)`` (walls, a box, a cylinder,
    landmarks, a light, a floor zone; robot r of episode b starts at listed pose ``(b * R + r) mod 6``,
    so the default ``n_envs=6`` puts one robot at each) and ``body`` to the E-puck's
    (``probe_hardware().body``). ``options`` are further world parameters (``dt``, ``collision``,
    ``mounted_lights=[0]``, ...). The world is reset with ``seed`` and stepped ``steps`` times with the
    robots turning on the spot, so that odometers have counted something::

        hardware = probe_hardware("khepera")
        check_sensor(MySensor(...), probe_world(body=hardware.body), hardware=hardware)
    """
    from framework.build import build

    if body is None:
        body = probe_hardware(registry=registry).body
    if arena is None:
        if not 1 <= n_robots <= 6:
            raise ValueError(f"probe_world: the probe arena has 6 start poses, for 1 to 6 robots (got {n_robots})")
        arena = probe_arena(body.radius)
    node = {"plugin": engine, "engine": engine, "arena": arena}
    world = build(
        "world", node, registry=registry, where="probe_world", body=body, n_envs=n_envs, n_robots=n_robots, **options
    )
    world.reset(np.random.default_rng(seed))
    turn = np.zeros((world.n_envs, world.n_robots, 2))
    turn[..., 0], turn[..., 1] = -0.1, 0.1
    for _ in range(steps):
        world.step(turn * body.max_wheel_speed * body.metres_per_unit)
    return world


def check_robot(robot: Robot) -> None:
    """Body facts are positive; the hardware description holds the body and every sensor is mounted with
    a spec; wheel_speeds scales, keeps shape and rejects NaN, out-of-range and wrong-shaped commands with
    ``ValueError``; reset gives sensor ``name`` the generator ``child(rng, "sensors.<name>")``."""
    from framework.interfaces import RobotHardware
    from framework.seeding import child

    who = type(robot).__name__
    _require(isinstance(robot, Robot), f"{who} is not a Robot")
    body = _attribute(robot, "body", who)
    _require(isinstance(body, RobotBody), f"robot.body must be a RobotBody, got {body!r}")
    for name in ("radius", "axle", "wheel_radius", "max_wheel_speed", "metres_per_unit"):
        _require(getattr(body, name) > 0, f"body.{name} must be positive, got {getattr(body, name)}")
    hardware = getattr(robot, "hardware", None)
    _require(isinstance(hardware, RobotHardware), f"robot.hardware must be a RobotHardware, got {hardware!r}")
    _require(hardware.body == body, "robot.hardware.body is not the robot's body")
    sensors = _attribute(robot, "sensors", who)
    _require(
        isinstance(sensors, Mapping), f"robot.sensors must be a mapping name -> Sensor, got {type(sensors).__name__}"
    )
    for name, sensor in sensors.items():
        _require(isinstance(sensor, Sensor), f"robot.sensors[{name!r}] is not a Sensor")
        spec = _attribute(sensor, "spec", f"robot.sensors[{name!r}]")
        _require(isinstance(spec, SensorSpec), f"robot.sensors[{name!r}] has no SensorSpec after mounting")

    # reset: every sensor gets the generator named after it (record what each one is given).
    given: dict[str, Any] = {}
    originals = {}
    for name, sensor in sensors.items():
        originals[name] = sensor.__dict__.get("reset")

        def recording(rng, _name=name, _reset=sensor.reset):
            given[_name] = rng.bit_generator.state if isinstance(rng, np.random.Generator) else rng
            return _reset(rng)

        sensor.reset = recording
    rng = np.random.default_rng(0)
    try:
        _call("reset", robot.reset, rng)
    finally:
        for name, sensor in sensors.items():
            if originals[name] is None:
                del sensor.reset
            else:
                sensor.reset = originals[name]
    for name in sensors:
        _require(name in given, f"reset did not reset robot.sensors[{name!r}]")
        _require(
            given[name] == child(rng, f"sensors.{name}").bit_generator.state,
            f"reset gave robot.sensors[{name!r}] another generator than child(rng, 'sensors.{name}')",
        )

    zeros = np.zeros((2, 1, 2))
    _require(
        np.allclose(
            _numbers(_call("wheel_speeds", robot.wheel_speeds, zeros, during="zero commands"), "wheel_speeds"), 0.0
        ),
        "zero commands must give zero wheel speeds",
    )
    full = np.full((2, 1, 2), body.max_wheel_speed)
    speeds = _numbers(_call("wheel_speeds", robot.wheel_speeds, full, during="full commands"), "wheel_speeds")
    _require(speeds.shape == (2, 1, 2), f"wheel_speeds returned shape {speeds.shape}, expected (2, 1, 2)")
    if getattr(robot, "motor_noise", 0) == 0:
        _require(
            np.allclose(speeds, body.max_wheel_speed * body.metres_per_unit, rtol=1e-5),
            "full command must give max_wheel_speed * metres_per_unit",
        )
    for bad, what in (
        (np.full((1, 1, 2), np.nan), "NaN"),
        (np.full((1, 1, 2), 2 * body.max_wheel_speed), "out-of-range"),
        (np.zeros((1, 1, 3)), "wrong-shaped ([1, 1, 3])"),
    ):
        try:
            robot.wheel_speeds(bad)
        except ValueError:
            continue
        except Exception as error:
            raise ConformanceError(
                f"wheel_speeds raised {type(error).__name__} on a {what} command instead of ValueError: {error}"
            ) from error
        raise ConformanceError(f"wheel_speeds accepted a {what} command instead of raising ValueError")


def check_world(make: Callable[[], World], seed: int = 0, steps: int = 10) -> None:
    """Reset and step shapes, determinism under a seed, zero speed keeps poses and odometers, rays within
    range, the shapes of the queries sensors use (odometer, zones, floor, lights, line of sight), and
    wheel speeds move robots."""
    world = _call("the world factory", make)
    _require(isinstance(world, World), f"{type(world).__name__} is not a World")
    n_envs, n_robots = _attribute(world, "n_envs", "world"), _attribute(world, "n_robots", "world")
    _require(
        _is_int(n_envs, 1) and _is_int(n_robots, 1),
        f"n_envs and n_robots must be positive ints, got {n_envs!r}, {n_robots!r}",
    )
    dt = _attribute(world, "dt", "world")
    _require(isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0, f"dt must be a positive number, got {dt!r}")
    _call("reset", world.reset, np.random.default_rng(seed))
    poses = _numbers(_attribute(world, "poses", "world"), "poses")
    shape = (n_envs, n_robots, 3)
    _require(poses.shape == shape, f"poses has shape {poses.shape}, expected {shape}")
    _require(np.all(np.isfinite(poses)), "poses are NaN or infinite after reset")
    crashed = np.asarray(_call("step", world.step, np.zeros((n_envs, n_robots, 2)), during="zero wheel speeds"))
    _require(
        crashed.shape == shape[:2] and crashed.dtype == bool,
        f"step must return bool{list(shape[:2])}, got {crashed.dtype}{list(crashed.shape)}",
    )
    _require(
        np.allclose(_numbers(_attribute(world, "poses", "world"), "poses"), poses, atol=1e-6),
        "zero wheel speeds moved a robot",
    )
    odometer = _numbers(_attribute(world, "odometer", "world"), "odometer")
    _require(odometer.shape == (*shape[:2], 2), f"odometer has shape {odometer.shape}, expected {(*shape[:2], 2)}")
    _require(np.allclose(odometer, 0.0), "the odometer counted travel since reset at zero wheel speeds")
    rays = _numbers(_call("cast_rays", world.cast_rays, np.array([0.0, np.pi / 2]), np.zeros((2, 2)), 0.5), "cast_rays")
    _require(rays.shape == (*shape[:2], 2), f"cast_rays returned shape {rays.shape}, expected {(*shape[:2], 2)}")
    _require(np.all((rays >= 0) & (rays <= 0.5 + 1e-6)), "ray distances outside [0, max_range]")

    zones = np.asarray(_call("in_zones", world.in_zones))
    arena = getattr(world, "arena", None)
    n_zones = len(arena.zones) if hasattr(arena, "zones") else None
    _require(
        zones.dtype == bool
        and zones.ndim == 3
        and zones.shape[:2] == shape[:2]
        and (n_zones is None or zones.shape[2] == n_zones),
        f"in_zones must return bool[{n_envs}, {n_robots}, Z] (Z = the arena's zones), got {zones.dtype}{list(zones.shape)}",
    )
    floor = np.asarray(_call("on_floor", world.on_floor, np.zeros((3, 2))))
    _require(
        floor.dtype == bool and floor.shape == (*shape[:2], 3),
        f"on_floor(offsets[3, 2]) must return bool{[*shape[:2], 3]}, got {floor.dtype}{list(floor.shape)}",
    )
    lights = _call("light_sources", world.light_sources)
    _require(
        isinstance(lights, tuple) and len(lights) == 3, "light_sources must return (positions, intensities, carrier)"
    )
    positions, intensities, carrier = (np.asarray(a) for a in lights)
    q = positions.shape[1] if positions.ndim == 3 else -1
    _require(
        positions.shape == (n_envs, q, 3) and intensities.shape == (q,) and carrier.shape == (q,),
        f"light_sources must return positions[{n_envs}, Q, 3], intensities[Q] and carrier[Q], got "
        f"{list(positions.shape)}, {list(intensities.shape)}, {list(carrier.shape)}",
    )
    origins = poses[..., :2]
    sight = np.asarray(_call("line_of_sight", world.line_of_sight, origins, origins + 1e-3))
    _require(
        sight.dtype == bool and sight.shape == shape[:2],
        f"line_of_sight(origins[B, R, 2], targets[B, R, 2]) must return bool{list(shape[:2])}, got {sight.dtype}{list(sight.shape)}",
    )

    def trajectory() -> np.ndarray:
        w = _call("the world factory", make)
        _call("reset", w.reset, np.random.default_rng(seed))
        commands = np.random.default_rng(seed + 1).uniform(-0.05, 0.1, (steps, w.n_envs, w.n_robots, 2))
        for c in commands:
            _call("step", w.step, c)
        return _numbers(w.poses, "poses")

    moved = trajectory()
    _same(moved, trajectory(), "world trajectory")
    _require(
        moved.shape == shape and np.all(np.isfinite(moved)), f"poses after {steps} steps are not finite {list(shape)}"
    )
    _require(steps == 0 or not np.allclose(moved, poses), f"{steps} steps with non-zero wheel speeds moved no robot")


def check_sensor(sensor: Sensor, world: World, seed: int = 0, hardware: Any = None) -> None:
    """Mounted on ``hardware`` (a ``RobotHardware``) when given: a spec; shape, dtype and range of
    readings; the same generator gives the same readings.

    ``probe_world`` and ``probe_hardware`` give a world and a hardware description to check against::

        check_sensor(MySensor(...), probe_world(), hardware=probe_hardware())            # on an E-puck
        hardware = probe_hardware("pioneer2")
        check_sensor(MySensor(...), probe_world(body=hardware.body), hardware=hardware)  # on a Pioneer-2

    A sensor that needs a mount the hardware lacks fails here (``mount raised ConfigError``): give it
    its positions explicitly, or check it on a robot that has that mount.
    """
    who = type(sensor).__name__
    _require(isinstance(sensor, Sensor), f"{who} is not a Sensor")
    if hardware is not None:
        _call("mount", sensor.mount, hardware)
    spec = _attribute(sensor, "spec", who)
    _require(isinstance(spec, SensorSpec), f"{who}: spec must be a SensorSpec after mount, got {spec!r}")
    _require(
        _is_int(spec.channels) and spec.low <= spec.high,
        f"{spec.name}: spec needs channels >= 0 and low <= high, got {spec.channels}, [{spec.low}, {spec.high}]",
    )
    _call("reset", sensor.reset, np.random.default_rng(seed))
    values = np.asarray(_call("read", sensor.read, world))
    shape = (world.n_envs, world.n_robots, spec.channels)
    _require(values.shape == shape, f"{spec.name}: read returned shape {values.shape}, expected {shape}")
    _require(values.dtype == np.float32, f"{spec.name}: read must return float32, got {values.dtype}")
    _require(np.all(np.isfinite(values)), f"{spec.name}: NaN or inf in readings")
    _require(
        np.all((values >= spec.low) & (values <= spec.high)),
        f"{spec.name}: readings in [{values.min():g}, {values.max():g}] outside [{spec.low}, {spec.high}]",
    )
    _call("reset", sensor.reset, np.random.default_rng(seed))
    _same(values, _call("read", sensor.read, world), f"{spec.name}: read")


# ----------------------------------------------------------------------------------------- learning
def _equal(a: Any, b: Any) -> bool:
    """Deep equality of state dicts: mappings, sequences, numpy arrays (NaN equal to NaN), plain values."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return set(a) == set(b) and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and (
            np.array_equal(a, b, equal_nan=a.dtype.kind in "fc" and b.dtype.kind in "fc")
            if a.dtype.kind in "fciub" and b.dtype.kind in "fciub"
            else np.array_equal(a, b)
        )
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    try:
        return bool(a == b)
    except Exception:
        return False


def check_task(task: Task, make_controller: Callable[[], Controller], policies: int = 3, seed: int = 0) -> None:
    """``make_controller`` builds a controller for the task; ``evaluate`` of ``policies`` random policies
    returns a finite ``float[policies]``, the same for the same generator, leaves the controller's
    ``params`` as they were, and a policy's fitness does not depend on the other policies loaded."""
    controller = _call("make_controller", make_controller)
    _require(isinstance(controller, Controller), f"make_controller gave {type(controller).__name__}, not a Controller")
    n = int(_attribute(controller, "n_params", type(controller).__name__))
    params = np.random.default_rng(seed).uniform(-1.0, 1.0, (policies, n))
    _call("load", controller.load, params)
    first = _numbers(_call("evaluate", task.evaluate, controller, np.random.default_rng(seed)), "evaluate's fitness")
    _require(first.shape == (policies,), f"evaluate returned shape {first.shape}, expected ({policies},)")
    _require(np.all(np.isfinite(first)), "evaluate returned a non-finite fitness")
    loaded = np.asarray(getattr(controller, "params", params))
    _require(
        loaded.shape == params.shape and np.array_equal(loaded, params),
        "evaluate must leave the controller loaded with the policies it was given",
    )
    again = _numbers(_call("evaluate", task.evaluate, controller, np.random.default_rng(seed)), "evaluate's fitness")
    _same(first, again, "evaluate's fitness for the same generator")
    others = params.copy()
    others[1:] = np.random.default_rng(seed + 1).uniform(-1.0, 1.0, (policies - 1, n))
    _call("load", controller.load, others)
    mixed = _numbers(_call("evaluate", task.evaluate, controller, np.random.default_rng(seed)), "evaluate's fitness")
    _require(
        mixed[0] == first[0],
        "policy 0's fitness changed when the other policies changed: the policies "
        "must not share episodes or noise in a way that depends on each other",
    )


def check_learner(
    make: Callable[[], EpisodicLearner], task: Task, make_controller: Callable[[], Controller], seed: int = 0
) -> None:
    """``fit`` returns a ``LearnResult`` with a finite ``float[n_params]`` best and its fitness, records a
    history and calls the callback with increasing generations; two fits with the same seed agree; the
    state survives a round trip through ``state_dict`` / ``load_state_dict`` (keys and values)."""

    def fit():
        learner = _call("the learner factory", make)
        _require(isinstance(learner, EpisodicLearner), f"{type(learner).__name__} is not an EpisodicLearner")
        controller = _call("make_controller", make_controller)
        calls: list[tuple[Any, Any]] = []
        saved: list[tuple[Any, Any]] = []
        result = _call(
            "fit",
            learner.fit,
            task,
            controller,
            np.random.default_rng(seed),
            callback=lambda g, s: calls.append((g, s)),
            checkpoint=lambda g, lrn: saved.append((g, lrn)),
        )
        _require(
            len(saved) > 0 and all(lrn is learner for _, lrn in saved),
            "fit never called checkpoint(generation, learner) with itself (runner 'evolve' saves its state there)",
        )
        return learner, controller, result, calls

    learner, controller, first, calls = fit()
    _require(isinstance(first, LearnResult), f"fit must return a LearnResult, got {type(first).__name__}")
    best = _numbers(first.best_params, "best_params")
    n_params = _attribute(controller, "n_params", type(controller).__name__)
    _require(
        best.shape == (n_params,),
        f"best_params has shape {best.shape}, expected ({n_params},) (the controller's n_params)",
    )
    _require(np.all(np.isfinite(best)), "best_params is not finite")
    _require(
        isinstance(first.best_fitness, (int, float, np.number)) and np.isfinite(first.best_fitness),
        f"best_fitness is not a finite number: {first.best_fitness!r}",
    )
    _require(len(first.history) > 0 and len(calls) > 0, "fit recorded no history or never called the callback")
    generations = [g for g, _ in calls]
    _require(
        all(isinstance(g, (int, np.integer)) for g in generations) and generations == sorted(set(generations)),
        f"the callback's generations must be increasing ints, got {generations[:10]}",
    )
    _require(all(isinstance(s, Mapping) for _, s in calls), "the callback's stats must be a mapping name -> value")
    _, _, second, _ = fit()
    _same(first.best_params, second.best_params, "best_params")
    _require(first.best_fitness == second.best_fitness, "best_fitness: not deterministic")

    state = _call("state_dict", learner.state_dict)
    _require(isinstance(state, Mapping), f"state_dict must return a mapping, got {type(state).__name__}")
    other = _call("the learner factory", make)
    _call("load_state_dict", other.load_state_dict, state)
    restored = _call("state_dict", other.state_dict)
    _require(
        isinstance(restored, Mapping) and set(restored) == set(state),
        f"load_state_dict(state_dict()) lost keys: {sorted(set(state) - set(restored or {}))}",
    )
    changed = [k for k in state if not _equal(state[k], restored[k])]
    _require(not changed, f"load_state_dict(state_dict()) changed the values of {changed}")


# ------------------------------------------------------------------------------ localization, planning
def check_localizer(
    make: Callable[[], Localizer],
    pose: np.ndarray,
    seed: int = 0,
    tolerance: float = 0.05,
    observation: Any = None,
    odometry: Sequence[float] = (0.1, 0.05, 0.2),
) -> None:
    """A belief reset at a known pose estimates it; ``predict`` moves it by the odometry in the robot
    frame (within ``tolerance`` m and 0.2 rad; ``pose`` needs that much free space around it); the global
    belief (``reset(pose=None)``) is wider; estimates are a finite mean ``[3]`` with a symmetric positive
    semi-definite covariance ``[3, 3]`` and repeat under a seed. ``observation``, when given, is passed
    to ``update`` and the estimate checked again."""
    pose = np.asarray(pose, dtype=float)

    def estimate(loc: Localizer, when: str) -> tuple[np.ndarray, np.ndarray]:
        result = _call("estimate", loc.estimate, during=when)
        _require(
            isinstance(result, tuple) and len(result) == 2, f"estimate must return (mean, covariance), got {result!r}"
        )
        mean, cov = _numbers(result[0], "the mean"), _numbers(result[1], "the covariance")
        _require(
            mean.shape == (3,) and cov.shape == (3, 3),
            f"estimate must be ([3], [3, 3]), got {mean.shape}, {cov.shape} ({when})",
        )
        _require(np.all(np.isfinite(mean)) and np.all(np.isfinite(cov)), f"estimate is not finite {when}")
        _require(np.allclose(cov, cov.T), f"covariance is not symmetric {when}: {cov.tolist()}")
        _require(np.all(np.linalg.eigvalsh(cov) >= -1e-9), f"covariance is not positive semi-definite {when}")
        return mean, cov

    def started(at: np.ndarray | None) -> Localizer:
        loc = _call("the localizer factory", make)
        _require(isinstance(loc, Localizer), f"{type(loc).__name__} is not a Localizer")
        _call("reset", loc.reset, np.random.default_rng(seed), pose=None if at is None else at.copy())
        return loc

    localizer = started(pose)
    mean, cov = estimate(localizer, "after reset at a known pose")
    _require(np.linalg.norm(mean[:2] - pose[:2]) <= tolerance, f"estimate {mean} far from the reset pose {pose}")

    odometry = np.asarray(odometry, dtype=float)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    expected = pose + np.array([c * odometry[0] - s * odometry[1], s * odometry[0] + c * odometry[1], odometry[2]])

    def moved() -> np.ndarray:
        loc = started(pose)
        _call("predict", loc.predict, odometry.copy())
        return estimate(loc, "after predict")[0]

    after = moved()
    turn = (after[2] - expected[2] + np.pi) % (2 * np.pi) - np.pi
    _require(
        np.linalg.norm(after[:2] - expected[:2]) <= tolerance and abs(turn) <= 0.2,
        f"predict({odometry.tolist()}) from {pose.tolist()} gave {after.tolist()}, expected about "
        f"{expected.tolist()} (odometry is (d_forward, d_left, d_theta) in the robot frame)",
    )
    _same(after, moved(), "estimate after predict")

    global_cov = estimate(started(None), "after reset(pose=None)")[1]
    _require(
        np.trace(global_cov[:2, :2]) > np.trace(cov[:2, :2]),
        "the global belief (reset with pose=None) is not wider than the belief at a known pose",
    )
    if observation is not None:
        _call("update", localizer.update, observation)
        estimate(localizer, "after update")


def check_planner(
    planner: Planner, grid: Any, goals: np.ndarray, start: np.ndarray, tolerance: float | None = None
) -> None:
    """A value function over the grid (also with ``budget=1``) whose steepest descent from ``start``
    ends (``next_waypoint`` is None) within ``tolerance`` of a goal (default: two grid cells where the
    grid has a ``resolution``, else 0.5 m); waypoints are finite ``[2]``."""
    goals = np.asarray(goals, dtype=float)
    if tolerance is None:
        resolution = getattr(grid, "resolution", None)
        tolerance = 2.0 * float(resolution) if isinstance(resolution, (int, float)) and resolution > 0 else 0.5
    quick = _call("plan", planner.plan, grid, goals, budget=1, during="budget=1")
    _require(
        isinstance(quick, ValueFunction), f"plan(budget=1) must return a ValueFunction, got {type(quick).__name__}"
    )
    value = _call("plan", planner.plan, grid, goals)
    _require(isinstance(value, ValueFunction), f"plan must return a ValueFunction, got {type(value).__name__}")
    _require(isinstance(getattr(value, "values", None), np.ndarray), "the ValueFunction has no values array")
    pose = np.array([*np.asarray(start, dtype=float)[:2], 0.0], dtype=float)
    for _ in range(10_000):
        waypoint = _call("next_waypoint", value.next_waypoint, pose.copy())
        if waypoint is None:
            break
        waypoint = _numbers(waypoint, "the waypoint")
        _require(waypoint.shape == (2,), f"next_waypoint must return [2], got {waypoint.shape}")
        _require(np.all(np.isfinite(waypoint)), f"next_waypoint returned {waypoint.tolist()}")
        pose[:2] = waypoint
    else:
        raise ConformanceError("steepest descent did not reach a goal in 10000 waypoints")
    distance = np.min(np.linalg.norm(goals[:, :2] - pose[:2], axis=1))
    _require(
        distance <= tolerance, f"descent stopped {distance:.2f} m from the nearest goal (tolerance {tolerance:g} m)"
    )


def check_task_planner(
    planner: TaskPlanner, instance: Any, time_limit: float = 2.0, deterministic: bool = False
) -> Plan:
    """Valid plan, anytime reporting (improving costs in time order, each reported), and the
    time_limit=0 contract (a valid, non-optimal greedy plan); ``describe()`` is a JSON-serialisable
    mapping of what the planner is. Returns the plan found."""
    from framework.routing import check_plan

    def valid(plan: Any, what: str) -> None:
        _require(isinstance(plan, Plan), f"{what} must be a Plan, got {type(plan).__name__}")
        _call("check_plan", check_plan, instance, plan, during=what)

    description = _call("describe", planner.describe)
    _require(
        isinstance(description, Mapping) and {"label", "family", "formulation", "backend", "exact"} <= set(description),
        f"describe() must map label, family, formulation, backend and exact, got {description!r}",
    )
    try:
        json.dumps(dict(description))
    except (TypeError, ValueError) as error:
        raise ConformanceError(f"describe() is not JSON-serialisable: {error}") from error

    reported: list[Plan] = []
    plan = _call("solve", planner.solve, instance, time_limit=time_limit, on_solution=reported.append)
    valid(plan, "the plan solve returned")
    _require(len(plan.solutions) > 0, "plan.solutions is empty: every improving plan must be recorded")
    times = [s.t for s in plan.solutions]
    costs = [s.cost for s in plan.solutions]
    _require(times == sorted(times), "solutions are not in time order")
    _require(all(b < a for a, b in zip(costs, costs[1:])), "solutions must strictly improve")
    _require(
        abs(costs[-1] - plan.cost) <= 1e-6 * max(1.0, plan.cost), "the last solution's cost differs from plan.cost"
    )
    _require(
        len(reported) == len(plan.solutions),
        f"on_solution was called {len(reported)} times for {len(plan.solutions)} solutions",
    )
    for each in reported:
        valid(each, "a plan given to on_solution")
    if deterministic:
        again = _call("solve", planner.solve, instance, time_limit=time_limit, during="a second identical call")
        _require(isinstance(again, Plan) and again.route == plan.route, "route: not deterministic")
    quick = _call("solve", planner.solve, instance, time_limit=0, during="time_limit=0")
    valid(quick, "the plan of time_limit=0")
    _require(not quick.optimal, "time_limit=0 must return the greedy plan, marked not optimal")
    return plan
