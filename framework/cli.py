"""The ``embodied`` command: the Hydra app, plus the small non-Hydra subcommands.

    embodied experiment=NAME [key=value ...]        one run into outputs/runs/...
    embodied -m experiment=NAME seed='range(4)'      a sweep into outputs/sweeps/...
    embodied --cfg job experiment=NAME              print the composed config, run nothing
    embodied plugins [--kind KIND] [--plugins-dir DIR]
    embodied resume outputs/sweeps/DIR              rerun only the failed, interrupted or missing jobs
    embodied resume outputs/runs/DIR                continue a run that did not complete, in place
    embodied report outputs/runs/DIR                write report.html into a run's or a sweep's folder

Exit codes: 0 success; 1 a run (or a job of a sweep) failed; 2 bad input (unknown plugin, bad value,
missing file, ...), reported in one line without a traceback unless HYDRA_FULL_ERROR=1; 130 (Ctrl-C)
or 143 (SIGTERM): interrupted, recorded as INTERRUPTED so that `resume` reruns it.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path

from framework import interrupts
from framework.errors import UserError

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
SUBCOMMANDS = ("plugins", "report", "resume")


def _full_errors() -> bool:
    return os.environ.get("HYDRA_FULL_ERROR") == "1"


def report_error(error: BaseException, out_dir: Path | None = None) -> None:
    if isinstance(error, UserError):
        print(f"error: {error}", file=sys.stderr)
        return
    where = f"; the traceback is in {out_dir / 'status.json'}" if out_dir else ""
    print(f"error: {type(error).__name__}: {error}{where} (HYDRA_FULL_ERROR=1 prints it)", file=sys.stderr)


# --------------------------------------------------------------------------------------------- Hydra app
CONF_DIR = Path(__file__).resolve().parents[1] / "conf"


class _Outcome:
    """What the last job in this process ended with; ``main`` turns it into the exit code."""

    code = EXIT_OK


def run_job(cfg):
    """Hydra's task function: one run, whose failure is recorded and never escapes into a sweep.

    Returns the ``objective`` metric (None when none is named or the run failed), which is what a
    sweeper such as Optuna's optimises. An interruption (Ctrl-C, SIGTERM) is recorded by ``execute``
    and propagates, so it stops the whole sweep.
    """
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from framework.pipeline import FAILED, RUNNING, execute, objective_value, write_status
    from framework.sweep import LAUNCHER_PID, watch_launcher
    from framework.workers import ProcessDied, call_in_child

    hydra_cfg = HydraConfig.get()
    out_dir = Path(hydra_cfg.runtime.output_dir)
    in_sweep = hydra_cfg.mode == RunMode.MULTIRUN
    cfg = _resumed_config(cfg, out_dir)

    def job():
        if in_sweep:
            watch_launcher(out_dir)
        metrics = execute(cfg, out_dir)
        interrupts.check()  # a signal whose exception something swallowed (numba, a __del__): not COMPLETED
        return metrics

    try:
        if in_sweep and os.environ.get(LAUNCHER_PID, str(os.getpid())) != str(os.getpid()):
            # A joblib job process: the run in a child of its own, so that a run SIGKILLed or taken by
            # the OOM killer is one failed job, not a broken executor that aborts the whole sweep.
            metrics = call_in_child(job)
        else:
            metrics = job()
    except ProcessDied as died:
        from framework.results import read_json

        if read_json(out_dir / "status.json", {}).get("status") in (RUNNING, None):  # not what the run recorded itself
            write_status(out_dir, FAILED, error=str(died))
        print(f"job {hydra_cfg.job.num}: error: {died}", file=sys.stderr)
        _Outcome.code = EXIT_FAILED
        return None
    except KeyboardInterrupt as error:
        _record_interrupted(out_dir, error)
        print(
            f"{'job ' + str(hydra_cfg.job.num) + ': ' if in_sweep else ''}interrupted: {out_dir} is recorded "
            "as INTERRUPTED",
            file=sys.stderr,
        )
        raise
    except Exception as error:
        if interrupts.requested() is not None:  # a failure the interruption caused: the run was interrupted
            interruption = interrupts.exception_for(interrupts.requested())
            _record_interrupted(out_dir, interruption)
            print(f"interrupted: {out_dir} is recorded as INTERRUPTED", file=sys.stderr)
            raise interruption from error
        if _full_errors() and not in_sweep:
            raise
        prefix = f"job {hydra_cfg.job.num}: " if in_sweep else ""
        print(prefix, end="", file=sys.stderr)
        report_error(error, out_dir)
        _Outcome.code = EXIT_USAGE if isinstance(error, UserError) and not in_sweep else EXIT_FAILED
        return None
    if not in_sweep:
        shown = ", ".join(
            f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
            for k, v in metrics.items()
            if isinstance(v, (int, float, str))
        )
        from framework.results import produced

        print("\n".join([f"completed: {out_dir}", f"  {shown}", *produced(out_dir)]), file=sys.stderr)
    if cfg.get("report"):
        _write_report(out_dir)
    return objective_value(cfg, metrics)


def _changed_keys(old, new, prefix: str = "") -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        return [
            key
            for k in sorted(set(old) | set(new), key=str)
            for key in _changed_keys(old.get(k), new.get(k), f"{prefix}{k}.")
        ]
    return [] if old == new else [prefix.rstrip(".")]


def _resumed_config(cfg, out_dir: Path):
    """Under ``embodied resume``: the config the run first ran with (``framework.sweep.RESUME_CONFIG``),
    also written back as its ``.hydra/config.yaml``. What the current files would change is reported,
    not applied: a resumed run goes on as it started."""
    from omegaconf import OmegaConf

    from framework import results
    from framework.sweep import RESUME_CONFIG

    path = os.environ.pop(RESUME_CONFIG, None)
    if not path or not Path(path).is_file():
        return cfg
    saved = OmegaConf.load(path)
    changed = _changed_keys(OmegaConf.to_container(saved, resolve=False), OmegaConf.to_container(cfg, resolve=False))
    if changed:
        shown = ", ".join(
            f"{k} ({OmegaConf.select(saved, k, default=None)!r} -> {OmegaConf.select(cfg, k, default=None)!r})"
            for k in changed[:8]
        ) + (f" and {len(changed) - 8} more" if len(changed) > 8 else "")
        print(
            f"note: the config files changed since {out_dir} started: {shown}; the resume keeps the run's own config",
            file=sys.stderr,
        )
    results.atomic_write_text(out_dir / ".hydra" / "config.yaml", OmegaConf.to_yaml(saved))
    return saved


def _record_interrupted(out_dir: Path, error: BaseException) -> None:
    """``status.json`` INTERRUPTED unless ``execute`` recorded it so already, without a stale result."""
    from framework import results
    from framework.pipeline import INTERRUPTED, write_status

    try:
        status = results.read_json(out_dir / "status.json", {}).get("status")
    except Exception:  # noqa: BLE001 - a corrupt status is replaced
        status = None
    if status != INTERRUPTED and out_dir.is_dir():
        (out_dir / "metrics.json").unlink(missing_ok=True)
        write_status(out_dir, INTERRUPTED, error=f"interrupted ({type(error).__name__})")


def _write_report(folder: Path) -> None:
    """``report=true``: the report at the end of a run or a sweep; one that fails is a warning, not the run's failure."""
    from framework.report import write_report

    try:
        print(f"report: {write_report(folder)}", file=sys.stderr)
    except Exception as error:  # noqa: BLE001 - the run's results are written; the report is extra
        print(f"warning: the report of {folder} failed: {type(error).__name__}: {error}", file=sys.stderr)


def _sweep_reported(sweep_dir: Path) -> bool:
    """Whether the sweep ran with ``report=true`` (as its jobs' configs say)."""
    from omegaconf import OmegaConf

    configs = sorted(sweep_dir.glob("*/.hydra/config.yaml"))
    return bool(configs) and bool(OmegaConf.load(configs[0]).get("report"))


def _hydra_main(argv: list[str]) -> int:
    import hydra

    from framework.preflight import preflight
    from framework.sweep import SweepSummary, stop_sweep_workers

    error = preflight(argv, CONF_DIR)
    if error is not None:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_USAGE
    app = hydra.main(version_base="1.3", config_path="../conf", config_name="config")(run_job)
    sys.argv = [sys.argv[0], *argv]
    _Outcome.code = EXIT_OK
    SweepSummary.reset()
    try:
        from framework.results import hydra_errors_in_one_line

        with hydra_errors_in_one_line():  # an output folder Hydra cannot write: one line, not a traceback
            app()
    except SystemExit as exit_:
        # Hydra exits with 1 on errors of its own that the preflight did not see: bad input too.
        if exit_.code not in (0, None):
            return EXIT_USAGE
    except KeyboardInterrupt as interruption:
        from framework.tracking import MlflowTracker

        stop_sweep_workers()
        summary = SweepSummary.interrupted()
        MlflowTracker.interrupted()  # with tracker=mlflow, its sweep ends KILLED rather than RUNNING
        interrupts.acknowledge()
        print(
            f"interrupted ({type(interruption).__name__}){'; summary of what finished: ' + str(summary) if summary else ''}",
            file=sys.stderr,
        )
        return interrupts.exit_code(interruption)
    if SweepSummary.last_summary is not None and _sweep_reported(SweepSummary.last_summary.parent):
        _write_report(SweepSummary.last_summary.parent)
    if SweepSummary.last_failures:
        print(f"{SweepSummary.last_failures} job(s) did not complete; see {SweepSummary.last_summary}", file=sys.stderr)
        return EXIT_FAILED
    return _Outcome.code


# --------------------------------------------------------------------------------------------- subcommands
def _format_default(value) -> str:
    import dataclasses

    return "required" if value is dataclasses.MISSING else repr(value)


def cmd_plugins(args: argparse.Namespace) -> int:
    from framework.registry import load_registry

    registry = load_registry(args.plugins_dir or (), strict=args.strict)
    kinds = registry.kinds()
    if args.kind and args.kind not in kinds:
        from framework.registry import suggest

        raise UserError(f"no component kind '{args.kind}'; kinds: {', '.join(kinds)}.{suggest(args.kind, kinds)}")
    for kind in [args.kind] if args.kind else kinds:
        print(f"{kind}:")
        for component in registry.components(kind):
            print(f"  {component.name}  [{component.distribution}]  {component.description}")
            for name, type_name, default in component.parameters():
                print(f"      {name}: {type_name} = {_format_default(default)}")
    for plugin, distribution, error in registry.failed:
        print(f"(not loaded: {plugin} from {distribution}: {error})")
    return EXIT_OK


def cmd_resume(args: argparse.Namespace) -> int:
    from framework.sweep import resume

    return resume(Path(args.sweep_dir))


def cmd_report(args: argparse.Namespace) -> int:
    from framework.report import write_report

    print(f"report: {write_report(Path(args.folder))}")
    return EXIT_OK


def _subcommand_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="embodied", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    plugins = sub.add_parser("plugins", help="list every registered component")
    plugins.add_argument("--kind", help="only this kind (controller, robot, ...)")
    plugins.add_argument("--plugins-dir", action="append", help="also load plugin modules from this folder")
    plugins.add_argument("--strict", action="store_true", help="a plugin that fails to load is an error")
    plugins.set_defaults(func=cmd_plugins)
    resume_ = sub.add_parser(
        "resume", help="rerun the failed, interrupted or missing jobs of a sweep, or continue one run, in its folder"
    )
    resume_.add_argument("sweep_dir", metavar="folder")
    resume_.set_defaults(func=cmd_resume)
    report = sub.add_parser("report", help="write report.html (self-contained) into a run's or a sweep's folder")
    report.add_argument("folder")
    report.set_defaults(func=cmd_report)
    return parser


def _format_warning(message, category, filename, lineno, line=None, _default=warnings.formatwarning):
    from framework.registry import PluginLoadWarning

    if issubclass(category, PluginLoadWarning):
        return f"warning: {message}\n"
    return _default(message, category, filename, lineno, line)


def main(argv: list[str] | None = None) -> int:
    """The command; every Ctrl-C or SIGTERM, at any moment, ends it with 130 or 143
    (``framework.interrupts`` turns them into exceptions raised where that is safe)."""
    interrupts.install()
    try:
        code = _main(argv)
    except KeyboardInterrupt as interruption:  # before a run started (imports, composition) or after it
        interrupts.acknowledge()
        print(f"interrupted ({type(interruption).__name__})", file=sys.stderr)
        code = interrupts.exit_code(interruption)
    finally:
        interrupts.uninstall()
    if interrupts.native_running():
        # A native search that would not stop in time: the interpreter's exit would abort under it.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


def _main(argv: list[str] | None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    warnings.formatwarning = _format_warning
    if argv and argv[0] in SUBCOMMANDS:
        args = _subcommand_parser().parse_args(argv)
        try:
            return args.func(args)
        except UserError as error:
            if _full_errors():
                raise
            report_error(error)
            return EXIT_USAGE
        except KeyboardInterrupt as interruption:
            interrupts.acknowledge()
            print(f"{argv[0]} interrupted", file=sys.stderr)
            return interrupts.exit_code(interruption)
    return _hydra_main(argv)


if __name__ == "__main__":
    sys.exit(main())
