"""Fault: GAN checkpoints that are truncated, garbage, or from another config.

Both kinds: the finished learner (``<run>/learner/``, loaded with ``learner.checkpoint=``) and
the training checkpoint (``<run>/checkpoint/last.pt``, continued with ``learner.resume=``).
Each must stop with a CheckpointError that names the file and what differs.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from conftest import compose

from lfdkit import Pipeline
from lfdkit.errors import CheckpointError, ConfigError
from lfdkit.learners.gan.learner import META_FILE, TRAINING_CHECKPOINT, WEIGHTS_FILE

BASE = ["experiment=gan_fast", "report.figures=false", "timing_repeats=1"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished gan_fast run dir (20 epochs, 2D handwriting '7')."""
    out = tmp_path_factory.mktemp("trained")
    Pipeline.from_config(compose(BASE), out).run()
    return out


def _copy(trained: Path, tmp_path: Path) -> Path:
    target = tmp_path / "run"
    shutil.copytree(trained, target)
    return target


def _truncate(path: Path, keep: float = 0.5) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


def _resume(run_dir: Path, *overrides: str) -> None:
    Pipeline.from_config(compose([*BASE, *overrides, f"learner.resume={run_dir}"])).fit()


def _load(learner_dir: Path, *overrides: str) -> None:
    Pipeline.from_config(compose([*BASE, *overrides, f"learner.checkpoint={learner_dir}"])).fit()


@pytest.mark.parametrize("damage", ["truncated", "empty", "text"])
def test_damaged_training_checkpoint(trained: Path, tmp_path: Path, damage: str) -> None:
    run = _copy(trained, tmp_path)
    checkpoint = run / TRAINING_CHECKPOINT
    if damage == "truncated":
        _truncate(checkpoint)
    elif damage == "empty":
        checkpoint.write_bytes(b"")
    else:
        checkpoint.write_text("epoch,loss\n1,0.5\n")
    with pytest.raises(
        CheckpointError, match=f"cannot read the GAN training checkpoint {checkpoint}"
    ) as error:
        _resume(run)
    reason = {"truncated": "truncated", "empty": "empty file", "text": "not a torch checkpoint"}
    assert reason[damage] in str(error.value)
    assert "weights_only" not in str(error.value)  # not torch's advice to unpickle it anyway


def test_training_checkpoint_from_other_learner_settings(trained: Path) -> None:
    with pytest.raises(CheckpointError, match="n_points=16 there, 24 here") as error:
        _resume(trained, "learner.n_points=24", "learner.width=64")
    assert "width=128 there, 64 here" in str(error.value)
    assert str(trained / TRAINING_CHECKPOINT) in str(error.value)
    # epochs may change: more epochs continue the training.
    _resume(trained, "learner.epochs=22")
    with pytest.raises(ConfigError, match="already trained 20 epochs.*raise learner.epochs"):
        _resume(trained, "learner.epochs=10")


@pytest.mark.parametrize(
    "overrides,match",
    [
        (["dataset.seed=3"], "other demonstrations"),
        (["dataset.shape=A"], r"classes \['7'\]; this run has 2-D demonstrations of \['A'\]"),
        (["dataset.as_3d=true", "preprocess=none"], "2-D demonstrations .* this run has 3-D"),
    ],
)
def test_training_checkpoint_from_other_data(
    trained: Path, overrides: list[str], match: str
) -> None:
    with pytest.raises(CheckpointError, match=match):
        _resume(trained, *overrides)


@pytest.mark.parametrize("file", [WEIGHTS_FILE, META_FILE])
def test_truncated_finished_learner(trained: Path, tmp_path: Path, file: str) -> None:
    run = _copy(trained, tmp_path)
    _truncate(run / "learner" / file)
    with pytest.raises(CheckpointError, match=str(run / "learner")):
        _load(run / "learner")
    with pytest.raises(CheckpointError, match=str(run / "learner")):
        Pipeline.from_run_dir(run)


def test_finished_learner_with_other_network_settings(trained: Path) -> None:
    with pytest.raises(CheckpointError, match="n_points=16 there, 32 here"):
        _load(trained / "learner", "learner.n_points=32")


def test_finished_learner_on_data_of_other_dims(trained: Path) -> None:
    with pytest.raises(CheckpointError, match="makes 2-D trajectories.*are 3-D"):
        _load(trained / "learner", "dataset.as_3d=true", "preprocess=none")


def test_missing_learner_folder(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match=str(tmp_path / "nowhere")):
        _load(tmp_path / "nowhere")
