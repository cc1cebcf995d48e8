"""Dead reckoning over scripted squares (thesis 2.3, Fig. 2.2): exact without errors, drifting with the
measured-looking ones of conf/robot/epuck_measured_odometry.yaml."""

import math

import numpy as np
import pytest

from framework.build import build
from framework.errors import UserError
from framework.pipeline import RunContext
from plugins.robots import default_hardware
from plugins.runners.dead_reckoning import square_script
from plugins.sensors.odometry import Odometry, OdometryConfig
from tests.core.test_configs import REGISTRY, composed


class EncoderOnlyWorld:
    """What the odometry sensor reads of a world, in float64: the start pose and each wheel's travel."""

    def __init__(self, pose):
        self.poses = np.array([[pose]], dtype=np.float64)
        self.odometer = np.zeros((1, 1, 2))


def test_without_errors_the_dead_reckoned_squares_close_exactly():
    """In float64 the script's straight runs and turns on the spot are exact for eq. 2.1, so after every
    square the estimate is back at the start pose, and at every corner where geometry puts it."""
    hardware = default_hardware("epuck")
    odometry = Odometry(OdometryConfig())
    odometry.mount(hardware)
    odometry.reset(np.random.default_rng(0))
    start = (0.15, 0.35, 0.0)
    world = EncoderOnlyWorld(start)
    odometry.read(world)
    script = square_script(0.3, hardware.body.axle, speed=0.06, dt=0.032, turn=1.0)
    for square in range(10):
        corners = []
        for n, left, right in script:
            for _ in range(n):
                world.odometer[0, 0] += (left * 0.032, right * 0.032)
                odometry.read(world)
            corners.append(odometry.estimate[0, 0].copy())
        expected_xy = np.repeat([(0.45, 0.35), (0.45, 0.65), (0.15, 0.65), (0.15, 0.35)], 2, axis=0)  # after run, turn
        np.testing.assert_allclose([c[:2] for c in corners], expected_xy, atol=1e-9)
        headings = [c[2] for c in corners][1::2]  # after each turn: 90, 180 (= -180), -90, 0 degrees
        np.testing.assert_allclose(np.cos(headings), [0, -1, 0, 1], atol=1e-9)
        np.testing.assert_allclose(np.sin(headings), [1, 0, -1, 0], atol=1e-9)


def run(overrides, tmp_path):
    cfg = composed(["experiment=dead_reckoning_squares", "runner.figure=false", *overrides])
    ctx = RunContext(cfg, tmp_path, REGISTRY)
    return ctx.build("runner", cfg.runner).run(ctx), cfg


def test_with_measured_errors_the_error_grows_square_after_square(tmp_path):
    metrics, cfg = run(["runner.squares=3"], tmp_path)
    robot = build("robot", cfg.robot, registry=REGISTRY, seed=0)
    assert set(robot.sensors) == {"ir", "camera", "odometry"}  # the config only changes odometry's errors
    heading = metrics["heading_error_after_square_deg"]
    position = metrics["position_error_after_square_cm"]
    # the axle error (1 %) under-reports every quarter turn by 0.9 degrees, the wheel mismatch adds a
    # drift of the other sign on the straights: about 2.5 degrees more per square, well above the noise
    assert np.all(np.diff(heading) > 0.5) and heading[-1] == pytest.approx(3 * 2.5, rel=0.4)
    assert position[-1] > 3 * position[0] and metrics["final_position_error_cm"] == pytest.approx(
        position[-1], abs=1e-4
    )
    assert metrics["path_length_m"] == pytest.approx(3 * 4 * 0.3, rel=1e-4)


def test_without_errors_the_world_and_the_odometry_agree_to_float32_precision(tmp_path):
    metrics, _ = run(["robot=epuck", "runner.squares=2"], tmp_path)
    # The batched engine accumulates wheel travel and poses in float32 (plugins/worlds/batched.py), so
    # each of the ~1300 steps rounds the encoder increments by ~1e-7 m: measured 0.004 cm and 0.01 deg
    # after two squares, 0.1 cm after ten; exact (1e-9) agreement is the float64 test above.
    assert max(metrics["position_error_after_square_cm"]) < 0.02
    assert metrics["final_heading_error_deg"] < 0.05
    assert math.isclose(metrics["path_length_m"], 2.4, rel_tol=1e-4)


def test_squares_that_hit_a_wall_are_a_user_error(tmp_path):
    with pytest.raises(UserError, match="hit a wall"):
        run(["runner.side=0.5"], tmp_path)  # from y = 35 cm, the second side runs into the wall at y = 75 cm
