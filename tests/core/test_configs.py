"""Every config group option and experiment composes; each component's dataclass is the one source of its
parameters: its group option exposes exactly the schema's fields, with the schema's defaults."""

import dataclasses

import pytest
import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from framework.config import ROLE_KINDS, check_components, check_run_config, registry_for
from tests.conftest import ROOT

CONF = ROOT / "conf"
# Values an experiment leaves for the user to give (`???`), filled here as a user would.
USER_VALUES = {"instance": str(CONF / "instances" / "fig3_1.json"), "goal": "[0.85,0.15]"}
# Group options that leave a value for the user to give, with the value a user would give.
OPTION_VALUES = {
    ("runner", "plan"): ["runner.goal=[0.85,0.15]"],
    ("runner", "route"): [f"runner.instance={USER_VALUES['instance']}"],
}
REGISTRY = registry_for(None)  # also stores every schema as <kind>/base_<name> in the ConfigStore


def options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


def composed(overrides: list[str]):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="config", overrides=overrides)
    missing = [key for key in OmegaConf.missing_keys(cfg) if key.split(".")[-1] in USER_VALUES]
    if missing:
        given = [f"{key}={USER_VALUES[key.split('.')[-1]]}" for key in missing]
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            cfg = compose(config_name="config", overrides=[*overrides, *given])
    return cfg


def schema_defaults(component) -> dict:
    return {"plugin": component.name, **{name: default for name, _, default in component.parameters()}}


@pytest.mark.parametrize("experiment", options("experiment"))
def test_experiment_composes_and_validates(experiment):
    cfg = composed([f"experiment={experiment}"])
    assert cfg.get("runner") is not None, f"experiment {experiment} selects no runner"
    assert cfg.name != "run", f"experiment {experiment} does not set its name"
    check_run_config(cfg)


@pytest.mark.parametrize("component", REGISTRY.components(), ids=lambda c: f"{c.kind}-{c.name}")
def test_every_component_is_composable_from_its_schema_alone(component):
    """`<kind>=base_<name>` gives exactly the schema's fields and defaults (nothing lives elsewhere)."""
    from hydra.core.config_store import ConfigStore

    stored = ConfigStore.instance().load(f"{component.kind}/base_{component.name}.yaml").node
    node = OmegaConf.to_container(stored)
    assert node == schema_defaults(component)
    assert (
        list(node) == ["plugin", *(f.name for f in dataclasses.fields(component.schema or object))]
        if component.schema
        else list(node) == ["plugin"]
    )
    if component.kind in ROLE_KINDS:
        cfg = composed([f"{component.kind}=base_{component.name}"])
        assert OmegaConf.to_container(cfg[component.kind]) == schema_defaults(component)


@pytest.mark.parametrize("group, option", [(g, o) for g in ROLE_KINDS for o in options(g)])
def test_group_option_is_its_schema_plus_only_what_differs(group, option):
    raw = yaml.safe_load((CONF / group / f"{option}.yaml").read_text()) or {}
    first = raw.get("defaults", [None])[0]
    assert first is not None and (first.startswith("base_") or first in options(group)), (
        f"conf/{group}/{option}.yaml does not start from its schema (or from another option of its group)"
    )
    cfg = composed([f"{group}={option}", *OPTION_VALUES.get((group, option), [])])
    node = OmegaConf.to_container(cfg[group], resolve=True)
    component = REGISTRY.get(group, node["plugin"])
    defaults = schema_defaults(component)
    assert list(node) == list(defaults), f"conf/{group}/{option}.yaml exposes other keys than its schema"
    base = (
        composed([f"{group}={first}", *OPTION_VALUES.get((group, first), [])])[group]
        if not first.startswith("base_")
        else defaults
    )
    same = [k for k, v in raw.items() if k not in ("defaults", "plugin") and base.get(k) == v]
    assert not same, f"conf/{group}/{option}.yaml repeats what it starts from: {same}"
    check_components(cfg)


def test_a_field_no_yaml_names_is_overridable_by_its_plain_key():
    cfg = composed(["experiment=demo", "robot.axle=0.05", "runner.gif_every=7"])
    assert cfg.robot.axle == 0.05 and cfg.runner.gif_every == 7
    assert "axle" not in yaml.safe_load((CONF / "robot" / "epuck.yaml").read_text())


@pytest.mark.parametrize(
    "override, message",
    [
        ("robot.axl=0.05", "Could not override 'robot.axl'"),
        ("robot.axle=wide", "Error merging override robot.axle=wide"),
    ],
)
def test_a_typo_or_a_wrong_type_fails_at_composition(override, message):
    with pytest.raises(Exception, match=message):
        composed(["experiment=demo", override])
