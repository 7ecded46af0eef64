"""The README's Python snippet runs as written, from a folder holding the project's scenarios/."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def readme_python() -> str:
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(encoding="utf-8"), re.S)
    assert len(blocks) == 1, "README.md must hold one Python snippet"
    return blocks[0]


@pytest.mark.jsbsim
def test_the_readme_python_snippet_runs(tmp_path, monkeypatch, capsys):
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios", target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    exec(compile(readme_python(), "README.md", "exec"), {"__name__": "readme"})
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("completed ")
    assert any(line.startswith("short period ") for line in printed)
    assert (tmp_path / "runs" / "f18-elevator-pulse" / "modes.json").is_file()
