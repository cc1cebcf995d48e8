"""The social room and its belief map: the filter is Bayes' rule for the room the simulator runs."""

import itertools

import numpy as np
import pytest

from framework.errors import ConfigError
from plugins.infomax import belief as bm
from plugins.infomax.room import Observation, RoomState, SocialRoom, SocialRoomConfig


def make_room(**changes) -> SocialRoom:
    return SocialRoom(SocialRoomConfig(**changes))


def test_the_prior_is_stationary_under_the_dynamics_without_moves():
    room = make_room(move_rate=0.0, arrival_rate=0.03, leave_rate=0.07)
    assert np.allclose(bm.predict(room, bm.prior(room, 2)), bm.prior(room, 2))
    assert np.isclose(1 - bm.prior(room, 1)[0, 0, 0], 0.03 / (0.03 + 0.07 - 0.03 * 0.07))


def test_prediction_matches_the_simulated_people_from_a_known_room():
    """One step of the simulator from a known room, 40 000 times, against the prediction's marginals.

    A delta belief is factored, and with the one person at the panorama's left end every place's marginal
    evolves exactly as the factored prediction computes it, so the only difference is sampling noise:
    4 binomial standard errors (at most 0.01 here) bound it with a false-alarm rate below 1e-4 per value."""
    room = make_room(locations=4, move_rate=0.3, leave_rate=0.1, arrival_rate=0.05, expression_rate=0.2)
    n = 40_000
    person = np.zeros((n, 4), dtype=np.int64)
    expression = np.zeros((n, 4), dtype=np.int64)
    person[:, 0], expression[:, 0] = 1, 2
    state = RoomState(person, expression, np.zeros(n, dtype=np.int64), 2)
    room._people(state, np.random.default_rng(0))
    empirical = np.stack([(state.expression == s).mean(axis=0) for s in range(room.states)], axis=-1)
    known = np.zeros((1, 4, room.states))
    known[0, 0, 2] = known[0, 1:, 0] = 1
    predicted = bm.predict(room, known)[0]
    assert np.all(np.abs(empirical - predicted) <= 4 * np.sqrt(predicted * (1 - predicted) / n) + 1e-9)
    assert predicted[1, 1:].sum() > 0.1  # the person really moves (the check is not vacuous)


def test_a_perfect_camera_makes_the_places_in_view_certain():
    room = make_room(miss_rate=0.0, false_alarm_rate=0.0, expression_accuracy=1.0)
    assert np.allclose(room.camera_likelihood.sum(axis=1), 1)
    belief = bm.prior(room, 2)
    head = np.array([0, 4])
    camera = np.array([[0, 1, 2], [2, 2, 0]])
    after = bm.update_camera(room, belief, head, camera)
    for b in range(2):
        for j in range(room.fov):
            assert after[b, head[b] + j, camera[b, j]] == 1.0
    assert np.allclose(after[0, 3:], belief[0, 3:])  # places out of view keep their belief
    assert np.isclose(bm.entropy(after)[0], bm.entropy(belief)[0] * 5 / 8)


def test_the_sound_update_is_the_exact_posterior_marginal_of_the_factored_prior():
    """Brute force over the joint states of a 3-place sector, against the filter's per-place formula."""
    room = make_room(locations=3, mic_sector=3, speech_rate=0.4, mic_false_alarm=0.1)
    rng = np.random.default_rng(1)
    belief = rng.dirichlet(np.ones(room.states), size=(1, 3))
    for heard in (True, False):
        brute = np.zeros((3, room.states))
        for joint in itertools.product(range(room.states), repeat=3):
            prior = np.prod([belief[0, i, s] for i, s in enumerate(joint)])
            silent = (1 - room.mic_false_alarm) * np.prod([1 - room.speech_rate if s else 1.0 for s in joint])
            likelihood = 1 - silent if heard else silent
            for i, s in enumerate(joint):
                brute[i, s] += prior * likelihood
        brute /= brute.sum(axis=1, keepdims=True)
        assert np.allclose(bm.update_sound(room, belief, np.array([[heard]]))[0], brute)
        assert np.isclose(
            bm.sound_probability(room, belief)[0, 0],
            1
            - (1 - room.mic_false_alarm)
            * np.prod((belief[0] * [1, 1 - room.speech_rate, 1 - room.speech_rate]).sum(axis=1)),
        )


def test_camera_gain_is_the_expected_entropy_reduction_of_looking():
    room = make_room(locations=2, fov=1)
    rng = np.random.default_rng(2)
    belief = rng.dirichlet(np.ones(room.states), size=(1, 2))
    expected = 0.0
    for report in range(room.states):
        p = belief[0, 0] @ room.camera_likelihood[:, report]
        posterior = bm.update_camera(room, belief, np.array([0]), np.array([[report]]))
        expected += p * bm.place_entropy(posterior)[0, 0]
    assert np.isclose(bm.camera_gain(room, belief)[0, 0], bm.place_entropy(belief)[0, 0] - expected)
    assert np.allclose(bm.window_sums(np.array([[1.0, 2.0, 4.0, 8.0]]), 3), [[7.0, 14.0]])


def test_the_room_is_seeded_and_a_blurred_frame_teaches_nothing():
    room = make_room(turn_blur=1.0)
    runs = []
    for _ in range(2):
        rng = np.random.default_rng(3)
        state = room.reset(5, rng)
        runs.append([room.step(state, np.full(5, 2), rng) for _ in range(4)])
    for a, b in zip(*runs):
        assert np.array_equal(a.camera, b.camera) and np.array_equal(a.sound, b.sound)
    belief = bm.prior(room, 1)
    blurred = Observation(np.array([[1, 1, 1]]), np.array([True]), np.zeros((1, room.sectors), dtype=bool))
    assert np.allclose(
        bm.filter_step(room, belief, np.array([0]), blurred),
        bm.update_sound(room, bm.predict(room, belief), blurred.sound),
    )


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"miss_rate": 1.5}, r"^miss_rate: must be <= 1, got 1.5"),
        ({"fov": 9}, r"^fov: at most locations \(8\), got 9"),
        ({"speech_rate": 1.0}, r"^speech_rate: must be < 1, got 1.0"),
    ],
)
def test_bad_room_settings_are_one_clear_error(changes, message):
    with pytest.raises(ConfigError, match=message):
        make_room(**changes)
