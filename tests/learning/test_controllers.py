"""The neural and tabular controllers of thesis 1.1-1.2: conformance, parameter layouts, state, the RBF
three-step option, the Q-table's greedy choice, the torch export, and an end-to-end run of each."""

import io

import numpy as np
import pytest
import torch

from framework.build import build
from framework.testing import check_controller
from plugins.controllers.elman import Elman, ElmanConfig
from plugins.controllers.mlp import MLP, MLPConfig
from plugins.controllers.networks import sigmoid_of
from plugins.controllers.qtable import QTable, QTableConfig
from plugins.controllers.rbf import RBF, RBFConfig, cover_widths, kmeans, three_step
from tests.conftest import run_cli


def make(name, n_inputs=3, n_outputs=2, **params):
    """Built through the registry as a run builds it: schema defaults, then ``params``; the sizes are the
    task's (constructor dependencies, not schema fields)."""
    return build("controller", {"plugin": name, **params}, seed=0, n_inputs=n_inputs, n_outputs=n_outputs)


FACTORIES = {
    "mlp": lambda: make("mlp", n_inputs=4, hidden=[5, 3]),
    "mlp-single-layer": lambda: make("mlp", n_inputs=4, hidden=[]),
    "elman": lambda: make("elman", n_inputs=4, hidden=3),
    "rbf": lambda: make("rbf", n_inputs=3, units=4),
    "qtable": lambda: make("qtable"),
    "qtable-epsilon-fixed-rng": lambda: QTable(
        QTableConfig(levels=[-0.5, 0.5], n_levels=3, epsilon=0.3), n_inputs=2, n_outputs=2, rng=np.random.default_rng(1)
    ),
}


@pytest.mark.parametrize("name", list(FACTORIES))
def test_check_controller(name):
    if name == "qtable-epsilon-fixed-rng":
        # reset(mask) and permuted batches change the generator's draws, so only the shapes are checked.
        c = FACTORIES[name]()
        c.load(np.random.default_rng(0).normal(size=(3, c.n_params)))
        out = c.act(np.zeros((3, 2)))
        assert out.shape == (3, 2) and np.isin(out, [-0.5, 0.5]).all()
        return
    check_controller(FACTORIES[name], input_range=(0.0, 6.0))


def test_mlp_flat_layout():
    c = MLP(MLPConfig(hidden=[2], steepness=2.0), n_inputs=3, n_outputs=2)
    assert c.n_params == 3 * 2 + 2 + 2 * 2 + 2
    p = np.arange(c.n_params, dtype=float)[None] / 10
    c.load(p)
    w1, b1 = p[0, :6].reshape(2, 3), p[0, 6:8]
    w2, b2 = p[0, 8:12].reshape(2, 2), p[0, 12:14]
    x = np.array([[0.5, -1.0, 2.0]])
    h = 1 / (1 + np.exp(-(w1 @ x[0] + b1) * 2.0))
    expected = 2 / (1 + np.exp(-(w2 @ h + b2) * 2.0)) - 1
    assert np.allclose(c.act(x)[0], expected)
    assert np.allclose([sigmoid_of(v, 1.0) for v in (-1e4, 0.0, 1e4)], [0, 0.5, 1])  # no overflow


def test_elman_state_per_row_and_reset_mask():
    c = Elman(ElmanConfig(hidden=3), n_inputs=2, n_outputs=2)
    assert c.n_params == 3 * 2 + 3 * 3 + 3 + 2 * 3 + 2
    rng = np.random.default_rng(0)
    row = rng.normal(size=c.n_params)
    c.load(np.stack([row, row]))
    x = rng.normal(size=(5, 2))
    first = c.act(np.stack([x[0], x[0]]))
    second = c.act(np.stack([x[1], x[1]]))
    assert not np.allclose(first, second) and np.allclose(second[0], second[1])
    c.reset(np.array([True, False]))
    assert np.allclose(c.context[0], 0) and not np.allclose(c.context[1], 0)
    again = c.act(np.stack([x[0], x[0]]))
    assert np.allclose(again[0], first[0]) and not np.allclose(again[1], first[1])
    c.load(np.stack([row, row]))
    assert np.allclose(c.context, 0)


def test_rbf_blocks_cover_the_vector_and_hold_one_unit_each():
    c = RBF(RBFConfig(units=4), n_inputs=3, n_outputs=2)
    covered = np.concatenate([np.arange(c.n_params)[s] for s in c.blocks])
    assert np.array_equal(covered, np.arange(c.n_params))
    assert len(c.unit_blocks) == 4 and all(s.stop - s.start == 3 + 1 + 2 for s in c.unit_blocks)
    p = np.random.default_rng(0).normal(size=c.n_params)
    c.load(p[None])
    for j, s in enumerate(c.unit_blocks):
        block = p[s]
        assert np.allclose(c.centres[0, j], block[:3]) and c.widths[0, j] == block[3]
        assert np.allclose(c.weights[0, j], block[4:])
    assert np.allclose(c.bias[0], p[c.blocks[-1]])
    assert sorted(c.output_indices) == sorted(
        [*range(4 * 6, c.n_params), *[j * 6 + 4 + s for j in range(4) for s in range(2)]]
    )
    # eq. 1.5 at a centre: that unit gives exp(0) = 1
    q = c.pack(
        np.array([[0, 0, 0], [5, 5, 5], [9, 9, 9], [-5, -5, -5]]),
        np.ones(4),
        weights=np.array([[0.3, -0.2], [0, 0], [0, 0], [0, 0]]),
        bias=[0.1, 0.1],
    )
    c.load(q[None])
    assert np.allclose(c.act(np.zeros((1, 3))), [[0.4, -0.1]])
    assert np.allclose(c.act(np.full((1, 3), 100.0)), [[0.1, 0.1]])  # far from every unit: the bias


def test_rbf_three_step_kmeans_finds_clusters():
    rng = np.random.default_rng(0)
    truth = np.array([[0.0, 0.0], [5.0, 5.0], [0.0, 6.0]])
    samples = np.concatenate([t + 0.1 * rng.standard_normal((50, 2)) for t in truth])
    centres = kmeans(samples, 3, np.random.default_rng(1))
    for t in truth:
        assert np.min(np.linalg.norm(centres - t, axis=1)) < 0.1
    widths = cover_widths(truth, 1.0)
    assert np.allclose(widths, [6.0, np.hypot(5, 1), np.hypot(5, 1)])
    c = RBF(RBFConfig(units=3), n_inputs=2, n_outputs=2)
    p = three_step(c, samples, np.random.default_rng(1))
    assert p.shape == (c.n_params,) and np.allclose(p[c.output_indices], 0)
    c.load(p[None])
    assert np.all(c.hidden(samples).max(1) > 0.3)  # every sample lies in some unit's area


def test_qtable_greedy_picks_the_argmax():
    c = QTable(QTableConfig(), n_inputs=3, n_outputs=2, rng=np.random.default_rng(0))
    assert c.n_states == 343 and c.n_actions == 25 and c.n_params == 343 * 25
    table = np.random.default_rng(0).normal(size=(2, 343, 25))
    c.load(table.reshape(2, -1))
    obs = np.array([[4, 0, 0], [6, 2.2, 7.9]])  # [NEAR, NOWHERE, NOWHERE]; clipped to CRASHED
    states = c.state_index(obs)
    assert list(states) == [4 * 49, 6 * 49 + 2 * 7 + 6]
    out = c.act(obs)
    for b in range(2):
        a = table[b, states[b]].argmax()
        assert np.allclose(out[b], c.actions[a]) and c.last_actions[b] == a
    assert np.allclose(c.actions[8], [-0.1, 0.3])  # a = i_left * 5 + i_right
    explorer = QTable(
        QTableConfig(levels=[-0.5, 0.5], n_levels=3, epsilon=1.0), n_inputs=1, n_outputs=2, rng=np.random.default_rng(0)
    )
    explorer.load(np.tile([10.0, 0, 0, 0], (1, 3)).reshape(1, -1))
    chosen = {tuple(explorer.act(np.zeros((1, 1)))[0]) for _ in range(50)}
    assert len(chosen) > 1


def _roundtrip(module):
    buffer = io.BytesIO()
    torch.save(module, buffer)
    buffer.seek(0)
    return torch.load(buffer, weights_only=False)


@pytest.mark.parametrize("name", ["mlp", "rbf", "qtable"])
def test_torch_export_matches_the_batched_controller(name):
    c = FACTORIES[name]()
    rng = np.random.default_rng(3)
    c.load(rng.normal(size=(3, c.n_params)))
    obs = rng.uniform(0, 6, (3, c.n_inputs))
    out = c.act(obs)
    for row in range(3):
        module = _roundtrip(c.to_torch(row))
        x = torch.as_tensor(obs[row : row + 1])
        assert np.allclose(module(x).detach().numpy(), out[row : row + 1], atol=1e-5)
        assert np.allclose(c.to_torch(row)(x).detach().numpy(), out[row : row + 1], atol=1e-5)


def test_torch_export_elman_steps_with_its_own_state():
    c = FACTORIES["elman"]()
    rng = np.random.default_rng(4)
    c.load(rng.normal(size=(2, c.n_params)))
    seq = rng.uniform(0, 6, (6, 2, c.n_inputs))
    outs = np.stack([c.act(x) for x in seq])
    for row in range(2):
        module = c.to_torch(row)
        steps = [module(torch.as_tensor(x[row])).detach().numpy() for x in seq[:3]]
        module = _roundtrip(module)  # the copy layer travels with it
        steps += [module(torch.as_tensor(x[row])).detach().numpy() for x in seq[3:]]
        assert np.allclose(np.stack(steps), outs[:, row], atol=1e-5)
        module.reset_state()
        assert np.allclose(module(torch.as_tensor(seq[0, row])).detach().numpy(), outs[0, row], atol=1e-5)


def test_mlp_runs_end_to_end_on_the_raw_sensors(tmp_path):
    result = run_cli(
        "experiment=demo",
        "controller=mlp",
        "runner.steps=20",
        "runner.figure=false",
        f"hydra.run.dir={tmp_path / 'run'}",
    )
    assert result.returncode == 0, result


def test_each_runs_end_to_end_in_simulate_on_perceptions(tmp_path):
    """One sweep (one process) over the four, on thesis 1.4's paired perception codes."""
    result = run_cli(
        "-m",
        "experiment=demo",
        "controller=mlp,elman,rbf,qtable",
        "runner.preprocess=[{plugin:perception},{plugin:pairing}]",
        "runner.steps=20",
        "runner.figure=false",
        f"hydra.sweep.dir={tmp_path / 'sweep'}",
    )
    assert result.returncode == 0, result
    rows = (tmp_path / "sweep" / "summary.csv").read_text().splitlines()[1:]
    assert len(rows) == 4 and all(",COMPLETED," in row for row in rows), rows
