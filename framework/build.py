"""The one place that turns a config node into an object.

A node names its component by registry name (``plugin: mlp``) and gives its parameters; the
parameters are checked against the component's dataclass schema (types, unknown and missing keys)
before anything is constructed. No config string is ever imported or evaluated.

Two things ``build`` does for every component, so that no plugin has to:

- **Nested components.** A schema field declared with ``component_field(kind, ...)`` holds a node, a
  list of nodes or a mapping ``name -> node`` (``None`` entries are left out). Each is checked with its
  parent and built through the same registry, at the config path ``<where>.<field>[.<name>|[<i>]]``;
  the constructor receives the built objects.
- **Seeded randomness.** A constructor with a parameter named ``rng`` receives the generator spawned
  from the run's seed by the component's config path (``framework.seeding.component_rng``), so the
  planner at ``task_planner.inner`` draws the same numbers whatever else the run contains.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import ConfigKeyError, MissingMandatoryValue, OmegaConfBaseException, ValidationError

from framework.errors import ConfigError, UserError
from framework.registry import Component, Registry, default_registry, suggest
from framework.seeding import component_rng

COMPONENT = "component"  # the dataclass field metadata key that marks a nested component


def component_field(kind: str, **field_kwargs: Any) -> Any:
    """A schema field holding nested ``kind`` node(s), built by ``build`` before the constructor runs.

    ``sensors: dict[str, Any] = component_field("sensor", default_factory=lambda: {"ir": {"plugin": "ir"}})``
    """
    metadata = {**field_kwargs.pop("metadata", {}), COMPONENT: kind}
    return dataclasses.field(metadata=metadata, **field_kwargs)


def nested_components(schema: type | None) -> dict[str, str]:
    """``field name -> kind`` of the schema's nested component fields."""
    if schema is None:
        return {}
    return {f.name: f.metadata[COMPONENT] for f in dataclasses.fields(schema) if COMPONENT in f.metadata}


def _plain(node: Any, where: str) -> dict[str, Any]:
    if isinstance(node, DictConfig):
        try:
            return OmegaConf.to_container(node, resolve=True, throw_on_missing=True)
        except OmegaConfBaseException as error:
            key = getattr(error, "full_key", "") or where
            raise ConfigError(f"{where}: {key} has no value; set it on the command line ({key.split('.')[-1]}=...)") from None
    if isinstance(node, Mapping):
        return dict(node)
    raise ConfigError(f"{where}: expected a mapping with a 'plugin' key, got {type(node).__name__}: {node!r}")


def validate_params(component: Component, params: Mapping[str, Any], where: str) -> dict[str, Any]:
    """Parameters checked against the component's schema, defaults filled in."""
    kind_name = f"{component.kind} '{component.name}'"
    label = f"{where} ({kind_name})"
    if component.schema is None:
        if params:
            raise ConfigError(f"{label} takes no parameters, got: {', '.join(params)}")
        return {}
    fields = [f.name for f in dataclasses.fields(component.schema)]
    for key in params:
        if key not in fields:
            raise ConfigError(
                f"{label}: unknown parameter '{key}'; parameters: {', '.join(fields) or 'none'}.{suggest(key, fields)}"
            )
    try:
        merged = OmegaConf.merge(OmegaConf.structured(component.schema), params)
        instance = OmegaConf.to_object(merged)
    except MissingMandatoryValue as error:
        raise ConfigError(f"{where}.{error.full_key}: required parameter of {kind_name} has no value") from None
    except (ValidationError, ConfigKeyError) as error:
        message = str(error.msg).splitlines()[0]
        raise ConfigError(f"{where}.{error.full_key} ({kind_name}): {message}") from None
    except OmegaConfBaseException as error:
        raise ConfigError(f"{label}: {str(error).splitlines()[0]}") from None
    values = {f.name: getattr(instance, f.name) for f in dataclasses.fields(instance)}
    for name in nested_components(component.schema):  # nested nodes stay plain data until built
        value = values[name]
        values[name] = OmegaConf.to_container(value) if isinstance(value, (DictConfig, ListConfig)) else value
    return values


def _nested_nodes(value: Any, where: str) -> list[tuple[str, Any]]:
    """``(config path, node)`` of each node in a nested component field's value."""
    if value is None:
        return []
    if isinstance(value, Mapping) and "plugin" in value:
        return [(where, value)]
    if isinstance(value, Mapping):
        return [(f"{where}.{name}", node) for name, node in value.items() if node is not None]
    if isinstance(value, (list, tuple)):
        return [(f"{where}[{i}]", node) for i, node in enumerate(value)]
    raise ConfigError(f"{where}: expected a component node ({{plugin: name, ...}}), a list or a mapping of them, "
                      f"got {type(value).__name__}: {value!r}")


def resolve(kind: str, node: Any, registry: Registry | None = None, where: str | None = None,
            fixed: Mapping[str, Any] | None = None):
    """``(component, params)`` for a node, validated with its nested nodes, without constructing anything.

    ``fixed`` are values the caller decides (a controller's input size comes from the robot): they
    fill the schema's fields of the same name, and a node that sets one differently is an error.
    """
    registry = registry or default_registry()
    where = where or kind
    params = _plain(node, where)
    name = params.pop("plugin", None)
    if name is None:
        raise ConfigError(f"{where}: no 'plugin' key naming the {kind} (see `embodied plugins --kind {kind}`)")
    try:
        component = registry.get(kind, str(name))
    except UserError as error:
        raise ConfigError(f"{where}.plugin: {error}") from None
    defaults = {name: default for name, _, default in component.parameters()}
    for key, value in (fixed or {}).items():
        # The composed node carries the schema's default for every field (its base config), so only a
        # value that differs from both the default and the fixed one was set by someone on purpose.
        if key in params and params[key] != value and params[key] != defaults.get(key, dataclasses.MISSING):
            raise ConfigError(f"{where}.{key}: set to {params[key]!r}, but this experiment fixes it to {value!r}")
    fields = {f.name for f in dataclasses.fields(component.schema)} if component.schema else set()
    params.update({k: v for k, v in (fixed or {}).items() if k in fields})
    params = validate_params(component, params, where)
    for field_name, nested_kind in nested_components(component.schema).items():
        for path, nested in _nested_nodes(params[field_name], f"{where}.{field_name}"):
            resolve(nested_kind, nested, registry, path)
    return component, params


def _wants_rng(cls: Any) -> bool:
    try:
        return "rng" in inspect.signature(cls).parameters
    except (TypeError, ValueError):
        return False


def build(kind: str, node: Any, registry: Registry | None = None, where: str | None = None,
          seed: int | None = None, **deps: Any) -> Any:
    """Construct the component a config node names: ``cls(**validated_params, **deps)``.

    ``deps`` are run-time objects and values from the caller; those named like a schema field take
    that field's place (see ``resolve``). Nested component fields are built first (same registry,
    same seed); ``rng`` is passed where the constructor takes one (it needs ``seed``, unless the
    caller gives ``rng`` itself).
    """
    registry = registry or default_registry()
    where = where or kind
    component, params = resolve(kind, node, registry, where, fixed=deps)
    for field_name, nested_kind in nested_components(component.schema).items():
        value = params[field_name]
        built = {path: build(nested_kind, nested, registry, path, seed)
                 for path, nested in _nested_nodes(value, f"{where}.{field_name}")}
        if isinstance(value, Mapping) and "plugin" not in value:
            params[field_name] = {path.rsplit(".", 1)[1]: obj for path, obj in built.items()}
        elif isinstance(value, (list, tuple)):
            params[field_name] = list(built.values())
        else:
            params[field_name] = next(iter(built.values()), None)
    others = {k: v for k, v in deps.items() if k not in params}
    if "rng" not in others and _wants_rng(component.cls):
        if seed is None:
            raise ConfigError(f"{where} ({kind} '{component.name}') draws random numbers: build it with a seed "
                              "(RunContext.build does) or pass rng=")
        others["rng"] = component_rng(seed, where)
    return component.cls(**params, **others)
