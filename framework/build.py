"""The one place that turns a config node into an object.

A node names its component by registry name (``plugin: mlp``) and gives its parameters; the
parameters are checked against the component's dataclass schema (types, unknown and missing keys,
ranges declared with ``framework.schema.bounded``, the schema's ``__post_init__``) before anything is
constructed. No config string is ever imported or evaluated. What the node says is what is built: a
mapping field holds exactly the node's entries (an entry deleted with ``~key`` stays deleted), and a
value the runner derives (a controller's input size) is a constructor parameter outside the schema,
never a field a user could set and lose.

A constructor whose first parameter is ``config`` receives the validated schema instance; any other
receives one keyword argument per field. Two more things ``build`` does for every component, so that
no plugin has to:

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

from framework.errors import ComponentError, ConfigError, PluginError, UserError
from framework.registry import Component, Registry, default_registry, suggest
from framework.schema import check_bounds
from framework.seeding import component_rng

COMPONENT = "component"  # the dataclass field metadata key that marks a nested component


UNBUILT = "unbuilt"  # ... and the key marking nested nodes that are checked with their parent but built by it


def component_field(kind: str, *, built: bool = True, **field_kwargs: Any) -> Any:
    """A schema field holding nested ``kind`` node(s), checked with its parent and built by ``build``
    before the constructor runs; with ``built=False`` only checked, and handed to the constructor as
    plain nodes (a runner that builds them itself, per run and with run-time dependencies).

    ``sensors: dict[str, Any] = component_field("sensor", default_factory=lambda: {"ir": {"plugin": "ir"}})``
    """
    metadata = {**field_kwargs.pop("metadata", {}), COMPONENT: kind, UNBUILT: not built}
    return dataclasses.field(metadata=metadata, **field_kwargs)


def nested_components(schema: type | None, built_only: bool = False) -> dict[str, str]:
    """``field name -> kind`` of the schema's nested component fields (``built_only``: those ``build`` builds)."""
    if schema is None:
        return {}
    return {
        f.name: f.metadata[COMPONENT]
        for f in dataclasses.fields(schema)
        if COMPONENT in f.metadata and not (built_only and f.metadata.get(UNBUILT))
    }


def _plain(node: Any, where: str) -> dict[str, Any]:
    if isinstance(node, DictConfig):
        try:
            return OmegaConf.to_container(node, resolve=True, throw_on_missing=True)
        except OmegaConfBaseException as error:
            key = getattr(error, "full_key", "") or where
            raise ConfigError(
                f"{where}: {key} has no value; set it on the command line ({key.split('.')[-1]}=...)"
            ) from None
    if isinstance(node, Mapping):
        return dict(node)
    raise ConfigError(f"{where}: expected a mapping with a 'plugin' key, got {type(node).__name__}: {node!r}")


def _replace_mappings(base: DictConfig, params: Mapping[str, Any]) -> None:
    """Empty ``base``'s mapping fields that ``params`` gives, so that merging gives exactly ``params``' entries.

    A composed node already holds the schema's default entries, minus those the user deleted
    (``~robot.sensors.camera``); merging it into the schema again would bring the deleted ones back.
    """
    for key, value in params.items():
        if isinstance(value, Mapping) and OmegaConf.get_type(base, key) is dict:
            base[key] = {}


def schema_instance(component: Component, params: Mapping[str, Any], where: str) -> Any:
    """The component's schema (a dataclass instance) holding ``params``: types, ranges (``framework.schema``)
    and the schema's own ``__post_init__`` checks applied; a ``ConfigError`` naming the key otherwise."""
    kind_name = f"{component.kind} '{component.name}'"
    label = f"{where} ({kind_name})"
    fields = [f.name for f in dataclasses.fields(component.schema)]
    for key in params:
        if key not in fields:
            raise ConfigError(
                f"{label}: unknown parameter '{key}'; parameters: {', '.join(fields) or 'none'}.{suggest(key, fields)}"
            )
    try:
        merged = OmegaConf.structured(component.schema)
        _replace_mappings(merged, params)
        merged = OmegaConf.merge(merged, params)
        check_bounds(component.schema, OmegaConf.to_container(merged, resolve=True))
        instance = OmegaConf.to_object(merged)
    except ConfigError as error:  # a range or a schema's __post_init__: "<field>: ..."
        raise ConfigError(f"{where}.{error} ({kind_name})") from None
    except MissingMandatoryValue as error:
        raise ConfigError(f"{where}.{error.full_key}: required parameter of {kind_name} has no value") from None
    except (ValidationError, ConfigKeyError) as error:
        message = str(error.msg).splitlines()[0]
        raise ConfigError(f"{where}.{error.full_key} ({kind_name}): {message}") from None
    except OmegaConfBaseException as error:
        raise ConfigError(f"{label}: {str(error).splitlines()[0]}") from None
    return instance


def validate_params(component: Component, params: Mapping[str, Any], where: str) -> dict[str, Any]:
    """Parameters checked against the component's schema, defaults filled in, as plain data."""
    if component.schema is None:
        if params:
            raise ConfigError(
                f"{where} ({component.kind} '{component.name}') takes no parameters, got: {', '.join(params)}"
            )
        return {}
    instance = schema_instance(component, params, where)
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
    raise ConfigError(
        f"{where}: expected a component node ({{plugin: name, ...}}), a list or a mapping of them, "
        f"got {type(value).__name__}: {value!r}"
    )


def resolve(kind: str, node: Any, registry: Registry | None = None, where: str | None = None):
    """``(component, params)`` for a node, validated with its nested nodes, without constructing anything."""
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
    params = validate_params(component, params, where)
    for field_name, nested_kind in nested_components(component.schema).items():
        for path, nested in _nested_nodes(params[field_name], f"{where}.{field_name}"):
            resolve(nested_kind, nested, registry, path)
    return component, params


def _takes_config(cls: Any) -> bool:
    """Whether the constructor's first parameter is ``config``: it then receives the validated schema
    instance (nested components as keyword arguments of their field's name) instead of one keyword per field."""
    try:
        first = next(iter(inspect.signature(cls).parameters), None)
    except (TypeError, ValueError):
        return False
    return first == "config"


def _wants_rng(cls: Any) -> bool:
    try:
        return "rng" in inspect.signature(cls).parameters
    except (TypeError, ValueError):
        return False


def build(
    kind: str,
    node: Any,
    registry: Registry | None = None,
    where: str | None = None,
    seed: int | None = None,
    **deps: Any,
) -> Any:
    """Construct the component a config node names: ``cls(**validated_params, **deps)``.

    ``deps`` are run-time objects and values the caller derives (the robot, a controller's input
    size): constructor parameters that are not schema fields, so a user can neither set nor lose them.
    Nested component fields are built first (same registry, same seed); ``rng`` is passed where the
    constructor takes one (it needs ``seed``, unless the caller gives ``rng`` itself).
    """
    registry = registry or default_registry()
    where = where or kind
    component, params = resolve(kind, node, registry, where)
    clash = sorted(set(deps) & set(params))
    if clash:
        raise PluginError(
            f"{where} ({kind} '{component.name}'): {', '.join(clash)} is a field of its schema, so the "
            "config sets it, but the runner derives it too: take it as a constructor parameter outside "
            f"the schema ({component.module})"
        )
    config = component.schema(**params) if _takes_config(component.cls) else None
    nested: dict[str, Any] = {}
    for field_name, nested_kind in nested_components(component.schema, built_only=True).items():
        value = params[field_name]
        built = {
            path: build(nested_kind, node, registry, path, seed)
            for path, node in _nested_nodes(value, f"{where}.{field_name}")
        }
        if isinstance(value, Mapping) and "plugin" not in value:
            nested[field_name] = {path.rsplit(".", 1)[1]: obj for path, obj in built.items()}
        elif isinstance(value, (list, tuple)):
            nested[field_name] = list(built.values())
        else:
            nested[field_name] = next(iter(built.values()), None)
    others = dict(deps)
    if "rng" not in others and _wants_rng(component.cls):
        if seed is None:
            raise ConfigError(
                f"{where} ({kind} '{component.name}') draws random numbers: build it with a seed "
                "(RunContext.build does) or pass rng="
            )
        others["rng"] = component_rng(seed, where)
    built = (
        component.cls(config, **nested, **others)
        if config is not None
        else component.cls(**{**params, **nested}, **others)
    )
    base = registry.bases.get(kind)
    if base is not None and not isinstance(built, base):  # a factory function's product
        raise ComponentError(
            f"{where} ({kind} '{component.name}'): {component.module} built a "
            f"{type(built).__name__}, not a {base.__name__}"
        )
    return built


def require_kind(component: Any, base: type, kind: str, where: str, who: str, registry: Registry | None = None) -> None:
    """A ``ConfigError`` unless ``component`` (a built object or its class) is a ``base``: a runner's
    declared need, such as ``runner 'q_learning'`` needing an ``OnlineLearner``. It names the registered
    ``kind`` components that are one."""
    cls = component if isinstance(component, type) else type(component)
    if issubclass(cls, base):
        return
    fits = [
        c.name
        for c in (registry or default_registry()).components(kind)
        if isinstance(c.cls, type) and issubclass(c.cls, base)
    ]
    article = "an" if base.__name__[0] in "AEIOU" else "a"
    raise ConfigError(
        f"{where}: {who} needs {article} {base.__name__}; {cls.__name__} is not one"
        + (f" (choose {kind}={' or '.join(fits)})" if fits else "")
    )
