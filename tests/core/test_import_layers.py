"""The import layers of pyproject.toml's [tool.importlinter] contracts, checked by import-linter's
``lint-imports``: the framework imports no plugin, a runner imports no other runner, and the modules of
``framework.world`` and of ``plugins.tasks`` import each other in no circle."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def lint_imports() -> str | None:
    beside = Path(sys.executable).with_name("lint-imports")
    return str(beside) if beside.exists() else shutil.which("lint-imports")


def test_the_import_contracts_hold():
    command = lint_imports()
    if command is None:
        pytest.skip(
            "lint-imports is not installed: install the dev extra (pip install -e '.[dev]', or "
            "pip install import-linter) to check the import layers"
        )
    result = subprocess.run([command, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, (
        f"import contracts broken (pyproject.toml [tool.importlinter]):\n{result.stdout[-4000:]}{result.stderr[-2000:]}"
    )
