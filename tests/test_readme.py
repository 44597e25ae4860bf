"""Every `lfdkit ...` command and every runnable Python example in the README and the docs
works, the README stays short, every relative link resolves, and the docs site builds."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import unicodedata
from pathlib import Path

import pytest
from conftest import ROOT, run_cli

README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
PAGES = [README, *DOCS]
#: README.md is the short entry point; the rest lives in docs/.
README_MAX_LINES = 200


def _blocks(path: Path) -> list[tuple[str, str]]:
    """``(language, body)`` of every fenced code block of ``path``."""
    return re.findall(r"```(\w+)\n(.*?)```", path.read_text(), flags=re.S)


def _name(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


BLOCKS = _blocks(README)


def _commands(body: str) -> list[str]:
    """The ``lfdkit`` commands of a ```bash block (continuation lines joined)."""
    lines = (line.strip() for line in body.replace("\\\n", " ").splitlines())
    return [line for line in lines if line.startswith("lfdkit")]


def _runnable(path: Path) -> list[tuple[str, str]]:
    """The blocks of ``path`` the tests run: all but the README's first two (the install and
    test commands, checked below and run by CI)."""
    blocks = _blocks(path)
    return blocks[2:] if path == README else blocks


def _unique(items: list[tuple[str, object]]) -> list[tuple[str, object]]:
    """``(page, item)`` pairs, each item once (a block shown on two pages runs once)."""
    seen: set[str] = set()
    kept = []
    for page, item in items:
        key = repr(item)
        if key not in seen:
            seen.add(key)
            kept.append((page, item))
    return kept


#: The ``lfdkit`` commands of each ```bash block of the README and the docs, run in order in one
#: folder, so a block can record data and then learn from it. Commands that take minutes, need
#: a cluster or fail on purpose are shown in ```text blocks, which are not run.
COMMAND_BLOCKS = _unique(
    [
        (_name(page), commands)
        for page in PAGES
        for lang, body in _runnable(page)
        if lang == "bash" and (commands := _commands(body))
    ]
)
#: Python examples that run as they are (the plugin skeleton has `...` bodies).
SNIPPETS = _unique(
    [
        (_name(page), body)
        for page in PAGES
        for lang, body in _blocks(page)
        if lang == "python" and "..." not in body
    ]
)


def test_readme_starts_with_install_and_test_commands() -> None:
    first, second = (body.strip() for lang, body in BLOCKS[:2])
    assert "pip install -c constraints.txt" in first and first.endswith("&& lfdkit")
    assert "pytest" in second
    ci = (ROOT / ".ci" / "run").read_text()
    assert first.replace("pip install", "pip install -q") in ci and second in ci


def test_readme_is_short() -> None:
    lines = len(README.read_text().splitlines())
    assert lines <= README_MAX_LINES, f"README.md has {lines} lines; move detail into docs/"


def test_docs_blocks_are_run_or_marked_as_text() -> None:
    """```console blocks used to be shown and never run: each block is now ```bash (run),
    ```python (run unless a skeleton), or ```text (an example, not run)."""
    shown = [_name(page) for page in PAGES for lang, _ in _blocks(page) if lang == "console"]
    assert not shown, f"```console blocks in {shown}: make them ```bash or ```text"
    assert COMMAND_BLOCKS and SNIPPETS


def _slug(heading: str) -> str:
    """The anchor Python-Markdown's ``toc`` gives a heading (its default ``slugify``)."""
    text = unicodedata.normalize("NFKD", heading).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def _anchors(path: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.S)
    return {_slug(m) for m in re.findall(r"^#+\s+(.*?)\s*$", text, flags=re.M)}


def _links(path: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.S)  # not inside code blocks
    text = re.sub(r"`[^`\n]*`", "", text)  # nor inline code
    return re.findall(r"\[[^\]]*\]\(([^)\s]+)\)", text)


@pytest.mark.parametrize("page", PAGES, ids=_name)
def test_relative_links_resolve(page: Path) -> None:
    broken = []
    for link in _links(page):
        if re.match(r"[a-z][a-z0-9+.-]*:", link):  # https:, mailto:
            continue
        target, _, anchor = link.partition("#")
        file = (page.parent / target).resolve() if target else page
        if not file.is_file():
            broken.append(f"{link} (no file {file})")
        elif anchor and file.suffix == ".md" and anchor not in _anchors(file):
            broken.append(f"{link} (no heading '#{anchor}' in {_name(file)})")
    assert not broken, f"{_name(page)}: broken links: {broken}"


def test_mkdocs_build_strict(tmp_path: Path) -> None:
    for module in ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers.python"):
        pytest.importorskip(module, reason=f"{module} is not installed (the dev extra has it)")
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
        cwd=ROOT,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    for page in DOCS:
        built = tmp_path / "site" / ("" if page.stem == "index" else page.stem) / "index.html"
        assert built.is_file(), f"{_name(page)} was not built"
    assert "lfdkit.pipeline.Pipeline" in (tmp_path / "site" / "api" / "index.html").read_text()


@pytest.mark.slow
@pytest.mark.parametrize(
    "page,commands", COMMAND_BLOCKS, ids=[f"{p}:{c[0][:60]}" for p, c in COMMAND_BLOCKS]
)
def test_readme_commands(page: str, commands: list[str], tmp_path: Path) -> None:
    for command in commands:
        args = shlex.split(command, comments=True)[1:]
        done = run_cli(args, tmp_path, base=())  # as written: no test base added
        assert done.returncode == 0, f"{page}: {command}\n{done.stderr[-3000:]}"


@pytest.mark.slow
@pytest.mark.parametrize(
    "page,snippet", SNIPPETS, ids=[f"{p}:{i}" for i, (p, _) in enumerate(SNIPPETS)]
)
def test_readme_python_example(page: str, snippet: str, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    exec(compile(snippet, page, "exec"), {})
    assert os.listdir(tmp_path)
