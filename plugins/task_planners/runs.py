"""What the runners that plan routes share (``route``/``routing_*`` and ``waste_collection``): the configured
task planner and the metrics that say what it is."""

from __future__ import annotations

from typing import Any

from framework.errors import ConfigError
from framework.interfaces import TaskPlanner

#: The planner of a run whose config names none (the route experiment names hybrid itself).
DEFAULT_PLANNER = {"plugin": "hybrid"}


def build_planner(ctx) -> TaskPlanner:
    """The run's ``task_planner`` (default ``DEFAULT_PLANNER``), refused unless it is a ``TaskPlanner``."""
    node = ctx.cfg.get("task_planner") or DEFAULT_PLANNER
    planner = ctx.build("task_planner", node, where="task_planner")
    if not isinstance(planner, TaskPlanner):
        raise ConfigError(f"task_planner: '{node['plugin']}' is a {type(planner).__name__}, not a TaskPlanner")
    return planner


#: The keys of ``planner_metrics`` (for the runners' ``metric_names``).
PLANNER_METRICS = (
    "planner",
    "planner_family",
    "planner_formulation",
    "planner_backend",
    "planner_exact",
)


def planner_metrics(planner: TaskPlanner) -> dict[str, Any]:
    """What the planner says it is, as flat metrics (``planner`` is its label in every table)."""
    info = planner.describe()
    return {
        "planner": info["label"],
        "planner_family": info.get("family"),
        "planner_formulation": info.get("formulation"),
        "planner_backend": info.get("backend"),
        "planner_exact": bool(info.get("exact")),
    }
