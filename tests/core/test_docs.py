"""The plugin guide's code runs as written."""

import re
from pathlib import Path

from tests.conftest import ROOT, read_json, run_cli

GUIDE = ROOT / "docs" / "writing-a-plugin.md"


def blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", GUIDE.read_text(), flags=re.S)


def test_guide_code_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for block in blocks("python") + blocks("yaml"):
        target = re.match(r"# file: (\S+)\n", block)
        if target:
            Path(target.group(1)).parent.mkdir(parents=True, exist_ok=True)
            Path(target.group(1)).write_text(block)
    checks = [b for b in blocks("python") if not b.startswith("# file:")]
    assert len(checks) == 1
    exec(compile(checks[0], "guide-check", "exec"), {})

    commands = [line.removeprefix("$ embodied ").split() for block in blocks("console")
                for line in block.splitlines() if line.startswith("$ embodied")]
    listing = run_cli(*commands[0], cwd=tmp_path)
    assert listing.returncode == 0, listing
    assert "wander  [local:" in listing.stdout and "gain: float = 1.5" in listing.stdout
    run = run_cli(*commands[1], "hydra.run.dir=run", cwd=tmp_path)
    assert run.returncode == 0, run
    assert (tmp_path / "run" / "figures" / "trajectory.png").exists()
    assert read_json(tmp_path / "run" / "metrics.json")["steps"] == 100
    typo = run_cli(*commands[1], "+controller.gian=2", "hydra.run.dir=typo", cwd=tmp_path)
    assert typo.returncode == 2 and "Did you mean 'gain'" in typo.stderr, typo
