"""One source for parameters: a component's schema holds every default, its constructor none."""

import dataclasses
import inspect

import pytest

from framework.build import nested_components

MODULES = ("plugins.robots", "plugins.sensors", "plugins.controllers.braitenberg", "plugins.runners.simulate")


def components(registry):
    return [c for c in registry.components() if c.module.startswith(MODULES) and c.schema is not None]


def test_constructors_have_no_defaults_for_schema_fields(registry):
    """A constructor takes the validated schema (``config``, its nested components as keywords) or one
    keyword per field; either way no field's default is repeated in it."""
    found = components(registry)
    assert {c.kind for c in found} >= {"robot", "sensor", "preprocessor", "controller", "runner"}
    for component in found:
        parameters = inspect.signature(component.cls).parameters
        if next(iter(parameters)) == "config":
            nested = nested_components(component.schema, built_only=True)
            for name in nested:
                assert name in parameters and parameters[name].default is inspect.Parameter.empty, (
                    f"{component.kind} '{component.name}': nested {name} is not a constructor parameter without default"
                )
            repeated = [
                f.name for f in dataclasses.fields(component.schema) if f.name in parameters and f.name not in nested
            ]
            assert not repeated, f"{component.kind} '{component.name}': takes config and re-lists {repeated}"
            continue
        for f in dataclasses.fields(component.schema):
            assert f.name in parameters, f"{component.name}: schema field {f.name} is not a constructor parameter"
            assert parameters[f.name].default is inspect.Parameter.empty, (
                f"{component.kind} '{component.name}': {f.name} has a default in the constructor too"
            )


@pytest.mark.parametrize("name", ["epuck", "khepera", "pioneer2"])
def test_robot_options_state_only_what_differs(name):
    from omegaconf import OmegaConf

    from tests.world.conftest import CONF

    node = OmegaConf.to_container(OmegaConf.load(CONF / "robot" / f"{name}.yaml"))
    assert node == {"defaults": [f"base_{name}", "_self_"], "plugin": name}
