"""The one place that turns a config node into an object.

A node names its component by registry name (``plugin: mlp``) and gives its parameters; the
parameters are checked against the component's dataclass schema (types, unknown and missing keys)
before anything is constructed. No config string is ever imported or evaluated.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigKeyError, MissingMandatoryValue, OmegaConfBaseException, ValidationError

from framework.errors import ConfigError, UserError
from framework.registry import Component, Registry, default_registry, suggest


def _plain(node: Any, where: str) -> dict[str, Any]:
    if isinstance(node, DictConfig):
        try:
            return OmegaConf.to_container(node, resolve=True, throw_on_missing=True)
        except OmegaConfBaseException as error:
            key = getattr(error, "full_key", "") or where
            raise ConfigError(f"{where}: {key} has no value; set it on the command line ({key.split('.')[-1]}=...)") from None
    if isinstance(node, Mapping):
        return dict(node)
    raise ConfigError(f"expected a mapping with a 'plugin' key, got {type(node).__name__}: {node!r}")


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
    return {f.name: getattr(instance, f.name) for f in dataclasses.fields(instance)}


def resolve(kind: str, node: Any, registry: Registry | None = None, where: str | None = None,
            fixed: Mapping[str, Any] | None = None):
    """``(component, params)`` for a node, validated, without constructing anything.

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
    for key, value in (fixed or {}).items():
        if key in params and params[key] != value:
            raise ConfigError(f"{where}.{key}: set to {params[key]!r}, but this experiment fixes it to {value!r}")
    fields = {f.name for f in dataclasses.fields(component.schema)} if component.schema else set()
    params.update({k: v for k, v in (fixed or {}).items() if k in fields})
    return component, validate_params(component, params, where)


def build(kind: str, node: Any, registry: Registry | None = None, where: str | None = None, **deps: Any) -> Any:
    """Construct the component a config node names: ``cls(**validated_params, **deps)``.

    ``deps`` are run-time objects and values from the caller; those named like a schema field take
    that field's place (see ``resolve``).
    """
    component, params = resolve(kind, node, registry, where, fixed=deps)
    others = {k: v for k, v in deps.items() if k not in params}
    return component.cls(**params, **others)
