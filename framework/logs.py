"""The launching process's log of a sweep: ``multirun.log`` in the sweep folder.

Hydra logs the launching process to the console only (``hydra/hydra_logging``). ``conf/config.yaml``
adds this handler to it and sends the loggers of libraries that chatter at INFO when a sweeper imports
them (alembic's dozens of ``setup plugin ...`` lines, through Optuna's storage module) here instead of
the console, which keeps Hydra's own lines.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import ClassVar

MAX_PENDING = 10_000  # records kept while no sweep has named its folder (a single run names none)


class SweepLog(logging.Handler):
    """Appends records to the current sweep's ``multirun.log`` (``attach``); until a sweep starts, keeps them."""

    path: ClassVar[Path | None] = None

    def __init__(self) -> None:
        super().__init__()
        self.pending: list[logging.LogRecord] = []

    @classmethod
    def attach(cls, sweep_dir: Path) -> None:
        cls.path = Path(sweep_dir) / "multirun.log"

    @classmethod
    def detach(cls) -> None:
        cls.path = None

    def emit(self, record: logging.LogRecord) -> None:
        if len(self.pending) < MAX_PENDING:
            self.pending.append(record)
        self.flush()

    def flush(self) -> None:
        if SweepLog.path is None or not self.pending:
            return
        try:
            with SweepLog.path.open("a", encoding="utf-8") as log:
                log.writelines(self.format(record) + "\n" for record in self.pending)
        except OSError:  # a log line never fails the sweep
            return
        self.pending.clear()

    def close(self) -> None:
        self.flush()
        super().close()
