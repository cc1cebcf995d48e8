"""Errors a user can make, as opposed to bugs: the CLI prints them in one line and exits with 2."""


class UserError(Exception):
    """Bad input: unknown plugin, bad value, missing file or solver, malformed map.

    The message names the key, the file or the fix; no traceback is shown unless HYDRA_FULL_ERROR=1.
    """


class ConfigError(UserError):
    """A configuration value that does not fit a component's schema."""


class PluginError(UserError):
    """A plugin that cannot be loaded or registered."""


class ComponentError(RuntimeError):
    """A component broke its contract (NaN commands, a wrong shape): a bug in a plugin, not bad input.

    The run fails with exit 1 and the traceback in ``status.json``; the message names the component.
    """


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that it unwinds like Ctrl-C and is recorded as INTERRUPTED."""
