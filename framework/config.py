"""Schemas of the keys the framework itself reads, and the checks run before any job starts.

Component nodes (``robot``, ``controller``, ...) are checked against their plugin's own dataclass
schema through the registry; the root keys below against ``RunConfig``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from framework.build import resolve
from framework.errors import ConfigError
from framework.registry import Registry, load_registry

# Root keys that hold one component node each, with the registry kind they select from.
ROLE_KINDS = {
    "robot": "robot",
    "world": "world",
    "controller": "controller",
    "learner": "learner",
    "task": "task",
    "localizer": "localizer",
    "planner": "planner",
    "task_planner": "task_planner",
    "runner": "runner",
}


@dataclass
class PluginsConfig:
    paths: list[str] = field(default_factory=list)
    strict: bool = False


@dataclass
class RunConfig:
    name: str = "run"
    seed: int = 0
    plugins: PluginsConfig = field(default_factory=PluginsConfig)


def _check_root(cfg: DictConfig) -> None:
    try:
        root = {
            key: OmegaConf.to_container(cfg[key], resolve=True) if isinstance(cfg[key], DictConfig) else cfg[key]
            for key in ("name", "seed", "plugins") if key in cfg
        }
        OmegaConf.merge(OmegaConf.structured(RunConfig), root)
    except OmegaConfBaseException as error:
        raise ConfigError(f"{getattr(error, 'full_key', '') or 'config'}: {getattr(error, 'msg', error)}") from None


_REGISTRIES: dict[tuple[tuple[str, ...], bool], Registry] = {}


def registry_for(cfg: DictConfig) -> Registry:
    """The registry with the config's local plugin folders loaded, once per process."""
    paths = tuple(str(Path(p).expanduser().resolve()) for p in cfg.plugins.paths)
    key = (paths, bool(cfg.plugins.strict))
    if key not in _REGISTRIES:
        _REGISTRIES[key] = load_registry(paths, strict=key[1])
    return _REGISTRIES[key]


def experiment_names() -> list[str]:
    """The experiments on Hydra's search path (conf/experiment and plugin packages)."""
    from hydra.core.global_hydra import GlobalHydra

    if not GlobalHydra.instance().is_initialized():
        return []
    return sorted(GlobalHydra.instance().config_loader().get_group_options("experiment"))


def check_components(cfg: DictConfig) -> None:
    """Every component node of the config against its plugin's schema."""
    registry = registry_for(cfg)
    for key, kind in ROLE_KINDS.items():
        node = cfg.get(key)
        if node is not None:
            resolve(kind, node, registry, where=key)


def check_run_config(cfg: DictConfig) -> None:
    """Fail fast, before anything is built: root keys, a runner, then every component node."""
    _check_root(cfg)
    if cfg.get("runner") is None:
        names = ", ".join(experiment_names()) or "none found"
        raise ConfigError(f"nothing to run: choose an experiment with `embodied experiment=NAME` (experiments: {names})")
    check_components(cfg)
