from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lfdkit.config import compose, project_root
from lfdkit.discovery import load_plugins

ROOT = project_root()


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


def run_cli(args: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    """``python -m lfdkit ARGS`` in ``cwd`` (so ``outputs/`` lands there)."""
    return subprocess.run(
        [sys.executable, "-m", "lfdkit", *args],
        cwd=cwd,
        env=_cli_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def start_cli(args: list[str], cwd: Path) -> subprocess.Popen[str]:
    """:func:`run_cli` started in the background (to signal it or run others beside it)."""
    return subprocess.Popen(
        [sys.executable, "-m", "lfdkit", *args],
        cwd=cwd,
        env=_cli_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
