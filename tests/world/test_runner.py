"""The ``simulate`` runner end to end, on both engines, and the CLI switch ``world.engine``."""

import json

import numpy as np
import pytest
from omegaconf import OmegaConf

from framework.errors import ComponentError, ConfigError, UserError
from framework.pipeline import RunContext
from plugins.runners.simulate import Simulate
from plugins.sensors.preprocess import PERCEPTIONS, TABLE_1_1_UPPER
from tests.world.conftest import CONF


def option(group, name):
    """A config group option as a plain node: its ``defaults`` list (the schema, ``base_<plugin>``) is
    left to the schema, which ``build`` merges in anyway."""
    node = OmegaConf.to_container(OmegaConf.load(CONF / group / f"{name}.yaml"))
    node.pop("defaults", None)
    return node


def config(world="epuck_training_maze", robot="epuck", controller="braitenberg", engine="batched", **runner):
    cfg = OmegaConf.create(
        {
            "seed": 0,
            "name": "test",
            "robot": option("robot", robot),
            "world": option("world", world),
            "controller": option("controller", controller),
            "runner": {**option("runner", "simulate"), **runner},
        }
    )
    cfg.world.engine = engine
    return cfg


def run(cfg, out, registry):
    ctx = RunContext(cfg, out, registry)
    return ctx.build("runner", cfg.runner).run(ctx)


class Recorder:
    """Wraps what ``Simulate.setup`` builds to record, per step, the readings of the controller's sensors
    ``[B, R, C]`` and the poses before the step, the controller's inputs and outputs, and the motor
    commands ``[B, R, 2]``; the latest run's robot, world and controller stay on it."""

    def __init__(self, monkeypatch):
        self.raw, self.poses, self.obs, self.out, self.commands = [], [], [], [], []
        setup = Simulate.setup

        def recording_setup(runner, ctx):
            robot, world, controller = setup(runner, ctx)
            for trace in (self.raw, self.poses, self.obs, self.out, self.commands):
                trace.clear()
            self.robot, self.world, self.controller = robot, world, controller
            observe, act, wheel_speeds = robot.observe, controller.act, robot.wheel_speeds

            def observe_(world, names=None, check=False):
                values = observe(world, names, check)
                self.raw.append(np.array(values))
                self.poses.append(np.array(world.poses))
                return values

            def act_(obs):
                self.obs.append(np.array(obs))
                out = act(obs)
                self.out.append(np.array(out))
                return out

            def wheel_speeds_(commands, source=None):
                self.commands.append(np.array(commands))
                return wheel_speeds(commands, source)

            robot.observe, controller.act, robot.wheel_speeds = observe_, act_, wheel_speeds_
            return robot, world, controller

        monkeypatch.setattr(Simulate, "setup", recording_setup)


@pytest.mark.parametrize("engine", ["batched", "box2d"])
def test_simulate_writes_metrics_and_pictures(tmp_path, registry, engine):
    metrics = run(config(engine=engine, steps=120, gif=True, gif_every=20), tmp_path, registry)
    assert metrics["engine"] == engine and metrics["steps"] == 120 and metrics["distance_m"] > 0.1
    assert (tmp_path / "figures" / "trajectory.png").stat().st_size > 1000
    assert (tmp_path / "figures" / "episode.gif").read_bytes()[:3] == b"GIF"
    json.dumps(metrics)


def test_seeded_runs_repeat(tmp_path, registry):
    a = run(config(steps=100, figure=False, n_envs=3), tmp_path / "a", registry)
    b = run(config(steps=100, figure=False, n_envs=3), tmp_path / "b", registry)
    assert a["final_pose"] == b["final_pose"] and a["distance_m_per_episode"] == b["distance_m_per_episode"]


def test_collective_three_khepera_with_leader_bulb(tmp_path, registry, monkeypatch):
    """Thesis 1.5: robot 0 carries the bulb; the followers' light sensors see it, the leader never sees its
    own (noise off, so 'not seen' is exactly 0)."""
    cfg = config("collective_arena", "khepera", "braitenberg_khepera", steps=300, n_robots=3, n_envs=8, figure=False)
    cfg.robot.light_bulb = [0]
    sensors = dict(next(d for n, _, d in registry.get("robot", "khepera").parameters() if n == "sensors"))
    cfg.robot.sensors = {**sensors, "light": {"plugin": "light", "noise": 0.0}}  # the schema's, light noise off
    record = Recorder(monkeypatch)
    metrics = run(cfg, tmp_path, registry)
    assert metrics["robots"] == 3 and metrics["zones"] == ["home"]
    light = np.stack(record.raw)  # [T, B, R, 8]: ir, light, ground side by side; light is channels 8..15
    light = light[..., 8:16]
    assert record.robot.sensors["light"].spec.channels == 8 and light.shape[1:] == (8, 3, 8)
    assert light[:, :, 0].max() == 0.0  # the leader does not see its own bulb
    seen = light[:, :, 1:].max(axis=-1) > 0.05  # [T, B, 2] a follower sees the bulb
    assert seen.any(axis=0).mean() > 0.5, seen.any(axis=0)  # most followers see it at some point
    # and only where the leader is within the light's 20 cm range
    poses = np.stack(record.poses)[:, :, :, :2]
    gap = np.linalg.norm(poses[:, :, 1:] - poses[:, :, :1], axis=-1)
    assert (gap[seen] < 0.20 + 0.04).all()


def test_thesis_preprocessing_chain(tmp_path, registry, monkeypatch):
    """Thesis 1.4: the IR sensors paired (left, front, right: max of two), turned into the perceptions of
    Table 1.1 (0 NOWHERE .. 6 CRASHED), and the motors quantised to -500, -100, 200, 300, 500 steps/s."""
    cfg = config(
        steps=300,
        figure=False,
        inputs=["ir"],
        preprocess=[{"plugin": "pairing"}, {"plugin": "perception"}],
        postprocess=[{"plugin": "motor_quantise"}],
    )
    cfg.controller = {
        "plugin": "braitenberg",
        "weights_left": [0.2, -0.5, 0.4],
        "weights_right": [-0.2, 0.5, -0.4],
        "input_scale": 6.0,
    }
    record = Recorder(monkeypatch)
    assert run(cfg, tmp_path, registry)["controller_inputs"] == 3
    raw = np.stack(record.raw)[:, :, 0]  # [T, B, 8] raw IR
    obs = np.stack(record.obs)  # [T, B, 3] what the controller saw
    paired = np.stack([raw[..., [5, 6]].max(-1), raw[..., [7, 0]].max(-1), raw[..., [1, 2]].max(-1)], -1)
    expected = np.searchsorted(np.array(TABLE_1_1_UPPER, dtype=float), paired, side="left")
    assert obs.shape == (300, 1, 3) and np.array_equal(obs, expected)
    states = set(np.unique(obs).astype(int))
    assert states <= set(range(len(PERCEPTIONS))) and len(states) >= 3 and 0 in states, states
    commands = np.stack(record.commands)  # [T, B, R, 2] after quantisation
    assert set(np.unique(commands)) <= {-500.0, -100.0, 200.0, 300.0, 500.0}
    assert len(set(np.unique(commands))) >= 2
    out = np.stack(record.out)[:, 0] * 1000.0  # the controller's wish, before quantisation
    levels = np.array([-500.0, -100.0, 200.0, 300.0, 500.0])
    nearest = levels[np.abs(out[..., None] - levels).argmin(-1)]
    assert np.array_equal(nearest, commands[:, 0, 0])


def test_nan_from_controller_is_a_component_error(tmp_path, registry):
    cfg = config(steps=5, figure=False)
    cfg.controller.bias = [float("nan"), 0.0]
    with pytest.raises(ComponentError, match="controller 'braitenberg' returned NaN"):
        run(cfg, tmp_path, registry)


def test_postprocess_outside_the_motor_range_is_a_config_error(tmp_path, registry):
    cfg = config(steps=5, figure=False, postprocess=[{"plugin": "motor_quantise", "levels": [-2000.0, 0.0, 2000.0]}])
    with pytest.raises(
        ConfigError,
        match=r"runner.postprocess\[0\]: gives commands up to 2000, outside the robot's "
        r"\[-1000, 1000\] steps/s",
    ):
        run(cfg, tmp_path, registry)


def test_policies_per_episode_and_per_robot(tmp_path, registry, monkeypatch):
    """One policy per episode, shared by its robots, unless ``policy: per_robot``; the controller's own
    parameters in every row unless ``params`` gives a file."""
    record = Recorder(monkeypatch)
    base = run(
        config(
            steps=40,
            figure=False,
            n_envs=2,
            n_robots=2,
            world="collective_arena",
            robot="khepera",
            controller="braitenberg_khepera",
        ),
        tmp_path / "a",
        registry,
    )
    ctrl = record.controller
    assert base["policies"] == 2 and ctrl.w.shape[0] == 4
    initial = ctrl.initial_params()
    n = ctrl.n_params
    # the controller's own parameters, from a .npy file of [n_params]: the same run
    np.save(tmp_path / "one.npy", initial)
    same = run(
        config(
            steps=40,
            figure=False,
            n_envs=2,
            n_robots=2,
            world="collective_arena",
            robot="khepera",
            controller="braitenberg_khepera",
            params=str(tmp_path / "one.npy"),
        ),
        tmp_path / "b",
        registry,
    )
    assert same == base
    # two policies, one per episode: episode 1 stands still (zero weights and bias), both its robots
    still = np.zeros(n)
    (tmp_path / "two.json").write_text(json.dumps([initial.tolist(), still.tolist()]))
    two = run(
        config(
            steps=40,
            figure=False,
            n_envs=2,
            n_robots=2,
            world="collective_arena",
            robot="khepera",
            controller="braitenberg_khepera",
            params=str(tmp_path / "two.json"),
        ),
        tmp_path / "c",
        registry,
    )
    assert two["distance_m_per_episode"][1] == 0.0 and two["distance_m_per_episode"][0] > 0.05
    assert np.array_equal(record.controller.w[2:], np.zeros_like(record.controller.w[2:]))
    # per robot: four policies, robot 1 of each episode stands still
    four = np.stack([initial, still, initial, still])
    np.save(tmp_path / "four.npy", four)
    per_robot = run(
        config(
            steps=40,
            figure=False,
            n_envs=2,
            n_robots=2,
            world="collective_arena",
            robot="khepera",
            controller="braitenberg_khepera",
            policy="per_robot",
            params=str(tmp_path / "four.npy"),
        ),
        tmp_path / "d",
        registry,
    )
    assert per_robot["policies"] == 4
    commands = np.stack(record.commands)  # [T, B, R, 2]
    assert (commands[:, :, 1] == 0).all() and (commands[:, :, 0] != 0).any()


@pytest.mark.parametrize(
    "content, message",
    [
        ("[1.0, 2.0]", r"holds parameters of shape \[1, 2\]; the controller takes 18 per policy"),
        ("[[[0.0]]]", r"holds parameters of shape \[1, 1, 1\]"),
        (json.dumps([[0.0] * 18] * 3), r"has 3 parameter rows; this run has 2 policies"),
        ("not json", "cannot read parameters from"),
    ],
)
def test_bad_params_file_is_one_line_naming_it(tmp_path, registry, content, message):
    path = tmp_path / "p.json"
    path.write_text(content)
    cfg = config(steps=5, figure=False, n_envs=2, params=str(path))
    with pytest.raises(UserError, match=message) as error:
        run(cfg, tmp_path, registry)
    assert str(path) in str(error.value) and "\n" not in str(error.value)
    assert not isinstance(error.value, ComponentError)
    with pytest.raises(UserError, match=r"runner.params: no file .*missing.npy"):
        run(config(steps=5, figure=False, params=str(tmp_path / "missing.npy")), tmp_path, registry)


def test_cli_demo_on_both_engines(cli, tmp_path):
    for engine in ("batched", "box2d"):
        result = cli(
            "experiment=demo", f"world.engine={engine}", "runner.steps=60", f"hydra.run.dir={tmp_path / engine}"
        )
        assert result.returncode == 0, result
        metrics = json.loads((tmp_path / engine / "metrics.json").read_text())
        assert metrics["engine"] == engine
        assert (tmp_path / engine / "figures" / "trajectory.png").exists()


def test_cli_bad_arena_is_one_line(cli, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("size: [1, 1]\nwalls: [[0, 0, 1]]\n")
    result = cli("experiment=demo", f"world.arena={bad}", f"hydra.run.dir={tmp_path / 'run'}")
    assert result.returncode == 2, result
    assert str(bad) in result.stderr and "walls[0]" in result.stderr and "Traceback" not in result.stderr
