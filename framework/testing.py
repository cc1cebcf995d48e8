"""Conformance checks, one per role, in the manner of Gymnasium's ``check_env``.

Every built-in plugin's tests call the check of its role, and plugin authors can do the same::

    from framework.testing import check_controller
    check_controller(lambda: MyController(n_inputs=8, n_outputs=2))

A check raises ``ConformanceError`` (an ``AssertionError``) whose message says which part of the
contract in ``framework/interfaces.py`` was broken. Factories are used where a check needs fresh
objects (determinism, reset semantics).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from framework.interfaces import (
    Controller, Learner, Localizer, Plan, Planner, Robot, Sensor, Task, TaskPlanner, ValueFunction, World,
)


class ConformanceError(AssertionError):
    pass


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ConformanceError(message)


def _same(a: np.ndarray, b: np.ndarray, what: str) -> None:
    _require(np.array_equal(np.asarray(a), np.asarray(b)), f"{what}: not deterministic (two identical runs differ)")


# ------------------------------------------------------------------------------------------ controller
def check_controller(make: Callable[[], Controller], batch: int = 3, steps: int = 4, seed: int = 0) -> None:
    """Shapes, batch independence, determinism and ``reset(mask)`` semantics of a controller."""
    rng = np.random.default_rng(seed)
    first = make()
    _require(isinstance(first, Controller), f"{type(first).__name__} is not a Controller")
    n_params = first.n_params
    _require(isinstance(n_params, (int, np.integer)) and n_params >= 0, f"n_params must be a non-negative int, got {n_params!r}")
    params = rng.normal(0.0, 1.0, (batch, n_params))
    observations = rng.uniform(-1.0, 1.0, (steps, batch, first.n_inputs))

    def rollout(mask_at: int | None = None, mask: np.ndarray | None = None, rows=slice(None)) -> list[np.ndarray]:
        controller = make()
        controller.load(params[rows])
        outputs = []
        for t, obs in enumerate(observations):
            if t == mask_at:
                controller.reset(mask)
            outputs.append(np.array(controller.act(obs[rows]), dtype=float))
        return outputs

    outputs = rollout()
    for out in outputs:
        _require(out.shape == (batch, first.n_outputs), f"act returned shape {out.shape}, expected {(batch, first.n_outputs)}")
        _require(np.all(np.isfinite(out)), "act returned NaN or inf")
    for a, b in zip(outputs, rollout()):
        _same(a, b, "act")

    # Row b must not depend on the other rows: a permuted batch, and a batch of one, agree with it.
    order = np.roll(np.arange(batch), 1)
    for a, b, c in zip(outputs, rollout(rows=order), rollout(rows=slice(0, 1))):
        _require(np.allclose(a[order], b) and np.allclose(a[:1], c), "row b of act depends on other rows (policies must be independent)")

    if steps >= 2:
        # Resetting row 0 mid-episode makes it act like a fresh controller on the remaining inputs,
        # while the other rows go on as if nothing happened.
        mask = np.zeros(batch, dtype=bool)
        mask[0] = True
        t = steps // 2
        reset_outputs = rollout(mask_at=t, mask=mask)
        fresh = make()
        fresh.load(params)
        fresh_out = [np.array(fresh.act(obs), dtype=float) for obs in observations[t:]]
        for k in range(steps - t):
            _require(np.allclose(reset_outputs[t + k][0], fresh_out[k][0]), "reset(mask) did not restore the masked row's initial state")
            _require(np.allclose(reset_outputs[t + k][1:], outputs[t + k][1:]), "reset(mask) changed rows outside the mask")


# --------------------------------------------------------------------------------- robot, sensor, world
def check_robot(robot: Robot) -> None:
    """Body facts are positive; wheel_speeds scales, keeps shape and rejects NaN and out-of-range."""
    body = robot.body
    for name in ("radius", "axle", "wheel_radius", "max_wheel_speed", "metres_per_unit"):
        _require(getattr(body, name) > 0, f"body.{name} must be positive, got {getattr(body, name)}")
    zeros = np.zeros((2, 1, 2))
    _require(np.allclose(robot.wheel_speeds(zeros), 0.0), "zero commands must give zero wheel speeds")
    full = np.full((2, 1, 2), body.max_wheel_speed)
    speeds = np.asarray(robot.wheel_speeds(full))
    _require(speeds.shape == (2, 1, 2), f"wheel_speeds returned shape {speeds.shape}, expected (2, 1, 2)")
    _require(np.allclose(speeds, body.max_wheel_speed * body.metres_per_unit, rtol=1e-5),
             "full command must give max_wheel_speed * metres_per_unit")
    for bad, what in ((np.full((1, 1, 2), np.nan), "NaN"), (np.full((1, 1, 2), 2 * body.max_wheel_speed), "out-of-range")):
        try:
            robot.wheel_speeds(bad)
        except ValueError:
            continue
        raise ConformanceError(f"wheel_speeds accepted a {what} command instead of raising ValueError")


def check_world(make: Callable[[], World], seed: int = 0, steps: int = 10) -> None:
    """Reset and step shapes, determinism under a seed, zero speed keeps poses, rays within range."""
    world = make()
    _require(isinstance(world, World), f"{type(world).__name__} is not a World")
    world.reset(np.random.default_rng(seed))
    poses = np.array(world.poses)
    shape = (world.n_envs, world.n_robots, 3)
    _require(poses.shape == shape, f"poses has shape {poses.shape}, expected {shape}")
    crashed = np.asarray(world.step(np.zeros((world.n_envs, world.n_robots, 2))))
    _require(crashed.shape == shape[:2] and crashed.dtype == bool, f"step must return bool{list(shape[:2])}, got {crashed.dtype}{list(crashed.shape)}")
    _require(np.allclose(world.poses, poses, atol=1e-6), "zero wheel speeds moved a robot")
    rays = np.asarray(world.cast_rays(np.array([0.0, np.pi / 2]), np.zeros((2, 2)), 0.5))
    _require(rays.shape == (*shape[:2], 2), f"cast_rays returned shape {rays.shape}, expected {(*shape[:2], 2)}")
    _require(np.all((rays >= 0) & (rays <= 0.5 + 1e-6)), "ray distances outside [0, max_range]")

    def trajectory() -> np.ndarray:
        w = make()
        w.reset(np.random.default_rng(seed))
        commands = np.random.default_rng(seed + 1).uniform(-0.05, 0.1, (steps, w.n_envs, w.n_robots, 2))
        for c in commands:
            w.step(c)
        return np.array(w.poses)

    _same(trajectory(), trajectory(), "world trajectory")


def check_sensor(sensor: Sensor, world: World, seed: int = 0) -> None:
    """Shape, dtype and range of readings; the same generator gives the same readings."""
    spec = sensor.spec
    sensor.reset(np.random.default_rng(seed))
    values = np.asarray(sensor.read(world))
    shape = (world.n_envs, world.n_robots, spec.channels)
    _require(values.shape == shape, f"{spec.name}: read returned shape {values.shape}, expected {shape}")
    _require(values.dtype == np.float32, f"{spec.name}: read must return float32, got {values.dtype}")
    _require(np.all(np.isfinite(values)), f"{spec.name}: NaN or inf in readings")
    _require(np.all((values >= spec.low) & (values <= spec.high)), f"{spec.name}: readings outside [{spec.low}, {spec.high}]")
    sensor.reset(np.random.default_rng(seed))
    _same(values, sensor.read(world), f"{spec.name}: read")


# ----------------------------------------------------------------------------------------- learning
def check_learner(make: Callable[[], Learner], task: Task, make_controller: Callable[[], Controller], seed: int = 0) -> None:
    """Two fits with the same seed agree; history is recorded; the state survives a round trip."""

    def fit():
        learner = make()
        calls: list[int] = []
        result = learner.fit(task, make_controller(), np.random.default_rng(seed), callback=lambda g, s: calls.append(g))
        return learner, result, calls

    learner, first, calls = fit()
    _, second, _ = fit()
    _require(np.isfinite(first.best_fitness), "best_fitness is not finite")
    _same(first.best_params, second.best_params, "best_params")
    _require(first.best_fitness == second.best_fitness, "best_fitness: not deterministic")
    _require(len(first.history) > 0 and len(calls) > 0, "fit recorded no history or never called the callback")
    state = learner.state_dict()
    other = make()
    other.load_state_dict(state)
    _require(set(other.state_dict()) == set(state), "load_state_dict(state_dict()) lost keys")


# ------------------------------------------------------------------------------ localization, planning
def check_localizer(make: Callable[[], Localizer], pose: np.ndarray, seed: int = 0, tolerance: float = 0.05) -> None:
    """A belief reset at a known pose estimates it; estimates have the contract's shapes and repeat."""
    localizer = make()
    localizer.reset(np.random.default_rng(seed), pose=np.asarray(pose, dtype=float))
    mean, cov = localizer.estimate()
    mean, cov = np.asarray(mean), np.asarray(cov)
    _require(mean.shape == (3,) and cov.shape == (3, 3), f"estimate must be ([3], [3, 3]), got {mean.shape}, {cov.shape}")
    _require(np.linalg.norm(mean[:2] - np.asarray(pose)[:2]) <= tolerance, f"estimate {mean} far from the reset pose {pose}")
    _require(np.allclose(cov, cov.T) and np.all(np.linalg.eigvalsh(cov) >= -1e-9), "covariance is not symmetric positive semi-definite")

    def moved():
        loc = make()
        loc.reset(np.random.default_rng(seed), pose=np.asarray(pose, dtype=float))
        loc.predict(np.array([0.01, 0.0, 0.05]))
        return np.asarray(loc.estimate()[0])

    _same(moved(), moved(), "estimate after predict")


def check_planner(planner: Planner, grid: Any, goals: np.ndarray, start: np.ndarray) -> None:
    """A value function over the grid whose descent from ``start`` ends near a goal."""
    value = planner.plan(grid, np.asarray(goals, dtype=float))
    _require(isinstance(value, ValueFunction), "plan must return a ValueFunction")
    pose = np.array([*start[:2], 0.0], dtype=float)
    for _ in range(10_000):
        waypoint = value.next_waypoint(pose)
        if waypoint is None:
            break
        waypoint = np.asarray(waypoint, dtype=float)
        _require(waypoint.shape == (2,), f"next_waypoint must return [2], got {waypoint.shape}")
        pose[:2] = waypoint
    else:
        raise ConformanceError("steepest descent did not reach a goal in 10000 waypoints")
    distance = np.min(np.linalg.norm(np.asarray(goals)[:, :2] - pose[:2], axis=1))
    _require(distance < 0.5, f"descent stopped {distance:.2f} m from the nearest goal")


def check_task_planner(planner: TaskPlanner, instance: Any, time_limit: float = 2.0, deterministic: bool = False) -> Plan:
    """Valid plan, anytime reporting (improving costs in time order, each reported), and the
    time_limit=0 contract (a valid, non-optimal greedy plan). Returns the plan found."""
    from framework.routing import check_plan

    reported: list[Plan] = []
    plan = planner.solve(instance, time_limit=time_limit, on_solution=reported.append)
    _require(isinstance(plan, Plan), f"solve must return a Plan, got {type(plan).__name__}")
    check_plan(instance, plan)
    _require(len(plan.solutions) > 0, "plan.solutions is empty: every improving plan must be recorded")
    times = [s.t for s in plan.solutions]
    costs = [s.cost for s in plan.solutions]
    _require(times == sorted(times), "solutions are not in time order")
    _require(all(b < a for a, b in zip(costs, costs[1:])), "solutions must strictly improve")
    _require(abs(costs[-1] - plan.cost) <= 1e-6 * max(1.0, plan.cost), "the last solution's cost differs from plan.cost")
    _require(len(reported) == len(plan.solutions), f"on_solution was called {len(reported)} times for {len(plan.solutions)} solutions")
    for each in reported:
        check_plan(instance, each)
    if deterministic:
        again = planner.solve(instance, time_limit=time_limit)
        _require(again.route == plan.route, "route: not deterministic")
    quick = planner.solve(instance, time_limit=0)
    check_plan(instance, quick)
    _require(not quick.optimal, "time_limit=0 must return the greedy plan, marked not optimal")
    return plan
