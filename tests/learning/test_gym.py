"""The Gymnasium environments of the single-robot tasks (plugins.gym): gymnasium's checker for every
registered id, making them in a fresh interpreter, seeding, the returns against the task's own
fitness, and the vector environment over one batched world."""

import subprocess
import sys
import textwrap
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import plugins.gym
from framework.build import build
from framework.errors import ConfigError
from plugins.gym.env import EmbodiedEnv
from plugins.gym.vector import EmbodiedVectorEnv
from tests.conftest import FIXTURE_CONF

SHORT = ["task.steps=60"]
QUIET = ["+robot.sensors.ir.noise_scale=0"]  # nothing random left in the E-puck maze: listed headings, fixed zones


def controller_for(env, policies: int, seed: int = 1):
    """The experiment's controller for the env's task, loaded with ``policies`` random parameter vectors."""
    experiment = env.unwrapped.experiment
    controller = experiment.task.make_controller(
        lambda **fixed: build(
            "controller",
            experiment.cfg.controller,
            registry=experiment.registry,
            where="controller",
            seed=int(experiment.cfg.seed),
            **fixed,
        )
    )
    params = np.random.default_rng(seed).uniform(-1, 1, (policies, controller.n_params))
    controller.load(params)
    return controller, params


def steering(obs: np.ndarray) -> np.ndarray:
    """A fixed elementwise policy on the E-puck's (left, front, right) perception codes: each wheel slows as
    the other side's obstacle nears (the same numbers for one row as for a batch)."""
    obs = np.asarray(obs, dtype=np.float64)
    return np.stack([0.8 - 0.25 * obs[..., 2] - 0.1 * obs[..., 1], 0.8 - 0.25 * obs[..., 0]], axis=-1)


# ------------------------------------------------------------------------------------ registration
@pytest.mark.parametrize("env_id", list(plugins.gym.ENVIRONMENTS))
def test_every_registered_id_passes_gymnasiums_checker_without_warnings(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array")
    spec = gymnasium.spec(env_id)
    assert spec.vector_entry_point == "plugins.gym.vector:EmbodiedVectorEnv"
    assert spec.max_episode_steps == env.unwrapped.task.steps
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)  # also makes it again through its spec, with and without rendering
    assert not [str(w.message) for w in caught]
    frame = env.unwrapped.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


def test_make_and_make_vec_in_a_fresh_interpreter(tmp_path):
    script = textwrap.dedent("""
        import sys, gymnasium
        assert "plugins" not in sys.modules
        env = gymnasium.make("plugins.gym:embodied/ObstacleAvoidance-v0", overrides=["task.steps=5"])
        obs, info = env.reset(seed=0)
        for _ in range(5):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        envs = gymnasium.make_vec("embodied/ObstacleAvoidance-v0", num_envs=8, vectorization_mode="vector_entry_point")
        observations, infos = envs.reset(seed=0)
        print(obs.shape, truncated, type(envs).__name__, observations.shape, envs.action_space.shape)
    """)
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["(3,)", "True", "EmbodiedVectorEnv", "(8,", "3)", "(8,", "2)"]


def test_bad_experiments_overrides_and_options_are_one_line_config_errors():
    for make, expected in [
        (lambda: EmbodiedEnv("nope"), "experiment=nope: no such option"),
        (lambda: EmbodiedEnv("obstacle_avoidance_rbf", ["task.stepz=3"]), "Did you mean 'steps'"),
        (lambda: EmbodiedEnv("obstacle_avoidance_rbf", "task.steps=3"), "a list of Hydra overrides"),
        (lambda: EmbodiedEnv("wall_cylinder_braitenberg"), "experiment 'wall_cylinder_braitenberg' has no task"),
        (lambda: EmbodiedEnv("collective_homing"), "not a single-robot episode task"),
    ]:
        with pytest.raises(ConfigError, match=expected) as error:
            make()
        assert "\n" not in str(error.value)
    env = EmbodiedEnv("obstacle_avoidance_rbf", SHORT)
    with pytest.raises(ConfigError, match="trials 0..1"):
        env.reset(options={"trial": 2})
    with pytest.raises(ConfigError, match="the one option is 'trial'"):
        env.reset(options={"reset_mask": np.ones(1, bool)})


# ----------------------------------------------------------------------------------- one robot
def test_seeded_resets_are_deterministic_and_episodes_cycle_through_the_trials():
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    with initialize_config_dir(config_dir=str(FIXTURE_CONF), version_base="1.3"):  # inside someone's Hydra app
        env = EmbodiedEnv("obstacle_avoidance_rbf", ["task.steps=40"])
        assert GlobalHydra.instance().is_initialized()
    actions = np.random.default_rng(0).uniform(-1, 1, (40, 2))

    def episode(seed):
        first, info = env.reset(seed=seed)
        steps = [env.step(a) for a in actions]
        return first, info, np.array([s[0] for s in steps]), np.array([s[1] for s in steps]), env.world.poses.copy()

    one, two, other = episode(3), episode(3), episode(4)
    for a, b in zip(one, two):
        assert a == b if isinstance(a, dict) else np.array_equal(a, b)
    assert not np.array_equal(one[3], other[3])  # other sensor noise, other rewards
    assert one[1] == {"trial": 0}
    assert [env.reset()[1]["trial"] for _ in range(3)] == [1, 0, 1]
    env.reset(options={"trial": 1})
    np.testing.assert_allclose(env.world.poses[0, 0], env.world.arena.start_poses[1], atol=1e-6)


def test_an_episodes_return_is_the_tasks_fitness_of_that_trial_noise_included():
    env = EmbodiedEnv("obstacle_avoidance_rbf", ["task.trials=1", "task.steps=100"])
    controller, _ = controller_for(env, 1)
    fitness = env.task.run(controller, np.random.default_rng(7))["fitness"][0]
    obs, _ = env.reset(seed=7)
    total, truncated, steps = 0.0, False, 0
    while not truncated:
        obs, reward, terminated, truncated, _ = env.step(controller.act(obs[None])[0])
        total, steps = total + reward, steps + 1
        assert not terminated
    assert steps == 100 and fitness > 0
    assert total == pytest.approx(fitness, rel=1e-12, abs=1e-12)


# ------------------------------------------------------------------------------------- batched
def test_the_vector_env_steps_the_tasks_batch_and_autoresets_it():
    envs = gymnasium.make_vec(
        "embodied/ObstacleAvoidance-v0", num_envs=4, vectorization_mode="vector_entry_point", overrides=SHORT
    )
    assert envs.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    assert envs.observation_space.shape == (4, 3) and envs.single_action_space.shape == (2,)
    task = envs.unwrapped.task
    controller, params = controller_for(envs, 2)  # 2 policies x 2 trials: 4 episodes, laid out as the task does
    expected = task.run(controller, np.random.default_rng(5))["trial_fitness"].ravel()
    controller.load(np.repeat(params, task.trials, axis=0))
    obs, info = envs.reset(seed=5)
    assert info["trial"].tolist() == [0, 1, 0, 1]
    returns = np.zeros(4)
    for t in range(60):
        obs, rewards, terminated, truncated, _ = envs.step(controller.act(obs))
        returns += rewards
        assert not terminated.any() and truncated.all() == (t == 59)
    np.testing.assert_allclose(returns, expected, rtol=1e-12, atol=1e-12)
    obs, rewards, terminated, truncated, info = envs.step(envs.action_space.sample())  # next-step autoreset
    assert not rewards.any() and not terminated.any() and not truncated.any()
    assert info["trial"].tolist() == [1, 0, 1, 0] and obs in envs.observation_space
    world = envs.unwrapped.world
    np.testing.assert_allclose(world.poses[:, 0], world.arena.start_poses[[1, 0, 1, 0]], atol=1e-6)


def test_each_sub_environment_is_the_single_env_episode_of_its_trial_when_nothing_is_random():
    envs = EmbodiedVectorEnv(3, "obstacle_avoidance_rbf", SHORT + QUIET)
    env = EmbodiedEnv("obstacle_avoidance_rbf", SHORT + QUIET)
    obs, info = envs.reset(seed=0)
    batched = [obs]
    rewards = []
    for _ in range(60):
        obs, reward, _, _, _ = envs.step(steering(obs))
        batched.append(obs)
        rewards.append(reward)
    batched, rewards = np.array(batched), np.array(rewards)
    for i, trial in enumerate(info["trial"]):
        obs, _ = env.reset(seed=100 + i, options={"trial": int(trial)})
        single = [obs]
        single_rewards = []
        for _ in range(60):
            obs, reward, _, _, _ = env.step(steering(obs))
            single.append(obs)
            single_rewards.append(reward)
        assert np.array_equal(batched[:, i], np.array(single))
        assert np.array_equal(rewards[:, i], np.array(single_rewards))
    with pytest.raises(ConfigError, match="none are taken"):
        envs.reset(options={"reset_mask": np.ones(3, bool)})
