"""A run or sweep ends by naming what its folder holds (framework.results.produced): the table with its
sentence on agreement, the other reports, the figures; and the launching process's library chatter
(alembic's "setup plugin" lines under Optuna) goes to the sweep's multirun.log, not the console."""

from __future__ import annotations

import logging
import logging.config

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from framework.logs import SweepLog
from framework.results import agreement_sentence, produced
from tests.conftest import ROOT, run_cli

TABLE = """# Table

| | thesis | ours |
|---|---|---|
| length | 4.9 | 4.74 |

Mean error: a definition that mentions the thesis.

Agreement: the thesis' ordering
holds here.

| more | ours |
|---|---|
"""


def test_the_end_of_a_run_names_its_table_and_its_sentence_on_agreement_reports_and_figures(tmp_path):
    (tmp_path / "table.md").write_text(TABLE)
    (tmp_path / "comparison.md").write_text("# a sweep's comparison\n")
    (tmp_path / "summary.md").write_text("# the summary, named by the sweep's own line\n")
    (tmp_path / "figures" / "variant").mkdir(parents=True)
    for name in ("figures/b.png", "figures/variant/a.gif", "large.png", "metrics.json", "figures/data.npz"):
        (tmp_path / name).write_bytes(b"x")
    (tmp_path / "0" / "figures").mkdir(parents=True)  # a sweep's job: not listed
    (tmp_path / "0" / "figures" / "job.png").write_bytes(b"x")
    assert produced(tmp_path) == [
        f"table: {tmp_path / 'table.md'}",
        "  Agreement: the thesis' ordering holds here.",
        f"report: {tmp_path / 'comparison.md'}",
        f"figure: {tmp_path / 'figures' / 'b.png'}",
        f"figure: {tmp_path / 'figures' / 'variant' / 'a.gif'}",
        f"figure: {tmp_path / 'large.png'}",
    ]
    assert agreement_sentence("| a |\n|---|\n\nNo verdict here.\n") is None
    assert produced(tmp_path / "0" / "figures") == [f"figure: {tmp_path / '0' / 'figures' / 'job.png'}"]


def test_alembics_setup_lines_go_to_the_sweeps_log_not_the_console(tmp_path, capsys):
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="config", return_hydra_config=True)
    before = logging.getLogger().handlers[:]
    logging.config.dictConfig(OmegaConf.to_container(cfg.hydra.hydra_logging, resolve=True))
    try:
        logging.getLogger("alembic.runtime.plugins").info("setup plugin alembic.autogenerate.schemas")
        logging.getLogger("hydra").info("Launching 2 jobs locally")
        SweepLog.attach(tmp_path)
        logging.getLogger("alembic.runtime.plugins").info("setup plugin alembic.ext.checkconstraint_byname")
    finally:
        SweepLog.detach()
        logging.config.dictConfig({"version": 1, "disable_existing_loggers": False})
        logging.getLogger().handlers[:] = before
    console = capsys.readouterr()
    assert "setup plugin" not in console.out + console.err and "Launching 2 jobs locally" in console.out
    log = (tmp_path / "multirun.log").read_text().splitlines()
    assert [line.split("][HYDRA] ")[1] for line in log] == [
        "setup plugin alembic.autogenerate.schemas",
        "setup plugin alembic.ext.checkconstraint_byname",
    ]


@pytest.mark.campaign
def test_an_optuna_sweep_prints_hydras_lines_and_logs_alembics(tmp_path):
    result = run_cli(
        "-m",
        "experiment=demo",
        "runner.steps=50",
        "hydra/sweeper=optuna",
        "hydra.sweeper.n_trials=2",
        "controller.input_scale=interval(100,2000)",
        "objective=distance_m",
        cwd=tmp_path,
    )
    assert result.returncode == 0, result
    assert "setup plugin" not in result.stdout + result.stderr, result
    assert "Best value:" in result.stdout and "sweep summary:" in result.stderr, result
    (sweep,) = (tmp_path / "outputs" / "sweeps").iterdir()
    assert "setup plugin alembic" in (sweep / "multirun.log").read_text()
