"""Fault: GAN checkpoints that are truncated, garbage, or from another config.

Both kinds: the finished learner (``<run>/learner/``, loaded with ``checkpoint.load=``) and
the training checkpoint (``<run>/checkpoint/last.pt``, continued with ``checkpoint.resume=``).
Each must stop with a CheckpointError that names the file and what differs.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import torch
from conftest import compose

from lfdkit import Pipeline
from lfdkit.errors import CheckpointError, ConfigError
from lfdkit.learners.gan.learner import META_FILE, WEIGHTS_FILE
from lfdkit.rundir import TRAINING_CHECKPOINT

# min_epochs=20: the run trains all 20 epochs (the stop rule would end it sooner)
BASE = ["experiment=gan_fast", "learner.min_epochs=20", "report.figures=false", "timing_repeats=1"]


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
    Pipeline.from_config(compose([*BASE, *overrides, f"checkpoint.resume={run_dir}"])).fit()


def _load(learner_dir: Path, *overrides: str) -> None:
    Pipeline.from_config(compose([*BASE, *overrides, f"checkpoint.load={learner_dir}"])).fit()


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


# -- hand-edited checkpoints: structure validated against a schema before use --------------


def _edit_json(path: Path, change) -> None:
    meta = json.loads(path.read_text())
    path.write_text(json.dumps(change(meta)))


def _edit_torch(path: Path, change) -> None:
    payload = torch.load(path, map_location="cpu", weights_only=True)
    torch.save(change(payload), path)


def _without(node: dict, *keys: str) -> dict:
    *parents, last = keys
    inner = node
    for key in parents:
        inner = inner[key]
    del inner[last]
    return node


def _set(node: dict, keys: tuple[str, ...], value) -> dict:
    *parents, last = keys
    inner = node
    for key in parents:
        inner = inner[key]
    inner[last] = value
    return node


#: name -> (file under the run dir, editor, the key the error must name)
HAND_EDITS = {
    "meta without scale": ("learner/learner.json", lambda m: _without(m, "scale"), "'scale' is missing"),
    "meta without params": ("learner/learner.json", lambda m: _without(m, "params"), "'params' is missing"),
    "meta with extra params": (
        "learner/learner.json", lambda m: _set(m, ("params", "colour"), "red"), "['colour'] unknown"),
    "meta param of another type": (
        "learner/learner.json", lambda m: _set(m, ("params", "width"), "big"), "'width' = 'big'"),
    "meta labels a dict": ("learner/learner.json", lambda m: _set(m, ("labels",), {"7": 0}), "'labels' should be a list"),
    "meta a list": ("learner/learner.json", lambda m: [m], "'(top level)' should be a mapping"),
    "meta centre of other dims": (
        "learner/learner.json", lambda m: _set(m, ("centre",), [0.0]), "'centre' has 1 coordinates for n_dims=2"),
    "meta NaN duration": ("learner/learner.json", lambda m: _set(m, ("durations",), [float("nan")]), "'durations' [0]"),
    "weights a list": ("learner/gan.pt", lambda w: [w], "'(top level)' should be a mapping"),
    "weights without a tensor": (
        "learner/gan.pt", lambda w: _without(w, "generator", "net.0.weight"), "'generator.net.0.weight' is missing"),
    "weights of other shape": (
        "learner/gan.pt", lambda w: _set(w, ("generator", "net.0.weight"), torch.zeros(3, 3)), "has shape (3, 3), the networks need"),
    "weights with extra tensor": (
        "learner/gan.pt", lambda w: _set(w, ("discriminator", "extra"), torch.zeros(1)), "holds tensors the networks lack: ['extra']"),
    "training without rng": (TRAINING_CHECKPOINT, lambda p: _without(p, "snapshot", "rng"), "'snapshot.rng' is missing"),
    "training rng of wrong size": (
        TRAINING_CHECKPOINT, lambda p: _set(p, ("snapshot", "rng"), torch.zeros(7, dtype=torch.uint8)), "'snapshot.rng' should have"),
    "training rng of wrong type": (
        TRAINING_CHECKPOINT, lambda p: _set(p, ("snapshot", "rng"), [1, 2, 3]), "'snapshot.rng' should be a tensor"),
    "training optimiser groups a string": (
        TRAINING_CHECKPOINT, lambda p: _set(p, ("snapshot", "trainer", "opt_g", "param_groups"), "x"), "'snapshot.trainer.opt_g.param_groups' should be a list"),
    "training networks a list": (
        TRAINING_CHECKPOINT, lambda p: _set(p, ("snapshot", "trainer", "G"), []), "'snapshot.trainer.G' should be a mapping"),
    "training without a param": (TRAINING_CHECKPOINT, lambda p: _without(p, "params", "width"), "['width'] missing"),
    "training meta without scale": (TRAINING_CHECKPOINT, lambda p: _without(p, "meta", "scale"), "'meta.scale' is missing"),
    "training moment of other shape": (
        TRAINING_CHECKPOINT, lambda p: _set(p, ("snapshot", "trainer", "opt_d", "state", 0, "exp_avg"), torch.zeros(2)), "'snapshot.trainer.opt_d.state.0.exp_avg' has shape (2,)"),
    "training epoch negative": (TRAINING_CHECKPOINT, lambda p: _set(p, ("snapshot", "epoch"), -3), "'snapshot.epoch' should be an integer >= 0"),
}  # fmt: skip


@pytest.mark.parametrize("edit", list(HAND_EDITS))
def test_a_hand_edited_checkpoint_names_the_file_and_key(
    trained: Path, tmp_path: Path, edit: str
) -> None:
    name, change, needle = HAND_EDITS[edit]
    run = _copy(trained, tmp_path)
    path = run / name
    (_edit_json if path.suffix == ".json" else _edit_torch)(path, change)
    with pytest.raises(CheckpointError) as caught:
        _resume(run) if name == TRAINING_CHECKPOINT else _load(run / "learner")
    message = str(caught.value)
    assert str(path) in message and needle in message and "\n" not in message, message
