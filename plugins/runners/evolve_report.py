"""The ``evolve`` runner's reports: ``table.md`` (the thesis' numbers beside ours, a sentence on
agreement) and the figures (fitness curves, the comparison of variants, trajectories).

``reference`` (the runner's field, from the experiment file) holds the thesis' numbers:
``source`` (where they are printed), ``fitness`` (``{mean, std, min, max}`` of the runs' best fitness,
per variant label when the experiment has variants), ``runs_successful`` (a number or words such as
"about 9", or per label), ``success_definition`` (in words, what the thesis counts as a successful
run: the runner's ``success_fitness`` is its threshold on the best-ever fitness), ``scale`` (what the
thesis' plot multiplies our fitness by, e.g. 100 for Fig. 1.6), ``note`` and ``test_note`` (what the
thesis says of the test world, printed under its table).
"""

from __future__ import annotations

from typing import Any

import numpy as np

STATS = ("mean", "std", "min", "max")


def _per_label(value: Any, label: str) -> Any:
    """A reference entry for ``label``: the value itself for an experiment without variants."""
    if label == "" or not isinstance(value, dict):
        return value
    return value.get(label)


def agreement(metrics_by_label: dict[str, dict[str, Any]], reference: dict[str, Any], runs: int) -> str:
    """How ours agrees with the thesis: for how many variants the mean over runs of each run's best-ever
    training fitness (what the thesis' tables give) lies within one of the thesis' standard deviations
    of its mean, and the same for the re-evaluated fitness of those controllers; or, where the thesis
    gives only its count of successful runs, ours beside it; and the rankings by mean."""
    fitness = reference.get("fitness") or {}
    pairs = [(label, m, _per_label(fitness, label)) for label, m in metrics_by_label.items()]
    pairs = [(label, m, ref) for label, m, ref in pairs if isinstance(ref, dict) and "mean" in ref]
    first = next(iter(metrics_by_label))
    success = _per_label(reference.get("runs_successful"), first)
    sentences = []
    if pairs:

        def within(key):
            return [label or "ours" for label, m, ref in pairs if abs(m[key] - ref["mean"]) <= ref.get("std", 0.0)]

        best, again = within("mean"), within("train_fitness_mean")
        n = f"{len(pairs)} {'variants' if len(pairs) > 1 else 'compared'}"
        text = (
            "Compared: the mean over runs of each run's best-ever training fitness (its fittest single "
            "evaluation, the statistic of the thesis' table), against the thesis' mean plus or minus the "
            f"thesis' standard deviation: within it for {len(best)} of {n}"
            f"{' (' + ', '.join(best) + ')' if best and len(pairs) > 1 else ''}; the same controllers "
            f"re-evaluated on fresh noise: within it for {len(again)} of {n}"
            f"{' (' + ', '.join(again) + ')' if again and len(pairs) > 1 else ''}"
        )
        if len(pairs) > 1:
            theirs = " > ".join(label for label, _, ref in sorted(pairs, key=lambda p: -p[2]["mean"]))
            text += f"; the thesis ranks them {theirs}"
        sentences.append(text + ".")
    elif isinstance(success, (int, float)):
        m = metrics_by_label[first]
        by_thesis = "runs_successful_best_fitness" in m  # the thesis' own definition: compare under it
        ours = m["runs_successful_best_fitness" if by_thesis else "runs_successful"]
        verdict = "matching" if ours / runs >= success / 10 else "below"
        counted = f"{ours} of our {runs} {first + ' ' if first else ''}runs succeeded"
        sentences.append(
            f"The thesis gives no fitness per run; by its definition of success {counted}, {verdict} the "
            f"thesis' {success:g} of 10 (re-evaluated on fresh noise by the task's stricter test: "
            f"{m['runs_successful']} of {runs})."
            if by_thesis
            else f"The thesis gives no fitness per run; {counted} by the task's test, {verdict} the thesis' "
            f"{success:g} of 10."
        )
    else:
        sentences.append("The thesis gives no fitness to compare with.")
    if len(metrics_by_label) > 1:
        ours = " > ".join(sorted(metrics_by_label, key=lambda k: -metrics_by_label[k]["mean"]))
        sentences.append(f"Ranked by mean best fitness, ours: {ours}.")
    return " ".join(sentences)


def _sentence(label: str, text: str) -> str:
    """``text`` about variant ``label``: after the label, or capitalised where there is none."""
    return f"{label}: {text}" if label else text[0].upper() + text[1:]


def _listed(values) -> str:
    return ", ".join(f"{v:.4g}" for v in values)


def write_table(
    ctx,
    metrics: dict[str, Any],
    report: dict[str, dict[str, Any]],
    reference: dict[str, Any],
    task,
    success_sets: int = 1,
    success_fitness: float | None = None,
) -> None:
    by_label = {"": metrics} if list(report) == [""] else metrics["variants"]
    source = reference.get("source", "the thesis")
    runs = metrics["runs"]
    lines = [
        f"# {ctx.cfg.get('name', 'evolve')}: {type(task).__name__} ({task.trials} trials x {task.steps} steps"
        f"{f', {task.n_robots} robots' if task.n_robots > 1 else ''})",
        "",
        f"Best fitness per run ({runs} runs), thesis ({source}) beside ours (each run's best-ever training "
        "fitness, and those controllers re-evaluated once on fresh noise):",
        "",
        "| variant | generations | thesis mean | std | min | max | ours mean | std | min | max | re-evaluated mean |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    fitness_ref, success_ref = reference.get("fitness") or {}, reference.get("runs_successful")
    name = {label: label or ctx.cfg.controller.get("plugin") for label in by_label}
    for label, m in by_label.items():
        ref = _per_label(fitness_ref, label) or {}
        thesis = [f"{ref[k]:g}" if k in ref else "-" for k in STATS]
        ours = [f"{m[k]:.3f}" for k in STATS]
        lines.append(
            f"| {name[label]} | {max(m['generations'])} | {' | '.join(thesis)} | {' | '.join(ours)} | "
            f"{m['train_fitness_mean']:.3f} |"
        )
    lines += ["", f"Agreement: {agreement(by_label, reference, runs)}"]
    by_fitness = f"best-ever fitness >= {success_fitness:g}" if success_fitness is not None else None
    lines += [
        "",
        "Runs successful: the thesis' count, ours by the thesis' definition"
        + (
            f" ({by_fitness}: {reference['success_definition']})"
            if by_fitness and "success_definition" in reference
            else f" ({by_fitness})"
            if by_fitness
            else " (not defined here: see the next column)"
        )
        + ", and ours re-evaluated on fresh noise by the task's own test (stricter):",
        "",
        "| variant | thesis | ours, thesis' definition | ours, re-evaluated |",
        "|---|---|---|---|",
    ]
    for label, m in by_label.items():
        ref_success = _per_label(success_ref, label)
        thesis = f"{ref_success} / 10" if ref_success is not None else "-"
        ours = f"{m['runs_successful_best_fitness']} / {runs}" if "runs_successful_best_fitness" in m else "-"
        lines.append(f"| {name[label]} | {thesis} | {ours} | {m['runs_successful']} / {runs} |")
    operators = {label: entry.get("operators") for label, entry in report.items() if entry.get("operators")}
    if operators:
        lines += ["", "Learning per network (`plugins/learners/ga.py`):", ""]
        lines += [f"- {name[label]}: {text}" for label, text in operators.items()]
    if reference.get("scale"):
        lines += ["", f"The thesis plots {reference['scale']:g} x this fitness."]
    if reference.get("note"):
        lines += ["", str(reference["note"]).strip()]
    rule = " ".join((type(task).success.__doc__ or "").split())
    lines += [
        "",
        "Success: the task's own test on each run's best controller, re-evaluated on fresh noise"
        + (f" ({rule})" if rule else "."),
    ]
    for label, m in by_label.items():
        if "reselected" in m:
            sel = m["reselected"]
            by = (
                f"the highest success rate ({_listed(sel['chosen_success'])} against the best-ever's "
                f"{_listed(sel['best_ever_success'])}), then mean fitness, "
                if "chosen_success" in sel
                else "the highest mean fitness "
            )
            text = (
                f"each run's best controller is reselected after its last generation: of the best-ever and the "
                f"final population's fittest ({', '.join(map(str, sel['candidates']))} candidates), {by}over "
                f"fresh trial sets; mean fitness {_listed(sel['chosen_mean'])} against the best-ever's "
                f'{_listed(sel["best_ever_mean"])} (run by run). "best fitness" below is the training '
                'best-ever; "re-evaluated" scores the reselected controller.'
            )
            lines += ["", _sentence(label, text)]
        if "success_rate" in m:
            rates = ", ".join(f"{100 * x:.0f} %" for x in m["success_rate"])
            lines += [
                "",
                _sentence(
                    label,
                    f"over {success_sets} fresh trial sets the best controllers succeeded in "
                    f"{100 * m['success_rate_mean']:.0f} % of them (run by run: {rates}).",
                ),
            ]
    evaluations = [k[: -len("_means")] for k in next(iter(by_label.values())) if k.endswith("_means")]
    if len(evaluations) > 1:
        keys = sorted({k for m in by_label.values() for e in evaluations for k in m[f"{e}_means"]})
        lines += [
            "",
            "Re-evaluated best controllers, means over runs and trials:",
            "",
            f"| variant | quantity | {' | '.join(evaluations)} |",
            f"|---|---|{'---|' * len(evaluations)}",
        ]
        for label, m in by_label.items():
            for k in keys:
                cells = [f"{m[f'{e}_means'].get(k, float('nan')):.4g}" for e in evaluations]
                lines.append(f"| {label or '-'} | {k} | {' | '.join(cells)} |")
    if any("test_fitness_mean" in m for m in by_label.values()):
        lines += [
            "",
            "| variant | test world: fitness of the bests, mean | test world: runs without a crash step "
            "| test world: runs successful by the task's test |",
            "|---|---|---|---|",
        ]
        lines += [
            f"| {label or '-'} | {m['test_fitness_mean']:.3f} | {m['test_runs_crash_free']} / {runs} | "
            + (f"{m['test_runs_successful']} / {runs}" if "test_runs_successful" in m else "not applicable (no zone)")
            + " |"
            for label, m in by_label.items()
        ]
        if reference.get("test_note"):
            lines += ["", str(reference["test_note"]).strip()]
    lines += ["", "| variant | run | best fitness | re-evaluated | crash steps per trial |", "|---|---|---|---|---|"]
    for label, m in by_label.items():
        for r in range(runs):
            lines.append(
                f"| {label or '-'} | {r} | {m['fitness_best'][r]:.3f} | {m['train_fitness'][r]:.3f} | "
                f"{m['train_crash_steps'][r]} |"
            )
    for label, entry in report.items():
        if entry.get("rules"):
            lines += ["", f"{'### ' + label if label else ''}", entry["rules"]]
    folder = "<variant>/" if by_label.keys() != {""} else ""
    lines += [
        "",
        f"Each run's best parameters: `{folder}run<r>/best_params.npy` (float64 [n_params]); "
        "`embodied resume <this folder>` continues an interrupted run from its checkpoints.",
        "",
    ]
    ctx.write_text("table.md", "\n".join(lines))


def figures(
    ctx,
    report: dict[str, dict[str, Any]],
    task,
    test_task,
    robot,
    reference: dict[str, Any] | None = None,
    success_fitness: float | None = None,
) -> None:
    """``figures/fitness[_<variant>].png``: left, the mean, minimal and maximal fitness over the runs of
    each generation's best (thesis Fig. 1.6), with the thesis' success line where there is one; right,
    run 0's population, its maximal, mean and minimal fitness (Fig. 1.10, 1.11, 1.13: "a typical EA
    run"). ``figures/comparison.png`` with variants; the best variant's trajectories."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    reference = reference or {}
    for label, entry in report.items():
        results = entry["results"]
        name = label or ctx.cfg.controller.get("plugin")
        length = min(len(res.history) for res in results)
        best = np.array([[h["best"] for h in res.history[:length]] for res in results])  # [runs, generations]
        fig, (over, run0) = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
        for key, values, colour in (
            ("maximal", best.max(axis=0), "tab:green"),
            ("mean", best.mean(axis=0), "tab:blue"),
            ("minimal", best.min(axis=0), "tab:red"),
        ):
            over.plot(values, color=colour, lw=1.5, label=key)
        over.set_title(f"{name}: the best of each generation over {len(results)} runs")
        first = results[0].history
        for key, colour in (("best", "tab:green"), ("mean", "tab:blue"), ("min", "tab:red")):
            run0.plot(
                [h[key] for h in first], color=colour, lw=1.5, label={"best": "maximal", "min": "minimal"}.get(key, key)
            )
        run0.set_title(f"{name}: run 0's population")
        for ax in (over, run0):
            if success_fitness is not None:
                ax.axhline(success_fitness, color="k", ls="--", lw=1, label=f"thesis' success ({success_fitness:g})")
            ax.set_xlabel("generation")
            ax.legend(loc="lower right", fontsize=8)
        over.set_ylabel("fitness")
        ctx.save_figure(fig, f"figures/fitness{'_' + label.replace('+', '_') if label else ''}.png")
        plt.close(fig)
    if len(report) > 1:
        fig, ax = plt.subplots(figsize=(1.2 * len(report) + 3, 4))
        labels = list(report)
        ax.boxplot([[res.best_fitness for res in report[k]["results"]] for k in labels], tick_labels=labels)
        thesis = [_per_label(reference.get("fitness") or {}, k) or {} for k in labels]
        shown = [i for i, ref in enumerate(thesis) if "mean" in ref]
        if shown:
            ax.errorbar(
                [i + 1.25 for i in shown],
                [thesis[i]["mean"] for i in shown],
                yerr=[thesis[i].get("std", 0.0) for i in shown],
                fmt="o",
                color="tab:red",
                label="thesis: mean ± std",
            )
            ax.legend(fontsize=8)
        ax.set_ylabel("best fitness per run")
        ax.set_title(f"networks compared: ours (boxes) and the thesis ({reference.get('source', 'the thesis')})")
        ctx.save_figure(fig, "figures/comparison.png")
        plt.close(fig)
    best = max(report, key=lambda k: np.mean([res.best_fitness for res in report[k]["results"]]))
    entry = report[best]
    bulbs = robot.mounted_lights
    pictures = {"best_run": (task, entry["train"], bulbs)}
    if entry.get("test") is not None:
        pictures["test_run"] = (test_task, entry["test"], bulbs)
    for name, result in entry["evaluations"].items():
        pictures[f"{name}_run"] = (task, result, task.evaluations[name].get("mounted_lights", bulbs))
    trajectory_pictures(ctx, pictures, robot, f"{best or 'run 0'}: run 0's best, trial 0")


def trajectory_pictures(ctx, pictures: dict[str, tuple], robot, title: str) -> None:
    """``figures/<name>.png`` and ``trajectories_<name>.npz`` (the report's replay) for each
    ``name -> (task, diagnostics result, bulbs)``: its traced episode."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from plugins.worlds.render import trajectory_figure
    from plugins.worlds.replay import save_trajectories

    for name, (task, result, bulbs) in pictures.items():
        world = task.world(len(result["fitness"]) * task.trials)
        arena = world.arena
        fig = trajectory_figure(
            arena,
            result["trajectory"],
            robot.body.radius,
            result["zone_centres"],
            result["crashed"],
            f"{arena.name}: {title}",
            bulbs=bulbs,
        )
        ctx.save_figure(fig, f"figures/{name}.png")
        plt.close(fig)
        save_trajectories(
            ctx,
            arena,
            {"robot" if world.n_robots == 1 else "robots": result["trajectory"]},
            dt=world.dt,
            radius=robot.body.radius,
            title=f"{name}: {title}",
            zone_centres=result["zone_centres"],
            name=f"trajectories_{name}.npz",
        )
