"""The ``localization_table21`` experiment (thesis Table 2.1) on a reduced budget: 1 run of the Fig. 2.6
route there and back, every filter started at the known pose (tracking: the cheap protocol, a few
hundred particles once KLD-sampling has shrunk the set). The thesis' ordering must hold: dead reckoning >
MCL without landmarks > MCL with landmarks. The unknown-start rows (the thesis' protocol for MCL with
landmarks) need 30000 particles for hundreds of steps; the full experiment (30 runs, both protocols)
reports them, not re-run here."""

import json

import pytest
from hydra import compose, initialize_config_dir

from framework.config import registry_for
from framework.errors import ConfigError
from framework.pipeline import RunContext
from tests.conftest import ROOT

REGISTRY = registry_for(None)  # also stores every schema as <kind>/base_<name> for the composition
REDUCED = [
    "experiment=localization_table21",
    "runner.runs=1",
    "runner.starts.mcl_no_landmarks=[known]",
    "runner.starts.mcl_landmarks=[known]",
    "runner.localizers.mcl_landmarks.particles=2000",
]  # the 30000 are for the global start only


def run_table21(tmp_path, overrides):
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="config", overrides=overrides)
    ctx = RunContext(cfg, tmp_path, REGISTRY)
    return ctx.build("runner", cfg.runner, where="runner").run(ctx)


def test_reduced_table21_keeps_the_thesis_ordering(tmp_path):
    metrics = run_table21(tmp_path, [*REDUCED, "runner.cloud_steps=20"])
    errors = metrics["error_cm"]
    assert set(errors) == {"dead_reckoning", "mcl_no_landmarks", "mcl_landmarks", "ekf"}
    # the rows ran on the map the robot built first (map_localization_arena's walk: 0.996 / 0.902 measured, the
    # same map.pgm as that experiment's), and again on the true arena
    assert set(metrics["error_cm_true_map"]) == {"mcl_no_landmarks", "mcl_landmarks", "ekf"}
    assert metrics["mapping_precision"] > 0.95 and metrics["mapping_recall"] > 0.85
    assert (tmp_path / "map.yaml").exists() and (tmp_path / "map.pgm").exists()
    assert metrics["route_completed"] == 1 and metrics["recoveries"] == 0
    # The ordering is the claim reproduced, with a 20 % margin between neighbours: in the full experiment
    # (30 runs, runs.json) every single run kept it with room (dead reckoning / bumper-only MCL >= 1.29,
    # bumper-only MCL / tracking MCL with landmarks >= 8.5), so one run of another seed should keep it and
    # a broken estimator will not.
    assert errors["mcl_landmarks"] * 1.2 < errors["mcl_no_landmarks"]
    assert errors["mcl_no_landmarks"] * 1.2 < errors["dead_reckoning"]
    # the EKF tracks from the known start with every landmark sighting: well under a centimetre
    assert errors["ekf"] < 1.0
    table = (tmp_path / "table.md").read_text()
    assert "| Dead reckoning | known | 4.9 |" in table and "| MCL (3 landmarks) | known | 1.43 |" in table
    assert "ordering (Dead reckoning > MCL (no landmarks) > MCL (3 landmarks)) holds" in table
    assert (tmp_path / "figures" / "particles.png").stat().st_size > 10_000
    assert (tmp_path / "figures" / "trajectory.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "timings.json").read_text())["seconds"] > 0
    per_run = json.loads((tmp_path / "runs.json").read_text())
    assert set(per_run) == set(errors) | {f"{row}_true_map" for row in metrics["error_cm_true_map"]}
    assert per_run["dead_reckoning"] == [errors["dead_reckoning"]]
    assert "ours, on the true arena (cm)" in table and "`robot.sensors.odometry`: diameter_mismatch 0.004" in table


def test_an_unknown_start_protocol_is_one_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="runner.starts.ekf"):
        run_table21(tmp_path, [*REDUCED, "runner.starts.ekf=[tracking]"])
