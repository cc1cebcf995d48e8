"""Runner ``evolve``: ``runs`` independent runs of a learner on a task (thesis 1.4.1: 10 runs x 200
generations of the GA on ``obstacle_avoidance``), resumable from per-generation checkpoints, and the
comparisons of Table 1.4 and Fig. 1.15 (several networks, each for ``runs`` runs) in one experiment.

Builds ``robot``, ``world``, ``task`` (given ``robot=`` and ``make_world=``, a function building the
run's world node for ``n_envs`` episodes), then per variant a ``controller`` (through
``task.make_controller``) and, per run, a fresh ``learner``; run r of variant v fits with its own
generator ``ctx.rng("<v>/run<r>")`` (``ctx.rng("run<r>")`` without variants).

Variants: ``controllers`` (label -> controller node) and ``learners`` (label -> learner node) replace
the experiment's controller or learner; with both, every pair runs (label ``<controller>+<learner>``).
Every node is checked before the first generation; ``only`` keeps a subset (a reduced budget).

Runs fit side by side in ``workers`` processes forked from this one (``framework.workers``; default one
per core), or with ``workers: ray`` as Ray tasks on a cluster (``ray_address``): every run draws from its
own generator, so the numbers do not depend on the count or on the node; ``timings.json`` says where each
run ran (``ran_on``).

Checkpoints: after every generation ``checkpoints/[<v>/]run<r>.npz`` holds the learner's ``state_dict``
(``framework.checkpoints``: arrays and JSON, never a pickle) with what it belongs to: the hash of the
run's config (less ``hydra``, ``runner.workers``, ``runner.ray_address`` and ``runner.figure``), the seed,
the variant, the run index, the learner plugin, the population and the number of parameters, and a
checksum; written atomically (temporary ``.run<r>.npz.*.tmp`` files left by a kill are removed on start). On start every
checkpoint found is loaded and its run continues from it (a finished run's final state is kept and not
rerun), so a killed run resumed with ``embodied resume <run folder>`` ends with the metrics of an
uninterrupted one. A checkpoint that cannot be read, was changed after it was written, does not fit
the learner, or belongs to another run (another seed or config, another run's file copied over it) is
a one-line ``UserError`` naming the file, and so is a ``run<r>.pkl`` of older versions (a pickle is
never loaded: loading one can run code); nothing is overwritten. Variant labels become folder names
and are checked like ``name=``.

Results: ``[<v>/]run<r>/best_params.npy`` (replay with ``simulate``: see table.md),
``figures/fitness[_<v>].png`` (the mean, minimal and maximal best fitness over the runs per
generation: thesis Fig. 1.6; run 0's population: Fig. 1.10, 1.11, 1.13), ``figures/comparison.png``
with variants (Table 1.4, Fig. 1.15 left), ``figures/best_run.png`` (and
``figures/test_run.png``), ``table.md`` (the thesis' numbers from ``reference`` beside ours, with a
sentence on agreement), metrics (deterministic) and ``timings.json`` (wall clock). The best
controller of every run is re-evaluated in the training world (``runs_successful``: the task's
``success``; with ``success_sets`` > 1 also ``success_rate``, the fraction of that many fresh trial sets
it succeeds in), in ``test_world`` if given (``test_runs_crash_free``: not one crash step in any trial;
``test_runs_successful`` only where its arena has zones: in one without, the tasks' zone tests cannot
fail), and under the task's ``evaluations`` (e.g. the
light-off test). With ``success_fitness``, ``runs_successful_best_fitness`` counts the runs whose
best-ever training fitness reaches it: the thesis' own count (Table 1.4: its best network found the
zone from every trial). With ``reselect``, a run's best is first chosen again, of its best-ever and its
final population's fittest, by mean fitness or success rate over fresh trial sets (``reselected`` in the
metrics).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from omegaconf import DictConfig, OmegaConf

from framework.build import component_field, require_kind, resolve
from framework.checkpoints import (
    CheckpointError,
    check_old_pickle,
    clean_stale,
    config_hash,
    read_checkpoint,
    write_checkpoint,
)
from framework.config import NAME_PATTERN
from framework.errors import ConfigError, UserError
from framework.hookspecs import hookimpl
from framework.interfaces import EpisodicLearner, EpisodicTask, Runner
from framework.schema import bounded, check_bounds
from framework.workers import RAY, check_workers, resolve_ray_address, run_jobs, worker_count
from plugins.learners.ga import GeneticAlgorithm
from plugins.runners.evolve_report import figures, write_table
from plugins.tasks.building import build_task


@dataclass
class Reselect:
    """``runner.reselect``: a run's best is, of its best-ever and its final population's ``candidates``
    fittest, the one with the highest mean fitness (``by: success``: success rate, ties by fitness) over
    ``trial_sets`` fresh trial sets."""

    candidates: int = bounded(ge=1)
    trial_sets: int = bounded(ge=1)
    by: str = "fitness"  # fitness or success


@dataclass
class EvolveConfig:
    runs: int = bounded(10, ge=1)  # thesis 1.4.1: "repeated 10 times"
    controllers: Optional[Any] = component_field("controller", built=False, default=None)  # label -> controller
    # node: one variant each (Table 1.4)
    learners: Optional[Any] = component_field("learner", built=False, default=None)  # label -> learner node: one
    # variant each (GA vs CMA-ES)
    only: Optional[list[str]] = None  # run just these variant labels (e.g. [mlp5, rbf5])
    test_world: Optional[Any] = component_field("world", built=False, default=None)  # a world node: the best
    # controllers re-evaluated there too
    reference: Optional[Any] = None  # the thesis' numbers for table.md: {source, fitness: {label: {mean, std,
    # min, max}}, runs_successful, note}
    evaluate: Optional[str] = None  # a .npy/.json of saved parameters: score them instead of learning
    checkpoint: bool = True  # checkpoints/run<r>.npz after every generation; resume from them
    workers: Optional[Any] = None  # processes fitting runs side by side (same numbers for any count); null:
    # one per CPU core this process may use, at most one per run; ray: one Ray task per run (framework.workers)
    ray_address: Optional[str] = None  # the Ray cluster of workers=ray; null: RAY_ADDRESS, else auto
    reselect: Optional[Reselect] = None  # {candidates: K, trial_sets: S, by: fitness|success} (Reselect)
    success_sets: int = bounded(1, ge=1)  # trial sets the bests' success is judged on (success_rate)
    success_fitness: Optional[float] = None  # the thesis' count: a run succeeds when its best-ever training
    # fitness reaches this (Table 1.4: 4, the zone found in all four trials; Fig. 1.6: 6, "a successful walk")
    figure: bool = True  # figures/*.png

    def __post_init__(self):
        check_workers(self.workers)
        if self.reselect is not None:
            try:
                check_bounds(Reselect, dataclasses.asdict(self.reselect))
            except ConfigError as error:
                raise ConfigError(f"reselect.{error}") from None
            if self.reselect.by not in ("fitness", "success"):
                raise ConfigError(f"reselect.by: fitness or success, got {self.reselect.by!r}")
        for name in ("controllers", "learners"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, dict) or not value):
                raise ConfigError(
                    f"{name}: a mapping label -> node, e.g. {{mlp5: {{plugin: mlp, hidden: [5]}}}}; got {value!r}"
                )


# Per-episode numbers whose mean over the runs' bests and trials goes into the metrics, where a task has them.
SUMMARY_MEANS = ("fitness", "distance_to_leader", "steps_alive", "steps_near_cylinder", "zones")


def _plain(node):
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


class Evolve(Runner):
    """Independent learner runs on a task per variant, checkpointed per generation; reports."""

    # One variant: its numbers at the top level; several: "table" and "variants" by label; runner.evaluate:
    # "policies" and each world's scores ("test_" for the test world); "<evaluation>_means" as the task names them.
    metric_names = (
        "runs", "table", "variants", "generations", "runs_successful", "runs_successful_best_fitness",
        "fitness_best_mean", "fitness_best", "mean", "std", "min", "max", "success_rate", "success_rate_mean",
        "reselected", "train_*", "test_*", "*_means", "policies", "arena", "fitness", "trial_fitness", "crash_steps", "successful",
    )  # fmt: skip

    def __init__(self, config: EvolveConfig):
        c = self.config = config
        self.runs, self.workers, self.success_sets = c.runs, c.workers, c.success_sets
        self.reselect = None if c.reselect is None else dataclasses.asdict(c.reselect)
        self.test_world, self.controllers, self.learners = (
            _plain(c.test_world),
            _plain(c.controllers),
            _plain(c.learners),
        )
        self.only = None if c.only is None else [str(x) for x in c.only]
        self.reference = _plain(c.reference) or {}
        self.evaluate = None if c.evaluate is None else str(c.evaluate)
        self.checkpoint, self.figure = bool(c.checkpoint), bool(c.figure)
        self.success_fitness = None if c.success_fitness is None else float(c.success_fitness)

    def variants(self, ctx, task) -> list[tuple[str, Any, Any]]:
        """``[(label, controller node, learner node)]``, every node checked (nothing has run yet)."""
        cfg = ctx.cfg
        controllers = self.controllers or {"": cfg.controller}
        learners = self.learners or {"": cfg.learner}
        for l_label, l_node in learners.items():
            where = f"runner.learners.{l_label}" if l_label else "learner"
            component, _ = resolve("learner", l_node, ctx.registry, where)
            require_kind(component.cls, EpisodicLearner, "learner", where, "runner 'evolve'", ctx.registry)
        out = []
        for c_label, c_node in controllers.items():
            resolve("controller", c_node, ctx.registry, f"runner.controllers.{c_label}" if c_label else "controller")
            out += [
                ("+".join(x for x in (c_label, l_label) if x), c_node, l_node) for l_label, l_node in learners.items()
            ]
        if self.only is not None:
            unknown = sorted(set(self.only) - {label for label, _, _ in out})
            if unknown:
                raise ConfigError(f"runner.only: no variant {unknown}; the variants: {[label for label, _, _ in out]}")
            out = [v for v in out if v[0] in self.only]
        return out

    def controller(self, ctx, task, label, c_node):
        """Variant ``label``'s controller, built for ``task`` (its inputs and outputs)."""
        where = f"runner.controllers.{label.split('+')[0]}" if self.controllers else "controller"
        return task.make_controller(lambda **fixed: ctx.build("controller", c_node, where=where, **fixed))

    @staticmethod
    def warm_up(ctx, task, controllers) -> None:
        """One policy of each controller evaluated once before the workers fork, so that what a task
        compiles or builds on first use (the fused loop's kernel: seconds) is done once, here, and not in
        every worker and again for the re-evaluation (Ray tasks on this machine find it in numba's cache).
        Its own generator: the runs' numbers are unchanged."""
        rng = ctx.rng("evolve.warm_up")
        for controller in controllers:
            controller.load(rng.uniform(-1.0, 1.0, (1, int(controller.n_params))))
            task.evaluate(controller, rng)

    def reselect_best(self, task, controller, result, rng):
        """``(result with the reselected best_params, what was compared)``: the best-ever and the final
        population's ``candidates`` fittest (duplicates dropped), each scored over ``trial_sets`` fresh
        evaluations of ``rng`` by its mean fitness, or (``by: success``) by the fraction of them in which
        the task's ``success`` holds, ties broken by mean fitness. Fresh noise every generation makes the
        best-ever the luckiest single evaluation, not the most robust controller."""
        pool = [np.asarray(result.best_params, float)]
        if result.final_population is not None:
            fittest = np.argsort(-np.asarray(result.final_fitness), kind="stable")[: self.reselect["candidates"]]
            pool += list(np.asarray(result.final_population, float)[fittest])
        pool = np.stack(pool)
        pool = pool[np.sort(np.unique(pool, axis=0, return_index=True)[1])]
        controller.load(pool)
        sets = range(self.reselect["trial_sets"])
        if self.reselect["by"] == "success":
            runs = [task.run(controller, rng) for _ in sets]
            means = np.mean([run["fitness"] for run in runs], axis=0)
            rates = np.mean([task.success(run) for run in runs], axis=0)
            chosen = int(np.lexsort((-means, -rates))[0])
        else:
            means = np.mean([task.evaluate(controller, rng) for _ in sets], axis=0)
            rates, chosen = None, int(np.argmax(means))
        shown = {
            "candidates": len(pool),
            "chosen": chosen,
            "chosen_mean": float(means[chosen]),
            "best_ever_mean": float(means[0]),
        }
        if rates is not None:
            shown.update(chosen_success=float(rates[chosen]), best_ever_success=float(rates[0]))
        return dataclasses.replace(result, best_params=pool[chosen].copy()), shown

    @staticmethod
    def load_checkpoint(path, binding, learner, n_params):
        """The learner state in checkpoint ``path``, bound to ``binding`` and fitting ``learner`` (a fresh
        one, loaded with it) and ``n_params``; otherwise a one-line ``UserError`` naming the file."""
        try:
            state = read_checkpoint(path, binding)
        except CheckpointError as error:
            raise UserError(f"runner 'evolve': {error}") from None
        try:
            learner.load_state_dict(state)
            learner.check_state(n_params)
        except Exception as error:  # noqa: BLE001 - a state that does not fit is the same user-facing problem
            detail = str(error).splitlines()[0] if str(error) else type(error).__name__
            raise UserError(
                f"runner 'evolve': corrupt checkpoint {path} ({detail}); delete it to rerun that run from the start"
            ) from None
        return state

    def check_labels(self) -> None:
        """Every variant label, a folder name (``checkpoints/<label>/``, ``<label>/run<r>/``), checked like
        ``name=``: a ``ConfigError`` naming the key, before anything is built."""
        for field, labels in (("controllers", self.controllers), ("learners", self.learners)):
            for label in labels or {}:
                text = str(label)
                if not NAME_PATTERN.fullmatch(text) or ".." in text or "+" in text:
                    raise ConfigError(
                        f"runner.{field}: the label {text!r} is not a name: use up to 100 letters, "
                        "digits and . _ - = , @ (no '/', no '..', no '+', not starting with '.'); it "
                        "names the variant's folders"
                    )
        for c_label in self.controllers or {"": None}:
            for l_label in self.learners or {"": None}:
                label = "+".join(x for x in (str(c_label), str(l_label)) if x)
                if label and not NAME_PATTERN.fullmatch(label):
                    raise ConfigError(
                        f"runner: the variant label {label!r} (runner.controllers key + runner.learners "
                        "key) is longer than 100 characters; it names the variant's folders"
                    )

    @staticmethod
    def binding(cfg, digest, label, r, learner, node, controller) -> dict[str, Any]:
        """What run ``r`` of variant ``label`` is (``digest``: ``config_hash(cfg)``): its checkpoint is
        refused by any run that differs in one of these."""
        plugin = node.get("plugin") if hasattr(node, "get") else None
        return {
            "seed": int(cfg.seed),
            "variant": label,
            "run": int(r),
            "config": digest,
            "learner": None if plugin is None else str(plugin),
            "population": int(learner.population),
            "n_params": int(controller.n_params),
        }

    # ------------------------------------------------------------------------------------------ run
    def run(self, ctx):
        cfg = ctx.cfg
        ctx.require("evolve", "robot", "world", "controller", "learner", "task")
        self.check_labels()
        robot = ctx.build("robot", cfg.robot, where="robot")
        task = build_task(ctx, robot, cfg.world, "world")
        require_kind(task, EpisodicTask, "task", "task", "runner 'evolve'", ctx.registry)
        test_task = build_task(ctx, robot, self.test_world, "runner.test_world") if self.test_world else None
        variants = self.variants(ctx, task)
        if self.evaluate is not None:
            return self.score_saved(ctx, task, test_task, robot, variants)
        prefix = {label: f"{label}/" if label else "" for label, _, _ in variants}
        controllers = {label: self.controller(ctx, task, label, c_node) for label, c_node, _ in variants}
        learner_nodes = {label: l_node for label, _, l_node in variants}
        jobs = [(label, r) for label, _, _ in variants for r in range(self.runs)]
        bindings, states, digest, operators = {}, {}, config_hash(cfg), {}
        if self.checkpoint:
            folder = ctx.path("checkpoints")
            if folder.exists() and not folder.is_dir():
                raise UserError(f"runner 'evolve': {folder} is not a folder; move it away to run into this folder")
            clean_stale(folder)  # left by a kill during a write (the run holds its folder: nothing else writes)
        for label, r in jobs:
            fresh = ctx.build("learner", learner_nodes[label], where="learner")
            if isinstance(fresh, GeneticAlgorithm):
                operators[label] = fresh.operators(controllers[label])
            bindings[label, r] = self.binding(cfg, digest, label, r, fresh, learner_nodes[label], controllers[label])
            path = ctx.path(f"checkpoints/{prefix[label]}run{r}.npz")
            if self.checkpoint:
                try:
                    check_old_pickle(path.with_suffix(".pkl"))
                except CheckpointError as error:
                    raise UserError(f"runner 'evolve': {error}") from None
                if path.exists() and not path.is_file():
                    raise UserError(
                        f"runner 'evolve': checkpoint {path} is not a file; move it away to rerun that "
                        "run from the start"
                    )
                if path.is_file():
                    states[label, r] = self.load_checkpoint(
                        path, bindings[label, r], fresh, int(controllers[label].n_params)
                    )

        def fit(job, send):
            """Run ``job`` = (variant, r) to its last generation; in a worker process when workers > 1 or ray."""
            label, r = job
            learner = ctx.build("learner", learner_nodes[label], where="learner")
            if job in states:
                learner.load_state_dict(states[job])
            send(("start", int(learner.generations) or None, int(states[job]["generation"]) if job in states else 0))
            path = ctx.path(f"checkpoints/{prefix[label]}run{r}.npz")
            robot_steps = int(learner.population) * task.trials * task.steps * task.n_robots

            def save(g, lrn):
                write_checkpoint(path, lrn.state_dict(), bindings[job])

            result = learner.fit(
                task,
                controllers[label],
                ctx.rng(f"{prefix[label]}run{r}"),
                callback=lambda g, stats: send(("generation", robot_steps, stats["best_ever"], task.path)),
                checkpoint=save if self.checkpoint else None,
            )
            reselection = None
            if self.reselect is not None:
                result, reselection = self.reselect_best(
                    task, controllers[label], result, ctx.rng(f"{prefix[label]}run{r}/reselect")
                )
            ctx.write_npy(f"{prefix[label]}run{r}/best_params.npy", np.asarray(result.best_params, np.float64))
            send(("end",))
            return result, reselection

        bars, fitted, ran_on, hot_loop = {}, [0], {}, {}  # hot_loop: per run, the path its episodes took

        def show(i, message):
            if message[0] == "start":
                label, r = jobs[i]
                total, done = message[1:]
                if i in bars:  # its Ray task runs again (its node died)
                    bars.pop(i).close()
                bars[i] = ctx.progress(total=total, desc=f"{label + ' ' if label else ''}run {r}")
                bars[i].update(min(done, total or done))
            elif message[0] == "generation":
                fitted[0] += message[1]
                bars[i].update(1)
                bars[i].set_postfix(best=f"{message[2]:.3f}", loop=message[3])
                hot_loop[f"{prefix[jobs[i][0]]}run{jobs[i][1]}"] = message[3]
            else:
                bars.pop(i).close()

        started = time.perf_counter()
        workers = worker_count(self.workers, len(jobs))
        address = resolve_ray_address(self.config.ray_address) if workers == RAY else None
        if workers == RAY or workers > 1:
            self.warm_up(ctx, task, controllers.values())

        def record_place(i, place):
            label, r = jobs[i]
            ran_on.setdefault(f"{prefix[label]}run{r}", []).append(place)

        try:
            fits = run_jobs(jobs, fit, workers=workers, on_message=show, on_start=record_place, ray_address=address)
        finally:
            for bar in bars.values():
                bar.close()
        report: dict[str, dict[str, Any]] = {}
        for label, _, _ in variants:
            fitted_here = [fit for (job_label, _), fit in zip(jobs, fits) if job_label == label]
            report[label] = self.evaluate_bests(
                ctx, label, task, test_task, controllers[label], [result for result, _ in fitted_here]
            )
            if self.reselect is not None:
                report[label]["reselection"] = [reselection for _, reselection in fitted_here]
            report[label]["operators"] = operators.get(label)
        fit_seconds = time.perf_counter() - started

        metrics = self.metrics(report)
        ctx.write_json(
            "timings.json",
            {
                "seconds": fit_seconds,
                "robot_steps_fitted": fitted[0],
                "robot_steps_per_s": fitted[0] / max(fit_seconds, 1e-9),
                "workers": workers,
                "ray_address": address,
                "ran_on": ran_on,  # per run, where each attempt started: host, pid, Ray node (a retried run has several)
                "hot_loop": hot_loop,  # per run: "compiled blocks", or "per step (<the part without a kernel>)"
                "note": "resumed runs count only the generations fitted in this process; seconds include re-evaluation",
            },
        )
        write_table(ctx, metrics, report, self.reference, task, self.success_sets, self.success_fitness)
        if self.figure:
            figures(ctx, report, task, test_task, robot, self.reference, self.success_fitness)
        return metrics

    def score_saved(self, ctx, task, test_task, robot, variants) -> dict[str, Any]:
        """``evaluate``: the saved parameters scored like the bests of a run (no learning); metrics
        ``fitness[P]``, ``trial_fitness``, ``crash_steps``, ``successful`` (and ``test_*``), and
        ``figures/best_run.png`` (``figures/test_run.png``)."""
        from plugins.controllers.params import load_params

        if len(variants) != 1:
            raise ConfigError(
                f"runner.evaluate: the experiment has {len(variants)} variants; name one with "
                f"runner.only=[<label>] (labels: {[label for label, _, _ in variants]})"
            )
        label, c_node, _ = variants[0]
        controller = self.controller(ctx, task, label, c_node)
        n = int(controller.n_params)
        params = load_params(self.evaluate, n, "runner.evaluate")
        metrics: dict[str, Any] = {"policies": len(params)}
        pictures = {}
        for name, which in (("", task), ("test_", test_task)):
            if which is None:
                continue
            controller.load(params)
            result = which.diagnostics(controller, ctx.rng(f"evaluate.{name or 'train'}"), episode=0)
            metrics.update(
                {
                    f"{name}arena": which.world(len(params) * which.trials).arena.name,
                    f"{name}fitness": result["fitness"].tolist(),
                    f"{name}trial_fitness": result["trial_fitness"].tolist(),
                    f"{name}crash_steps": result["crash_steps"].tolist(),
                    f"{name}successful": int(which.success(result).sum()),
                }
            )
            pictures[f"{name or 'best_'}run"] = (which, result, robot.mounted_lights)
        if self.figure:
            from plugins.runners.evolve_report import trajectory_pictures

            trajectory_pictures(ctx, pictures, robot, f"{label or 'saved parameters'}, policy 0, trial 0")
        return metrics

    # ----------------------------------------------------------------------------- re-evaluation
    def evaluate_bests(self, ctx, label, task, test_task, controller, results) -> dict[str, Any]:
        """The best controller of every run re-evaluated: in training, in the test world, under the
        task's ``evaluations``; what the reports need."""
        best = np.stack([np.asarray(res.best_params, np.float64) for res in results])
        key = f"{label}/" if label else ""
        controller.load(best)
        train = task.diagnostics(controller, ctx.rng(f"{key}evaluate.train"), episode=0)
        entry = {"results": results, "train": train, "success": task.success(train)}
        if test_task is not None:
            controller.load(best)
            entry["test"] = test_task.diagnostics(controller, ctx.rng(f"{key}evaluate.test"), episode=0)
            if np.shape(entry["test"].get("visited", np.zeros((1, 1, 1))))[-1] > 0:  # a zoneless arena: no test
                entry["test_success"] = test_task.success(entry["test"])
        if self.success_sets > 1:
            successes = [entry["success"]]
            for s in range(1, self.success_sets):
                controller.load(best)
                successes.append(task.success(task.run(controller, ctx.rng(f"{key}evaluate.train{s}"))))
            entry["success_rate"] = np.mean(successes, axis=0)
        entry["rules"] = self.rules(task, controller, train, entry.get("test"))
        entry["evaluations"] = {}
        for name, overrides in task.evaluations.items():
            controller.load(best)
            entry["evaluations"][name] = task.diagnostics(
                controller, ctx.rng(f"{key}evaluate.{name}"), episode=0, world_overrides=overrides
            )
        return entry

    @staticmethod
    def rules(task, controller, train, test=None) -> str | None:
        """Table 1.2 and Appendix 2 (``plugins.runners.rules``) for an RBF controller on Table 1.1's
        perceptions of three sensor pairs, and with ``test`` (the test world's re-evaluation) how much of
        its traced episode the training episode's rules cover; None for anything else. ``controller``
        holds the runs' bests and ``train`` their re-evaluation, with run 0's first trial traced."""
        from plugins.controllers.rbf import RBF
        from plugins.sensors.preprocess import MotorQuantise, Pairing, Perception
        from plugins.tasks.base import EpisodeTask

        if not (isinstance(task, EpisodeTask) and isinstance(controller, RBF)):
            return None
        stages = [type(stage) for stage in task.loop.preprocess]
        if stages != [Perception, Pairing] or task.n_inputs != 3:
            return None
        from plugins.runners.rules import rules_in_use, rules_markdown, unit_rules

        limit = task.loop.limit
        quantise = [stage for stage in task.loop.postprocess if isinstance(stage, MotorQuantise)]
        levels = quantise[-1].levels if quantise else np.linspace(-limit, limit, 21)
        used = rules_in_use(train["inputs"][:, 0], train["commands"][:, 0], limit)
        tested = None if test is None else rules_in_use(test["inputs"][:, 0], test["commands"][:, 0], limit)
        return rules_markdown(unit_rules(controller, 0, limit, levels), used, tested=tested)

    def metrics(self, report) -> dict[str, Any]:
        """Deterministic numbers: flat for one variant (``runs_successful``, ``fitness_best_mean``, ...),
        and ``table.<label>.{mean, std, min, max}`` of the runs' best fitness per variant."""
        per_variant = {label: self.variant_metrics(entry, self.success_fitness) for label, entry in report.items()}
        if list(per_variant) == [""]:
            return {"runs": self.runs, **per_variant[""]}
        keys = ("mean", "std", "min", "max", "runs_successful", "runs_successful_best_fitness", "train_fitness_mean")
        table = {label: {k: m[k] for k in keys if k in m} for label, m in per_variant.items()}
        return {"runs": self.runs, "table": table, "variants": per_variant}

    @staticmethod
    def variant_metrics(entry, success_fitness: float | None = None) -> dict[str, Any]:
        results, train = entry["results"], entry["train"]
        best = np.array([res.best_fitness for res in results])
        out: dict[str, Any] = {
            "generations": [len(res.history) for res in results],
            "runs_successful": int(entry["success"].sum()),
            **(
                {"runs_successful_best_fitness": int((best >= success_fitness).sum())}
                if success_fitness is not None
                else {}
            ),
            "fitness_best_mean": float(best.mean()),
            "fitness_best": best.tolist(),
            "mean": float(best.mean()),
            "std": float(best.std()),
            "min": float(best.min()),
            "max": float(best.max()),
            "train_fitness": train["fitness"].tolist(),
            "train_fitness_mean": float(train["fitness"].mean()),
            "train_crash_steps": train["crash_steps"].tolist(),
        }
        if "success_rate" in entry:
            out["success_rate"] = entry["success_rate"].tolist()
            out["success_rate_mean"] = float(entry["success_rate"].mean())
        if "reselection" in entry:
            out["reselected"] = {k: [sel[k] for sel in entry["reselection"]] for k in entry["reselection"][0]}
        for key in ("zones", "distance_to_leader", "steps_near_cylinder"):
            if key in train:
                out[f"train_{key}"] = train[key].tolist()
        if "test" in entry:
            test = entry["test"]
            out.update(
                {
                    "test_fitness": test["fitness"].tolist(),
                    "test_fitness_mean": float(test["fitness"].mean()),
                    "test_crash_steps": test["crash_steps"].tolist(),
                    "test_runs_crash_free": int((np.asarray(test["crash_steps"]) == 0).all(axis=1).sum()),
                }
            )
            if "test_success" in entry:
                out["test_runs_successful"] = int(entry["test_success"].sum())
            if "zones" in test:
                out["test_zones"] = test["zones"].tolist()
        for name, result in {"train": train, **entry["evaluations"]}.items():
            out[f"{name}_means"] = {k: float(np.mean(v)) for k, v in result.items() if k in SUMMARY_MEANS}
        return out


@hookimpl
def register_components(register):
    register("runner", "evolve", Evolve, EvolveConfig)
