from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lfdkit.config import compose as compose_config
from lfdkit.config import project_root
from lfdkit.discovery import load_plugins

ROOT = project_root()
#: The base of the tests' runs: ``experiment=quick`` (2D handwriting, mean learner, no
#: generaliser, no robot), so that a test names only what it is about. The default run (the
#: paper's whole pipeline) is tested on its own, with ``base=()``. Figures are off (drawing
#: them is most of a quick run's time): the tests about figures add ``report.figures=true``.
QUICK = ("experiment=quick", "report.figures=false")
#: Sub-commands of ``lfdkit``, which take no overrides base.
COMMANDS = ("plugins", "summary", "record", "show", "eval")


def with_base(args: list[str] | tuple[str, ...], base: tuple[str, ...] = QUICK) -> list[str]:
    """``args`` after ``base``, unless ``args`` run a sub-command or choose an experiment."""
    args = list(args)
    if (args and args[0] in COMMANDS) or any(a.startswith("experiment=") for a in args):
        return args
    flags = [a for a in args if a.startswith("-")]  # Hydra takes its flags before overrides
    return [*flags, *base, *(a for a in args if not a.startswith("-"))]


def compose(overrides: list[str] | tuple[str, ...] = (), base: tuple[str, ...] = QUICK):
    """The run config of ``overrides`` on top of ``base`` (``experiment=quick``)."""
    return compose_config(with_base(overrides, base))


@pytest.fixture(scope="session", autouse=True)
def _plugins() -> None:
    load_plugins()


@pytest.fixture
def cfg():
    """``cfg(overrides...)`` composes the run config as the CLI would."""

    def make(*overrides: str):
        return compose(list(overrides))

    return make


def _cli_env() -> dict[str, str]:
    return {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "HYDRA_FULL_ERROR": "0"}


def run_cli(
    args: list[str], cwd: Path, timeout: float = 600, base: tuple[str, ...] = QUICK
) -> subprocess.CompletedProcess:
    """``python -m lfdkit ARGS`` in ``cwd`` (so ``outputs/`` lands there), on top of ``base``."""
    return subprocess.run(
        [sys.executable, "-m", "lfdkit", *with_base(args, base)],
        cwd=cwd,
        env=_cli_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def start_cli(args: list[str], cwd: Path, base: tuple[str, ...] = QUICK) -> subprocess.Popen[str]:
    """:func:`run_cli` started in the background (to signal it or run others beside it)."""
    return subprocess.Popen(
        [sys.executable, "-m", "lfdkit", *with_base(args, base)],
        cwd=cwd,
        env=_cli_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
