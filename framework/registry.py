"""The plugin manager and the name -> component registry.

Two sources of plugins, loaded in this order through the same pluggy hooks:
1. installed distributions' entry points in group ``embodied.plugins``, the built-in ones included:
   this project declares its own modules there exactly as a third-party package does, so the core
   imports no concrete plugin;
2. Python files in local folders (``plugins.paths`` in the config, ``--plugins-dir`` on the CLI).

Environment switches (as in ``llm``): ``EMBODIED_LOAD_PLUGINS=a,b`` loads only those entry points of
other distributions (empty string: none; the built-ins always load); ``EMBODIED_DISABLE_PLUGINS=a,b``
blocks entry points by name, built-ins included; ``EMBODIED_TRACE_PLUGINS=1`` prints every hook call.
A plugin that fails to import warns, naming it and its distribution, and the rest still load; with
``strict=True`` it is an error.
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib.util
import os
import sys
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

import pluggy

from framework import hookspecs
from framework.errors import PluginError, UserError
from framework.interfaces import ROLES

ENTRY_POINT_GROUP = "embodied.plugins"
BUILTIN_DISTRIBUTION = "embodied-agents"


class PluginLoadWarning(UserWarning):
    """A plugin could not be loaded; the others were."""


@dataclass(frozen=True)
class Component:
    kind: str
    name: str
    cls: type
    schema: type | None
    description: str
    module: str
    distribution: str

    def parameters(self) -> list[tuple[str, str, Any]]:
        """``(name, type, default)`` of each schema field; default ``dataclasses.MISSING`` if required."""
        if self.schema is None:
            return []
        out = []
        for f in dataclasses.fields(self.schema):
            if f.default is not dataclasses.MISSING:
                default = f.default
            elif f.default_factory is not dataclasses.MISSING:
                default = f.default_factory()
            else:
                default = dataclasses.MISSING
            type_name = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
            out.append((f.name, type_name, default))
        return out


def suggest(name: str, choices: Iterable[str]) -> str:
    """`` Did you mean 'x'?`` for the closest choice, or an empty string."""
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f" Did you mean '{close[0]}'?" if close else ""


class Registry:
    """Components by ``(kind, name)``, filled through the ``register_components`` hook."""

    def __init__(self, bases: dict[str, type] | None = None) -> None:
        self._components: dict[tuple[str, str], Component] = {}
        self.bases: dict[str, type] = dict(ROLES if bases is None else bases)  # kind -> the class it subclasses
        self.failed: list[tuple[str, str, str]] = []  # (plugin, distribution, error)

    def add_kind(self, kind: str, base: type, module: str = "") -> None:
        if not isinstance(base, type):
            raise PluginError(f"kind '{kind}' ({module}): its base must be a class, got {base!r}")
        if kind in self.bases and self.bases[kind] is not base:
            raise PluginError(
                f"kind '{kind}' is declared twice: with {self.bases[kind].__qualname__} and with "
                f"{base.__qualname__} ({module})"
            )
        self.bases[kind] = base

    def add(self, component: Component) -> None:
        base = self.bases.get(component.kind)
        where = f"{component.kind} '{component.name}' ({component.module}, {component.distribution})"
        if base is None:
            raise PluginError(
                f"{where}: no kind '{component.kind}'; kinds: {', '.join(sorted(self.bases))} (a new kind "
                f"is declared with the register_kinds hook).{suggest(component.kind, self.bases)}"
            )
        if isinstance(component.cls, type) and not issubclass(component.cls, base):
            raise PluginError(
                f"{where}: {component.cls.__qualname__} does not subclass {base.__module__}.{base.__qualname__}, "
                f"the base of every {component.kind}"
            )
        if not callable(component.cls):
            raise PluginError(f"{where}: registered {component.cls!r}, which is neither a class nor a factory")
        key = (component.kind, component.name)
        if key in self._components:
            other = self._components[key]
            raise PluginError(
                f"duplicate {component.kind} '{component.name}': registered by {other.module} "
                f"({other.distribution}) and by {component.module} ({component.distribution})"
            )
        self._components[key] = component

    def kinds(self) -> list[str]:
        return sorted({kind for kind, _ in self._components})

    def names(self, kind: str) -> list[str]:
        return sorted(name for k, name in self._components if k == kind)

    def components(self, kind: str | None = None) -> list[Component]:
        return [c for (k, _), c in sorted(self._components.items()) if kind is None or k == kind]

    def get(self, kind: str, name: str) -> Component:
        try:
            return self._components[(kind, name)]
        except KeyError:
            pass
        # A plugin that failed to load may be the one that would have registered it: say so, with its error.
        failed = "".join(
            f" Plugin {plugin} ({distribution}) failed to load: {error}."
            for plugin, distribution, error in self.failed[:3]
        )
        if len(self.failed) > 3:
            failed += f" ({len(self.failed) - 3} more plugins failed to load.)"
        if kind not in self.kinds():
            raise UserError(
                f"no component kind '{kind}'; kinds: {', '.join(self.kinds())}.{suggest(kind, self.kinds())}{failed}"
            )
        names = self.names(kind)
        raise UserError(f"unknown {kind} '{name}'; available: {', '.join(names)}.{suggest(name, names)}{failed}")


def _env_list(name: str) -> set[str] | None:
    value = os.environ.get(name)
    if value is None:
        return None
    return {item.strip() for item in value.split(",") if item.strip()}


def _load_local_module(path: Path):
    module_name = f"embodied_local_plugins.{path.stem}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    spec.loader.exec_module(module)
    return module


def load_registry(paths: Sequence[str | os.PathLike] = (), strict: bool = False) -> Registry:
    """Load every plugin and return the registry they filled."""
    pm = pluggy.PluginManager("embodied")
    pm.add_hookspecs(hookspecs)
    if os.environ.get("EMBODIED_TRACE_PLUGINS"):
        pm.trace.root.setwriter(lambda msg: print(msg, end="", file=sys.stderr))
        pm.enable_tracing()

    registry = Registry()
    distributions: dict[str, str] = {}

    def failed(plugin: str, distribution: str, error: BaseException) -> None:
        message = f"plugin '{plugin}' from {distribution} failed to load: {type(error).__name__}: {error}"
        if strict:
            raise PluginError(message + " (plugins.strict=true)") from error
        registry.failed.append((plugin, distribution, f"{type(error).__name__}: {error}"))
        warnings.warn(message, PluginLoadWarning, stacklevel=2)

    only = _env_list("EMBODIED_LOAD_PLUGINS")
    for name in _env_list("EMBODIED_DISABLE_PLUGINS") or ():
        pm.set_blocked(name)
    # The built-ins first, then the rest by name: the order of registration decides nothing but
    # which of two clashing components an error names first.
    found = sorted(
        entry_points(group=ENTRY_POINT_GROUP),
        key=lambda ep: (not (ep.dist and ep.dist.name == BUILTIN_DISTRIBUTION), ep.name),
    )
    if not any(ep.dist and ep.dist.name == BUILTIN_DISTRIBUTION for ep in found):
        raise PluginError(
            f"no built-in plugins: the {BUILTIN_DISTRIBUTION} distribution is not installed "
            "(run `make setup`, or `pip install -e .` in the project)"
        )
    for ep in found:
        distribution = ep.dist.name if ep.dist else "unknown distribution"
        if only is not None and distribution != BUILTIN_DISTRIBUTION and ep.name not in only:
            continue
        try:
            # pluggy's own loader (one entry point at a time, so one broken plugin spares the rest);
            # it skips blocked names and records the distribution.
            pm.load_setuptools_entrypoints(ENTRY_POINT_GROUP, name=ep.name)
        except Exception as error:  # any import-time failure of third-party code
            failed(ep.name, distribution, error)
    for plugin, dist in pm.list_plugin_distinfo():
        distributions[pm.get_name(plugin)] = dist.project_name

    for folder in paths:
        folder = Path(folder)
        if not folder.is_dir():
            raise UserError(f"plugins.paths: '{folder}' is not a folder")
        for path in sorted(folder.glob("*.py")):
            try:
                pm.register(_load_local_module(path), name=str(path))
            except Exception as error:
                failed(str(path), "local folder", error)
                continue
            distributions[str(path)] = f"local: {folder}"

    loaded = [plugin for _, plugin in pm.list_name_plugin()]  # in registration order
    for plugin in loaded:
        plugin_name = pm.get_name(plugin)
        call = pm.subset_hook_caller("register_kinds", remove_plugins=[p for p in loaded if p is not plugin])
        try:
            call(register=lambda kind, base, _module=plugin_name: registry.add_kind(kind, base, _module))
        except PluginError:
            raise
        except Exception as error:
            failed(plugin_name, distributions.get(plugin_name, "?"), error)
    for plugin in loaded:
        plugin_name = pm.get_name(plugin)
        # One call per plugin, through pluggy (so tracing sees it), to know who registered what.
        call = pm.subset_hook_caller("register_components", remove_plugins=[p for p in loaded if p is not plugin])

        def register(kind, name, cls, schema=None, description=None, _plugin=plugin_name):
            doc = (cls.__doc__ or "").strip().splitlines()
            registry.add(
                Component(
                    kind=kind,
                    name=name,
                    cls=cls,
                    schema=schema,
                    description=description or (doc[0] if doc else ""),
                    module=cls.__module__,
                    distribution=distributions.get(_plugin, "unknown distribution"),
                )
            )

        try:
            call(register=register)
        except PluginError:
            raise
        except Exception as error:
            failed(plugin_name, distributions.get(plugin_name, "?"), error)
    return registry


_DEFAULT: Registry | None = None


def default_registry() -> Registry:
    """The registry of built-in and installed plugins, loaded once per process."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = load_registry()
    return _DEFAULT
