"""The ``evolve`` runner's reports: ``table.md`` (the thesis' numbers beside ours, a sentence on
agreement) and the figures (fitness curves, the comparison of variants, trajectories).

``reference`` (the runner's field, from the experiment file) holds the thesis' numbers:
``source`` (where they are printed), ``fitness`` (``{mean, std, min, max}`` of the runs' best fitness,
per variant label when the experiment has variants), ``runs_successful`` (a number, or per label),
``scale`` (what the thesis' plot multiplies our fitness by, e.g. 100 for Fig. 1.6) and ``note``.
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
    """How ours agrees with the thesis: how many variants' mean best fitness lies within the thesis'
    spread of its mean (one thesis or one of our standard deviations, whichever is larger), or, where
    the thesis gives only its count of successful runs, ours beside it; and the rankings by mean."""
    fitness = reference.get("fitness") or {}
    pairs = [(label, m, _per_label(fitness, label)) for label, m in metrics_by_label.items()]
    pairs = [(label, m, ref) for label, m, ref in pairs if isinstance(ref, dict) and "mean" in ref]
    first = next(iter(metrics_by_label))
    success = _per_label(reference.get("runs_successful"), first)
    sentences = []
    if pairs:
        close = [
            label for label, m, ref in pairs if abs(m["mean"] - ref["mean"]) <= max(ref.get("std", 0.0), m["std"], 1e-9)
        ]
        text = (
            f"Our mean best fitness is within one standard deviation of the thesis' for {len(close)} of "
            f"{len(pairs)} {'variants' if len(pairs) > 1 else 'compared'}"
        )
        if len(pairs) > 1:
            theirs = " > ".join(label for label, _, ref in sorted(pairs, key=lambda p: -p[2]["mean"]))
            text += f"; the thesis ranks them {theirs}"
        sentences.append(text + ".")
    elif isinstance(success, (int, float)):
        ours = metrics_by_label[first]["runs_successful"]
        verdict = "matching" if ours / runs >= success / 10 else "below"
        sentences.append(
            f"The thesis gives no fitness per run; {ours} of our {runs} {first + ' ' if first else ''}runs "
            f"succeeded, {verdict} the thesis' {success:g} of 10."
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
) -> None:
    by_label = {"": metrics} if list(report) == [""] else metrics["variants"]
    source = reference.get("source", "the thesis")
    runs = metrics["runs"]
    lines = [
        f"# {ctx.cfg.get('name', 'evolve')}: {type(task).__name__} ({task.trials} trials x {task.steps} steps"
        f"{f', {task.n_robots} robots' if task.n_robots > 1 else ''})",
        "",
        f"Best fitness per run ({runs} runs), thesis ({source}) beside ours:",
        "",
        "| variant | generations | thesis mean | std | min | max | ours mean | std | min | max | "
        "runs successful (thesis) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    fitness_ref, success_ref = reference.get("fitness") or {}, reference.get("runs_successful")
    for label, m in by_label.items():
        ref = _per_label(fitness_ref, label) or {}
        thesis = [f"{ref[k]:g}" if k in ref else "-" for k in STATS]
        ours = [f"{m[k]:.3f}" for k in STATS]
        ref_success = _per_label(success_ref, label)
        success = f"{m['runs_successful']} / {runs}" + (f" ({ref_success} / 10)" if ref_success is not None else "")
        lines.append(
            f"| {label or ctx.cfg.controller.get('plugin')} | {max(m['generations'])} | {' | '.join(thesis)} | "
            f"{' | '.join(ours)} | {success} |"
        )
    lines += ["", f"Agreement: {agreement(by_label, reference, runs)}"]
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
            "| variant | test world: fitness of the bests, mean | test world: runs successful |",
            "|---|---|---|",
        ]
        lines += [
            f"| {label or '-'} | {m['test_fitness_mean']:.3f} | {m['test_runs_successful']} / {runs} |"
            for label, m in by_label.items()
        ]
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


def figures(ctx, report: dict[str, dict[str, Any]], task, test_task, robot) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for label, entry in report.items():
        results = entry["results"]
        fig, ax = plt.subplots(figsize=(7, 4))
        for r, res in enumerate(results[1:], start=1):
            ax.plot(
                [h["best"] for h in res.history],
                color="tab:blue",
                alpha=0.25,
                lw=0.8,
                label="best, other runs" if r == 1 else None,
            )
        first = results[0].history
        for key, colour in (("best", "tab:blue"), ("mean", "tab:orange"), ("min", "tab:gray")):
            ax.plot([h[key] for h in first], color=colour, lw=2, label=f"{'max' if key == 'best' else key}, run 0")
        ax.set_xlabel("generation")
        ax.set_ylabel("fitness")
        ax.set_title(f"{label or ctx.cfg.controller.get('plugin')}: {len(results)} runs")
        ax.legend(loc="lower right", fontsize=8)
        ctx.save_figure(fig, f"figures/fitness{'_' + label.replace('+', '_') if label else ''}.png")
        plt.close(fig)
    if len(report) > 1:
        fig, ax = plt.subplots(figsize=(1.2 * len(report) + 3, 4))
        labels = list(report)
        ax.boxplot([[res.best_fitness for res in report[k]["results"]] for k in labels], tick_labels=labels)
        ax.set_ylabel("best fitness per run")
        ax.set_title("variants compared (thesis Table 1.4 / Fig. 1.15 left)")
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
