"""Faults in what a report says: text that matplotlib would parse, numbers that are not what
they claim, an objective that is no metric, a truncated ``metrics.json``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lfdkit import Pipeline, report
from lfdkit.errors import ConfigError, DataError, LfdError
from lfdkit.experiments.summary import load_jobs

MEAN_RUN = ["learner=mean", "generaliser=none", "robot=none", "preprocess=planar"]
LINE = np.column_stack([np.linspace(0.0, 10.0, 30), np.linspace(0.0, 5.0, 30) ** 2])


@pytest.mark.parametrize(
    ("name", "units"),
    [("$x_{$_0.csv", "mm"), ("A_0.csv", "$\\frac{$"), ("$$_0.csv", "$m$"), ("A_0.csv", "$^$")],
)
def test_text_with_dollars_is_drawn_as_text(cfg, tmp_path: Path, name: str, units: str) -> None:
    demos = tmp_path / "demos"
    demos.mkdir()
    for k in range(2):
        rows = "\n".join(f"{x},{y + k}" for x, y in LINE)
        (demos / name.replace("_0", f"_{k}")).write_text(f"x,y\n{rows}\n")
    node = cfg(
        *MEAN_RUN,
        "dataset=files",
        f"dataset.path={demos}",
        "timing_repeats=1",
        "report.figures=true",
    )
    node.dataset.units = units  # as a YAML file would give it (Hydra's parser eats backslashes)
    out = tmp_path / "run"
    result = Pipeline.from_config(node, out).run()
    assert result.label == name.rpartition("_")[0] and result.metrics["units"] == units
    metrics, _ = report.read(out)
    assert set(metrics["figures"]) >= {"learned.png", "dimensions.png"}
    assert all((out / "figures" / f).stat().st_size > 1000 for f in metrics["figures"])


def test_an_objective_that_is_no_metric_leaves_no_complete_report(cfg, tmp_path: Path) -> None:
    out = tmp_path / "run"
    pipeline = Pipeline.from_config(cfg(*MEAN_RUN, "objective=reproduction.nope"), out)
    with pytest.raises(ConfigError, match="objective 'reproduction.nope' is not a numeric"):
        pipeline.run()
    assert report.status(out) == report.UNFINISHED and not (out / "metrics.json").exists()


@pytest.mark.parametrize("scale", [1e200, 1e-300])
def test_data_too_large_or_small_to_score_is_refused(cfg, tmp_path: Path, scale: float) -> None:
    from lfdkit.types import Demonstration

    for k in range(2):
        np.save(tmp_path / f"A_{k}.npy", (LINE + k) * scale)
    node = cfg(*MEAN_RUN, "dataset=files", f"dataset.path={tmp_path}")
    with pytest.raises(DataError, match=r"A_0.npy has positions of magnitude .* another unit"):
        Pipeline.from_config(node).fit()
    with pytest.raises(DataError, match=r"demonstration in here has positions of magnitude"):
        Demonstration(LINE * scale, np.arange(len(LINE)), source="here")
    with pytest.raises(ConfigError, match=r"size_mm must be in \[1e-6, 1e9\]"):
        Pipeline.from_config(cfg(*MEAN_RUN, f"dataset.size_mm={scale}"))


def test_scores_that_are_not_numbers_never_make_a_complete_report(cfg, tmp_path: Path) -> None:
    out = tmp_path / "run"
    pipeline = Pipeline.from_config(cfg(*MEAN_RUN, "timing_repeats=1", "report.figures=false"))
    result = pipeline.run(out)
    result.metrics["reproduction"]["dtw"] = float("inf")
    with pytest.raises(DataError, match=r"scores are not finite numbers \(reproduction.dtw = inf"):
        report.write(result)
    assert report.status(out) == report.UNFINISHED
    result.metrics["reproduction"]["dtw"] = 1.0
    report.write(result)
    metrics, _ = report.read(out)
    metrics["reproduction"]["mse"] = None  # what NaN became in metrics.json before
    (out / "metrics.json").write_text(json.dumps(metrics))
    assert report.status(out) == report.DAMAGED
    with pytest.raises(DataError, match="scores that are not finite numbers: not a finished"):
        report.read(out)
    with pytest.raises(LfdError, match="did not finish"):
        Pipeline.from_run_dir(out)


@pytest.mark.parametrize("content", ['{"status": "complete", "reproduction": {"ms', "[1, 2]"])
def test_summary_of_a_truncated_metrics_json_names_the_job(tmp_path: Path, content: str) -> None:
    from lfdkit.experiments.summary import main

    job = tmp_path / "sweep" / "0"
    (job / ".hydra").mkdir(parents=True)
    (job / ".hydra" / "config.yaml").write_text(
        "summary: {rows: learner.name, metrics: {MSE: reproduction.mse}}\nlearner: {name: mean}\n"
    )
    (job / "metrics.json").write_text(content)
    (failed,) = load_jobs(tmp_path / "sweep")
    assert failed.metrics is None and "truncated" in str(failed.error)
    assert main([str(tmp_path / "sweep")]) == 1  # written, and no job finished
    assert "0 of 1 jobs finished" in (tmp_path / "sweep" / "summary.md").read_text()
