"""build(): config nodes become objects only after their schema accepts them."""

import pytest

from framework.build import build
from framework.errors import ConfigError, PluginError
from framework.registry import load_registry
from tests.conftest import FIXTURE_PLUGINS


@pytest.fixture(scope="module")
def registry():
    return load_registry([FIXTURE_PLUGINS])


def test_builds_with_defaults_and_overrides(registry):
    controller = build("controller", {"plugin": "toy_linear", "gain": 0.5}, registry=registry, n_inputs=4)
    assert (controller.gain, controller.n_inputs, controller.n_outputs, controller.n_params) == (0.5, 4, 2, 10)


def test_run_time_dependencies_are_passed_through(registry):
    controller = build("controller", {"plugin": "toy_linear"}, registry=registry, n_inputs=8)
    assert (controller.gain, controller.n_inputs) == (1.0, 8)


def test_a_derived_size_is_not_a_setting_a_user_could_set_and_lose(registry):
    """The input size comes from the robot: a config that names it is refused, not silently replaced."""
    with pytest.raises(ConfigError, match=r"controller \(controller 'toy_linear'\): unknown parameter 'n_inputs'"):
        build("controller", {"plugin": "toy_linear", "n_inputs": 8}, registry=registry, n_inputs=8)
    with pytest.raises(ConfigError, match=r"controller \(controller 'mlp'\): unknown parameter 'n_inputs'"):
        build("controller", {"plugin": "mlp", "n_inputs": 3}, n_inputs=3, n_outputs=2)


def test_a_dependency_named_like_a_schema_field_is_a_plugin_error(registry):
    with pytest.raises(PluginError, match=r"runner \(runner 'toy'\): fail_marker is a field of its schema"):
        build("runner", {"plugin": "toy"}, registry=registry, fail_marker="x")


def test_wrong_type_names_the_key(registry):
    with pytest.raises(ConfigError, match=r"controller.gain \(controller 'toy_linear'\): Value 'many'.*Float"):
        build("controller", {"plugin": "toy_linear", "gain": "many"}, registry=registry)


def test_unknown_key_suggests_the_right_one(registry):
    with pytest.raises(ConfigError, match=r"unknown parameter 'gian'.*Did you mean 'gain'"):
        build("controller", {"plugin": "toy_linear", "gian": 4}, registry=registry)


def test_missing_plugin_key(registry):
    with pytest.raises(ConfigError, match="no 'plugin' key"):
        build("controller", {"gain": 4}, registry=registry)


def test_config_strings_are_never_imported(registry):
    with pytest.raises(ConfigError, match="unknown controller 'os.system'"):
        build("controller", {"plugin": "os.system"}, registry=registry)
