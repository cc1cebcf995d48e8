"""The ``plan`` experiment end to end: the files it writes, and bad goals and maps as one-line user errors."""

import json

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from framework.config import registry_for
from framework.errors import ConfigError, UserError
from framework.pipeline import execute
from tests.conftest import ROOT, run_cli

registry_for(None)  # stores every schema as <kind>/base_<name>, which the options' defaults name


def plan_config(*overrides: str):
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose(config_name="config", overrides=["experiment=plan", *overrides])


def test_plan_writes_the_grid_the_values_and_the_path(tmp_path):
    metrics = execute(plan_config("goal=[0.85,0.15]", "planner.occupancy_weight=0"), tmp_path)
    grid, values = np.load(tmp_path / "grid.npy"), np.load(tmp_path / "values.npy")
    assert grid.dtype == bool and values.dtype == np.float64 and grid.shape == values.shape == (75, 100)
    assert grid[:25, 40:60].all() and not grid[-25:-10, 40:60].any()  # the box stands on the lower wall: row 0 is y=0
    assert np.isinf(values[grid]).all() and np.isfinite(values[~grid]).mean() > 0.95
    path = json.loads((tmp_path / "path.json").read_text())
    points = np.array(path["points"])
    np.testing.assert_allclose(points[0], [0.155, 0.155])  # the arena's start pose (15, 15) cm, its cell centre
    np.testing.assert_allclose(points[-1], [0.855, 0.155])  # the goal's cell centre
    assert points[:, 1].max() > 0.25 + 0.04  # over the box (25 cm high) and its 4 cm clearance
    # weight 0: the cost-to-go of the start is the length of the descent (the same steps, summed differently)
    assert path["length_m"] == pytest.approx(values[15, 15], rel=1e-12) == pytest.approx(metrics["path_length_m"])
    assert metrics["converged"] and metrics["sweeps"] >= 2 and 0.95 < metrics["reachable_fraction"] <= 1.0
    assert (tmp_path / "figures" / "plan.png").stat().st_size > 0 and "plan_s" in json.loads(
        (tmp_path / "timings.json").read_text()
    )


@pytest.mark.parametrize(
    "overrides, error, message",
    [
        (["goal=[0.5,0.1]"], UserError, r"^goal \[0.5, 0.1\] is in an obstacle or within the clearance \(0.04 m\)"),
        (["goal=[2,0.1]"], UserError, r"^goal \[2.0, 0.1\] is outside the map \[0.0, 0.0, 1.0, 0.75\]"),
        (["goal=[1]"], ConfigError, r"^runner.goal: a point \[x, y\] in metres, got \[1.0\] \(runner 'plan'\)$"),
    ],
)
def test_bad_goals_are_one_clear_user_error(tmp_path, overrides, error, message):
    with pytest.raises(error, match=message):
        execute(plan_config(*overrides), tmp_path)


def test_no_goal_is_refused_when_the_config_is_checked(tmp_path):
    result = run_cli("--cfg", "job", "experiment=plan", f"hydra.run.dir={tmp_path / 'run'}")
    assert result.returncode == 2 and result.stderr.strip() == (
        "error: runner.goal: none given; give one in metres, e.g. `embodied experiment=plan goal=[0.85,0.15]` "
        "(runner 'plan')"
    ), result
    assert not (tmp_path / "run").exists()


def test_a_map_naming_a_missing_image_is_the_readers_one_line(tmp_path):
    (tmp_path / "map.yaml").write_text("image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(UserError, match=r"map.yaml: image 'missing.pgm' not found \(looked for .*missing.pgm\)$"):
        execute(plan_config(f"world.arena={tmp_path / 'map.yaml'}", "world.start=random", "goal=[1,1]"), tmp_path)


def test_an_unreachable_goal_is_a_user_error_with_the_reason_in_one_line(tmp_path):
    """A UserError is what the CLI turns into exit code 2 (framework/cli.py); status.json records it as one."""
    with pytest.raises(UserError) as raised:
        execute(plan_config("goal=[0.85,0.15]", "+world.arena.walls=[[70,0,70,75]]"), tmp_path)
    assert str(raised.value) == (
        "goal [0.85, 0.15] is unreachable from the start [0.15, 0.15]: no passable cells "
        "connect them (walls, unknown cells or the clearance close every way)"
    )
    assert json.loads((tmp_path / "status.json").read_text())["user_error"] is True
