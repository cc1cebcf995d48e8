"""Every experiment's headline numbers are metrics: each of conf/experiment/*.yaml runs at its reduced
budget (the README's chapter tables give those of the chapter experiments, ``OTHER_BUDGETS`` the rest),
and every number its ``table.md`` reports as ours is in its ``metrics.json``, whose top-level keys are
those its runner declares (``Runner.metric_names``). An ``objective=`` that is no metric of the runner
is refused with the config, and a run ends by naming its table's sentence on agreement. Its figures say
in words what they show: every PNG holds the text ``save_figure`` keeps of it, and the figures a reader of
the thesis compares (``FIGURE_WORDS``) carry their titles, legends and colourbars."""

from __future__ import annotations

import fnmatch
import math
import re

import pytest

from framework.config import registry_for
from framework.results import read_figure_text
from tests.conftest import ROOT, read_json, run_cli
from tests.core.test_readme import budgets

EXPERIMENTS = sorted(p.stem for p in (ROOT / "conf" / "experiment").glob("*.yaml"))
# (experiment, figure): what it must say (``read_figure_text``): a title, legend entries, a colourbar's label
FIGURE_WORDS = {
    ("obstacle_avoidance_rbf", "figures/fitness.png"): ["maximal", "mean", "minimal", "thesis' success (6)"],
    ("obstacle_avoidance_q", "figures/learning.png"): ["thesis Fig. 1.7", "thesis Fig. 1.8", "random policy"],
    ("exploration_nn_comparison", "figures/comparison.png"): ["networks compared: ours (boxes) and the thesis"],
    ("waste_collection", "figures/waste_collection.png"): [
        "path driven (true)",
        "start",
        "estimate",
        "wastes",
        "collectors",
        "visiting order",
    ],
    ("localization_table21", "figures/trajectory.png"): ["true path", "red landmark", "green landmark"],
    ("localization_table21", "figures/particles.png"): ["particles", "true pose"],
    ("pioneer_building", "figures/navigation.png"): ["estimate", "goals"],
}
# (experiment, figure): (a metric, what the figure says when the metric is true): a plan's field once localized
FIGURE_WORDS_WHEN = {
    ("pioneer_building", "figures/navigation.png"): ("localized", ["colourbar: cost-to-go to the last goal"]),
}
NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def numbers(value) -> list[float]:
    if isinstance(value, dict):
        return [n for item in value.values() for n in numbers(item)]
    if isinstance(value, list):
        return [n for item in value for n in numbers(item)]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [float(value)]
    return []


def reported(table_md: str) -> list[str]:
    """The numbers a table.md's tables give as ours: every cell from its first column headed 'ours' on."""
    cells = []
    for block in re.findall(r"(?m)(?:^\|.*\|\n?)+", table_md):
        rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in block.strip().splitlines()]
        ours = next((i for i, head in enumerate(rows[0]) if "ours" in head.lower()), None)
        if ours is not None:
            cells += [cell for row in rows[2:] for cell in row[ours:]]
    return [n for cell in cells for n in NUMBER.findall(cell.replace("%", " %"))] + [
        f"{float(n) / 100}" for cell in cells for n in re.findall(r"(-?\d+(?:\.\d+)?) ?%", cell)
    ]


def in_metrics(text: str, values: list[float]) -> bool:
    """``text`` as printed (its decimals say how it was rounded) matches one of ``values``."""
    decimals = len(text.split(".")[1].split("e")[0]) if "." in text else 0
    tolerance = 0.5 * 10**-decimals * (1 + 1e-9) if "e" not in text else abs(float(text)) * 1e-3
    return any(math.isclose(float(text), v, abs_tol=tolerance) for v in values)


def test_every_experiment_has_a_reduced_budget():
    assert sorted(budgets()) == EXPERIMENTS


def test_an_objective_that_is_no_metric_is_refused_with_the_config_before_any_run(tmp_path):
    result = run_cli("-m", "experiment=demo", "hydra/sweeper=optuna", "objective=distanse_m", cwd=tmp_path)
    assert result.returncode == 2, result
    assert result.stderr.strip().splitlines() == [
        "error: objective=distanse_m: runner 'simulate' has no such metric (its metrics: engine, arena, steps, "
        "episodes, robots, policies, controller_inputs, distance_m, distance_m_per_episode, crash_steps, "
        "episodes_with_crash, zones, zone_visits_mean, final_pose). Did you mean 'distance_m'?"
    ], result
    assert not (tmp_path / "outputs").exists()


def test_reported_numbers_come_from_the_ours_columns():
    table = "\n".join(
        [
            "| | thesis | ours |",
            "|---|---|---|",
            "| a | 4.9 | 4.74 |",
            "| b | 10 / 10 | 75 % |",
            "",
            "| run | best |",
            "|---|---|",
            "| 0 | 6.1 |",
        ]
    )
    assert reported(table) == ["4.74", "75", "0.75"]
    assert in_metrics("4.74", [4.7449]) and not in_metrics("4.74", [4.7349]) and in_metrics("75", [75.4])


@pytest.mark.campaign
@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_the_numbers_of_its_table_are_metrics(experiment, tmp_path):
    result = run_cli(f"experiment={experiment}", *budgets()[experiment], f"hydra.run.dir={tmp_path}", timeout=600)
    assert result.returncode == 0, result
    metrics = read_json(tmp_path / "metrics.json")
    names = _runner_metric_names(tmp_path)
    if names is not None:
        unknown = [k for k in metrics if not any(fnmatch.fnmatchcase(k, n) for n in names)]
        assert not unknown, f"{experiment}: metrics its runner does not declare: {unknown}"
    table = tmp_path / "table.md"
    if table.is_file():
        values = numbers(metrics)
        missing = [n for n in reported(table.read_text()) if not in_metrics(n, values)]
        assert not missing, f"{experiment}: table.md reports {missing}, which metrics.json does not hold"
        if "Agreement:" in table.read_text():
            assert f"table: {table}" in result.stderr and "  Agreement:" in result.stderr, result
    for picture in sorted(tmp_path.glob("figures/**/*.png")):
        assert read_figure_text(picture) is not None, f"{picture}: not written by save_figure"
    when = {key: said for key, (metric, said) in FIGURE_WORDS_WHEN.items() if key[0] == experiment and metrics[metric]}
    for (name, figure), expected in [*FIGURE_WORDS.items(), *when.items()]:
        if name == experiment:
            said = words(read_figure_text(tmp_path / figure))
            assert not [w for w in expected if not any(w in s for s in said)], f"{figure} says {said}"
            assert not [s for s in said if "_" in s], f"{figure}: a raw key in {said}"


def words(text: dict) -> list[str]:
    """A figure's titles, axis labels and legend entries; a colourbar's label as 'colourbar: <label>'."""
    said = [text["title"], *text["legend"]]
    for ax in text["axes"]:
        said += [ax["title"], ax["xlabel"], *ax["legend"]]
        said.append(f"colourbar: {ax['ylabel']}" if ax["colorbar"] else ax["ylabel"])
    return [s for s in said if s]


def _runner_metric_names(run_dir):
    from omegaconf import OmegaConf

    plugin = str(OmegaConf.load(run_dir / ".hydra" / "config.yaml").runner.plugin)
    return registry_for(None).get("runner", plugin).cls.metric_names
