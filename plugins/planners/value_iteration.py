"""Value-iteration motion planner on an occupancy grid (thesis Algorithm 6 applied as in section 2.4).

The thesis initialises the goal cells to 0 and every other cell to infinity, then repeats
``V(c) <- min over neighbours n of V(n) + P(occupied(n))``. As printed, that update is 0 on every free cell
(free cells cost nothing to enter), so it gives no gradient to descend. The cost used here keeps the
thesis' occupancy term and adds the distance: on the 8-connected grid a step costs its length in metres
(1 or sqrt 2 cells times the resolution) times ``1 + occupancy_weight * P(occupied)`` of the cell entered.
Cells at or above ``occupied_threshold``, unknown cells (with ``unknown_blocked``) and every cell within
``clearance`` of those are impassable (``plugins.planners.grid``); a diagonal step needs only its two end
cells passable. With ``occupancy_weight=0`` the converged values are the 8-connected shortest-path
distance (m) to the nearest goal, infinite where no goal can be reached.

Two implementations of the update reach the same fixed point to the last bit:

- ``fused=True``: the numba kernel (``plugins.planners.kernels``), Gauss-Seidel sweeps in four cycling
  orders; a sweep is one pass over the grid using the values already updated in it;
- ``fused=False``: plain numpy, a sweep is one synchronous update of every cell from the previous values.

Both stop at the first sweep that changes nothing (converged) or after ``budget`` sweeps. Anytime: the
values after any number of sweeps are upper bounds that only fall, and each finite one was reached
through a neighbour that is lower by at least the step's cost, so steepest descent from any cell with
a finite value strictly decreases and ends at a goal (a Gauss-Seidel sweep is worth at least a numpy one).

The robot follows the steepest descent: from its cell, the neighbour with the lowest ``V(n) + step cost``
(the greedy action of the thesis, "steepest descent in V, starting at actual robot position").
A robot whose cell is blocked (inside the clearance) first goes to the nearest cell with a finite
value within ``clearance`` + two cells, rather than fail. ``replan`` keeps the prepared grid and, when
every previous goal is still a goal, starts from the previous values (still upper bounds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.errors import UserError
from framework.interfaces import Planner, ValueFunction
from framework.schema import bounded
from framework.world.grid import OccupancyGrid
from plugins.planners.grid import GridGeometry, planning_grid
from plugins.planners.kernels import NEIGHBOURS, gauss_seidel_sweeps


@dataclass
class ValueIterationConfig:
    occupancy_weight: float = bounded(
        1.0, ge=0, lt=math.inf
    )  # cost per metre is 1 + this * P(occupied) of the cell entered
    occupied_threshold: float = bounded(
        0.5, gt=0, le=1
    )  # P(occupied) at or above which a cell is impassable (map value >= 50)
    unknown_blocked: bool = True  # unknown cells are impassable (else passable with P(occupied) 0.5)
    clearance: float = bounded(0.0, ge=0, lt=math.inf)  # m: cells this close to an impassable one are impassable too
    resolution: float = bounded(
        0.01, gt=0, lt=math.inf
    )  # m per cell where the source has no grid (an arena is rasterised)
    fused: bool = True  # numba Gauss-Seidel sweeps; false: plain numpy synchronous sweeps


@dataclass(frozen=True)
class PreparedGrid:
    """What planning on one grid needs whatever the goals: padded with a blocked ring (``kernels``)."""

    geometry: GridGeometry
    blocked: np.ndarray  # bool[H, W]
    p_occupied: np.ndarray  # float64[H, W]
    passable: np.ndarray  # bool[H+2, W+2], the ring False
    factor: np.ndarray  # float64[H+2, W+2]: cost per metre of entering each cell
    clearance: float

    @property
    def steps(self) -> tuple[float, float]:
        """Lengths (m) of a straight and a diagonal step."""
        return self.geometry.resolution, self.geometry.resolution * math.sqrt(2.0)


def step_graph(prepared: PreparedGrid):
    """The steps as a scipy sparse graph over the cells (index ``row * W + col``), reversed: an edge from the cell
    entered to the cell left, weighted by the step's cost, so that a graph search from the goals (scipy's
    ``csgraph.dijkstra(graph, indices=goals, min_only=True)``) gives every cell's cost-to-go (the planner's
    reference in the tests and the bench)."""
    from scipy.sparse import csr_matrix

    h, w = prepared.blocked.shape
    index = np.arange(h * w).reshape(h, w)
    rows, cols = np.nonzero(~prepared.blocked)
    sources, targets, weights = [], [], []
    for k, (d_row, d_col) in enumerate(NEIGHBOURS):
        step = prepared.steps[0 if k < 4 else 1]
        entered = prepared.passable[rows + 1 + d_row, cols + 1 + d_col]  # padded: the ring is not passable
        r, c = rows[entered], cols[entered]
        sources.append(index[r + d_row, c + d_col])
        targets.append(index[r, c])
        weights.append(step * prepared.factor[r + 1 + d_row, c + 1 + d_col])
    return csr_matrix(
        (np.concatenate(weights), (np.concatenate(sources), np.concatenate(targets))), shape=(h * w, h * w)
    )


def numpy_sweeps(
    values: np.ndarray, passable: np.ndarray, factor: np.ndarray, straight: float, diagonal: float, budget: int
) -> tuple[int, bool]:
    """Synchronous Bellman updates of the padded ``values`` in place, as ``kernels.gauss_seidel_sweeps``
    takes them; returns ``(sweeps, converged)``."""
    h, w = values.shape
    inside = passable[1:-1, 1:-1]
    sweeps = 0
    while budget < 0 or sweeps < budget:
        sweeps += 1
        centre = values[1:-1, 1:-1]
        best = centre.copy()
        for k, (d_row, d_col) in enumerate(NEIGHBOURS):
            window = (slice(1 + d_row, h - 1 + d_row), slice(1 + d_col, w - 1 + d_col))
            step = straight if k < 4 else diagonal
            candidate = np.where(passable[window], values[window] + step * factor[window], np.inf)
            np.minimum(best, candidate, out=best)
        improved = inside & (best < centre)
        if not improved.any():
            return sweeps, True
        centre[improved] = best[improved]
    return sweeps, False


class GridValueFunction(ValueFunction):
    """Cost-to-go (m, weighted by occupancy) to the nearest goal over a grid, and its steepest descent.

    ``values float64[H, W]`` (inf where unreachable or blocked), ``blocked bool[H, W]``, ``resolution`` (m),
    ``origin (x0, y0)``, ``sweeps`` done, ``converged``; ``goal_cells int[G, 2]`` (row, col).
    """

    def __init__(
        self, prepared: PreparedGrid, padded_values: np.ndarray, goal_cells: np.ndarray, sweeps: int, converged: bool
    ):
        self.prepared, self.padded_values = prepared, padded_values
        self.values = padded_values[1:-1, 1:-1]
        self.blocked = prepared.blocked
        self.geometry = prepared.geometry
        self.resolution, self.origin = prepared.geometry.resolution, prepared.geometry.origin
        self.goal_cells, self.sweeps, self.converged = goal_cells, int(sweeps), bool(converged)

    def value_at(self, xy) -> float:
        """Cost-to-go (m) of the cell containing ``xy``; inf outside the grid or where unreachable."""
        row, col = self.geometry.cell_of(np.asarray(xy, dtype=np.float64)[:2])
        return float(self.values[row, col]) if self.geometry.contains(row, col) else math.inf

    def entry_cell(self, xy) -> tuple[int, int] | None:
        """The cell descent starts from: the one containing ``xy``, or, if that one is blocked, the nearest
        cell with a finite value within ``clearance`` + two cells; None outside the grid or if there is none."""
        row, col = (int(i) for i in self.geometry.cell_of(np.asarray(xy, dtype=np.float64)[:2]))
        if not self.geometry.contains(row, col):
            return None
        if not self.blocked[row, col]:
            return row, col
        reach = self.prepared.clearance + 2 * self.resolution
        k = math.ceil(reach / self.resolution)
        r0, c0 = max(row - k, 0), max(col - k, 0)
        window = self.values[r0 : row + k + 1, c0 : col + k + 1]
        rows, cols = np.nonzero(np.isfinite(window))
        distance = np.hypot(rows + r0 - row, cols + c0 - col) * self.resolution
        near = distance <= reach
        if not near.any():
            return None
        best = np.flatnonzero(near)[np.argmin(distance[near])]
        return int(rows[best] + r0), int(cols[best] + c0)

    def next_cell(self, row: int, col: int) -> tuple[int, int] | None:
        """The neighbour of a cell with the lowest ``V(n) + step cost``; None at a goal or where unreachable."""
        here = self.values[row, col]
        if here == 0.0 or not math.isfinite(here):
            return None
        values, passable, factor = self.padded_values, self.prepared.passable, self.prepared.factor
        straight, diagonal = self.prepared.steps
        best, best_cell = math.inf, None
        for k, (d_row, d_col) in enumerate(NEIGHBOURS):
            r, c = row + 1 + d_row, col + 1 + d_col  # padded indices
            if passable[r, c]:
                candidate = values[r, c] + (straight if k < 4 else diagonal) * factor[r, c]
                if candidate < best:
                    best, best_cell = candidate, (r - 1, c - 1)
        return best_cell

    def next_waypoint(self, pose) -> np.ndarray | None:
        """Centre of the next cell of the descent from ``pose`` (m; x, y[, theta]); None at a goal or unreachable."""
        cell = self.entry_cell(pose)
        if cell is None:
            return None
        row, col = (int(i) for i in self.geometry.cell_of(np.asarray(pose, dtype=np.float64)[:2]))
        if cell != (row, col):  # blocked: head for the nearest reachable cell first
            return self.geometry.centre(*cell)
        following = self.next_cell(row, col)
        return None if following is None else self.geometry.centre(*following)

    def path(self, start_xy, max_points: int | None = None) -> np.ndarray:
        """Centres ``[N, 2]`` (m) of the cells of the descent from ``start_xy`` to a goal, the start's cell first
        (then the entry cell, if the start's is blocked); ``[0, 2]`` if no goal is reachable from there.
        ``max_points`` keeps only the first points."""
        cell = self.entry_cell(start_xy)
        if cell is None or not math.isfinite(self.values[cell]):
            return np.zeros((0, 2))
        start = tuple(int(i) for i in self.geometry.cell_of(np.asarray(start_xy, dtype=np.float64)[:2]))
        cells = [start] if start != cell else []
        limit = math.inf if max_points is None else max_points
        while cell is not None and len(cells) < limit:
            cells.append(cell)
            cell = self.next_cell(*cell)
        rows, cols = np.array(cells, dtype=np.int64).reshape(-1, 2).T
        return self.geometry.centre(rows, cols).reshape(-1, 2)


def path_length(points: np.ndarray) -> float:
    """Length (m) of the polyline through ``points[N, 2]``."""
    return float(np.hypot(*np.diff(points, axis=0).T).sum()) if len(points) > 1 else 0.0


class ValueIterationPlanner(Planner):
    """Value iteration on an occupancy grid to the nearest of several goals (module docstring)."""

    def __init__(self, config: ValueIterationConfig):
        c = self.config = config
        self.occupancy_weight, self.occupied_threshold = float(c.occupancy_weight), float(c.occupied_threshold)
        self.unknown_blocked, self.clearance = bool(c.unknown_blocked), float(c.clearance)
        self.resolution, self.fused = float(c.resolution), bool(c.fused)

    def prepare(self, grid: Any) -> PreparedGrid:
        """The planning grid of an ``OccupancyGrid``, an ``Arena`` or a world (its arena), padded for the sweeps."""
        source = grid.arena if hasattr(grid, "arena") else grid
        blocked, p_occupied, geometry = planning_grid(
            source,
            resolution=self.resolution,
            clearance=self.clearance,
            occupied_threshold=self.occupied_threshold,
            unknown_blocked=self.unknown_blocked,
        )
        if blocked.all():
            where = source.source if isinstance(source, OccupancyGrid) else getattr(source, "source", "the map")
            raise UserError(
                f"{where}: no passable cell: all {blocked.shape[0]} x {blocked.shape[1]} cells are "
                f"occupied, unknown{'' if self.unknown_blocked else ' (and not blocked)'} or within the "
                f"clearance {self.clearance:g} m of an obstacle"
            )
        passable = np.pad(~blocked, 1, constant_values=False)
        factor = np.pad(1.0 + self.occupancy_weight * p_occupied, 1, constant_values=1.0)
        return PreparedGrid(geometry, blocked, p_occupied, passable, factor, self.clearance)

    def goal_cells(self, prepared: PreparedGrid, goals: Any) -> np.ndarray:
        """``int[G, 2]`` (row, col) of the goals; a goal outside the grid or on a blocked cell is a ``UserError``."""
        goals = np.asarray(goals, dtype=np.float64)
        if goals.ndim == 1:
            goals = goals[None, :]
        if goals.ndim != 2 or goals.shape[1] < 2 or len(goals) == 0 or not np.isfinite(goals[:, :2]).all():
            raise UserError(f"goals must be finite points [[x, y], ...] (m), got {np.asarray(goals).tolist()!r}")
        rows, cols = prepared.geometry.cell_of(goals[:, :2])
        for goal, row, col in zip(goals[:, :2].round(4).tolist(), rows, cols):
            if not prepared.geometry.contains(row, col):
                bounds = [round(b, 4) for b in prepared.geometry.bounds]
                raise UserError(f"goal {goal} is outside the map {bounds} (x0, y0, x1, y1; m)")
            if prepared.blocked[row, col]:
                raise UserError(
                    f"goal {goal} is in an obstacle or within the clearance ({prepared.clearance:g} m) of one "
                    f"(cell row {row}, col {col} is impassable); choose a goal in free space"
                )
        return np.stack([rows, cols], axis=1)

    def sweep(self, prepared: PreparedGrid, values: np.ndarray, budget: int | None) -> tuple[int, bool]:
        if budget is not None and (isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 0):
            raise UserError(f"budget must be a whole number of sweeps >= 0 or None (converge), got {budget!r}")
        cap = -1 if budget is None else int(budget)
        straight, diagonal = prepared.steps
        if self.fused:
            sweeps, converged = gauss_seidel_sweeps(
                values, prepared.passable, prepared.factor, straight, diagonal, cap, 0
            )
        else:
            sweeps, converged = numpy_sweeps(values, prepared.passable, prepared.factor, straight, diagonal, cap)
        return int(sweeps), bool(converged)

    def solve(
        self, prepared: PreparedGrid, cells: np.ndarray, budget: int | None, start: np.ndarray | None = None
    ) -> GridValueFunction:
        """Sweep to the goal ``cells`` from ``start`` values (padded, upper bounds of the answer) or from the
        thesis' initialisation (0 at the goals, inf elsewhere)."""
        values = np.full(prepared.passable.shape, np.inf) if start is None else start.copy()
        values[cells[:, 0] + 1, cells[:, 1] + 1] = 0.0
        sweeps, converged = self.sweep(prepared, values, budget)
        return GridValueFunction(prepared, values, cells, sweeps, converged)

    def plan(self, grid: Any, goals: np.ndarray, budget: int | None = None) -> GridValueFunction:
        """Values for ``goals[G, 2]`` (m) on ``grid`` (an ``OccupancyGrid``, ``Arena`` or world) after at most
        ``budget`` sweeps (None: until converged)."""
        prepared = self.prepare(grid)
        return self.solve(prepared, self.goal_cells(prepared, goals), budget)

    def replan(
        self, previous: GridValueFunction, grid: Any, goals: np.ndarray, budget: int | None = None
    ) -> GridValueFunction:
        """Values for new ``goals`` on ``previous``'s grid: its prepared grid is reused, and its values too
        when every previous goal is still a goal (then they remain upper bounds, and fewer sweeps remain)."""
        prepared = previous.prepared
        cells = self.goal_cells(prepared, goals)
        kept = {tuple(c) for c in cells.tolist()} >= {tuple(c) for c in previous.goal_cells.tolist()}
        return self.solve(prepared, cells, budget, start=previous.padded_values if kept else None)
