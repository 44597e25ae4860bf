"""Fault: multiruns that share a sweep dir, jobs that another run wrote, jobs that never started.

A sweep dir belongs to one multirun; a multirun exits non-zero unless every job it planned
produced its own result; the summary shows the jobs that never started.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from conftest import run_cli, start_cli
from omegaconf import OmegaConf

from lfdkit.experiments import launchers
from lfdkit.experiments.summary import write_summary

QUICK = ["learner=mean", "generaliser=none", "robot=none", "preprocess=planar"]
QUICK += ["report.figures=false", "timing_repeats=1"]
SUMMARY = {"rows": "learner.name", "metrics": {"MSE": "reproduction.mse"}}


def sweep_config(sweep_dir: Path, task: list[str]) -> object:
    """The parts of a multirun's config that the callback reads."""
    return OmegaConf.create(
        {
            "hydra": {
                "sweep": {"dir": str(sweep_dir)},
                "sweeper": {
                    "_target_": "hydra._internal.core_plugins.basic_sweeper.BasicSweeper",
                    "params": None,
                },
                "overrides": {"task": task},
            }
        }
    )


def finished_job(sweep_dir: Path, number: int, seed: int, stamped: bool = True) -> Path:
    folder = sweep_dir / str(number)
    (folder / ".hydra").mkdir(parents=True)
    config = {"seed": seed, "learner": {"name": "mean"}, "summary": SUMMARY}
    (folder / ".hydra" / "config.yaml").write_text(yaml.safe_dump(config))
    (folder / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"seed={seed}"]))
    metrics = {"status": "complete", "reproduction": {"mse": 1.0}, "generation_ms": 0.1}
    (folder / "metrics.json").write_text(json.dumps(metrics))
    if stamped:
        launchers.stamp_job(sweep_dir, folder)
    return folder


def test_the_basic_sweepers_jobs_are_planned_in_order(tmp_path: Path) -> None:
    config = sweep_config(tmp_path, ["seed=1,2", "dataset.shape=A,B", "learner=mean"])
    assert launchers.planned_jobs(config) == [
        ["seed=1", "dataset.shape=A", "learner=mean"],
        ["seed=1", "dataset.shape=B", "learner=mean"],
        ["seed=2", "dataset.shape=A", "learner=mean"],
        ["seed=2", "dataset.shape=B", "learner=mean"],
    ]
    config.hydra.sweeper._target_ = (
        "hydra_plugins.hydra_optuna_sweeper.optuna_sweeper.OptunaSweeper"
    )
    assert launchers.planned_jobs(config) is None


def test_a_sweep_dir_belongs_to_one_multirun(tmp_path: Path) -> None:
    sweep_dir = tmp_path / "sweep"
    launchers.claim_sweep(sweep_config(sweep_dir, ["seed=1,2"]))
    with pytest.raises(launchers.ConfigError, match=r"sweep belongs to another multirun \(pid"):
        launchers.claim_sweep(sweep_config(sweep_dir, ["seed=3,4"]))
    older = tmp_path / "older"
    finished_job(older, 0, 1, stamped=False)  # an earlier multirun's, without an owner file
    with pytest.raises(launchers.ConfigError, match=r"already holds the job folders \['0'\]"):
        launchers.claim_sweep(sweep_config(older, ["seed=1,2"]))
    assert not (older / launchers.SWEEP_FILE).exists()


def test_jobs_that_never_started_or_ran_elsewhere_are_failures(tmp_path: Path) -> None:
    sweep_dir = tmp_path / "sweep"
    launchers.claim_sweep(sweep_config(sweep_dir, ["seed=1,2,3,4"]))
    finished_job(sweep_dir, 0, 1)
    finished_job(sweep_dir, 1, 2, stamped=False)  # a report this multirun did not write
    message = launchers.failure_message(sweep_dir)
    assert message is not None
    assert message.startswith(f"3 of 4 jobs in {sweep_dir} failed: 1 (seed=2), 2 (seed=3), ")
    assert "3 (seed=4); job 1: did not run in its folder (another run held it)" in message
    text = write_summary(sweep_dir)
    assert "2 of 4 jobs finished." in text  # job 1's report counts in the table, 2 and 3 do not
    assert "- job 2 (seed=3) never started" in text and "- job 3 (seed=4) never started" in text
    finished_job(sweep_dir, 2, 3)
    finished_job(sweep_dir, 3, 4)
    launchers.stamp_job(sweep_dir, sweep_dir / "1")
    assert launchers.failure_message(sweep_dir) is None


def test_jobs_in_folders_named_by_a_custom_subdir_are_found_by_number(tmp_path: Path) -> None:
    """``hydra.sweep.subdir=${seed}``: the folders are not named 0, 1, ...; the stamp's job
    number finds each in the plan, so a finished sweep is not reported as failed."""
    sweep_dir = tmp_path / "sweep"
    launchers.claim_sweep(sweep_config(sweep_dir, ["seed=7,8,9"]))
    for number, seed in enumerate((7, 8)):
        folder = finished_job(sweep_dir, number, seed, stamped=False)
        folder = folder.rename(sweep_dir / f"seed{seed}")
        launchers.stamp_job(sweep_dir, folder, number)
    message = launchers.failure_message(sweep_dir)
    assert message is not None and "1 of 3 jobs" in message
    assert message.endswith("job 2: never started"), message
    assert "2 of 3 jobs finished." in write_summary(sweep_dir)
    folder = finished_job(sweep_dir, 2, 9, stamped=False).rename(sweep_dir / "seed9")
    launchers.stamp_job(sweep_dir, folder, 2)
    assert launchers.failure_message(sweep_dir) is None


@pytest.mark.slow
def test_a_custom_subdir_multirun_ends_with_status_0(tmp_path: Path) -> None:
    done = run_cli(
        ["-m", *QUICK, "seed=1,2", "hydra.sweep.dir=s", "hydra.sweep.subdir=seed${seed}"], tmp_path
    )
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "s").iterdir() if p.is_dir()) == ["seed1", "seed2"]
    assert "2 of 2 jobs finished." in (tmp_path / "s" / "summary.md").read_text()


@pytest.mark.slow
def test_a_second_multirun_into_a_used_sweep_dir_is_refused(tmp_path: Path) -> None:
    first = run_cli(["-m", *QUICK, "seed=1,2", "hydra.sweep.dir=shared"], tmp_path)
    assert first.returncode == 0, first.stderr
    before = {p: p.read_bytes() for p in (tmp_path / "shared").glob("*/metrics.json")}
    second = run_cli(["-m", *QUICK, "seed=3,4", "hydra.sweep.dir=shared"], tmp_path)
    assert second.returncode == 2
    assert "shared belongs to another multirun" in second.stderr.splitlines()[-1]
    assert {p: p.read_bytes() for p in before} == before and len(before) == 2


@pytest.mark.slow
def test_multiruns_started_together_into_one_sweep_dir(tmp_path: Path) -> None:
    runs = [
        start_cli(["-m", *QUICK, f"seed={a},{b}", "hydra.sweep.dir=shared"], tmp_path)
        for a, b in ((1, 2), (3, 4))
    ]
    codes = []
    for run in runs:
        _, stderr = run.communicate(timeout=300)
        codes.append((run.returncode, stderr))
    assert sorted(code for code, _ in codes) == [0, 2], codes
    refused = next(stderr for code, stderr in codes if code == 2)
    assert "belongs to another multirun" in refused
    seeds = sorted(
        yaml.safe_load((job / "config.yaml").read_text())["seed"]
        for job in (tmp_path / "shared").glob("[0-9]")
    )
    assert seeds in ([1, 2], [3, 4])  # one multirun's jobs, whole
