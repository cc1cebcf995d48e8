"""From the command line: a plugin bug (a sensor's readings off its spec, a controller's NaN) exits 1
naming the component; a config mistake (a sensor the robot has no mount for, a bad params file) exits 2
in one line."""

import json

import numpy as np
import pytest

from tests.conftest import read_json, run_cli

BROKEN = '''
import numpy as np
import pytest

from framework.hookspecs import hookimpl
from framework.interfaces import Sensor, SensorSpec


class Broken(Sensor):
    """Declares 3 channels, returns 2."""

    spec = SensorSpec("broken", 3, 0.0, 1.0, "")

    def reset(self, rng):
        pass

    def read(self, world):
        return np.zeros((world.n_envs, world.n_robots, 2), dtype=np.float32)


@hookimpl
def register_components(register):
    register("sensor", "broken", Broken, None)
'''


def test_sensor_off_its_spec_is_a_plugin_error_naming_it(tmp_path):
    (tmp_path / "plugins").mkdir()
    (tmp_path / "plugins" / "broken.py").write_text(BROKEN)
    result = run_cli(
        "experiment=demo",
        f"plugins.paths=[{tmp_path / 'plugins'}]",
        "+robot.sensors.bad={plugin:broken}",
        "runner.steps=5",
        "runner.figure=false",
        f"hydra.run.dir={tmp_path / 'run'}",
    )
    assert result.returncode == 1, result
    assert (
        "ComponentError: sensor 'broken' (robot.sensors.bad): read returned shape [1, 1, 2], its spec says "
        "[1, 1, 3]" in result.stderr
    ), result
    status = read_json(tmp_path / "run" / "status.json")
    assert status["status"] == "FAILED" and status["user_error"] is False


def test_nan_from_the_controller_exits_1_naming_it(tmp_path):
    result = run_cli(
        "experiment=demo",
        "controller.bias=[nan,0.0]",
        "runner.steps=5",
        "runner.figure=false",
        f"hydra.run.dir={tmp_path / 'run'}",
    )
    assert result.returncode == 1, result
    assert "ComponentError: controller 'braitenberg' returned NaN" in result.stderr


def test_sensor_without_a_mount_is_one_line_with_the_fix(tmp_path):
    result = run_cli(
        "experiment=building_braitenberg",
        "+robot.sensors.ir={plugin:ir_proximity}",
        "runner.steps=5",
        "runner.figure=false",
        f"hydra.run.dir={tmp_path / 'run'}",
    )
    assert result.returncode == 2, result
    lines = result.stderr.strip().splitlines()
    assert lines[-1].startswith(
        "error: robot.sensors.ir: sensor 'ir_proximity' needs an 'ir' mount, which robot 'pioneer2' does not have"
    ), result
    assert "give the sensor positions=" in lines[-1] and "Traceback" not in result.stderr


def test_params_file_from_the_command_line(tmp_path):
    n = 8 + 8 + 2  # the E-puck Braitenberg vehicle: weights left, weights right, bias
    still = tmp_path / "still.npy"
    np.save(still, np.zeros(n))
    result = run_cli(
        "experiment=demo",
        f"runner.params={still}",
        "runner.steps=20",
        "runner.figure=false",
        f"hydra.run.dir={tmp_path / 'still'}",
    )
    assert result.returncode == 0, result
    assert read_json(tmp_path / "still" / "metrics.json")["distance_m"] == 0.0  # zero weights and bias: no motion
    short = tmp_path / "short.json"
    short.write_text(json.dumps([0.0] * (n - 1)))
    result = run_cli(
        "experiment=demo",
        f"runner.params={short}",
        "runner.steps=5",
        "runner.figure=false",
        f"hydra.run.dir={tmp_path / 'short'}",
    )
    assert result.returncode == 2, result
    assert result.stderr.strip().splitlines()[-1] == (
        f"error: runner.params: {short} holds parameters of shape [1, {n - 1}]; the controller takes {n} per policy "
        f"([{n}] or [1, {n}])"
    )


@pytest.mark.parametrize(
    "args, line",
    [
        (["experiment=demo", "robot.motor_noise=1"], "error: robot.motor_noise: must be < 1, got 1.0 (robot 'epuck')"),
        (
            ["experiment=demo", "++robot.sensors.ir.rays_per_sensor=0"],
            "error: robot.sensors.ir.rays_per_sensor: must be >= 1, got 0 (sensor 'ir_proximity')",
        ),
        (
            ["experiment=demo", "world.collision=bounce"],
            "error: world.collision: one of stop, slide, got 'bounce' (world 'batched')",
        ),
        (
            ["experiment=collective_homing", "task.leader=3"],
            "error: task.leader: a robot index below robots (3), got 3 (task 'collective_homing')",
        ),
    ],
)
def test_cfg_job_refuses_an_out_of_range_value_in_one_line_naming_the_key(tmp_path, args, line):
    result = run_cli("--cfg", "job", *args, f"hydra.run.dir={tmp_path / 'run'}")
    assert result.returncode == 2, result
    assert result.stderr.strip().splitlines() == [line], result
    assert not (tmp_path / "run").exists()
