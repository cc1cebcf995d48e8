"""What the config says is what runs: a deleted entry stays deleted, the recorded config is the one built
from, and the values a runner derives are not settings a user could set and lose."""

import json

import pytest
from omegaconf import OmegaConf

from framework.build import nested_components, resolve
from framework.errors import ConfigError
from framework.registry import default_registry
from tests.conftest import run_cli


def mapping_fields():
    """``(kind, plugin, field, default)`` of every schema field whose default is a non-empty mapping."""
    out = []
    for component in default_registry().components():
        for name, _, default in component.parameters():
            if isinstance(default, dict) and default:
                out.append(
                    pytest.param(
                        component.kind, component.name, name, default, id=f"{component.kind}.{component.name}.{name}"
                    )
                )
    return out


@pytest.mark.parametrize("kind, plugin, field, default", mapping_fields())
def test_an_entry_deleted_from_a_mapping_field_stays_deleted(kind, plugin, field, default):
    """Every mapping field of every registered schema: the node as Hydra composes it after ``~key`` (the
    schema's entries less one) resolves to exactly those entries, and each nested node to its own."""
    for dropped in default:
        kept = {k: v for k, v in default.items() if k != dropped}
        try:
            _, params = resolve(kind, {"plugin": plugin, field: kept}, where=kind)
        except ConfigError as error:  # a schema may need some entry: then it says so, naming the field
            assert f"{kind}.{field}" in str(error) and "\n" not in str(error), error
            continue
        assert list(params[field]) == list(kept), f"{kind}.{field}: deleting {dropped!r} gave {list(params[field])}"


def test_there_are_mapping_fields_to_check():
    fields = {(p.values[0], p.values[2]) for p in mapping_fields()}
    assert {("robot", "sensors"), ("localizer", "measurements"), ("runner", "localizers")} <= fields


def test_nested_nodes_checked_but_built_by_their_runner_are_declared():
    evolve = default_registry().get("runner", "evolve").schema
    assert nested_components(evolve) == {"controllers": "controller", "learners": "learner", "test_world": "world"}
    assert nested_components(evolve, built_only=True) == {}


def test_a_deleted_sensor_is_not_built_and_the_recorded_config_is_the_built_one(tmp_path):
    """`~robot.sensors.camera` (the issue's case): the controller sees IR and odometry only (8 + 3 inputs,
    as with `camera=null`), and `.hydra/config.yaml` holds the sensors the robot was built with."""
    inputs = {}
    for label, override in (
        ("deleted", "~robot.sensors.camera"),
        ("null", "robot.sensors.camera=null"),
        ("kept", "runner.steps=20"),
    ):
        out = tmp_path / label
        result = run_cli("experiment=demo", override, "runner.steps=20", "runner.figure=false", f"hydra.run.dir={out}")
        assert result.returncode == 0, result
        inputs[label] = json.loads((out / "metrics.json").read_text())["controller_inputs"]
        recorded = OmegaConf.load(out / ".hydra" / "config.yaml").robot.sensors
        built = {name for name, node in recorded.items() if node is not None}
        assert built == ({"ir", "odometry"} if label != "kept" else {"ir", "camera", "odometry"})
    assert inputs == {"deleted": 8 + 3, "null": 8 + 3, "kept": 8 + 6 + 3}


def test_a_deleted_localizer_row_does_not_run(tmp_path):
    result = run_cli(
        "experiment=localization_table21",
        "~runner.localizers.mcl_landmarks",
        "~runner.starts.mcl_landmarks",
        "runner.runs=1",
        "runner.max_steps=30",
        "runner.figures=false",
        f"hydra.run.dir={tmp_path}",
    )
    assert result.returncode == 0, result
    rows = json.loads((tmp_path / "metrics.json").read_text())["error_cm"]
    recorded = OmegaConf.load(tmp_path / ".hydra" / "config.yaml").runner.localizers
    assert set(recorded) == {"mcl_no_landmarks", "ekf"}
    assert not any(row.startswith("mcl_landmarks") for row in rows) and "ekf" in rows


def test_an_explicit_input_size_is_refused_not_replaced(tmp_path):
    """The controller's input size follows from the mounted sensors; naming it is an unknown parameter
    (it used to be replaced silently when it equalled the schema's default)."""
    result = run_cli("--cfg", "job", "experiment=obstacle_avoidance_rbf", "+controller.n_inputs=3")
    assert result.returncode == 2
    assert "controller (controller 'rbf'): unknown parameter 'n_inputs'" in result.stderr
