"""Arenas and maps: every conf/world option loads and works as a world, ROS maps read and write,
and every kind of bad input is a clear UserError naming the file."""

import numpy as np
import pytest
import yaml

from framework.build import build
from framework.errors import UserError
from framework.world.arena import load_arena
from framework.world.grid import OccupancyGrid, rasterize, read_map, write_map
from tests.world.conftest import CONF, EPUCK_BODY, SMALL, make_world, world_names, world_node

MAPS = CONF.parent / "plugins" / "worlds" / "maps"
SEEDS = [0, 1, 2, 3]


@pytest.mark.parametrize("name", world_names())
def test_every_arena_config_builds_a_world_and_starts(name, registry):
    node = world_node(name)
    world = build("world", node, registry=registry, body=EPUCK_BODY, n_envs=3, n_robots=1)
    for seed in SEEDS:
        world.reset(np.random.default_rng(seed))
        assert world.poses.shape == (3, 1, 3)
        gap = world.geometry.clearance(world.poses[..., :2]) - EPUCK_BODY.radius
        assert (gap >= 0).all(), "start poses must be clear of walls"
        d = world.cast_rays(np.linspace(-np.pi, np.pi, 8, endpoint=False), np.zeros((8, 2)), 5.0)
        assert d.shape == (3, 1, 8) and (d > 0).all() and (d <= 5.0).all()


def test_thesis_arena_sizes():
    sizes = {
        "epuck_training_maze": (1.0, 0.6),
        "epuck_test_maze": (1.1, 1.0),
        "khepera_exploration_maze": (0.6, 0.3),
        "khepera_test_arena": (1.0, 1.0),
        "collective_arena": (0.8, 0.5),
        "wall_cylinder_arena": (0.4, 0.4),
        "localization_arena": (1.0, 0.75),
    }
    for name, size in sizes.items():
        assert np.allclose(load_arena(world_node(name)["arena"]).size, size), name
    training = load_arena(world_node("epuck_training_maze")["arena"])
    assert len(training.zones) == 3 and not any(z.floor for z in training.zones)
    loc = load_arena(world_node("localization_arena")["arena"])
    assert sorted(loc.landmark_colours) == ["blue", "green", "red"] and np.allclose(loc.landmarks[:, 2], 0.05)


def test_random_zones_move_between_episodes():
    world = make_world("batched", world_node("collective_arena")["arena"], n_envs=50, n_robots=3, start="random")
    r = world.arena.zones[0].radius
    previous = None
    for seed in SEEDS:
        world.reset(np.random.default_rng(seed))
        centres = world.zone_centres[:, 0].copy()
        assert len(np.unique(centres.round(4), axis=0)) == 50
        assert (world.geometry.clearance(centres) >= r - 1e-9).all()
        if previous is not None:
            assert not np.allclose(previous, centres)
        previous = centres
        # robots in one episode do not overlap
        p = world.poses[..., :2]
        d = np.linalg.norm(p[:, :, None] - p[:, None, :], axis=-1) + np.eye(3) * 9
        assert (d >= 2 * EPUCK_BODY.radius).all()


@pytest.mark.parametrize("name, shape", [("willow-full-0.05.yaml", (945, 1165)), ("lse_arena.yaml", (60, 80))])
def test_ros_maps_load_and_are_worlds(name, shape):
    grid = read_map(MAPS / name)
    assert grid.shape == shape and grid.resolution == 0.05
    assert {0, 100} <= set(np.unique(grid.values).tolist())
    world = make_world("batched", {"map": name}, n_envs=4, start="random", clearance=0.05)
    speeds = np.full((4, 1, 2), 0.1)
    for seed in SEEDS:
        world.reset(np.random.default_rng(seed))
        before = world.poses
        for _ in range(20):
            world.step(speeds)
        assert np.linalg.norm(world.poses[..., :2] - before[..., :2], axis=-1).max() > 0.01
        free = ~world.geometry.inside_solid(world.poses[..., :2])
        assert free.all()


def test_map_rays_on_the_grid_match_rays_on_the_segments():
    """A map's walls are cast on its grid (fast); the same walls as segments give the same distances."""
    from framework.world.arena import Arena

    world = make_world("batched", {"map": "lse_arena.yaml"}, n_envs=64, start="random")
    a = world.arena
    seg_world = make_world("batched", Arena(a.name, a.source, a.bounds, a.segments, boxes=a.boxes), n_envs=64)
    angles = np.linspace(-np.pi, np.pi, 36, endpoint=False)
    for seed in SEEDS:
        world.reset(np.random.default_rng(seed))
        on_grid = world.cast_rays(angles, np.zeros((36, 2)), 10.0)
        seg_world.reset(np.random.default_rng(0), poses=world.poses)
        assert np.allclose(on_grid, seg_world.cast_rays(angles, np.zeros((36, 2)), 10.0), atol=1e-4)


@pytest.mark.parametrize("negate", [0, 1])
@pytest.mark.parametrize("seed", SEEDS[:3])
def test_map_write_read_roundtrip_and_conventions(tmp_path, negate, seed):
    rng = np.random.default_rng(seed)
    values = rng.choice(np.array([-1, 0, 100], dtype=np.int8), size=(13, 17))
    grid = OccupancyGrid(values, 0.1, (1.0, -2.0, 0.0))
    path = write_map(grid, tmp_path / "m.yaml")
    back = read_map(path)
    assert np.array_equal(back.values, values) and back.resolution == 0.1 and back.origin == (1.0, -2.0, 0.0)
    # negate: 1 means white = occupied; the same pixels then read the other way round
    meta = yaml.safe_load(path.read_text())
    meta["negate"] = negate
    path.write_text(yaml.safe_dump(meta))
    flipped = read_map(path)
    if negate:
        known = values >= 0
        assert np.array_equal((flipped.values == 100)[known], (values == 0)[known])
        assert np.array_equal((flipped.values == 0)[known], (values == 100)[known])
    # scale mode turns in-between greys into 0..99 instead of unknown (map_saver's 205 is just above free)
    meta.update(mode="scale", negate=0)
    path.write_text(yaml.safe_dump(meta))
    scaled = read_map(path)
    assert np.array_equal(scaled.values[values == 100], values[values == 100])
    assert ((scaled.values[values == -1] >= 0) & (scaled.values[values == -1] < 100)).all()
    from PIL import Image

    Image.fromarray(np.full((2, 2), 128, np.uint8)).save(tmp_path / "grey.pgm")
    meta.update(image="grey.pgm")
    path.write_text(yaml.safe_dump(meta))
    assert (read_map(path).values == round(99 * (127 / 255 - 0.196) / (0.65 - 0.196))).all()


def test_rasterize_an_arena():
    arena = load_arena(SMALL)
    grid = rasterize(arena, 0.05)
    assert grid.shape == (20, 20)
    assert grid.values[0].min() == 100 and grid.values[10, 3] == 0  # boundary occupied, inside free


# ---------------------------------------------------------------------------------------------- bad input
def _write(tmp_path, text, name="arena.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, message",
    [
        ("size: [1, 2\n", "not valid YAML"),
        ("- just\n- a list\n", "must be a mapping"),
        ("size: [1]\n", "size must be a list of 2"),
        ("size: [1, 1]\nwalls: [[0, 0, 1]]\n", "walls[0]"),
        ("size: [1, 1]\nwals: []\n", "unknown key"),
        ("size: [1, 1]\nzones: [{name: a}]\n", "zones[0] needs"),
        ("size: [1, 1]\nlandmarks: [{position: [0.5, 0.5], colour: purple}]\n", "colour 'purple'"),
        ("walls: []\n", "needs a 'size'"),
        ("size: [1, 1]\nstart_poses: [[2, 0.5, 0]]\n", "outside the arena"),
        ("size: [1, 1]\nroute: [[0.5, 0.5], [0.5, 1.5]]\n", "route point 1 [0.5, 1.5] is outside the arena"),
        ("size: [1, 1]\nroute: [[0.5]]\n", "route[0]"),
        ("size: [1, 1]\nwalls: [[0.5, 0.5, 0.5, 0.5]]\n", "zero length"),
    ],
)
def test_malformed_arena_file_names_file_and_problem(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(UserError) as error:
        load_arena(path)
    assert str(path) in str(error.value) and message in str(error.value)


@pytest.mark.parametrize(
    "yaml_text, image, message",
    [
        ("image: m.pgm\n", None, "missing key(s) resolution"),
        ("image: nothere.pgm\nresolution: 0.05\n", None, "not found"),
        ("image: m.pgm\nresolution: -1\n", b"P5\n2 2\n255\n\x00\x00\x00\x00", "resolution must be a positive"),
        ("image: m.pgm\nresolution: 0.05\nmode: fuzzy\n", b"P5\n2 2\n255\n\x00\x00\x00\x00", "mode must be one of"),
        ("image: m.pgm\nresolution: 0.05\n", b"not an image at all", "not a readable image"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n", b"P5\n2 2\n255\n\x00\x00\x00\x00", "origin must be"),
    ],
)
def test_malformed_map_names_file_and_problem(tmp_path, yaml_text, image, message):
    if image is not None:
        (tmp_path / "m.pgm").write_bytes(image)
    path = _write(tmp_path, yaml_text, "m.yaml")
    with pytest.raises(UserError) as error:
        read_map(path)
    assert "m.yaml" in str(error.value) or "m.pgm" in str(error.value)
    assert message in str(error.value)


def test_start_pose_inside_a_wall_is_an_error(tmp_path):
    path = _write(tmp_path, "units: cm\nsize: [100, 100]\nwalls: [[50, 0, 50, 100]]\nstart_poses: [[51, 50, 0]]\n")
    with pytest.raises(UserError, match=r"arena.yaml: start pose 0 .* inside a wall"):
        make_world("batched", str(path))
    with pytest.raises(UserError, match="inside a wall"):
        make_world("box2d", str(path))


def test_reset_pose_inside_a_wall_is_an_error():
    world = make_world("batched", n_envs=1)
    with pytest.raises(UserError, match="inside a wall"):
        world.reset(np.random.default_rng(0), poses=np.array([[[0.6, 0.3, 0.0]]]))


def test_robot_larger_than_arena_is_an_error(tmp_path):
    from framework.interfaces import RobotBody

    path = _write(tmp_path, "size: [0.3, 0.3]\n")
    pioneer = RobotBody(
        radius=0.219, axle=0.32, wheel_radius=0.08, max_wheel_speed=1200, metres_per_unit=0.001, motor_units="mm/s"
    )
    with pytest.raises(UserError, match=r"arena.yaml: a robot of diameter 0.438 m does not fit"):
        make_world("batched", str(path), body=pioneer, start="random")


def test_missing_arena_file_is_an_error():
    with pytest.raises(UserError, match="not found"):
        load_arena("no/such/arena.yaml")
