"""build(): config nodes become objects only after their schema accepts them."""

import pytest

from framework.build import build
from framework.errors import ConfigError
from framework.registry import load_registry
from tests.conftest import FIXTURE_PLUGINS


@pytest.fixture(scope="module")
def registry():
    return load_registry([FIXTURE_PLUGINS])


def test_builds_with_defaults_and_overrides(registry):
    controller = build("controller", {"plugin": "toy_linear", "n_inputs": 4}, registry=registry)
    assert (controller.n_inputs, controller.n_outputs, controller.n_params) == (4, 2, 10)


def test_run_time_dependencies_are_passed_through(registry):
    runner = build("runner", {"plugin": "toy"}, registry=registry, fail_marker="x")
    assert runner.fail_marker == "x"


def test_wrong_type_names_the_key(registry):
    with pytest.raises(ConfigError, match=r"controller.n_inputs \(controller 'toy_linear'\): Value 'many'.*Integer"):
        build("controller", {"plugin": "toy_linear", "n_inputs": "many"}, registry=registry)


def test_unknown_key_suggests_the_right_one(registry):
    with pytest.raises(ConfigError, match=r"unknown parameter 'n_input'.*Did you mean 'n_inputs'"):
        build("controller", {"plugin": "toy_linear", "n_input": 4}, registry=registry)


def test_missing_plugin_key(registry):
    with pytest.raises(ConfigError, match="no 'plugin' key"):
        build("controller", {"n_inputs": 4}, registry=registry)


def test_config_strings_are_never_imported(registry):
    with pytest.raises(ConfigError, match="unknown controller 'os.system'"):
        build("controller", {"plugin": "os.system"}, registry=registry)


def test_a_fixed_value_fills_its_field_and_may_not_be_contradicted(registry):
    controller = build("controller", {"plugin": "toy_linear"}, registry=registry, n_inputs=8)
    assert controller.n_inputs == 8
    assert build("controller", {"plugin": "toy_linear", "n_inputs": 8}, registry=registry, n_inputs=8).n_inputs == 8
    with pytest.raises(ConfigError, match=r"controller.n_inputs: set to 5, but this experiment fixes it to 8"):
        build("controller", {"plugin": "toy_linear", "n_inputs": 5}, registry=registry, n_inputs=8)
