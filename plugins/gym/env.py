"""``EmbodiedEnv``: one robot of a chapter-1 task as a ``gymnasium.Env``.

The observation is what the task's controller sees (the input sensors after ``normalise`` and the
preprocessors, e.g. obstacle avoidance's three paired perception codes), float32; the action is the
left and right wheel command as a fraction of the maximum wheel speed, in [-1, 1] (clipped there),
which goes through the task's ``postprocess`` (e.g. motor quantisation) like a controller's output.
The reward of a step is the task's reward of that step, so an episode's return is the task's
fitness of one trial; an episode is truncated after the task's ``steps`` and terminated at a crash
only for a task with ``stop_on_crash``. ``info``: ``trial`` after ``reset``, ``crashed`` after ``step``.

Trials: episodes cycle through the task's trials, as its evaluation runs them: the first episode after
``reset(seed=...)`` runs trial 0, the next trial 1, and so on (``reset(options={"trial": j})`` picks
one). Trial j starts where the task starts it (``start_poses``: the arena's listed pose j, a heading
the arena leaves open drawn), and the arena's random zones are drawn for the episode.

Seeding: ``reset(seed=s)`` seeds ``np_random``; each episode's start pose, zones and sensor and motor
noise come from a generator seeded by four draws of it, as ``EpisodeTask.run`` seeds its own. So with
``task.trials=1`` an episode after ``reset(seed=s)`` is the episode ``task.run(controller,
np.random.default_rng(s))`` evaluates, noise included. With more trials the task runs them side by side
in one batch, drawing every trial's noise together: then the returns equal its trials' fitness where
nothing is random (noise off, listed headings).

Observations are float32; the task's own controller sees the loop's numbers as they are, float64
where ``normalise`` divides the readings, so a controller acting on them can differ in the last bits.

``render_mode="rgb_array"``: the arena with the episode's path so far (``plugins.worlds.render``), one
frame per world step (``metadata["render_fps"]`` is ``1 / dt``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np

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


class EmbodiedEnv(gymnasium.Env):
    """One robot of a single-robot ``EpisodeTask`` (``experiment`` composed with ``overrides``); see the
    module docstring."""

    metadata = {"render_modes": ["rgb_array"]}  # render_fps is the world's 1 / dt, set in __init__

    def __init__(self, experiment: str, overrides: Sequence[str] = (), render_mode: str | None = None):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"render_mode={render_mode!r}: choose None or one of {self.metadata['render_modes']}")
        self.experiment = build_experiment(experiment, overrides)
        self.task, self.robot = self.experiment.task, self.experiment.robot
        self.world = self.task.world(1)
        self.observation_space = observation_space(self.task.loop)
        self.action_space = action_space()
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.world.dt}
        self._episodes = 0  # since the last seeded reset: the next trial in the cycle
        self._trajectory: list[np.ndarray] = []
        self._crashes: list[np.ndarray] = []

    def _trial(self, options: dict[str, Any] | None) -> int:
        options = dict(options or {})
        trial = options.pop("trial", self._episodes % self.task.trials)
        if options:
            raise ConfigError(f"reset options {sorted(options)}: unknown; the one option is 'trial'")
        if isinstance(trial, bool) or not isinstance(trial, (int, np.integer)) or not 0 <= trial < self.task.trials:
            raise ConfigError(
                f"reset option trial={trial!r}: task '{self.task.name}' has trials 0..{self.task.trials - 1}"
            )
        return int(trial)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._episodes = 0
        trial = self._trial(options)
        self._episodes += 1
        self._episode, self._extra, obs, self._proximity = begin_episodes(
            self.task, self.world, np.array([trial]), episode_generator(self.np_random)
        )
        self._steps = 0
        if self.render_mode == "rgb_array":
            self._trajectory = [self.world.poses[0].copy()]
            self._crashes = [np.zeros(self.world.n_robots, dtype=bool)]
        return obs[0].astype(np.float32), {"trial": trial}

    def step(self, action):
        commands, crashed = self.task.loop.drive(
            self.world, wheel_commands(action, self.action_space.shape), who="the agent"
        )
        reward = self.task.reward(self.world, self._episode, Step(commands, self._proximity, crashed))
        self._steps += 1
        obs, self._proximity = self.task.loop.observe(self.world, self._extra)
        crash = bool(crashed[0].any())
        if self.render_mode == "rgb_array":
            self._trajectory.append(self.world.poses[0].copy())
            self._crashes.append(crashed[0].copy())
        terminated = crash and self.task.stop_on_crash
        truncated = self._steps >= self.task.steps
        return obs[0].astype(np.float32), float(np.asarray(reward)[0]), terminated, truncated, {"crashed": crash}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from plugins.worlds.render import trajectory_figure

        fig = trajectory_figure(
            self.world.arena,
            np.stack(self._trajectory),
            self.world.robot_radius,
            self.world.zone_centres[0],
            np.stack(self._crashes),
            f"{self.world.arena.name}: step {self._steps}",
        )
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
