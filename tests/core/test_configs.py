"""Every config group option and every experiment composes, and its component nodes pass their schemas."""

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from framework.config import ROLE_KINDS, check_components, check_run_config
from tests.conftest import ROOT

CONF = ROOT / "conf"
# Values an experiment leaves for the user to give (`???`), filled here as a user would.
USER_VALUES = {"instance": str(CONF / "instances" / "fig3_1.json")}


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


@pytest.mark.parametrize("experiment", options("experiment"))
def test_experiment_composes_and_validates(experiment):
    cfg = composed([f"experiment={experiment}"])
    assert cfg.get("runner") is not None, f"experiment {experiment} selects no runner"
    assert cfg.name != "run", f"experiment {experiment} does not set its name"
    check_run_config(cfg)


@pytest.mark.parametrize(
    "group, option", [(group, option) for group in ROLE_KINDS for option in options(group)]
)
def test_group_option_names_a_registered_component_with_valid_parameters(group, option):
    cfg = composed([f"{group}={option}"])
    assert cfg[group].plugin, f"conf/{group}/{option}.yaml names no plugin"
    check_components(cfg)
