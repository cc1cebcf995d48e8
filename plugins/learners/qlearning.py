"""Tabular Q-learning (thesis 1.2, Algorithm 7, eq. 1.26) over a batch of independent learners.

``B`` independent runs learn side by side: row ``b`` has its own table ``Q[b, S, A]`` (the parameters of
the ``qtable`` controller, ``controller.table``), and one step updates every row at once, vectorised:

    Q[b, s_b, a_b] += alpha * (r_b + gamma * (1 - done_b) * max_a' Q[b, s'_b, a'] - Q[b, s_b, a_b])

for the rows of ``mask``. A row's update reads and writes only its own table, so row ``b``'s table depends
on row ``b``'s experience alone. ``done`` marks a terminal transition (a crash): its target has no
bootstrap term. A step that merely hits the step budget is not terminal (the run goes on in principle),
so it does bootstrap.

Exploration is epsilon-greedy (thesis 1.2): ``greedy(values)`` picks each row's best action, among equal
best Q-values the first or (``random_ties``) a uniformly random one, and ``explore`` replaces it by a
uniformly random action with probability epsilon; with ``epsilon_final`` a row's epsilon falls linearly
from ``epsilon`` at its first episode to ``epsilon_final`` at its last. Every draw comes from the
learner's own generator ``rng``.

The reward (the thesis does not give the one of 1.4.2): in the spirit of 1.4.1's fitness ``V (1 -
sqrt(dV)) (1 - i)``, a step pays the *signed* sum of the wheel speeds in motor units, ``speed_unit * (l +
r)`` (``l, r`` the wheel commands as fractions of the maximum; E-puck motor units: 1000 per full speed),
times ``1 - sqrt(|l - r| / 2)`` (straight motion), so spinning on the spot or reversing does not pay (1.4.1
could use ``|V|`` because its zones rewarded getting somewhere; a Q-learner has no zones); a crash costs
``crash_penalty`` and ends the episode. The scale is the one Table 1.3's Q-values imply: with gamma 0.9 a
state's value is about ten steps' reward, so its best, +5.77e3 with actions like [300, 300], is about 600
a step (the speed sum 300 + 300), and its CRASHED states, about -4.0e4, the crash penalty. ``proximity``
(default 0, off) subtracts that weight times the largest perception code over the top code (1.4.1's
``i``). Subclass and override ``reward`` for another one.

Q-learning is on-line: it runs inside the ``q_learning`` runner, not through ``fit(task, ...)`` (a Task
only scores whole episodes), so ``fit`` refuses with a pointer to the runner.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from framework.interfaces import OnlineLearner
from framework.schema import bounded


@dataclass
class QLearningConfig:
    alpha: float = bounded(0.1, gt=0, le=1)  # learning rate (thesis: "a small constant value is used")
    gamma: float = bounded(0.9, ge=0, lt=1)  # discount factor
    epsilon: float = bounded(0.1, ge=0, le=1)  # exploration: probability of a random action per row and step
    epsilon_final: Optional[float] = bounded(0.0, ge=0, le=1)  # epsilon of a row's last episode, linear from
    # epsilon (None: constant)
    speed_unit: float = 1000.0  # motor units of a wheel command of 1 (E-puck: effectors take -1000 .. 1000)
    crash_penalty: float = 40000.0  # reward of the step that crashes (negated); ends the episode
    proximity: float = 0.0  # weight of the nearest-obstacle term (1.4.1's i) in the reward
    random_ties: bool = True  # greedy picks uniformly among equal best Q-values (False: the first)


class QLearning(OnlineLearner):
    """Tabular Q-learning (thesis Alg. 7): epsilon-greedy, batched over independent tables (one per run)."""

    def __init__(self, *, alpha, gamma, epsilon, epsilon_final, speed_unit, crash_penalty, proximity, random_ties, rng):
        self.alpha, self.gamma, self.epsilon = float(alpha), float(gamma), float(epsilon)
        self.epsilon_final = None if epsilon_final is None else float(epsilon_final)
        self.speed_unit, self.crash_penalty, self.proximity = float(speed_unit), float(crash_penalty), float(proximity)
        self.random_ties = bool(random_ties)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.updates = 0

    # ------------------------------------------------------------------------------------ the rule
    def update(self, table: np.ndarray, states, actions, rewards, next_states, done, mask=None) -> np.ndarray:
        """Eq. 1.26 in place on ``table[B, S, A]`` for the rows of ``mask`` (all rows for None); returns
        the TD errors ``float[B]`` (0 where masked out)."""
        B = table.shape[0]
        rows = np.arange(B)
        s, a, s2 = (np.asarray(v, dtype=np.int64) for v in (states, actions, next_states))
        r = np.asarray(rewards, dtype=np.float64)
        done = np.asarray(done, dtype=bool)
        mask = np.ones(B, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        target = r + self.gamma * np.where(done, 0.0, table[rows, s2].max(axis=-1))
        delta = np.where(mask, target - table[rows, s, a], 0.0)
        np.add.at(table, (rows, s, a), self.alpha * delta)  # one (b, s, a) per row: rows never collide
        self.updates += int(mask.sum())
        return delta

    def greedy(self, values: np.ndarray) -> np.ndarray:
        """``int[B]``: each row's best action for its Q-values ``values[B, A]``; among equal best values the
        first, or with ``random_ties`` a uniformly random one (drawn from ``rng``)."""
        values = np.asarray(values, dtype=np.float64)
        best = values == values.max(axis=1, keepdims=True)
        if not self.random_ties:
            return best.argmax(axis=1)
        return np.where(best, self.rng.random(values.shape), -1.0).argmax(axis=1)

    def explore(self, greedy: np.ndarray, n_actions: int, progress: np.ndarray | None = None) -> np.ndarray:
        """Epsilon-greedy: each row's ``greedy`` action, or with probability epsilon a uniform one; with
        ``epsilon_final``, row b's epsilon is ``epsilon + (epsilon_final - epsilon) * progress[b]`` (the
        fraction of its learning done, 0 .. 1; None: 0)."""
        greedy = np.asarray(greedy, dtype=np.int64)
        epsilon = np.full(len(greedy), self.epsilon)
        if self.epsilon_final is not None and progress is not None:
            epsilon += (self.epsilon_final - self.epsilon) * np.clip(np.asarray(progress, dtype=np.float64), 0.0, 1.0)
        if not epsilon.any():
            return greedy
        random = self.rng.integers(n_actions, size=len(greedy))
        return np.where(self.rng.random(len(greedy)) < epsilon, random, greedy)

    def reward(
        self, commands: np.ndarray, crashed: np.ndarray, obs: np.ndarray | None = None, n_levels: int = 7
    ) -> np.ndarray:
        """``float[B]`` for wheel commands ``[B, 2]`` (fractions in [-1, 1]) and ``crashed[B]`` (see the
        module docstring); ``obs[B, n]`` are the perception codes the step started from."""
        c = np.asarray(commands, dtype=np.float64)
        speed_sum = self.speed_unit * (c[:, 0] + c[:, 1])
        straight = 1.0 - np.sqrt(np.clip(0.5 * np.abs(c[:, 0] - c[:, 1]), 0.0, 1.0))
        r = speed_sum * straight
        if self.proximity and obs is not None:
            r = r - self.proximity * np.asarray(obs, dtype=np.float64).max(axis=1) / max(n_levels - 1, 1)
        return np.where(np.asarray(crashed, dtype=bool), -self.crash_penalty, r)

    # ------------------------------------------------------------------------------ Learner contract
    def state_dict(self) -> dict[str, Any]:
        return {
            "alpha": self.alpha,
            "gamma": self.gamma,
            "epsilon": self.epsilon,
            "updates": self.updates,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.alpha, self.gamma, self.epsilon = float(state["alpha"]), float(state["gamma"]), float(state["epsilon"])
        self.updates = int(state.get("updates", 0))
        if "rng" in state:
            self.rng.bit_generator.state = state["rng"]
