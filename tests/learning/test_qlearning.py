"""Q-learning (thesis 1.2 Alg. 7, 1.4.2): the update rule, batch independence, determinism, the experiment."""

import json

import numpy as np
import pytest

from framework.build import resolve
from framework.errors import ConfigError
from plugins.learners.qlearning import QLearning
from tests.conftest import read_json, run_cli


def learner(**kw):
    params = dict(
        alpha=0.5,
        gamma=0.9,
        epsilon=0.0,
        epsilon_final=None,
        speed_unit=1000.0,
        crash_penalty=40000.0,
        proximity=0.0,
        random_ties=False,
        rng=np.random.default_rng(0),
    )
    return QLearning(**{**params, **kw})


def test_update_rule_on_a_hand_made_transition():
    q = np.zeros((1, 3, 2))
    q[0, 1] = [2.0, 4.0]  # max_a' Q(s'=1, a') = 4
    q[0, 0, 1] = 1.0
    delta = learner().update(q, [0], [1], [0.5], [1], [False])
    # Q <- 1 + 0.5 * (0.5 + 0.9 * 4 - 1) = 1 + 0.5 * 3.1 = 2.55
    assert delta[0] == pytest.approx(3.1) and q[0, 0, 1] == pytest.approx(2.55)
    assert q[0, 1].tolist() == [2.0, 4.0] and q[0, 0, 0] == 0.0 and q[0, 2].tolist() == [0.0, 0.0]
    # a terminal transition (a crash) does not bootstrap: Q <- 2.55 + 0.5 * (-10 - 2.55) = -3.725
    learner().update(q, [0], [1], [-10.0], [1], [True])
    assert q[0, 0, 1] == pytest.approx(-3.725)
    # a masked-out row is not updated
    before = q.copy()
    learner().update(q, [0], [0], [5.0], [1], [False], mask=[False])
    assert np.array_equal(q, before)


def test_reward_pays_straight_forward_motion_in_motor_units_and_punishes_a_crash():
    r = learner().reward(
        np.array([[0.3, 0.3], [-0.5, -0.5], [0.5, -0.5], [0.5, 0.3], [0.5, 0.5]]),
        np.array([False, False, False, False, True]),
    )
    # [300, 300] pays its speed sum 600; reversing pays negatively; spinning nothing
    assert r[0] == pytest.approx(600.0) and r[1] == pytest.approx(-1000.0) and r[2] == pytest.approx(0.0)
    assert r[3] == pytest.approx(800.0 * (1 - np.sqrt(0.1)))
    assert r[4] == -40000.0


def test_rows_learn_independently():
    """Row 0's table after a stream of batched updates is the same whatever row 1 experiences."""
    rng = np.random.default_rng(3)
    T, S, A = 200, 7, 4
    s, a, s2 = rng.integers(S, size=(T, 2)), rng.integers(A, size=(T, 2)), rng.integers(S, size=(T, 2))
    r, done = rng.normal(size=(T, 2)), rng.random((T, 2)) < 0.1
    other = lambda x, hi: np.stack([x[:, 0], rng.integers(hi, size=T)], axis=1)  # noqa: E731
    tables = []
    for variant in range(2):
        q = np.zeros((2, S, A))
        ss, aa, ss2 = (s, a, s2) if variant == 0 else (other(s, S), other(a, A), other(s2, S))
        rr = r if variant == 0 else np.stack([r[:, 0], 100 * rng.normal(size=T)], axis=1)
        for t in range(T):
            learner().update(q, ss[t], aa[t], rr[t], ss2[t], done[t])
        tables.append(q)
        single = np.zeros((1, S, A))
        for t in range(T):
            learner().update(single, ss[t, :1], aa[t, :1], rr[t, :1], ss2[t, :1], done[t, :1])
        assert np.array_equal(single[0], q[0])
    assert np.array_equal(tables[0][0], tables[1][0]) and not np.array_equal(tables[0][1], tables[1][1])


def test_explore_is_epsilon_greedy_and_seeded():
    greedy = np.zeros(10000, dtype=np.int64)
    a = learner(epsilon=0.2, rng=np.random.default_rng(1)).explore(greedy, 25)
    b = learner(epsilon=0.2, rng=np.random.default_rng(1)).explore(greedy, 25)
    assert np.array_equal(a, b)
    assert 0.15 < (a != 0).mean() < 0.25  # random with prob 0.2, of which 24/25 differ from the greedy one
    assert np.array_equal(learner(epsilon=0.0).explore(greedy[:5] + 3, 25), greedy[:5] + 3)


def test_epsilon_falls_linearly_with_each_row_s_progress():
    greedy = np.zeros(20000, dtype=np.int64)
    progress = np.repeat([0.0, 0.5, 1.0], [8000, 8000, 4000])
    a = learner(epsilon=0.2, epsilon_final=0.0, rng=np.random.default_rng(4)).explore(greedy, 25, progress)
    changed = a != 0  # a random action differs from the greedy one with probability 24/25
    # 8000 draws give a standard deviation of about 0.004 on each rate
    assert abs(changed[:8000].mean() - 0.2 * 24 / 25) < 0.015
    assert abs(changed[8000:16000].mean() - 0.1 * 24 / 25) < 0.015
    assert not changed[16000:].any()
    constant = learner(epsilon=0.2, rng=np.random.default_rng(4)).explore(greedy, 25, progress)
    assert abs((constant[16000:] != 0).mean() - 0.2 * 24 / 25) < 0.02


def test_greedy_takes_the_best_action_and_breaks_ties_as_configured():
    values = np.array([[0.0, 2.0, 2.0, 1.0], [-1.0, -3.0, -1.0, -1.0]])
    assert learner(random_ties=False).greedy(values).tolist() == [1, 0]
    many = np.tile(values, (2000, 1))
    picks = learner(random_ties=True, rng=np.random.default_rng(2)).greedy(many)
    assert np.array_equal(picks, learner(random_ties=True, rng=np.random.default_rng(2)).greedy(many))
    top, low = picks[0::2], picks[1::2]
    assert set(top.tolist()) == {1, 2} and set(low.tolist()) == {0, 2, 3}  # only best actions, each of them
    # uniform among the ties: 2000 draws give a standard deviation of about 0.011 on each share
    assert abs((top == 1).mean() - 0.5) < 0.05 and abs((low == 3).mean() - 1 / 3) < 0.05


def test_bad_parameters_are_config_errors():
    for kw in ({"alpha": 0.0}, {"gamma": 1.0}, {"epsilon": 1.5}, {"epsilon_final": -0.1}):
        with pytest.raises(ConfigError, match=rf"^learner.{next(iter(kw))}: must be"):
            resolve("learner", {"plugin": "qlearning", **kw})


TINY = [
    "experiment=obstacle_avoidance_q",
    "runner.episodes=5",
    "runner.steps=40",
    "runner.runs=2",
    "runner.test_steps=40",
]


def test_reduced_cli_run_writes_its_files_and_is_deterministic(tmp_path):
    outs = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        result = run_cli(*TINY, "seed=3", f"hydra.run.dir={out}", timeout=120)
        assert result.returncode == 0, result
        for name in (
            "metrics.json",
            "timings.json",
            "q_tables.npy",
            "episodes.npz",
            "table.md",
            "figures/learning.png",
        ):
            assert (out / name).is_file(), name
        outs.append(out)
    m0, m1 = read_json(outs[0] / "metrics.json"), read_json(outs[1] / "metrics.json")
    assert m0 == m1
    assert "seconds" not in json.dumps(m0)
    q0, q1 = np.load(outs[0] / "q_tables.npy"), np.load(outs[1] / "q_tables.npy")
    assert q0.shape == (2, 343, 25) and np.array_equal(q0, q1) and np.abs(q0).sum() > 0
    lengths = np.load(outs[0] / "episodes.npz")["lengths"]
    assert lengths.shape == (2, 5) and (lengths >= 1).all() and (lengths <= 40).all()
    assert "Table 1.3" in (outs[0] / "table.md").read_text()
    # Fig. 1.8: a greedy test at each of 5 episode counts (test_points 50 capped at the 5 episodes); the policy
    # kept at the last one is the final table's, so its tests are the final test's
    assert m0["test_curve_episodes"] == [1, 2, 3, 4, 5]
    curve = np.load(outs[0] / "episodes.npz")["test_curve"]
    assert curve.shape == (5, 2) and m0["test_length_curve"] == pytest.approx(curve.mean(axis=1).tolist())
    assert curve[-1].tolist() == pytest.approx(m0["test_length_learned_per_run"])


@pytest.mark.campaign  # 2 x 20 s of learning: make test stays under 10 minutes; CI runs it in make test-campaign
@pytest.mark.parametrize("seed", [0, 1])
def test_learned_policy_outlives_a_random_one(tmp_path, seed):
    """Greedy test episodes after a short training are longer than a random policy's from the same starts.

    Budget: 8 runs x 200 episodes of at most 200 steps, epsilon falling 0.1 -> 0; tests of 600 steps
    (longer than training: a random policy barely moves, mean command 0.08 of full speed, and needs time
    to reach a wall). Fig. 1.7's rise of the training episodes is not asserted here: it needs the long
    budget (full run, 30 x 10000 x 800: 250 -> 692 steps, first vs last 10 %); at 8 x 200 x 200 it was
    179 -> 189 and at 8 x 400 x 200 175 -> 197 (seed 0), too small against the spread between seeds.
    """
    out = tmp_path / "run"
    result = run_cli(
        "experiment=obstacle_avoidance_q",
        "runner.episodes=200",
        "runner.steps=200",
        "runner.runs=8",
        "runner.test_steps=600",
        "runner.figure=false",
        f"seed={seed}",
        f"hydra.run.dir={out}",
        timeout=300,
    )
    assert result.returncode == 0, result
    m = read_json(out / "metrics.json")
    print(seed, m["test_length_learned"], m["test_length_random"])
    assert m["test_length_learned"] > 1.1 * m["test_length_random"], m  # seeds 0, 1 gave ratios 1.22, 1.32
