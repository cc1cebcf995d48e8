"""Runner ``q_learning``: thesis 1.4.2, Q-learning of obstacle avoidance (Alg. 7, Fig. 1.7-1.8, Table 1.3).

``runs`` independent learners (one ``qtable`` controller row and one Q-table each, updated by the
``qlearning`` learner) learn side by side in one batched world of ``n_envs = runs``. The state is
Table 1.1's perceptions of the coupled sensor pairs (``preprocess``: perception, pairing: left, front,
right); an action is a pair of the controller's wheel levels.

Starts: each run draws ``starts`` (thesis: 5) start poses once, with the world's start rule (the
experiment sets ``world.start: random``: uniform in free space); every episode begins at one of them,
chosen uniformly.

Episodes: asynchronous restarts. A row's episode ends when it crashes (a terminal transition, no
bootstrap) or when it has run ``steps`` steps (not terminal: the budget is not part of the task); that
row alone then restarts at one of its starts while the other rows go on, and a row that has done its
``episodes`` episodes stands still (masked out of every update) until all have. So row r's experience is
a function of its own table, starts and random draws only, and early, short episodes cost little. A row's
exploration rate follows its own progress (episodes done over ``episodes - 1``: the learner's
``epsilon_final`` schedule).

After learning, every run's greedy table (no exploration) and a uniformly random policy run one test
episode from each of the run's starts (at most ``test_steps`` steps, ending on a crash); their lengths are
the ``test_*`` metrics. Fig. 1.8's testing phase: each run's greedy policy is kept when the run has done
each of ``test_points`` evenly spaced episode counts, and every kept policy runs the same test after
learning (``test_length_curve``: the mean over runs and starts at ``test_curve_episodes``). Files:
``q_tables.npy`` ``[runs, states, actions]``, ``episodes.npz`` (per-run episode lengths and returns, the
test curve per run), ``figures/learning.png`` (Fig. 1.7: mean episode length over episodes; Fig. 1.8: the
test curve), ``trajectories.npz`` (the best run's greedy test episode from its first
start, for the report's replay), ``table.md`` (Table 1.3 from the thesis beside the best run's table);
wall-clock time goes to ``timings.json`` only.
"""

from __future__ import annotations

import io
import time
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from framework.build import component_field, require_kind
from framework.hookspecs import hookimpl
from framework.interfaces import OnlineLearner, Runner, TabularController
from framework.results import atomic_write_bytes
from framework.schema import bounded
from plugins.tasks.loop import SensorimotorLoop

# Thesis Table 1.3: (left, front, right), best action [left, right], Q-value.
TABLE_1_3 = [
    (("NOWHERE", "NOWHERE", "VERYFAR"), (500, 300), 5775.71729),
    (("NOWHERE", "NOWHERE", "NOWHERE"), (300, 300), 5768.35059),
    (("VERYFAR", "NOWHERE", "NOWHERE"), (300, 500), 5759.31055),
    (("NOWHERE", "NOWHERE", "FEEL"), (300, 300), 5753.71240),
    (("NOWHERE", "VERYFAR", "NOWHERE"), (500, 100), 5718.16797),
    (("CRASHED", "CRASHED", "CRASHED"), (300, 500), -40055.38281),
    (("CRASHED", "NOWHERE", "CRASHED"), (300, 300), -40107.77734),
    (("NOWHERE", "CRASHED", "VERYNEAR"), (300, 500), -40128.28906),
    (("FAR", "VERYNEAR", "CRASHED"), (300, 500), -40210.53125),
    (("NOWHERE", "CRASHED", "NEAR"), (200, 500), -40376.87891),
]


@dataclass
class QLearningRunnerConfig:
    episodes: int = bounded(10000, ge=1)  # thesis 1.4.2: 10000 episodes
    steps: int = bounded(800, ge=1)  # thesis 1.4.2: at most 800 simulation steps per episode
    runs: int = bounded(30, ge=1)  # thesis Fig. 1.7-1.8: thirty runs (side by side: n_envs = runs)
    starts: int = bounded(5, ge=1)  # thesis: one of 5 randomly chosen positions per episode
    test_steps: Optional[int] = bounded(None, ge=1)  # budget of a test episode (None: steps)
    test_points: int = bounded(50, ge=0)  # Fig. 1.8: greedy tests at this many moments of learning (0: none)
    inputs: Optional[list[str]] = field(default_factory=lambda: ["ir"])  # robot sensors the states come from
    preprocess: list[Any] = component_field(  # Table 1.1 perceptions of the pairs left, front, right
        "preprocessor", default_factory=lambda: [{"plugin": "perception"}, {"plugin": "pairing"}]
    )
    postprocess: list[Any] = component_field("preprocessor", default_factory=list)  # on the motor commands
    figure: bool = True


class QLearningRunner(Runner):
    """Q-learning of obstacle avoidance (thesis 1.4.2): R independent Q-tables learn side by side, then greedy tests."""

    metric_names = (
        "arena",
        "runs",
        "episodes",
        "steps",
        "starts",
        "states",
        "actions",
        "episode_length_first10",
        "episode_length_last10",
        "episode_return_first10",
        "episode_return_last10",
        "crash_fraction_first10",
        "crash_fraction_last10",
        "test_length_learned",
        "test_length_random",
        "test_length_learned_per_run",
        "test_length_random_per_run",
        "test_full_episodes_learned",
        "test_curve_episodes",
        "test_length_curve",
        "states_visited_mean",
        "best_run",
    )

    def __init__(self, config: QLearningRunnerConfig, *, preprocess, postprocess):
        c = self.config = config
        self.episodes, self.steps, self.runs, self.n_starts = int(c.episodes), int(c.steps), int(c.runs), int(c.starts)
        self.test_steps = int(c.test_steps) if c.test_steps is not None else self.steps
        points = min(int(c.test_points), self.episodes)
        self.marks = np.unique(np.round(np.arange(1, points + 1) * self.episodes / max(points, 1)).astype(np.int64))
        self.inputs = None if c.inputs is None else list(c.inputs)
        self.preprocess, self.postprocess, self.figure = list(preprocess), list(postprocess), c.figure

    # ------------------------------------------------------------------------------------------ parts
    def setup(self, ctx):
        cfg = ctx.cfg
        ctx.require("q_learning", "robot", "world", "controller", "learner")
        self.robot = ctx.build("robot", cfg.robot, where="robot")
        self.world = ctx.build(
            "world",
            cfg.world,
            where="world",
            body=self.robot.body,
            n_envs=self.runs,
            n_robots=1,
            mounted_lights=self.robot.mounted_lights,
        )
        self.loop = SensorimotorLoop(self.robot, self.inputs, self.preprocess, self.postprocess, where="runner")
        self.controller = ctx.build(
            "controller", cfg.controller, where="controller", n_inputs=self.loop.n_inputs, n_outputs=2
        )
        require_kind(
            self.controller, TabularController, "controller", "controller", "runner 'q_learning'", ctx.registry
        )
        self.controller.load(np.zeros((self.runs, self.controller.n_params)))
        self.learner = ctx.build("learner", cfg.learner, where="learner")
        require_kind(self.learner, OnlineLearner, "learner", "learner", "runner 'q_learning'", ctx.registry)

    def observe(self) -> np.ndarray:
        return np.asarray(self.loop.observe(self.world)[0], dtype=np.float64)

    def drive(self, actions: np.ndarray, moving: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Apply action indices ``[B]`` (rows not ``moving`` stand still); ``(commands[B, 2] as sent, as
        fractions of the maximum, crashed[B])``."""
        commands, crashed = self.loop.drive(self.world, self.controller.actions[actions], moving, "controller 'qtable'")
        return commands[:, 0], crashed[:, 0] & moving

    # ------------------------------------------------------------------------------------- learning
    def learn(self, ctx, starts: np.ndarray, rng: np.random.Generator):
        B, E, K = self.runs, self.episodes, self.n_starts
        rows = np.arange(B)
        table, learner, ctrl = self.controller.table, self.learner, self.controller
        lengths = np.zeros((B, E), dtype=np.int64)
        returns = np.zeros((B, E))
        crashes = np.zeros((B, E), dtype=bool)
        visits = np.zeros((B, ctrl.n_states), dtype=np.int64)
        done_eps = np.zeros(B, dtype=np.int64)
        t = np.zeros(B, dtype=np.int64)
        ret = np.zeros(B)
        self.world.reset(rng, starts[rows, rng.integers(K, size=B)])
        obs = self.observe()
        s = ctrl.state_index(obs)
        active = np.ones(B, dtype=bool)
        policies = np.zeros((len(self.marks), B, ctrl.n_states), dtype=np.int64)  # the greedy policy at each mark
        bar = ctx.progress(total=E, desc="q-learning episodes")
        shown = 0
        while active.any():
            a = learner.explore(learner.greedy(table[rows, s]), ctrl.n_actions, done_eps / max(E - 1, 1))
            commands, crashed = self.drive(a, active)
            obs2 = self.observe()
            s2 = ctrl.state_index(obs2)
            r = learner.reward(commands, crashed, obs, ctrl.n_levels)
            learner.update(table, s, a, r, s2, crashed, active)
            np.add.at(visits, (rows[active], s[active]), 1)
            t += active
            ret += np.where(active, r, 0.0)
            end = active & (crashed | (t >= self.steps))
            if end.any():
                i = done_eps[end]
                lengths[end, i], returns[end, i], crashes[end, i] = t[end], ret[end], crashed[end]
                done_eps += end
                self.keep_policies(policies, end & np.isin(done_eps, self.marks), done_eps)
                t[end], ret[end] = 0, 0.0
                active = done_eps < E
                poses = self.world.poses.copy()
                poses[end] = starts[rows[end], rng.integers(K, size=int(end.sum()))]
                self.world.reset(rng, poses)
                obs2 = self.observe()
                s2 = ctrl.state_index(obs2)
                low = int(done_eps.min())
                if low > shown:
                    bar.update(low - shown)
                    shown = low
            obs, s = obs2, s2
        bar.close()
        return lengths, returns, crashes, visits, policies

    def keep_policies(self, policies: np.ndarray, rows: np.ndarray, done: np.ndarray) -> None:
        """Into ``policies[mark, row]``: the controller's greedy action in every state, for the ``rows`` that
        have just done a marked number of episodes (``done``)."""
        if not rows.any():
            return
        marks = np.searchsorted(self.marks, done[rows])
        for state in range(self.controller.n_states):
            policies[marks, np.flatnonzero(rows), state] = self.controller.greedy(np.full(self.runs, state))[rows]

    def test(self, starts: np.ndarray, choose, trace: list | None = None) -> np.ndarray:
        """``int[B, K]``: steps of one episode from each start, each step's actions ``choose(states[B])``;
        ``trace`` (a list) gets the poses ``[B, 1, 3]`` of every step of the episodes from the first start."""
        B, K = self.runs, self.n_starts
        out = np.zeros((B, K), dtype=np.int64)
        for k in range(K):
            self.world.reset(np.random.default_rng(k), starts[:, k])
            alive = np.ones(B, dtype=bool)
            record = trace.append if trace is not None and k == 0 else lambda poses: None
            record(self.world.poses.copy())
            s = self.controller.state_index(self.observe())
            for _ in range(self.test_steps):
                _, crashed = self.drive(choose(s), alive)
                record(self.world.poses.copy())
                out[:, k] += alive
                alive &= ~crashed
                if not alive.any():
                    break
                s = self.controller.state_index(self.observe())
        return out

    # ------------------------------------------------------------------------------------------ run
    def run(self, ctx):
        self.setup(ctx)
        self.robot.reset(ctx.rng("robot"))
        start_rng = ctx.rng("runner.starts")
        starts = np.stack(
            [self.world.draw_start_poses(start_rng) for _ in range(self.n_starts)], axis=1
        )  # [B, K, 1, 3]
        started = time.perf_counter()
        lengths, returns, crashes, visits, policies = self.learn(ctx, starts, ctx.rng("runner.episodes"))
        learn_s = time.perf_counter() - started
        greedy_trace: list[np.ndarray] = []
        learned = self.test(starts, self.controller.greedy, greedy_trace)
        random_rng, A = ctx.rng("runner.random_policy"), self.controller.n_actions
        random = self.test(starts, lambda s: random_rng.integers(A, size=self.runs))
        rows = np.arange(self.runs)
        kept = ctx.progress(policies, total=len(policies), desc="testing the kept policies (Fig. 1.8)")
        curve = np.array([self.test(starts, lambda s, p=p: p[rows, s]).mean(axis=1) for p in kept])  # [marks, B]
        seconds = time.perf_counter() - started
        tables = self.controller.table
        ctx.write_npy("q_tables.npy", tables)
        atomic_write_bytes(
            ctx.path("episodes.npz"),
            _npz(
                lengths=lengths,
                returns=returns,
                crashed=crashes,
                test_learned=learned,
                test_random=random,
                test_curve_episodes=self.marks,
                test_curve=curve.reshape(len(self.marks), self.runs),
                starts=starts[:, :, 0],
            ),
        )
        tenth = max(1, self.episodes // 10)
        per_run_learned = learned.mean(axis=1)
        best = int(np.argmax(per_run_learned))
        metrics = {
            "arena": self.world.arena.name,
            "runs": self.runs,
            "episodes": self.episodes,
            "steps": self.steps,
            "starts": self.n_starts,
            "states": int(self.controller.n_states),
            "actions": int(self.controller.n_actions),
            "episode_length_first10": float(lengths[:, :tenth].mean()),
            "episode_length_last10": float(lengths[:, -tenth:].mean()),
            "episode_return_first10": float(returns[:, :tenth].mean()),
            "episode_return_last10": float(returns[:, -tenth:].mean()),
            "crash_fraction_first10": float(crashes[:, :tenth].mean()),
            "crash_fraction_last10": float(crashes[:, -tenth:].mean()),
            "test_length_learned": float(learned.mean()),
            "test_length_random": float(random.mean()),
            "test_length_learned_per_run": per_run_learned.tolist(),
            "test_length_random_per_run": random.mean(axis=1).tolist(),
            "test_full_episodes_learned": float((learned >= self.test_steps).mean()),
            "test_curve_episodes": self.marks.tolist(),
            "test_length_curve": curve.mean(axis=1).tolist() if len(curve) else [],
            "states_visited_mean": float((visits > 0).sum(axis=1).mean()),
            "best_run": best,
        }
        ctx.write_json(
            "timings.json",
            {
                "seconds": seconds,
                "learning_seconds": learn_s,
                "robot_steps_per_s": float(lengths.sum()) / max(learn_s, 1e-9),
            },
        )
        ctx.write_text("table.md", self.table_md(tables[best], visits[best], best, metrics))
        if self.figure:
            ctx.save_figure(self.learning_figure(lengths, curve, random), "figures/learning.png")
            from plugins.worlds.replay import save_trajectories

            save_trajectories(
                ctx,
                self.world.arena,
                {"robot": np.stack(greedy_trace)[:, best]},
                dt=self.world.dt,
                radius=self.robot.body.radius,
                title=f"{self.world.arena.name}: run {best}'s greedy test episode from its first start",
            )
        return metrics

    # -------------------------------------------------------------------------------------- reports
    def table_md(self, table: np.ndarray, visits: np.ndarray, best: int, metrics: dict) -> str:
        from plugins.sensors.preprocess import PERCEPTIONS

        ctrl = self.controller
        motor = self.robot.body.max_wheel_speed
        q = table.max(axis=1)
        seen = np.flatnonzero(visits > 0)
        order = seen[np.argsort(-q[seen], kind="stable")]
        ours = [*order[:5], *order[::-1][:5][::-1]] if len(order) >= 10 else list(order)

        def state_names(s: int) -> list[str]:
            digits = [(s // int(r)) % ctrl.n_levels for r in ctrl.radix]
            return [PERCEPTIONS[d] if ctrl.n_levels == len(PERCEPTIONS) else str(d) for d in digits]

        lines = [
            "# Q-learning of obstacle avoidance (thesis 1.4.2)",
            "",
            f"{metrics['runs']} runs x {metrics['episodes']} episodes of at most {metrics['steps']} steps, "
            f"{metrics['starts']} random starts per run.",
            "",
            "| | thesis | ours |",
            "|---|---|---|",
            f"| mean episode length, first 10 % of episodes | (Fig. 1.7, curve only) | {metrics['episode_length_first10']:.1f} |",
            f"| mean episode length, last 10 % of episodes | (Fig. 1.7, curve only) | {metrics['episode_length_last10']:.1f} |",
            f"| greedy test episode length | (Fig. 1.8, curve only) | {metrics['test_length_learned']:.1f} |",
            f"| random policy test episode length | - | {metrics['test_length_random']:.1f} |",
            "",
            "Agreement: the thesis shows curves only (learned episodes grow to the 800-step budget); ours: greedy test "
            f"episodes last {metrics['test_length_learned']:.0f} steps against {metrics['test_length_random']:.0f} "
            f"for a random policy, {100 * metrics['test_full_episodes_learned']:.0f} % of them the whole "
            f"{self.test_steps}-step test budget"
            + (
                " (agreeing)."
                if metrics["test_length_learned"] > metrics["test_length_random"]
                else " (not agreeing: no better than random)."
            )
            + f" The training episodes, exploring epsilon-greedily, go from {metrics['episode_length_first10']:.0f} to "
            f"{metrics['episode_length_last10']:.0f} steps"
            + (
                " (agreeing: Fig. 1.7's rise too)."
                if metrics["episode_length_last10"] > metrics["episode_length_first10"]
                else " (not agreeing: Fig. 1.7's rise)."
            ),
            "",
            "## Table 1.3: 5 states with the biggest and smallest Q-values and their best actions",
            f"(ours: run {best}, the best greedy test, among the states it visited; actions in motor units; "
            "the learner's default reward is on the scale the thesis' Q-values imply: about the wheel-speed sum a step, "
            "-4e4 a crash)",
            "",
            "| thesis state (left, front, right) | action | Q-value | our state | action | Q-value |",
            "|---|---|---|---|---|---|",
        ]
        for i, (state, action, value) in enumerate(TABLE_1_3):
            if i < len(ours):
                s = int(ours[i])
                a = ctrl.actions[int(table[s].argmax())] * motor
                mine = f"{', '.join(state_names(s))} | [{a[0]:g}, {a[1]:g}] | {q[s]:.5f}"
            else:
                mine = "- | - | -"
            lines.append(f"| {', '.join(state)} | [{action[0]}, {action[1]}] | {value:.5f} | {mine} |")
        return "\n".join(lines) + "\n"

    def learning_figure(self, lengths: np.ndarray, curve: np.ndarray, random: np.ndarray):
        """Fig. 1.7 (the training episodes' length) and Fig. 1.8 (``curve [marks, runs]``: greedy test episodes
        at the marks, beside a random policy's)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
        E = lengths.shape[1]
        x = np.arange(1, E + 1)
        mean = lengths.mean(axis=0)
        w = max(1, E // 100)
        smooth = np.convolve(mean, np.ones(w) / w, mode="valid")
        ax.plot(x, mean, color="0.8", lw=0.5, label=f"mean of {lengths.shape[0]} runs")
        ax.plot(x[w - 1 :], smooth, color="C0", label=f"moving mean ({w} episodes)")
        ax.set_xlabel("episode")
        ax.set_ylabel("steps per episode")
        ax.set_title("training (thesis Fig. 1.7)")
        ax.legend(loc="lower right")
        if len(curve):
            mean, std = curve.mean(axis=1), curve.std(axis=1)
            bx.plot(self.marks, mean, color="C0", marker=".", label=f"greedy policy, mean of {curve.shape[1]} runs")
            bx.fill_between(self.marks, mean - std, mean + std, color="C0", alpha=0.2, label="± std over runs")
        bx.axhline(random.mean(), color="C3", ls="--", label="random policy")
        bx.set_xlabel("episodes learned")
        bx.set_ylabel("steps per test episode")
        bx.set_title("testing (thesis Fig. 1.8)")
        bx.legend(loc="lower right", fontsize=8)
        fig.tight_layout()
        return fig


def _npz(**arrays: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


@hookimpl
def register_components(register):
    register("runner", "q_learning", QLearningRunner, QLearningRunnerConfig)
