"""The conformance checks accept conforming plugins and name what a broken one gets wrong."""

import numpy as np
import pytest

from embodied_hello.plugin import Oscillator
from framework.testing import ConformanceError, check_controller
from tests.fixtures.plugins.toy import LinearController


def test_stateless_controller_conforms():
    check_controller(lambda: LinearController(n_inputs=3, n_outputs=2))


def test_stateful_example_controller_conforms():
    check_controller(lambda: Oscillator(amplitude=0.8, frequency=0.5, dt=0.1, n_inputs=8, n_outputs=2))


class SharedStateController(LinearController):
    """Broken on purpose: a reset clears every row, whatever the mask says."""

    def load(self, params):
        super().load(params)
        self.t = 0

    def reset(self, mask=None):
        self.t = 0

    def act(self, obs):
        self.t += 1
        return super().act(obs) * self.t


class MixingController(LinearController):
    """Broken on purpose: each row's command depends on the batch mean."""

    def act(self, obs):
        return super().act(obs) + np.asarray(obs).mean()


class WrongShapeController(LinearController):
    def act(self, obs):
        return super().act(obs)[:, :1]


@pytest.mark.parametrize(
    "cls, message",
    [
        (SharedStateController, "reset\\(mask\\) changed rows outside the mask"),
        (MixingController, "depends on other rows"),
        (WrongShapeController, "act returned shape"),
    ],
)
def test_broken_controllers_are_caught(cls, message):
    with pytest.raises(ConformanceError, match=message):
        check_controller(lambda: cls(n_inputs=3, n_outputs=2))
