"""Shared test helpers: running the `embodied` command as a user would, in a subprocess."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from framework.results import read_json  # noqa: F401  (re-exported for the tests)

# A shell without job control starts a background job with SIGINT ignored, and an ignored signal stays
# ignored across exec: the interrupt tests' commands would never see their Ctrl-C. A handler is reset
# to the default at exec instead, so with Python's own installed every child can be interrupted.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

ROOT = Path(__file__).resolve().parents[1]
FIXTURE_PLUGINS = ROOT / "tests" / "fixtures" / "plugins"
FIXTURE_CONF = ROOT / "tests" / "fixtures" / "conf"


class CliResult:
    def __init__(self, completed: subprocess.CompletedProcess):
        self.returncode = completed.returncode
        self.stdout = completed.stdout
        self.stderr = completed.stderr

    def __repr__(self):
        return f"<exit {self.returncode}>\nstdout:\n{self.stdout}\nstderr:\n{self.stderr}"


def run_cli(*args: str, cwd: Path | None = None, env: dict | None = None, timeout: float = 300) -> CliResult:
    full_env = {**os.environ, "EMBODIED_NO_PROGRESS": "1", **(env or {})}
    full_env.pop("HYDRA_FULL_ERROR", None) if "HYDRA_FULL_ERROR" not in (env or {}) else None
    completed = subprocess.run(
        [sys.executable, "-m", "framework.cli", *args],
        cwd=cwd or ROOT,
        env=full_env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return CliResult(completed)


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def toy_args():
    """Overrides selecting the toy runner from the fixture plugin folder."""
    return [f"plugins.paths=[{FIXTURE_PLUGINS}]", "+runner.plugin=toy"]
