"""Faults of the third black-box attack (issue 25), one section per class of defect.

Each test injects members of one class and checks the shared mechanism that now handles them
all: one line (an :class:`~lfdkit.errors.LfdError`) naming the file or key, never a traceback,
a hang, data written outside the run dir, or a result that claims what it does not hold.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import threading
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from conftest import compose, run_cli

from lfdkit import Pipeline, report
from lfdkit.errors import CheckpointError, DataError, LfdError, OutputError

#: Two short 2D demonstrations of one class, for the files dataset.
LINE = np.column_stack([np.linspace(0.0, 10.0, 30), np.linspace(0.0, 5.0, 30) ** 2])
MEAN_RUN = ["learner=mean", "generaliser=none", "robot=none", "preprocess=planar"]


def _within(
    call: Callable[[], object], fifos: tuple[Path, ...] = (), seconds: float = 20
) -> object:
    """``call()``, run in a thread: a call that blocks for ``seconds`` (waiting on one of the
    ``fifos``: a C library's ``open`` cannot be interrupted) fails the test, after the FIFOs
    are opened for writing to let the thread go."""
    outcome: dict[str, object] = {}

    def target() -> None:
        try:
            outcome["value"] = call()
        except BaseException as err:  # handed to the test's thread
            outcome["error"] = err

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        for fifo in fifos:
            with contextlib.suppress(OSError):
                os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        thread.join(5)
        pytest.fail(f"blocked for {seconds} s, waiting on {[str(f) for f in fifos]}")
    if "error" in outcome:
        raise outcome["error"]  # type: ignore[misc]
    return outcome.get("value")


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
    tmp_path: Path, kind: str
) -> None:
    out = tmp_path / "run"
    out.mkdir()
    victim = tmp_path / "precious.txt"
    victim.write_text("precious")
    _plant(out / report.LOCK_FILE, kind, victim)

    def claim() -> None:
        with report.claim(out):
            pass

    with pytest.raises(OutputError, match=f"{out / report.LOCK_FILE} is a") as caught:
        _within(claim, (out / report.LOCK_FILE,))
    assert "\n" not in str(caught.value)
    assert victim.read_text() == "precious"


@pytest.mark.parametrize("kind", ["symlink", "folder", "fifo"])
def test_atomic_writes_never_follow_a_link_or_replace_a_foreign_file(
    tmp_path: Path, kind: str
) -> None:
    from lfdkit.atomic import write_text

    victim = tmp_path / "precious.txt"
    victim.write_text("precious")
    target = tmp_path / "metrics.json"
    _plant(target, kind, victim)
    with pytest.raises(OutputError, match=f"{target} is a"):
        _within(lambda: write_text(target, "{}"), (target,))
    assert victim.read_text() == "precious"
    # A link planted under the temporary name (it is predictable: .NAME.PID.tmp.SUFFIX) is
    # replaced by a file of lfdkit's own, not written through.
    other = tmp_path / "report.json"
    (tmp_path / f".report.{os.getpid()}.tmp.json").symlink_to(victim)
    write_text(other, "{}")
    assert other.read_text() == "{}" and victim.read_text() == "precious"
    assert not other.is_symlink()


@pytest.mark.parametrize(
    "name", ["metrics.json", "config.yaml", "trajectories.npz", "preprocess_state.npz"]
)
@pytest.mark.parametrize("kind", ["symlink", "folder", "fifo"])
def test_a_report_file_where_something_else_stands_is_refused(
    cfg, tmp_path: Path, name: str, kind: str
) -> None:
    out = tmp_path / "run"
    out.mkdir()
    victim = tmp_path / "precious.txt"
    victim.write_text("precious")
    _plant(out / name, kind, victim)
    pipeline = Pipeline.from_config(cfg(*MEAN_RUN, "timing_repeats=1"), out)
    with pytest.raises(OutputError, match=f"{out / name} is a"):
        _within(pipeline.run, (out / name,))
    assert victim.read_text() == "precious" and report.status(out) != report.COMPLETE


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
    gan_run: Path,
    mean_run: Path,
    tmp_path: Path,
    run_name: str,
    file: str,
    kind: str,
) -> None:
    run = _copy(gan_run if run_name == "gan_run" else mean_run, tmp_path)
    (run / file).unlink()
    _plant(run / file, kind, run)
    with pytest.raises(CheckpointError) as caught:
        _within(lambda: Pipeline.from_run_dir(run), (run / file,))
    message = str(caught.value)
    assert str(run / file) in message and "\n" not in message, message
    found = "a FIFO (named pipe)" if kind == "fifo" else "a folder"
    assert f"{found}, not a regular file" in message, message


def test_report_files_that_are_no_files_are_not_finished_reports(
    mean_run: Path, tmp_path: Path
) -> None:
    run = _copy(mean_run, tmp_path)
    (run / "metrics.json").unlink()
    os.mkfifo(run / "metrics.json")
    assert _within(lambda: report.status(run), (run / "metrics.json",)) == report.DAMAGED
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
        ("labels", ["7", "7"], "'labels' names a class twice"),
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


# -- 4. values inside the accepted range that still break the numbers ------------------------

#: How each metric scales when both trajectories are multiplied by ``s``.
SCALING = {
    "mse": 2,
    "rmse": 1,
    "dtw": 1,
    "frechet": 1,
    "dca": 0,
    "procrustes": 0,
    "jerk": 2,
    "start_error": 1,
    "goal_error": 1,
}


@pytest.mark.parametrize("scale", [1e80, 1e-90, 1e100, 1e-100])
def test_every_metric_is_right_anywhere_in_the_accepted_range(scale: float) -> None:
    from lfdkit.metrics.trajectory import FUNCTIONS

    assert set(SCALING) == set(FUNCTIONS)
    time = np.linspace(0.0, 1.0, 120)
    reference = np.column_stack([time, np.sin(3.0 * time)])
    candidate = (reference + 1e-3 * np.cos(7.0 * time)[:, None])[::2]  # another length too
    for name, metric in FUNCTIONS.items():
        unit = metric(candidate, reference)
        scaled = metric(candidate * scale, reference * scale)
        expected = unit * scale ** SCALING[name]
        assert np.isfinite(scaled) and scaled == pytest.approx(expected, rel=1e-6), name
    assert FUNCTIONS["dca"](candidate * scale, reference * scale) > 0.99


@pytest.mark.parametrize("scale", [1e80, 1e-90])
def test_a_run_on_demos_in_far_units_scores_a_good_reproduction_as_good(
    cfg, tmp_path: Path, scale: float
) -> None:
    demos = tmp_path / "demos"
    demos.mkdir()
    for k in range(3):
        np.save(demos / f"A_{k}.npy", (LINE + 0.01 * k) * scale)
    node = cfg(*MEAN_RUN, "dataset=files", f"dataset.path={demos}", "metrics=[mse,dca]")
    result = Pipeline.from_config(node, tmp_path / "run").run()
    assert result.metrics["reproduction"]["dca"] > 0.99
    assert report.status(tmp_path / "run") == report.COMPLETE


@pytest.mark.parametrize(
    ("key", "value"),
    [("lr", 1e300), ("lr", 1e38), ("lr", 1e-45), ("lr_discriminator", 1e300), ("r1", 1e300)],
)
def test_gan_floats_are_held_to_float32_where_torch_computes(key: str, value: float) -> None:
    from lfdkit.errors import ConfigError
    from lfdkit.registry import LEARNERS

    with pytest.raises(ConfigError, match=f"parameter '{key}' = .* beyond what float32") as caught:
        LEARNERS.build("gan", {key: value})
    assert "\n" not in str(caught.value)
    LEARNERS.build("gan", {key: 1e-3})
    LEARNERS.build("mean", {"n_points": 10})  # float64 plugins keep their own ranges


@pytest.mark.parametrize(
    "params",
    [
        {"goal_motion": "drift", "goal_velocity": [1e300, 0.0]},
        {"goal_motion": "jump", "goal_offset": [0.0, 1e300]},
        {"goal_motion": "circle", "goal_radius": 1e300},
    ],
)
def test_a_goal_motion_beyond_the_data_range_is_a_config_error(params: dict) -> None:
    from lfdkit.errors import ConfigError
    from lfdkit.registry import ROBOTS

    key = next(k for k in params if k != "goal_motion")
    with pytest.raises(ConfigError, match=f"robot.{key} = .* moves the goal by more than 1e\\+100"):
        ROBOTS.build("kinematic", {"replan": "affine", **params})


def test_a_huge_goal_motion_inside_the_range_is_one_line_not_an_index_error() -> None:
    from lfdkit.datasets.handwriting import template
    from lfdkit.registry import ROBOTS
    from lfdkit.types import Demonstration

    robot = ROBOTS.build(
        "kinematic", {"replan": "affine", "goal_motion": "drift", "goal_velocity": [1e99, 0.0]}
    )
    with pytest.raises(DataError, match="left the arm's reach"):
        robot.execute(Demonstration.from_positions(template("7", 300, 40.0), units="mm"))


@pytest.mark.slow
def test_a_job_that_crashes_does_not_take_the_sweep_summary_with_it(tmp_path: Path) -> None:
    plugin = tmp_path / "crash.py"
    plugin.write_text(
        "from lfdkit.learners.mean import MeanLearner\n"
        "from lfdkit.registry import LEARNERS\n\n"
        "@LEARNERS.register('crash')\n"
        "class Crash(MeanLearner):\n"
        "    def fit(self, demos):\n"
        "        raise IndexError('a bug in a plugin')\n"
    )
    sweep = tmp_path / "sweep"
    done = run_cli(
        ["-m", "plugins=[crash.py]", "learner.name=mean,crash", f"hydra.sweep.dir={sweep}"],
        tmp_path,
    )
    assert done.returncode == 2, done.stderr
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("lfdkit: error: 1 of 2 jobs") and "IndexError: a bug in a plugin" in last
    summary = (sweep / "summary.md").read_text()
    assert "1 of 2 jobs finished." in summary and "IndexError" in summary
    assert (sweep / "1" / "error.txt").read_text() == "IndexError: a bug in a plugin\n"
    assert report.status(sweep / "0") == report.COMPLETE


# -- 7. the Python callback of the moving goal -----------------------------------------------


@pytest.mark.parametrize(
    "answer",
    [
        "0.1, 0.2, 0.9",
        {"x": 0.1, "y": 0.2, "z": 0.9},
        [[0.1, 0.2, 0.9], [0.1, 0.2]],
        (value for value in (0.1, 0.2, 0.9)),
        np.zeros((0, 3)),
        ["0.1", "0.2", "0.9"],
        [True, False, True],
        [0.1, 0.2, 1e200],
        [[[0.1, 0.2, 0.9]]],
    ],
    ids=["str", "dict", "ragged", "generator", "empty", "strings", "bools", "huge", "3d"],
)
def test_a_goal_source_returning_no_goal_is_the_documented_data_error(answer: object) -> None:
    from lfdkit.datasets.handwriting import template
    from lfdkit.registry import ROBOTS
    from lfdkit.types import Demonstration

    robot = ROBOTS.build("kinematic", {"replan": "affine"})
    robot.set_goal_source(lambda time_s: answer)
    with pytest.raises(DataError, match="it must return the goal as 3 finite world coordinates"):
        robot.execute(Demonstration.from_positions(template("7", 300, 40.0), units="mm"))


# -- 9. checked before the expensive work, and blamed on the right thing --------------------


@pytest.mark.parametrize(
    ("overrides", "needle"),
    [
        (["task.start=[1e150,0]", "task.goal=[0,1]"], r"task.start = \[1e\+150, 0\]"),
        (["task.via_points=[[1e200,0]]"], r"task.via_points\[0\] = \[1e\+200, 0\]"),
        (["task.stretch=1e300"], "task.stretch = 1e\\+300 puts the derived task"),
        (["task.shift=[1e300,0]"], r"task.shift = \[1e\+300, 0\] puts the derived task"),
        (["task.shift=[1e20,0]"], r"task.shift = \[1e\+20, 0\] moves the derived task"),
        (["task.stretch=1e-300"], "task.stretch = 1e-300 shrinks the derived task"),
    ],
)
def test_task_values_are_blamed_before_the_gan_trains(
    tmp_path: Path, overrides: list[str], needle: str
) -> None:
    from lfdkit.errors import ConfigError

    node = compose(["experiment=gan_fast", "generaliser=affine", *overrides])
    pipeline = Pipeline.from_config(node, tmp_path / "run")
    with pytest.raises(ConfigError, match=needle):
        pipeline.fit()
    assert pipeline.train is None  # a failed validate() keeps nothing; nothing trained


# -- 6. lfdkit record's own inputs -----------------------------------------------------------

RECORD = ["--robot", "kinematic", "--labels", "L", "--n-demos", "1"]


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--sensor-noise-mm", "nan"], "--sensor-noise-mm = nan is not a finite number"),
        (["--sensor-noise-mm", "inf"], "--sensor-noise-mm = inf is not a finite number"),
        (["--spike-mm", "nan"], "--spike-mm = nan is not a finite number"),
        (["--duration-s", "inf"], "--duration-s = inf is not a finite number"),
        (["--origin", "0", "nan", "0.9"], r"--origin = \[0.0, nan, 0.9\] \(element 1\)"),
        (["--labels", "A", "A", "--n-demos", "2"], r"labels: \['A'\] given more than once"),
        (["--seed", "-1"], r"--seed = -1 should be an integer in \[0, 4294967295\]"),
        (["--spike-rate", "0.7"], r"--spike-rate must be in \[0, 0.5\)"),
        (["--set", "max_speed=nan"], "'max_speed' = nan is not a finite number"),
        (["--set", "max_speed=1,2"], "gives several values"),
    ],
)
def test_record_options_are_checked_as_config_values(
    tmp_path: Path, argv: list[str], needle: str
) -> None:
    from lfdkit.errors import ConfigError
    from lfdkit.robots.record import main

    out = tmp_path / "demos"
    with pytest.raises(ConfigError, match=needle):
        main([str(out), *RECORD, *argv])
    assert not out.exists()  # nothing written


def test_record_takes_a_float_in_the_command_line_grammar(tmp_path: Path) -> None:
    from lfdkit.robots.record import main

    out = tmp_path / "demos"
    assert main([str(out), *RECORD, "--set", "max_speed=1e-1", "--spike-rate", "0"]) == 0
    settings = json.loads((out / "recording.json").read_text())
    assert settings["robot"]["max_speed"] == 0.1


def test_record_into_a_file_is_refused(tmp_path: Path) -> None:
    from lfdkit.errors import ConfigError
    from lfdkit.robots.record import main

    out = tmp_path / "demos"
    out.write_text("not a folder")
    with pytest.raises(ConfigError, match=f"{out} is a regular file, not a folder"):
        main([str(out), *RECORD])


# -- 12. duplicate inputs --------------------------------------------------------------------


def test_two_links_to_one_folder_do_not_load_its_demos_twice(tmp_path: Path) -> None:
    from lfdkit.datasets.files import FilesDataset

    root = _demos(tmp_path / "demos" / "A")
    shared = _demos(tmp_path / "elsewhere" / "B", label="B")
    for name in ("B1", "B2"):
        (root.parent / name).symlink_to(shared, target_is_directory=True)
    (root.parent / "A_again").symlink_to(root, target_is_directory=True)
    with pytest.raises(DataError, match=r"sub-folder .*A_again links to .*A, a folder already"):
        FilesDataset(path=str(root.parent)).load()
    dataset = FilesDataset(path=str(root.parent), on_error="skip")
    demos = dataset.load()
    assert sorted(str(d.label) for d in demos) == ["A", "A", "B1", "B1"]  # each folder once
    assert [e["file"] for e in dataset.report()["skipped_files"]] == ["A_again", "B2"]


def test_a_file_reached_twice_is_read_once(tmp_path: Path) -> None:
    from lfdkit.datasets.files import FilesDataset

    root = _demos(tmp_path / "demos")
    (root / "A_7.npy").symlink_to(root / "A_0.npy")
    os.link(root / "A_1.npy", root / "A_8.npy")
    with pytest.raises(DataError, match=r"file .*A_7.npy is the same file as .*A_0.npy"):
        FilesDataset(path=str(root)).load()
    dataset = FilesDataset(path=str(root), on_error="skip")
    assert len(dataset.load()) == 2
    assert [e["file"] for e in dataset.report()["skipped_files"]] == ["A_7.npy", "A_8.npy"]


# -- 8. memory against the limits that really apply -----------------------------------------


def _fake_cgroups(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, version: int) -> Path:
    """A cgroup tree in ``tmp_path`` limiting this process to 1 GiB, 256 MiB of it used."""
    from lfdkit import budget

    proc, root = tmp_path / "proc", tmp_path / "cgroup"
    proc.mkdir()
    if version == 2:
        (proc / "cgroup").write_text("0::/lab/job\n")
        (root / "lab" / "job").mkdir(parents=True)
        (root / "cgroup.controllers").write_text("memory\n")
        (root / "lab" / "memory.max").write_text(f"{1 << 30}\n")
        (root / "lab" / "memory.current").write_text(f"{1 << 28}\n")
        (root / "lab" / "job" / "memory.max").write_text("max\n")
    else:
        (proc / "cgroup").write_text("5:cpu:/\n4:memory:/lab\n")
        (root / "memory" / "lab").mkdir(parents=True)
        (root / "memory" / "lab" / "memory.limit_in_bytes").write_text(f"{1 << 30}\n")
        (root / "memory" / "lab" / "memory.usage_in_bytes").write_text(f"{(1 << 28) + 4096}\n")
        (root / "memory" / "lab" / "memory.stat").write_text("total_inactive_file 4096\n")
    monkeypatch.setattr(budget, "PROC_SELF", proc)
    monkeypatch.setattr(budget, "CGROUP_ROOT", root)
    return root


@pytest.mark.parametrize("version", [1, 2])
def test_the_budget_is_the_cgroup_limit_where_one_applies(
    cfg, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, version: int
) -> None:
    from lfdkit.budget import available_memory
    from lfdkit.errors import ConfigError
    from lfdkit.registry import LEARNERS

    _fake_cgroups(tmp_path, monkeypatch, version)
    assert available_memory() == (1 << 30) - (1 << 28)
    with pytest.raises(ConfigError, match="more than the 0.75 GiB available"):
        LEARNERS.build("gan", {"width": 4096, "depth": 4})


def test_the_budget_is_the_address_space_limit_where_one_applies(tmp_path: Path) -> None:
    import subprocess
    import sys

    limited = (
        "import resource; resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30)); "
        "from lfdkit.budget import available_memory; print(available_memory())"
    )
    done = subprocess.run([sys.executable, "-c", limited], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert 0 < int(done.stdout) <= 3 << 30


def test_huge_demos_without_resampling_are_refused_before_the_fit(cfg, tmp_path: Path) -> None:
    from lfdkit.errors import ConfigError

    demos = tmp_path / "demos"
    demos.mkdir()
    time = np.linspace(0.0, 1.0, 100_000)
    for k in range(2):
        np.save(demos / f"A_{k}.npy", np.column_stack([time, np.sin(3.0 * time) + 0.01 * k]))
    node = cfg("learner=mean", "preprocess=none", "dataset=files", f"dataset.path={demos}")
    node.metrics = ["mse", "dtw"]
    pipeline = Pipeline.from_config(node)
    with pytest.raises(ConfigError, match="metric 'dtw' on the run's 100000-point trajectories"):
        pipeline.fit()
    assert pipeline.train is None  # refused before preprocessing and fitting


def test_a_learner_asked_for_ten_million_points_is_refused_before_the_fit(cfg) -> None:
    from lfdkit.errors import ConfigError

    pipeline = Pipeline.from_config(cfg("learner.n_points=10000000", "metrics=[mse,dtw]"))
    with pytest.raises(ConfigError, match="10000000-point trajectories needs about"):
        pipeline.fit()
    assert pipeline.train is None


@pytest.mark.parametrize("name", ["dtw", "frechet", "dca"])
def test_a_pairwise_metric_checks_its_peak_before_allocating(name: str) -> None:
    from lfdkit.errors import ConfigError
    from lfdkit.metrics.trajectory import FUNCTIONS

    long = np.zeros((1_000_000, 2))
    with pytest.raises(ConfigError, match=f"metric '{name}' on trajectories of 1000000"):
        FUNCTIONS[name](long, long)


# -- 10. launchers and sweepers misconfigured ------------------------------------------------

BASIC = "hydra._internal.core_plugins.basic_sweeper.BasicSweeper"
OPTUNA = "hydra_plugins.hydra_optuna_sweeper.optuna_sweeper.OptunaSweeper"
JOBLIB = "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher"
SUBMITIT = "hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher"
RAY = "hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher"


def _multirun(
    tmp_path: Path, launcher: dict, sweeper: dict | None = None, task: tuple[str, ...] = ()
) -> object:
    from omegaconf import OmegaConf

    return OmegaConf.create(
        {
            "hydra": {
                "sweep": {"dir": str(tmp_path / "sweep")},
                "launcher": launcher,
                "sweeper": sweeper or {"_target_": BASIC, "params": None},
                "overrides": {"task": list(task)},
            }
        }
    )


@pytest.mark.parametrize(
    ("launcher", "sweeper", "task", "needle"),
    [
        ({"_target_": JOBLIB, "n_jobs": 0}, None, (), "hydra.launcher.n_jobs = 0 should be"),
        ({"_target_": SUBMITIT, "timeout_min": 0}, None, (), "hydra.launcher.timeout_min = 0"),
        ({"_target_": SUBMITIT, "cpus_per_task": 0}, None, (), "hydra.launcher.cpus_per_task"),
        (
            {"_target_": RAY, "ray": {"init": {"address": "127.0.0.1:1"}}},
            None,
            (),
            "no Ray cluster answers there",
        ),
        (
            {"_target_": RAY, "ray": {"init": {"address": "nowhere"}}},
            None,
            (),
            "should be HOST:PORT",
        ),
        ({}, {"_target_": OPTUNA, "n_trials": 0}, (), "hydra.sweeper.n_trials = 0"),
        ({}, {"_target_": OPTUNA, "n_jobs": 0}, (), "hydra.sweeper.n_jobs = 0"),
        (
            {},
            {"_target_": OPTUNA, "storage": "sqlite:////no/such/folder/study.db"},
            (),
            "its folder /no/such/folder does not exist",
        ),
        (
            {},
            {"_target_": OPTUNA, "params": {"learner.lr": "interval(nan, 1e-2)"}},
            (),
            "hydra.sweeper.params.learner.lr: 'interval\\(nan, 1e-2\\)' should be",
        ),
        ({}, {"_target_": OPTUNA}, ("learner.lr=tag(log, interval(0, 1))",), "on a log scale"),
        ({}, {"_target_": OPTUNA}, ("learner.lr=interval(1, 0.1)",), "low=1.0, high=0.1"),
        ({}, {"_target_": OPTUNA}, ("seed=range(0, 5, 0)",), "needs a nonzero step"),
        ({}, {"_target_": OPTUNA}, ("seed=range(5, 0)",), "holds no value"),
    ],
)
def test_a_misconfigured_launcher_or_sweeper_is_refused_before_any_job(
    tmp_path: Path, launcher: dict, sweeper: dict | None, task: tuple[str, ...], needle: str
) -> None:
    from lfdkit.errors import ConfigError
    from lfdkit.experiments.checks import check_multirun

    with pytest.raises(ConfigError, match=needle) as caught:
        check_multirun(_multirun(tmp_path, launcher, sweeper, task))
    assert "\n" not in str(caught.value)
    good = {"_target_": OPTUNA, "n_trials": 2, "storage": f"sqlite:///{tmp_path}/s.db"}
    check_multirun(_multirun(tmp_path, {"_target_": JOBLIB, "n_jobs": -1}, good))


def _claim_in_child(sweep_dir: Path, then: str) -> subprocess.Popen[str]:
    """A process that claims ``sweep_dir`` for a multirun, then runs ``then`` (Python)."""
    script = (
        "import sys, time\n"
        "from omegaconf import OmegaConf\n"
        "from lfdkit.experiments import launchers\n"
        f"config = OmegaConf.create({{'hydra': {{'sweep': {{'dir': {str(sweep_dir)!r}}}, "
        f"'sweeper': {{'_target_': {BASIC!r}, 'params': None}}, "
        "'overrides': {'task': ['seed=1,2']}}})\n"
        "launchers.claim_sweep(config)\n"
        "print('claimed', flush=True)\n"
        f"{then}\n"
    )
    return subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def test_a_dead_multirun_does_not_hold_its_sweep_dir(tmp_path: Path) -> None:
    from lfdkit.experiments import launchers

    sweep_dir = tmp_path / "sweep"
    config = _multirun(tmp_path, {})
    alive = _claim_in_child(sweep_dir, "time.sleep(60)")
    assert alive.stdout is not None and alive.stdout.readline().strip() == "claimed"
    with pytest.raises(launchers.ConfigError, match="belongs to another multirun .*still running"):
        launchers.claim_sweep(config)
    alive.kill()  # as SIGKILL or a lost node would: it never ended
    alive.wait()
    (sweep_dir / "0" / ".hydra").mkdir(parents=True)  # the dead multirun's first job
    launchers.claim_sweep(config)  # a retry takes the dir over
    assert launchers.sweep_owner(sweep_dir)["pid"] == os.getpid()
    launchers.end_sweep(sweep_dir)
    with pytest.raises(launchers.ConfigError, match="belongs to another multirun .*it ended at"):
        launchers.claim_sweep(config)  # a multirun that ended keeps it
    other = tmp_path / "other"
    done = _claim_in_child(other / "sweep", "sys.exit(0)")  # exits without ending the sweep
    assert done.wait() == 0
    launchers.claim_sweep(_multirun(other, {}))


@pytest.mark.slow
def test_an_optuna_sweep_whose_every_trial_fails_ends_with_a_summary(tmp_path: Path) -> None:
    pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")
    sweep = tmp_path / "sweep"
    done = run_cli(
        [
            "-m",
            "experiment=tune_gan",
            "hydra.sweeper.n_trials=2",
            "learner.width=-1",  # every trial fails on its config
            f"hydra.sweep.dir={sweep}",
        ],
        tmp_path,
    )
    assert done.returncode == 2, done.stderr
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("lfdkit: error: the multirun in") and "No trials are completed" in last
    assert "Traceback" not in done.stderr
    assert "0 of 2 jobs finished." in (sweep / "summary.md").read_text()


@pytest.mark.slow
def test_a_misconfigured_launcher_is_one_line_from_the_cli(tmp_path: Path) -> None:
    done = run_cli(["-m", "seed=1,2", "hydra/launcher=joblib", "hydra.launcher.n_jobs=0"], tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.strip().splitlines()[-1].startswith("lfdkit: error: hydra.launcher.n_jobs")


# -- 11. what reaches the terminal and the summary --------------------------------------------


def test_escape_sequences_reach_the_terminal_escaped(capsys: pytest.CaptureFixture[str]) -> None:
    import logging

    from lfdkit.console import EscapeForTerminal, fail

    assert fail("bad file /data/\x1b[2J\x1b]0;owned\x07A_1.csv\u202e") == 2
    shown = capsys.readouterr().err
    assert "\x1b" not in shown and "\x07" not in shown and "\u202e" not in shown
    assert "\\x1b[2J\\x1b]0;owned\\x07A_1.csv\\u202e" in shown
    record = logging.LogRecord("lfdkit", logging.WARNING, "", 0, "skipped %s", ("\x1b[31m",), None)
    EscapeForTerminal().filter(record)
    assert record.getMessage() == "skipped \\x1b[31m"


@pytest.mark.slow
def test_a_bad_file_named_with_escapes_is_named_escaped_by_the_cli(tmp_path: Path) -> None:
    demos = _demos(tmp_path / "demos")
    (demos / "A_\x1b[31mred.csv").write_text("not,a\nheader,1\n")
    done = run_cli(
        [*MEAN_RUN, "dataset=files", f"dataset.path={demos}", "timing_repeats=1"], tmp_path
    )
    assert done.returncode == 2 and "\x1b" not in done.stderr, done.stderr
    assert "A_\\x1b[31mred.csv" in done.stderr


def _planned_sweep(tmp_path: Path) -> Path:
    """A sweep dir claimed for 6 jobs, of which 2 finished."""
    from lfdkit.experiments import launchers

    sweep_dir = tmp_path / "sweep"
    config = _multirun(tmp_path, {}, task=("seed=1,2,3,4,5,6",))
    launchers.claim_sweep(config)
    for number in (0, 1):
        folder = sweep_dir / str(number)
        (folder / ".hydra").mkdir(parents=True)
        (folder / ".hydra" / "config.yaml").write_text(f"seed: {number + 1}\n")
        (folder / ".hydra" / "overrides.yaml").write_text(f"- seed={number + 1}\n")
        metrics = {"status": "complete", "reproduction": {"mse": 1.0}, "generation_ms": 0.1}
        (folder / "metrics.json").write_text(json.dumps(metrics))
        launchers.stamp_job(sweep_dir, folder)
    launchers.end_sweep(sweep_dir)
    return sweep_dir


@pytest.mark.parametrize("damage", ["truncated", "not a mapping", "jobs a string"])
def test_a_damaged_sweep_file_does_not_make_the_summary_lie(tmp_path: Path, damage: str) -> None:
    from lfdkit.experiments import launchers
    from lfdkit.experiments.summary import write_summary

    sweep_dir = _planned_sweep(tmp_path)
    assert "2 of 6 jobs finished." in write_summary(sweep_dir)
    owner_file = sweep_dir / launchers.SWEEP_FILE
    owner = json.loads(owner_file.read_text())
    owner_file.write_text(
        {
            "truncated": owner_file.read_text()[:20],
            "not a mapping": "[1, 2]",
            "jobs a string": json.dumps({**owner, "jobs": "all of them"}),
        }[damage]
    )
    text = write_summary(sweep_dir)
    assert "2 of 2 jobs finished" not in text
    assert "2 of the 2 job folders finished; the multirun's plan is lost" in text
    message = launchers.failure_message(sweep_dir)
    assert message is not None and "cannot be checked" in message


@pytest.mark.parametrize(
    ("key", "value"),
    [
        (("reproduction", "mse"), "0.1"),
        (("reproduction", "mse"), [0.1]),
        (("reproduction", "mse"), True),
        (("generation_ms",), "1.0"),
        (("generalisation", "dca"), "1.0"),
        (("robot", "demo_procrustes"), [0.1, 0.2]),
        (("robot", "tracking_rms_mm"), "small"),
    ],
)
def test_string_or_list_scores_do_not_count_as_finished(
    tmp_path: Path, key: tuple[str, ...], value: object
) -> None:
    metrics: dict = {
        "status": "complete",
        "reproduction": {"mse": 1.0},
        "generation_ms": 0.1,
        "generalisation": {"name": "affine", "off_chord": "scaled", "dca": 1.0},
        "robot": {"name": "kinematic", "demo_procrustes": 0.1, "tracking_rms_mm": 0.0},
    }
    (tmp_path / "metrics.json").write_text(json.dumps(metrics))
    assert report.status(tmp_path) == report.COMPLETE  # labels are no scores
    node = metrics
    for part in key[:-1]:
        node = node[part]
    node[key[-1]] = value
    (tmp_path / "metrics.json").write_text(json.dumps(metrics))
    assert report.status(tmp_path) == report.DAMAGED


def test_lfdkit_summary_refuses_a_single_run_dir(
    mean_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from lfdkit.cli import main

    run = _copy(mean_run, tmp_path)
    (run / ".hydra").mkdir()
    (run / ".hydra" / "config.yaml").write_text((run / "config.yaml").read_text())
    before = sorted(p.name for p in run.iterdir())
    assert main(["summary", str(run)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lfdkit: error: ") and "is the directory of a single run" in err
    assert sorted(p.name for p in run.iterdir()) == before  # nothing written into it


@pytest.mark.parametrize(
    "run_dir",
    ["a,b (copy)/r1", "it's here/r1", "x=y/[1]", "back\\slash'/r", "${oops}/r", "plain/r-1.2"],
)
def test_a_printed_resume_command_reads_back_as_its_run_dir(run_dir: str) -> None:
    import shlex

    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf

    from lfdkit.config import override

    words = shlex.split(shlex.join(["lfdkit", override("checkpoint.resume", run_dir)]))
    parsed = OverridesParser.create().parse_override(words[1])
    assert not parsed.is_sweep_override()
    value = OmegaConf.to_container(OmegaConf.create({"v": parsed.value()}), resolve=True)["v"]
    assert value == run_dir


def _no_space(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    """Make every write of a file called ``name`` fail as on a full disk."""
    import errno

    real = Path.write_text

    def write_text(self: Path, *args: object, **kwargs: object) -> int:
        if self.name.startswith(f".{Path(name).stem}.") or self.name == name:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(Path, "write_text", write_text)


def test_a_full_disk_is_one_line_and_leaves_nothing_half_written(
    cfg, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    _no_space(monkeypatch, "metrics.json")
    with pytest.raises(
        OutputError, match=r"cannot write .*metrics.json \(No space left on device\)"
    ):
        Pipeline.from_config(cfg(*MEAN_RUN, "timing_repeats=1"), out).run()
    assert report.status(out) == report.UNFINISHED
    assert not [p.name for p in out.iterdir() if ".tmp" in p.name]


@pytest.mark.slow
def test_a_full_disk_is_one_line_from_the_cli(tmp_path: Path) -> None:
    script = (
        "import errno, sys\n"
        "from pathlib import Path\n"
        "real = Path.write_text\n"
        "def full(self, *a, **k):\n"
        "    if self.name.startswith('.metrics.'):\n"
        "        raise OSError(errno.ENOSPC, 'No space left on device')\n"
        "    return real(self, *a, **k)\n"
        "Path.write_text = full\n"
        "from lfdkit.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    done = subprocess.run(
        [
            sys.executable,
            "-c",
            script,
            "experiment=quick",
            "report.figures=false",
            "hydra.run.dir=run",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.strip().splitlines()[-1].startswith("lfdkit: error: cannot write")
