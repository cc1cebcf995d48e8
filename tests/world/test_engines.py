"""Both engines: conformance, kinematics, collisions, and the cross-check (same commands -> same
trajectories in free space; same poses -> same IR readings)."""

import numpy as np
import pytest

from framework.errors import UserError
from framework.testing import check_world
from framework.world.arena import load_arena
from plugins.robots import hardware as hw
from tests.world.conftest import EPUCK_BODY, SMALL, make_world, poses, world_node

ENGINES = ["batched", "box2d"]
OPEN = {"size": [4.0, 4.0], "start_poses": [[2.0, 2.0, 0.0]]}  # free space: 4 x 4 m
SEEDS = [0, 1, 2]

# The E-puck's 8 IR sensors as the engines see them: a cone of 3 rays (+-20 degrees) each, and the
# distance -> value table (kept here so the engine tests do not depend on the sensor plugins' API).
IR_ANGLES = (np.deg2rad(np.array(hw.EPUCK_IR.directions_deg))[:, None] + np.deg2rad([-20.0, 0.0, 20.0])).reshape(-1)
IR_OFFSETS = np.repeat(hw.EPUCK_IR.offsets, 3, axis=0)
IR_TABLE = np.array(hw.EPUCK_IR_TABLE.rows)
IR_RANGE = float(IR_TABLE[-1, 0])


def ir_values(world) -> np.ndarray:
    """Noiseless E-puck IR readings ``[B, R, 8]`` from the world's grouped rays."""
    d = world.cast_rays(IR_ANGLES, IR_OFFSETS, IR_RANGE, group=3)
    return np.where(d >= IR_RANGE, 0.0, np.interp(d, IR_TABLE[:, 0], IR_TABLE[:, 1], right=0.0))


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("seed", SEEDS)
def test_engine_conforms(engine, seed):
    check_world(lambda: make_world(engine, n_envs=3, n_robots=2, start="random"), seed=seed)


@pytest.mark.parametrize("engine", ENGINES)
def test_straight_line_and_turn_in_place(engine):
    world = make_world(engine, OPEN, n_envs=2)
    world.reset(np.random.default_rng(0), poses=poses((1.0, 1.0, 0.0), (2.0, 2.0, np.pi / 2)))
    v = 0.1
    ws = np.array([[[v, v]], [[-v, v]]])
    for _ in range(100):
        world.step(ws)
    p = world.poses
    assert np.allclose(p[0, 0], [1.0 + v * world.dt * 100, 1.0, 0.0], atol=1e-5)
    assert np.allclose(p[1, 0, :2], [2.0, 2.0], atol=1e-5)
    turned = np.pi / 2 + 2 * v / EPUCK_BODY.axle * world.dt * 100
    assert np.isclose(np.angle(np.exp(1j * (p[1, 0, 2] - turned))), 0.0, atol=1e-4)
    assert np.allclose(world.odometer[0, 0], [v * world.dt * 100] * 2, rtol=1e-5)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("mode", ["stop", "slide"])
def test_driving_into_a_wall_crashes(engine, mode):
    world = make_world(engine, SMALL, n_envs=1, collision=mode)
    # facing the inner wall at x = 0.6 at 45 degrees
    world.reset(np.random.default_rng(0), poses=poses((0.45, 0.3, np.pi / 4)))
    crashed_any = False
    for _ in range(150):
        crashed_any |= bool(world.step(np.full((1, 1, 2), 0.1)).any())
    p = world.poses[0, 0]
    assert crashed_any
    assert p[0] <= 0.6 - EPUCK_BODY.radius + 2e-3, "the robot went through the wall"
    if mode == "slide":
        assert p[1] > 0.5, "sliding along the wall should carry the robot up"
    else:
        assert p[1] < 0.5, "a stopped robot stays where it hit"


@pytest.mark.parametrize("engine", ENGINES)
def test_robots_collide_with_each_other(engine):
    world = make_world(engine, OPEN, n_envs=1, n_robots=2)
    world.reset(np.random.default_rng(0), poses=np.array([[[1.5, 2.0, 0.0], [1.7, 2.0, np.pi]]]))
    hits = np.zeros(2, dtype=bool)
    for _ in range(60):
        hits |= world.step(np.full((1, 2, 2), 0.1))[0]
    p = world.poses[0]
    assert hits.all()
    assert np.linalg.norm(p[0, :2] - p[1, :2]) >= 2 * EPUCK_BODY.radius - 2e-3


def test_rays_see_walls_cylinders_and_other_robots():
    world = make_world("batched", SMALL, n_envs=1, n_robots=2)
    world.reset(np.random.default_rng(0), poses=np.array([[[0.3, 0.8, 0.0], [0.3, 0.5, 0.0]]]))
    d = world.cast_rays(np.array([np.pi, -np.pi / 2, np.pi / 2]), np.zeros((3, 2)), 2.0)[0]
    assert np.allclose(d[0], [0.3, 0.3 - EPUCK_BODY.radius, 0.2], atol=1e-5)  # wall, robot 1, top wall
    world.reset(np.random.default_rng(0), poses=np.array([[[0.8, 0.5, np.pi / 2], [0.3, 0.3, 0.0]]]))
    assert np.isclose(world.cast_rays(np.zeros(1), np.zeros((1, 2)), 2.0)[0, 0, 0], 0.3 - 0.05, atol=1e-5)


@pytest.mark.parametrize("n_robots, collision", [(1, "stop"), (3, "slide")])
def test_a_large_batch_gives_each_episode_what_it_gets_alone(n_robots, collision):
    """B = 2000 episodes stepped together (the kernels' blocks of 256 episodes, the last one partial) give
    each episode the same poses, crashes, odometry and rays as the same episode in a world of its own.
    (Speed at large B is measured by bench/world.py, not here.)"""
    arena = load_arena(world_node("epuck_training_maze")["arena"])
    B, T = 2000, 40
    big = make_world("batched", arena, n_envs=B, n_robots=n_robots, start="random", collision=collision)
    big.reset(np.random.default_rng(5))
    start = big.poses
    commands = np.random.default_rng(6).uniform(-0.05, 0.15, (T, B, n_robots, 2))
    crashes = np.array([big.step(c) for c in commands])  # [T, B, R]
    rays = big.cast_rays(IR_ANGLES, IR_OFFSETS, IR_RANGE, group=3)
    assert rays.shape == (B, n_robots, 8) and rays.dtype == np.float32
    assert 0.05 < crashes.any(axis=(0, 2)).mean() < 0.95, "the commands should crash some episodes, not all"
    picks = sorted({0, 1, 255, 256, 1791, 1792, 1999, *np.random.default_rng(7).choice(B, 12, replace=False)})
    for b in picks:
        solo = make_world("batched", arena, n_envs=1, n_robots=n_robots, collision=collision)
        solo.reset(np.random.default_rng(0), poses=start[b : b + 1])
        solo_crashes = np.array([solo.step(c[b : b + 1])[0] for c in commands])
        assert np.array_equal(solo_crashes, crashes[:, b]), f"episode {b}: crashes differ"
        assert np.allclose(solo.poses[0], big.poses[b], atol=1e-6), f"episode {b}: poses differ"
        assert np.allclose(solo.odometer[0], big.odometer[b], atol=1e-6)
        assert np.allclose(solo.cast_rays(IR_ANGLES, IR_OFFSETS, IR_RANGE, group=3)[0], rays[b], atol=1e-6)


# ------------------------------------------------------------------------------------------- cross-check
def cross_check_trajectories(steps=200, n_envs=8, seed=0):
    """Max position (m) and heading (rad) difference of the two engines under the same random commands
    in free space (4 x 4 m, no wall within reach)."""
    rng = np.random.default_rng(seed)
    start = np.concatenate([rng.uniform(1.8, 2.2, (n_envs, 1, 2)), rng.uniform(-np.pi, np.pi, (n_envs, 1, 1))], -1)
    commands = rng.uniform(-0.12, 0.12, (steps, n_envs, 1, 2))
    out = []
    for engine in ENGINES:
        world = make_world(engine, OPEN, n_envs=n_envs)
        world.reset(np.random.default_rng(0), poses=start)
        traj = []
        for c in commands:
            world.step(c)
            traj.append(world.poses)
        out.append(np.array(traj))
    a, b = out
    dpos = np.linalg.norm(a[..., :2] - b[..., :2], axis=-1).max()
    dth = np.abs(np.angle(np.exp(1j * (a[..., 2] - b[..., 2])))).max()
    return float(dpos), float(dth)


def cross_check_ir(n=300, seed=0):
    """Max IR difference (raw units, noiseless) and max ray difference (m) of the two engines at the
    same random poses in the E-puck training maze."""
    arena = load_arena(world_node("epuck_training_maze")["arena"])
    picker = make_world("batched", arena, n_envs=n, start="random", clearance=0.001)
    picker.reset(np.random.default_rng(seed))
    p = picker.poses
    values, rays = [], []
    for engine in ENGINES:
        world = make_world(engine, arena, n_envs=n)
        world.reset(np.random.default_rng(0), poses=p)
        values.append(ir_values(world))
        rays.append(world.cast_rays(IR_ANGLES, IR_OFFSETS, 0.5))
    return (
        float(np.abs(values[0] - values[1]).max()),
        float(np.abs(rays[0] - rays[1]).max()),
        int((values[0] > 0).sum()),
    )


@pytest.mark.parametrize("seed", SEEDS)
def test_engines_agree_in_free_space(seed):
    dpos, dth = cross_check_trajectories(seed=seed)
    assert dpos < 1e-4 and dth < 1e-4, (dpos, dth)


@pytest.mark.parametrize("seed", SEEDS)
def test_engines_agree_on_ir_at_the_same_poses(seed):
    dvalue, dray, active = cross_check_ir(seed=seed)
    assert active > 100, "the poses should put many sensors near walls"
    assert dray < 1e-4 and dvalue < 1.0, (dvalue, dray)


if __name__ == "__main__":  # prints the numbers quoted in the notes
    print("trajectories (max position m, max heading rad):", cross_check_trajectories())
    print("IR (max value difference, max ray difference m, active readings):", cross_check_ir())


def test_box2d_robot_pushes_another():
    """Real contacts: a driving robot pushes a standing one ahead of it."""
    world = make_world("box2d", OPEN, n_envs=1, n_robots=2, collision="slide")
    world.reset(np.random.default_rng(0), poses=np.array([[[1.5, 2.0, 0.0], [1.62, 2.0, 0.0]]]))
    speeds = np.array([[[0.1, 0.1], [0.0, 0.0]]])
    for _ in range(100):
        world.step(speeds)
    p = world.poses[0]
    assert p[1, 0] > 1.62 + 0.1 and abs(p[1, 1] - 2.0) < 0.02  # pushed 13 cm in 3.2 s
    assert np.linalg.norm(p[0, :2] - p[1, :2]) >= 2 * EPUCK_BODY.radius - 2e-3


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("seed", SEEDS)
def test_grouped_rays_are_the_nearest_of_each_group(engine, seed):
    world = make_world(engine, SMALL, n_envs=5, start="random")
    world.reset(np.random.default_rng(seed))
    angles = np.linspace(-np.pi, np.pi, 12, endpoint=False)
    offsets = np.zeros((12, 2))
    single = world.cast_rays(angles, offsets, 0.5)
    grouped = world.cast_rays(angles, offsets, 0.5, group=3)
    assert grouped.shape == (5, 1, 4)
    assert np.allclose(grouped, single.reshape(5, 1, 4, 3).min(axis=-1))
    with pytest.raises(ValueError, match="groups of 5"):
        world.cast_rays(angles, offsets, 0.5, group=5)


def test_box2d_robot_pushes_a_movable_object():
    arena = {"size": [4.0, 4.0], "movables": [[1.65, 2.0, 0.03, 0.05]]}
    world = make_world("box2d", arena, n_envs=2)
    world.reset(np.random.default_rng(0), poses=poses((1.5, 2.0, 0.0), (1.5, 3.0, 0.0)))
    crashed = False
    for _ in range(100):
        crashed |= bool(world.step(np.full((2, 1, 2), 0.1)).any())
    moved = world.movable_positions[:, 0]
    assert moved[0, 0] > 1.65 + 0.15 and np.isclose(moved[1, 0], 1.65), moved  # pushed by episode 0 only
    assert not crashed, "pushing an object is not a crash"
    with pytest.raises(UserError, match="movable objects need world.engine=box2d"):
        make_world("batched", arena)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("seed", SEEDS)
def test_engine_conforms_on_a_ros_map(engine, seed):
    check_world(
        lambda: make_world(engine, {"map": "lse_arena.yaml"}, n_envs=2, start="random", clearance=0.05), seed=seed
    )
