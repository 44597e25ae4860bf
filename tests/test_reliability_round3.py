"""Faults of the third black-box attack (issue 25), one section per class of defect.

Each test injects members of one class and checks the shared mechanism that now handles them
all: one line (an :class:`~lfdkit.errors.LfdError`) naming the file or key, never a traceback,
a hang, data written outside the run dir, or a result that claims what it does not hold.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import signal
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from conftest import compose, run_cli

from lfdkit import Pipeline, report
from lfdkit.errors import CheckpointError, DataError, LfdError, OutputError

#: Two short 2D demonstrations of one class, for the files dataset.
LINE = np.column_stack([np.linspace(0.0, 10.0, 30), np.linspace(0.0, 5.0, 30) ** 2])
MEAN_RUN = ["learner=mean", "generaliser=none", "robot=none", "preprocess=planar"]


@pytest.fixture
def no_hang() -> Iterator[None]:
    """Fail the test (instead of waiting forever) when its body blocks for 20 s."""

    def expired(signum: int, frame: object) -> None:
        raise TimeoutError("blocked for 20 s (waiting on a FIFO?)")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(20)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _plant(path: Path, kind: str, victim: Path) -> None:
    """Put ``kind`` (a symlink to ``victim``, a folder or a FIFO) at ``path``."""
    if kind == "symlink":
        path.symlink_to(victim)
    elif kind == "folder":
        path.mkdir()
    else:
        os.mkfifo(path)


def _demos(folder: Path, n: int = 2, label: str = "A") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for k in range(n):
        np.save(folder / f"{label}_{k}.npy", LINE + k)
    return folder


# -- 1. files lfdkit writes, where something else already stands -----------------------------


@pytest.mark.parametrize("kind", ["symlink", "folder", "fifo"])
def test_a_lock_file_that_is_no_file_is_refused_not_written_through(
    tmp_path: Path, kind: str, no_hang: None
) -> None:
    out = tmp_path / "run"
    out.mkdir()
    victim = tmp_path / "precious.txt"
    victim.write_text("precious")
    _plant(out / report.LOCK_FILE, kind, victim)
    with (
        pytest.raises(OutputError, match=f"{out / report.LOCK_FILE} is a") as caught,
        report.claim(out),
    ):
        pass
    assert "\n" not in str(caught.value)
    assert victim.read_text() == "precious"


@pytest.mark.parametrize("kind", ["symlink", "folder", "fifo"])
def test_atomic_writes_never_follow_a_link_or_replace_a_foreign_file(
    tmp_path: Path, kind: str, no_hang: None
) -> None:
    from lfdkit.atomic import write_text

    victim = tmp_path / "precious.txt"
    victim.write_text("precious")
    target = tmp_path / "metrics.json"
    _plant(target, kind, victim)
    with pytest.raises(OutputError, match=f"{target} is a"):
        write_text(target, "{}")
    assert victim.read_text() == "precious"
    # A link planted under the temporary name (it is predictable: .NAME.PID.tmp.SUFFIX) is
    # replaced by a file of lfdkit's own, not written through.
    other = tmp_path / "report.json"
    (tmp_path / f".report.{os.getpid()}.tmp.json").symlink_to(victim)
    write_text(other, "{}")
    assert other.read_text() == "{}" and victim.read_text() == "precious"
    assert not other.is_symlink()


def test_a_learner_folder_that_is_a_link_is_not_replaced(cfg, tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "keep.txt").write_text("keep")
    out = tmp_path / "run"
    out.mkdir()
    (out / "learner").symlink_to(elsewhere)
    with pytest.raises(OutputError, match=f"{out / 'learner'} is a symbolic link"):
        Pipeline.from_config(cfg(*MEAN_RUN, "timing_repeats=1"), out).run()
    assert (elsewhere / "keep.txt").read_text() == "keep" and (out / "learner").is_symlink()
    assert report.status(out) == report.UNFINISHED


@pytest.mark.slow
def test_the_cli_refuses_a_linked_lock_with_one_line(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    victim = tmp_path / "precious.txt"
    victim.write_text("precious")
    (out / report.LOCK_FILE).symlink_to(victim)
    done = run_cli([f"hydra.run.dir={out}", "timing_repeats=1"], tmp_path)
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith("lfdkit: error: ") and "Traceback" not in done.stderr
    assert victim.read_text() == "precious"


# -- 2. files lfdkit reads that are not regular files ----------------------------------------


@pytest.fixture(scope="module")
def gan_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished GAN run dir (gan_fast, 2 epochs)."""
    out = tmp_path_factory.mktemp("gan") / "run"
    base = ["experiment=gan_fast", "learner.epochs=2", "learner.min_epochs=1"]
    Pipeline.from_config(compose([*base, "report.figures=false", "timing_repeats=1"]), out).run()
    return out


@pytest.fixture(scope="module")
def mean_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished run dir of the mean learner (experiment=quick)."""
    out = tmp_path_factory.mktemp("mean") / "run"
    Pipeline.from_config(compose(["timing_repeats=1"]), out).run()
    return out


def _copy(run: Path, tmp_path: Path) -> Path:
    target = tmp_path / "copy"
    shutil.copytree(run, target)
    return target


@pytest.mark.parametrize(
    ("run_name", "file"),
    [
        ("gan_run", "learner/learner.json"),
        ("gan_run", "learner/gan.pt"),
        ("gan_run", "config.yaml"),
        ("mean_run", "learner/learner.json"),
        ("mean_run", "learner/model.npz"),
        ("mean_run", "preprocess_state.npz"),
    ],
)
@pytest.mark.parametrize("kind", ["fifo", "folder"])
def test_a_checkpoint_file_that_is_no_file_is_named_not_waited_on(
    request: pytest.FixtureRequest,
    tmp_path: Path,
    run_name: str,
    file: str,
    kind: str,
    no_hang: None,
) -> None:
    run = _copy(request.getfixturevalue(run_name), tmp_path)
    (run / file).unlink()
    _plant(run / file, kind, run)
    with pytest.raises(CheckpointError) as caught:
        Pipeline.from_run_dir(run)
    message = str(caught.value)
    assert str(run / file) in message and "\n" not in message, message
    assert ("FIFO" if kind == "fifo" else "folder") in message


def test_report_files_that_are_no_files_are_not_finished_reports(
    mean_run: Path, tmp_path: Path, no_hang: None
) -> None:
    run = _copy(mean_run, tmp_path)
    (run / "metrics.json").unlink()
    os.mkfifo(run / "metrics.json")
    assert report.status(run) == report.DAMAGED
    with pytest.raises(DataError, match="not a finished report"):
        report.read(run)


# -- 3. sizes an array file claims -----------------------------------------------------------


def _npy_claiming(shape: tuple[int, ...]) -> bytes:
    """A 144-byte ``.npy`` whose header claims an array of ``shape`` (float64)."""
    from numpy.lib import format as npy

    stream = io.BytesIO()
    npy.write_array_header_1_0(stream, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return stream.getvalue() + bytes(16)


@pytest.mark.parametrize("suffix", [".npy", ".npz"])
def test_an_array_header_claiming_terabytes_is_refused_before_reading(
    cfg, tmp_path: Path, suffix: str
) -> None:
    demos = _demos(tmp_path / "demos")
    bad = demos / f"A_9{suffix}"
    if suffix == ".npy":
        bad.write_bytes(_npy_claiming((10**12, 2)))
    else:
        with zipfile.ZipFile(bad, "w") as archive:
            archive.writestr("positions.npy", _npy_claiming((10**12, 2)))
    node = cfg(*MEAN_RUN, "dataset=files", f"dataset.path={demos}")
    with pytest.raises(DataError, match=r"claims an array of shape \(1000000000000, 2\)") as caught:
        Pipeline.from_config(node).validate()
    assert str(bad) in str(caught.value) and "truncated or corrupt" in str(caught.value)


def test_a_compressed_archive_is_held_to_its_uncompressed_size(
    cfg, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from lfdkit.datasets import files

    monkeypatch.setattr(files, "MAX_FILE_BYTES", 1 << 20)  # 1 MiB, as 1 GiB is for real files
    demos = _demos(tmp_path / "demos")
    bomb = demos / "A_9.npz"
    positions = np.zeros((200_000, 2))  # 3.2 MB of zeros: a few kB compressed
    np.savez_compressed(bomb, positions=positions)
    assert bomb.stat().st_size < 1 << 20
    node = cfg(*MEAN_RUN, "dataset=files", f"dataset.path={demos}")
    with pytest.raises(DataError, match=r"A_9.npz holds arrays of .* \(uncompressed\), more than"):
        Pipeline.from_config(node).validate()


def test_a_checkpoint_archive_claiming_terabytes_is_a_checkpoint_error(
    mean_run: Path, tmp_path: Path
) -> None:
    run = _copy(mean_run, tmp_path)
    state = run / "preprocess_state.npz"
    with zipfile.ZipFile(state, "w") as archive:
        archive.writestr("steps.npy", _npy_claiming((10**12,)))
    with pytest.raises(CheckpointError, match=f"{state} cannot be read .*claims an array"):
        Pipeline.from_run_dir(run)


# -- 5. checkpoints and run dirs edited by hand ----------------------------------------------


def _edit_meta(path: Path, key: str, value: object) -> None:
    meta = json.loads(path.read_text())
    meta[key] = value
    path.write_text(json.dumps(meta))


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("output_points", [10**10], "'output_points' [0] = 10000000000 points would take"),
        ("durations", [-1.0], "'durations' [0] should be a finite number > 0"),
        ("durations", [0.0], "'durations' [0] should be a finite number > 0"),
    ],
)
def test_a_hand_edited_gan_meta_is_blamed_with_its_key(
    gan_run: Path, tmp_path: Path, key: str, value: object, needle: str
) -> None:
    run = _copy(gan_run, tmp_path)
    meta = run / "learner" / "learner.json"
    _edit_meta(meta, key, value)
    with pytest.raises(CheckpointError) as caught:
        Pipeline.from_run_dir(run).generate()
    assert str(meta) in str(caught.value) and needle in str(caught.value), caught.value


def test_gan_weights_with_nan_blame_the_checkpoint(gan_run: Path, tmp_path: Path) -> None:
    import torch

    run = _copy(gan_run, tmp_path)
    weights_file = run / "learner" / "gan.pt"
    weights = torch.load(weights_file, weights_only=True)
    weights["generator"]["net.0.weight"][0, 0] = float("nan")
    torch.save(weights, weights_file)
    with pytest.raises(CheckpointError, match=r"gan.pt is damaged: key 'generator.net.0.weight'"):
        Pipeline.from_run_dir(run)


def test_a_gan_class_without_label_loads_and_generates(gan_run: Path, tmp_path: Path) -> None:
    run = _copy(gan_run, tmp_path)
    _edit_meta(run / "learner" / "learner.json", "labels", [None])
    from lfdkit.learners.gan.learner import GanLearner

    learner = GanLearner.load(run / "learner")
    assert learner.labels == [None]
    assert learner.generate().label is None and learner.generate(None).n_points > 1


@pytest.mark.parametrize("file", ["learner/learner.json", "config.yaml", "metrics.json"])
def test_a_file_nested_too_deep_is_damaged_not_a_recursion_error(
    gan_run: Path, tmp_path: Path, file: str
) -> None:
    run = _copy(gan_run, tmp_path)
    (run / file).write_text("[" * 100_000 + "]" * 100_000)
    if file == "metrics.json":
        assert report.status(run) == report.DAMAGED
        return
    with pytest.raises(CheckpointError, match="nests its values too deep") as caught:
        Pipeline.from_run_dir(run)
    assert str(run / file) in str(caught.value)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[]", "it holds list"),
        ("", "it holds NoneType"),
        ("dataset: {name: handwriting}\n", "key 'representation'"),
        ("a: [\n", "is not valid YAML"),
    ],
)
def test_a_damaged_run_config_is_one_checkpoint_error(
    mean_run: Path, tmp_path: Path, text: str, needle: str
) -> None:
    run = _copy(mean_run, tmp_path)
    (run / "config.yaml").write_text(text)
    with pytest.raises(CheckpointError, match=needle) as caught:
        Pipeline.from_run_dir(run)
    assert str(run / "config.yaml") in str(caught.value) and "\n" not in str(caught.value)


def test_a_run_config_without_learner_names_the_key(mean_run: Path, tmp_path: Path) -> None:
    import yaml

    run = _copy(mean_run, tmp_path)
    config = yaml.safe_load((run / "config.yaml").read_text())
    del config["learner"]
    (run / "config.yaml").write_text(yaml.safe_dump(config))
    with pytest.raises(CheckpointError, match="key 'learner' should be a mapping"):
        Pipeline.from_run_dir(run)


def test_report_read_without_trajectories_names_the_file(mean_run: Path, tmp_path: Path) -> None:
    run = _copy(mean_run, tmp_path)
    (run / "trajectories.npz").unlink()
    with pytest.raises(CheckpointError, match=f"{run / 'trajectories.npz'} is missing"):
        report.read(run)
    (run / "trajectories.npz").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(CheckpointError, match=f"{run / 'trajectories.npz'} cannot be read"):
        report.read(run)
    assert isinstance(CheckpointError("x"), LfdError)
