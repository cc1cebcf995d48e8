"""``EmbodiedVectorEnv``: ``num_envs`` episodes of a single-robot task in one batched world, as a
``gymnasium.vector.VectorEnv`` (``gymnasium.make_vec(id, num_envs=B, vectorization_mode=
"vector_entry_point")``).

Every step is one world step of all ``B`` episodes, with the task's sensorimotor loop and reward, as
the task evaluates a population. Spaces, rewards and ``info`` are ``EmbodiedEnv``'s, batched.

Episodes start together and end together: the world resets all its episodes at once (it has no reset
of one episode), and every episode of a task without ``stop_on_crash`` lasts the task's ``steps``
(or ``max_episode_steps``, if fewer). Autoreset is gymnasium's default, next-step: the step after the
episodes end ignores the actions and returns the first observations of new ones (reward 0, neither
terminated nor truncated). A task with ``stop_on_crash`` would end episodes at different steps and
is refused: vectorise it with ``vectorization_mode="sync"``.

Trials and seeding: sub-environment ``i`` runs trial ``(i + k) % trials`` in the ``k``-th batch of
episodes (from 0) after ``reset(seed=s)``, so the first batch has the task's layout (episode e runs
trial e % trials); each batch's generator is seeded by four draws of ``np_random`` as
``EpisodeTask.run`` seeds its own. So with ``B = P * trials`` the first batch after ``reset(seed=s)``
is the batch ``task.run(controller with P policies, np.random.default_rng(s))`` evaluates, noise
included (episodes of the same trial meet the same random zones, as the task's policies do). One
generator per sensor draws the noise of all episodes, so a sub-environment equals the
``EmbodiedEnv`` episode of its trial only where nothing is random (noise off, listed headings).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from framework.errors import ConfigError
from plugins.gym.experiment import (
    action_space,
    begin_episodes,
    build_experiment,
    episode_generator,
    observation_space,
    wheel_commands,
)
from plugins.tasks.loop import Step


class EmbodiedVectorEnv(VectorEnv):
    """``num_envs`` episodes of a single-robot ``EpisodeTask`` stepped as one batch; see the module docstring."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self, num_envs: int, experiment: str, overrides: Sequence[str] = (), max_episode_steps: int | None = None
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ConfigError(f"num_envs={num_envs!r}: the number of episodes, a whole number >= 1")
        self.experiment = build_experiment(experiment, overrides)
        self.task, self.robot = self.experiment.task, self.experiment.robot
        if self.task.stop_on_crash:
            raise ConfigError(
                f"task '{self.task.name}' ends an episode at its first crash, so episodes would end "
                "at different steps and the world resets all of them together; use "
                "vectorization_mode='sync'"
            )
        steps = self.task.steps if max_episode_steps is None else int(max_episode_steps)
        if steps < 1:
            raise ConfigError(f"max_episode_steps={max_episode_steps!r}: must be >= 1")
        self.episode_steps = min(steps, self.task.steps)
        self.num_envs = int(num_envs)
        self.world = self.task.world(self.num_envs)
        self.single_observation_space = observation_space(self.task.loop)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._batches = 0  # since the last seeded reset: sub-environment i's next trial is (i + _batches) % trials
        self._ended = False

    def _begin(self) -> tuple[np.ndarray, dict[str, Any]]:
        trials = (np.arange(self.num_envs) + self._batches) % self.task.trials
        self._batches += 1
        self._episode, self._extra, obs, self._proximity = begin_episodes(
            self.task, self.world, trials, episode_generator(self.np_random)
        )
        self._steps, self._ended = 0, False
        return obs.astype(np.float32), {"trial": trials}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if options:
            raise ConfigError(f"reset options {sorted(options)}: none are taken; every episode starts together")
        super().reset(seed=seed)
        if seed is not None:
            self._batches = 0
        return self._begin()

    def step(self, actions):
        if self._ended:
            obs, info = self._begin()
            none = np.zeros(self.num_envs, dtype=bool)
            return obs, np.zeros(self.num_envs), none, none.copy(), info
        commands, crashed = self.task.loop.drive(
            self.world, wheel_commands(actions, self.action_space.shape), who="the agent"
        )
        rewards = np.array(
            self.task.reward(self.world, self._episode, Step(commands, self._proximity, crashed)), dtype=np.float64
        )
        self._steps += 1
        obs, self._proximity = self.task.loop.observe(self.world, self._extra)
        self._ended = self._steps >= self.episode_steps
        return (
            obs.astype(np.float32),
            rewards,
            np.zeros(self.num_envs, dtype=bool),
            np.full(self.num_envs, self._ended),
            {"crashed": crashed.any(axis=1)},
        )
