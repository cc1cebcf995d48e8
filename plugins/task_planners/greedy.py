"""The greedy planner: the thesis' search order alone (also the first solution of every model)."""

from __future__ import annotations

from dataclasses import dataclass

from framework.routing import RoutingInstance
from plugins.task_planners.anytime import AnytimeRecorder
from plugins.task_planners.common import AnytimePlanner


@dataclass
class GreedyConfig:
    """The greedy planner has no parameters."""


class GreedyPlanner(AnytimePlanner):
    """Nearest waste while there is room, else nearest collector; one plan, never claimed optimal."""

    label, family = "greedy", "heuristic"

    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        return False
