"""The ``simulate`` runner end to end, on both engines, and the CLI switch ``world.engine``."""

import json

import pytest
from omegaconf import OmegaConf

from framework.errors import UserError
from framework.pipeline import RunContext
from tests.world.conftest import CONF


def config(world="epuck_training_maze", robot="epuck", controller="braitenberg", engine="batched", **runner):
    cfg = OmegaConf.create({
        "seed": 0, "name": "test",
        "robot": OmegaConf.load(CONF / "robot" / f"{robot}.yaml"),
        "world": OmegaConf.load(CONF / "world" / f"{world}.yaml"),
        "controller": OmegaConf.load(CONF / "controller" / f"{controller}.yaml"),
        "runner": {**OmegaConf.to_container(OmegaConf.load(CONF / "runner" / "simulate.yaml")), **runner},
    })
    cfg.world.engine = engine
    return cfg


def run(cfg, out, registry):
    ctx = RunContext(cfg, out, registry)
    return ctx.build("runner", cfg.runner).run(ctx)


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


def test_collective_three_khepera_with_leader_bulb(tmp_path, registry):
    cfg = config("collective_arena", "khepera", "braitenberg_khepera", steps=50, n_robots=3, n_envs=2, figure=False)
    cfg.robot.light_bulb = [0]
    metrics = run(cfg, tmp_path, registry)
    assert metrics["robots"] == 3 and metrics["zones"] == ["home"]


def test_thesis_preprocessing_chain(tmp_path, registry):
    """Perceptions of paired sensors (3 inputs) and quantised motors, as in thesis 1.4."""
    cfg = config(steps=30, figure=False, inputs=["ir"],
                 preprocess=[{"plugin": "pairing"}, {"plugin": "perception"}],
                 postprocess=[{"plugin": "motor_quantise"}])
    cfg.controller = {"plugin": "braitenberg", "weights_left": [0.2, -0.5, 0.4], "weights_right": [-0.2, 0.5, -0.4],
                      "input_scale": 6.0}
    assert run(cfg, tmp_path, registry)["steps"] == 30


def test_nan_from_controller_is_named(tmp_path, registry):
    cfg = config(steps=5, figure=False)
    cfg.controller.bias = [float("nan"), 0.0]
    with pytest.raises(UserError, match="controller 'braitenberg'"):
        run(cfg, tmp_path, registry)


def test_cli_demo_on_both_engines(cli, tmp_path):
    for engine in ("batched", "box2d"):
        result = cli("experiment=demo", f"world.engine={engine}", "runner.steps=60",
                     f"hydra.run.dir={tmp_path / engine}")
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
