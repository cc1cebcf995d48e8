"""A tabular Q-value policy (thesis 1.2, 1.4.2), batched over policies.

States: each input is a perception code of Table 1.1 (``runner.preprocess: [{plugin: perception},
{plugin: pairing}]`` gives the thesis' three codes left, front, right, each 0 (NOWHERE) .. 6 (CRASHED));
inputs are rounded and clipped to ``0 .. n_levels - 1`` and read as the digits of a base-``n_levels``
number, the first input most significant: ``state = sum_i code_i * n_levels^(n_inputs - 1 - i)``
(``n_levels^n_inputs`` states; 343 for the thesis).

Actions: every pair ``(left, right)`` of ``levels``, index ``a = i_left * len(levels) + i_right``. The default
levels are thesis 1.4's motor values [-500, -100, 200, 300, 500] as fractions of the E-puck's
``max_wheel_speed`` of 1000 steps/s (25 actions).

Parameters of one policy: the table ``Q[n_states, n_actions]`` row-major, ``params[s * n_actions + a] =
Q(s, a)``. ``act`` picks ``argmax_a Q(state, a)`` (the first of equal values) per row, or with probability
``epsilon`` a uniformly random action drawn from ``rng``; ``last_states`` and ``last_actions`` hold what the
last ``act`` saw and chose (for a Q-learning learner). ``initial_params()`` is zeros (every state picks
action 0 until learned).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from framework.errors import ConfigError
from framework.hookspecs import hookimpl
from framework.interfaces import TabularController
from framework.schema import bounded
from plugins.controllers.networks import check_params, check_row, torch_module

MAX_STATES = 1_000_000  # a larger table means the inputs are not perception codes


@dataclass
class QTableConfig:
    levels: list[float] = bounded(factory=lambda: [-0.5, -0.1, 0.2, 0.3, 0.5], ge=-1, le=1)  # wheel commands per wheel
    n_levels: int = bounded(7, ge=1)  # perception codes per input (Table 1.1: NOWHERE .. CRASHED)
    epsilon: float = bounded(0.0, ge=0, le=1)  # exploration: probability of a random action per row and step

    def __post_init__(self):
        if not self.levels:
            raise ConfigError("levels: needs at least one wheel command")


class QTable(TabularController):
    """Q-table policy (thesis 1.2, 1.4.2): perception-code states, wheel-level pairs as actions, (epsilon-)greedy."""

    def __init__(self, config: QTableConfig, *, n_inputs: int, n_outputs: int, rng):
        """``n_inputs``, ``n_outputs``: the task's sizes (``Task.make_controller``), not configurable."""
        levels = np.asarray(config.levels, dtype=np.float64)
        if int(n_outputs) != 2:
            raise ConfigError(f"controller 'qtable' drives two wheels; the task asks for {n_outputs} outputs")
        if int(n_inputs) < 1:
            raise ConfigError(f"controller 'qtable': needs at least one input, got n_inputs={n_inputs}")
        n_levels, epsilon = config.n_levels, config.epsilon
        self.n_inputs, self.n_outputs, self.n_levels = int(n_inputs), 2, int(n_levels)
        self.n_states = self.n_levels**self.n_inputs
        if self.n_states > MAX_STATES:
            raise ConfigError(
                f"controller 'qtable': {self.n_levels}^{self.n_inputs} = {self.n_states} states is too "
                "many; feed it perception codes, e.g. runner.preprocess=[{plugin:perception},"
                "{plugin:pairing}] (3 inputs)"
            )
        self.levels = levels
        self.actions = np.array([(l, r) for l in levels for r in levels])  # [n_actions, 2]
        self.n_actions = len(self.actions)
        self.epsilon, self.rng = float(epsilon), rng
        self.radix = self.n_levels ** np.arange(self.n_inputs)[::-1]
        self.load(np.zeros((1, self.n_params)))

    @property
    def n_params(self) -> int:
        return self.n_states * self.n_actions

    def load(self, params: np.ndarray) -> None:
        params = check_params(params, self.n_params, "qtable")
        self.table = params.reshape(len(params), self.n_states, self.n_actions).copy()
        self.last_states = self.last_actions = None

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Stateless (the table is the parameters): nothing to clear."""

    def state_index(self, obs: np.ndarray) -> np.ndarray:
        """``int[B]``: the state of each row's perception codes ``obs[B, n_inputs]``."""
        codes = np.clip(np.rint(np.asarray(obs, dtype=np.float64)), 0, self.n_levels - 1).astype(np.int64)
        return codes @ self.radix

    def greedy(self, states: np.ndarray) -> np.ndarray:
        """``int[B]``: row b's best action in ``states[b]`` (the first of equal Q-values)."""
        return self.table[np.arange(len(self.table)), states].argmax(-1)

    def act(self, obs: np.ndarray) -> np.ndarray:
        states = self.state_index(obs)
        actions = self.greedy(states)
        if self.epsilon > 0:
            explore = self.rng.random(len(actions)) < self.epsilon
            actions = np.where(explore, self.rng.integers(self.n_actions, size=len(actions)), actions)
        self.last_states, self.last_actions = states, actions
        return self.actions[actions]

    def to_torch(self, row: int = 0):
        """Policy ``row``'s greedy policy as a ``torch.nn.Module`` (perception codes -> wheel commands)."""
        row = check_row(row, len(self.table), "qtable")
        return torch_module("QTableModule", self.table[row], self.actions, self.n_levels, self.n_inputs)


@hookimpl
def register_components(register):
    register("controller", "qtable", QTable, QTableConfig)
