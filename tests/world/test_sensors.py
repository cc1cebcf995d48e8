"""Sensors and preprocessors: conformance, mounting on any robot, response curves, noise under a
seed, occlusion."""

import numpy as np
import pytest

from framework.build import resolve
from framework.errors import ComponentError, ConfigError
from framework.interfaces import RobotHardware
from framework.testing import check_sensor
from plugins.robots import default_hardware
from plugins.robots import hardware as hw
from plugins.sensors import (
    Camera,
    CameraConfig,
    Ground,
    GroundConfig,
    IRProximity,
    IRProximityConfig,
    Laser,
    LaserConfig,
    MotorQuantise,
    MotorQuantiseConfig,
    Odometry,
    OdometryConfig,
    Pairing,
    PairingConfig,
    PassiveLight,
    PassiveLightConfig,
    Perception,
    PerceptionConfig,
    Proximity,
    ProximityConfig,
)
from tests.world.conftest import SMALL, make_world, poses

OPEN = {"size": [4.0, 4.0]}
SCHEMAS = {
    IRProximity: IRProximityConfig,
    PassiveLight: PassiveLightConfig,
    Ground: GroundConfig,
    Camera: CameraConfig,
    Laser: LaserConfig,
    Odometry: OdometryConfig,
    Perception: PerceptionConfig,
    Pairing: PairingConfig,
    MotorQuantise: MotorQuantiseConfig,
    Proximity: ProximityConfig,
}


def make(cls, **params):
    """``cls`` built from its schema holding ``params`` (the schema holds the defaults; constructors take it)."""
    return cls(SCHEMAS[cls](**params))


def hardware(robot: str) -> RobotHardware:
    """The hardware description of a robot as configured by default."""
    return default_hardware(robot)


def mounted(cls, robot: str = "epuck", **params):
    sensor = make(cls, **params)
    sensor.mount(hardware(robot))
    return sensor


SENSORS = {  # name: (class, robot, parameters)
    "ir_epuck": (IRProximity, "epuck", {}),
    "ir_khepera": (IRProximity, "khepera", {}),
    "light": (PassiveLight, "khepera", {}),
    "light_epuck": (PassiveLight, "epuck", {}),
    "ground": (Ground, "epuck", {"flip_probability": 0.1}),
    "camera": (Camera, "epuck", {"miss_probability": 0.1}),
    "laser": (Laser, "pioneer2", {"beams": 31}),
    "odometry": (Odometry, "epuck", {"diameter_mismatch": 0.01, "random_error": 0.01}),
}


def sensor_of(name):
    cls, robot, params = SENSORS[name]
    return mounted(cls, robot, **params)


@pytest.fixture
def world():
    w = make_world("batched", SMALL, n_envs=4, n_robots=2, start="random", mounted_lights=[0])
    w.reset(np.random.default_rng(0))
    for _ in range(3):
        w.step(np.full((4, 2, 2), 0.05))
    return w


@pytest.mark.parametrize("name", sorted(SENSORS))
def test_sensor_conforms(name, world):
    cls, robot, params = SENSORS[name]
    check_sensor(make(cls, **params), world, hardware=hardware(robot))


# Which kinds each robot physically has; everything else needs its positions given explicitly.
HAS = {
    "epuck": {IRProximity, PassiveLight, Camera, Ground, Odometry},
    "khepera": {IRProximity, PassiveLight, Ground, Odometry},
    "pioneer2": {Laser, Odometry},
}
EXPLICIT = {
    IRProximity: {
        "positions": [[0.03, 0.0], [0.0, 0.03]],
        "angles_deg": [0.0, 90.0],
        "table": [[0.0, 100.0, 0.0], [0.1, 0.0, 0.0]],
    },
    PassiveLight: {"positions": [[0.03, 0.0]], "angles_deg": [0.0], "range": 0.3},
    Camera: {"position": [0.03, 0.0], "half_fov": 0.5, "width_px": 40},
    Ground: {"positions": [[0.0, 0.0]]},
    Laser: {"position": [0.0, 0.0], "beams": 7, "fov_deg": 90.0, "max_range": 2.0},
    Odometry: {},
}


@pytest.mark.parametrize("robot", sorted(HAS))
@pytest.mark.parametrize("cls", sorted(EXPLICIT, key=lambda c: c.__name__), ids=lambda c: c.__name__)
def test_any_sensor_mounts_on_any_robot(robot, cls, world):
    """A robot's own hardware suffices for the kinds it has; with explicit positions every sensor mounts on
    every robot; otherwise one line naming the robot, the sensor and the parameters to give."""
    if cls in HAS[robot]:
        check_sensor(make(cls), world, hardware=hardware(robot))
    else:
        with pytest.raises(ConfigError) as error:
            make(cls).mount(hardware(robot))
        message = str(error.value)
        assert f"robot '{robot}'" in message and f"sensor '{cls.name}'" in message and "give the sensor" in message
        assert "\n" not in message
        for key in EXPLICIT[cls]:
            assert key in message
    check_sensor(make(cls, **EXPLICIT[cls]), world, hardware=hardware(robot))


def test_mounts_come_from_the_hardware_description():
    ir = mounted(IRProximity, "khepera", channels=[0, 1, 2, 3, 4, 5])
    assert ir.spec.channels == 6 and ir.max_value == hw.KHEPERA_IR_TABLE.max_value
    assert np.allclose(ir.angles, np.deg2rad(hw.KHEPERA_IR.directions_deg[:6]))
    assert mounted(IRProximity, "epuck").spec.high == 4095
    cam = mounted(Camera, "epuck")
    assert (cam.half_fov, cam.width_px) == (hw.EPUCK_CAMERA_HALF_FOV, hw.EPUCK_CAMERA_WIDTH_PX)
    assert mounted(Camera, "epuck", width_px=26).width_px == 26  # an explicit parameter wins over the mount
    assert mounted(Laser, "pioneer2").spec.channels == hw.LASER_BEAMS
    assert mounted(Odometry, "pioneer2").axle == hw.PIONEER_AXLE
    with pytest.raises(ConfigError, match=r"channels \[8\] outside 0..7 \(robot 'epuck' has 8 IR sensors\)"):
        mounted(IRProximity, "epuck", channels=[0, 8])


def test_unmounted_or_unreset_sensor_is_a_clear_error(world):
    ir = make(IRProximity)
    with pytest.raises(ComponentError, match="sensor 'ir_proximity' is not mounted"):
        ir.spec
    with pytest.raises(ComponentError, match="sensor 'ir_proximity' read before mount"):
        ir.read(world)
    ir.mount(hardware("epuck"))
    with pytest.raises(ComponentError, match=r"sensor 'ir_proximity' drew noise before reset\(rng\)"):
        ir.read(world)  # today's silent seed 0 is gone
    ir.reset(np.random.default_rng(0))
    assert ir.read(world).shape == (4, 2, 8)
    assert mounted(IRProximity, noise_scale=0.0).read(world).shape == (4, 2, 8)  # no noise, no generator needed


@pytest.mark.parametrize("name", ["ir_epuck", "light", "camera", "laser", "odometry"])
def test_noise_is_seeded(name, world):
    a, b = sensor_of(name), sensor_of(name)
    a.reset(np.random.default_rng(5))
    b.reset(np.random.default_rng(5))
    if name == "odometry":
        a.read(world), b.read(world)
        world.step(np.full((4, 2, 2), 0.05))
    assert np.array_equal(a.read(world), b.read(world))
    c = sensor_of(name)
    c.reset(np.random.default_rng(6))
    if name == "odometry":  # both read from the same odometer state: only the noise tells them apart
        c.read(world)
        world.step(np.full((4, 2, 2), 0.05))
    assert not np.array_equal(a.read(world), c.read(world))


def test_epuck_ir_follows_the_lookup_table():
    ir = mounted(IRProximity, noise_scale=0.0, rays_per_sensor=1)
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
    ir = mounted(IRProximity, noise_scale=1.0, rays_per_sensor=1)
    ir.reset(np.random.default_rng(0))
    v = ir.read(w)[:, 0, 0]  # ps0 at -17 deg: its ray hits the wall at a fixed distance
    clean = mounted(IRProximity, noise_scale=0.0, rays_per_sensor=1).read(w)[0, 0, 0]
    assert abs(v.mean() - clean) < 0.01 * clean and 0.005 * clean < v.std() < 0.1 * clean
    assert (v >= 0).all() and (v <= 4095).all()


def test_light_falls_off_and_is_occluded_by_walls():
    arena = {
        "units": "cm",
        "size": [100, 100],
        "walls": [[50, 40, 50, 60]],
        "lights": [{"position": [40, 50], "height": 3, "intensity": 1.0}],
    }
    w = make_world("batched", arena, n_envs=3)
    # facing the light from 10 cm, from 30 cm (out of range), and behind the wall
    w.reset(np.random.default_rng(0), poses=poses((0.30, 0.5, 0.0), (0.10, 0.5, 0.0), (0.60, 0.5, np.pi)))
    light = mounted(PassiveLight, "khepera", noise=0.0)
    front = light.read(w)[:, 0, 2:4].max(axis=1)  # the two front sensors
    assert front[0] > 0.2 and front[1] == 0.0 and front[2] == 0.0


def test_leader_bulb_is_seen_by_followers_not_by_itself():
    w = make_world("batched", OPEN, n_envs=1, n_robots=2, mounted_lights=[0])
    w.reset(np.random.default_rng(0), poses=np.array([[[2.0, 2.0, 0.0], [1.9, 2.0, 0.0]]]))
    light = mounted(PassiveLight, "khepera", noise=0.0).read(w)[0]
    assert light[1].max() > 0.3 and light[0].max() == 0.0


def test_light_readings_kernel_is_the_modules_model_in_numpy():
    """The compiled readings are the module docstring's model, to the bit, as numpy gives it: own bulb
    0, behind the sensor 0, beyond the range 0, hidden sources 0, the sources summed as numpy sums."""
    from plugins.sensors.light import light_readings

    rng = np.random.default_rng(3)
    B, R, K, Q = 40, 3, 8, 3
    points = rng.uniform(0.0, 0.4, (B, R, K, 2))
    headings = rng.uniform(-np.pi, np.pi, (B, R)).astype(np.float32)
    angles = rng.uniform(-np.pi, np.pi, K)
    sources = np.concatenate([rng.uniform(0.0, 0.4, (B, Q, 2)), rng.uniform(0.0, 0.05, (B, Q, 1))], axis=-1)
    intensity, carrier, height, reach, sd = rng.uniform(0.5, 1.0, Q), np.array([-1, 0, 2]), 0.01, 0.2, 0.01
    visible = rng.random((B, R, K, Q)) < 0.8
    noise = rng.standard_normal(B * R * K)
    out = np.empty(B * R * K, np.float32)
    light_readings(points, headings, sources, intensity, carrier, visible, noise, out, angles, height, reach, sd)
    rel = sources[:, None, None, :, :2] - points[:, :, :, None, :]
    dist = np.sqrt((rel**2).sum(-1) + (sources[:, None, None, :, 2] - height) ** 2)
    heading = headings[:, :, None] + angles
    cos_phi = (rel[..., 0] * np.cos(heading)[..., None] + rel[..., 1] * np.sin(heading)[..., None]) / np.maximum(
        np.hypot(rel[..., 0], rel[..., 1]), 1e-9
    )
    gain = intensity * np.maximum(cos_phi, 0.0) * np.clip(1.0 - dist / reach, 0.0, 1.0) ** 2
    gain = np.where(carrier[None, None, None, :] == np.arange(R)[None, :, None, None], 0.0, gain) * visible
    expected = np.clip(gain.sum(-1) + sd * noise.reshape(B, R, K), 0.0, 1.0).astype(np.float32)
    np.testing.assert_array_equal(out.reshape(B, R, K), expected)
    lit = (gain > 0).sum(-1)
    assert (lit == 0).any() and (lit >= 2).any()  # dark sensors and sums of several sources are exercised


def test_the_compiled_floor_and_light_queries_equal_the_worlds_numpy_answers():
    """``floor_kernel`` and ``light_kernel`` fill what ``on_floor``, ``sensor_points``, ``light_sources``
    and ``line_of_sight`` give, to the bit: the per-step read and the compiled blocks feed the ground and
    light kernels the same arrays. Robots around SMALL's wall, a lamp and the leader's bulb: lit,
    hidden and floor points all occur."""
    arena = {**SMALL, "lights": [{"position": [50, 40], "height": 3, "intensity": 1.0}]}
    w = make_world("batched", arena, n_envs=80, n_robots=3, mounted_lights=[0])
    rng = np.random.default_rng(0)
    left, right = rng.uniform(0.1, 0.55, (80, 3)), rng.uniform(0.65, 0.75, (80, 3))  # either side of the wall
    x = np.where(rng.random((80, 3)) < 0.5, left, right)
    start = np.stack([x, rng.uniform(0.05, 0.65, (80, 3)), rng.uniform(-3, 3, (80, 3))], -1)
    w.reset(rng, poses=start)
    ground, light = mounted(Ground, "khepera"), mounted(PassiveLight, "khepera")
    kernel, (on_floor,) = w.floor_kernel(ground.offsets)
    kernel.function(*kernel.state)
    np.testing.assert_array_equal(on_floor, w.on_floor(ground.offsets))
    assert on_floor.any() and not on_floor.all()
    kernel, (points, headings, sources, intensity, carrier, visible) = w.light_kernel(light.offsets, light.range)
    kernel.function(*kernel.state)
    np.testing.assert_array_equal(points, w.sensor_points(light.offsets))
    np.testing.assert_array_equal(headings, w.poses[..., 2])
    for mine, theirs in zip((sources, intensity, carrier), w.light_sources()):
        np.testing.assert_array_equal(mine, theirs)
    rel = sources[:, None, None, :, :2] - points[:, :, :, None, :]
    near = (rel**2).sum(-1) < light.range**2
    idx = np.nonzero(near)
    assert not visible[~near].any()
    np.testing.assert_array_equal(visible[idx], w.line_of_sight(points[idx[:3]], sources[idx[0], idx[3], :2]))
    assert visible[idx].any() and not visible[idx].all()


def test_ground_sensor_inside_floor_zone_only():
    w = make_world("batched", SMALL, n_envs=2)
    w.reset(np.random.default_rng(0), poses=poses((0.2, 0.2, 0.0), (0.4, 0.75, 0.0)))  # home (floor), hidden
    g = mounted(Ground, "khepera").read(w)[:, 0, 0]
    assert g.tolist() == [1.0, 0.0]
    assert w.in_zones()[:, 0].tolist() == [[True, False], [False, True]]


def test_camera_reports_colour_and_bearing_without_distance():
    w = make_world("batched", SMALL, n_envs=3)
    # red landmark at (2.5, 50) cm: looking at it, looking away, and with it 0.2 rad to the left
    w.reset(np.random.default_rng(0), poses=poses((0.3, 0.5, np.pi), (0.3, 0.5, 0.0), (0.3, 0.5, np.pi - 0.2)))
    cam = mounted(Camera, bearing_noise=0.0)
    out = cam.read(w)[:, 0]
    assert out.shape == (3, 6)
    assert out[0, 0] == 1 and abs(out[0, 3]) <= cam.pixel
    assert out[1, 0] == 0 and out[1, 3] == 0
    # turned 0.2 rad clockwise from it, the landmark is 0.2 rad to the left (plus the camera's 3 cm parallax)
    assert out[2, 0] == 1 and np.isclose(out[2, 3], 0.2, atol=2 * cam.pixel)
    assert 2 * cam.half_fov == pytest.approx(0.94) and cam.width_px == 52


def test_camera_landmark_hidden_behind_a_wall():
    arena = {
        "units": "cm",
        "size": [100, 100],
        "walls": [[20, 40, 20, 60]],
        "landmarks": [{"position": [2.5, 50], "size": 5, "colour": "blue"}],
    }
    w = make_world("batched", arena, n_envs=1)
    w.reset(np.random.default_rng(0), poses=poses((0.5, 0.5, np.pi)))
    assert mounted(Camera, bearing_noise=0.0).read(w)[0, 0, 2] == 0


def test_laser_ranges_and_noise():
    w = make_world("batched", OPEN, n_envs=1)
    w.reset(np.random.default_rng(0), poses=poses((1.0, 2.0, 0.0)))
    laser = mounted(Laser, "pioneer2", beams=181, noise=0.0)
    d = laser.read(w)[0, 0]
    assert np.isclose(d[90], 3.0, atol=1e-4) and np.isclose(d[0], 2.0, atol=1e-4) and np.isclose(d[180], 2.0, atol=1e-4)
    noisy = mounted(Laser, "pioneer2", beams=181, noise=0.01)
    noisy.reset(np.random.default_rng(0))
    assert 0.005 < np.std(noisy.read(w)[0, 0] - d) < 0.02


def test_odometry_systematic_drift_and_random_error():
    """A diameter mismatch curves the dead-reckoned path away from the true straight one (Fig. 2.2)."""

    def drive(mismatch, random_error, seed=0):
        w = make_world("batched", OPEN, n_envs=1)
        w.reset(np.random.default_rng(0), poses=poses((0.5, 2.0, 0.0)))
        odo = mounted(Odometry, diameter_mismatch=mismatch, random_error=random_error)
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
    p = make(Perception)
    raw = np.array([0, 50, 51, 300, 301, 500, 501, 1000, 1001, 2000, 2001, 3000, 3001, 4095])
    assert p(raw).tolist() == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6]
    assert [p.names[int(i)] for i in p(np.array([10, 700, 3500]))] == ["NOWHERE", "FAR", "CRASHED"]


def test_pairing_and_quantisation():
    pair = make(Pairing)
    x = np.arange(8, dtype=float)[None, :]
    assert pair.size(8) == 3 and pair(x).tolist() == [[6.0, 7.0, 2.0]]  # left (5,6), front (7,0), right (1,2)
    q = make(MotorQuantise)
    assert q(np.array([-1000, -350, -250, 0, 60, 260, 420, 1000])).tolist() == [
        -500,
        -500,
        -100,
        -100,
        200,
        300,
        500,
        500,
    ]
    assert make(Proximity, range=2.0)(np.array([0.0, 1.0, 3.0])).tolist() == [1.0, 0.5, 0.0]


def test_pairing_sectors_split_a_scan():
    pair = make(Pairing, sectors=4)
    assert pair.size(180) == 4
    scan = np.zeros((2, 180))
    scan[:, 100] = 0.7
    assert np.allclose(pair(scan), [[0.0, 0.0, 0.7, 0.0]] * 2)


@pytest.mark.parametrize(
    "name, node, message",
    [
        (
            "camera",
            {"plugin": "camera", "miss_probability": 1.5},
            "miss_probability: must be <= 1, got 1.5 (sensor 'camera')",
        ),
        ("camera", {"plugin": "camera", "colours": []}, "colours: name at least one landmark colour (sensor 'camera')"),
        ("camera", {"plugin": "camera", "width_px": 0}, "width_px: must be >= 1, got 0 (sensor 'camera')"),
        ("camera", {"plugin": "camera", "position": [0.03]}, "position: [x, y] (m), got [0.03] (sensor 'camera')"),
        (
            "ir",
            {"plugin": "ir_proximity", "rays_per_sensor": 0},
            "rays_per_sensor: must be >= 1, got 0 (sensor 'ir_proximity')",
        ),
        (
            "ir",
            {"plugin": "ir_proximity", "channels": [0, -1]},
            "channels: must be >= 0, got [0, -1] (sensor 'ir_proximity')",
        ),
        (
            "ir",
            {"plugin": "ir_proximity", "positions": [[0.03, 0.0]]},
            "angles_deg: positions given without angles_deg (one direction per position) (sensor 'ir_proximity')",
        ),
        (
            "ir",
            {"plugin": "ir_proximity", "positions": [[0.03, 0.0]], "angles_deg": [0.0, 90.0]},
            "angles_deg: 2 angles for 1 positions (sensor 'ir_proximity')",
        ),
        (
            "ir",
            {"plugin": "ir_proximity", "table": [[0.05, 100.0, 0.0], [0.01, 0.0, 0.0]]},
            "table: rows of [distance m, value, relative sigma] with increasing distances, got [[0.05, 100.0, 0.0], "
            "[0.01, 0.0, 0.0]] (sensor 'ir_proximity')",
        ),
        ("light", {"plugin": "light", "range": 0.0}, "range: must be > 0, got 0.0 (sensor 'light')"),
        (
            "ground",
            {"plugin": "ground", "flip_probability": -0.1},
            "flip_probability: must be >= 0, got -0.1 (sensor 'ground')",
        ),
        ("laser", {"plugin": "laser", "beams": 0}, "beams: must be >= 1, got 0 (sensor 'laser')"),
        (
            "odometry",
            {"plugin": "odometry", "random_error": -0.01},
            "random_error: must be >= 0, got -0.01 (sensor 'odometry')",
        ),
    ],
)
def test_a_sensor_value_out_of_range_is_refused_with_the_config_naming_its_key(registry, name, node, message):
    """Checked by the sensor's schema with the robot's node (so ``--cfg job`` refuses it), in one line."""
    with pytest.raises(ConfigError) as error:
        resolve("robot", {"plugin": "epuck", "sensors": {name: node}}, registry)
    assert str(error.value) == f"robot.sensors.{name}.{message}"


@pytest.mark.parametrize(
    "node, message",
    [
        (
            {"plugin": "perception", "upper": [50, 40]},
            "upper: the bounds must increase, got [50.0, 40.0] (preprocessor 'perception')",
        ),
        ({"plugin": "pairing", "reduce": "sum"}, "reduce: one of max, mean, got 'sum' (preprocessor 'pairing')"),
        ({"plugin": "pairing", "sectors": 0}, "sectors: must be >= 1, got 0 (preprocessor 'pairing')"),
        (
            {"plugin": "pairing", "groups": [[0], []]},
            "groups: non-empty lists of sensor indices, got [[0], []] (preprocessor 'pairing')",
        ),
        ({"plugin": "motor_quantise", "levels": []}, "levels: at least one level (preprocessor 'motor_quantise')"),
        ({"plugin": "proximity", "range": 0.0}, "range: must be > 0, got 0.0 (preprocessor 'proximity')"),
    ],
)
def test_a_preprocessor_value_out_of_range_is_refused_naming_its_key(registry, node, message):
    with pytest.raises(ConfigError) as error:
        resolve("preprocessor", node, registry, where="task.preprocess[0]")
    assert str(error.value) == f"task.preprocess[0].{message}"
