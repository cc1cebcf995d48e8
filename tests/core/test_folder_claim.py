"""A run folder holding another config's run is refused before anything of the new run is written."""

import json

from omegaconf import OmegaConf

from tests.conftest import run_cli


def test_a_folder_of_another_configs_run_is_refused_and_left_as_it_was(toy_args, tmp_path):
    out = tmp_path / "run"
    first = run_cli(*toy_args, "seed=0", f"hydra.run.dir={out}")
    assert first.returncode == 0, first
    before = {name: (out / name).read_text() for name in ("manifest.json", "status.json", "metrics.json")}

    other = run_cli(*toy_args, "seed=7", f"hydra.run.dir={out}")
    assert other.returncode == 2, other
    line = other.stderr.strip().splitlines()[-1]
    assert line.startswith(f"error: {out} holds a run of another config") and "embodied resume" in line
    assert {name: (out / name).read_text() for name in before} == before  # manifest, status, metrics untouched
    assert OmegaConf.load(out / ".hydra" / "config.yaml").seed == 0  # the record says what ran there

    again = run_cli(*toy_args, "seed=0", f"hydra.run.dir={out}")  # the same config may run there again
    assert again.returncode == 0, again
    assert json.loads((out / "metrics.json").read_text()) == json.loads(before["metrics.json"])
