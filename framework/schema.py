"""What a component schema declares beyond types: value ranges and memory bounds, checked with the config.

A schema field declared with ``bounded(default, ge=1)`` is refused, naming its key, when the config is
checked (``embodied --cfg job`` included), before any folder exists or anything is built. Checks that
span several fields go into the schema's ``__post_init__`` and raise ``ConfigError("<field>: ...")``;
``framework.build.validate_params`` puts the node's config path in front of the field name.

    @dataclass
    class GAConfig:
        population: int = bounded(50, ge=2)
        mutation_probability: float = bounded(0.1, ge=0.0, le=1.0)
        hidden: list[int] = bounded(factory=lambda: [5], ge=1)   # every element

        def __post_init__(self):
            if self.elites >= self.population:
                raise ConfigError(f"elites: must be below population ({self.population}), got {self.elites}")
"""

from __future__ import annotations

import dataclasses
import operator
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from framework.errors import ConfigError

BOUNDS = "bounds"  # the dataclass field metadata key holding a field's range
_TESTS: dict[str, tuple[Callable[[Any, Any], bool], str]] = {
    "ge": (operator.ge, ">="),
    "gt": (operator.gt, ">"),
    "le": (operator.le, "<="),
    "lt": (operator.lt, "<"),
}


def bounded(
    default: Any = dataclasses.MISSING,
    *,
    factory: Callable[[], Any] | None = None,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    metadata: Mapping[str, Any] | None = None,
) -> Any:
    """A schema field whose value (every element, for a list; ``None`` passes) must lie in the range."""
    bounds = {name: limit for name, limit in (("ge", ge), ("gt", gt), ("le", le), ("lt", lt)) if limit is not None}
    kwargs: dict[str, Any] = {"metadata": {**(metadata or {}), BOUNDS: bounds}}
    if factory is not None:
        kwargs["default_factory"] = factory
    else:
        kwargs["default"] = default
    return dataclasses.field(**kwargs)


def _values(value: Any) -> list[Any]:
    if value is None:
        return []
    if isinstance(value, Sequence) and not isinstance(value, str):
        return [v for item in value for v in _values(item)]
    return [value]


def check_bounds(schema: type, values: Mapping[str, Any]) -> None:
    """``ConfigError("<field>: ...")`` for the first of ``values`` outside its field's ``bounded`` range
    (nested schemas too). Run before the schema is instantiated, so ``__post_init__`` sees values in range."""
    for f in dataclasses.fields(schema):
        value = values.get(f.name)
        if isinstance(f.type, type) and dataclasses.is_dataclass(f.type) and isinstance(value, Mapping):
            try:
                check_bounds(f.type, value)
            except ConfigError as error:
                raise ConfigError(f"{f.name}.{error}") from None
        for name, limit in f.metadata.get(BOUNDS, {}).items():
            test, sign = _TESTS[name]
            for item in _values(value):
                if isinstance(item, bool) or not isinstance(item, (int, float)) or not test(item, limit):
                    raise ConfigError(f"{f.name}: must be {sign} {limit}, got {value!r}")


def available_memory() -> int:
    """Bytes of memory this machine has available now (``MemAvailable``), or its total memory."""
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def require_memory(field_name: str, value: Any, n_bytes: float, what: str, share: float = 0.5) -> None:
    """``ConfigError`` naming ``field_name`` when ``what`` (about ``n_bytes``) would take more than
    ``share`` of the memory available now: refused at config check instead of being OOM-killed later."""
    limit = share * available_memory()
    if n_bytes > limit:
        raise ConfigError(
            f"{field_name}: {value!r} needs about {n_bytes / 2**30:.1f} GiB for {what}, more than "
            f"{share:.0%} of the {available_memory() / 2**30:.1f} GiB available; choose a smaller value"
        )
