"""Heavy optional libraries imported on first use.

Every ``embodied`` start imports every plugin module to register its components, so a module-level
``import torch`` (about 2 s) or OR-Tools (0.7 s, with pandas) would be paid by every command, ``--help``
included. ``lazy_module(name)`` returns a stand-in at once and imports the module on the first
attribute access.

The stand-in stays out of ``sys.modules``: libraries look there to ask whether a module is in use
(matplotlib asks ``sys.modules.get("torch")`` of every list it plots), and a lazy module found there
would be imported by the question. The standard library's ``importlib.util.LazyLoader`` puts it there,
and every run that drew a figure paid torch's import (2.5 s).
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType


class _Deferred(ModuleType):
    """Module ``__name__``, imported when an attribute is first looked up; then its namespace is this one's."""

    def __getattr__(self, attribute: str):
        module = importlib.import_module(self.__name__)
        self.__dict__.update(vars(module))
        return getattr(module, attribute)


def lazy_module(name: str) -> ModuleType:
    """``name`` as a module whose import runs when one of its attributes is first used."""
    if importlib.util.find_spec(name) is None:
        raise ModuleNotFoundError(f"No module named '{name}'", name=name)
    return _Deferred(name)
