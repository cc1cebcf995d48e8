"""Checkpoints (framework/checkpoints.py and the evolve runner's use of them): no pickles, bound to their
run, the CMA-ES strategy restored exactly without pickle, variant labels that stay inside the run folder,
stale temporary files removed, and a fuzz over checkpoints and run folders (truncations, bit flips,
swaps, foreign files) in which every case is a clean one-line refusal or an identical result."""

from __future__ import annotations

import json
import os
import pickle
import random
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from framework import checkpoints
from framework.checkpoints import CheckpointError, read_checkpoint, write_checkpoint
from tests.fixtures.conformance_toys import ConstantController, TargetTask

EMBODIED = [str(Path(sys.executable).with_name("embodied"))]
TINY = [
    "experiment=obstacle_avoidance_rbf",
    "runner.runs=2",
    "learner.generations=3",
    "learner.population=6",
    "task.steps=60",
    "runner.figure=false",
    "runner.test_world=null",
    "runner.workers=1",
]


def run_cli(args, cwd, timeout=180):
    env = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
    env.pop("HYDRA_FULL_ERROR", None)
    return subprocess.run([*EMBODIED, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def error_lines(done):
    """stderr less the warnings of plugins that failed to load (not this file's business)."""
    return [line for line in done.stderr.strip().splitlines() if not line.startswith("warning:")]


def refused(done, *words):
    lines = error_lines(done)
    assert done.returncode == 2 and len(lines) == 1, (done.returncode, done.stderr)
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


class Marker:
    """A pickle that, when loaded, creates the file ``path``: what an attacker's checkpoint would do."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (Path.touch, (Path(self.path),))


# --------------------------------------------------------------------------------------- the format
STATE = {
    "generation": 3,
    "best_params": np.arange(5.0),
    "best_fitness": -np.inf,
    "history": [{"best": 1.5}],
    "rng": np.random.default_rng(3).bit_generator.state,
    "ints": np.arange(4, dtype=np.int32),
    "fortran": np.asfortranarray(np.arange(6.0).reshape(2, 3)),
    "scalar": np.float32(2.5),
    "flag": np.bool_(True),
    "tuple": (1, "a", None, 2.0),
    "$odd": {"$array": 7},
    "nan": float("nan"),
    "empty": np.zeros((0, 3)),
    "nested": [[True, False], {"x": [1, 2**80]}],
}


def same(a, b) -> bool:
    """Equal values of equal types (arrays: dtype, shape, order and bytes)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return (
            a.dtype == b.dtype
            and a.shape == b.shape
            and a.flags.f_contiguous == b.flags.f_contiguous
            and a.tobytes() == b.tobytes()
        )
    if isinstance(a, np.generic):
        return a.dtype == b.dtype and a.tobytes() == b.tobytes()
    if isinstance(a, dict):
        return sorted(a) == sorted(b) and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and a != a:
        return b != b
    return a == b


def test_a_state_round_trips_exactly_and_other_objects_are_refused_when_written(tmp_path):
    path = write_checkpoint(tmp_path / "c.npz", STATE, {"seed": 1})
    back = read_checkpoint(path, {"seed": 1})
    assert same(back, STATE) and all(same(back[k], STATE[k]) for k in STATE)
    for bad in (object(), b"bytes", {1: 2}, np.array([object()]), {"f": len}):
        with pytest.raises(TypeError, match="checkpoint"):
            checkpoints.dumps({"x": bad}, {})


def test_a_pickle_is_never_loaded(tmp_path):
    """Before: evolve unpickled ``checkpoints/run<r>.pkl``, which ran the attacker's code."""
    marker = tmp_path / "pwned"
    (tmp_path / "c.npz").write_bytes(pickle.dumps(Marker(marker)))
    with pytest.raises(CheckpointError, match="is a pickle"):
        read_checkpoint(tmp_path / "c.npz")
    assert not marker.exists()
    # a pickle inside the archive (an object array) is not loaded either
    import io

    buffer = io.BytesIO()
    np.savez(
        buffer,
        header=np.frombuffer(b"{}", np.uint8),
        sha256=np.frombuffer(b"0", np.uint8),
        a0=np.array([Marker(marker)], dtype=object),
    )
    (tmp_path / "d.npz").write_bytes(buffer.getvalue())
    with pytest.raises(CheckpointError, match="corrupt checkpoint"):
        read_checkpoint(tmp_path / "d.npz")
    assert not marker.exists()


BINDING = {"seed": 0, "variant": "", "run": 0, "config": "abc", "learner": "ga", "population": 6, "n_params": 32}


@pytest.mark.parametrize(
    "key, other",
    [
        ("seed", 7),
        ("run", 1),
        ("variant", "rbf5"),
        ("config", "def"),
        ("learner", "cmaes"),
        ("population", 8),
        ("n_params", 12),
    ],
)
def test_a_checkpoint_of_another_run_is_refused_naming_the_file_and_what_differs(tmp_path, key, other):
    path = write_checkpoint(tmp_path / "run0.npz", STATE, BINDING)
    with pytest.raises(CheckpointError) as refusal:
        read_checkpoint(path, {**BINDING, key: other})
    message = str(refusal.value)
    assert str(path) in message and key in message and "\n" not in message
    assert same(read_checkpoint(path, BINDING), STATE)


def test_a_changed_byte_is_refused_by_the_checksum(tmp_path):
    """The archive is rebuilt with one array changed and the old digest: the zip is sound, the checksum not."""
    import io

    path = write_checkpoint(tmp_path / "c.npz", STATE, {})
    with np.load(path, allow_pickle=False) as archive:
        members = {name: archive[name] for name in archive.files}
    members["a0"] = members["a0"] + 1
    buffer = io.BytesIO()
    np.savez(buffer, allow_pickle=False, **members)
    path.write_bytes(buffer.getvalue())
    with pytest.raises(CheckpointError, match="checksum"):
        read_checkpoint(path)


def test_stale_temporary_files_are_removed(tmp_path):
    (tmp_path / "v").mkdir()
    stale = [tmp_path / ".run0.pkl.abc123.tmp", tmp_path / "v" / ".run1.npz.x_y.tmp"]
    for path in stale:
        path.write_bytes(b"half")
    kept = tmp_path / "run0.npz"
    kept.write_bytes(b"x")
    assert sorted(checkpoints.clean_stale(tmp_path)) == sorted(stale)
    assert not any(p.exists() for p in stale) and kept.exists()


# ------------------------------------------------------------------------- CMA-ES without pickle
def _graph(obj, path="s", out=None, seen=None):
    """Every leaf reachable from a cma object (but its options, logger and timers), with the aliasing
    (the path first met) of arrays, containers and objects."""
    from plugins.learners.cmaes import NOT_STATE

    out = {} if out is None else out
    seen = {} if seen is None else seen
    kind = type(obj)
    if obj is None or isinstance(obj, (bool, int, float, str, np.generic, range)):
        out[path] = (kind.__name__, repr(obj))
        return out
    if id(obj) in seen:
        out[path] = ("alias", seen[id(obj)])
        return out
    seen[id(obj)] = path
    if isinstance(obj, np.ndarray):
        out[path] = ("array", obj.dtype.str, obj.shape, obj.strides, obj.flags.writeable, obj.tobytes())
        return out
    if kind.__qualname__ in NOT_STATE or path.endswith((".timer", ".inputargs", ".inopts")) or "randn" in path:
        out[path] = ("not state",)
        return out
    if isinstance(obj, dict):
        out[path] = (kind.__qualname__, len(obj))
        for k, v in obj.items():
            _graph(v, f"{path}[{k!r}]", out, seen)
    elif isinstance(obj, (list, tuple)):
        out[path] = (kind.__qualname__, len(obj))
        for i, v in enumerate(obj):
            _graph(v, f"{path}[{i}]", out, seen)
    if kind.__module__.startswith("cma") and hasattr(obj, "__dict__"):
        out[path] = ("object", kind.__qualname__)
        for k, v in vars(obj).items():
            _graph(v, f"{path}.{k}", out, seen)
    elif not isinstance(obj, (dict, list, tuple)):
        out[path] = ("other", kind.__qualname__)
    return out


def _memory(strategy):
    """The pairs of paths of arrays sharing memory (views of one another)."""
    arrays = {p: None for p, leaf in _graph(strategy).items() if leaf[0] == "array"}
    found = {}

    def walk(obj, path, seen):
        if id(obj) in seen:
            return
        seen.add(id(obj))
        if isinstance(obj, np.ndarray):
            found[path] = obj
        elif isinstance(obj, dict):
            for k, v in obj.items():
                walk(v, f"{path}[{k!r}]", seen)
        elif isinstance(obj, (list, tuple)):
            for i, v in enumerate(obj):
                walk(v, f"{path}[{i}]", seen)
        if type(obj).__module__.startswith("cma") and hasattr(obj, "__dict__"):
            for k, v in vars(obj).items():
                walk(v, f"{path}.{k}", seen)

    walk(strategy, "s", set())
    items = [(p, a) for p, a in found.items() if p in arrays]
    return {(p, q) for i, (p, a) in enumerate(items) for q, b in items[i + 1 :] if np.shares_memory(a, b)}


def _same_strategy(a, b, where):
    ga, gb = _graph(a), _graph(b)
    differ = [k for k in sorted(set(ga) | set(gb)) if ga.get(k) != gb.get(k)]
    assert not differ, (where, differ[:8])
    assert _memory(a) == _memory(b), (where, _memory(a) ^ _memory(b))


@pytest.mark.parametrize(
    "n, population, generations", [(3, 8, 12), (32, 50, 14), (2, 4, 30)], ids=["small", "rbf-sized", "mirrored"]
)
def test_a_cmaes_strategy_restored_from_a_checkpoint_is_the_original_one(n, population, generations):
    """Every attribute (values, dtypes, strides, writeable flags; which arrays are one object or views of
    one another) of a strategy restored after generation g equals that of a strategy that ran g
    generations, and continuing gives the same numbers and the same strategy at the end. The third case
    (population 4) samples selective mirrors, whose indices are a ``range``."""
    from plugins.learners.cmaes import CMAES

    task, controller = TargetTask(target=np.linspace(-1, 1, n), noise=0.05), ConstantController(n_outputs=n)
    make = lambda g: CMAES(population=population, generations=g, sigma0=0.5)  # noqa: E731
    saved = []
    whole = make(generations)
    straight = whole.fit(
        task,
        controller,
        np.random.default_rng(1),
        checkpoint=lambda g, lrn: saved.append(checkpoints.dumps(lrn.state_dict(), {})),
    )
    for g in sorted({1, 2, generations // 2, generations - 1}):
        short = make(g)
        short.fit(task, controller, np.random.default_rng(1))
        restored = make(generations)
        restored.load_state_dict(checkpoints.loads(saved[g - 1])[1])
        restored.check_state(n)
        restored.start(controller, np.random.default_rng(0))
        _same_strategy(short._strategy, restored._strategy, ("restored", g))
        resumed = make(generations)
        resumed.load_state_dict(checkpoints.loads(saved[g - 1])[1])
        result = resumed.fit(task, controller, np.random.default_rng(999))
        assert np.array_equal(result.best_params, straight.best_params) and result.history == straight.history, g
        _same_strategy(whole._strategy, resumed._strategy, ("continued", g))


def test_a_tampered_cmaes_state_is_refused_not_obeyed():
    """Data naming a non-data attribute (a method, the options) or another shape is a ValueError, before anything
    of it is written into the strategy's options or functions."""
    from plugins.learners.cmaes import CMAES

    learner = CMAES(population=8, generations=2, sigma0=0.5)
    learner.fit(TargetTask(), ConstantController(), np.random.default_rng(0))
    state = learner.state_dict()
    for name, value in (("integer_centering", 1.0), ("opts", {"dict": [], "id": 99}), ("mean", {"array": 10**6})):
        bad = checkpoints.loads(checkpoints.dumps(state, {}))[1]
        attrs = bad["strategy"]["root"]["attrs"]
        attrs.append([name, value])
        other = CMAES(population=8, generations=2, sigma0=0.5)
        other.load_state_dict(bad)
        with pytest.raises(ValueError, match="learner 'cmaes'"):
            other.check_state(2)
    wrong = CMAES(population=8, generations=2, sigma0=0.5)
    wrong.load_state_dict(state)
    with pytest.raises(ValueError, match="shape"):
        wrong.check_state(5)


# ------------------------------------------------------------------------------ the evolve runner
@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished tiny run (seed 0): its folder, metrics and checkpoint bytes."""
    base = tmp_path_factory.mktemp("finished")
    out = base / "run"
    done = run_cli([*TINY, f"hydra.run.dir={out}"], cwd=base)
    assert done.returncode == 0, done.stderr
    files = {p.name: p.read_bytes() for p in (out / "checkpoints").iterdir()}
    assert sorted(files) == ["run0.npz", "run1.npz"]
    return out, (out / "metrics.json").read_bytes(), files


def copy_of(finished, dest: Path) -> Path:
    """The finished run's folder as an interrupted one (no metrics, status INTERRUPTED) at ``dest``."""
    import shutil

    shutil.copytree(finished[0], dest, ignore=shutil.ignore_patterns(".lock"))
    (dest / "metrics.json").unlink()
    return dest


def test_another_seed_into_a_run_folder_is_refused_and_nothing_is_changed(finished, tmp_path):
    """Before: seed 7 continued seed 0's learning in its folder and reported it as seed 7's."""
    out = copy_of(finished, tmp_path / "run")
    manifest = (out / "manifest.json").read_bytes()
    done = run_cli([*TINY, "seed=7", f"hydra.run.dir={out}"], cwd=tmp_path)
    refused(done, f"{out} holds a run of another config")  # the folder, before anything is written
    assert (out / "manifest.json").read_bytes() == manifest
    shutil.rmtree(out / ".hydra")  # a folder whose record is gone: the checkpoints still know their run
    done = run_cli([*TINY, "seed=7", f"hydra.run.dir={out}"], cwd=tmp_path)
    line = refused(done, str(out / "checkpoints" / "run0.npz"), "belongs to another run", "seed is 0, this run's 7")
    assert "Traceback" not in done.stderr, line
    assert {p.name: p.read_bytes() for p in (out / "checkpoints").iterdir()} == finished[2]
    assert not (out / "metrics.json").exists()
    # the run's own config still continues it, to the same metrics
    again = run_cli([*TINY, f"hydra.run.dir={out}"], cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert (out / "metrics.json").read_bytes() == finished[1]


def test_another_config_into_a_run_folder_is_refused(finished, tmp_path):
    out = copy_of(finished, tmp_path / "run")
    args = [*[a for a in TINY if not a.startswith("task.steps")], "task.steps=61", f"hydra.run.dir={out}"]
    refused(run_cli(args, cwd=tmp_path), f"{out} holds a run of another config")
    shutil.rmtree(out / ".hydra")
    refused(run_cli(args, cwd=tmp_path), str(out / "checkpoints" / "run0.npz"), "another config")


def test_a_checkpoint_copied_over_another_runs_is_refused(finished, tmp_path):
    """Before: run1's checkpoint as run0's was accepted (both runs then ended alike: std 0)."""
    out = copy_of(finished, tmp_path / "run")
    (out / "checkpoints" / "run0.npz").write_bytes(finished[2]["run1.npz"])
    done = run_cli([*TINY, f"hydra.run.dir={out}"], cwd=tmp_path)
    refused(done, str(out / "checkpoints" / "run0.npz"), "its run is 1, this run's 0")


def test_a_crafted_pickle_checkpoint_runs_no_code(tmp_path):
    """Before: ``checkpoints/run0.pkl`` was unpickled on start (on ``embodied resume``): code ran."""
    marker = tmp_path / "pwned"
    for name in ("run0.pkl", "run0.npz"):
        out = tmp_path / name.replace(".", "_")
        (out / "checkpoints").mkdir(parents=True)
        (out / "checkpoints" / name).write_bytes(pickle.dumps(Marker(marker)))
        done = run_cli([*TINY, f"hydra.run.dir={out}"], cwd=tmp_path)
        refused(done, str(out / "checkpoints" / name), "pickle")
        assert not marker.exists()


def test_a_checkpoint_of_the_wrong_shape_is_one_line_naming_the_file(finished, tmp_path):
    """Bound to this run but holding a state of another size (written by hand): before, a ValueError and
    exit 1 from inside the fit, not naming the file."""
    out = copy_of(finished, tmp_path / "run")
    path = out / "checkpoints" / "run1.npz"
    binding, state = checkpoints.loads(path.read_bytes())
    state["best_params"] = state["best_params"][:-2]
    write_checkpoint(path, state, binding)
    done = run_cli([*TINY, f"hydra.run.dir={out}"], cwd=tmp_path)
    refused(done, str(path), "shape")


def test_a_variant_label_cannot_lead_out_of_the_run_folder(tmp_path):
    """Before: a ``runner.controllers`` key ``../../x`` wrote best_params.npy and a checkpoint two folders up."""
    out = tmp_path / "a" / "b" / "run"
    for key in ("controllers", "learners"):
        node = "{plugin: rbf, units: 3}" if key == "controllers" else "{plugin: ga, population: 6, generations: 2}"
        done = run_cli([*TINY, f"+runner.{key}={{../../x: {node}}}", f"hydra.run.dir={out}"], cwd=tmp_path)
        refused(done, f"runner.{key}", "'../../x'")
    assert not (tmp_path / "a" / "x").exists() and not (tmp_path / "a" / "b" / "x").exists()
    assert not (out / "checkpoints").exists()


def test_stale_temporary_checkpoint_files_are_removed_on_start(finished, tmp_path):
    """Before: ``.run0.pkl.<random>.tmp`` files left by a kill during a write stayed for ever."""
    out = copy_of(finished, tmp_path / "run")
    stale = [out / "checkpoints" / ".run0.npz.k1ll3d.tmp", out / "checkpoints" / ".run1.pkl.abcdef.tmp"]
    for path in stale:
        path.write_bytes(b"PK\x03\x04half a write")
    done = run_cli([*TINY, f"hydra.run.dir={out}"], cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert not any(p.exists() for p in stale) and (out / "metrics.json").read_bytes() == finished[1]


# ------------------------------------------------------------------------------------------ fuzz
def _mutations(data: bytes, other: bytes, rng: random.Random, n: int):
    """``n`` damaged versions of checkpoint ``data``: truncations, bit flips, bytes replaced, inserted or
    removed, ``other`` (another run's checkpoint) spliced in, foreign files."""
    foreign = [
        b"",
        b"\x00" * 64,
        b"not a checkpoint",
        b"PK\x03\x04" + bytes(60),
        json.dumps({"state": 1}).encode(),
        pickle.dumps({"state": {"generation": 3}}),
        np.lib.format.magic(1, 0) + b"{'descr': '<f8'}",
    ]
    for _ in range(n):
        kind = rng.randrange(7)
        if kind == 0:
            yield "truncated", data[: rng.randrange(len(data))]
        elif kind in (1, 2):
            i = rng.randrange(len(data))
            yield "bit flipped", data[:i] + bytes([data[i] ^ (1 << rng.randrange(8))]) + data[i + 1 :]
        elif kind == 3:
            i, j = sorted(rng.sample(range(len(data)), 2))
            yield "bytes removed", data[:i] + data[j:]
        elif kind == 4:
            i = rng.randrange(len(data))
            yield "bytes inserted", data[:i] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 8))) + data[i:]
        elif kind == 5:
            i = rng.randrange(min(len(data), len(other)))
            yield "spliced", data[:i] + other[i:]
        else:
            yield "foreign", rng.choice(foreign)


def test_fuzz_damaged_checkpoints_are_refused_in_one_line_or_read_identically(finished, tmp_path):
    """400 damaged copies of a real checkpoint, read as the evolve runner reads them (bound to run 0, loaded
    into a fresh learner and checked): each is a one-line ``UserError`` naming the file, or the very
    state of the undamaged file; never another state."""
    import dataclasses

    from framework.errors import UserError
    from plugins.learners.ga import GAConfig, GeneticAlgorithm
    from plugins.runners.evolve import Evolve

    data, other = finished[2]["run0.npz"], finished[2]["run1.npz"]
    binding, original = checkpoints.loads(data)
    settings = {**dataclasses.asdict(GAConfig()), "population": 6, "generations": 3}
    rng = random.Random(21)
    outcomes = {}
    path = tmp_path / "run0.npz"
    for kind, damaged in _mutations(data, other, rng, 400):
        path.write_bytes(damaged)
        try:
            state = Evolve.load_checkpoint(path, binding, GeneticAlgorithm(**settings), binding["n_params"])
        except UserError as error:
            message = str(error)
            assert str(path) in message and "\n" not in message, (kind, message)
            outcomes[kind, "refused"] = outcomes.get((kind, "refused"), 0) + 1
            continue
        assert same(state, original), kind
        outcomes[kind, "identical"] = outcomes.get((kind, "identical"), 0) + 1
    assert sum(v for (k, o), v in outcomes.items() if o == "refused") > 250, outcomes


@pytest.mark.campaign
def test_fuzz_run_folders_end_in_a_clean_refusal_or_the_same_metrics(finished, tmp_path):
    """Damaged or foreign files in a run folder's checkpoints, through the ``embodied`` command: exit 2 with one
    line, or metrics.json byte-identical to the undamaged run's."""
    rng = random.Random(14)
    data = finished[2]
    cases = {
        "truncated": {"run1.npz": data["run1.npz"][: len(data["run1.npz"]) // 2]},
        "bit flip": {
            "run0.npz": next(
                m for k, m in _mutations(data["run0.npz"], data["run1.npz"], rng, 50) if k == "bit flipped"
            )
        },
        "swapped": {"run0.npz": data["run1.npz"], "run1.npz": data["run0.npz"]},
        "foreign bytes": {"run0.npz": os.urandom(300)},
        "a folder in its place": {"run1.npz": None},
        "unrelated files beside": {"notes.txt": b"mine", "run7.npz": data["run0.npz"], ".half.tmp": b"x"},
    }
    for name, files in cases.items():
        out = copy_of(finished, tmp_path / name.replace(" ", "_"))
        for file, content in files.items():
            target = out / "checkpoints" / file
            if content is None:
                target.unlink()
                target.mkdir()
            else:
                target.write_bytes(content)
        done = run_cli([*TINY, f"hydra.run.dir={out}"], cwd=tmp_path)
        if done.returncode == 0:
            assert (out / "metrics.json").read_bytes() == finished[1], name
            assert name in ("bit flip", "unrelated files beside"), name
        else:
            refused(done, str(out / "checkpoints"))
            assert name != "unrelated files beside", done.stderr


@pytest.mark.campaign
def test_a_killed_cmaes_run_resumes_to_the_metrics_of_an_uninterrupted_one(tmp_path):
    """CMA-ES through the command: SIGKILL once run 0 has checkpointed, the same command again."""
    from tests.learning.test_evolve import start_and_kill

    args = [a for a in TINY if not a.startswith(("learner.", "task.steps"))]
    args += ["learner=cmaes", "learner.population=6", "learner.generations=60", "task.steps=100"]
    whole = tmp_path / "whole"
    assert run_cli([*args, f"hydra.run.dir={whole}"], cwd=tmp_path).returncode == 0
    cut = tmp_path / "cut"
    start_and_kill(args, cut, signal.SIGKILL)
    assert not (cut / "metrics.json").exists()
    again = run_cli([*args, f"hydra.run.dir={cut}"], cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert (cut / "metrics.json").read_bytes() == (whole / "metrics.json").read_bytes()


def test_the_config_hash_ignores_what_does_not_change_the_numbers_and_sees_what_does():
    from omegaconf import OmegaConf

    base = {"seed": 0, "runner": {"workers": 2, "figure": True}, "report": False, "tracker": None}
    onlookers = {**base, "runner": {"workers": "ray", "figure": False}, "report": True, "tracker": {"plugin": "mlflow"}}
    assert checkpoints.config_hash(OmegaConf.create(base)) == checkpoints.config_hash(OmegaConf.create(onlookers))
    assert checkpoints.config_hash(OmegaConf.create(base)) != checkpoints.config_hash(
        OmegaConf.create({**base, "seed": 1})
    )
