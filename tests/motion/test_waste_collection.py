"""The waste-collection robot (plugins/runners/waste_collection.py and plugins/waste): the phantom-load
instances, the background solve, the map-only distance queries, obstacle discovery, dark zones, and reduced
runs end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from framework.build import build
from framework.errors import ConfigError
from framework.registry import load_registry
from framework.routing import check_plan
from framework.world.grid import OccupancyGrid, read_map, write_map
from plugins.waste.anytime import BackgroundSolve
from plugins.waste.geodesic import GeodesicFields, state_instance
from plugins.waste.known_map import GridGeometry
from plugins.waste.localizability import DarkZones
from plugins.waste.obstacles import DiscoveredObstacles, connected

REGISTRY = load_registry([])


def office() -> OccupancyGrid:
    """12 x 8 m at 5 cm: outer walls, and an inner wall at x = 6 m with a 2.5 m gap at the top."""
    values = np.zeros((160, 240), dtype=np.int8)
    values[:3, :] = values[-3:, :] = values[:, :3] = values[:, -3:] = 100
    values[:110, 119:122] = 100
    return OccupancyGrid(values, 0.05, (0.0, 0.0, 0.0), "office")


@pytest.fixture(scope="module")
def fields():
    planner = build(
        "planner", {"plugin": "value_iteration", "clearance": 0.3, "resolution": 0.05}, registry=REGISTRY, seed=0
    )
    out = GeodesicFields(planner, office())
    for name, xy in {"w0": (3, 6), "w1": (9, 2), "w2": (10, 6), "c0": (2, 2), "c1": (11, 7)}.items():
        out.add(name, xy)
    return out


def test_distances_are_geodesic_around_the_wall(fields):
    # (9, 2) is 7 m from (2, 2) in a straight line, but the wall at x = 6 leaves a gap only above y = 5.5
    assert fields.distance(np.array([2.0, 2.0]), "w1") > 10.0


@pytest.mark.parametrize("load", [0, 1, 2])
def test_a_carried_load_is_collected_first_and_fills_the_first_trip(fields, load):
    cap = 2
    wastes = {"w0": (3, 6), "w1": (9, 2), "w2": (10, 6)}
    state = state_instance(fields, np.array([4.0, 3.0]), load, wastes, {"c0": (2, 2), "c1": (11, 7)}, cap, "t")
    planner = build("task_planner", {"plugin": "dp"}, registry=REGISTRY, seed=0)
    plan = planner.solve(state.instance, 5.0)
    check_plan(state.instance, plan)  # capacity with the phantoms: the first trip holds at most cap - load
    remainder = state.remainder(plan.route)
    first_trip = remainder[: next(i for i, v in enumerate(remainder) if v.startswith("c"))]
    assert len(first_trip) <= cap - load and sorted(v for v in remainder if v.startswith("w")) == sorted(wastes)
    assert state.real_cost(plan.route) < state.big  # the surcharge is paid once, and no more
    if load == cap:
        assert remainder[0].startswith("c")  # full: empty first


def test_the_background_solve_gives_the_synchronous_plan(fields):
    state = state_instance(fields, np.array([4.0, 3.0]), 1, {"w0": (3, 6), "w1": (9, 2)}, {"c0": (2, 2)}, 2, "t")
    planner = build("task_planner", {"plugin": "hybrid"}, registry=REGISTRY, seed=0)
    plan, _ = BackgroundSolve(planner, state.instance, 2.0).result(wait=True)
    assert plan.route == planner.solve(state.instance, 2.0).route and plan.optimal


def test_the_distance_transform_agrees_with_the_wall_segments():
    from framework.world.arena import load_arena
    from framework.world.geometry import StaticGeometry

    arena = load_arena({"map": "plugins/worlds/maps/lse_arena.yaml"})
    geometry = GridGeometry(arena.grid, True)
    exact = StaticGeometry(arena)
    points = np.random.default_rng(0).uniform((0.2, 0.2), (3.8, 2.8), (300, 2))
    free = ~exact.inside_solid(points) & ~geometry.inside_solid(points)
    # the transform measures to cell centres, snapped to the cell of the point: within a cell (5 cm)
    assert np.abs(geometry.clearance(points[free]) - exact.clearance(points[free])).max() <= 0.05 + 1e-9


def test_a_reduced_run_collects_everything_and_repeats(cli, tmp_path):
    map_yaml = write_map(office(), tmp_path / "office.yaml")
    args = [
        "experiment=waste_collection",
        f"world.arena.map={map_yaml}",
        "world.arena.start_poses=[[2.0,4.0,0]]",
        "world.arena.boxes=[[3.6,2.6,0.4,0.4]]",  # not on the map: the laser layer steers round it
        "runner.wastes=[[4.0,6.5],[9.0,2.0],[3.5,1.5]]",
        "runner.collectors=[[1.5,1.5],[10.5,6.5]]",
        "runner.tour=[[4.0,6.0],[9.0,6.5],[9.0,1.5]]",  # the guide: over the inner wall's gap, into the east half
        "runner.tour_steps=1500",
        "runner.capacity=2",
        "runner.arrivals=[[5.0,10.0,3.5]]",
        "runner.steps=3000",
        "runner.gif_frames=0",
        "runner.figure=false",
        "localizer.particles=300",
        "localizer.min_particles=100",
        "runner.plan_time_limit=0.3",
        "runner.replan_time_limit=0.3",
    ]
    metrics = []
    for name in ("a", "b"):
        result = cli(*args, f"hydra.run.dir={tmp_path / name}", timeout=120)
        assert result.returncode == 0, result.stderr[-2000:]
        metrics.append(json.loads((tmp_path / name / "metrics.json").read_text()))
    m = metrics[0]
    assert m["wastes_total"] == 4 and m["wastes_collected"] == 4 and m["completed"]
    assert m["max_load"] <= m["capacity"] == 2
    assert m["collisions_with_map"] == 0
    assert m["replans"] >= 1  # the waste that appeared at t = 5 s
    assert metrics[0] == metrics[1]  # plans switch only at targets, to finished solves: the seed fixes the run
    # mapped first: every wall of the 12 x 8 m office is within the laser's reach of the tour, so the built map
    # holds them all within a cell (1.0 measured); a map missing a twentieth of them would be a broken tour
    assert m["mapping_places_reached"] == m["mapping_places"] == 4  # the three places and back to the start
    assert m["mapping_places_given_up"] == []
    assert m["mapping_precision"] > 0.95 and m["mapping_recall"] > 0.95
    built = read_map(tmp_path / "a" / "map.yaml")
    assert built.resolution == 0.05 and (built.values == 100).any() and (built.values == 0).any()
    row, col = built.cell_of(np.array([3.8, 2.8]))  # the box is set down after the mapping: not on the map
    assert built.values[row, col] != 100


class _Laser:
    """A 5-beam laser at the robot's centre, right to left over 180 degrees, 10 m range."""

    angles = np.linspace(-np.pi / 2, np.pi / 2, 5)
    offsets = np.zeros((5, 2))
    max_range = 10.0


def test_only_hits_the_map_does_not_explain_are_new_obstacles():
    grid = office()
    obstacles = DiscoveredObstacles(grid, GridGeometry(grid, True), _Laser(), reach=3.0, margin=0.2)
    pose = np.array([3.0, 4.0, 0.0])  # facing +x: the beams point -y, -45 deg, +x, +45 deg, +y
    # +x: a box 1 m ahead (free on the map); -y: the outer wall 3.85 m away (beyond reach); +y: the wall at
    # y = 7.85 (beyond reach); the diagonals: out of range
    ranges = np.array([3.85, 10.0, 1.0, 10.0, 3.85])
    assert np.allclose(obstacles.unexplained(pose, ranges), [[4.0, 4.0]])
    near_wall = np.array([3.0, 1.0, -np.pi / 2])  # 0.85 m above the bottom wall, facing it: the wall explains it
    assert len(obstacles.unexplained(near_wall, np.array([10.0, 10.0, 0.85, 10.0, 10.0]))) == 0
    assert obstacles.burn(np.array([[4.0, 4.0], [4.01, 4.01]])) == 1  # one cell
    assert obstacles.grid.values[80, 80] == 100 and grid.values[80, 80] == 0  # the map itself is untouched
    assert len(obstacles.unexplained(pose, ranges)) == 0  # burnt in: no longer new
    assert np.allclose(obstacles.found(), [[4.025, 4.025]])


def test_a_box_across_the_planned_doorway_is_burnt_in_and_the_robot_replans(cli, tmp_path):
    map_yaml = write_map(office(), tmp_path / "office.yaml")
    # the shortest way from (2, 4) to (9, 2) passes the gap of the wall at x = 6 at its bottom (y 5.5 + the
    # 0.3 m clearance); the box fills that part of the gap, leaving 1.45 m at its top
    result = cli(
        "experiment=waste_collection",
        f"world.arena.map={map_yaml}",
        "world.arena.start_poses=[[2.0,4.0,0]]",
        "world.arena.boxes=[[5.6,5.5,0.8,0.9]]",
        "runner.wastes=[[9.0,2.0]]",
        "runner.collectors=[[10.5,6.5]]",
        "runner.arrivals=[]",
        "runner.mapper=null",  # planned on the map file: the box is what it lacks
        "runner.steps=2500",
        "runner.gif_frames=0",
        "runner.figure=false",
        "localizer.particles=300",
        "localizer.min_particles=100",
        "runner.plan_time_limit=0.1",
        "runner.replan_time_limit=0.1",
        f"hydra.run.dir={tmp_path / 'run'}",
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["wastes_collected"] == m["wastes_total"] == 1 and m["completed"]
    assert m["grid_updates"] >= 1 and m["obstacle_cells"] > 0 and m["replans"] >= 1
    assert m["collisions_with_map"] == 0


def test_obstacles_that_would_cut_a_target_off_are_refused():
    planner = build(
        "planner", {"plugin": "value_iteration", "clearance": 0.3, "resolution": 0.05}, registry=REGISTRY, seed=0
    )
    grid = office()
    obstacles = DiscoveredObstacles(grid, GridGeometry(grid, True), _Laser(), reach=3.0, margin=0.2)
    sides = np.array([[3.0, 4.0], [9.0, 4.0]])  # either side of the wall at x = 6
    across_the_gap = np.stack([np.full(20, 6.0), np.linspace(5.6, 7.8, 20)], axis=1)
    assert connected(planner, obstacles.grid, sides)
    assert not connected(planner, obstacles.with_burnt(across_the_gap), sides)
    assert connected(planner, obstacles.with_burnt(across_the_gap[:5]), sides)  # the gap's top stays open
    assert (obstacles.values == grid.values).all()  # with_burnt changes nothing


def test_dark_zones_are_rectangles():
    zones = DarkZones([[1.0, 2.0, 3.0, 1.0]], "runner.dark_zones")
    assert zones.contains(np.array([[1.0, 2.0], [4.0, 3.0], [2.5, 2.5], [4.1, 2.5], [2.5, 1.9]])).tolist() == [
        True,
        True,
        True,
        False,
        False,
    ]
    assert not DarkZones([], "runner.dark_zones").contains(np.array([2.5, 2.5]))
    with pytest.raises(ConfigError, match="runner.dark_zones"):
        DarkZones([[1.0, 2.0, 0.0, 1.0]], "runner.dark_zones")


def test_in_a_dark_zone_the_belief_spreads_and_only_the_aware_robot_relocalizes(cli, tmp_path):
    map_yaml = write_map(office(), tmp_path / "office.yaml")
    # the way from (1, 4) to the gap at the top of the wall at x = 6 crosses the dark zone (x 3 .. 5), which
    # ends before the wall's end: the robot rounds it on the laser
    zone = [3.0, 0.2, 2.0, 7.6]
    runs = {}
    for bound in ("null", "0.1"):
        out = tmp_path / bound
        result = cli(
            "experiment=waste_collection",
            f"world.arena.map={map_yaml}",
            "world.arena.start_poses=[[1.0,4.0,0]]",
            "world.arena.boxes=[]",
            "runner.wastes=[[9.0,2.0]]",
            "runner.collectors=[[10.5,6.5]]",
            "runner.arrivals=[]",
            "runner.mapper=null",  # the office's map file: the dark zone's effect alone
            f"runner.dark_zones=[{zone}]",
            f"runner.uncertainty_bound={bound}",
            "runner.steps=800",
            "runner.gif_frames=0",
            "runner.figure=false",
            "localizer.particles=300",
            "localizer.min_particles=100",
            "localizer.init_sigma=[0.05,0.05,0.05]",  # below the bound at the start
            "runner.plan_time_limit=0.1",
            "runner.replan_time_limit=0.1",
            f"hydra.run.dir={out}",
            timeout=120,
        )
        assert result.returncode == 0, result.stderr[-2000:]
        runs[bound] = (json.loads((out / "metrics.json").read_text()), json.loads((out / "mission.json").read_text()))
    blind, blind_mission = runs["null"]
    trajectory = blind_mission["trajectory"]
    inside = DarkZones([zone], "zone").contains(np.array(trajectory["true"])[:, :2])
    std = np.array(trajectory["position_std"])
    entered = int(np.argmax(inside))
    left = entered + int(np.argmin(inside[entered:]))  # the first step out of the zone again
    assert blind["dark_zone_time_s"] > 0 and left > entered
    assert std[left - 1] > 2 * std[entered] and std[left - 1] > 0.1  # no scan: the belief spreads with the odometry
    assert std[left + 20] < std[left - 1] / 2  # scans again: the laser pulls it together
    assert blind["relocalizations"] == 0 and not blind_mission["relocalizations"]
    aware, aware_mission = runs["0.1"]
    assert aware["relocalizations"] >= 1 and aware["uncertainty_aware"]
    first, truth = aware_mission["relocalizations"][0], np.array(aware_mission["trajectory"]["true"])
    step = int(round(first["t_s"] / (aware["time_s"] / (len(truth) - 1))))  # truth[t]: the pose at step t
    assert first["std"] > 0.1 and DarkZones([zone], "zone").contains(truth[step, :2])


def test_a_relocalization_move_that_does_not_fix_the_belief_is_given_up_until_the_belief_was_fixed():
    """The aware task layer's jam recovery (``Collection.watch_uncertainty``): a move to a re-localization
    place that has not brought the std under half the bound in ``relocalization_patience`` s is given up;
    the robot replans from its estimate, and no new move starts until the std has been under the bound."""
    from types import SimpleNamespace

    from plugins.runners.waste_collection import Collection

    moves, plans = [], []
    nav = SimpleNamespace(std=0.5, pose=np.array([1.0, 2.0, 0.0]), go_to=moves.append, arrived=lambda: False)
    run = object.__new__(Collection)  # the task layer's state without a world: what watch_uncertainty reads
    run.runner = SimpleNamespace(uncertainty_bound=0.3, relocalization_patience=60.0)
    run.nav, run.spots, run.passable = nav, np.array([[5.0, 5.0]]), lambda points: np.ones(len(points), bool)
    run.replan = lambda xy, why: plans.append(why)
    run.counts = {"relocalizations": 0, "relocalizations_given_up": 0}
    run.relocalization_log, run.relocalizing, run.relocalizing_since, run.gave_up = [], False, 0.0, False
    for t in range(0, 200, 10):  # the std stays at 0.5 (a jam in a dark zone)
        run.watch_uncertainty(float(t))
    assert run.counts == {"relocalizations": 1, "relocalizations_given_up": 1} and plans == ["relocalization-given-up"]
    assert run.relocalization_log[0]["given_up_t_s"] == 70.0 and not run.relocalizing and len(moves) == 1
    nav.std = 0.2  # out of the dark zone, fixed by the laser: the next spread starts a move again
    run.watch_uncertainty(200.0)
    nav.std = 0.5
    run.watch_uncertainty(210.0)
    assert run.counts["relocalizations"] == 2 and run.relocalizing and len(moves) == 2


def test_the_gif_shows_the_wastes_until_picked_up_the_collectors_the_load_and_the_time():
    """``gif_overlay``'s frames: each waste from its arrival to its pickup, the collectors, and a caption with
    the time, the load and the wastes picked up so far (what ``make run``'s GIF shows)."""
    from types import SimpleNamespace

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from plugins.runners.waste_collection import gif_overlay

    targets = {"w0": np.array([1.0, 1.0]), "w1": np.array([3.0, 1.0]), "c0": np.array([5.0, 5.0])}
    run = SimpleNamespace(
        arrival_log=[{"waste": "w1", "t_s": 20.0}],  # w1 appears at 20 s
        visits=[{"t_s": 10.0, "target": "w0", "load": 1}, {"t_s": 30.0, "target": "w1", "load": 2}],
    )
    fig, ax = plt.subplots()
    update = gif_overlay(np.array([[2.0, 2.0, 0.5, 0.5]]), targets, run, dt=0.1, capacity=2)(ax)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["boxes (not on the map)", "wastes", "collectors"]
    shown = {}
    for t in (0, 150, 250, 350):  # 0, 15, 25 and 35 s
        update(t)
        shown[t] = (ax.get_title(), [m.get_visible() for m in ax.lines[:2]])
    plt.close(fig)
    assert shown == {
        0: ("t = 0 s, load 0/2, 0/2 wastes picked up", [True, False]),
        150: ("t = 15 s, load 1/2, 1/2 wastes picked up", [False, False]),
        250: ("t = 25 s, load 1/2, 1/2 wastes picked up", [False, True]),
        350: ("t = 35 s, load 2/2, 2/2 wastes picked up", [False, False]),
    }


def test_the_uncertainty_comparison_names_each_seed_and_where_the_aware_robot_kept_up():
    from plugins.runners.waste_collection import _per_seed

    def row(seed, aware, collected, status="COMPLETED"):
        metrics = {"uncertainty_aware": aware, "wastes_collected": collected}
        return {"status": status, "overrides": {"seed": str(seed)}, "metrics": metrics}

    rows = [row(0, True, 9), row(0, False, 9), row(1, True, 5), row(1, False, 6), row(2, True, 9)]
    rows.append(row(2, False, 0, status="FAILED"))  # a seed without both variants completed is left out
    assert _per_seed(rows) == [
        "",
        "Wastes collected per seed:",
        "",
        "| seed | aware | blind |",
        "|---|---|---|",
        "| 0 | 9 | 9 |",
        "| 1 | 5 | 6 |",
        "",
        "The aware robot collected at least as many as the blind one on 1 of 2 seeds.",
    ]
