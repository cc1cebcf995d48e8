"""Sweeps: the summary written at the end of every multirun, and ``embodied resume``.

A sweep folder (``outputs/sweeps/<time>_<name>``) holds Hydra's ``multirun.yaml`` and one folder per
job (``0``, ``1``, ...). The job list is recomputed from ``multirun.yaml`` with Hydra's own basic-sweeper
splitting, so jobs that never started show up as MISSING and ``resume`` can run them.
"""

from __future__ import annotations

import csv
import io
import subprocess
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from framework import results
from framework.progress import progress

COMPLETED, FAILED, MISSING = "COMPLETED", "FAILED", "MISSING"


def expected_jobs(sweep_dir: Path) -> list[list[str]] | None:
    """Each job's overrides, in job-number order, or None when the sweep cannot be recomputed."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    config_path = sweep_dir / "multirun.yaml"
    if not config_path.exists():
        return None
    # Unresolved: an override such as `x=${seed}` must be passed on as written.
    hydra_cfg = OmegaConf.to_container(OmegaConf.load(config_path).hydra, resolve=False)
    arguments = list(hydra_cfg["overrides"]["task"])
    params = hydra_cfg["sweeper"].get("params") or {}
    given = {a.split("=", 1)[0].lstrip("+~") for a in arguments}
    arguments += [f"{key}={value}" for key, value in params.items() if key not in given]
    parsed = OverridesParser.create().parse_overrides(arguments)
    batches = BasicSweeper.split_arguments(parsed, max_batch_size=None)
    return [list(job) for batch in batches for job in batch]


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for key, item in value.items():
            _flatten(f"{prefix}.{key}" if prefix else str(key), item, out)
    elif isinstance(value, (int, float, str, bool)) or value is None:
        out[prefix] = value


def _overrides_dict(overrides: Iterable[str]) -> dict[str, str]:
    return dict(item.split("=", 1) for item in overrides if "=" in item)


def collect_rows(sweep_dir: Path) -> list[dict[str, Any]]:
    """One row per job: job number, overrides, status, error, flattened scalar metrics, folder."""
    jobs = expected_jobs(sweep_dir)
    numbers = sorted(int(p.name) for p in sweep_dir.iterdir() if p.is_dir() and p.name.isdigit())
    count = max(len(jobs or ()), (numbers[-1] + 1) if numbers else 0)
    rows = []
    for job in range(count):
        job_dir = sweep_dir / str(job)
        recorded = job_dir / ".hydra" / "overrides.yaml"
        if recorded.exists():
            overrides = list(OmegaConf.load(recorded))
        else:
            overrides = jobs[job] if jobs and job < len(jobs) else []
        status = results.read_json(job_dir / "status.json", {"status": MISSING})
        metrics: dict[str, Any] = {}
        _flatten("", results.read_json(job_dir / "metrics.json", {}), metrics)
        state = status.get("status", MISSING)
        rows.append({
            "job": job,
            "overrides": _overrides_dict(overrides),
            "override_list": overrides,
            # A job whose process died mid-run never got to say so: it is FAILED, not RUNNING.
            "status": FAILED if state == "RUNNING" else state,
            "error": status.get("error", "interrupted" if state == "RUNNING" else ""),
            "metrics": metrics,
            "dir": job_dir,
        })
    return rows


def _table(rows: list[dict[str, Any]], varying_only: bool = False) -> tuple[list[str], list[list[Any]]]:
    override_keys = sorted({k for r in rows for k in r["overrides"]})
    if varying_only:
        override_keys = [k for k in override_keys if len({r["overrides"].get(k) for r in rows}) > 1]
    metric_keys = sorted({k for r in rows for k in r["metrics"]})
    metric_names = [f"metrics.{k}" if k in override_keys else k for k in metric_keys]
    header = ["job", "status", *override_keys, *metric_names, "error"]
    body = [
        [r["job"], r["status"], *(r["overrides"].get(k, "") for k in override_keys),
         *(r["metrics"].get(k, "") for k in metric_keys), r["error"]]
        for r in rows
    ]
    return header, body


def _common_overrides(rows: list[dict[str, Any]]) -> list[str]:
    keys = sorted({k for r in rows for k in r["overrides"]})
    values = {k: {r["overrides"].get(k) for r in rows} for k in keys}
    return [f"{k}={next(iter(v))}" for k, v in values.items() if len(v) == 1 and None not in v]


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value).replace("|", "\\|").replace("\n", " ")


@dataclass
class SweepReport(results.ResultFolder):
    """What a runner's optional classmethod ``report_sweep(sweep)`` receives.

    ``rows`` are those of ``summary.csv`` (job, overrides, status, error, metrics, dir); ``config`` is
    the sweep's ``multirun.yaml``; the writers put files into the sweep folder, atomically.
    """

    dir: Path
    rows: list[dict[str, Any]]
    config: DictConfig


def _runner_report(sweep_dir: Path, rows: list[dict[str, Any]]) -> None:
    """Let the sweep's runner aggregate across jobs, if its class defines ``report_sweep``."""
    from framework.config import registry_for

    config_path = sweep_dir / "multirun.yaml"
    if not config_path.exists():
        return
    cfg = OmegaConf.load(config_path)
    runner_node = cfg.get("runner")
    if runner_node is None:
        return
    runner_cls = registry_for(cfg).get("runner", str(runner_node.plugin)).cls
    report = getattr(runner_cls, "report_sweep", None)
    if report is not None:
        report(SweepReport(sweep_dir, rows, cfg))


def write_summary(sweep_dir: Path) -> list[dict[str, Any]]:
    """``summary.csv`` and ``summary.md`` for every job (failed and missing ones included)."""
    sweep_dir = Path(sweep_dir)
    rows = collect_rows(sweep_dir)
    header, body = _table(rows)
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(header)
    writer.writerows(body)
    results.atomic_write_text(sweep_dir / "summary.csv", buffer.getvalue())
    done = sum(r["status"] == COMPLETED for r in rows)
    header, body = _table(rows, varying_only=True)
    common = " ".join(f"`{o}`" for o in _common_overrides(rows)) or "none"
    lines = [
        f"# Sweep {sweep_dir.name}",
        "",
        f"{done} of {len(rows)} jobs completed. Overrides shared by every job: {common}.",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(_cell(v) for v in row) + " |" for row in body),
        "",
    ]
    results.atomic_write_text(sweep_dir / "summary.md", "\n".join(lines))
    try:
        _runner_report(sweep_dir, rows)
    except Exception as error:  # an aggregation bug must not lose the summary just written
        print(f"warning: the runner's sweep report failed: {type(error).__name__}: {error}", file=sys.stderr)
    return rows


class SweepSummary(Callback):
    """Hydra callback: writes the summary when a multirun ends, in the launching process."""

    last_failures = 0
    last_summary: Path | None = None

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        if not sweep_dir.exists():
            return
        rows = write_summary(sweep_dir)
        SweepSummary.last_failures = sum(r["status"] != COMPLETED for r in rows)
        SweepSummary.last_summary = sweep_dir / "summary.md"
        print(f"sweep summary: {sweep_dir / 'summary.md'}", file=sys.stderr)


def resume(sweep_dir: Path) -> bool:
    """Rerun every failed or missing job into its own folder of the same sweep; True if all completed."""
    from framework.errors import UserError

    sweep_dir = Path(sweep_dir)
    if not (sweep_dir / "multirun.yaml").exists():
        raise UserError(f"{sweep_dir} is not a sweep folder (no multirun.yaml in it)")
    todo = [r for r in collect_rows(sweep_dir) if r["status"] != COMPLETED]
    print(f"resuming {len(todo)} job(s) in {sweep_dir}", file=sys.stderr)
    for row in progress(todo, desc="resume"):
        command = [sys.executable, "-m", "framework.cli", *row["override_list"], f"hydra.run.dir={row['dir']}"]
        print(f"job {row['job']}: {' '.join(row['override_list'])}", file=sys.stderr)
        subprocess.run(command, check=False)
    rows = write_summary(sweep_dir)
    failed = [r["job"] for r in rows if r["status"] != COMPLETED]
    print(f"{len(rows) - len(failed)} of {len(rows)} jobs completed; summary: {sweep_dir / 'summary.md'}", file=sys.stderr)
    return not failed
