"""Where the world's code lives: the core (framework/world) imports nothing from plugins/; loading the world
plugin imports neither Box2D nor numba nor matplotlib, and nothing sets matplotlib's backend; the
numpy queries of the core and the compiled ones of the engines agree; the world schema is the one place
its defaults live (constructors and conf/world YAMLs state none of them)."""

import ast
import dataclasses
import inspect
import subprocess
import sys

import numpy as np
import pytest
from omegaconf import OmegaConf

from framework.world.arena import load_arena
from framework.world.geometry import StaticGeometry
from tests.world.conftest import CONF, ROOT, SMALL, make_world, world_names, world_node

CORE = ROOT / "framework" / "world"


def _python(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_the_core_world_imports_nothing_from_plugins():
    for path in sorted(CORE.glob("*.py")):
        tree = ast.parse(path.read_text())
        docstrings = {
            id(n.body[0].value)
            for n in ast.walk(tree)
            if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef))
            and n.body
            and isinstance(n.body[0], ast.Expr)
            and isinstance(n.body[0].value, ast.Constant)
        }
        for node in ast.walk(tree):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            bad = [n for n in names if n == "plugins" or n.startswith("plugins.")]
            assert not bad, f"{path.name}:{node.lineno} imports {bad}"
            # nor names a folder of it in code (a hard-coded maps folder, an import by name)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
                assert "plugins" not in node.value, f"{path.name}:{node.lineno}: {node.value!r}"
    loaded = _python(
        "import sys\nimport framework.world.arena, framework.world.grid, framework.world.geometry, "
        "framework.world.base\nprint(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('plugins', 'numba', 'Box2D', 'matplotlib')))"
    )
    assert loaded.strip() == "[]", loaded


def test_loading_the_world_plugin_imports_no_engine_and_sets_no_backend():
    code = """
import sys
import plugins.worlds as worlds
worlds.register_components(register=lambda *a, **k: None)
print(sorted(m for m in ('Box2D', 'numba', 'matplotlib') if m in sys.modules))
import plugins.worlds.box2d, plugins.worlds.render
print(sorted(m for m in ('Box2D', 'matplotlib') if m in sys.modules))
from tests.world.conftest import make_world, SMALL
import numpy as np
from plugins.worlds.render import episode_gif, trajectory_figure
w = make_world('box2d', SMALL, n_envs=1)
w.reset(np.random.default_rng(0))
traj = np.repeat(w.poses, 3, axis=0)
fig = trajectory_figure(w.arena, traj, 0.035)
fig.savefig(sys.argv[1] if len(sys.argv) > 1 else '/dev/null', format='png')
import matplotlib, matplotlib.rcsetup as rcsetup
print('Box2D' in sys.modules, 'matplotlib.pyplot' in sys.modules,
      dict.__getitem__(matplotlib.rcParams, 'backend') is rcsetup._auto_backend_sentinel)
"""
    first, modules, second = _python(code).splitlines()[-3:]
    assert first == "[]" and modules == "[]"
    assert second == "True False True", "building a box2d world imports Box2D; drawing uses no pyplot, no backend"


def test_loading_every_plugin_imports_no_box2d_and_sets_no_backend():
    out = _python(
        "import sys, matplotlib, matplotlib.rcsetup as r\nfrom framework.registry import load_registry\n"
        "load_registry()\nprint('Box2D' in sys.modules, "
        "dict.__getitem__(matplotlib.rcParams, 'backend') is r._auto_backend_sentinel)"
    )
    assert out.split()[-2:] == ["False", "True"], out


def test_pictures_are_written(tmp_path):
    from plugins.worlds.render import episode_gif, trajectory_figure

    world = make_world("batched", SMALL, n_envs=1, n_robots=2, start="random")
    world.reset(np.random.default_rng(0))
    traj = []
    for _ in range(8):
        world.step(np.full((1, 2, 2), 0.05))
        traj.append(world.poses[0])
    traj = np.array(traj)
    fig = trajectory_figure(world.arena, traj, 0.035, world.zone_centres[0], np.zeros((8, 2), bool), "t", bulbs=(0,))
    fig.savefig(tmp_path / "t.png")
    assert (tmp_path / "t.png").read_bytes()[:4] == b"\x89PNG"
    gif = episode_gif(world.arena, traj, 0.035, tmp_path / "e.gif", every=2)
    assert gif.read_bytes()[:3] == b"GIF"


@pytest.mark.parametrize("arena", [SMALL, "epuck_training_maze", {"map": "lse_arena.yaml"}])
def test_numpy_and_compiled_geometry_agree(arena):
    from plugins.worlds.geometry import CompiledGeometry

    world = make_world("batched", world_node(arena)["arena"] if isinstance(arena, str) else arena, n_envs=1)
    plain, fast = StaticGeometry(world.arena), CompiledGeometry(world.arena)
    assert isinstance(world.geometry, CompiledGeometry)
    x0, y0, x1, y1 = world.arena.bounds
    for seed in range(3):
        rng = np.random.default_rng(seed)
        points = rng.uniform((x0 - 0.1, y0 - 0.1), (x1 + 0.1, y1 + 0.1), (500, 2))
        targets = rng.uniform((x0, y0), (x1, y1), (500, 2))
        assert np.allclose(plain.clearance(points), fast.clearance(points), atol=1e-9)
        blocked = fast.blocked(points, targets)
        assert np.array_equal(plain.blocked(points, targets), blocked) and 0 < blocked.mean() < 1
        assert np.array_equal(
            plain.blocked(points[:, None], targets[None, :10]), fast.blocked(points[:, None], targets[None, :10])
        )


def test_engine_descriptions_match_the_engines():
    from plugins.worlds import ENGINES, engine_class

    for name, (module, cls, doc) in ENGINES.items():
        engine = engine_class(name)
        assert engine.__module__ == module and engine.__name__ == cls
        assert inspect.getdoc(engine).splitlines()[0] == doc


def _schema_fields():
    from plugins.worlds import WorldConfig

    return {f.name: f.default for f in dataclasses.fields(WorldConfig)}


def test_schema_fields_have_no_default_in_the_constructors():
    from framework.world.base import ArenaWorld
    from plugins.worlds import engine_class, make_batched, make_box2d

    fields = _schema_fields()
    for call in (make_batched, make_box2d, ArenaWorld.__init__, engine_class("box2d").__init__):
        params = inspect.signature(call).parameters
        defaulted = [n for n, p in params.items() if n in fields and p.default is not inspect.Parameter.empty]
        assert not defaulted, f"{call.__qualname__}: schema fields with a default: {defaulted}"


@pytest.mark.parametrize("name", world_names())
def test_world_options_state_only_what_differs_from_the_schema(name):
    raw = OmegaConf.to_container(OmegaConf.load(CONF / "world" / f"{name}.yaml"))
    assert raw.pop("defaults") == ["base_batched", "_self_"]
    assert raw.pop("plugin") == "${.engine}"
    fields = _schema_fields()
    assert set(raw) <= set(fields), set(raw) - set(fields)
    same = [k for k, v in raw.items() if k != "arena" and v == fields[k]]
    assert not same, f"{name}.yaml repeats the schema's defaults: {same}"
    assert "arena" in raw and load_arena(world_node(name)["arena"], maps_dirs=[ROOT / "plugins" / "worlds" / "maps"])
