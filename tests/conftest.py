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


def run_cli(args: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    """``python -m lfdkit ARGS`` in ``cwd`` (so ``outputs/`` lands there)."""
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "HYDRA_FULL_ERROR": "0"}
    return subprocess.run(
        [sys.executable, "-m", "lfdkit", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
