"""The experiment runner: one run = build the runner plugin, run it, write its results.

Every run directory gets ``manifest.json`` (versions, git revision, seed, host), ``status.json``
(RUNNING with the process id, then COMPLETED, FAILED with the error, or INTERRUPTED by Ctrl-C or
SIGTERM), ``metrics.json`` and whatever the runner writes through its ``RunContext`` (figures, tables,
plans), each file atomically.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
import traceback
from collections.abc import Iterable, Mapping
from datetime import datetime, timezone
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from framework import locks, results
from framework.build import build as build_component
from framework.checkpoints import config_hash
from framework.config import check_run_config, registry_for
from framework.errors import ConfigError, UserError
from framework.progress import progress
from framework.registry import Registry
from framework.seeding import component_rng

MANIFEST_PACKAGES = (
    "embodied-agents",
    "numpy",
    "numba",
    "torch",
    "hydra-core",
    "omegaconf",
    "pluggy",
    "box2d",
    "filterpy",
    "ortools",
    "minizinc",
)


class RunContext(results.ResultFolder):
    """What a runner sees: the config, the run directory, seeded generators and atomic writers."""

    def __init__(self, cfg: DictConfig, out_dir: Path, registry: Registry):
        self.cfg = cfg
        self.dir = self.out_dir = Path(out_dir)
        self.registry = registry
        self.seed = int(cfg.seed)

    def rng(self, name: str) -> np.random.Generator:
        """The generator of component ``name`` (e.g. ``"learner"``, ``"sensor.ir"``) for this run's seed."""
        return component_rng(self.seed, name)

    def build(self, kind: str, node: Any, where: str | None = None, **deps: Any) -> Any:
        """``framework.build.build`` through this run's registry and seed."""
        return build_component(kind, node, registry=self.registry, where=where, seed=self.seed, **deps)

    def require(self, runner: str, *roles: str) -> None:
        """A ``UserError`` naming the first of ``roles`` (config groups: robot, world, ...) the config leaves empty."""
        for role in roles:
            if self.cfg.get(role) is None:
                raise UserError(f"runner '{runner}' needs a {role}: choose one, e.g. {role}=...")

    def progress(self, iterable: Iterable | None = None, total: int | None = None, desc: str | None = None):
        return progress(iterable, total=total, desc=desc)

    def log(self, message: str) -> None:
        print(message, file=sys.stderr, flush=True)


def _git_revision() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    dirty = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=no"],
        cwd=Path(__file__).resolve().parent,
        capture_output=True,
        text=True,
        timeout=5,
    ).stdout.strip()
    return out.stdout.strip() + ("-dirty" if dirty else "")


def manifest(cfg: DictConfig) -> dict[str, Any]:
    versions = {}
    for name in MANIFEST_PACKAGES:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = None
    return {
        "experiment": cfg.get("name"),
        "seed": cfg.get("seed"),
        "git_revision": _git_revision(),
        "packages": versions,
        "python": sys.version.split()[0],
        "host": {"name": platform.node(), "platform": platform.platform(), "cpus": os.cpu_count()},
        "started": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "argv": sys.argv[1:],
        "config_hash": _config_hash(cfg),  # the run's claim on its folder (.hydra/config.sha256)
    }


def _config_hash(cfg: DictConfig) -> str | None:
    """The config's hash, or None while it has a value missing (``???``): the check then says which."""
    try:
        return config_hash(cfg)
    except OmegaConfBaseException:
        return None


def claim_for_config(cfg: DictConfig, out_dir: Path) -> Path | None:
    """Refuse ``out_dir`` when it holds a run of another config, before anything of this run is written
    there: the folder keeps that run's files and, restored from the copy kept at its first start, the
    ``.hydra/config.yaml`` Hydra has just overwritten. The first run in a folder claims it for its
    config (``.hydra/config.sha256``, beside that copy; returned when this run made it, so that a run
    refused as bad input gives it up); the same config may run there again (a resumed run continues
    from its checkpoints)."""
    hydra_dir = out_dir / ".hydra"
    saved, written, claim = hydra_dir / results.SAVED_CONFIG, hydra_dir / "config.yaml", hydra_dir / "config.sha256"
    ours = _config_hash(cfg)
    if ours is None:
        return None
    try:
        theirs = claim.read_text().strip()
    except OSError:
        theirs = None
    if theirs is not None and theirs != ours:
        if saved.is_file():
            results.atomic_write_text(written, saved.read_text())
        raise UserError(
            f"{out_dir} holds a run of another config (seed {cfg.get('seed')} or another setting "
            "differs from the run it holds); nothing was changed there: choose another hydra.run.dir, "
            f"continue that run with `embodied resume {out_dir}`, or delete the folder"
        )
    if theirs is not None:
        return None
    if not saved.is_file() and written.is_file():
        results.atomic_write_text(saved, written.read_text())
    results.atomic_write_text(claim, ours + "\n")
    return claim


COMPLETED, FAILED, INTERRUPTED, RUNNING = "COMPLETED", "FAILED", "INTERRUPTED", "RUNNING"


def write_status(out_dir: Path, status: str, **extra: Any) -> None:
    results.atomic_write_json(out_dir / "status.json", {"status": status, **extra})


def objective_value(cfg: DictConfig, metrics: Mapping[str, Any]) -> float | None:
    """The metric named by ``objective`` (dotted for nested ones) as a float; None when none is named."""
    key = cfg.get("objective")
    if key is None:
        return None
    value: Any = metrics
    for part in str(key).split("."):
        if not isinstance(value, Mapping) or part not in value:
            names = ", ".join(sorted(metrics)) or "none"
            raise ConfigError(f"objective={key}: not a metric of this run (metrics: {names})")
        value = value[part]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"objective={key}: the metric is {value!r}, not a number")
    return float(value)


def hold_folder(out_dir: Path) -> locks.FolderLock:
    """Hold ``out_dir`` for this process with an OS lock on ``.lock`` (``framework.locks``), for the run's
    life, or a ``UserError`` while another live process holds it: two runs given the same
    ``hydra.run.dir`` never write into it at once. The kernel frees the lock when its holder ends, SIGKILL
    included, so a lock left by a killed run is taken over and a live one never is."""
    try:
        return locks.hold(out_dir)
    except OSError as error:
        raise results.OutputError(f"{out_dir}: {results.describe_os_error(error)}") from None


def _record(out_dir: Path, lock: locks.FolderLock, status: str, **extra: Any) -> str:
    """Write ``status`` to ``status.json``; "" when it is there in full, else what ``status.json`` holds
    now, in words. A full disk still gets the status (without its traceback) in the file's own blocks;
    a file that cannot be written is reported, never claimed."""
    if lock.gone():
        return f"{out_dir} was deleted during the run, so no status is recorded (it is not recreated)"
    try:
        write_status(out_dir, status, **extra)
        return ""
    except OSError as error:
        first = error
    path = out_dir / "status.json"
    compact = {"status": status, **{k: v for k, v in extra.items() if k != "traceback"}}
    try:
        results.overwrite_in_place(path, (json.dumps(compact, sort_keys=True) + "\n").encode())
        return f"status.json says {status}, without the traceback ({first.strerror})"
    except (OSError, TypeError, ValueError):
        pass
    try:
        said = results.read_json(path, {}).get("status")
    except (UserError, OSError, AttributeError):
        said = None
    try:
        path.unlink()
        return f"status.json could not record {status} ({first.strerror}) and was removed"
    except FileNotFoundError:
        return f"status.json could not be written ({first.strerror})"
    except OSError:
        return f"status.json could not record {status} ({first.strerror}) and still says {said or 'nothing'}"


def execute(cfg: DictConfig, out_dir: Path) -> Mapping[str, Any]:
    """Check the config, run its experiment into ``out_dir``; record FAILED or INTERRUPTED before re-raising.

    Results that cannot be written (a read-only or full file system, an immutable ``status.json``, the
    folder deleted during the run) end in ``results.OutputError``, whose one line says what
    ``status.json`` holds: it never says RUNNING or COMPLETED for a run that is not."""
    out_dir = Path(out_dir)
    lock = hold_folder(out_dir)
    try:
        return _execute(cfg, out_dir, lock)
    finally:
        lock.release()


def _execute(cfg: DictConfig, out_dir: Path, lock: locks.FolderLock) -> Mapping[str, Any]:
    claim = claim_for_config(cfg, out_dir)
    try:
        results.atomic_write_json(out_dir / "manifest.json", manifest(cfg))
        write_status(out_dir, RUNNING, pid=os.getpid(), host=platform.node())
    except OSError as error:
        raise results.OutputError(f"{out_dir}: the run cannot start: {results.describe_os_error(error)}") from None
    started = time.perf_counter()
    try:
        check_run_config(cfg)
        ctx = RunContext(cfg, out_dir, registry_for(cfg))
        runner = ctx.build("runner", cfg.runner, where="runner")
        metrics = dict(runner.run(ctx) or {})
        objective_value(cfg, metrics)
        results.atomic_write_json(out_dir / "metrics.json", metrics)
        lock.check()
    except KeyboardInterrupt as error:  # Ctrl-C, or SIGTERM raised as framework.errors.Terminated
        note = _record(
            out_dir,
            lock,
            INTERRUPTED,
            error=f"interrupted ({type(error).__name__})",
            seconds=round(time.perf_counter() - started, 3),
        )
        if note:
            print(f"{out_dir}: {note}", file=sys.stderr)
        raise
    except BaseException as error:
        if isinstance(error, UserError) and claim is not None:
            claim.unlink(missing_ok=True)  # refused before it ran: the folder is not this config's
        note = _record(
            out_dir,
            lock,
            FAILED,
            error=f"{type(error).__name__}: {error}",
            user_error=isinstance(error, UserError),
            traceback=traceback.format_exc(),
            seconds=round(time.perf_counter() - started, 3),
        )
        if isinstance(error, locks.FolderGone):
            raise
        if results.is_filesystem_error(error):
            raise results.OutputError(
                f"{results.describe_os_error(error, out_dir)}; {note or 'status.json says FAILED'}"
            ) from error
        if note and not isinstance(error, UserError):  # "the traceback is in status.json" would be untrue
            raise results.OutputError(f"{type(error).__name__}: {error}; {note}") from error
        if note:
            raise results.OutputError(f"{error}; {note}") from error
        raise
    note = _record(out_dir, lock, COMPLETED, seconds=round(time.perf_counter() - started, 3))
    if note:
        raise results.OutputError(f"{out_dir}: the run finished, but {note}")
    return metrics
