"""Schemas of the keys the framework itself reads, the component schemas in Hydra's ConfigStore, and
the checks run before any job starts.

Every registered component's dataclass is stored in the ConfigStore as ``<kind>/base_<name>`` (with its
``plugin`` key), so a group option is ``defaults: [base_<name>, _self_]`` plus what differs: every field
is then overridable by its plain key, and a typo or a wrong type is a composition error. Component
nodes (``robot``, ``controller``, ...) are checked against their plugin's schema through the registry,
nested ones included; the root keys below against ``RunConfig``.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from framework.build import resolve
from framework.errors import ConfigError
from framework.registry import Registry, load_registry, suggest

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
    objective: typing.Optional[str] = None  # the metric a sweep optimises (Optuna); dotted for nested
    report: bool = False  # write report.html (framework.report) at the end of a run and of a sweep


ROOT_KEYS = tuple(f.name for f in dataclasses.fields(RunConfig))
MAX_SEED = 2**63 - 1
# A name becomes a folder name: letters (any script), digits and . _ - + = , @ only, not starting with a dot.
NAME_PATTERN = re.compile(r"[\w+=,@-][\w.+=,@-]{0,99}")


def check_name(name: object) -> str:
    """A run or sweep name that is safe as one folder name (no separators, no ``..``), or a ConfigError."""
    text = str(name)
    if not NAME_PATTERN.fullmatch(text) or ".." in text:
        raise ConfigError(
            f"name={text!r} is not a name: use up to 100 letters, digits and . _ - + = , @ "
            "(no '/', no '..', not starting with '.'); it names the run's folder"
        )
    return text


def check_root(cfg: DictConfig) -> None:
    try:
        root = {
            key: OmegaConf.to_container(cfg[key], resolve=True) if isinstance(cfg[key], DictConfig) else cfg[key]
            for key in ROOT_KEYS
            if key in cfg
        }
        checked = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(RunConfig), root))
    except OmegaConfBaseException as error:
        raise ConfigError(f"{getattr(error, 'full_key', '') or 'config'}: {getattr(error, 'msg', error)}") from None
    if not 0 <= checked.seed <= MAX_SEED:
        raise ConfigError(f"seed={checked.seed}: a seed is a whole number from 0 to {MAX_SEED}")
    check_name(checked.name)


def register_resolvers() -> None:
    """``${unique_dir:PATH}`` (cached per config, so a sweep's jobs share the folder their launcher claimed)."""
    from framework.results import claim_folder

    if not OmegaConf.has_resolver("unique_dir"):
        OmegaConf.register_new_resolver("unique_dir", lambda path: str(claim_folder(path)), use_cache=True)


def schema_node(kind: str, name: str, schema: type | None) -> type:
    """The dataclass stored as ``<kind>/base_<name>``: ``plugin: <name>`` followed by the schema's fields."""
    fields: list = [("plugin", str, field(default=name))]
    if schema is not None:
        hints = typing.get_type_hints(schema)
        for f in dataclasses.fields(schema):
            copy = field(default=f.default, default_factory=f.default_factory, metadata=f.metadata)
            fields.append((f.name, hints[f.name], copy))
    node = dataclasses.make_dataclass(schema.__name__ if schema else f"{name}_node", fields, kw_only=True)
    node.__module__ = schema.__module__ if schema else __name__
    return node


def store_schemas(registry: Registry) -> None:
    """Put every component's schema into Hydra's ConfigStore as ``<kind>/base_<name>``."""
    from hydra.core.config_store import ConfigStore

    store = ConfigStore.instance()
    for component in registry.components():
        name = f"base_{component.name}"
        try:
            store.store(
                group=component.kind,
                name=name,
                provider=component.distribution,
                node=schema_node(component.kind, component.name, component.schema),
            )
        except OmegaConfBaseException:  # a field type OmegaConf cannot hold: store the defaults untyped
            untyped = {
                "plugin": component.name,
                **{n: (None if d is dataclasses.MISSING else d) for n, _, d in component.parameters()},
            }
            store.store(group=component.kind, name=name, node=untyped, provider=component.distribution)


_REGISTRIES: dict[tuple[tuple[str, ...], bool], Registry] = {}


def registry_for(cfg: DictConfig | None = None, paths: typing.Sequence[str] = (), strict: bool = False) -> Registry:
    """The registry with the config's (or the given) local plugin folders loaded, once per process; its
    schemas are stored in the ConfigStore for the compositions that follow."""
    if cfg is not None:
        paths, strict = cfg.plugins.paths, cfg.plugins.strict
    paths = tuple(str(Path(p).expanduser().resolve()) for p in paths)
    key = (paths, bool(strict))
    if key not in _REGISTRIES:
        _REGISTRIES[key] = load_registry(paths, strict=key[1])
        store_schemas(_REGISTRIES[key])
    return _REGISTRIES[key]


def experiment_names() -> list[str]:
    """The experiments on Hydra's search path (conf/experiment and plugin packages)."""
    from hydra.core.global_hydra import GlobalHydra

    if not GlobalHydra.instance().is_initialized():
        return []
    return sorted(GlobalHydra.instance().config_loader().get_group_options("experiment"))


def check_components(cfg: DictConfig) -> None:
    """Every component node of the config against its plugin's schema, then the objective against the
    runner's metrics."""
    registry = registry_for(cfg)
    for key, kind in ROLE_KINDS.items():
        node = cfg.get(key)
        if node is not None:
            resolve(kind, node, registry, where=key)
    check_objective(cfg, registry)


def check_objective(cfg: DictConfig, registry: Registry) -> None:
    """``objective=`` names a metric the runner declares (``Runner.metric_names``; the first part of a
    dotted name), or a ConfigError listing them; a runner that declares none is not checked."""
    objective, runner = cfg.get("objective"), cfg.get("runner")
    if objective is None or runner is None:
        return
    plugin = str(runner.plugin)
    names = registry.get("runner", plugin).cls.metric_names
    if names is not None and not any(fnmatch.fnmatchcase(str(objective).split(".")[0], n) for n in names):
        raise ConfigError(
            f"objective={objective}: runner '{plugin}' has no such metric (its metrics: {', '.join(names)})."
            f"{suggest(str(objective), list(names))}"
        )


def check_run_config(cfg: DictConfig) -> None:
    """Fail fast, before anything is built: root keys, a runner, then every component node."""
    check_root(cfg)
    if cfg.get("runner") is None:
        names = ", ".join(experiment_names()) or "none found"
        raise ConfigError(
            f"nothing to run: choose an experiment with `embodied experiment=NAME` (experiments: {names})"
        )
    check_components(cfg)
