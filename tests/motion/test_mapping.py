"""Occupancy-grid mapping (thesis 2.2): the log-odds beam update, the inverse sensor models of the IR and
the laser, the compiled and numpy paths agreeing, a map built by a random walk matching the arena, and a
saved map loading back as a world."""

import numpy as np
import pytest
from omegaconf import OmegaConf

from framework.build import build, resolve
from framework.errors import ConfigError
from framework.pipeline import RunContext
from framework.registry import load_registry
from framework.world.grid import OccupancyGrid, read_map
from plugins.mapping.inverse_models import Beams, beam_model
from plugins.mapping.occupancy import (
    LogOddsGrid,
    OccupancyMapper,
    OccupancyMapperConfig,
    agreement,
    true_grid,
    with_clearance,
)
from tests.learning.builders import world_node

REGISTRY = load_registry([])
MAPPER = dict(resolution=0.1, p_hit=0.7, p_miss=0.4, limit=5.0, useful_range=None, margin=0, fused=True)


def one_beam(x, y, angle, free_to, hit, hit_range=None):
    return Beams(
        np.array([x]),
        np.array([y]),
        np.array([np.cos(angle)]),
        np.array([np.sin(angle)]),
        np.array([free_to], float),
        np.array([hit]),
        np.array([free_to if hit_range is None else hit_range], float),
    )


def grid(fused=True, shape=(10, 10)):
    return LogOddsGrid(shape, 0.1, (0.0, 0.0), p_hit=0.7, p_miss=0.4, limit=5.0, fused=fused)


@pytest.mark.parametrize("fused", [True, False])
def test_a_beam_frees_the_cells_before_its_range_marks_the_one_at_it_and_nothing_beyond(fused):
    g = grid(fused)
    g.integrate(one_beam(0.05, 0.55, 0.0, free_to=0.62, hit=True))  # along row 5, hit at x = 0.67 (col 6)
    row = g.logodds[5]
    assert (row[:6] < 0).all() and row[6] > 0 and (g.observed[5, 7:] == 0).all()
    assert np.isclose(row[6], np.log(0.7 / 0.3)) and np.allclose(row[:6], np.log(0.4 / 0.6))
    assert g.observed.sum() == 7 and (np.delete(g.observed, 5, axis=0) == 0).all()  # each cell once per beam
    occupancy = g.occupancy_grid()
    assert occupancy.values[5, 6] == 70 and occupancy.values[5, 0] == 40 and occupancy.values[5, 8] == -1


@pytest.mark.parametrize("fused", [True, False])
def test_log_odds_add_up_and_are_clamped(fused):
    g = grid(fused)
    for _ in range(20):  # 20 * logit(0.7) = 17 > limit 5
        g.integrate(one_beam(0.05, 0.55, 0.0, free_to=0.62, hit=True))
    assert g.logodds[5, 6] == 5.0 and g.logodds[5, 0] == -5.0 and g.observed[5, 6] == 20


def test_the_compiled_kernel_gives_exactly_the_numbers_of_the_numpy_path():
    rng = np.random.default_rng(3)
    fused, plain = grid(True, (40, 30)), grid(False, (40, 30))
    for _ in range(5):  # batches of beams in all directions, some starting or ending outside the grid
        n = 300
        angle, reach = rng.uniform(-np.pi, np.pi, n), rng.uniform(0, 3, n)
        beams = Beams(
            rng.uniform(-0.5, 3.5, n),
            rng.uniform(-0.5, 4.5, n),
            np.cos(angle),
            np.sin(angle),
            free_to=reach,
            hit=rng.random(n) < 0.6,
            hit_range=reach,
        )
        fused.integrate(beams)
        plain.integrate(beams)
    assert fused.observed.sum() > 1000
    np.testing.assert_array_equal(fused.logodds, plain.logodds)
    np.testing.assert_array_equal(fused.observed, plain.observed)


def mounted(robot: str, sensor: str):
    return build("robot", {"plugin": robot}, registry=REGISTRY, seed=0).sensors[sensor]


def test_a_max_range_reading_frees_cells_only_up_to_the_useful_range():
    laser = mounted("pioneer2", "laser")
    model = beam_model(laser, useful_range=5.0)
    reading = np.full((1, 1, laser.spec.channels), laser.max_range, np.float32)  # saw nothing
    reading[0, 0, 90] = 3.04  # a wall 3 m ahead
    beams = model.beams(np.array([[[10.0, 10.0, 0.0]]]), reading)
    assert not beams.hit[np.arange(len(beams.hit)) != 90].any() and beams.hit[90]
    assert np.allclose(np.delete(beams.free_to, 90), 5.0) and beams.free_to[90] == pytest.approx(3.04)
    mapper = OccupancyMapper(OccupancyMapperConfig(**{**MAPPER, "useful_range": 5.0}))
    mapper.start((0.0, 0.0, 20.0, 20.0), laser)
    mapper.update(np.array([[[10.0, 10.0, 0.0]]]), reading)
    seen = np.argwhere(mapper.grid.observed > 0) * 0.1 + 0.05 - 10.0  # cell centres around the robot
    assert np.hypot(*seen.T).max() < 5.0 + 0.1  # nothing beyond the useful range
    # the wall's cell (x = 13 m): one hit, and one miss of a neighbouring beam passing through its corner
    assert mapper.grid.observed[100, 130] == 2 and mapper.occupancy_grid().values[100, 130] == 61


def test_the_ir_model_turns_readings_back_into_distances_through_the_response_table():
    ir = mounted("epuck", "ir")
    model = beam_model(ir, useful_range=None)
    d = np.array([0.004, 0.012, 0.03, 0.055, 0.075])
    assert np.allclose(model.distances(ir.response(d)), d)  # noiseless values invert exactly (piecewise linear)
    assert model.distances(np.array([0.0]))[0] == ir.max_range
    beams = model.beams(np.zeros((1, 1, 3)), np.array([[[ir.response(0.03)] + [0.0] * 7]]))
    assert beams.hit.sum() == ir.n_rays and beams.hit[: ir.n_rays].all()  # the cone's rays end on the arc
    with pytest.raises(ConfigError, match="no inverse sensor model"):
        beam_model(mounted("epuck", "camera"), None)


def run_build_map(tmp_path, **runner):
    cfg = OmegaConf.create(
        {
            "seed": 0,
            "name": "test",
            "robot": {"plugin": "epuck", "motor_noise": 0.05},
            "world": world_node("localization_arena"),
            "controller": {"plugin": "braitenberg"},
            "runner": {
                "plugin": "build_map",
                "sensor": "ir",
                "inputs": ["ir"],
                "mapper": {"plugin": "occupancy", "resolution": 0.02},
                **runner,
            },
        }
    )
    ctx = RunContext(cfg, tmp_path, REGISTRY)
    return ctx.build("runner", cfg.runner).run(ctx)


def test_a_random_walk_maps_the_localization_arena_and_the_map_loads_as_a_world(tmp_path):
    metrics = run_build_map(tmp_path, steps=1500, n_envs=4, clearance=0.04)
    # 4 walks of 48 s along the walls of a 1 x 0.75 m arena: the IR (~8 cm) sees most of the walls and
    # calls almost nothing occupied that is not; the tolerances leave room for another seed's walk
    # (seed 0 gives precision 0.99, recall 0.86).
    assert metrics["precision_1cell"] > 0.9 and metrics["recall_1cell"] > 0.7 and metrics["free_correct"] > 0.98
    assert (tmp_path / "figures" / "map.png").is_file() and (tmp_path / "figures" / "map_clearance.png").is_file()
    saved = read_map(tmp_path / "map.yaml")
    assert saved.resolution == 0.02 and saved.origin[:2] == pytest.approx((-0.04, -0.04))
    assert metrics["cells_occupied_with_clearance"] > metrics["cells_occupied"]
    body = build("robot", {"plugin": "epuck"}, registry=REGISTRY, seed=0).body
    world = build(
        "world",
        {"plugin": "batched", "arena": {"map": str(tmp_path / "map.yaml")}, "start": "random"},
        registry=REGISTRY,
        seed=0,
        body=body,
    )
    assert world.arena.grid.values.shape == saved.values.shape
    world.reset(np.random.default_rng(0))
    x, y, _ = world.poses[0, 0]
    assert 0.0 < x < 1.0 and 0.0 < y < 0.75  # a random start in the mapped free space, inside the arena
    # rays from the arena's middle stop at the built walls: at the true walls (0.25 m up, 0.5 m left and
    # right) or up to two 2 cm cells short of them (a noisy hit just in front of a wall marks that cell)
    for heading, wall in ((np.pi / 2, 0.25), (0.0, 0.5), (np.pi, 0.5)):
        world.reset(np.random.default_rng(0), poses=np.array([[[0.5, 0.5, heading]]]))
        assert wall - 0.04 - 1e-6 <= world.cast_rays(np.zeros(1), np.zeros((1, 2)), 1.0)[0, 0, 0] <= wall + 1e-6


def test_agreement_counts_cells_within_one_cell_and_clearance_grows_only_known_cells():
    truth = OccupancyGrid(np.zeros((5, 5), np.int8), 0.1, (0.0, 0.0, 0.0))
    truth.values[2, 2] = 100
    built = OccupancyGrid(np.full((7, 7), -1, np.int8), 0.1, (-0.1, -0.1, 0.0))
    built.values[4, 3] = 100  # one cell off the true one: counts
    built.values[1, 1] = 100  # two cells off: does not
    built.values[3, 1:3] = 0
    scores = agreement(built, truth)
    assert scores["precision_1cell"] == 0.5 and scores["recall_1cell"] == 1.0 and scores["free_correct"] == 1.0
    grown = with_clearance(built, 0.15)  # (3, 2) is 0.14 m from (4, 3), (3, 1) 0.2 m from both occupied cells
    assert grown.values[3, 2] == 100 and grown.values[3, 1] == 0 and grown.values[4, 4] == -1


def test_the_truth_of_a_map_arena_is_its_wall_surfaces():
    values = np.zeros((6, 6), np.int8)
    values[:, 3:] = 100  # a thick wall filling the right half
    arena = type("A", (), {"grid": OccupancyGrid(values, 0.1, (0.0, 0.0, 0.0)), "unknown_blocked": True})()
    surfaces = true_grid(arena, 0.1).values
    assert (surfaces[:, 3] == 100).all() and (surfaces[:, 4:] == 0).all() and (surfaces[:, :3] == 0).all()
    assert true_grid(arena, 0.05) is None


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("p_hit", 0.4, "must be > 0.5, got 0.4"),
        ("p_miss", 0.5, "must be < 0.5, got 0.5"),
        ("resolution", 0.0, "must be > 0, got 0.0"),
        ("limit", -1.0, "must be > 0, got -1.0"),
        ("margin", -1, "must be >= 0, got -1"),
        ("useful_range", 0.0, "must be > 0, got 0.0"),
    ],
)
def test_mapper_parameters_are_checked_with_the_config(key, value, message):
    """Refused by the schema when the config is checked, in one line naming the key."""
    with pytest.raises(ConfigError) as error:
        resolve("mapper", {"plugin": "occupancy", key: value}, REGISTRY, where="runner.mapper")
    assert str(error.value) == f"runner.mapper.{key}: {message} (mapper 'occupancy')"
