"""Sensors and preprocessors: conformance, response curves, noise under a seed, occlusion."""

import numpy as np
import pytest

from framework.testing import check_sensor
from plugins.robots import hardware as hw
from plugins.sensors.camera import Camera
from plugins.sensors.ground import Ground
from plugins.sensors.ir import IRProximity
from plugins.sensors.laser import Laser
from plugins.sensors.light import PassiveLight
from plugins.sensors.odometry import Odometry
from plugins.sensors.preprocess import MotorQuantise, Pairing, Perception, Proximity
from tests.world.conftest import SMALL, make_world, poses

OPEN = {"size": [4.0, 4.0]}

SENSORS = {
    "ir_epuck": lambda: IRProximity("epuck"),
    "ir_khepera": lambda: IRProximity("khepera"),
    "light": lambda: PassiveLight("khepera"),
    "ground": lambda: Ground("epuck", flip_probability=0.1),
    "camera": lambda: Camera("epuck", miss_probability=0.1),
    "laser": lambda: Laser(beams=31),
    "odometry": lambda: Odometry(diameter_mismatch=0.01, random_error=0.01),
}


@pytest.fixture
def world():
    w = make_world("batched", SMALL, n_envs=4, n_robots=2, start="random", mounted_lights=[0])
    w.reset(np.random.default_rng(0))
    for _ in range(3):
        w.step(np.full((4, 2, 2), 0.05))
    return w


@pytest.mark.parametrize("name", sorted(SENSORS))
def test_sensor_conforms(name, world):
    check_sensor(SENSORS[name](), world)


@pytest.mark.parametrize("name", ["ir_epuck", "light", "camera", "laser", "odometry"])
def test_noise_is_seeded(name, world):
    a, b = SENSORS[name](), SENSORS[name]()
    a.reset(np.random.default_rng(5))
    b.reset(np.random.default_rng(5))
    if name == "odometry":
        a.read(world), b.read(world)
        world.step(np.full((4, 2, 2), 0.05))
    assert np.array_equal(a.read(world), b.read(world))
    c = SENSORS[name]()
    c.reset(np.random.default_rng(6))
    if name == "odometry":  # both read from the same odometer state: only the noise tells them apart
        c.read(world)
        world.step(np.full((4, 2, 2), 0.05))
    assert not np.array_equal(a.read(world), c.read(world))


def test_epuck_ir_follows_the_lookup_table():
    ir = IRProximity("epuck", noise_scale=0.0, rays_per_sensor=1)
    table = np.array(hw.EPUCK_IR_TABLE.rows)
    for d, expected in [(0.01, 1465.73), (0.02, 383.84), (0.07, 67.19), (0.09, 0.0)]:
        # sensor ps7 (front-left, +17.1 deg at (3.0, 1.0) cm): put a wall straight along its ray
        w2 = make_world("batched", {"size": [4.0, 4.0], "walls": [[1.0, 0.0, 1.0, 4.0]]}, n_envs=1)
        heading = -np.deg2rad(17.1)
        x = 1.0 - d * np.cos(0) - (0.03 * np.cos(heading) - 0.01 * np.sin(heading))
        w2.reset(np.random.default_rng(0), poses=poses((x, 2.0, heading)))
        value = ir.read(w2)[0, 0, 7]
        assert np.isclose(value, expected, rtol=1e-3, atol=0.5), (d, value, expected)
    assert ir.response(np.array([0.0]))[0] == 4095 and ir.max_range == 0.08
    assert table[-1, 0] == 0.08


def test_ir_noise_is_relative_and_clipped():
    w = make_world("batched", {"size": [4.0, 4.0], "walls": [[1.0, 0.0, 1.0, 4.0]]}, n_envs=2000)
    w.reset(np.random.default_rng(0), poses=np.tile([[[0.95, 2.0, 0.0]]], (2000, 1, 1)))
    ir = IRProximity("epuck", noise_scale=1.0, rays_per_sensor=1)
    ir.reset(np.random.default_rng(0))
    v = ir.read(w)[:, 0, 0]  # ps0 at -17 deg: its ray hits the wall at a fixed distance
    clean = IRProximity("epuck", noise_scale=0.0, rays_per_sensor=1).read(w)[0, 0, 0]
    assert abs(v.mean() - clean) < 0.01 * clean and 0.005 * clean < v.std() < 0.1 * clean
    assert (v >= 0).all() and (v <= 4095).all()


def test_light_falls_off_and_is_occluded_by_walls():
    arena = {"units": "cm", "size": [100, 100], "walls": [[50, 40, 50, 60]],
             "lights": [{"position": [40, 50], "height": 3, "intensity": 1.0}]}
    w = make_world("batched", arena, n_envs=3)
    # facing the light from 10 cm, from 30 cm (out of range), and behind the wall
    w.reset(np.random.default_rng(0), poses=poses((0.30, 0.5, 0.0), (0.10, 0.5, 0.0), (0.60, 0.5, np.pi)))
    light = PassiveLight("khepera", noise=0.0)
    front = light.read(w)[:, 0, 2:4].max(axis=1)  # the two front sensors
    assert front[0] > 0.2 and front[1] == 0.0 and front[2] == 0.0


def test_leader_bulb_is_seen_by_followers_not_by_itself():
    w = make_world("batched", OPEN, n_envs=1, n_robots=2, mounted_lights=[0])
    w.reset(np.random.default_rng(0), poses=np.array([[[2.0, 2.0, 0.0], [1.9, 2.0, 0.0]]]))
    light = PassiveLight("khepera", noise=0.0).read(w)[0]
    assert light[1].max() > 0.3 and light[0].max() == 0.0


def test_ground_sensor_inside_floor_zone_only():
    w = make_world("batched", SMALL, n_envs=2)
    w.reset(np.random.default_rng(0), poses=poses((0.2, 0.2, 0.0), (0.4, 0.75, 0.0)))  # home (floor), hidden
    g = Ground("khepera").read(w)[:, 0, 0]
    assert g.tolist() == [1.0, 0.0]
    assert w.in_zones()[:, 0].tolist() == [[True, False], [False, True]]


def test_camera_reports_colour_and_bearing_without_distance():
    w = make_world("batched", SMALL, n_envs=3)
    # red landmark at (2.5, 50) cm: looking at it, looking away, and with it 0.2 rad to the left
    w.reset(np.random.default_rng(0), poses=poses((0.3, 0.5, np.pi), (0.3, 0.5, 0.0), (0.3, 0.5, np.pi - 0.2)))
    cam = Camera("epuck", bearing_noise=0.0)
    out = cam.read(w)[:, 0]
    assert out.shape == (3, 6)
    assert out[0, 0] == 1 and abs(out[0, 3]) <= cam.pixel
    assert out[1, 0] == 0 and out[1, 3] == 0
    # turned 0.2 rad clockwise from it, the landmark is 0.2 rad to the left (plus the camera's 3 cm parallax)
    assert out[2, 0] == 1 and np.isclose(out[2, 3], 0.2, atol=2 * cam.pixel)
    assert 2 * cam.half_fov == pytest.approx(0.94) and cam.width_px == 52


def test_camera_landmark_hidden_behind_a_wall():
    arena = {"units": "cm", "size": [100, 100], "walls": [[20, 40, 20, 60]],
             "landmarks": [{"position": [2.5, 50], "size": 5, "colour": "blue"}]}
    w = make_world("batched", arena, n_envs=1)
    w.reset(np.random.default_rng(0), poses=poses((0.5, 0.5, np.pi)))
    assert Camera("epuck", bearing_noise=0.0).read(w)[0, 0, 2] == 0


def test_laser_ranges_and_noise():
    w = make_world("batched", OPEN, n_envs=1)
    w.reset(np.random.default_rng(0), poses=poses((1.0, 2.0, 0.0)))
    laser = Laser(beams=181, noise=0.0)
    d = laser.read(w)[0, 0]
    assert np.isclose(d[90], 3.0, atol=1e-4) and np.isclose(d[0], 2.0, atol=1e-4) and np.isclose(d[180], 2.0, atol=1e-4)
    noisy = Laser(beams=181, noise=0.01)
    noisy.reset(np.random.default_rng(0))
    assert 0.005 < np.std(noisy.read(w)[0, 0] - d) < 0.02


def test_odometry_systematic_drift_and_random_error():
    """A diameter mismatch curves the dead-reckoned path away from the true straight one (Fig. 2.2)."""
    def drive(mismatch, random_error, seed=0):
        w = make_world("batched", OPEN, n_envs=1)
        w.reset(np.random.default_rng(0), poses=poses((0.5, 2.0, 0.0)))
        odo = Odometry(diameter_mismatch=mismatch, random_error=random_error)
        odo.reset(np.random.default_rng(seed))
        odo.read(w)
        total = np.zeros(3)
        for _ in range(200):
            w.step(np.full((1, 1, 2), 0.1))
            total += odo.read(w)[0, 0]
        return w.poses[0, 0], odo.estimate[0, 0], total

    true, est, total = drive(0.0, 0.0)
    assert np.allclose(true, est, atol=1e-5) and np.isclose(total[0], 0.64, atol=1e-4)
    _, est, _ = drive(0.02, 0.0)
    assert est[2] > 0.2 and est[1] > true[1] + 0.05  # the right wheel seems faster: drifts left
    _, a, _ = drive(0.0, 0.01, seed=1)
    _, b, _ = drive(0.0, 0.01, seed=2)
    assert not np.allclose(a, b) and np.linalg.norm(a[:2] - true[:2]) < 0.1


def test_perception_table_1_1():
    p = Perception()
    raw = np.array([0, 50, 51, 300, 301, 500, 501, 1000, 1001, 2000, 2001, 3000, 3001, 4095])
    assert p(raw).tolist() == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6]
    assert [p.names[int(i)] for i in p(np.array([10, 700, 3500]))] == ["NOWHERE", "FAR", "CRASHED"]


def test_pairing_and_quantisation():
    pair = Pairing()
    x = np.arange(8, dtype=float)[None, :]
    assert pair.size(8) == 3 and pair(x).tolist() == [[6.0, 7.0, 2.0]]  # left (5,6), front (7,0), right (1,2)
    q = MotorQuantise()
    assert q(np.array([-1000, -350, -250, 0, 60, 260, 420, 1000])).tolist() == \
        [-500, -500, -100, -100, 200, 300, 500, 500]
    assert Proximity(2.0)(np.array([0.0, 1.0, 3.0])).tolist() == [1.0, 0.5, 0.0]


def test_pairing_sectors_split_a_scan():
    pair = Pairing(sectors=4)
    assert pair.size(180) == 4
    scan = np.zeros((2, 180))
    scan[:, 100] = 0.7
    assert np.allclose(pair(scan), [[0.0, 0.0, 0.7, 0.0]] * 2)
