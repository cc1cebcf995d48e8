"""The value-iteration planner: its grid (inflation, occupancy), its values against scipy's Dijkstra, the numba
and numpy sweeps against each other, anytime budgets, descent, replanning and bad input."""

import math

import numpy as np
import pytest
from scipy.sparse import csgraph

from framework.build import resolve
from framework.errors import ConfigError, UserError
from framework.testing import check_planner
from framework.world.arena import arena_from_mapping
from framework.world.grid import OccupancyGrid, write_map
from plugins.planners.grid import inflate, planning_grid
from plugins.planners.value_iteration import (
    ValueIterationConfig,
    ValueIterationPlanner,
    path_length,
    step_graph,
)
from tests.fixtures.conformance_toys import corridor_grid

RES = 0.05


def planner(**changes) -> ValueIterationPlanner:
    params = {
        "occupancy_weight": 0.0,
        "occupied_threshold": 0.5,
        "unknown_blocked": True,
        "clearance": 0.0,
        "resolution": RES,
        "fused": True,
    }
    return ValueIterationPlanner(ValueIterationConfig(**{**params, **changes}))


def random_map(seed: int, shape=(30, 40), walls=0.25) -> OccupancyGrid:
    """Random walls, unknown cells and uncertain (``mode: scale``) free cells: a map with walled-off pockets."""
    rng = np.random.default_rng(seed)
    values = rng.integers(0, 45, size=shape).astype(np.int8)
    values[rng.random(shape) < walls] = 100
    values[rng.random(shape) < 0.03] = -1
    return OccupancyGrid(values, RES, (-1.0, 2.0, 0.0))


def dijkstra_values(vi: ValueIterationPlanner, grid, goal_cells: np.ndarray) -> np.ndarray:
    """Reference: scipy's Dijkstra from the goals over the planner's step graph."""
    prepared = vi.prepare(grid)
    w = prepared.blocked.shape[1]
    distances = csgraph.dijkstra(step_graph(prepared), indices=goal_cells[:, 0] * w + goal_cells[:, 1], min_only=True)
    return distances.reshape(prepared.blocked.shape)


def free_goals(grid, planner_, count, seed):
    blocked, _, geometry = planning_grid(
        grid,
        resolution=RES,
        clearance=planner_.clearance,
        occupied_threshold=0.5,
        unknown_blocked=planner_.unknown_blocked,
    )
    cells = np.argwhere(~blocked)
    pick = cells[np.random.default_rng(seed).choice(len(cells), count, replace=False)]
    return geometry.centre(pick[:, 0], pick[:, 1])


# ------------------------------------------------------------------------------------------------ the grid
def test_inflate_blocks_the_cells_within_the_radius_of_a_blocked_cell():
    blocked = np.zeros((9, 9), dtype=bool)
    blocked[4, 4] = True
    assert inflate(blocked, 0.0, 0.1).sum() == 1
    assert inflate(blocked, 0.1, 0.1).sum() == 5  # the 4 cells at 1 cell: a plus
    assert inflate(blocked, 0.15, 0.1).sum() == 9  # diagonals at sqrt 2 cells
    grown = inflate(blocked, 0.3, 0.1)
    rows, cols = np.nonzero(grown)
    assert np.all(np.hypot(rows - 4, cols - 4) <= 3.0) and grown.sum() == 29  # the lattice disc of radius 3
    assert not inflate(np.zeros((4, 4), dtype=bool), 1.0, 0.1).any()


def test_planning_grid_reads_occupancy_unknown_and_the_map_edge():
    values = np.zeros((10, 12), dtype=np.int8)
    values[5, 6], values[2, 2], values[7, 9] = 100, -1, 30
    grid = OccupancyGrid(values, 0.1, (1.0, -2.0, 0.0))
    blocked, p, geometry = planning_grid(
        grid, resolution=1.0, clearance=0.0, occupied_threshold=0.5, unknown_blocked=True
    )
    assert blocked.sum() == 2 and blocked[5, 6] and blocked[2, 2]
    assert p[5, 6] == 1.0 and p[7, 9] == 0.3 and p[0, 0] == 0.0 and p[2, 2] == 0.5
    assert geometry.shape == (10, 12) and geometry.resolution == 0.1 and geometry.bounds == (1.0, -2.0, 2.2, -1.0)
    blocked, _, _ = planning_grid(grid, resolution=1.0, clearance=0.0, occupied_threshold=0.3, unknown_blocked=False)
    assert blocked.sum() == 2 and blocked[7, 9] and not blocked[2, 2]
    # with a clearance the edge of the map is inflated too: outside the grid counts as blocked
    blocked, _, _ = planning_grid(grid, resolution=1.0, clearance=0.1, occupied_threshold=0.5, unknown_blocked=True)
    assert blocked[0].all() and blocked[-1].all() and blocked[:, 0].all() and blocked[:, -1].all()
    assert not blocked[1, 5] and not blocked[8, 3] and blocked[4, 6] and blocked[5, 5] and not blocked[4, 5]


def test_an_arena_is_rasterised_and_a_mapped_arena_keeps_its_map(tmp_path):
    arena = arena_from_mapping({"units": "cm", "size": [100, 75], "boxes": [[40, 0, 20, 25]]})
    blocked, _, geometry = planning_grid(
        arena, resolution=0.01, clearance=0.0, occupied_threshold=0.5, unknown_blocked=True
    )
    assert blocked.shape == (75, 100) and geometry.origin == (0.0, 0.0)
    assert blocked[0].all() and blocked[:, 0].all() and blocked[:25, 40].all() and not blocked[30, 50]
    values = np.zeros((20, 30), dtype=np.int8)
    values[10, 5], values[3, 3] = 100, -1
    path = write_map(OccupancyGrid(values, 0.05, (1.0, 1.0, 0.0)), tmp_path / "m.yaml")
    mapped = arena_from_mapping({"map": str(path), "circles": [[2.0, 1.5, 0.1]]}, source="m")
    blocked, _, geometry = planning_grid(
        mapped, resolution=0.01, clearance=0.0, occupied_threshold=0.5, unknown_blocked=False
    )
    assert geometry.shape == (20, 30) and geometry.resolution == 0.05 and geometry.origin == (1.0, 1.0)
    assert blocked[10, 5] and not blocked[3, 3]  # the map's own cells, at its resolution
    assert blocked[tuple(geometry.cell_of(np.array([2.0, 1.5])))] and blocked.sum() > 2  # the cylinder, burnt in


# ----------------------------------------------------------------------------------------- the values
@pytest.mark.parametrize("weight", [0.0, 2.0])
def test_converged_values_are_dijkstras_shortest_paths(weight):
    """With weight 0 the values are the 8-connected distance (m) to the nearest goal; with a weight, the same on
    the occupancy-weighted step costs. Exact equality: both sum the same float64 step costs along the same best
    path, in the same order (V(n) + cost)."""
    grid = random_map(1)
    vi = planner(occupancy_weight=weight)
    goals = free_goals(grid, vi, 3, seed=2)
    values = vi.plan(grid, goals)
    assert values.converged
    expected = dijkstra_values(vi, grid, values.goal_cells)
    assert np.isinf(expected).any() and np.isfinite(expected).any()  # the map has unreachable pockets
    np.testing.assert_array_equal(values.values, expected)


@pytest.mark.parametrize("weight, unknown_blocked", [(0.0, True), (1.5, False)])
def test_numba_and_numpy_sweeps_reach_the_same_values(weight, unknown_blocked):
    grid = random_map(3, shape=(25, 33))
    fused = planner(occupancy_weight=weight, unknown_blocked=unknown_blocked, clearance=0.05)
    plain = planner(occupancy_weight=weight, unknown_blocked=unknown_blocked, clearance=0.05, fused=False)
    goals = free_goals(grid, fused, 2, seed=4)
    a, b = fused.plan(grid, goals), plain.plan(grid, goals)
    assert a.converged and b.converged and a.sweeps < b.sweeps
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.blocked, b.blocked)


def test_a_budget_gives_upper_bounds_whose_descent_still_reaches_a_goal():
    """Anytime: after k sweeps, converged <= Gauss-Seidel(k) <= numpy(k) (a Gauss-Seidel sweep does at least a
    synchronous update), and steepest descent from every cell with a finite value ends at a goal."""
    grid = corridor_grid()
    goals = np.array([[0.8, 0.2]])
    exact = planner().plan(grid, goals).values
    for budget in (1, 2, 3):
        fast, slow = planner().plan(grid, goals, budget=budget), planner(fused=False).plan(grid, goals, budget=budget)
        assert fast.sweeps == slow.sweeps == budget and not slow.converged
        assert np.all(exact <= fast.values) and np.all(fast.values <= slow.values)
        for row, col in np.argwhere(np.isfinite(fast.values)):
            path = fast.path(fast.geometry.centre(row, col))
            assert tuple(fast.geometry.cell_of(path[-1])) == (fast.goal_cells[0, 0], fast.goal_cells[0, 1])
    # the start, behind the wall, gets a usable value before the sweeps converge, and sooner with Gauss-Seidel
    first = {
        fused: next(
            k for k in range(100) if np.isfinite(planner(fused=fused).plan(grid, goals, budget=k).value_at([0.2, 0.2]))
        )
        for fused in (True, False)
    }
    assert 0 < first[True] < planner().plan(grid, goals).sweeps and first[True] < first[False]


@pytest.mark.parametrize("fused", [True, False])
def test_conforms_to_the_planner_contract(fused):
    check_planner(planner(fused=fused), corridor_grid(), np.array([[0.8, 0.2]]), np.array([0.2, 0.2]))


def test_the_path_descends_to_the_nearest_goal_around_the_wall():
    grid = corridor_grid()  # wall at column 10, open in rows 12..14
    single = planner().plan(grid, np.array([[0.8, 0.2]]))
    path = single.path([0.2, 0.2])
    assert np.all(np.diff([single.value_at(p) for p in path]) < 0)
    assert np.allclose(path[0], [0.225, 0.225]) and np.allclose(path[-1], [0.825, 0.225])
    crossing = path[(path[:, 0] > 0.5) & (path[:, 0] < 0.55)]  # in the wall's column: only through the gap
    assert len(crossing) > 0 and np.all(crossing[:, 1] > 0.6)
    assert path_length(path) == pytest.approx(single.value_at([0.2, 0.2]))  # weight 0: cost-to-go is the length
    values = planner().plan(grid, np.array([[0.8, 0.2], [0.32, 0.66]]))  # the second goal is nearer (no wall)
    assert np.allclose(values.path([0.2, 0.2])[-1], [0.325, 0.675])
    other = planner().plan(grid, np.array([[0.32, 0.66]])).values
    np.testing.assert_array_equal(values.values, np.minimum(single.values, other))
    assert len(values.path([0.2, 0.2], max_points=3)) == 3
    assert values.value_at([5.0, 5.0]) == math.inf and values.next_waypoint(np.array([5.0, 5.0, 0.0])) is None
    assert values.next_waypoint(np.array([0.82, 0.22, 0.0])) is None  # at the goal


def test_a_blocked_start_descends_from_the_nearest_passable_cell():
    grid = corridor_grid()
    vi = planner(clearance=0.05)
    values = vi.plan(grid, np.array([[0.8, 0.2]]))
    start = np.array([0.46, 0.32])  # beside the wall (column 10 spans x 0.5..0.55): inside the clearance
    assert values.blocked[tuple(values.geometry.cell_of(start))]
    entry = values.entry_cell(start)
    assert entry == (6, 8) and np.isfinite(values.values[entry])
    np.testing.assert_allclose(values.next_waypoint(np.array([*start, 0.0])), values.geometry.centre(*entry))
    path = values.path(start)
    assert tuple(values.geometry.cell_of(path[0])) == (6, 9) and tuple(values.geometry.cell_of(path[1])) == entry
    assert values.path([-1.0, 0.3]).shape == (0, 2) and values.entry_cell([-1.0, 0.3]) is None  # outside the map
    grid.values[:12, 6:15] = 100  # a thick wall: from its middle, no reachable cell within clearance + 2 cells
    deep = vi.plan(grid, np.array([[0.8, 0.2]]))
    assert deep.entry_cell([0.525, 0.2]) is None and deep.path([0.525, 0.2]).shape == (0, 2)


def test_replanning_reuses_the_grid_and_the_values_it_can():
    grid = random_map(5, shape=(40, 50), walls=0.15)
    vi = planner(occupancy_weight=1.0)
    a, b, c = free_goals(grid, vi, 3, seed=6)
    first = vi.plan(grid, [a])
    more = vi.replan(first, grid, [a, b])  # a goal added: the old values are upper bounds, warm start
    fresh = vi.plan(grid, [a, b])
    assert more.prepared is first.prepared and more.converged
    np.testing.assert_array_equal(more.values, fresh.values)
    assert more.sweeps <= fresh.sweeps
    moved = vi.replan(fresh, grid, [c])  # the goals moved: start over on the same grid
    np.testing.assert_array_equal(moved.values, vi.plan(grid, [c]).values)
    partial = vi.plan(grid, [a], budget=1)  # a partial plan is an upper bound too
    np.testing.assert_array_equal(vi.replan(partial, grid, [a]).values, first.values)


# ------------------------------------------------------------------------------------------ bad input
def test_bad_goals_and_maps_are_clear_user_errors():
    grid = corridor_grid()
    with pytest.raises(UserError, match=r"^goal \[0.525, 0.2\] is in an obstacle or within the clearance \(0 m\)"):
        planner().plan(grid, np.array([[0.525, 0.2]]))
    with pytest.raises(UserError, match=r"^goal \[0.8, 0.2\] is in an obstacle or within the clearance \(0.2 m\)"):
        planner(clearance=0.2).plan(grid, np.array([[0.8, 0.2]]))
    with pytest.raises(UserError, match=r"^goal \[3.0, 0.2\] is outside the map \[0.0, 0.0, 1.0, 0.8\]"):
        planner().plan(grid, np.array([[3.0, 0.2]]))
    full = OccupancyGrid(np.full((5, 5), 100, dtype=np.int8), 0.1, source="full.yaml")
    with pytest.raises(UserError, match=r"^full.yaml: no passable cell: all 5 x 5 cells are occupied"):
        planner().plan(full, np.array([[0.2, 0.2]]))
    with pytest.raises(UserError, match=r"budget must be a whole number of sweeps"):
        planner().plan(grid, np.array([[0.8, 0.2]]), budget=-1)
    with pytest.raises(ConfigError, match=r"^planner.clearance: must be >= 0, got -0.1 \(planner 'value_iteration'\)$"):
        resolve("planner", {"plugin": "value_iteration", "clearance": -0.1})
    # an unreachable goal is an explicit result, not a hang: inf at the start and an empty path
    walled = corridor_grid()
    walled.values[:, 10] = 100
    values = planner().plan(walled, np.array([[0.8, 0.2]]))
    assert values.converged and values.value_at([0.2, 0.2]) == math.inf and values.path([0.2, 0.2]).shape == (0, 2)
    assert values.next_waypoint(np.array([0.2, 0.2, 0.0])) is None
