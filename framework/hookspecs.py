"""pluggy hook specifications. Built-in plugins implement them exactly as third-party ones do.

A plugin is a module (or object) with functions marked ``@hookimpl`` whose names match the specs
below. Each hook receives a ``register`` callback and calls it once per thing it contributes.
"""

import pluggy

hookspec = pluggy.HookspecMarker("embodied")
hookimpl = pluggy.HookimplMarker("embodied")


@hookspec
def register_kinds(register):
    """Declare component kinds beyond the framework's roles: ``register(kind, base)``.

    ``base`` is the kind's abstract class; every component registered under ``kind`` must subclass it
    (or be a factory function returning one). The roles of ``framework.interfaces.ROLES`` are declared
    by the framework itself.
    """


@hookspec
def register_components(register):
    """Contribute components: ``register(kind, name, cls, schema=None, description=None)``.

    ``kind`` is a role such as ``"controller"``; ``name`` is what YAML selects (``plugin: name``);
    ``schema`` is a dataclass whose fields are the component's parameters (defaults and types);
    ``cls(**params, **deps)`` builds it, where ``deps`` are the run-time objects the caller passes.
    ``description`` defaults to the first line of ``cls``'s docstring.
    """
