"""Every `lfdkit ...` command and every runnable Python example in the README works."""

from __future__ import annotations

import os
import re
import shlex
from pathlib import Path

import pytest
from conftest import ROOT, run_cli

README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```(\w+)\n(.*?)```", README, flags=re.S)
#: The ``lfdkit`` commands of each ```bash block (continuation lines joined), run in order in
#: one folder, so a block can record data and then learn from it. ```console blocks are shown,
#: not run (long sweeps; their code paths are tested in the experiment tests).
COMMAND_BLOCKS = [
    commands
    for lang, body in BLOCKS[2:]
    if lang == "bash"
    and (
        commands := [
            line.strip()
            for line in body.replace("\\\n", " ").splitlines()
            if line.strip().startswith("lfdkit")
        ]
    )
]
#: Python examples that run as they are (the plugin skeleton has `...` bodies).
SNIPPETS = [body for lang, body in BLOCKS if lang == "python" and "..." not in body]


def test_readme_starts_with_install_and_test_commands() -> None:
    first, second = (body.strip() for lang, body in BLOCKS[:2])
    assert "pip install -c constraints.txt" in first and first.endswith("&& lfdkit")
    assert "pytest" in second
    ci = (ROOT / ".ci" / "run").read_text()
    assert first.replace("pip install", "pip install -q") in ci and second in ci


@pytest.mark.slow
@pytest.mark.parametrize("commands", COMMAND_BLOCKS, ids=lambda c: c[0][:60])
def test_readme_commands(commands: list[str], tmp_path: Path) -> None:
    for command in commands:
        args = shlex.split(command, comments=True)[1:]
        done = run_cli(args, tmp_path, base=())  # as written: no test base added
        assert done.returncode == 0, f"{command}\n{done.stderr[-3000:]}"


@pytest.mark.slow
@pytest.mark.parametrize("snippet", SNIPPETS)
def test_readme_python_example(snippet: str, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    exec(compile(snippet, "README.md", "exec"), {})
    assert os.listdir(tmp_path)
