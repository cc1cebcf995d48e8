"""The adapter over Hydra's private modules works on the installed Hydra, which is a supported one."""

from importlib.metadata import version

from hydra.core.override_parser.overrides_parser import OverridesParser

from framework import hydra_private


def test_the_installed_hydra_is_one_the_adapter_supports():
    installed = tuple(int(part) for part in version("hydra-core").split(".")[:3])
    lowest, highest = hydra_private.SUPPORTED
    assert lowest <= installed < highest, f"hydra-core {installed}: check framework/hydra_private.py, then SUPPORTED"


def test_split_sweep_gives_the_basic_sweepers_jobs():
    parsed = OverridesParser.create().parse_overrides(["seed=1,2", "name=a", "x=range(2)"])
    jobs = [job for batch in hydra_private.split_sweep(parsed) for job in batch]
    assert sorted(map(sorted, jobs)) == sorted(
        map(
            sorted,
            [
                ["seed=1", "name=a", "x=0"],
                ["seed=1", "name=a", "x=1"],
                ["seed=2", "name=a", "x=0"],
                ["seed=2", "name=a", "x=1"],
            ],
        )
    )
    assert len(hydra_private.split_sweep(parsed, max_batch_size=1)[0]) == 1


def test_the_command_line_parser_reads_hydras_flags():
    args = hydra_private.command_line_parser().parse_args(["-m", "--cfg", "job", "seed=3"])
    assert (args.multirun, args.cfg, args.overrides) == (True, "job", ["seed=3"])


def test_run_and_report_is_wrapped_only_within_the_context():
    import hydra._internal.utils as hydra_utils

    calls = []
    original = hydra_utils.run_and_report
    with hydra_private.wrapped_run_and_report(lambda body: lambda: calls.append("wrapped") or body()):
        assert hydra_utils.run_and_report(lambda: 7) == 7
    assert hydra_utils.run_and_report is original and calls == ["wrapped"]
