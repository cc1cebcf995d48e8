"""The layered agent as config (thesis Fig. 2.1): a list of layer nodes, highest priority first; the
first layer that proposes a command drives (``framework.interfaces.Agent``).

A layer's constructor names the run-time objects it needs, and ``build_agent`` passes just those of
the ones the runner offers (``robot``, ``build``, ``planner``, ``grid``, ``route``): a third-party layer
declares ``def __init__(self, *, gain, robot)`` and gets the robot. ``Halt`` ends a stack, so that the
agent stands still when every layer above defers.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import Agent, Layer


@dataclass
class HaltConfig:
    pass


class Halt(Layer):
    """Stand still: the bottom of a stack, acting when every layer above defers."""

    def propose(self, observation: Mapping[str, Any]) -> np.ndarray:
        return np.zeros(2)


def build_agent(ctx: Any, nodes: Sequence[Any], where: str, **offered: Any) -> Agent:
    """An ``Agent`` of the layer ``nodes`` (kind ``layer``), built by ``ctx.build`` at ``<where>[i]``; each
    layer gets those of the ``offered`` objects (and ``build``, ``config_path``) that its constructor names."""
    if nodes is None or len(nodes) == 0:
        raise ConfigError(
            f"{where}: an agent needs at least one layer, e.g. [{{plugin: follow_plan}}, {{plugin: halt}}]"
        )
    layers = []
    for i, node in enumerate(nodes):
        path = f"{where}[{i}]"
        name = node.get("plugin") if isinstance(node, Mapping) else None
        if name is None:
            raise ConfigError(f"{path}: a layer is a mapping with a 'plugin' key, got {node!r}")
        wanted = inspect.signature(ctx.registry.get("layer", str(name)).cls).parameters
        deps = {k: v for k, v in {**offered, "build": ctx.build, "config_path": path}.items() if k in wanted}
        layer = ctx.build("layer", node, where=path, **deps)
        if not isinstance(layer, Layer):
            raise ConfigError(f"{path}: layer '{name}' built a {type(layer).__name__}, not a Layer")
        layers.append(layer)
    return Agent(layers)
