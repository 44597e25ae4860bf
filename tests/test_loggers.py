"""The ``logger=`` group: csv always (the run's own files), tensorboard and mlflow when
their packages are installed; a missing package is one line naming the extra."""

from __future__ import annotations

import csv
import importlib.util
import json
import sys
from pathlib import Path

import pytest

from lfdkit import Pipeline
from lfdkit.errors import ConfigError
from lfdkit.learners.gan import training
from lfdkit.loggers import CsvLogger, build, numbers

#: A GAN of three epochs on the 2D handwriting: its losses are the rows the loggers get.
GAN = ("experiment=gan_fast", "learner.epochs=3", "learner.min_epochs=3", "metrics=[dtw]")


def test_csv_logger_writes_one_row_per_step_and_leaves_final_metrics_to_metrics_json(
    tmp_path: Path,
) -> None:
    logger = CsvLogger(tmp_path)
    logger.log_params({"learner.name": "gan"})
    for epoch in (1, 2):
        logger.log_metrics({"loss_d": 1.0 / epoch, "loss_g": 2.0 * epoch}, step=epoch, prefix="t")
    logger.log_metrics({"reproduction.dtw": 0.5})
    logger.close()
    with (tmp_path / "t.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [list(row) for row in rows] == [["epoch", "loss_d", "loss_g"]] * 2
    assert [(r["epoch"], float(r["loss_d"]), float(r["loss_g"])) for r in rows] == [
        ("1", 1.0, 2.0),
        ("2", 0.5, 4.0),
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


def test_default_run_logs_the_gans_losses_to_gan_training_csv(cfg, tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    result = Pipeline.from_config(cfg(*GAN), run_dir).run()
    with (run_dir / "gan_training.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == list(training.HISTORY_COLUMNS)
    assert (
        [int(r["epoch"]) for r in rows]
        == [1, 2, 3]
        == list(range(1, result.metrics["learner"]["epochs"] + 1))
    )
    assert not (run_dir / "tensorboard").exists()


def test_a_learner_without_epochs_writes_no_training_csv(cfg, tmp_path: Path) -> None:
    Pipeline.from_config(cfg("metrics=[dtw]"), tmp_path).run()
    assert not list(tmp_path.glob("*_training.csv"))


@pytest.mark.parametrize("name,package", [("tensorboard", "tensorboard"), ("mlflow", "mlflow")])
def test_a_missing_package_is_one_line_naming_the_extra(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, name: str, package: str
) -> None:
    monkeypatch.setitem(sys.modules, package, None)  # import raises ImportError
    with pytest.raises(ConfigError, match=r"logger=\w+ needs the \w+ package.*lfdkit\[loggers\]"):
        build({"logger": {"name": name}}, tmp_path)


def test_numbers_keeps_finite_numbers_only() -> None:
    metrics = {"status": "complete", "a": {"b": 1, "ok": True, "nan": float("nan")}, "c": [1]}
    assert numbers(metrics) == {"a.b": 1.0}


@pytest.mark.skipif(importlib.util.find_spec("tensorboard") is None, reason="tensorboard missing")
def test_tensorboard_logger_holds_the_losses_per_epoch_and_the_final_metrics(
    cfg, tmp_path: Path
) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run_dir = tmp_path / "run"
    result = Pipeline.from_config(cfg(*GAN, "logger=tensorboard"), run_dir).run()
    events = EventAccumulator(str(run_dir / "tensorboard")).Reload()
    losses = events.Scalars("gan_training/loss_d")
    assert [e.step for e in losses] == [1, 2, 3]
    dtw = events.Scalars("reproduction.dtw")
    assert dtw[-1].value == pytest.approx(result.metrics["reproduction"]["dtw"], rel=1e-6)
    assert (run_dir / "gan_training.csv").is_file()  # csv runs beside it


@pytest.mark.skipif(importlib.util.find_spec("mlflow") is None, reason="mlflow missing")
def test_mlflow_logger_writes_a_run_to_the_local_file_store(cfg, tmp_path: Path) -> None:
    from mlflow.tracking import MlflowClient

    store = (tmp_path / "mlruns").as_uri()
    run_dir = tmp_path / "run"
    Pipeline.from_config(cfg(*GAN, "logger=mlflow", f"logger.tracking_uri={store}"), run_dir).run()
    client = MlflowClient(tracking_uri=store)
    (run,) = client.search_runs([client.get_experiment_by_name("lfdkit").experiment_id])
    assert run.info.run_name == "run" and run.info.status == "FINISHED"
    assert run.data.params["learner.name"] == "gan"
    saved = json.loads((run_dir / "metrics.json").read_text())
    assert run.data.metrics["reproduction.dtw"] == pytest.approx(saved["reproduction"]["dtw"])
    history = client.get_metric_history(run.info.run_id, "gan_training/loss_d")
    assert sorted(m.step for m in history) == [1, 2, 3]
    with pytest.raises(ConfigError, match="objective"):  # fails after training, before its report
        Pipeline.from_config(
            cfg(*GAN, "logger=mlflow", f"logger.tracking_uri={store}", "objective=nope"),
            tmp_path / "failed",
        ).run()
    (failed,) = [
        r for r in client.search_runs([run.info.experiment_id]) if r.info.run_name == "failed"
    ]
    assert failed.info.status == "FAILED"
    assert len(client.get_metric_history(failed.info.run_id, "gan_training/loss_d")) == 3
