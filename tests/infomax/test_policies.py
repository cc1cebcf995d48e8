"""The head policies: greedy and DP agree where they must, the DP refuses large rooms, and the natural
actor-critic learns (thesis 1.6: the learned policy beats random, and agrees with the DP on a tiny room)."""

import numpy as np
import pytest
import torch

from plugins.infomax import belief as bm
from plugins.infomax.dp import DPConfig, DPInfeasible, DynamicProgramming, belief_states, q_values
from plugins.infomax.episode import behaviours, rollout
from plugins.infomax.nac import NACConfig, NaturalActorCritic, features
from plugins.infomax.policies import GreedyPolicy, RandomPolicy
from plugins.infomax.room import SocialRoom, SocialRoomConfig

TINY = {"locations": 3, "fov": 1, "expressions": 1, "mic_sector": 3}


def make_room(**changes) -> SocialRoom:
    return SocialRoom(SocialRoomConfig(**changes))


def visited_beliefs(room, steps=12, n=6, seed=0):
    episode = rollout(
        room, RandomPolicy(rng=np.random.default_rng(seed)).fit(room), n, steps, np.random.default_rng(seed)
    )
    return episode.belief[-1], episode.head[-1]


def test_a_one_step_dp_without_microphones_is_the_greedy_policy():
    """Without sounds, Q_1 is the entropy lost to the dynamics plus the blur-weighted camera gain."""
    room = make_room(locations=5, fov=2, speech_rate=0.0, mic_false_alarm=0.0, turn_blur=0.3)
    belief, head = visited_beliefs(room)
    q = q_values(room, belief, head, horizon=1, discount=0.9)
    predicted = bm.predict(room, belief)
    gain = bm.window_sums(bm.camera_gain(room, predicted), room.fov)
    target = room.turn(head[:, None], np.arange(room.n_actions))
    sharp = np.where(target != head[:, None], 1 - room.turn_blur, 1.0)
    drift = (bm.entropy(belief) - bm.entropy(predicted))[:, None]
    assert np.allclose(q, drift + sharp * np.take_along_axis(gain, target, axis=1))
    one_step = DynamicProgramming(DPConfig(horizon=1, discount=0.9, max_beliefs=1e6))
    assert np.array_equal(one_step.fit(room).act(belief, head), GreedyPolicy().fit(room).act(belief, head))


def test_an_undiscounted_future_adds_nothing_to_a_one_step_dp():
    room = make_room(**TINY)
    belief, head = visited_beliefs(room)
    q1 = q_values(room, belief, head, 1, 0.9)
    assert np.allclose(q_values(room, belief, head, 2, 0.0), q1)
    assert not np.allclose(q_values(room, belief, head, 2, 0.9), q1)


def test_dp_refuses_a_room_beyond_its_limit_with_the_count():
    dp = DynamicProgramming(DPConfig(horizon=3, discount=0.9, max_beliefs=2e6))
    tiny, full = make_room(**TINY), make_room()
    assert belief_states(tiny, 3) == sum((3 * 6) ** h for h in (1, 2, 3))  # 3 turns x (2 reports + blur) x 2 sounds
    dp.fit(tiny)
    with pytest.raises(DPInfeasible, match=r"expands 2.43e\+09 belief states .* over max_beliefs=2e\+06"):
        dp.fit(full)


def test_features_see_the_map_from_the_head():
    room = make_room()
    belief = bm.prior(room, 2)
    belief[:, 5] = [1, 0, 0]  # place 5 known empty
    x = features(room, belief, np.array([0, 5]))
    width = room.locations + room.orientations - 1
    assert x.shape == (2, 1 + 2 * width)
    # place 5 sits at offset 5 - head + orientations - 1 from the view: certain, so zero entropy there
    assert x[0, 1 + 5 + 5] == 0 and x[1, 1 + 0 + 5] == 0 and x[0, 1 + 5] > 0


def test_the_natural_step_moves_the_policy_by_the_configured_kl():
    """KL(old || new) on the sampled features after one natural step is step_kl to second order."""
    room = make_room()
    nac = NaturalActorCritic(
        NACConfig(iterations=0, rooms=16, steps=40, discount=0.9, step_kl=0.01, ridge=1e-4),
        rng=np.random.default_rng(0),
    )
    rng = np.random.default_rng(1)
    belief, _ = visited_beliefs(room, n=16)
    x = torch.from_numpy(
        np.stack(
            [features(room, np.tile(belief, (32, 1, 1)), rng.integers(0, room.orientations, 512)) for _ in range(40)]
        )
    )
    action = torch.from_numpy(rng.integers(0, room.n_actions, (40, 512)))
    pi = torch.full((40, 512, room.n_actions), 1 / room.n_actions, dtype=torch.float64)
    chosen = torch.nn.functional.one_hot(action, room.n_actions).to(torch.float64)
    psi = (x[..., :, None] * (chosen - pi)[..., None, :]).flatten(2)
    rewards = torch.from_numpy(rng.random((40, 512)))
    step = nac._natural_step(x, psi, rewards).reshape(x.shape[-1], room.n_actions)
    used = 40 - nac.tail
    new = torch.softmax(x[:used] @ step, dim=-1)
    kl = (pi[:used] * (pi[:used] / new).log()).sum(-1).mean()
    # The step uses the Fisher matrix estimated from 5632 sampled actions; the KL is exact: they agree
    # to the sampling error of that estimate and the third-order terms, within 15 %.
    assert kl == pytest.approx(0.01, rel=0.15)


@pytest.fixture(scope="module")
def tiny_comparison():
    """Random, DP and learned in the tiny room, the learned policy on a reduced budget."""
    room = make_room(**TINY)
    learned = NaturalActorCritic(
        NACConfig(iterations=20, rooms=32, steps=30, discount=0.8, step_kl=0.05, ridge=1e-4),
        rng=np.random.default_rng(2),
    ).fit(room)
    dp = DynamicProgramming(DPConfig(horizon=2, discount=0.9, max_beliefs=1e6)).fit(room)
    random = RandomPolicy(rng=np.random.default_rng(1)).fit(room)
    episodes = {
        name: rollout(room, actor, 24, 60, np.random.default_rng(5))
        for name, actor in (("random", random), ("dp", dp), ("learned", learned))
    }
    return room, {"random": random, "dp": dp, "learned": learned}, episodes


def test_dp_and_the_learned_policy_agree_on_the_tiny_room(tiny_comparison):
    """On the DP's visited beliefs the learned policy turns where the DP turns in most of them (measured
    0.85; random agrees by chance in about 0.45), and its mean entropy is within 5 % of the DP's, a third
    of the DP's margin over random (about 15 %) and over 3 standard errors of the difference (about 1 %)."""
    room, actors, episodes = tiny_comparison
    dp = episodes["dp"]
    belief, head = dp.belief[:-1].reshape(-1, room.locations, room.states), dp.head[:-1].reshape(-1)
    dp_turn = room.turn(head, dp.action.reshape(-1))
    agree = {
        name: np.mean(room.turn(head, actors[name].act(belief, head)) == dp_turn) for name in ("learned", "random")
    }
    assert agree["learned"] >= 0.7 and agree["learned"] > agree["random"] + 0.2, agree
    mean = {name: e.entropy[1:].mean() for name, e in episodes.items()}
    assert abs(mean["learned"] - mean["dp"]) < 0.05 * mean["dp"], mean
    assert mean["random"] > 1.08 * mean["dp"], mean


def test_the_learned_policy_beats_random_and_greedy_in_the_room():
    """A reduced budget (15 updates of 32 rooms x 30 steps) already beats random and greedy (measured by
    0.36 and 0.25 bits); the margins asserted, 0.2 and 0.1 bits, are over 4 standard errors of the
    difference of 48 rooms' means (about 0.02 bits each)."""
    room = make_room()
    learned = NaturalActorCritic(
        NACConfig(iterations=15, rooms=32, steps=30, discount=0.8, step_kl=0.05, ridge=1e-4),
        rng=np.random.default_rng(2),
    ).fit(room)
    assert len(learned.history) == 15 and learned.history[-1] < learned.history[0]
    episodes = {
        name: rollout(room, actor, 48, 120, np.random.default_rng(7))
        for name, actor in (
            ("random", RandomPolicy(rng=np.random.default_rng(1)).fit(room)),
            ("greedy", GreedyPolicy().fit(room)),
            ("learned", learned),
        )
    }
    mean = {name: e.entropy[1:].mean() for name, e in episodes.items()}
    assert mean["learned"] < mean["random"] - 0.2 and mean["learned"] < mean["greedy"] - 0.1, mean
    # greedy's reluctance to turn through a blurred frame: it dwells on faces far longer than random
    assert behaviours(room, episodes["greedy"])["dwell_s"] > 2 * behaviours(room, episodes["random"])["dwell_s"]
