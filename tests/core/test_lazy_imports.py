"""Heavy libraries load on use (framework/imports.py): loading every plugin imports neither torch nor
OR-Tools' CP-SAT, a figure drawn from lists does not import torch either (matplotlib asks
``sys.modules`` whether torch is in use), and the first attribute of a lazy module imports it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def run_python(code: str) -> list[str]:
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-3000:]
    return result.stdout.split()


def test_loading_the_plugins_and_drawing_a_figure_import_no_torch_and_no_cp_sat():
    out = run_python(
        "import sys\n"
        "from framework.registry import load_registry\n"
        "load_registry()\n"
        "from matplotlib.figure import Figure\n"
        "ax = Figure().add_subplot()\n"
        "ax.plot([0, 1, 2], [1.0, 0.5, 2.0])\n"
        "ax.figure.savefig('/dev/null', format='png')\n"
        "print('torch' in sys.modules, 'ortools.sat.python.cp_model' in sys.modules)"
    )
    assert out[-2:] == ["False", "False"]


@pytest.mark.parametrize("name, attribute", [("torch", "Tensor"), ("ortools.sat.python.cp_model", "CpModel")])
def test_a_lazy_module_imports_on_its_first_attribute(name, attribute):
    out = run_python(
        "import sys\n"
        "from framework.imports import lazy_module\n"
        f"module = lazy_module({name!r})\n"
        f"before = {name!r} in sys.modules\n"
        f"value = module.{attribute}\n"
        f"print(before, value is getattr(sys.modules[{name!r}], {attribute!r}), module.__name__)"
    )
    assert out == ["False", "True", name]


def test_a_missing_module_is_refused_when_it_is_declared():
    from framework.imports import lazy_module

    with pytest.raises(ModuleNotFoundError, match="no_such_library"):
        lazy_module("no_such_library")
