"""Collective homing's arena allows homing in 500 steps: a hand-written explorer (forward with IR
avoidance, stopping on the ground sensor) reaches the random 10 cm home in nearly every trial, so a
leader that misses home does so by its controller, not because of the arena, the step or the speed."""

from __future__ import annotations

import numpy as np

from framework.interfaces import Controller
from tests.learning.builders import make_task, world_node


class Explorer(Controller):
    """Both wheels at ``speed`` (a fraction of the maximum), steered away from the nearer side's IR
    (inputs 0-2 left, 3-5 right), turning on the spot when the front is blocked; still on the home."""

    n_outputs = 2

    def __init__(self, speed: float, n_inputs: int):
        self.speed, self.n_inputs = speed, n_inputs
        self.params = np.zeros((1, 1))

    @property
    def n_params(self) -> int:
        return 1

    def load(self, params):
        self.params = np.asarray(params)

    def reset(self, mask=None):
        pass

    def act(self, obs):
        ir, ground = obs[:, :8], obs[:, -1]
        left_side = ir[:, 0] + ir[:, 1] + 0.5 * ir[:, 2]
        right_side = ir[:, 5] + ir[:, 4] + 0.5 * ir[:, 3]
        front = ir[:, 1:5].max(axis=1)
        forward = self.speed * (1.0 - front)
        left = forward + 2.0 * left_side - right_side
        right = forward + 2.0 * right_side - left_side
        blocked = front > 0.3
        away = np.where(left_side >= right_side, 0.5, -0.5)
        left, right = np.where(blocked, away, left), np.where(blocked, -away, right)
        home = ground > 0.5
        return np.clip(np.stack([np.where(home, 0.0, left), np.where(home, 0.0, right)], axis=1), -1.0, 1.0)


def lone_leader(speed: float, seeds: int) -> tuple[np.ndarray, np.ndarray]:
    """``(home_found, crash_steps)`` of ``seeds`` x 10 trials of one robot in the collective arena."""
    task, _ = make_task(
        {"plugin": "collective_homing", "robots": 1, "fused": False},
        {"plugin": "khepera", "light_bulb": [0]},
        world_node("collective_arena"),
        {"plugin": "mlp", "hidden": [5]},
    )
    explorer = Explorer(speed, task.n_inputs)
    runs = [task.run(explorer, np.random.default_rng(seed)) for seed in range(seeds)]
    return (np.concatenate([r["home_found"][0] for r in runs]), np.concatenate([r["crash_steps"][0] for r in runs]))


def test_an_explorer_at_a_third_of_full_speed_finds_the_home_in_nearly_every_trial():
    found, crashes = lone_leader(0.3, seeds=3)
    # Measured: 30 of 30 here, 100 of 100 over ten seeds (at 10 cm/s, 0.1 of full speed: 88 of 100).
    # 27 of 30 leaves room for other seeds and noise and still shows that "all ten trials" is reachable.
    assert found.sum() >= 27
    assert (crashes == 0).mean() >= 0.9
