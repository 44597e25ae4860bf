"""The noise filter, the table1/table2 experiment configs and the multirun summary."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import run_cli

from lfdkit.cli import main as cli_main
from lfdkit.datasets.lasa import LasaDataset
from lfdkit.errors import ConfigError, DataError
from lfdkit.experiments import summary
from lfdkit.filters.chain import FilterChain
from lfdkit.filters.noise import NoiseFilter
from lfdkit.pipeline import Pipeline
from lfdkit.registry import FILTERS


@pytest.fixture(scope="module")
def lasa():
    return LasaDataset(shape="Sshape").load()


def test_noise_is_gaussian_in_dataset_units_and_seeded(lasa) -> None:
    noisy = NoiseFilter(sigma=2.0, seed=5).fit_transform(lasa)
    added = np.concatenate([n.positions - c.positions for n, c in zip(noisy, lasa, strict=True)])
    assert added.std() == pytest.approx(2.0, rel=0.02)
    assert abs(added.mean()) < 0.06  # 3 standard errors of 14000 samples
    again = NoiseFilter(sigma=2.0, seed=5).transform(lasa)
    other = NoiseFilter(sigma=2.0, seed=6).transform(lasa)
    np.testing.assert_array_equal(again[3].positions, noisy[3].positions)
    assert not np.allclose(other[3].positions, noisy[3].positions)
    assert NoiseFilter(sigma=0.0).transform(lasa) is lasa
    with pytest.raises(ConfigError, match="sigma"):
        FILTERS.build("noise", {"sigma": -1.0})


def test_noise_reaches_training_demos_only(lasa) -> None:
    chain = FilterChain.from_config({"noise": {"sigma": 1.5}, "normalize": {"mode": "minmax"}})
    assert NoiseFilter.train_only is True
    train = chain.fit_transform(lasa)
    clean = chain.transform(lasa)
    np.testing.assert_allclose(chain.inverse(clean[0].positions), lasa[0].positions, atol=1e-9)
    difference = chain.inverse(train[0].positions) - lasa[0].positions
    assert difference.std() == pytest.approx(1.5, rel=0.1)


def test_table1_pipeline_trains_on_noise_and_scores_on_clean_test_demos(cfg) -> None:
    config = cfg("experiment=table1", "preprocess.filters.noise.sigma=3.0", "dataset.shape=Sshape")
    assert list(config.preprocess.filters) == ["resample", "noise", "normalize"]
    pipeline = Pipeline.from_config(config).fit()
    assert (len(pipeline.train), len(pipeline.test)) == (5, 2)
    raw_train = pipeline.chain.inverse(pipeline.train[0].positions)
    clean_train = pipeline.chain.inverse(pipeline.clean_train[0].positions)
    assert np.std(raw_train - clean_train) == pytest.approx(3.0, rel=0.1)
    test_positions = pipeline.chain.inverse(pipeline.test[0].positions)
    held_out = LasaDataset(shape="Sshape", demos=[5]).load()[0].positions
    assert np.abs(test_positions[[0, -1]] - held_out[[0, -1]]).max() < 1e-9


@pytest.mark.parametrize("experiment", ["table1", "table2"])
def test_experiment_sweeps_name_existing_options(experiment: str) -> None:
    from lfdkit.config import group_options, prepare_options

    conf = Path(__file__).resolve().parents[1] / "conf"
    node = yaml.safe_load((conf / "experiment" / f"{experiment}.yaml").read_text())
    params = node["hydra"]["sweeper"]["params"]
    group = "learner" if experiment == "table1" else "generaliser"
    options = params[group].split(",")
    assert {"dmp", "promp"} <= set(options)
    prepare_options()
    for option in options:  # a registered plugin or a preset in conf/<group>/
        assert option in group_options(group), option
    assert "summary" in node  # the default hydra/callbacks=lfdkit writes it


def test_every_multirun_has_the_summary_and_failed_jobs_callbacks() -> None:
    conf = Path(__file__).resolve().parents[1] / "conf"
    config = yaml.safe_load((conf / "config.yaml").read_text())
    assert {"override hydra/callbacks": "lfdkit"} in config["defaults"]
    callbacks = yaml.safe_load((conf / "hydra" / "callbacks" / "lfdkit.yaml").read_text())
    targets = [node["_target_"] for node in callbacks.values()]
    # Hydra calls end-of-multirun callbacks in reverse order: the summary before the exit.
    assert targets == [
        "lfdkit.experiments.launchers.FailedJobsCallback",
        "lfdkit.experiments.summary.SummaryCallback",
    ]


SPEC = {
    "title": "Table X",
    "rows": "learner.name",
    "order": ["gan", "dmp", "mean"],
    "columns": "preprocess.filters.noise.sigma",
    "metrics": {"MSE": "reproduction.mse", "Generation (ms)": "generation_ms"},
    "panels": ["dataset.shape"],
}


def fake_job(root: Path, number: int, learner: str, shape: str, sigma: float, mse: float | None):
    folder = root / str(number)
    (folder / ".hydra").mkdir(parents=True)
    config = {
        "learner": {"name": learner},
        "dataset": {"name": "lasa", "shape": shape},
        "preprocess": {"filters": {"noise": {"sigma": sigma}}},
        "summary": SPEC,
    }
    (folder / ".hydra" / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    if mse is None:
        (folder / "error.txt").write_text("ConfigError: something was wrong\n")
        return
    metrics = {"reproduction": {"mse": mse}, "generation_ms": 10.0 * mse}
    (folder / "metrics.json").write_text(json.dumps(metrics))
    curve = np.stack([np.linspace(0, 1, 20), np.sin(np.linspace(0, 3, 20))], axis=1)
    np.savez(folder / "trajectories.npz", demos=curve[None], generated=curve * mse)


@pytest.fixture
def sweep(tmp_path: Path) -> Path:
    jobs = [
        ("mean", "Sshape", 0.0, 1.0),
        ("mean", "GShape", 0.0, 3.0),
        ("mean", "Sshape", 1.0, 5.0),
        ("mean", "GShape", 1.0, 7.0),
        ("dmp", "Sshape", 0.0, 2.0),
        ("dmp", "GShape", 0.0, None),  # failed
        ("dmp", "Sshape", 1.0, 4.0),
        ("dmp", "GShape", 1.0, 8.0),
    ]
    for number, job in enumerate(jobs):
        fake_job(tmp_path, number, *job)
    (tmp_path / "multirun.yaml").write_text("hydra: {}\n")
    return tmp_path


def test_summary_averages_per_method_and_column(sweep: Path) -> None:
    text = summary.write_summary(sweep)
    lines = text.splitlines()
    assert lines[0] == "# Table X"
    assert lines[2] == (
        "| Method | MSE (sigma=0.0) | MSE (sigma=1.0) | Generation (ms) (sigma=0.0) | "
        "Generation (ms) (sigma=1.0) |"
    )
    assert lines[4] == "| dmp | 2 | 6 | 20 | 60 |"  # order: as configured, gan absent
    assert lines[5] == "| mean | 2 | 6 | 20 | 60 |"
    assert "Mean over dataset.shape in {Sshape, GShape}." in text
    assert "7 of 8 jobs finished." in text
    assert "- job 5 failed: ConfigError: something was wrong" in text
    with (sweep / "summary.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    dmp = rows[0]
    assert dmp["method"] == "dmp"
    assert float(dmp["MSE (sigma=0.0) mean"]) == 2.0 and dmp["MSE (sigma=0.0) n"] == "1"
    assert float(dmp["MSE (sigma=1.0) std"]) == pytest.approx(2.0)
    with (sweep / "jobs.csv").open() as stream:
        jobs = list(csv.DictReader(stream))
    assert len(jobs) == 8 and jobs[5]["status"] == "failed" and jobs[5]["MSE"] == ""
    assert (sweep / "summary_grid.png").stat().st_size > 1000


def test_summary_command_rebuilds_and_reports_bad_dirs(sweep: Path, tmp_path, capsys) -> None:
    assert summary.main([str(sweep)]) == 0
    assert "| mean | 2 | 6 | 20 | 60 |" in capsys.readouterr().out
    assert (sweep / "summary.md").is_file()
    assert cli_main(["summary", str(tmp_path / "missing")]) == 2
    assert "not a directory" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(DataError, match="no job folders"):
        summary.write_summary(empty)


def test_ranks_table_orders_methods_per_column() -> None:
    table = summary.Table(
        methods=["gan", "dmp", "mean"],
        columns=["MSE", "DTW"],
        cells={
            ("gan", "MSE"): (0.1, 0.0, 3),
            ("dmp", "MSE"): (0.3, 0.0, 3),
            ("mean", "MSE"): (0.2, 0.0, 3),
            ("gan", "DTW"): (9.0, 0.0, 3),
            ("mean", "DTW"): (5.0, 0.0, 3),
        },
    )
    lines = summary.ranks_table(table)
    assert "| gan | 1 | 2 | 1.50 |" in lines
    assert "| dmp | 3 | n/a | 3.00 |" in lines  # no DTW: left out of that column's ranking
    assert "| mean | 2 | 1 | 1.50 |" in lines


def read_summary(sweep_dir: Path) -> str:
    assert (sweep_dir / "summary.md").is_file(), sorted(p.name for p in sweep_dir.iterdir())
    return (sweep_dir / "summary.md").read_text()


@pytest.mark.slow
def test_table1_multirun_writes_its_summary(tmp_path: Path) -> None:
    sweep_dir = tmp_path / "table1"
    done = run_cli(
        [
            "-m",
            "experiment=table1",
            "learner=mean,promp",
            "dataset.shape=Sshape",
            f"hydra.sweep.dir={sweep_dir}",
        ],
        tmp_path,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    text = read_summary(sweep_dir)
    rows = [line.split(" |")[0] for line in text.splitlines() if line.startswith("| ")][1:]
    # the protocol's rows (mean on its Bezier set, promp on the raw demos) come first
    assert rows[:4] == ["| mean bezier", "| promp raw", "| mean raw", "| promp bezier"]
    assert "MSE (sigma=3.0)" in text and "8 of 8 jobs finished." in text
    for job in sweep_dir.glob("[0-9]*"):
        metrics = json.loads((job / "metrics.json").read_text())
        assert metrics["n_demos"] == {"train": 5, "test": 2}
        ran = yaml.safe_load((job / "config.yaml").read_text())
        # the Bezier fit reports itself; the raw demonstrations pass through unreported
        fitted = "fit_rmse_mean" in metrics["representation"]
        assert fitted == (ran["representation"]["name"] == "bezier"), job


@pytest.mark.slow
def test_table2_multirun_writes_its_summary(tmp_path: Path) -> None:
    sweep_dir = tmp_path / "table2"
    done = run_cli(
        [
            "-m",
            "experiment=table2",
            "learner=mean",  # the generalisers are what table 2 compares; the GAN's are slow
            "dataset.shape=Sshape",
            "task.start=[-120,100]",
            "task.goal=[80,-60]",
            f"hydra.sweep.dir={sweep_dir}",
        ],
        tmp_path,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    text = read_summary(sweep_dir)
    for row in ("| affine scaled |", "| affine kept |", "| dmp |", "| promp |"):
        assert row in text
    with (sweep_dir / "summary.csv").open() as stream:
        rows = {r["method"]: r for r in csv.DictReader(stream)}
    assert float(rows["affine kept"]["Start error mean"]) < 1e-9
    assert float(rows["affine kept"]["Goal error mean"]) < 1e-9
    # the default (a similarity) keeps the shape; eq. 21 taken literally does not
    assert float(rows["affine scaled"]["Procrustes mean"]) < 1e-6
    assert float(rows["affine kept"]["Procrustes mean"]) > 0.01


def test_summary_says_which_swept_values_no_job_finished(tmp_path: Path) -> None:
    """Every job of one shape failed: the mean is not "over" that shape, and the summary says
    so; ``values`` relabels a row key's values and ``layout: long`` gives a row per method and
    column value (the moving-goal table once had 21 columns and rows named "affine False")."""
    for number, job in enumerate(
        [("mean", "Sshape", 0.0, 1.0), ("mean", "Angle", 0.0, None), ("dmp", "Angle", 1.0, None)]
        + [("dmp", "Sshape", 1.0, 2.0), ("mean", "Sshape", 1.0, 3.0)]
    ):
        fake_job(tmp_path, number, *job)
    (tmp_path / "multirun.yaml").write_text("hydra: {}\n")
    text = summary.write_summary(tmp_path)
    assert (
        "Mean over dataset.shape in {Sshape}. No job with dataset.shape = Angle finished." in text
    )
    jobs = summary.load_jobs(tmp_path)
    spec = {**SPEC, "layout": "long", "values": {"learner.name": {"mean": "mean (null)"}}}
    table = summary.aggregate(jobs, spec)
    lines = summary.markdown(table, jobs, spec).splitlines()
    assert lines[2] == "| Method | sigma | MSE | Generation (ms) |"
    assert "| mean (null) | 0.0 | 1 | 10 |" in lines and "| mean (null) | 1.0 | 3 | 30 |" in lines
    assert "| dmp | 1.0 | 2 | 20 |" in lines and not any("| dmp | 0.0 |" in x for x in lines)


def test_the_summary_command_fails_when_no_job_finished(tmp_path: Path, capsys) -> None:
    """Its files are written (they list the failed jobs), and the exit status says that they
    summarise nothing; one finished job is enough for 0."""
    for number, job in enumerate([("mean", "Sshape", 0.0, None), ("dmp", "Angle", 1.0, None)]):
        fake_job(tmp_path, number, *job)
    (tmp_path / "multirun.yaml").write_text("hydra: {}\n")
    assert summary.main([str(tmp_path)]) == 1
    assert "0 of 2 jobs finished" in capsys.readouterr().out
    fake_job(tmp_path, 2, "mean", "Sshape", 1.0, 3.0)
    assert summary.main([str(tmp_path)]) == 0
