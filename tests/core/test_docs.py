"""The plugin guide's code runs as written."""

import re
from pathlib import Path

from tests.conftest import ROOT, run_cli

GUIDE = ROOT / "docs" / "writing-a-plugin.md"


def blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", GUIDE.read_text(), flags=re.S)


def test_guide_code_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    python = blocks("python")
    assert len(python) == 2
    target = re.match(r"# file: (\S+)\n", python[0]).group(1)
    Path(target).parent.mkdir(parents=True)
    Path(target).write_text(python[0])
    exec(compile(python[1], "guide-check", "exec"), {})

    commands = [line.removeprefix("$ embodied ").split() for block in blocks("console")
                for line in block.splitlines() if line.startswith("$ embodied")]
    listing = run_cli(*commands[0], cwd=tmp_path)
    assert listing.returncode == 0, listing
    assert "wander  [local:" in listing.stdout and "gain: float = 1.5" in listing.stdout
    preview = run_cli("--cfg", "job", *commands[1], cwd=tmp_path)
    assert preview.returncode == 0, preview
    assert "plugin: wander" in preview.stdout and "gain: 2.0" in preview.stdout
