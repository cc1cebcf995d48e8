"""``report.html`` of a run and of a sweep, written by ``report=true`` and checked in headless Chromium.

One small Optuna sweep of Q-learning (3 trials of 2 runs x 20 episodes) with ``report=true`` gives both:
each job's folder is a run (learning curves, a replay of the best run's greedy test episode, table.md,
figures) and the sweep folder gets the sweep's report with Optuna's plots. Chromium renders each
report, takes a screenshot, and the page is checked through the DevTools protocol: no console errors,
the curves and the replay drawn, the slider moving the robot to the pose the run recorded.
"""

import fcntl
import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from framework import trajectories
from framework.report import FILE, write_report
from tests.conftest import run_cli
from tests.report.chromium import CHROMIUM, INSTALL, PLOTS_DRAWN, Browser

TRIALS = 3
OBJECTIVE = "episode_return_last10"
SWEEP = [
    "-m",
    "experiment=obstacle_avoidance_q",
    "runner.runs=2",
    "runner.episodes=20",
    "runner.steps=50",
    "runner.test_steps=50",
    "runner.starts=2",
    "hydra/sweeper=optuna",
    f"hydra.sweeper.n_trials={TRIALS}",
    "learner.epsilon=interval(0.05,0.5)",
    f"objective={OBJECTIVE}",
    "hydra.sweeper.direction=maximize",
    "report=true",
]

needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason=f"chromium is not installed: {INSTALL}")


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    """The sweep, run once for all pytest-xdist workers (the session's folder above each worker's)."""
    base = tmp_path_factory.getbasetemp()
    root = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "report-sweep"
    root.mkdir(exist_ok=True)
    with open(root / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (root / "sweep" / FILE).is_file():
            result = run_cli(*SWEEP, f"hydra.sweep.dir={root / 'sweep'}", cwd=root)
            assert result.returncode == 0, result
            assert f"report: {root / 'sweep' / FILE}" in result.stderr, result
    return root / "sweep"


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip(f"chromium is not installed: {INSTALL}")
    with Browser() as chromium:
        yield chromium


def test_every_job_writes_its_report_and_the_sweeps_optuna_study_is_rebuilt_from_its_jobs(sweep):
    from framework.report import _optuna_study
    from framework.sweep import collect_rows

    rows = collect_rows(sweep)
    study = _optuna_study(sweep, rows, OBJECTIVE)
    assert study.direction.name == "MAXIMIZE"
    assert [t.params["learner.epsilon"] for t in study.trials] == [
        float(r["overrides"]["learner.epsilon"]) for r in rows
    ]
    assert [t.value for t in study.trials] == [r["metrics"][OBJECTIVE] for r in rows]
    assert len({t.params["learner.epsilon"] for t in study.trials}) == TRIALS  # Optuna drew three values
    for job in range(TRIALS):
        assert (sweep / str(job) / FILE).is_file()
        assert (sweep / str(job) / trajectories.FILE).is_file()
    for page in ((sweep / FILE).read_text(), (sweep / "0" / FILE).read_text()):
        assert page.count("* plotly.js v") == 1  # inlined once, for every plot of the page
    # the picture's alt text is what the figure says (framework.results.read_figure_text): its titles and legend
    alt = r'<img alt="figures/learning.png: training \(thesis Fig\. 1\.7\);[^"]*testing \(thesis Fig\. 1\.8\)[^"]*"'
    assert re.search(alt + ' src="data:image/png;base64,', (sweep / "0" / FILE).read_text())


def test_a_failed_job_is_listed_with_its_one_line_error(sweep, tmp_path):
    copy = shutil.copytree(sweep, tmp_path / "sweep")
    status = copy / "1" / "status.json"
    status.write_text(json.dumps({"status": "FAILED", "error": "ComponentError: controller 'x': NaN\nsecond line"}))
    page = write_report(copy).read_text()
    failed = page[page.index('<ul id="failed">') :]
    assert "job 1" in failed and "ComponentError: controller &#x27;x&#x27;: NaN" in failed
    assert "second line" not in failed


def test_report_of_a_folder_that_is_no_run_is_one_line(tmp_path):
    result = run_cli("report", str(tmp_path))
    assert result.returncode == 2, result
    assert result.stderr.strip() == (
        f"error: {tmp_path} is neither a sweep folder (no multirun.yaml) nor a run folder (no .hydra/config.yaml)"
    )


@needs_chromium
def test_the_run_report_draws_its_curves_and_its_slider_moves_the_robot(sweep, browser):
    run = sweep / "0"
    page = browser.open(run / FILE)
    assert page.evaluate(PLOTS_DRAWN) == 2  # the learning curves and the replay
    page.screenshot(run / "report.png")
    assert page.console_errors() == []
    assert {url for url in page.requests() if not url.startswith("data:")} == {(run / FILE).as_uri()}
    drawn = page.evaluate(
        "Array.from(document.querySelectorAll('#curves .js-line'))"
        ".filter(function (l) { return /^M[^L]+L/.test(l.getAttribute('d') || ''); }).length"
    )
    assert drawn >= 3  # best run, mean of runs, worst run (the runs one by one start hidden)
    replay = "document.querySelector('#trajectories .plotly-graph-div')"
    assert page.evaluate(f"{replay}.querySelectorAll('.imagelayer image').length") == 1  # the arena
    robot = (
        f"(function () {{ var gd = {replay}; var i = gd.data.findIndex(function (t) {{"
        " return / robot$/.test(t.name); }); var point = gd.querySelectorAll('.scatterlayer .trace')[i]"
        ".querySelector('.point'); return [gd.data[i].x[0], gd.data[i].y[0], point.getAttribute('transform')]; })()"
    )
    before = page.evaluate(robot)
    rail = page.evaluate(
        f"(function () {{ var r = {replay}.querySelector('.slider-rail-rect'); r.scrollIntoView({{block: 'center'}});"
        " var b = r.getBoundingClientRect(); return [b.right - 2, b.top + b.height / 2]; })()"
    )
    page.click(*rail)  # the slider's far end: the episode's last step
    page.evaluate(  # until the slider is there and the robot's trace holds the last frame's pose
        f"new Promise(function (done) {{ var gd = {replay}; (function check() {{"
        " var last = gd.layout.sliders[0].steps.length - 1, frames = gd._transitionData._frames;"
        " var i = gd.data.findIndex(function (t) { return / robot$/.test(t.name); });"
        " var j = gd._transitionData._frames[last].traces.indexOf(i);"
        " if (gd._fullLayout.sliders[0].active === last && gd.data[i].x[0] === frames[last].data[j].x[0]) done(true);"
        " else setTimeout(check, 50); })(); })",
        timeout=20,
    )
    after = page.evaluate(robot)
    assert after[2] != before[2], "the robot's marker did not move"
    poses = trajectories.read(run / trajectories.FILE).tracks["robot"]
    np.testing.assert_allclose(after[:2], poses[-1, 0, :2], rtol=1e-6)
    np.testing.assert_allclose(before[:2], poses[0, 0, :2], rtol=1e-6)
    assert page.console_errors() == []
    assert (run / "report.png").stat().st_size > 10_000


@needs_chromium
def test_the_sweep_report_sorts_its_jobs_and_draws_the_objective_and_optunas_plots(sweep, browser):
    page = browser.open(sweep / FILE)
    plots = page.evaluate(PLOTS_DRAWN)
    page.screenshot(sweep / "report.png")
    assert page.console_errors() == []
    assert {url for url in page.requests() if not url.startswith("data:")} == {(sweep / FILE).as_uri()}
    points = page.evaluate("document.querySelectorAll('#objective .scatterlayer .point').length")
    assert points == TRIALS  # epsilon against the objective, one point a job
    optuna_drawn = page.evaluate(
        "Array.from(document.querySelectorAll('[id^=optuna-]'))"
        ".filter(function (p) { return p.querySelectorAll('.scatterlayer .point, .js-line').length > 0; }).length"
    )
    assert optuna_drawn >= 2 and plots >= 1 + optuna_drawn
    column = OBJECTIVE
    values = (
        "(function () { var t = document.getElementById('jobs'); var c = Array.from(t.tHead.rows[0].cells)"
        f".findIndex(function (h) {{ return h.textContent === '{column}'; }});"
        " return Array.from(t.tBodies[0].rows).map(function (r) { return parseFloat(r.cells[c].dataset.value); }); })()"
    )
    header = page.evaluate(
        "(function () { var h = Array.from(document.querySelectorAll('#jobs th'))"
        f".find(function (h) {{ return h.textContent === '{column}'; }}); h.scrollIntoView({{block: 'center'}});"
        " var b = h.getBoundingClientRect(); return [b.left + b.width / 2, b.top + b.height / 2]; })()"
    )
    page.click(*header)
    assert page.evaluate(values) == sorted(page.evaluate(values))
    page.click(*header)
    assert page.evaluate(values) == sorted(page.evaluate(values), reverse=True)
    assert (sweep / "report.png").stat().st_size > 10_000


def test_the_optuna_search_space_is_the_sweepers_own_parsing():
    from optuna.distributions import CategoricalDistribution, IntUniformDistribution, UniformDistribution

    from framework.hydra_private import optuna_search_space

    space = optuna_search_space(["a=interval(0.1,0.5)", "b=choice(x,y)", "c=range(1,5)", "name=fixed"])
    assert space == {
        "a": UniformDistribution(0.1, 0.5),
        "b": CategoricalDistribution(["x", "y"]),
        "c": IntUniformDistribution(1, 5),  # the Optuna sweeper's range includes its stop, unlike the basic one's
    }
