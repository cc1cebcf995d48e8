"""Hydra's Ray launcher runs a sweep locally (only where the [ray] extra is installed: `make ray-test`)."""

import pytest

from tests.conftest import read_json

pytest.importorskip("ray", reason="the [ray] extra is not installed; `make ray-test` installs it in .venv-ray")
pytestmark = pytest.mark.ray


def test_ray_launcher_runs_every_job_and_summarises(cli, toy_args, tmp_path):
    sweep = tmp_path / "sweep"
    result = cli(
        "-m",
        *toy_args,
        "+runner.fail_on_seed=1",
        "seed=range(3)",
        "hydra/launcher=ray",
        "+hydra.launcher.ray.init.num_cpus=2",
        "+hydra.launcher.ray.init.include_dashboard=false",
        f"hydra.sweep.dir={sweep}",
    )
    assert result.returncode == 1, result
    assert [read_json(sweep / str(i) / "status.json")["status"] for i in range(3)] == [
        "COMPLETED",
        "FAILED",
        "COMPLETED",
    ]
    assert "2 of 3 jobs completed" in (sweep / "summary.md").read_text()
