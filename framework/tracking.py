"""``tracker=mlflow``: every run and sweep logged to MLflow, through a Hydra callback.

``conf/tracker/mlflow.yaml`` adds ``MlflowTracker`` to ``hydra.callbacks``. When a job ends (a run, or
each job of a sweep, in the process that ran it) it logs an MLflow run in the experiment named by the
config's ``name``: the parameters (the run's saved ``.hydra/config.yaml``, flattened), the metrics of
``metrics.json`` (a list of numbers as a history indexed by its position, text as ``metric.<key>``
tags), the learning curves as metric histories by generation or episode (``framework.curves``), the
status, and the run folder's files as artifacts; ``manifest.json`` then records the tracking URI and
the MLflow run id. A sweep is a parent run (the sweep folder's own files as its artifacts) and each
job a child of it (``mlflow.parentRunId``), joblib's job processes included (they inherit
``PARENT_RUN``).

The default store is a local file store, ``outputs/mlruns`` (no server: ``mlflow ui
--backend-store-uri outputs/mlruns`` opens it; MLflow 3 keeps file stores in maintenance mode behind
``MLFLOW_ALLOW_FILE_STORE=true``, which the tracker sets for its own file store). Any error of the
tracker (MLflow missing, a store that cannot be written) is a warning: the run's own results and exit
code never depend on it.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from framework import results
from framework.curves import learning_curves

PARENT_RUN = "EMBODIED_MLFLOW_PARENT_RUN"  # set for a sweep's jobs: the sweep's MLflow run id
STATUS = {"COMPLETED": "FINISHED", "FAILED": "FAILED", "INTERRUPTED": "KILLED"}
# MLflow's key alphabet (mlflow.utils.validation): anything else becomes "_".
_KEY = re.compile(r"[^\w\-. :/]")
MAX_PARAM_LENGTH = 6000  # MLflow 3's limit on a parameter's value
BATCH = {"metrics": 1000, "params": 100, "tags": 100}  # MLflow's limits per log_batch call


def tracking_uri(store: str) -> str:
    """A store path (``outputs/mlruns``) as an absolute ``file:`` URI; a URI with a scheme as given."""
    if urlparse(store).scheme not in ("", "file"):
        return store
    path = Path(store[len("file:") :] if store.startswith("file:") else store).expanduser().resolve()
    return path.as_uri()


def _key(name: str) -> str:
    return _KEY.sub("_", name)[:250]


def _flatten(prefix: str, value: Any) -> Iterator[tuple[str, Any]]:
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _flatten(f"{prefix}.{key}" if prefix else str(key), item)
    else:
        yield prefix, value


def _number(value: Any) -> float | None:
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, (int, float)) and math.isfinite(value):
        return float(value)
    return None


def _chunks(items: list, size: int) -> Iterator[list]:
    for start in range(0, len(items), size):
        yield items[start : start + size]


def _warn(what: str, error: BaseException) -> None:
    print(f"warning: tracker=mlflow: {what}: {type(error).__name__}: {error}", file=sys.stderr)


class MlflowTracker(Callback):
    active: MlflowTracker | None = None  # the tracker of the sweep this process runs, until the sweep ends

    def __init__(self, store: str = "outputs/mlruns") -> None:
        self.uri = tracking_uri(store)
        self.sweep_dir: Path | None = None

    def _client(self):
        if self.uri.startswith("file:"):
            os.environ.setdefault("MLFLOW_ALLOW_FILE_STORE", "true")
        from mlflow.tracking import MlflowClient

        return MlflowClient(tracking_uri=self.uri)

    @staticmethod
    def _experiment(client, name: str) -> str:
        """The id of the MLflow experiment ``name``, created when missing (by another job meanwhile, too)."""
        found = client.get_experiment_by_name(name)
        if found is not None:
            return found.experiment_id
        try:
            return client.create_experiment(name)
        except Exception:  # noqa: BLE001 - another job of the sweep may have created it meanwhile
            found = client.get_experiment_by_name(name)
            if found is None:
                raise
            return found.experiment_id

    # ---------------------------------------------------------------------------------- a sweep
    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        try:
            client = self._client()
            sweep_dir = Path(config.hydra.sweep.dir)
            run = client.create_run(
                self._experiment(client, str(config.get("name", "run"))),
                run_name=sweep_dir.name,
                tags={"embodied.folder": str(sweep_dir.resolve()), "embodied.kind": "sweep"},
            )
            os.environ[PARENT_RUN] = run.info.run_id
            MlflowTracker.active, self.sweep_dir = self, sweep_dir
        except Exception as error:  # noqa: BLE001 - the tracker never fails the sweep
            _warn("the sweep is not tracked", error)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        self._end_sweep("FINISHED")

    @classmethod
    def interrupted(cls) -> None:
        """After Ctrl-C or SIGTERM (``framework.cli``, once the sweep's summary is written): the sweep's
        parent run ends KILLED with the sweep folder's files, rather than staying RUNNING."""
        if cls.active is not None:
            cls.active._end_sweep("KILLED")

    def _end_sweep(self, status: str) -> None:
        MlflowTracker.active = None
        parent = os.environ.pop(PARENT_RUN, None)
        if parent is None or self.sweep_dir is None:
            return
        try:
            client = self._client()
            for path in sorted(self.sweep_dir.iterdir()):
                if path.is_file() and not path.name.startswith(".") and not path.name.endswith(".tmp"):
                    client.log_artifact(parent, str(path))
            if (self.sweep_dir / "figures").is_dir():
                client.log_artifacts(parent, str(self.sweep_dir / "figures"), "figures")
            client.set_terminated(parent, status)
        except Exception as error:  # noqa: BLE001
            _warn("the sweep's files are not tracked", error)

    # ---------------------------------------------------------------------------------- a run
    def on_job_end(self, config: DictConfig, job_return: Any = None, **kwargs: Any) -> None:
        out_dir = Path(config.hydra.runtime.output_dir)
        try:
            self.log_run(out_dir, str(config.get("name", "run")))
        except Exception as error:  # noqa: BLE001
            _warn(f"{out_dir} is not tracked", error)

    def log_run(self, out_dir: Path, experiment: str) -> str:
        """Log the run in ``out_dir`` as an MLflow run (a child of the sweep's, in a sweep); its run id."""
        from mlflow.entities import Metric, Param, RunTag

        client = self._client()
        parent = os.environ.get(PARENT_RUN)
        tags = {"embodied.folder": str(out_dir.resolve()), "embodied.kind": "run"}
        if parent:
            tags["mlflow.parentRunId"] = parent
        name = f"{out_dir.parent.name}/{out_dir.name}" if parent else out_dir.name  # a job: <sweep>/<job number>
        run_id = client.create_run(self._experiment(client, experiment), run_name=name, tags=tags).info.run_id
        manifest_path = out_dir / "manifest.json"
        manifest = results.read_json(manifest_path, {})
        manifest["tracking"] = {"uri": self.uri, "run_id": run_id, "parent_run_id": parent}
        results.atomic_write_json(manifest_path, manifest)

        saved = out_dir / ".hydra" / "config.yaml"
        config = OmegaConf.to_container(OmegaConf.load(saved), resolve=False) if saved.is_file() else {}
        params = [
            Param(_key(k), (v if isinstance(v, str) else json.dumps(v))[:MAX_PARAM_LENGTH])
            for k, v in _flatten("", config)
        ]
        now = int(time.time() * 1000)
        metrics, metric_tags = [], []
        for key, value in _flatten("", results.read_json(out_dir / "metrics.json", {})):
            if _number(value) is not None:
                metrics.append(Metric(_key(key), _number(value), now, 0))
            elif isinstance(value, list) and value and all(_number(v) is not None for v in value):
                metrics += [Metric(_key(key), _number(v), now, i) for i, v in enumerate(value)]
            elif isinstance(value, str):
                metric_tags.append(RunTag(_key(f"metric.{key}"), value[:MAX_PARAM_LENGTH]))
        for curve in learning_curves(out_dir):
            metrics += [Metric(_key(curve.name), v, now, s) for s, v in zip(curve.steps, curve.values)]
        for batch in _chunks(params, BATCH["params"]):
            client.log_batch(run_id, params=batch)
        for batch in _chunks(metric_tags, BATCH["tags"]):
            client.log_batch(run_id, tags=batch)
        for batch in _chunks(metrics, BATCH["metrics"]):
            client.log_batch(run_id, metrics=batch)
        for path in sorted(p for p in out_dir.rglob("*") if p.is_file()):
            relative = path.relative_to(out_dir)
            if path.name.endswith(".tmp") or path.name == ".lock":
                continue
            folder = relative.parent.as_posix()
            client.log_artifact(run_id, str(path), None if folder == "." else folder)
        status = results.read_json(out_dir / "status.json", {}).get("status")
        client.set_terminated(run_id, STATUS.get(status, "FAILED"))
        return run_id
