"""Fault: GAN training interrupted by Ctrl-C, SIGTERM or SIGKILL.

A stopped run saves the last completed epoch and a partial report marked incomplete; resuming
it ends exactly where the uninterrupted seeded run ends; a killed run leaves only whole files.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from conftest import compose, start_cli

from lfdkit import Pipeline, report
from lfdkit.errors import CheckpointError, ConfigError, DataError
from lfdkit.experiments.summary import load_jobs
from lfdkit.interrupt import RunInterrupted, graceful_stop
from lfdkit.rundir import TRAINING_CHECKPOINT

# 300 short epochs (about 10 s): long enough to stop in the middle, early stopping off.
OVERRIDES = [
    "experiment=gan_fast",
    "learner.epochs=300",
    "learner.min_epochs=300",
    "learner.checkpoint_every=5",
    "report.figures=false",
    "timing_repeats=1",
]


def _wait_for(pattern: str, root: Path, timeout: float = 120.0) -> Path:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = sorted(root.glob(pattern))
        if found:
            return found[0]
        time.sleep(0.05)
    raise AssertionError(f"no {pattern} under {root} after {timeout} s")


def _checkpoint_epoch(path: Path) -> int:
    payload = torch.load(path, map_location="cpu", weights_only=True)
    return int(payload["snapshot"]["epoch"])


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    """The trajectories of the same seeded run, never stopped."""
    out = tmp_path_factory.mktemp("uninterrupted")
    result = Pipeline.from_config(compose(OVERRIDES), out).run()
    assert result.metrics["learner"]["epochs"] == 300
    return result.trajectories


@pytest.mark.slow
def test_sigterm_saves_checkpoint_and_partial_report_then_resume_matches(
    tmp_path: Path, uninterrupted: dict[str, np.ndarray]
) -> None:
    job = start_cli(OVERRIDES, tmp_path)
    checkpoint = _wait_for(f"outputs/*/*/{TRAINING_CHECKPOINT}", tmp_path)
    job.send_signal(signal.SIGTERM)
    _, stderr = job.communicate(timeout=120)
    assert job.returncode == 128 + signal.SIGTERM, stderr
    assert "lfdkit: interrupted: GAN training interrupted by SIGTERM" in stderr
    assert "resume with: lfdkit " in stderr and "checkpoint.resume=" in stderr

    run_dir = checkpoint.parent.parent
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["status"] == "incomplete"
    assert metrics["interrupted"]["signal"] == "SIGTERM"
    assert metrics["interrupted"]["checkpoint"] == str(checkpoint)
    stopped_at = metrics["learner"]["epochs"]
    assert 5 <= stopped_at < 300
    assert _checkpoint_epoch(checkpoint) == stopped_at  # the last completed epoch, not the 5th
    assert not (run_dir / "trajectories.npz").exists()  # nothing presented as a result
    with pytest.raises(DataError, match="was interrupted"):
        report.read(run_dir)
    with pytest.raises(CheckpointError, match="checkpoint.resume="):
        Pipeline.from_run_dir(run_dir)

    # checkpoint.resume=true finds that run (the newest interrupted one of this config).
    resumed = start_cli([*OVERRIDES, "checkpoint.resume=true"], tmp_path)
    _, stderr = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, stderr
    (new_dir,) = [
        p.parent for p in tmp_path.glob("outputs/*/*/metrics.json") if p.parent != run_dir
    ]
    new_metrics, trajectories = report.read(new_dir)
    assert new_metrics["status"] == "complete"
    assert new_metrics["learner"]["resumed"] == {"from": str(checkpoint), "epoch": stopped_at}
    assert new_metrics["learner"]["epochs"] == 300
    np.testing.assert_allclose(trajectories["generated"], uninterrupted["generated"], atol=1e-6)

    # That run has been resumed: checkpoint.resume=true does not pick it again.
    again = start_cli([*OVERRIDES, "checkpoint.resume=true"], tmp_path)
    _, stderr = again.communicate(timeout=300)
    assert again.returncode == 2 and "found no interrupted run of this config" in stderr


@pytest.mark.slow
def test_ctrl_c_in_process_then_resume_from_checkpoint_path(
    tmp_path: Path, uninterrupted: dict[str, np.ndarray]
) -> None:
    out = tmp_path / "run"
    checkpoint = out / TRAINING_CHECKPOINT

    def press_ctrl_c() -> None:
        deadline = time.monotonic() + 120
        while not checkpoint.exists() and time.monotonic() < deadline:
            time.sleep(0.02)
        os.kill(os.getpid(), signal.SIGINT)

    pipeline = Pipeline.from_config(compose(OVERRIDES), out)
    # What the run must restore: Python's default, or SIG_IGN where the test runner was started
    # in the background of a non-interactive shell (nohup cmd &), which ignores SIGINT.
    handler_before = signal.getsignal(signal.SIGINT)
    threading.Thread(target=press_ctrl_c, daemon=True).start()
    with pytest.raises(RunInterrupted) as stopped:
        pipeline.run()
    assert stopped.value.exit_code == 130
    assert stopped.value.signal_name == "SIGINT"
    assert stopped.value.checkpoint == checkpoint
    assert report.status(out) == "incomplete"
    assert signal.getsignal(signal.SIGINT) is handler_before  # handler restored

    resumed = Pipeline.from_config(compose([*OVERRIDES, f"checkpoint.resume={checkpoint}"]))
    result = resumed.run(tmp_path / "resumed")
    np.testing.assert_allclose(
        result.trajectories["generated"], uninterrupted["generated"], atol=1e-6
    )
    # The resumed run dir loads like any finished one (its config names what it resumed).
    loaded = Pipeline.from_run_dir(tmp_path / "resumed")
    assert loaded.stages.resume is False
    assert loaded.stages.checkpoint == str(tmp_path / "resumed" / "learner")
    # A finished checkpoint resumed again trains nothing and ends at the same place.
    again = Pipeline.from_config(compose([*OVERRIDES, f"checkpoint.resume={tmp_path / 'resumed'}"]))
    np.testing.assert_allclose(
        again.run().trajectories["generated"], uninterrupted["generated"], atol=1e-6
    )
    # A field marked resumable may change (it exited 2 on temperature when the allow-lists
    # were written twice and disagreed); another may not.
    finished = f"checkpoint.resume={tmp_path / 'resumed'}"
    Pipeline.from_config(compose([*OVERRIDES, "learner.temperature=0.5", finished])).run()
    with pytest.raises(CheckpointError, match="other learner settings"):
        Pipeline.from_config(compose([*OVERRIDES, "learner.lr=0.01", finished])).run()


def test_both_resume_allow_lists_derive_from_the_schema() -> None:
    from lfdkit.learners.gan.config import GanConfig
    from lfdkit.learners.gan.learner import RESUMABLE_CHANGES
    from lfdkit.resume import may_change, resume_signature
    from lfdkit.schema import resumable_fields

    marked = resumable_fields(GanConfig)
    assert {"epochs", "temperature", "estimate"} <= set(marked) and "lr" not in marked
    assert marked == RESUMABLE_CHANGES and set(marked) <= set(may_change("gan"))
    base = compose(OVERRIDES)
    assert resume_signature(compose([*OVERRIDES, "learner.temperature=0.25"])) == (
        resume_signature(base)
    )
    assert resume_signature(compose([*OVERRIDES, "learner.lr=0.01"])) != resume_signature(base)


@pytest.mark.slow
def test_sigkill_leaves_only_whole_files_and_resume_completes(
    tmp_path: Path, uninterrupted: dict[str, np.ndarray]
) -> None:
    args = [*OVERRIDES, "learner.checkpoint_every=1"]  # a write every epoch: kills land in it
    epochs_seen = []
    (tmp_path / "kills").mkdir()
    for kill_after in (0.3, 1.1):
        job = start_cli(args, tmp_path / "kills")
        checkpoint = _wait_for(f"outputs/*/*/{TRAINING_CHECKPOINT}", tmp_path / "kills")
        time.sleep(kill_after)
        job.kill()
        job.communicate(timeout=60)
        run_dir = checkpoint.parent.parent
        assert not (run_dir / "metrics.json").exists()  # never presented as finished
        assert report.status(run_dir) == "unfinished"
        epochs_seen.append(_checkpoint_epoch(checkpoint))  # loads: a whole file
        yaml.safe_load((run_dir / "config.yaml").read_text())
        leftovers = [p.name for p in checkpoint.parent.iterdir() if p != checkpoint]
        assert all(name.startswith(".last.") for name in leftovers), leftovers
        checkpoint.rename(checkpoint.with_name("killed.pt"))  # keep the next kill separate
        (tmp_path / "kills" / "outputs").rename(tmp_path / f"kill-{len(epochs_seen)}")
    assert all(1 <= epoch < 300 for epoch in epochs_seen)

    last = tmp_path / "kill-2" / checkpoint.relative_to(tmp_path / "kills" / "outputs")
    resumed = Pipeline.from_config(
        compose([*OVERRIDES, f"checkpoint.resume={last.parent}/killed.pt"])
    )
    result = resumed.run(tmp_path / "resumed")
    assert result.metrics["learner"]["resumed"]["epoch"] == epochs_seen[1]
    np.testing.assert_allclose(
        result.trajectories["generated"], uninterrupted["generated"], atol=1e-6
    )


def test_a_crash_while_writing_keeps_the_previous_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cfg = compose([*OVERRIDES, "learner.epochs=12", "learner.min_epochs=12"])
    Pipeline.from_config(cfg, tmp_path / "run").run()
    checkpoint = tmp_path / "run" / TRAINING_CHECKPOINT
    before = checkpoint.read_bytes()
    real_save = torch.save

    def save_half_then_die(obj: object, handle: object) -> None:
        real_save(obj, handle)
        handle.truncate(100)  # type: ignore[attr-defined]
        raise OSError("disk full (injected)")

    monkeypatch.setattr(torch, "save", save_half_then_die)
    with pytest.raises(OSError, match="injected"):
        Pipeline.from_config(cfg, tmp_path / "run").run()
    assert checkpoint.read_bytes() == before
    assert _checkpoint_epoch(checkpoint) == 12
    assert report.status(tmp_path / "run") == "unfinished"


def test_resume_finds_nothing_or_the_wrong_learner(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match="found no interrupted run of this config"):
        Pipeline.from_config(compose([*OVERRIDES, "checkpoint.resume=true"])).run()
    with pytest.raises(ConfigError, match="cannot resume"):
        Pipeline.from_config(compose(["checkpoint.resume=true"])).run()
    with pytest.raises(ConfigError, match="set only one"):
        Pipeline.from_config(compose([*OVERRIDES, "checkpoint.resume=true", "checkpoint.load=x"]))
    with pytest.raises(CheckpointError, match="no GAN training checkpoint at"):
        Pipeline.from_config(compose([*OVERRIDES, f"checkpoint.resume={tmp_path}"])).run()


def test_summary_lists_an_interrupted_job_as_failed(tmp_path: Path) -> None:
    for job, status in (("0", "complete"), ("1", "incomplete")):
        folder = tmp_path / job
        (folder / ".hydra").mkdir(parents=True)
        (folder / ".hydra" / "config.yaml").write_text("seed: 0\n")
        metrics = {"status": status, "reproduction": {"dtw": 1.0}}
        if status == "incomplete":
            metrics["interrupted"] = {"signal": "SIGTERM", "message": "stopped at epoch 7"}
        (folder / "metrics.json").write_text(json.dumps(metrics))
    done, interrupted = load_jobs(tmp_path)
    assert done.metrics is not None and done.error is None
    assert interrupted.metrics is None
    assert interrupted.error == "interrupted by SIGTERM: stopped at epoch 7"


def test_second_ctrl_c_aborts_at_once() -> None:
    before = signal.getsignal(signal.SIGTERM)
    with graceful_stop("test") as stop:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)
        assert stop.signal == "SIGINT"
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.5)
    assert signal.getsignal(signal.SIGTERM) is before


SLOW_PLUGIN = '''
import time
from pathlib import Path

from lfdkit.learners.mean import MeanLearner
from lfdkit.registry import LEARNERS


@LEARNERS.register("slow_mean")
class SlowMean(MeanLearner):
    """The mean learner with a long wait in fit() or, after training, in generate()."""

    def _wait(self, phase):
        if Path(phase).exists():
            Path(phase).unlink()
            Path("waiting").write_text(phase)
            time.sleep(120)

    def fit(self, demos):
        self._wait("fit")
        return super().fit(demos)

    def generate(self, label=None, n_points=None):
        self._wait("generate")
        return super().generate(label, n_points)
'''


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
@pytest.mark.parametrize("phase", ["fit", "generate"])
def test_a_signal_outside_gan_training_ends_with_one_line(
    tmp_path: Path, sig: signal.Signals, phase: str
) -> None:
    (tmp_path / "slow_mean.py").write_text(SLOW_PLUGIN)
    (tmp_path / phase).write_text("")
    job = start_cli(["learner.name=slow_mean", "plugins=[slow_mean.py]"], tmp_path)
    _wait_for("waiting", tmp_path)
    job.send_signal(sig)
    _, stderr = job.communicate(timeout=60)
    assert job.returncode == 128 + sig, stderr
    assert f"lfdkit: interrupted by {sig.name};" in stderr and "no finished report" in stderr
    assert "Traceback" not in stderr
    (run_dir,) = tmp_path.glob("outputs/*/*")
    assert report.status(run_dir) == "unfinished"
    assert not (run_dir / report.LOCK_FILE).exists()


def test_atomic_writes_leave_the_old_file_or_the_new_one(tmp_path: Path) -> None:
    from lfdkit.atomic import atomic_path, write_text

    target = tmp_path / "figure.png"
    write_text(target, "old")
    with pytest.raises(RuntimeError, match="killed"), atomic_path(target) as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path
        tmp.write_text("half of the new")
        raise RuntimeError("killed while writing")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["figure.png"]
    with atomic_path(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new"


def test_the_next_run_removes_what_killed_runs_left_half_written(tmp_path: Path) -> None:
    out = tmp_path / "run"
    left = [
        out / ".metrics.4242.tmp.json",
        out / "figures" / ".learned.4242.tmp.png",
        out / "checkpoint" / ".last.77.tmp.pt",
        out / ".learner.tmp" / "learner.json",
    ]
    for path in left:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"half")
    kept = out / ".notes.tmp.txt"  # not a name lfdkit writes
    kept.write_text("mine")
    quick = ["learner=mean", "generaliser=none", "robot=none", "timing_repeats=1"]
    Pipeline.from_config(compose(quick)).run(out)
    assert not any(path.exists() for path in left) and not (out / ".learner.tmp").exists()
    assert kept.read_text() == "mine"
    assert [p.name for p in out.rglob(".*") if "tmp" in p.name] == [kept.name]


def test_the_printed_resume_command_survives_the_shell(monkeypatch: pytest.MonkeyPatch) -> None:
    import shlex
    from types import SimpleNamespace

    from hydra.core.hydra_config import HydraConfig
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from lfdkit import cli

    task = ["dataset.shape=[7,A]", "dataset.units=my mm", "checkpoint.resume=old"]
    monkeypatch.setattr(
        HydraConfig, "get", lambda: SimpleNamespace(overrides=SimpleNamespace(task=task))
    )
    monkeypatch.setattr(cli, "_IN_PLACE", True)
    out = Path("/data/my runs, copy/it's/0")
    hint = cli._resume_hint(out)
    assert hint.startswith("resume with: ")
    words = shlex.split(hint.removeprefix("resume with: "))
    assert words[:3] == ["lfdkit", "dataset.shape=[7,A]", "dataset.units=my mm"]
    # the run dir is quoted for Hydra's grammar too: its comma makes no sweep, its quote no error
    parser = OverridesParser.create()
    for word, key in zip(words[3:], ["checkpoint.resume", "hydra.run.dir"], strict=True):
        parsed = parser.parse_override(word)
        assert parsed.get_key_element() == key and not parsed.is_sweep_override()
        assert parsed.value() == str(out)
