"""Routing instances over geodesic distances on the robot's map, from any state of a run (thesis ch. 3).

The task planner plans over the distances the robot will drive, not straight lines: one value-iteration
field per target (its cost-to-go from every cell, ``GeodesicFields``) gives that target's distance from
anywhere, so any state of the run becomes a ``RoutingInstance`` (``state_instance``).

A state is a position, the wastes still on the floor and a load. ``RoutingInstance`` has no initial
load and its planners assume an empty start, so a load ``l`` enters as ``l`` phantom wastes at the
start position, linked to it at no cost and to each other at no cost, and ``BIG`` added to every arc
into or out of the phantom block from a real vertex. A route that takes the phantoms first (the robot
carrying them) crosses the block's boundary once and pays ``BIG`` once; any other route enters the
block from a real vertex and leaves it again, paying at least ``2 BIG``. With ``BIG`` above the
length of any route, the best route takes the phantoms first, and its first trip then holds at most
``cap - l`` real wastes: ``check_plan`` (capacity included) judges it like any plan. The matrix stays
symmetric between wastes, so the network-flow models take it too. Routes that do not take the phantoms
first are refused (``remainder``), never executed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from framework.errors import UserError
from framework.routing import PlanError, RoutingInstance, check_route, route_cost


def cost_to_go(field, xy) -> float:
    """The field's value at ``xy`` (m); from a cell inside an obstacle's clearance, the value of the cell
    the descent enters first (``GridValueFunction.entry_cell``) plus the distance to it."""
    entry = getattr(field, "entry_cell", None)
    if entry is None:
        return float(field.value_at(xy))
    cell = entry(xy)
    if cell is None:
        return math.inf
    centre = field.geometry.centre(*cell)
    return float(field.values[cell]) + float(np.hypot(*(np.asarray(xy, dtype=np.float64)[:2] - centre)))


class GeodesicFields:
    """One converged value-iteration field per named target on ``grid`` (the robot's map)."""

    def __init__(self, planner, grid):
        self.planner, self.grid = planner, grid
        self.fields: dict[str, object] = {}
        self._first = None  # a field to replan from (``Planner.replan``: value iteration reuses its prepared grid)

    def add(self, name: str, xy) -> object:
        goal = np.asarray(xy, dtype=np.float64).reshape(1, 2)
        if self._first is not None:
            field = self.planner.replan(self._first, self.grid, goal)
        else:
            field = self._first = self.planner.plan(self.grid, goal)
        self.fields[name] = field
        return field

    def rebuild(self, grid, keep) -> None:
        """Recompute the fields of the targets named in ``keep`` (name -> position) on ``grid`` (the map with
        obstacles found since, ``plugins.waste.obstacles``); the others are dropped."""
        self.grid, self._first, self.fields = grid, None, {}
        for name, xy in keep.items():
            self.add(name, xy)

    def distance(self, xy, name: str) -> float:
        """Geodesic distance (m) from ``xy`` to target ``name``."""
        return cost_to_go(self.fields[name], xy)


@dataclass(frozen=True)
class StateInstance:
    """A state of the run as a routing instance: ``names`` maps its vertices ``w<i>``/``c<j>`` to the run's
    target names (phantoms map to None); ``big`` is the phantoms' surcharge, paid once by a valid route."""

    instance: RoutingInstance
    names: dict[str, str | None]
    phantoms: int
    big: float

    def real_cost(self, route: Sequence[str]) -> float:
        return route_cost(self.instance, route) - (self.big if self.phantoms else 0.0)

    def remainder(self, route: Sequence[str]) -> list[str]:
        """The run's target names of a route of this instance, phantoms dropped; ``PlanError`` for a route
        that does not take every phantom first (it would collect the carried load later)."""
        check_route(self.instance, list(route))
        if any(self.names[v] is None for v in route[self.phantoms :]) or any(
            self.names[v] is not None for v in route[: self.phantoms]
        ):
            raise PlanError(f"route {list(route)} does not collect the {self.phantoms} carried wastes first")
        return [self.names[v] for v in route[self.phantoms :]]

    def route_of(self, remainder: Sequence[str]) -> list[str]:
        """The instance's route for a sequence of the run's target names (the phantoms first)."""
        inverse = {name: vertex for vertex, name in self.names.items() if name is not None}
        return [f"w{i}" for i in range(self.phantoms)] + [inverse[name] for name in remainder]


def state_instance(
    fields: GeodesicFields,
    start_xy,
    load: int,
    wastes: Mapping[str, Sequence[float]],
    collectors: Mapping[str, Sequence[float]],
    cap: int,
    name: str,
) -> StateInstance:
    """The instance of being at ``start_xy`` carrying ``load`` with ``wastes`` still to collect (module
    docstring); ``UserError`` when a target cannot be reached on the map."""
    if not 0 <= load <= cap:
        raise ValueError(f"load {load} outside 0..{cap}")
    real = [*wastes, *collectors]
    points = np.array([start_xy[:2], *wastes.values(), *collectors.values()], dtype=np.float64)
    n_real = len(real)
    # geo[i, j]: from point i (0 the start, then the targets) to target j
    geo = np.array([[fields.distance(p, target) for target in real] for p in points])
    if not np.isfinite(geo).all():
        i, j = np.argwhere(~np.isfinite(geo))[0]
        raise UserError(
            f"target {real[j]} at {points[1 + j].round(2).tolist()} cannot be reached on the map from "
            f"{points[i].round(2).tolist()}: choose it in free space connected to the robot"
        )
    between = (geo[1:] + geo[1:].T) / 2  # the grid's discretisation makes it almost symmetric; the planners need it
    k = len(wastes)
    n = 1 + load + n_real
    big = (2 * (k + load) + 1) * float(max(geo.max(), 1.0)) + 1.0  # above any route's length
    d = np.zeros((n, n))
    r = 1 + load  # first real vertex
    d[r:, r:] = between
    d[0, r:] = geo[0]
    d[r:, 0] = geo[0]
    if load:
        d[1:r, r:] = geo[0] + big  # leaving the phantom block
        d[r:, 1:r] = geo[0][:, None] + big  # entering it from a real vertex
    np.fill_diagonal(d, 0.0)
    d.setflags(write=False)
    wastes_xy = tuple(tuple(map(float, start_xy[:2])) for _ in range(load)) + tuple(
        tuple(map(float, p)) for p in wastes.values()
    )
    instance = RoutingInstance(
        name=name,
        arena=tuple(float(v) for v in points.max(0)),
        start=tuple(map(float, start_xy[:2])),
        wastes=wastes_xy,
        collectors=tuple(tuple(map(float, p)) for p in collectors.values()),
        cap=int(cap),
        distance=d,
        geodesic=True,
    )
    names = {
        **{f"w{i}": None for i in range(load)},
        **{f"w{load + i}": w for i, w in enumerate(wastes)},
        **{f"c{j}": c for j, c in enumerate(collectors)},
    }
    return StateInstance(instance, names, load, big)
