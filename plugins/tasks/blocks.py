"""Compiled blocks: many steps of a task's episodes in one compiled call, composed from the kernels of
the parts the task is given (``framework.interfaces.Kernel``), as batched simulators compose pure step
functions.

Each built-in part owns one compiled kernel, which its numpy-facing method calls too, so a block and
the per-step path (``SensorimotorLoop.step`` and the task's ``reward``) compute the same numbers with
the same code. A block step is what a per-step step does, in its order:

1. every sensor of ``loop.names`` (a ``Compiled`` one whose kernel has ``rays`` or a ``query`` the world
   answers): the world's ray kernel, then ``sensor(distances[M], noise[M], out[M], *state)`` in
   (episode, robot, ray group) order, as ``read`` calls it; or the world's query kernel, then
   ``sensor(*its arrays, noise[M], out[M], *state)``;
2. the loop's glue as ``SensorimotorLoop.observe`` does it: the inputs' columns, ``normalise``, the
   proximity term (``closest / high`` in the readings' float32), then every preprocessing stage
   ``stage(values[N, n], out[N, size], *state)`` and the ``extra`` columns;
3. ``controller(params, obs, out, *state)``;
4. the drive as ``SensorimotorLoop.drive``: finite outputs, times the limit, every motor stage, the
   robot's ``wheels(commands, noise, speeds, *state)``, the ``moving`` mask, the world's step kernel;
5. ``reward(sent[B, R, 2], proximity[B, R], crashed[B, R], x, y, out[B], *state)`` (the task's
   ``reward_kernel``) and ``plugins.tasks.kernels.account``, as ``EpisodeTask.run`` sums them.

Random numbers: a kernel's ``draws`` for ``T`` steps at once are the draws of ``T`` steps one after
another (a stream: ``plugins.noise``), so the blocks draw each part's numbers a block ahead, from the
same streams, on a second thread while the block before runs. Commands that fail the checks
stop the block at that step and raise the per-step path's error.

The block function is generated source (one module per combination of kernels and of the loop's
shape), written under numba's cache directory and compiled with ``cache=True``: specialised once per
combination and cached across processes. Its file name holds a hash of the source files of the kernels
it calls, so an edit of any of them compiles a new block instead of loading a stale one.

``compose`` says why a combination runs per step: the first part without a kernel, named.
"""

from __future__ import annotations

import concurrent.futures
import functools
import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from framework.interfaces import Compiled, CompiledWorld
from plugins.tasks.kernels import account
from plugins.tasks.loop import SensorimotorLoop, checked

COMPILED, PER_STEP = "compiled blocks", "per step"
BLOCK_DRAWS = 1 << 17  # random numbers drawn per block and part, at most (1 MiB)


@dataclass(frozen=True)
class Blocks:
    """One composition's compiled block function and what its calls take."""

    function: object
    sensors: list[tuple[str, Compiled]]
    stages: list[Compiled]
    motors: list[Compiled]


def compose(loop: SensorimotorLoop, task, world, controller, episode: dict) -> tuple[Blocks | None, str]:
    """``(blocks, path)``: the compiled blocks of this (loop, task, world, controller), or None and
    ``"per step (<the part without a kernel>)"``."""
    why = _without_kernel(loop, task, world, controller, episode)
    if why:
        return None, f"{PER_STEP} ({why})"
    sensors = [(name, loop.robot.sensors[name]) for name in loop.names]
    kernels = {
        "queries": [_query(sensor.kernel(), world)[0].function for _, sensor in sensors],
        "sensors": [sensor.kernel().function for _, sensor in sensors],
        "stages": [stage.kernel().function for stage in loop.preprocess],
        "controller": controller.kernel().function,
        "motors": [stage.kernel().function for stage in loop.postprocess],
        "robot": loop.robot.kernel().function,
        "move": world.step_kernel()[0].function,
        "reward": task.reward_kernel(world, episode).function,
    }
    kinds = tuple("rays" if sensor.kernel().rays is not None else "query" for _, sensor in sensors)
    shape = (kinds, len(loop.preprocess), len(loop.postprocess), bool(loop.extra_inputs))
    function = _block_function(tuple(_name(f) for f in _flatten(kernels)), shape)
    return Blocks(function, sensors, list(loop.preprocess), list(loop.postprocess)), COMPILED


def _without_kernel(loop, task, world, controller, episode) -> str:
    """The first part of this composition without a kernel ('' when every part has one)."""
    if not isinstance(world, CompiledWorld):
        return f"world {type(world).__name__} has no compiled step"
    for name in loop.names:
        sensor = loop.robot.sensors[name]
        kernel = sensor.kernel() if isinstance(sensor, Compiled) else None
        if kernel is None:
            return f"sensor '{name}' ({type(sensor).__name__}) has no kernel"
        if kernel.rays is None and (kernel.query is None or kernel.query(world) is None):
            return f"sensor '{name}' ({type(sensor).__name__}): world {type(world).__name__} has no query for it"
    for label, stages in (("preprocess", loop.preprocess), ("postprocess", loop.postprocess)):
        for i, stage in enumerate(stages):
            if not isinstance(stage, Compiled) or stage.kernel() is None:
                return f"{loop.where}.{label}[{i}] ({type(stage).__name__}) has no kernel"
    if not isinstance(controller, Compiled) or controller.kernel() is None:
        return f"controller {type(controller).__name__} has no kernel"
    if not isinstance(loop.robot, Compiled) or loop.robot.kernel() is None:
        return f"robot {type(loop.robot).__name__} has no kernel"
    if task.reward_kernel(world, episode) is None:
        return f"task '{task.name}' has no compiled reward"
    if loop.proximity is None:
        return "no proximity sensor"
    kernels = [loop.robot.sensors[name].kernel() for name in loop.names] + [loop.robot.kernel()]
    sources = [id(kernel.source) for kernel in kernels if kernel.draws is not None]
    if len(set(sources)) != len(sources):  # a block draws each part's numbers apart, a step interleaves them
        return "two parts draw from one stream"
    return ""


def _query(kernel, world) -> tuple:
    """``(the world's query kernel, what it fills)`` of a sensor's kernel: the ray cast's distances
    ``[K, R * B]`` for a sensor with ``rays``, else the arrays of its ``query``."""
    if kernel.rays is not None:
        return world.ray_kernel(*kernel.rays)
    return kernel.query(world)


def _flatten(kernels: dict) -> list:
    return [f for value in kernels.values() for f in (value if isinstance(value, list) else [value])]


def _name(function) -> tuple[str, str]:
    """``(module, name)`` of a module-level numba function."""
    py = function.py_func
    return py.__module__, py.__name__


# ------------------------------------------------------------------------------------ the generated code
def _source(names: tuple[tuple[str, str], ...], shape: tuple[tuple[str, ...], int, int, bool]) -> str:
    """The block function's module for kernels ``names`` (the world's query per sensor, sensors, stages,
    controller, motor stages, robot, world step, reward) and ``shape`` (each sensor's kind, "rays" or
    "query"; stages, motor stages, extra)."""
    kinds, n_stages, n_motors, extra = shape
    n_sensors = len(kinds)
    order = (
        [f"query_{s}" for s in range(n_sensors)]
        + [f"sensor_{s}" for s in range(n_sensors)]
        + [f"stage_{i}" for i in range(n_stages)]
        + ["controller"]
        + [f"motor_{i}" for i in range(n_motors)]
        + ["wheels", "move", "reward"]
    )
    lines = [
        "# Generated by plugins/tasks/blocks.py: one composition's compiled block (see that module).",
        "import numpy as np",
        "from numba import njit",
        "from plugins.tasks.kernels import account",
    ]
    lines += [f"from {module} import {name} as {alias}" for (module, name), alias in zip(names, order)]
    body = [
        "",
        "",
        '@njit(cache=True, nogil=True, error_model="numpy")',
        "def block(n_steps, B, R, sensors, noise, glue, stages, control, motors, motor_noise, robot, world, task, sums):",
        "    N = B * R",
        "    raw, inputs, scale, lo, hi, high, proximity, extra = glue",
        "    params, out, cstate = control",
        "    limit, commands, sent, speeds, crashed, moving, motor_states = motors",
        "    left, right, x, y, flags, move_state = world",
        "    value, stop_on_crash, alive, total, crash_steps = sums",
        "    for t in range(n_steps):",
    ]
    for s, kind in enumerate(kinds):
        if kind == "rays":
            body += [
                f"        rays, dist, K, col, d, v, state = sensors[{s}]",
                f"        query_{s}(*rays)",
                "        for b in range(B):",
                "            for r in range(R):",
                "                for k in range(K):",
                "                    d[(b * R + r) * K + k] = dist[k, r * B + b]",
                f"        sensor_{s}(d, noise[{s}][t], v, *state)",
            ]
        else:
            body += [
                f"        query, arrays, K, col, v, state = sensors[{s}]",
                f"        query_{s}(*query)",
                f"        sensor_{s}(*arrays, noise[{s}][t], v, *state)",
            ]
        body += [
            "        for row in range(N):",
            "            for k in range(K):",
            "                raw[row, col + k] = v[row * K + k]",
        ]
    body += [
        "        first = stages[0][0]",
        "        for b in range(B):",
        "            for r in range(R):",
        "                row = b * R + r",
        "                for c in range(inputs.shape[0]):",
        "                    first[row, c] = raw[row, inputs[c]] * scale[c] if scale.shape[0] else raw[row, inputs[c]]",
        "                closest = raw[row, lo]",
        "                for c in range(lo + 1, hi):",
        "                    closest = max(closest, raw[row, c])",
        "                proximity[b, r] = min(max(closest / high, np.float32(0.0)), np.float32(1.0))",
    ]
    for i in range(n_stages):
        body.append(f"        stage_{i}(stages[{i}][0], stages[{i + 1}][0], *stages[{i}][1])")
    last = f"stages[{n_stages}][0]"
    if extra:
        body += [
            f"        obs = stages[{n_stages + 1}][0]",
            "        for row in range(N):",
            f"            for c in range({last}.shape[1]):",
            f"                obs[row, c] = {last}[row, c]",
            "            for e in range(extra.shape[1]):",
            f"                obs[row, {last}.shape[1] + e] = extra[row, e]",
        ]
        last = "obs"
    body += [
        f"        controller(params, {last}, out, *cstate)",
        "        for row in range(N):",
        "            for s in range(2):",
        "                if not np.isfinite(out[row, s]):",
        "                    return t, 1",
        "                commands[0][row, s] = out[row, s] * limit",
    ]
    for i in range(n_motors):
        body.append(f"        motor_{i}(commands[{i}], commands[{i + 1}], *motor_states[{i}])")
    body += [
        f"        status = wheels(commands[{n_motors}], motor_noise[t], speeds, *robot)",
        "        if status:",
        "            return t, 2",
        "        for b in range(B):",
        "            for r in range(R):",
        "                row = b * R + r",
        "                for s in range(2):",
        f"                    sent[b, r, s] = min(max(commands[{n_motors}][row, s] / limit, -1.0), 1.0)",
        "                l, rr = speeds[row, 0], speeds[row, 1]",
        "                if moving.shape[0]:",
        "                    l, rr = l * np.float64(moving[b]), rr * np.float64(moving[b])",
        "                left[r * B + b] = np.float32(l)",
        "                right[r * B + b] = np.float32(rr)",
        "        move(*move_state)",
        "        for b in range(B):",
        "            for r in range(R):",
        "                crashed[b, r] = flags[r * B + b]",
        "        reward(sent, proximity, crashed, x, y, value, *task)",
        "        account(value, crashed, stop_on_crash, alive, total, crash_steps)",
        "    return n_steps, 0",
        "",
    ]
    return "\n".join(lines + body)


def _cache_dir() -> Path:
    """Where the generated modules live: numba's cache directory, else beside this module's bytecode,
    else (a read-only install) the temporary directory."""
    root = os.environ.get("NUMBA_CACHE_DIR")
    folder = Path(root) / "embodied-blocks" if root else Path(__file__).resolve().parent / "__pycache__" / "blocks"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        folder = Path(tempfile.gettempdir()) / f"embodied-blocks-{os.getuid()}"
        folder.mkdir(exist_ok=True)
    return folder


@functools.cache
def _block_function(names: tuple[tuple[str, str], ...], shape: tuple[tuple[str, ...], int, int, bool]):
    """The compiled block for this combination (generated and imported once per process)."""
    source = _source(names, shape)
    digest = hashlib.sha256(source.encode())
    for module in sorted({module for module, _ in names} | {account.py_func.__module__}):
        digest.update(Path(inspect.getfile(sys.modules[module])).read_bytes())
    name = f"block_{digest.hexdigest()[:20]}"
    path = _cache_dir() / f"{name}.py"
    if not path.exists():  # an unchanged file keeps numba's cache of it valid
        partial = path.with_suffix(f".{os.getpid()}.tmp")
        partial.write_text(source)
        partial.replace(path)
    spec = importlib.util.spec_from_file_location(f"embodied_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # numba's cache finds the function's module by name
    spec.loader.exec_module(module)
    return module.block


# ------------------------------------------------------------------------------------------ running
@functools.cache
def _drawing_thread() -> concurrent.futures.ThreadPoolExecutor:
    """The one thread that draws the blocks' random numbers a block ahead."""
    return concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="block-draws")


# a forked worker process (``framework.workers``) has no copy of the parent's thread: it starts its own
os.register_at_fork(after_in_child=_drawing_thread.cache_clear)


def run_blocks(blocks: Blocks, loop, task, world, controller, episode, steps, moving, extra, total, crash_steps):
    """``steps`` steps of ``task.run``'s episodes in compiled blocks, their rewards added to ``total``
    and their crash steps to ``crash_steps`` as ``run`` adds them (``moving``: ``run``'s alive mask
    with ``stop_on_crash``, else None)."""
    B, R = world.n_envs, world.n_robots
    N = B * R
    sensors, noisy = [], []
    for name, sensor in blocks.sensors:
        kernel = sensor.kernel()
        query, filled = _query(kernel, world)
        column = loop.columns[name]
        K = filled.shape[0] if kernel.rays is not None else column.stop - column.start
        if kernel.rays is not None:
            sensors.append((query.state, filled, K, column.start, np.zeros(N * K, np.float32)))
        else:
            sensors.append((query.state, filled, K, column.start))
        sensors[-1] += (np.zeros(N * K, np.float32), kernel.state)
        noisy.append((kernel, N * K))
    robot_kernel = loop.robot.kernel()
    parts = [*noisy, (robot_kernel, 2 * N)]
    raw = np.zeros((N, loop.robot.channels(loop.names)), np.float32)
    inputs = np.concatenate([np.arange(loop.columns[n].start, loop.columns[n].stop) for n in loop.inputs])
    scale = np.asarray(loop.input_scale if loop.normalise else np.zeros(0), dtype=np.float64)
    columns = loop.columns[loop.proximity]
    extra_rows = np.zeros((N, 0)) if extra is None else np.ascontiguousarray(extra, dtype=np.float64).reshape(N, -1)
    proximity = np.zeros((B, R), np.float32)
    glue = (raw, inputs, scale, columns.start, columns.stop, np.float32(loop.proximity_high), proximity, extra_rows)
    stages = tuple((np.zeros((N, size)), stage.kernel().state) for size, stage in zip(loop.sizes, blocks.stages))
    stages += ((np.zeros((N, loop.sizes[-1])), ()),)
    if loop.extra_inputs:
        stages += ((np.zeros((N, loop.n_inputs)), ()),)
    out = np.zeros((N, 2))
    control = (controller.params, out, controller.kernel().state)
    commands = tuple(np.zeros((N, 2)) for _ in range(len(blocks.motors) + 1))
    sent, speeds, crashed = np.zeros((B, R, 2)), np.zeros((N, 2)), np.zeros((B, R), dtype=np.bool_)
    mask = np.zeros(0, dtype=np.bool_) if moving is None else moving
    motors = (loop.limit, commands, sent, speeds, crashed, mask, tuple(m.kernel().state for m in blocks.motors))
    move, left, right = world.step_kernel()
    x, y, _, flags = world.flat_state()
    reward = task.reward_kernel(world, episode)
    sums = (np.zeros(B), moving is not None, mask if moving is not None else np.ones(B, np.bool_), total, crash_steps)
    chunk = max(1, BLOCK_DRAWS // max(n for _, n in parts))
    sizes = [min(chunk, steps - done) for done in range(0, steps, chunk)]

    def draw(k: int) -> tuple:
        """``k`` steps' random numbers of every part (an empty row per step where it draws none)."""
        return tuple(kernel.draws((k, n)) if kernel.draws is not None else np.zeros((k, 0)) for kernel, n in parts)

    who = f"controller {type(controller).__name__}"
    drawn = _drawing_thread().submit(draw, sizes[0])
    for i, k in enumerate(sizes):
        draws = drawn.result()
        if i + 1 < len(sizes):
            drawn = _drawing_thread().submit(draw, sizes[i + 1])
        ran, status = blocks.function(
            k,
            B,
            R,
            tuple(sensors),
            draws[:-1],
            glue,
            stages,
            control,
            motors,
            draws[-1],
            robot_kernel.state,
            (left, right, x, y, flags, move.state),
            reward.state,
            sums,
        )
        if status:
            if i + 1 < len(sizes):
                drawn.result()
            if status == 1:
                checked(out.copy(), (N, 2), who, "wheel commands")  # raises as SensorimotorLoop.drive
            final = commands[-1].reshape(B, R, 2).copy()
            loop.robot.refuse(final, robot_status(final, loop.robot), f" from {who}")
            raise RuntimeError("compiled blocks: commands refused that the robot takes")


def robot_status(commands: np.ndarray, robot) -> int:
    """The status the robot's kernel gives ``commands`` (for its error message)."""
    kernel = robot.kernel()
    flat = np.ascontiguousarray(commands.reshape(-1, 2))
    return kernel.function(flat, np.zeros(0), np.empty(flat.shape), *kernel.state)
