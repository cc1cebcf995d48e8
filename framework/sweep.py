"""Sweeps: the summary written at the end of every multirun, and ``embodied resume``.

A sweep folder (``outputs/sweeps/<time>_<name>``) holds Hydra's ``multirun.yaml`` and one folder per
job (``0``, ``1``, ...). The job list is recomputed from ``multirun.yaml`` with Hydra's own basic-sweeper
splitting, so jobs that never started show up as MISSING and ``resume`` can run them. Under a sweeper
that chooses its jobs as it goes (Optuna), the jobs are those that started, each with the overrides it
recorded, and the summary marks the best by the sweep's ``objective``.

While a sweep runs, ``.sweep.pid`` in its folder names the launching process: its job processes
(joblib's workers) end themselves when it dies, and ``resume`` refuses to run beside a live sweep.
"""

from __future__ import annotations

import csv
import io
import os
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from framework import interrupts, results
from framework.errors import UserError
from framework.logs import SweepLog
from framework.pipeline import COMPLETED, FAILED, INTERRUPTED, RUNNING, write_status
from framework.progress import progress

MISSING = "MISSING"
LOCK = ".sweep.pid"
#: Set for a resumed job: the config it was first run with, which the resume keeps (``cli.run_job``).
RESUME_CONFIG = "EMBODIED_RESUME_CONFIG"
SAVED_CONFIG = results.SAVED_CONFIG
#: What a resumed job's folder keeps: the runner's checkpoints to continue from, and the config.
KEEP_ON_RESUME = ("checkpoints", ".hydra")
LAUNCHER_PID = "EMBODIED_SWEEP_PID"  # set for the job processes: the launching process to watch


def _load_multirun(sweep_dir: Path) -> DictConfig | None:
    path = sweep_dir / "multirun.yaml"
    if not path.exists():
        return None
    try:
        cfg = OmegaConf.load(path)
        cfg.hydra.overrides.task  # noqa: B018  (a multirun.yaml without it is not Hydra's)
    except Exception as error:
        raise UserError(f"{path}: unreadable ({type(error).__name__}: {str(error).splitlines()[0]})") from None
    return cfg


def _is_adaptive(hydra_cfg: Any) -> bool:
    """A sweeper that picks its jobs as it goes (Optuna): its job list cannot be recomputed."""
    target = str((hydra_cfg.get("sweeper") or {}).get("_target_", ""))
    return "BasicSweeper" not in target and target != ""


def expected_jobs(sweep_dir: Path) -> list[list[str]] | None:
    """Each job's overrides, in job-number order, or None when the sweep cannot be recomputed."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from framework.hydra_private import split_sweep

    cfg = _load_multirun(sweep_dir)
    if cfg is None:
        return None
    # Unresolved: an override such as `x=${seed}` must be passed on as written.
    hydra_cfg = OmegaConf.to_container(cfg.hydra, resolve=False)
    if _is_adaptive(hydra_cfg):
        return None
    arguments = list(hydra_cfg["overrides"]["task"])
    params = hydra_cfg["sweeper"].get("params") or {}
    given = {a.split("=", 1)[0].lstrip("+~") for a in arguments}
    arguments += [f"{key}={value}" for key, value in params.items() if key not in given]
    parsed = OverridesParser.create().parse_overrides(arguments)
    batches = split_sweep(parsed, max_batch_size=None)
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
    if jobs is None and numbers:  # an adaptive sweeper: the jobs that started
        jobs = [[] for _ in range(numbers[-1] + 1)]
    count = max(len(jobs or ()), (numbers[-1] + 1) if numbers else 0)
    rows = []
    for job in range(count):
        job_dir = sweep_dir / str(job)
        recorded = job_dir / ".hydra" / "overrides.yaml"
        if recorded.exists():
            overrides = list(OmegaConf.load(recorded))
        else:
            overrides = jobs[job] if jobs and job < len(jobs) else []
        try:
            status = results.read_json(job_dir / "status.json", {"status": MISSING})
            state = status.get("status", MISSING) if isinstance(status, dict) else FAILED
        except UserError as error:
            status, state = {"error": f"corrupt status.json: {error}"}, FAILED
        metrics: dict[str, Any] = {}
        if state == COMPLETED:
            try:
                _flatten("", results.read_json(job_dir / "metrics.json", {}), metrics)
            except UserError as error:
                status, state = {"error": f"corrupt metrics.json: {error}"}, FAILED
        rows.append(
            {
                "job": job,
                "overrides": _overrides_dict(overrides),
                "override_list": overrides,
                # A job whose process died mid-run never got to say so: it was interrupted, not RUNNING.
                "status": INTERRUPTED if state == RUNNING else state,
                "error": status.get("error", "its process ended before it finished" if state == RUNNING else ""),
                "metrics": metrics,
                "dir": job_dir,
                "pid": status.get("pid") if state == RUNNING else None,
            }
        )
    return rows


def _table(rows: list[dict[str, Any]], varying_only: bool = False) -> tuple[list[str], list[list[Any]]]:
    override_keys = sorted({k for r in rows for k in r["overrides"]})
    if varying_only:
        override_keys = [k for k in override_keys if len({r["overrides"].get(k) for r in rows}) > 1]
    metric_keys = sorted({k for r in rows for k in r["metrics"]})
    metric_names = [f"metrics.{k}" if k in override_keys else k for k in metric_keys]
    header = ["job", "status", *override_keys, *metric_names, "error"]
    body = [
        [
            r["job"],
            r["status"],
            *(r["overrides"].get(k, "") for k in override_keys),
            *(r["metrics"].get(k, "") for k in metric_keys),
            r["error"],
        ]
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

    cfg = _load_multirun(sweep_dir)
    if cfg is None:
        return
    runner_node = cfg.get("runner")
    if runner_node is None:
        return
    runner_cls = registry_for(cfg).get("runner", str(runner_node.plugin)).cls
    report = getattr(runner_cls, "report_sweep", None)
    if report is not None:
        report(SweepReport(sweep_dir, rows, cfg))


def best_job(sweep_dir: Path, rows: list[dict[str, Any]]) -> tuple[str, dict[str, Any]] | None:
    """``(objective, row)`` of the best completed job by the sweep's ``objective`` and direction."""
    cfg = _load_multirun(sweep_dir)
    if cfg is None:
        return None
    objective = cfg.get("objective")
    for row in rows:  # a command-line override reaches the jobs' configs, not multirun.yaml
        job_cfg = row["dir"] / ".hydra" / "config.yaml"
        if objective is None and job_cfg.exists():
            objective = OmegaConf.load(job_cfg).get("objective")
    if objective is None:
        return None
    scored = [r for r in rows if r["status"] == COMPLETED and isinstance(r["metrics"].get(objective), (int, float))]
    if not scored:
        return None
    direction = str(OmegaConf.select(cfg, "hydra.sweeper.direction", default="minimize"))
    pick = max if direction == "maximize" else min
    return objective, pick(scored, key=lambda r: r["metrics"][objective])


def write_summary(sweep_dir: Path) -> list[dict[str, Any]]:
    """``summary.csv`` and ``summary.md`` for every job (failed, interrupted and missing ones included)."""
    sweep_dir = Path(sweep_dir)
    rows = collect_rows(sweep_dir)
    header, body = _table(rows)
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(header)
    writer.writerows(body)
    results.atomic_write_text(sweep_dir / "summary.csv", buffer.getvalue())
    done = sum(r["status"] == COMPLETED for r in rows)
    counts = ", ".join(
        f"{sum(r['status'] == state for r in rows)} {state.lower()}"
        for state in (FAILED, INTERRUPTED, MISSING)
        if any(r["status"] == state for r in rows)
    )
    header, body = _table(rows, varying_only=True)
    common = " ".join(f"`{o}`" for o in _common_overrides(rows)) or "none"
    best = best_job(sweep_dir, rows)
    lines = [
        f"# Sweep {sweep_dir.name}",
        "",
        f"{done} of {len(rows)} jobs completed{' (' + counts + ')' if counts else ''}. "
        f"Overrides shared by every job: {common}.",
        *(
            [
                "",
                f"Best {best[0]}: {_cell(best[1]['metrics'][best[0]])} (job {best[1]['job']}: "
                f"{' '.join('`' + o + '`' for o in best[1]['override_list'])}).",
            ]
            if best
            else []
        ),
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
    """Hydra callback, in the launching process: claims the sweep (``.sweep.pid``) when a multirun
    starts and writes the summary when it ends, or when it is interrupted (``interrupted``)."""

    last_failures = 0
    last_summary: Path | None = None
    current: Path | None = None

    @classmethod
    def reset(cls) -> None:
        cls.last_failures, cls.last_summary, cls.current = 0, None, None

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        results.atomic_write_text(sweep_dir / LOCK, f"{os.getpid()}\n")
        # The basic sweeper saves multirun.yaml itself; others (Optuna) do not, and resume needs it.
        results.atomic_write_text(sweep_dir / "multirun.yaml", OmegaConf.to_yaml(config))
        os.environ[LAUNCHER_PID] = str(os.getpid())
        SweepLog.attach(sweep_dir)
        SweepSummary.current = sweep_dir

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        if sweep_dir.exists():
            SweepSummary._finish(sweep_dir)

    @classmethod
    def _finish(cls, sweep_dir: Path) -> Path:
        rows = write_summary(sweep_dir)
        (sweep_dir / LOCK).unlink(missing_ok=True)
        os.environ.pop(LAUNCHER_PID, None)
        SweepLog.detach()
        cls.current = None
        cls.last_failures = sum(r["status"] != COMPLETED for r in rows)
        cls.last_summary = sweep_dir / "summary.md"
        print("\n".join([f"sweep summary: {sweep_dir / 'summary.md'}", *results.produced(sweep_dir)]), file=sys.stderr)
        return cls.last_summary

    @classmethod
    def interrupted(cls) -> Path | None:
        """After Ctrl-C or SIGTERM: jobs left RUNNING are marked INTERRUPTED and the summary written."""
        sweep_dir = cls.current
        if sweep_dir is None or not sweep_dir.exists():
            return None
        for row in collect_rows(sweep_dir):
            if row["pid"] is not None:
                write_status(row["dir"], INTERRUPTED, error="the sweep was interrupted")
        return cls._finish(sweep_dir)


def stop_sweep_workers() -> None:
    """Kill joblib's worker processes (loky's reusable executor), so no job outlives an interrupted sweep."""
    if "joblib" not in sys.modules:
        return
    from joblib.externals.loky import get_reusable_executor

    get_reusable_executor().shutdown(wait=False, kill_workers=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def watch_launcher(job_dir: Path, interval: float = 0.5) -> None:
    """In a job process other than the launcher's: end this process when the launcher dies.

    A SIGKILLed sweep cannot stop its joblib workers, which would otherwise run their jobs for as long
    as they take, beside a ``resume`` started at once. The job is recorded as INTERRUPTED first.
    """
    launcher = os.environ.get(LAUNCHER_PID)
    if not launcher or int(launcher) == os.getpid():
        return
    launcher_pid = int(launcher)

    def watch() -> None:
        while _alive(launcher_pid):
            time.sleep(interval)
        write_status(job_dir, INTERRUPTED, error=f"the sweep's process {launcher_pid} ended")
        os._exit(143)

    threading.Thread(target=watch, name="embodied-watch-launcher", daemon=True).start()


def _quote(value: str) -> str:
    """``value`` as a quoted Hydra override value: any character is kept, quotes are escaped."""
    return "'" + value.replace("'", "\\'") + "'"


_SWEEP_ONLY = (
    "hydra.sweep",
    "hydra.sweeper",
    "hydra/sweeper",
    "hydra.launcher",
    "hydra/launcher",
    "hydra.mode",
    "hydra.run",
    "hydra.job.num",
    "hydra.job.id",
)


def _check_not_running(sweep_dir: Path, rows: list[dict[str, Any]], grace: float = 5.0) -> None:
    lock = sweep_dir / LOCK
    if lock.exists():
        text = lock.read_text().strip()
        if text.isdigit() and _alive(int(text)) and int(text) != os.getpid():
            raise UserError(f"{sweep_dir} is still running (process {text}); stop it or wait for it before resuming")
    deadline = time.monotonic() + grace  # jobs whose launcher died end themselves within a second
    for row in rows:
        while row["pid"] is not None and _alive(int(row["pid"])) and time.monotonic() < deadline:
            time.sleep(0.1)
        if row["pid"] is not None and _alive(int(row["pid"])):
            raise UserError(f"job {row['job']} of {sweep_dir} is still running (process {row['pid']})")


def _die_with_parent() -> None:
    """In a resumed run's process, before it starts: SIGTERM when ``resume`` dies (SIGKILL), so that
    no run goes on as an orphan beside the next resume."""
    import ctypes
    import signal

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # no prctl (macOS)
        pass


def _run_child(command: list[str], cwd: str | None, env: dict[str, str]) -> int:
    """Run ``command`` to its end and return its exit code (130/143 where it was interrupted).

    A Ctrl-C or SIGTERM that reaches this process is forwarded to the child, which records its run
    as INTERRUPTED, and this process waits for it: the child is never killed under its own handler.
    """
    process = subprocess.Popen(command, cwd=cwd, env=env, preexec_fn=_die_with_parent)

    def forward(signum: int) -> None:
        if process.poll() is None:
            try:
                process.send_signal(signum)
            except ProcessLookupError:
                pass

    with interrupts.stoppable(forward), interrupts.deferred(raise_after=False):
        while True:
            try:
                code = process.wait()
                break
            except KeyboardInterrupt as interruption:  # no interrupts handler (a library caller)
                forward(2 if type(interruption) is KeyboardInterrupt else 15)
    if interrupts.requested() is not None:
        interrupts.acknowledge()  # the child acted on it; the caller stops (``requested()``), no exception
    return code


def _saved_config(run_dir: Path) -> Path | None:
    """The config the run first ran with, kept aside as ``.hydra/resume-config.yaml`` (Hydra rewrites
    ``config.yaml`` when the run starts again); None for a run that never started."""
    saved, config = run_dir / ".hydra" / SAVED_CONFIG, run_dir / ".hydra" / "config.yaml"
    if not saved.exists() and config.exists():
        results.atomic_write_text(saved, config.read_text())
    return saved if saved.exists() else None


def _child_env(run_dir: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.pop(RESUME_CONFIG, None)
    saved = _saved_config(run_dir)
    if saved is not None:
        env[RESUME_CONFIG] = str(saved)
    return env


def resume_run(run_dir: Path) -> int:
    """Rerun one run that did not complete into its own folder, with the config it first ran with
    (a source file changed since is reported, not applied), from its working directory; its exit
    code. Its files stay: a runner that checkpoints (``evolve``) continues from them."""
    hydra_file = run_dir / ".hydra" / "hydra.yaml"
    try:
        hydra_cfg = OmegaConf.load(hydra_file).hydra
        overrides = [str(o) for o in hydra_cfg.overrides.task]
        extra = [str(o) for o in hydra_cfg.overrides.hydra if not str(o).lstrip("+~").startswith(_SWEEP_ONLY)]
        cwd = OmegaConf.select(hydra_cfg, "runtime.cwd", default=None)
    except Exception as error:
        raise UserError(f"{hydra_file}: unreadable ({type(error).__name__}: {str(error).splitlines()[0]})") from None
    try:
        status = results.read_json(run_dir / "status.json", {}).get("status")
    except UserError:
        status = None
    if status == COMPLETED:
        print(f"{run_dir} has already completed; nothing to resume", file=sys.stderr)
        return 0
    pid = results.read_json(run_dir / "status.json", {}).get("pid") if status == RUNNING else None
    if pid is not None and _alive(int(pid)) and int(pid) != os.getpid():
        raise UserError(f"{run_dir} is still running (process {pid})")
    print(f"resuming {run_dir}: {' '.join(overrides)}", file=sys.stderr)
    command = [sys.executable, "-m", "framework.cli", *extra, *overrides, f"hydra.run.dir={_quote(str(run_dir))}"]
    return _run_child(command, cwd if cwd and Path(cwd).is_dir() else None, _child_env(run_dir))


def _clear_for_resume(job_dir: Path) -> None:
    """Old results out of the way (no stale plan or metrics beside the new status), the runner's
    checkpoints and the job's saved config kept for it to continue from."""
    if not job_dir.exists():
        return
    _saved_config(job_dir)
    for path in job_dir.iterdir():
        if path.name in KEEP_ON_RESUME:
            continue
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()


def resume(sweep_dir: Path) -> int:
    """Rerun every failed, interrupted or missing job into its own folder of the same sweep, from the
    sweep's own working directory, with the config it first ran with and its old results cleared
    (its checkpoints kept); the exit code: 0 when all completed, 1 when some did not, 130/143 when
    interrupted. A single run's folder is resumed in place (``resume_run``)."""
    sweep_dir = Path(sweep_dir).resolve()
    cfg = _load_multirun(sweep_dir)
    if cfg is None and (sweep_dir / ".hydra" / "hydra.yaml").exists():
        return resume_run(sweep_dir)
    if cfg is None:
        raise UserError(
            f"{sweep_dir} is neither a sweep folder (no multirun.yaml) nor a run folder (no .hydra/hydra.yaml)"
        )
    rows = collect_rows(sweep_dir)
    _check_not_running(sweep_dir, rows)
    todo = [r for r in rows if r["status"] != COMPLETED]
    unknown = [r["job"] for r in todo if not r["override_list"] and r["status"] == MISSING and _is_adaptive(cfg.hydra)]
    if unknown:
        print(
            f"jobs {unknown} never started and this sweeper chooses its jobs as it goes: run the sweep again "
            "for more trials",
            file=sys.stderr,
        )
        todo = [r for r in todo if r["job"] not in unknown]
    # Hydra overrides that shaped the jobs (a search path, say), less those of the sweep itself.
    hydra_overrides = [
        o
        for o in OmegaConf.select(cfg, "hydra.overrides.hydra", default=[]) or []
        if not str(o).lstrip("+~").startswith(_SWEEP_ONLY)
    ]
    cwd = OmegaConf.select(cfg, "hydra.runtime.cwd", default=None)
    cwd = cwd if cwd and Path(cwd).is_dir() else None
    print(f"resuming {len(todo)} job(s) in {sweep_dir}", file=sys.stderr)
    for row in progress(todo, desc="resume"):
        _clear_for_resume(row["dir"])
        command = [
            sys.executable,
            "-m",
            "framework.cli",
            *hydra_overrides,
            *row["override_list"],
            f"hydra.run.dir={_quote(str(row['dir']))}",
        ]
        print(f"job {row['job']}: {' '.join(row['override_list'])}", file=sys.stderr)
        code = _run_child(command, cwd, _child_env(row["dir"]))
        if code in (130, 143) or interrupts.requested() is not None:
            write_summary(sweep_dir)  # what finished stays counted; the interrupted job reruns next time
            print(f"resume interrupted; summary of what finished: {sweep_dir / 'summary.md'}", file=sys.stderr)
            return code if code in (130, 143) else interrupts.CODES.get(interrupts.requested(), 130)
    rows = write_summary(sweep_dir)
    failed = [r["job"] for r in rows if r["status"] != COMPLETED]
    print(
        f"{len(rows) - len(failed)} of {len(rows)} jobs completed; summary: {sweep_dir / 'summary.md'}", file=sys.stderr
    )
    return 1 if failed else 0
