"""CMA-ES (Hansen's covariance matrix adaptation evolution strategy) as a ``Learner``, through the
``cma`` package's ask/tell interface.

Each generation ``ask`` samples ``population`` vectors from ``N(mean, sigma^2 C)``, the task evaluates
them in one ``task.evaluate``, and ``tell`` updates mean, step size and covariance from the ranking.
The search starts at ``controller.initial_params()`` with step size ``sigma0``. Fitness is maximised
and ``cma`` minimises, so it is told the negated fitness. ``cma``'s own termination criteria are not
consulted: a fit lasts ``generations`` generations, as the GA's does, so that budgets compare.

Determinism: ``cma`` draws its normal samples with ``np.random.randn`` (numpy's global state) unless
its option ``randn`` names another function, and it reseeds the global state at construction unless
``randn`` is replaced or ``seed`` is NaN. Here ``randn`` is a ``GeneratorNormal`` that draws from
``fit``'s generator (the one also handed to ``task.evaluate``) and ``seed`` is NaN (else ``cma`` warns
that the seed goes unused), so a fit neither reads nor changes ``np.random``'s global state, and all
its randomness is one stream, continued exactly after a restore. (Seeding and restoring the global
state around every ``ask`` would work too, but is not thread-safe and adds a second stream to
checkpoint.)

``state_dict()`` (``plugins.learners.generational``) adds ``strategy`` (None before the first
generation): the ``cma.CMAEvolutionStrategy``'s state as plain data, no pickle (``strategy_state``):
every attribute holding numbers, arrays or containers of them, of the strategy and of each ``cma``
object it holds (sampler, step-size adaptation, best solution, ...), which is mean, step size,
covariance and its eigen-decomposition, evolution paths and every counter; which arrays are one and the
same object or views of one another (``C`` is ``sm.C``; ``dC`` is a view of its diagonal) is kept too.
Restoring (``restore_strategy``) builds a fresh strategy with the same options and writes that data
into it: it never creates an object or calls anything the data names, and refuses data that does not
fit the fresh strategy (another dimension, another class, an attribute that is not data). Left out are
the options (fixed by ``new_strategy`` and the controller; strings there are evaluated by ``cma``, so
they are never taken from a file), the logger and the wall-clock timers (started anew), none of which
changes a number. A restored strategy continues bit for bit (``tests/core/test_checkpoints.py`` compares every
attribute of a restored strategy with the original's, generation after generation); a checkpoint
restores with the ``cma`` version it was written with.
``cma`` is imported when a strategy is first made (it takes seconds, and every ``embodied`` start
loads this module to register the learner).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.interfaces import Controller, Task
from framework.schema import bounded
from plugins.learners.generational import GenerationalLearner


@dataclass
class CMAESConfig:
    # The GA's population (50) and generations (200): the same number of generations is then the same
    # number of evaluations, so curves and results compare generation by generation. 50 is well above
    # cma's default popsize for the RBF controller's 32 parameters (4 + 3 ln 32 = 14), which also
    # averages out more of the noise in the fitness.
    population: int = bounded(50, ge=2)  # CMA-ES ranks its samples: at least two
    generations: int = bounded(200, ge=1)
    # Initial step size, the half-width of the GA's initial range (init_scale 1.0). Motor commands are
    # quantised, so small weights leave the robot standing still: on obstacle_avoidance (RBF, 32
    # parameters, 100-800 steps, 120-1000 evaluations, 3-5 seeds) 1.0 found controllers about as good
    # as 0.5 did or better at every budget tried.
    sigma0: float = bounded(1.0, gt=0, lt=math.inf)


class GeneratorNormal:
    """``cma``'s ``randn`` option: ``randn(lam, n)`` standard normals from ``generator`` (attached by
    ``CMAES.start``; the learner keeps that generator's state itself)."""

    def __init__(self):
        self.generator: np.random.Generator | None = None

    def __call__(self, *shape: int) -> np.ndarray:
        if self.generator is None:
            raise RuntimeError("learner 'cmaes': the strategy sampled before a generator was attached")
        return self.generator.standard_normal(shape)


class CMAES(GenerationalLearner):
    """CMA-ES through ``cma``'s ask/tell; parameters in ``CMAESConfig``; the ``fit`` contract of
    ``plugins.learners.generational``."""

    name = "cmaes"

    def __init__(
        self,
        *,
        population: int,
        generations: int,
        sigma0: float,
        rng: np.random.Generator | None = None,
        checkpoint: Callable[[int, CMAES], None] | None = None,
    ):
        self.population, self.generations, self.sigma0 = int(population), int(generations), float(sigma0)
        self._strategy: Any = None
        self._solutions: list | None = None
        super().__init__(rng, checkpoint)

    def extra_state(self) -> dict[str, Any]:
        return {"strategy": None}

    def new_strategy(self, start: np.ndarray):
        """A ``cma.CMAEvolutionStrategy`` at ``start`` with ``sigma0``, sampling through a
        ``GeneratorNormal``, silent and writing no files."""
        import cma

        options = {
            "popsize": self.population,
            "randn": GeneratorNormal(),
            "seed": math.nan,
            "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0,
        }
        return cma.CMAEvolutionStrategy(start, self.sigma0, options)

    def start(self, controller: Controller, rng: np.random.Generator, task: Task | None = None) -> None:
        n, saved = int(controller.n_params), self.state["strategy"]
        strategy = self.new_strategy(np.asarray(controller.initial_params(), dtype=float).reshape(n))
        if saved is not None:
            restore_strategy(strategy, saved, self.population)
        strategy.opts["randn"].generator = rng
        self._strategy = strategy

    def check_state(self, n_params: int) -> None:
        super().check_state(n_params)
        if self.state["strategy"] is not None:
            restore_strategy(self.new_strategy(np.zeros(int(n_params))), self.state["strategy"], self.population)

    def propose(self, rng: np.random.Generator) -> np.ndarray:
        self._solutions = self._strategy.ask()
        return np.array(self._solutions, dtype=float)

    def learn(self, population: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        self._strategy.tell(self._solutions, (-fitness).tolist())
        self.state["strategy"] = strategy_state(self._strategy)


# ------------------------------------------------------------------------- the strategy as plain data
# ``cma`` classes whose objects are not state: the options (fixed by ``new_strategy``; ``cma`` evaluates
# option strings, so they are never written from a file), the logger and the wall-clock timers.
NOT_STATE = frozenset({"CMAOptions", "CMADataLogger", "ElapsedWCTime"})
ARRAY_KINDS = "biufc"
STATE_VERSION = 1


def _is_object(value: Any) -> bool:
    """A ``cma`` object whose attributes are part of the state."""
    kind = type(value)
    return (
        kind.__module__.split(".")[0] == "cma"
        and hasattr(value, "__dict__")
        and not isinstance(value, type)
        and kind.__qualname__ not in NOT_STATE
    )


def _is_data(value: Any) -> bool:
    """Numbers, numeric arrays and exact lists, tuples and dicts of them (what is written and restored)."""
    if value is None or type(value) in (bool, int, float, range):
        return True
    if isinstance(value, (np.ndarray, np.generic)):
        return value.dtype.kind in ARRAY_KINDS and value.dtype.fields is None
    if type(value) in (list, tuple):
        return all(_is_data(v) for v in value)
    if type(value) is dict:  # keys may be strings too (never values: cma evaluates strings of its options)
        return all((type(k) is str or _is_data(k)) and _is_data(v) for k, v in value.items())
    return False


def _root(array: np.ndarray) -> np.ndarray:
    while isinstance(array.base, np.ndarray):
        array = array.base
    return array


def _address(array: np.ndarray) -> int:
    return int(array.__array_interface__["data"][0])


def strategy_state(strategy: Any) -> dict[str, Any]:
    """``strategy``'s state as plain data (str-keyed dicts, lists, numbers, numeric arrays): a tree of
    ``{"object": class, "id", "attrs": [[name, node], ...], "items"?}`` nodes for ``cma`` objects, data
    nodes (numbers; ``{"numpy": 0-d array}``, ``{"array": i}``, ``{"range": [start, stop, step]}``,
    ``{"list"|"tuple": [...], "id"}``, ``{"dict": [[key, value], ...], "id"}``, keys strings or data) and ``{"ref": id}`` for a container or object met before;
    ``arrays[i]`` is ``{"data", "writeable"}`` or, for arrays sharing memory, ``{"block", "offset", "shape",
    "strides", "dtype", "writeable"}`` into ``blocks[block]`` (a ``uint8`` copy of their common memory)."""
    ids: dict[int, int] = {}  # id(container or object) -> its ordinal
    array_index: dict[int, int] = {}  # id(array) -> its index in ``found``
    found: list[np.ndarray] = []

    def data(value):
        if value is None or type(value) in (bool, int, float, str):
            return value
        if type(value) is range:
            return {"range": [value.start, value.stop, value.step]}
        if isinstance(value, np.generic):
            return {"numpy": np.asarray(value)}
        if isinstance(value, np.ndarray):
            if id(value) not in array_index:
                array_index[id(value)] = len(found)
                found.append(value)
            return {"array": array_index[id(value)]}
        if id(value) in ids:
            return {"ref": ids[id(value)]}
        ids[id(value)] = len(ids)
        if type(value) is dict:
            return {"dict": [[data(k), data(v)] for k, v in value.items()], "id": ids[id(value)]}
        return {type(value).__name__: [data(v) for v in value], "id": ids[id(value)]}

    def node(obj):
        if id(obj) in ids:
            return {"ref": ids[id(obj)]}
        ids[id(obj)] = len(ids)
        attrs = []
        for name, value in vars(obj).items():
            if _is_object(value):
                attrs.append([name, node(value)])
            elif _is_data(value):
                attrs.append([name, data(value)])
        out = {"object": type(obj).__qualname__, "id": ids[id(obj)], "attrs": attrs}
        if isinstance(obj, (dict, list)) and _is_data(list(obj.items()) if isinstance(obj, dict) else list(obj)):
            out["items"] = (
                [[data(k), data(v)] for k, v in obj.items()] if isinstance(obj, dict) else [data(v) for v in obj]
            )
        return out

    root = node(strategy)
    # Arrays sharing memory (one a view of the other, or both of a third) stay views of one block.
    groups: dict[int, list[int]] = {}
    for i, array in enumerate(found):
        groups.setdefault(id(_root(array)), []).append(i)
    arrays: list[dict[str, Any]] = [{}] * len(found)
    blocks: list[np.ndarray] = []
    for members in groups.values():
        base = _root(found[members[0]])
        contiguous = base.flags.c_contiguous or base.flags.f_contiguous
        if len(members) == 1 and found[members[0]] is base or not contiguous:
            for i in members:
                arrays[i] = {"data": np.array(found[i], copy=True), "writeable": bool(found[i].flags.writeable)}
            continue
        memory = base if base.flags.c_contiguous else base.T
        blocks.append(np.frombuffer(memory.tobytes(), np.uint8).copy())
        for i in members:
            a = found[i]
            arrays[i] = {
                "block": len(blocks) - 1,
                "offset": _address(a) - _address(base),
                "shape": list(a.shape),
                "strides": list(a.strides),
                "dtype": a.dtype.str,
                "writeable": bool(a.flags.writeable),
            }
    return {"version": STATE_VERSION, "root": root, "arrays": arrays, "blocks": blocks}


def restore_strategy(strategy: Any, state: dict[str, Any], population: int) -> None:
    """Write ``state`` (``strategy_state`` of a strategy with the same options) into the fresh ``strategy``,
    or a ``ValueError`` saying what does not fit. Only data is written, into objects the fresh strategy
    already has, of the classes the state names; nothing is created from or called by the data."""

    def fail(message):
        raise ValueError(f"learner 'cmaes': the state's strategy {message}")

    if not isinstance(state, dict) or state.get("version") != STATE_VERSION:
        fail(f"is not of this version's format (version {state.get('version') if isinstance(state, dict) else None!r})")
    blocks = state.get("blocks")
    if type(blocks) is not list or not all(
        isinstance(b, np.ndarray) and b.dtype == np.uint8 and b.ndim == 1 for b in blocks
    ):
        fail("has malformed memory blocks")
    blocks = [b.copy() for b in blocks]
    arrays = []
    for spec in state.get("arrays") if type(state.get("arrays")) is list else fail("has no array list"):
        try:
            if "data" in spec:
                array = np.array(spec["data"], copy=True)
            else:
                dtype = np.dtype(spec["dtype"])
                if dtype.kind not in ARRAY_KINDS or dtype.fields is not None:
                    fail(f"holds an array of dtype {dtype}")
                array = np.ndarray(
                    tuple(spec["shape"]),
                    dtype,
                    buffer=blocks[spec["block"]],
                    offset=spec["offset"],
                    strides=tuple(spec["strides"]),
                )
            if array.dtype.kind not in ARRAY_KINDS:
                fail(f"holds an array of dtype {array.dtype}")
            array.flags.writeable = bool(spec["writeable"])
        except (KeyError, TypeError, IndexError) as error:
            fail(f"has a malformed array ({type(error).__name__}: {error})")
        arrays.append(array)
    ids: dict[int, Any] = {}

    def register(n, value):
        if n != len(ids):
            fail(f"numbers its objects out of order ({n!r}, expected {len(ids)})")
        ids[n] = value
        return value

    def data(item):
        if item is None or type(item) in (bool, int, float):
            return item
        if type(item) is not dict:
            fail(f"holds a {type(item).__name__} where data belongs")
        if "range" in item:
            bounds = item["range"]
            if (
                type(bounds) is not list
                or len(bounds) != 3
                or not all(type(b) is int for b in bounds)
                or bounds[2] == 0
            ):
                fail("holds a malformed range")
            return range(*bounds)
        if "numpy" in item:
            value = item["numpy"]
            if not isinstance(value, np.ndarray) or value.ndim != 0 or value.dtype.kind not in ARRAY_KINDS:
                fail("holds a malformed numpy scalar")
            return value[()]
        if "array" in item:
            if type(item["array"]) is not int or not 0 <= item["array"] < len(arrays):
                fail(f"names no array {item['array']!r}")
            return arrays[item["array"]]
        if "ref" in item:
            value = ids.get(item["ref"])
            if value is None or _is_object(value):
                fail(f"refers to {item['ref']!r}, which is no container met before")
            return value
        for kind in ("list", "tuple", "dict"):
            if kind in item and type(item[kind]) is list:
                if kind == "list":
                    return _fill(register(item.get("id"), []), [data(v) for v in item[kind]])
                if kind == "tuple":
                    register(item.get("id"), None)
                    ids[item["id"]] = value = tuple(data(v) for v in item[kind])
                    return value
                out = register(item.get("id"), {})
                for pair in item[kind]:
                    if type(pair) is not list or len(pair) != 2:
                        fail("holds a malformed dict")
                    key = pair[0] if type(pair[0]) is str else data(pair[0])
                    out[key] = data(pair[1])
                return out
        fail(f"holds an unknown node {sorted(item)[:3]}")

    def _fill(target, values):
        target.extend(values)
        return target

    def into(target, item, where):
        if type(item) is not dict or item.get("object") != type(target).__qualname__ or not _is_object(target):
            fail(
                f"does not fit: {where} is a {type(target).__qualname__}, the state has "
                f"{item.get('object') if type(item) is dict else item!r}"
            )
        register(item.get("id"), target)
        attrs = vars(target)
        for pair in item.get("attrs") if type(item.get("attrs")) is list else fail(f"{where} has no attributes"):
            if (
                type(pair) is not list
                or len(pair) != 2
                or type(pair[0]) is not str
                or not pair[0].isidentifier()
                or pair[0].startswith("__")
            ):
                fail(f"{where} has a malformed attribute {pair!r:.60}")
            name, sub = pair
            current = attrs.get(name)
            if type(sub) is dict and "object" in sub:
                if not _is_object(current):
                    fail(f"does not fit: {where}.{name} is not a cma object here")
                into(current, sub, f"{where}.{name}")
            elif type(sub) is dict and "ref" in sub and _is_object(ids.get(sub["ref"])):
                if current is not ids[sub["ref"]]:
                    fail(f"does not fit: {where}.{name} is another object here")
            else:
                if name in attrs and not _is_data(current):
                    fail(f"does not fit: {where}.{name} is a {type(current).__qualname__} here, not data")
                value = data(sub)
                if isinstance(current, np.ndarray) and isinstance(value, np.ndarray) and current.shape != value.shape:
                    fail(
                        f"does not fit: {where}.{name} has shape {list(value.shape)}, expected {list(current.shape)} "
                        "(another number of parameters?)"
                    )
                attrs[name] = value
        if "items" in item:
            if isinstance(target, dict) and type(item["items"]) is list:
                dict.clear(target)
                dict.update(target, {k if type(k) is str else data(k): data(v) for k, v in item["items"]})
            elif isinstance(target, list) and type(item["items"]) is list:
                list.__setitem__(target, slice(None), [data(v) for v in item["items"]])
            else:
                fail(f"{where} has items it cannot hold")

    root = state.get("root")
    saved = dict(root.get("attrs", [])) if type(root) is dict and type(root.get("attrs")) is list else {}
    n = saved.get("N")
    if type(n) is not int or n != strategy.N:
        fail(f"has {n!r} parameters, expected {strategy.N} (the controller's n_params)")
    try:
        into(strategy, root, "strategy")
    except RecursionError:
        fail("is nested too deeply")
    if (strategy.N, strategy.popsize) != (n, population):
        fail(
            f"has {strategy.N} parameters and population {strategy.popsize}, expected {n} (the controller's "
            f"n_params) and {population}"
        )
    if strategy.countiter > 0 and "timer" not in vars(strategy):  # made by the first ask, paused by tell
        from cma.utilities.utils import ElapsedWCTime

        strategy.timer = ElapsedWCTime()
        strategy.timer.pause()
