"""One source for parameters: a component's schema holds every default, its constructor none."""

import dataclasses
import inspect

import pytest

MODULES = ("plugins.robots", "plugins.sensors", "plugins.controllers.braitenberg", "plugins.runners.simulate")


def components(registry):
    return [c for c in registry.components() if c.module.startswith(MODULES) and c.schema is not None]


def test_constructors_have_no_defaults_for_schema_fields(registry):
    found = components(registry)
    assert {c.kind for c in found} >= {"robot", "sensor", "preprocessor", "controller", "runner"}
    for component in found:
        parameters = inspect.signature(component.cls).parameters
        for f in dataclasses.fields(component.schema):
            assert f.name in parameters, f"{component.name}: schema field {f.name} is not a constructor parameter"
            assert parameters[f.name].default is inspect.Parameter.empty, \
                f"{component.kind} '{component.name}': {f.name} has a default in the constructor too"


@pytest.mark.parametrize("name", ["epuck", "khepera", "pioneer2"])
def test_robot_options_state_only_what_differs(name):
    from omegaconf import OmegaConf

    from tests.world.conftest import CONF

    node = OmegaConf.to_container(OmegaConf.load(CONF / "robot" / f"{name}.yaml"))
    assert node == {"defaults": [f"base_{name}", "_self_"], "plugin": name}
