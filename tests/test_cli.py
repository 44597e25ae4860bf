"""The ``lfdkit`` command in a subprocess, as a user runs it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import run_cli

pytestmark = pytest.mark.slow


def reports(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.rglob("metrics.json"))


def test_default_run_is_the_papers_pipeline(tmp_path: Path) -> None:
    done = run_cli(["learner.progress=false"], tmp_path, base=())
    assert done.returncode == 0, done.stderr
    (run,) = reports(tmp_path / "outputs")
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["label"] == "7" and (run / "trajectories.npz").is_file()
    assert metrics["learner"]["name"] == "gan"
    assert metrics["preprocess"]["mad"]["n_clipped"] > 0
    assert metrics["preprocess"]["svd_plane"]["residual_rms"] < 0.5  # mm: noise 0.15 mm
    generalisation = metrics["generalisation"]
    assert generalisation["name"] == "affine" and generalisation["procrustes"] <= 1e-6
    assert generalisation["task"]["derived"]
    assert metrics["robot"]["name"] in ("ur5e", "kinematic")
    assert metrics["robot"]["demo_dca"] > 0.95
    assert (run / "figures" / "overview.png").is_file()
    output = done.stderr + done.stdout
    assert "report in" in output and "generalisation" in output and "robot" in output


def test_two_job_multirun(tmp_path: Path) -> None:
    done = run_cli(["-m", "dataset=lasa", "dataset.shape=Angle,GShape"], tmp_path)
    assert done.returncode == 0, done.stderr
    runs = reports(tmp_path / "outputs" / "multirun")
    labels = sorted(json.loads((r / "metrics.json").read_text())["label"] for r in runs)
    assert labels == ["Angle", "GShape"]
    (summary,) = (tmp_path / "outputs" / "multirun").glob("*/*/summary.md")
    rows = [
        line for line in summary.read_text().splitlines() if line.startswith("| dataset.shape=")
    ]
    assert len(rows) == 2 and all("| ok |" in row for row in rows), summary.read_text()
    assert (summary.parent / "jobs.csv").is_file()


@pytest.mark.parametrize(
    "args,match",
    [
        (["dataset.shape=Q"], "shape 'Q' is not a built-in character"),
        (["learner.name=meen"], "unknown learner 'meen'. Did you mean 'mean'"),
        (["dataset=lasa", "dataset.shape=Sshap"], "Did you mean 'Sshape'"),
        (["preprocess.filters.resample.n_points=1"], "n_points must be >= 2"),
        (["dataset=files", "dataset.path=/nonexistent"], "does not exist"),
        (["learner=meen"], "Could not find 'learner/meen'. Did you mean 'mean'?"),
        (["dataset.foo=1"], "'dataset' has no key 'foo'"),
        (["dataset.shap=A"], "Did you mean 'dataset.shape'?"),
        (["sumary"], "unknown command 'sumary'. Did you mean 'lfdkit summary'?"),
        (["-m", "dataset.shap=A,G"], "Did you mean 'dataset.shape'?"),
        (["-m", "learner=mean,meen"], "Could not find 'learner/meen' in the sweep"),
        (["generaliser=none", "task.start=[0,0]", "task.goal=[1,1]"], "generaliser=none ignores"),
        (["timing_repeats=abc"], "timing_repeats = 'abc' should be an integer in [1, 10000]"),
        (["dataset=files"], "Missing mandatory value: path"),
        (["learner.resume=true"], "learner.resume is now checkpoint.resume"),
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
    described = run_cli(["plugins", "savgol", "gan"], tmp_path)
    assert described.returncode == 0, described.stderr
    lines = described.stdout.splitlines()
    assert lines[0].startswith("filter 'savgol'") and "Savitzky-Golay" in lines[0]
    window = next(line.split() for line in lines if line.split()[0] == "window")
    assert window[1:3] == ["int", "21"] and "(>= 3)" in " ".join(window)
    gan = {line.split()[0] for line in lines[lines.index(next(x for x in lines if "'gan'" in x)) :]}
    assert {"alpha_dilate", "latent_dim", "instance_noise"} <= gan
    unknown = run_cli(["plugins", "gann"], tmp_path)
    assert unknown.returncode == 2 and "Did you mean 'gan'" in unknown.stderr
    helped = run_cli(["--help"], tmp_path)
    assert helped.returncode == 0 and "lfdkit plugins" in helped.stdout
    assert "dataset: files, handwriting, handwriting_3d, lasa" in helped.stdout


def test_version_is_lfdkits(tmp_path: Path) -> None:
    from importlib.metadata import version

    import lfdkit

    done = run_cli(["--version"], tmp_path, base=())
    assert done.returncode == 0 and done.stdout.strip() == f"lfdkit {lfdkit.__version__}"
    assert version("lfdkit") == lfdkit.__version__  # the installed metadata reads the same


def test_the_last_line_names_the_re_planning_numbers() -> None:
    from lfdkit.cli import headline

    metrics = {
        "reproduction": {"mse": 1.0, "dtw": 2.0, "dca": 0.9},
        "robot": {
            "name": "kinematic",
            "tracking_rms_mm": 0.1,
            "online": {"method": "affine", "final_goal_error_mm": 0.25, "replan_ms_p99": 0.5},
        },
        "generation_ms": 0.01,
    }
    line = headline(metrics)
    assert "re-planning (affine) final_goal_error_mm=0.25 replan_ms_p99=0.5" in line
    assert "re-planning" not in headline({**metrics, "robot": {"tracking_rms_mm": 0.1}})


def test_two_hydra_modes_are_one_line(tmp_path: Path) -> None:
    done = run_cli(["-m", "--cfg", "job"], tmp_path)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "lfdkit: error: give one of --multirun, --cfg at a time (e.g. lfdkit --cfg job "
        "OVERRIDES shows the config of a run; lfdkit -m OVERRIDES runs the sweep)"
    ]


def test_one_progress_override_holds_for_a_sweep_over_every_learner() -> None:
    """``lfdkit -m experiment=table1 learner.progress=false`` composes for every learner the
    sweep names (the per-class learners once had no such parameter)."""
    import yaml

    from lfdkit import compose
    from lfdkit.config import config_dir

    table1 = yaml.safe_load((config_dir() / "experiment" / "table1.yaml").read_text())
    learners = table1["hydra"]["sweeper"]["params"]["learner"].split(",")
    assert {"gan", "mean", "dmp", "promp", "gmr"} <= set(learners)
    for learner in learners:
        cfg = compose(["experiment=table1", f"learner={learner}", "learner.progress=false"])
        assert cfg.learner.progress is False, learner
