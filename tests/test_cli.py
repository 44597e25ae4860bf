"""The ``lfdkit`` command in a subprocess, as a user runs it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import run_cli

pytestmark = pytest.mark.slow


def reports(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.rglob("metrics.json"))


def test_default_run(tmp_path: Path) -> None:
    done = run_cli([], tmp_path)
    assert done.returncode == 0, done.stderr
    (run,) = reports(tmp_path / "outputs")
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["label"] == "7" and (run / "trajectories.npz").is_file()
    assert "report in" in done.stderr + done.stdout


def test_two_job_multirun(tmp_path: Path) -> None:
    done = run_cli(["-m", "dataset=lasa", "dataset.shape=Angle,GShape"], tmp_path)
    assert done.returncode == 0, done.stderr
    runs = reports(tmp_path / "outputs" / "multirun")
    labels = sorted(json.loads((r / "metrics.json").read_text())["label"] for r in runs)
    assert labels == ["Angle", "GShape"]


@pytest.mark.parametrize(
    "args,match",
    [
        (["dataset.shape=Q"], "shape 'Q' is not a built-in character"),
        (["learner.name=meen"], "unknown learner 'meen'. Did you mean 'mean'"),
        (["dataset=lasa", "dataset.shape=Sshap"], "Did you mean 'Sshape'"),
        (["preprocess.filters.resample.n_points=1"], "n_points must be >= 2"),
        (["dataset=files", "dataset.path=/nonexistent"], "does not exist"),
        (["learner=meen"], "Could not find 'learner/meen'. Did you mean 'mean'?"),
        (["dataset.foo=1"], "Could not override 'dataset.foo'"),
        (["timing_repeats=abc"], "timing_repeats = 'abc' should be an integer in [1, 10000]"),
        (["dataset=files"], "Missing mandatory value: path"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path: Path, args: list[str], match: str) -> None:
    done = run_cli(args, tmp_path)
    assert done.returncode == 2
    lines = [line for line in done.stderr.splitlines() if line.startswith("lfdkit: error:")]
    assert len(lines) == 1 and match in lines[0]
    assert "Traceback" not in done.stderr
    assert reports(tmp_path) == []


def test_plugins_listing_and_help(tmp_path: Path) -> None:
    done = run_cli(["plugins"], tmp_path)
    assert done.returncode == 0, done.stderr
    rows = dict(line.split(None, 1) for line in done.stdout.splitlines())
    assert "handwriting" in rows["datasets"] and "svd_plane" in rows["filters"]
    assert "mean" in rows["learners"] and "dca" in rows["metrics"]
    assert "savgol" in rows["filters"]  # the repository's plugins/ folder is listed too
    bad = run_cli(["plugins", "learner=meen"], tmp_path)
    assert (
        bad.returncode == 2 and bad.stderr.count("\n") == 1 and "Did you mean 'mean'" in bad.stderr
    )
    helped = run_cli(["--help"], tmp_path)
    assert helped.returncode == 0 and "lfdkit plugins" in helped.stdout
    assert "dataset: files, handwriting, lasa" in helped.stdout
