"""Monte-Carlo localization (plugins/localizers/mcl.py): the conformance check, the compiled path equal
to the numpy path (fused: every model in one pass; or model by model beside a third-party model), the
motion model's reversing, global start in free space, recovery from zero weights and from kidnapping,
KLD-adaptive size, the IR bumpers' contact table."""

import numpy as np
import pytest

from framework.build import build
from framework.errors import ConfigError
from framework.testing import check_localizer
from plugins.localizers.mcl import MonteCarloLocalizer
from plugins.localizers.measurement import MeasurementModel
from plugins.localizers.motion_model import OdometryMotionModel
from tests.learning.builders import REGISTRY, world_node

START = np.array([0.25, 0.50, 0.3])  # free space in the localization arena, 10 cm from every wall


@pytest.fixture(scope="module")
def scene():
    """The E-puck in the localization arena (100 x 75 cm, three landmarks), noise on."""
    robot = build("robot", {"plugin": "epuck"}, registry=REGISTRY, seed=0)
    world = build(
        "world",
        world_node("localization_arena"),
        registry=REGISTRY,
        seed=0,
        body=robot.body,
        n_envs=1,
        n_robots=1,
        mounted_lights=(),
    )
    return robot, world


def mcl(scene, seed=0, **params):
    robot, world = scene
    return build("localizer", {"plugin": "mcl", **params}, registry=REGISTRY, seed=seed, world=world, robot=robot)


def place(scene, pose, seed=0):
    robot, world = scene
    world.reset(np.random.default_rng(seed), np.asarray(pose, dtype=float).reshape(1, 1, 3))
    robot.reset(np.random.default_rng(seed + 1))
    robot.sensors["odometry"].read(world)


def readings(scene) -> dict:
    robot, world = scene
    return {n: s.read(world)[0, 0] for n, s in robot.sensors.items() if n != "odometry"}


def turn(scene, speed=0.3):
    """One step turning on the spot; the odometry increment."""
    robot, world = scene
    world.step(robot.wheel_speeds(np.array([[[-speed, speed]]]) * robot.body.max_wheel_speed))
    return robot.sensors["odometry"].read(world)[0, 0]


@pytest.mark.parametrize("compiled", [True, False])
def test_conformance(scene, compiled):
    place(scene, START)
    check_localizer(lambda: mcl(scene, particles=500, compiled=compiled), START, observation=readings(scene))
    assert mcl(scene).field is mcl(scene).field  # one distance field per world


def test_compiled_path_gives_the_numpy_paths_numbers(scene):
    """Same generator, same draws: predict, fused update (bearings, bumpers, map prior) and resampling."""
    place(scene, [0.08, 0.45, 2.6])  # near the left wall, the red landmark in view, bumpers on
    fast, plain = mcl(scene, particles=700), mcl(scene, particles=700, compiled=False)
    fast.reset(np.random.default_rng(3))
    plain.reset(np.random.default_rng(3))
    both = 0
    for _ in range(12):
        odometry = turn(scene, speed=-0.3)  # turning right: the red landmark crosses the view
        observation = readings(scene)
        both += observation["camera"][:3].any() and (observation["ir"] > 0).any()
        for localizer in (fast, plain):
            localizer.predict(odometry)
            localizer.update(observation)
    assert both >= 6  # the models had something to weigh
    assert fast.fused and not plain.fused  # one compiled pass for the bearings, the bumpers and the prior
    np.testing.assert_allclose(fast.particles, plain.particles, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.log_weights, plain.log_weights, rtol=0, atol=1e-9)


class HeadingPrior(MeasurementModel):
    """A third-party model, without a kernel slot: prefers headings near 2.6 rad, whatever the reading."""

    def bind(self, sensor, world, field, where):
        pass

    def log_likelihood(self, particles, reading, out, compiled):
        out -= (particles[:, 2] - 2.6) ** 2 / 0.5


def test_beside_a_third_party_model_the_compiled_path_scores_model_by_model_with_the_same_numbers(scene):
    robot, world = scene
    place(scene, [0.08, 0.45, 2.6])
    camera = mcl(scene).measurements["camera"]
    fast, plain = (
        MonteCarloLocalizer(
            **{
                **mcl_params(particles=500, compiled=compiled),
                "measurements": {"camera": camera, "ir": HeadingPrior()},
            },
            world=world,
            robot=robot,
            rng=np.random.default_rng(3),
        )
        for compiled in (True, False)
    )
    assert not fast.fused
    for _ in range(6):
        odometry, observation = turn(scene, speed=-0.3), readings(scene)
        for localizer in (fast, plain):
            localizer.predict(odometry)
            localizer.update(observation)
    np.testing.assert_allclose(fast.particles, plain.particles, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.log_weights, plain.log_weights, rtol=0, atol=1e-9)
    assert abs(fast.estimate()[0][2] - 2.6) < 0.3  # the third-party model was heard


def test_laser_field_compiled_and_numpy_agree():
    robot = build("robot", {"plugin": "pioneer2"}, registry=REGISTRY, seed=0)
    hall = {"size": [6, 4], "boxes": [[2, 1, 1, 1]]}  # m; room for the Pioneer
    world = build(
        "world",
        world_node("localization_arena", arena=hall),
        registry=REGISTRY,
        seed=0,
        body=robot.body,
        n_envs=1,
        n_robots=1,
        mounted_lights=(),
    )
    world.reset(np.random.default_rng(0), np.array([[[1.0, 2.5, 0.5]]]))
    robot.reset(np.random.default_rng(1))
    scan = robot.sensors["laser"].read(world)[0, 0]
    node = {
        "plugin": "mcl",
        "particles": 300,
        "field_resolution": 0.05,
        "measurements": {"camera": None, "ir": None, "laser": {"plugin": "laser_field", "beam_step": 3}},
    }
    loc = build("localizer", node, registry=REGISTRY, seed=0, world=world, robot=robot)
    loc.reset(np.random.default_rng(0), np.array([1.0, 2.5, 0.5]))
    model, out_fast, out_plain = loc.measurements["laser"], np.zeros(300), np.zeros(300)
    model.log_likelihood(loc.particles, scan, out_fast, True)
    model.log_likelihood(loc.particles, scan, out_plain, False)
    np.testing.assert_allclose(out_fast, out_plain, rtol=1e-12)
    # the laser sees the right pose: particles near the true pose score higher than a shifted copy
    shifted = loc.particles + [0.1, 0.0, 0.0]
    out_shifted = np.zeros(300)
    model.log_likelihood(shifted, scan, out_shifted, True)
    assert out_fast.mean() > out_shifted.mean() + 10


def test_laser_localizer_fused_and_numpy_agree():
    robot, world, scan = pioneer_hall([1.0, 2.5, 0.5])
    fast, plain = (laser_mcl(robot, world, particles=400, compiled=compiled) for compiled in (True, False))
    assert fast.fused
    for localizer in (fast, plain):
        localizer.reset(np.random.default_rng(4), np.array([1.05, 2.45, 0.45]))
        for _ in range(3):
            localizer.predict(np.array([0.0, 0.0, 0.0]))
            localizer.update({"laser": scan})
    np.testing.assert_allclose(fast.particles, plain.particles, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.log_weights, plain.log_weights, rtol=0, atol=1e-9)


def test_reversing_has_the_noise_of_driving_forwards():
    model = OdometryMotionModel(0.1, 0.3, 0.02, 1e-4)
    forward, backward = model.decompose([0.01, 0.0005, 0.1]), model.decompose([-0.01, 0.0005, -0.1])
    assert backward.trans < 0 and abs(backward.rot1) < 0.1  # not a half turn
    np.testing.assert_allclose(backward.sigmas, forward.sigmas, rtol=1e-12)
    particles = np.zeros((4000, 3))
    model.sample(particles, backward, np.random.default_rng(0).standard_normal((4000, 3)))
    assert particles[:, 0].mean() == pytest.approx(-0.01, abs=1e-4) and particles[:, 2].std() < 0.05


def test_global_belief_is_uniform_over_free_space(scene):
    loc = mcl(scene, particles=4000)
    loc.reset(np.random.default_rng(0))
    x, y = loc.particles[:, 0], loc.particles[:, 1]
    assert loc.field.at(x, y).min() >= scene[1].robot_radius  # the body fits: no particle in a wall
    assert not ((x > 0.4) & (x < 0.6) & (y < 0.25)).any()  # nor in the box
    assert abs(x.mean() - 0.5) < 0.03 and np.ptp(loc.particles[:, 2]) > 6.0


def test_circular_mean_of_headings_around_pi(scene):
    loc = mcl(scene, particles=1000)
    loc.reset(np.random.default_rng(0), np.array([0.3, 0.5, np.pi - 0.01]))
    mean, cov = loc.estimate()
    assert abs(abs(mean[2]) - np.pi) < 0.02 and cov[2, 2] < 0.01  # not 0, not a variance of pi^2


class Impossible(MeasurementModel):
    """Every particle gets likelihood 0."""

    def bind(self, sensor, world, field, where):
        pass

    def log_likelihood(self, particles, reading, out, compiled):
        out[:] = -np.inf


def test_all_weights_zero_starts_over_never_nan(scene):
    robot, world = scene
    loc = MonteCarloLocalizer(
        **{**mcl_params(particles=300), "measurements": {"ir": Impossible()}},
        world=world,
        robot=robot,
        rng=np.random.default_rng(0),
    )
    loc.reset(np.random.default_rng(0), START)
    loc.update({"ir": np.zeros(8)})
    mean, cov = loc.estimate()
    assert loc.recoveries == 1 and np.isfinite(mean).all() and np.isfinite(cov).all()
    assert np.trace(cov[:2, :2]) > 0.02  # uniform again


def mcl_params(**changes) -> dict:
    from framework.build import resolve

    return {**resolve("localizer", {"plugin": "mcl", **changes}, REGISTRY)[1]}


def test_kidnapped_robot_recovers_with_augmented_mcl(scene):
    """Localized at the start, carried across the arena: w_fast drops below w_slow, uniform particles
    are injected and the belief finds the robot again; without augmentation it does not."""

    def kidnapped(**params):
        place(scene, START)
        loc = mcl(scene, particles=2000, **params)
        loc.reset(np.random.default_rng(0), START)
        for _ in range(20):
            loc.predict(turn(scene))
            loc.update(readings(scene))
        place(scene, [0.75, 0.45, -2.0], seed=5)  # carried away, odometry restarted
        for _ in range(250):
            loc.predict(turn(scene))
            loc.update(readings(scene))
        return np.hypot(*(loc.estimate()[0][:2] - scene[1].poses[0, 0, :2]))

    assert kidnapped(alpha_slow=0.001, alpha_fast=0.1) < 0.05
    assert kidnapped() > 0.2


def test_kld_shrinks_a_localized_belief(scene):
    place(scene, [0.08, 0.45, 2.6])
    loc = mcl(scene, particles=5000, kld_epsilon=0.05, min_particles=300, resample_threshold=1.0)
    loc.reset(np.random.default_rng(0), np.array([0.08, 0.45, 2.6]))
    loc.update(readings(scene))
    assert 300 <= len(loc.particles) < 1500
    loc.reset(np.random.default_rng(0))
    loc.update(readings(scene))
    assert len(loc.particles) == 5000  # the global belief occupies too many bins to shrink


def test_a_measurement_on_a_sensor_the_robot_lacks_is_a_config_error(scene):
    with pytest.raises(ConfigError, match="localizer.measurements.laser: the robot has no sensor 'laser'"):
        mcl(scene, measurements={"laser": {"plugin": "laser_field"}})


def pioneer_hall(pose):
    """The Pioneer in a 6 x 4 m hall with a box, at ``pose``; (robot, world, scan)."""
    robot = build("robot", {"plugin": "pioneer2"}, registry=REGISTRY, seed=0)
    world = build(
        "world",
        world_node("localization_arena", arena={"size": [6, 4], "boxes": [[2, 1, 1, 1]]}),
        registry=REGISTRY,
        seed=0,
        body=robot.body,
        n_envs=1,
        n_robots=1,
        mounted_lights=(),
    )
    world.reset(np.random.default_rng(0), np.asarray(pose, dtype=float).reshape(1, 1, 3))
    robot.reset(np.random.default_rng(1))
    return robot, world, robot.sensors["laser"].read(world)[0, 0]


def laser_mcl(robot, world, **params):
    node = {
        "plugin": "mcl",
        "particles": 3000,
        "field_resolution": 0.05,
        "measurements": {
            "camera": None,
            "ir": None,
            "laser": {"plugin": "laser_field", "sigma": 0.1, "beam_step": 6, **params.pop("laser", {})},
        },
        **params,
    }
    return build("localizer", node, registry=REGISTRY, seed=0, world=world, robot=robot)


def test_tempering_keeps_a_global_belief_from_collapsing_on_one_scan():
    robot, world, scan = pioneer_hall([1.0, 2.5, 0.5])
    ess = {}
    for min_ess in (0.0, 0.5):
        loc = laser_mcl(robot, world, min_ess=min_ess, resample_threshold=0.0)  # weights only, no resampling
        loc.update({"laser": scan})
        ess[min_ess] = 1.0 / float(np.sum(loc.weights**2))
    assert ess[0.0] < 30  # untempered: a handful of particles carry the belief
    assert 1500 * 0.98 <= ess[0.5] <= 3000  # tempered: half of the 3000 stay effective (beta to 1 %)


def test_annealing_blurs_the_laser_model_while_the_belief_is_spread_and_both_paths_agree():
    robot, world, scan = pioneer_hall([1.0, 2.5, 0.5])
    loc = laser_mcl(robot, world, laser={"anneal": 0.1})
    model = loc.measurements["laser"]
    spread = np.sqrt(loc.particles[:, 0].var() + loc.particles[:, 1].var())  # ~2 m over the hall
    assert model.level(loc.particles) == int(np.ceil(np.log2(0.1 * spread / 0.1)))
    out_fast, out_plain = np.zeros(3000), np.zeros(3000)
    model.log_likelihood(loc.particles, scan, out_fast, True)
    model.log_likelihood(loc.particles, scan, out_plain, False)
    np.testing.assert_allclose(out_fast, out_plain, rtol=1e-12)
    loc.reset(np.random.default_rng(0), np.array([1.0, 2.5, 0.5]))  # localized: the sharp model
    assert model.level(loc.particles) == 0


def test_a_landmark_a_wall_hides_is_not_missed(scene):
    """The box hides the blue landmark from the start (15, 15) cm but not from the arena's middle: a
    particle there facing it, with no blue bearing reported, is not penalised; in the open it is, and
    the compiled and numpy paths agree on both."""
    robot, world = scene
    model = mcl(scene, particles=2, min_particles=1).measurements["camera"]
    blue = world.arena.landmark_colours.index("blue")
    assert model.hidden(blue, np.array([0.15]), np.array([0.15]))[0]
    assert not model.hidden(blue, np.array([0.5]), np.array([0.5]))[0]
    facing_blue = [np.arctan2(0.25 - y, 0.975 - x) for x, y in ((0.15, 0.15), (0.5, 0.5))]
    particles = np.array([[0.15, 0.15, facing_blue[0]], [0.5, 0.5, facing_blue[1]]])
    nothing_seen = np.zeros(6)
    scores = {}
    for compiled in (True, False):
        out = np.zeros(2)
        model.log_likelihood(particles, nothing_seen, out, compiled)
        scores[compiled] = out
    np.testing.assert_allclose(scores[True], scores[False], atol=1e-12)
    assert scores[True][0] == 0.0 and scores[True][1] == pytest.approx(np.log(0.1))


def test_contact_table_finds_the_wall_along_a_direction_and_both_paths_read_it_alike(scene):
    """2 cm from the arena's left wall (x = 0) a sensor facing it (pi) touches it within 3 cm, one facing
    away does not; beyond the grid counts as a wall. The numpy lookup and the compiled model agree."""
    model = mcl(scene).measurements["ir"]
    x, y = np.array([0.02, 0.02, 0.02, -0.5]), np.array([0.4, 0.4, 0.4, 0.4])
    angle = np.array([np.pi, -np.pi + 0.01, 0.0, 0.0])
    np.testing.assert_array_equal(model.table.at(x, y, angle), [True, True, False, True])
    particles = np.column_stack([np.full(64, 0.05), np.full(64, 0.4), np.linspace(-np.pi, np.pi, 64, endpoint=False)])
    reading = np.zeros(8)
    reading[::3] = 4000.0  # a few sensors report contact
    scores = {}
    for compiled in (True, False):
        scores[compiled] = np.zeros(64)
        model.log_likelihood(particles, reading, scores[compiled], compiled)
    np.testing.assert_array_equal(scores[True], scores[False])
    assert np.ptp(scores[True]) > 1.0  # the headings differ in what they expect


@pytest.mark.parametrize(
    "name, node, message",
    [
        (
            "camera",
            {"plugin": "landmark_bearings", "floor": 1.0},
            "floor: must be < 1, got 1.0 (measurement 'landmark_bearings')",
        ),
        (
            "camera",
            {"plugin": "landmark_bearings", "miss_likelihood": 0.0},
            "miss_likelihood: must be > 0, got 0.0 (measurement 'landmark_bearings')",
        ),
        (
            "ir",
            {"plugin": "ir_bumpers", "directions": 65},
            "directions: must be <= 64, got 65 (measurement 'ir_bumpers')",
        ),
        (
            "ir",
            {"plugin": "ir_bumpers", "false_rate": 0.5},
            "false_rate: must be < 0.5, got 0.5 (measurement 'ir_bumpers')",
        ),
        (
            "laser",
            {"plugin": "laser_field", "beam_step": 0},
            "beam_step: must be >= 1, got 0 (measurement 'laser_field')",
        ),
        (
            "laser",
            {"plugin": "laser_field", "anneal": -1.0},
            "anneal: must be >= 0, got -1.0 (measurement 'laser_field')",
        ),
    ],
)
def test_measurement_values_are_checked_with_the_localizer_config(name, node, message):
    """A measurement model's ranges are its schema's, checked with the localizer's node, in one line."""
    from framework.build import resolve

    with pytest.raises(ConfigError) as error:
        resolve("localizer", {"plugin": "mcl", "measurements": {name: node}}, REGISTRY)
    assert str(error.value) == f"localizer.measurements.{name}.{message}"
