"""Runner ``evolve``: ``runs`` independent runs of a learner on a task (thesis 1.4.1: 10 runs x 200
generations of the GA on ``obstacle_avoidance``), resumable from per-generation checkpoints.

Builds ``robot``, ``world``, ``task`` (given ``robot=`` and ``make_world=``, a function building the
run's world node for ``n_envs`` episodes), ``controller`` (through ``task.make_controller``) and, per
run, a fresh ``learner``; run r fits with its own generator ``ctx.rng("run<r>")``.

Checkpoints: after every generation ``checkpoints/run<r>.pkl`` holds ``{"run", "state"}`` (the
learner's ``state_dict``), written atomically. On start every checkpoint found is loaded and its run
continues from it (a finished run's final state is kept and not rerun), so a killed run rerun into the
same folder ends with the metrics of an uninterrupted one. A checkpoint that cannot be read is a
one-line ``UserError`` naming the file; nothing is overwritten.

Results: ``run<r>/best_params.npy`` (replay with ``simulate``: see table.md), ``figures/fitness.png``
(best and mean fitness per generation of every run, thesis Fig. 1.6), ``table.md`` (thesis beside
ours), metrics (deterministic) and ``timings.json`` (wall clock). The best controller of every run is
re-evaluated in the training world (``runs_successful``: all zones in every trial, no crash step) and,
with ``test_world`` (a world node, e.g. conf/world/epuck_test_maze.yaml), in the test arena.
"""

from __future__ import annotations

import pickle
import time
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from omegaconf import DictConfig, OmegaConf

from framework.errors import ConfigError, UserError
from framework.hookspecs import hookimpl
from framework.interfaces import Runner
from framework.results import atomic_write_bytes

# Thesis 1.4.1 / Fig. 1.6 (Fig. 1.6 plots 100 x fitness; "a successful walk through the whole maze
# corresponds to the fitness 600 and higher").
THESIS = {"runs": 10, "generations": 200, "runs_successful": 10, "successful_fitness": 6.0}


@dataclass
class EvolveConfig:
    runs: int = 10                     # thesis 1.4.1: "repeated 10 times"
    test_world: Optional[Any] = None   # a world node: the best controllers re-evaluated there too
    checkpoint: bool = True            # checkpoints/run<r>.pkl after every generation; resume from them
    figure: bool = True                # figures/fitness.png and figures/best_run.png


def _plain(node):
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


class Evolve(Runner):
    """Independent learner runs on a task, checkpointed per generation; fitness curves, test re-evaluation."""

    def __init__(self, *, runs, test_world, checkpoint, figure):
        if int(runs) < 1:
            raise ConfigError(f"runner.runs must be >= 1, got {runs}")
        self.runs, self.test_world = int(runs), _plain(test_world)
        self.checkpoint, self.figure = bool(checkpoint), bool(figure)

    # ------------------------------------------------------------------------------------ building
    def build_task(self, ctx, robot, world_node, where):
        def make_world(n_envs):
            return ctx.build("world", world_node, where=where, body=robot.body, n_envs=n_envs, n_robots=1,
                             mounted_lights=robot.mounted_lights)
        return ctx.build("task", ctx.cfg.task, where="task", robot=robot, make_world=make_world)

    @staticmethod
    def load_checkpoint(path):
        try:
            data = pickle.loads(path.read_bytes())
            state = data["state"]
            int(state["generation"])
        except Exception as error:  # noqa: BLE001 - any unreadable file is the same user-facing problem
            detail = str(error).splitlines()[0] if str(error) else type(error).__name__
            raise UserError(f"runner 'evolve': corrupt checkpoint {path} ({detail}); delete it to rerun that run "
                            "from the start") from None
        return state

    # ------------------------------------------------------------------------------------------ run
    def run(self, ctx):
        cfg = ctx.cfg
        for role in ("robot", "world", "controller", "learner", "task"):
            if cfg.get(role) is None:
                raise UserError(f"runner 'evolve' needs a {role}: choose one, e.g. {role}=...")
        robot = ctx.build("robot", cfg.robot, where="robot")
        task = self.build_task(ctx, robot, cfg.world, "world")
        controller = task.make_controller(
            lambda **fixed: ctx.build("controller", cfg.controller, where="controller", **fixed))
        paths = [ctx.path(f"checkpoints/run{r}.pkl") for r in range(self.runs)]
        states = {r: self.load_checkpoint(p) for r, p in enumerate(paths) if self.checkpoint and p.is_file()}

        started = time.perf_counter()
        results, seconds, fitted = [], [], [0]
        for r in range(self.runs):
            learner = ctx.build("learner", cfg.learner, where="learner")
            if r in states:
                learner.load_state_dict(states[r])
            total = int(getattr(learner, "generations", 0)) or None
            done = int(states[r]["generation"]) if r in states else 0
            bar = ctx.progress(total=total, desc=f"run {r}")
            bar.update(min(done, total or done))

            def callback(g, stats, bar=bar, pop=int(getattr(learner, "population", 0))):
                fitted[0] += pop * task.trials * task.steps
                bar.update(1)
                bar.set_postfix(best=f"{stats['best_ever']:.3f}")

            def save(g, lrn, path=paths[r], r=r):
                atomic_write_bytes(path, pickle.dumps({"run": r, "state": lrn.state_dict()}))

            t0 = time.perf_counter()
            result = learner.fit(task, controller, ctx.rng(f"run{r}"), callback=callback,
                                 checkpoint=save if self.checkpoint else None)
            seconds.append(time.perf_counter() - t0)
            bar.close()
            results.append(result)
            ctx.path(f"run{r}").mkdir(parents=True, exist_ok=True)
            np.save(ctx.path(f"run{r}/best_params.npy"), np.asarray(result.best_params, dtype=np.float64))
        fit_seconds = time.perf_counter() - started

        # --------------------------------------------------------------- re-evaluation of the bests
        best = np.stack([np.asarray(res.best_params, np.float64) for res in results])
        controller.load(best)
        train = task.diagnostics(controller, ctx.rng("evaluate.train"), episode=0)
        n_zones = train["visited"].shape[-1]
        success = (train["zones"] == n_zones).all(axis=1) & (train["crash_steps"] == 0).all(axis=1)
        metrics: dict[str, Any] = {
            "runs": self.runs,
            "generations": [len(res.history) for res in results],
            "runs_successful": int(success.sum()),
            "fitness_best_mean": float(np.mean([res.best_fitness for res in results])),
            "fitness_best": [float(res.best_fitness) for res in results],
            "train_fitness": train["fitness"].tolist(),
            "train_zones": train["zones"].tolist(),
            "train_crash_steps": train["crash_steps"].tolist(),
        }
        test = None
        if self.test_world is not None:
            test_task = self.build_task(ctx, robot, self.test_world, "runner.test_world")
            controller.load(best)
            test = test_task.diagnostics(controller, ctx.rng("evaluate.test"), episode=0)
            t_zones = test["visited"].shape[-1]
            t_success = (test["zones"] == t_zones).all(axis=1) & (test["crash_steps"] == 0).all(axis=1)
            metrics.update({
                "test_fitness": test["fitness"].tolist(),
                "test_fitness_mean": float(test["fitness"].mean()),
                "test_zones": test["zones"].tolist(),
                "test_crash_steps": test["crash_steps"].tolist(),
                "test_runs_successful": int(t_success.sum()),
            })
        ctx.write_json("timings.json", {
            "seconds_fit": fit_seconds, "seconds_per_run": seconds, "robot_steps_fitted": fitted[0],
            "robot_steps_per_s": fitted[0] / max(fit_seconds, 1e-9),
            "note": "resumed runs count only the generations fitted in this process",
        })
        self.write_table(ctx, metrics, results)
        if self.figure:
            self.figures(ctx, results, task, train, test, robot)
        return metrics

    # ------------------------------------------------------------------------------------- reports
    def write_table(self, ctx, metrics, results):
        gens = max(metrics["generations"])
        rows = [
            ("runs", THESIS["runs"], metrics["runs"]),
            ("generations per run", THESIS["generations"], gens),
            ("runs successful (all zones, both trials, no crash)", f"{THESIS['runs_successful']} / 10",
             f"{metrics['runs_successful']} / {metrics['runs']}"),
            ("best fitness, mean over runs (0..8; Fig. 1.6 shows x100)",
             f">= {THESIS['successful_fitness']:g} (a successful walk)", f"{metrics['fitness_best_mean']:.3f}"),
        ]
        if "test_fitness_mean" in metrics:
            rows.append(("test arena: best controllers' fitness, mean", "-", f"{metrics['test_fitness_mean']:.3f}"))
            rows.append(("test arena: runs successful", "-", f"{metrics['test_runs_successful']} / {metrics['runs']}"))
        lines = ["| quantity | thesis (1.4.1) | ours |", "|---|---|---|", *[f"| {a} | {b} | {c} |" for a, b, c in rows]]
        lines += ["", "| run | best fitness | train fitness (re-evaluated) | zones per trial | crash steps per trial |",
                  "|---|---|---|---|---|"]
        for r in range(metrics["runs"]):
            lines.append(f"| {r} | {metrics['fitness_best'][r]:.3f} | {metrics['train_fitness'][r]:.3f} | "
                         f"{metrics['train_zones'][r]} | {metrics['train_crash_steps'][r]} |")
        lines += ["", "Replay a run's best controller in the training maze:", "",
                  "```", "embodied experiment=demo controller=rbf runner.inputs=[ir] "
                  "'runner.preprocess=[{plugin:perception},{plugin:pairing}]' "
                  "'runner.postprocess=[{plugin:motor_quantise}]' runner.params=<this folder>/run0/best_params.npy",
                  "```", ""]
        ctx.write_text("table.md", "\n".join(lines))

    def figures(self, ctx, results, task, train, test, robot):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4))
        for r, res in enumerate(results):
            g = [h["generation"] for h in res.history]
            ax.plot(g, [h["best"] for h in res.history], color="tab:blue", alpha=0.35, lw=0.8,
                    label="best, per run" if r == 0 else None)
            ax.plot(g, [h["mean"] for h in res.history], color="tab:orange", alpha=0.35, lw=0.8,
                    label="mean, per run" if r == 0 else None)
        n = min(len(res.history) for res in results)
        for key, colour in (("best", "tab:blue"), ("mean", "tab:orange")):
            curve = np.mean([[h[key] for h in res.history[:n]] for res in results], axis=0)
            ax.plot(range(n), curve, color=colour, lw=2, label=f"{key}, mean over runs")
        ax.set_xlabel("generation")
        ax.set_ylabel("fitness (0..8)")
        ax.set_title(f"{len(results)} runs (thesis Fig. 1.6 shows 100 x fitness)")
        ax.legend(loc="lower right", fontsize=8)
        ctx.save_figure(fig, "figures/fitness.png")
        plt.close(fig)
        from plugins.worlds.render import trajectory_figure

        world = task.world(len(results) * task.trials)
        fig = trajectory_figure(world.arena, train["trajectory"][:, None, :], robot.body.radius,
                                train["zone_centres"], train["crashed"][:, None],
                                f"{world.arena.name}: run 0's best, trial 0")
        ctx.save_figure(fig, "figures/best_run.png")
        plt.close(fig)


@hookimpl
def register_components(register):
    register("runner", "evolve", Evolve, EvolveConfig)
