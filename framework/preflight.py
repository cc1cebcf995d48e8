"""The check before Hydra runs anything: compose the config (the first job's, for a sweep) and validate it.

Hydra's own errors (an unknown group option, an override of a key that does not exist, a value of the
wrong type for a schema field, a YAML key its schema lacks) become one line naming the key, the
choices and the file; then every component node, nested ones included, is checked against its
plugin's schema, which also catches a ``+key`` that Hydra adds without looking. ``--cfg job`` and
``--info`` get the same check, so a preview never prints a config that would not run.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import Any

from framework.config import ROLE_KINDS, ROOT_KEYS
from framework.errors import UserError
from framework.registry import suggest

# Hydra flags after which nothing runs or composes (they need no check).
_NO_COMPOSE = ("help", "hydra_help", "version", "shell_completion")


def _local_plugins(overrides: list) -> tuple[list[str], bool]:
    """``plugins.paths`` and ``plugins.strict`` as given on the command line (they decide the schemas)."""
    paths: list[str] = []
    strict = False
    for override in overrides:
        if override.key_or_group == "plugins.paths" and not override.is_sweep_override():
            value = override.value()
            paths = [str(p) for p in (value if isinstance(value, list) else [value])]
        elif override.key_or_group == "plugins.strict" and not override.is_sweep_override():
            strict = bool(override.value())
    return paths, strict


def _first_job(parsed: list, multirun: bool) -> list[str]:
    """The overrides of a run, or of a sweep's first job (sweeps the basic sweeper cannot split, such
    as Optuna's ``interval(...)``, are left out: their jobs are checked when they start)."""
    if not multirun:
        return [o.input_line for o in parsed]
    from framework.hydra_private import split_sweep

    try:
        return list(split_sweep(parsed, max_batch_size=1)[0][0])
    except Exception:
        return [o.input_line for o in parsed if not o.is_sweep_override()]


def _fields_of(type_name: str | None, registry) -> list[str]:
    for component in registry.components():
        if component.schema is not None and component.schema.__name__ == type_name:
            return [f.name for f in dataclasses.fields(component.schema)]
    return []


def describe_composition_error(error: BaseException, registry, conf_dir: Path) -> str:
    """One line for an error Hydra raised while composing."""
    from hydra.errors import MissingConfigException, OverrideParseException

    message = str(error)
    lines = [line.strip() for line in message.splitlines() if line.strip()]
    if isinstance(error, MissingConfigException):
        missing = re.search(r"Could not find '([^']+)'", message)
        if missing and "/" in missing.group(1) and error.options is not None:
            group, option = missing.group(1).rsplit("/", 1)
            options = [o for o in error.options if not o.startswith("base_")] or list(error.options)
            bases = " (or base_<plugin> for any registered one)" if len(options) < len(error.options) else ""
            return (
                f"{group}={option}: no such option of '{group}'; options: {', '.join(options)}{bases}."
                f"{suggest(option, options)}"
            )
        return lines[0] if lines else type(error).__name__
    if isinstance(error, OverrideParseException):
        return f"cannot read an override: {lines[0] if lines else message}"
    cause = error.__cause__
    in_file = re.match(r"In '([^']+)'", message)
    where = ""
    if in_file:
        path = conf_dir / f"{in_file.group(1)}.yaml"
        where = f" (in {path if path.exists() else 'config ' + repr(in_file.group(1))})"
    unknown = re.search(r"Key '([^']+)' not in '([^']+)'", message)
    key = getattr(cause, "full_key", None) or (re.search(r"full_key: (\S+)", message) or [None, None])[1]
    if unknown or "Could not override" in message:
        name = unknown.group(1) if unknown else (key or "").split(".")[-1]
        type_name = unknown.group(2) if unknown else getattr(getattr(cause, "object_type", None), "__name__", None)
        fields = _fields_of(type_name, registry)
        if fields:
            return f"{key or name}: unknown parameter{where}; parameters: {', '.join(fields)}.{suggest(name, fields)}"
        plain = re.search(r"To append to your config use (\S+)", message)
        hint = suggest(name, ROOT_KEYS + tuple(ROLE_KINDS)) if "." not in (key or name) else ""
        return f"{key or name}: no such key{where}.{hint}" + (f" (to add a new key: {plain.group(1)})" if plain else "")
    if cause is not None and getattr(cause, "msg", None):
        return f"{key or 'config'}: {str(cause.msg).splitlines()[0]}{where}"
    return " ".join(lines[:2]) + where if lines else type(error).__name__


def preflight(argv: list[str], conf_dir: Path) -> str | None:
    """None when the command line composes and validates; otherwise the one-line error."""
    from hydra import compose, initialize_config_dir
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from framework.config import check_components, check_root, check_run_config, register_resolvers, registry_for
    from framework.hydra_private import command_line_parser

    register_resolvers()
    try:
        args = command_line_parser().parse_args(argv)
    except SystemExit:
        return None  # argparse printed its own usage message; let Hydra report it the same way
    if any(getattr(args, flag, False) for flag in _NO_COMPOSE) or (args.cfg == "hydra"):
        return None
    try:
        parsed = OverridesParser.create().parse_overrides(args.overrides)
    except HydraException as error:
        return describe_composition_error(error, None, conf_dir)
    try:
        registry = registry_for(None, *_local_plugins(parsed))
    except UserError as error:
        return str(error)
    try:
        with initialize_config_dir(config_dir=str(conf_dir), version_base="1.3", job_name="embodied"):
            cfg: Any = compose(config_name="config", overrides=_first_job(parsed, args.multirun))
    except (HydraException, OmegaConfBaseException) as error:
        return describe_composition_error(error, registry, conf_dir)
    try:
        if args.cfg or args.info:
            check_root(cfg)
            check_components(cfg)
        else:
            check_run_config(cfg)
    except UserError as error:
        return str(error)
    except OmegaConfBaseException as error:  # an interpolation that cannot be resolved
        return f"{getattr(error, 'full_key', '') or 'config'}: {str(error).splitlines()[0]}"
    return None
