"""The Python API end to end on real data, and bad input stopping the run cleanly."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lfdkit import Pipeline
from lfdkit.errors import ConfigError, DataError, LfdError
from lfdkit.metrics.trajectory import dtw
from lfdkit.report import read


def test_default_run_writes_the_report(cfg, tmp_path: Path) -> None:
    result = Pipeline.from_config(cfg("report.figures=true"), tmp_path).run()
    metrics, trajectories = read(tmp_path)
    assert metrics["label"] == "7" and metrics["units"] == "mm"
    for key in ("mse", "rmse", "dtw", "frechet", "dca", "jerk", "start_error", "goal_error"):
        assert np.isfinite(metrics["reproduction"][key])
    assert metrics["generation_ms"] > 0
    assert trajectories["demos"].shape == (7, 200, 2)
    assert trajectories["generated"].shape == (200, 2)
    # In millimetres again: the '7' is about 40 mm tall, and the mean follows the demos.
    assert 35 < np.ptp(trajectories["generated"][:, 1]) < 45
    assert metrics["reproduction"]["dca"] > 0.95
    assert {"learned.png", "dimensions.png"} <= set(metrics["figures"])
    assert all((tmp_path / "figures" / f).stat().st_size > 1000 for f in metrics["figures"])
    assert result.metrics["reproduction"] == metrics["reproduction"]


def test_run_dir_rebuilds_the_pipeline_without_data(cfg, tmp_path: Path) -> None:
    config = cfg("dataset.as_3d=true", "preprocess=robot3d", "report.figures=true")
    Pipeline.from_config(config, tmp_path).run()
    _, trajectories = read(tmp_path)
    again = Pipeline.from_run_dir(tmp_path)
    generated = again.generate()
    np.testing.assert_allclose(generated.positions, trajectories["generated"], atol=1e-9)
    assert generated.n_dims == 3  # lifted back from the plane
    plane = again.chain.find("svd_plane")
    assert np.abs((generated.positions - plane.centre) @ plane.normal).max() < 1e-9
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["preprocess"]["mad"]["n_clipped"] > 0
    assert metrics["preprocess"]["svd_plane"]["residual_rms"] < 0.5
    assert "preprocess_3d.png" in metrics["figures"]


def test_checkpoint_skips_training(cfg, tmp_path: Path) -> None:
    first = Pipeline.from_config(cfg("dataset.shape=A"), tmp_path / "a").run()
    loaded = Pipeline.from_config(
        cfg("dataset.shape=A", f"checkpoint.load={tmp_path / 'a' / 'learner'}"), tmp_path / "b"
    ).run()
    np.testing.assert_allclose(loaded.trajectories["generated"], first.trajectories["generated"])


def test_a_run_dir_from_before_the_checkpoint_node_loads(cfg, tmp_path: Path) -> None:
    """A run dir written when ``checkpoint`` and ``resume`` were learner keys loads as it did:
    they move into the ``checkpoint:`` node, and the learner is not given them."""
    import yaml

    first = Pipeline.from_config(cfg("dataset.shape=A"), tmp_path).run()
    config_file = tmp_path / "config.yaml"
    written = yaml.safe_load(config_file.read_text())
    assert written.pop("checkpoint") == {"load": None, "resume": False}
    written["learner"].update(checkpoint=None, resume=False)
    config_file.write_text(yaml.safe_dump(written, sort_keys=False))
    again = Pipeline.from_run_dir(tmp_path)
    assert again.stages.checkpoint == str(tmp_path / "learner") and again.stages.resume is False
    assert again.cfg["learner"] == {"name": "mean", "progress": True, "n_points": None}
    generated = again.generate("A").positions
    np.testing.assert_allclose(generated, first.trajectories["generated"], atol=1e-9)


def test_held_out_split_and_multi_class(cfg) -> None:
    result = Pipeline.from_config(
        cfg("dataset=lasa", "dataset.shape=[Angle,GShape]", "split.n_test=2", "label=GShape")
    ).run()
    assert result.metrics["n_demos"] == {"train": 10, "test": 4}
    assert result.label == "GShape" and result.trajectories["reference"].shape == (2, 200, 2)
    # The mean of the training demos is close to the held-out ones.
    assert result.metrics["reproduction"]["dtw"] < 60
    with pytest.raises(ConfigError, match="lower split.n_test"):
        Pipeline.from_config(cfg("dataset=lasa", "split.n_test=7")).run()
    with pytest.raises(ConfigError, match="label=9 is not in the data"):
        Pipeline.from_config(cfg("label=9")).run()


def test_lasa_reproduction_in_dataset_units(cfg) -> None:
    result = Pipeline.from_config(cfg("dataset=lasa", "dataset.shape=Sshape")).run()
    generated = result.trajectories["generated"]
    assert np.linalg.norm(generated[-1]) < 2.0  # LASA motions end at the origin
    assert dtw(generated, result.trajectories["reference"][0]) < 80


def write_demo(folder: Path, name: str, positions: np.ndarray) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    np.save(folder / name, positions)


@pytest.mark.parametrize(
    "case,overrides,error,match",
    [
        ("nan", [], DataError, "NaN or inf"),
        ("short", ["preprocess=robot3d"], DataError, "fewer than the window"),
        ("dims", [], DataError, "mixes dimensions"),
        ("empty", [], DataError, "no .csv, .npy or .npz"),
        ("ok", ["representation.n_segments=0"], ConfigError, "n_segments"),
        ("ok", ["learner.n_points=1"], ConfigError, "n_points must be >= 2"),
        ("ok", ["preprocess.filters.resample.by=distance"], ConfigError, "by"),
    ],
)
def test_bad_input_stops_with_a_clear_error(cfg, tmp_path, case, overrides, error, match) -> None:
    data = tmp_path / "data"
    data.mkdir()
    line = np.column_stack([np.linspace(0, 1, 50), np.sin(np.linspace(0, 3, 50))])
    if case in ("ok", "nan", "dims"):
        write_demo(data, "a_0.npy", line)
        write_demo(data, "a_1.npy", line + 0.01)
    if case == "nan":
        bad = line.copy()
        bad[10] = np.nan
        write_demo(data, "a_2.npy", bad)
    if case == "dims":
        write_demo(data, "a_2.npy", np.column_stack([line, line[:, :1]]))
    if case == "short":
        write_demo(data, "a_0.npy", np.zeros((8, 3)) + np.arange(8)[:, None])
    out = tmp_path / "run"
    with pytest.raises(error, match=match) as info:
        Pipeline.from_config(cfg("dataset=files", f"dataset.path={data}", *overrides), out).run()
    assert isinstance(info.value, LfdError) and "\n" not in str(info.value)
    assert not (out / "metrics.json").exists()


@pytest.mark.parametrize(
    "override,match",
    [
        ("seed=-1", "seed = -1 should be an integer in .0, 4294967295."),
        ("split=5", "split = 5 should be a mapping"),
        ("split.n_test=-1", "split.n_test = -1"),
        ("timing_repeats=0", "timing_repeats = 0 should be an integer in .1, 10000."),
        ("preprocess.filters.resample=5", "must be a mapping of parameters"),
    ],
)
def test_bad_top_level_settings(cfg, override: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        Pipeline.from_config(cfg(override))


def test_single_metric_and_mad_after_another_step(cfg, tmp_path: Path) -> None:
    result = Pipeline.from_config(cfg("metrics=dtw")).run()
    assert list(result.metrics["reproduction"]) == ["dtw"]
    moved = cfg(
        "dataset.as_3d=true",
        "preprocess=robot3d",
        "~preprocess.filters.mad",
        "+preprocess.filters.mad={window:11}",
        "report.figures=true",
    )
    done = Pipeline.from_config(moved, tmp_path).run()
    assert "preprocess_3d.png" in done.metrics["figures"]


def _joint_space_folder(folder, n_demos: int, n_points: int):
    """``n_demos`` 7-D demonstrations (joint angles over time), one ``.npy`` each."""
    folder.mkdir()
    t = np.linspace(0.0, 1.0, n_points)
    for i in range(n_demos):
        np.save(
            folder / f"j_{i}.npy", np.stack([np.sin((k + 1) * t + 0.05 * i) for k in range(7)], 1)
        )
    return folder


def test_joint_space_demos_get_a_full_report(cfg, tmp_path) -> None:
    """7-D demonstrations (joint angles): the report draws its first two coordinates and every
    one over time (the path figure once crashed on them: no metrics.json)."""
    folder = _joint_space_folder(tmp_path / "joints", 4, 100)
    out = tmp_path / "run"
    result = Pipeline.from_config(
        cfg("dataset=files", f"dataset.path={folder}", "report.figures=true"), out
    ).run()
    assert result.trajectories["generated"].shape[1] == 7
    assert {"learned.png", "dimensions.png", "overview.png"} <= set(result.metrics["figures"])
    assert (out / "metrics.json").exists()


def test_a_generaliser_that_cannot_take_the_datas_dims_is_refused_before_training(
    cfg, tmp_path
) -> None:
    folder = _joint_space_folder(tmp_path / "joints", 3, 50)
    pipeline = Pipeline.from_config(
        cfg("dataset=files", f"dataset.path={folder}", "learner=gan", "generaliser=affine")
    )
    with pytest.raises(DataError, match="generaliser 'affine' works on 2D or 3D .* 7D"):
        pipeline.validate()  # what fit() calls first: no training has happened


def test_metrics_name_the_dataset_for_built_in_data(cfg, tmp_path) -> None:
    metrics = Pipeline.from_config(cfg("dataset.shape=A"), tmp_path / "run").run().metrics
    assert metrics["dataset"] == {
        "name": "handwriting",
        "labels": ["A"],
        "n_dims": 2,
        "units": "mm",
    }


def test_the_task_is_resolved_once_and_checked_once_per_generaliser(cfg) -> None:
    """``validate()`` resolves the config's task from the preprocessed demonstrations before
    any training; the run generalises to exactly that task, and a generaliser plugin that
    implements only ``adapt`` gets the task checked by ``Generaliser.generalise``."""
    from lfdkit.generalisers.base import Generaliser
    from lfdkit.task import Task

    pipeline = Pipeline.from_config(cfg("generaliser=affine"))
    task = pipeline.validate().resolved_task
    assert task is not None and task.derived and pipeline.learner is not None
    assert not pipeline.fitted  # nothing trained yet
    result = pipeline.run()
    assert result.metrics["generalisation"]["task"] == task.report()
    assert pipeline.task(2) is task

    seen: list[Task] = []

    class Shift(Generaliser):
        def adapt(self, trajectory, task, demos=None):
            seen.append(task)
            return trajectory.with_positions(trajectory.positions - trajectory.start + task.start)

    made = pipeline.generate()
    moved = Shift().generalise(made, Task([1.0, 2.0], [3.0, 4.0]))
    np.testing.assert_allclose(moved.positions[0], [1.0, 2.0])
    assert seen[0].start.dtype == float and seen[0].start.shape == (2,)
    with pytest.raises(ConfigError, match=r"generaliser 'Shift': goal .* NaN"):
        Shift().generalise(made, Task([1.0, 2.0], [np.nan, 4.0]))
    with pytest.raises(ConfigError, match=r"generaliser 'Shift': start has 3 coordinates"):
        Shift().generalise(made, Task([1.0, 2.0, 3.0], [3.0, 4.0, 5.0]))
    assert len(seen) == 1  # the bad tasks never reached adapt()


def test_report_write_takes_a_result_and_a_dir_only(cfg, tmp_path: Path) -> None:
    """A run without a dir can be written later, anywhere, from its result alone; the dir
    rebuilds the pipeline like any run dir."""
    from lfdkit import report

    result = Pipeline.from_config(cfg("dataset.shape=A", "report.figures=true")).run()
    assert result.output_dir is None and result.config["dataset"]["shape"] == "A"
    report.write(result, tmp_path / "later")
    metrics, trajectories = read(tmp_path / "later")
    np.testing.assert_allclose(trajectories["generated"], result.trajectories["generated"])
    assert {"overview.png", "learned.png"} <= set(metrics["figures"])
    again = Pipeline.from_run_dir(tmp_path / "later").generate()
    np.testing.assert_allclose(again.positions, result.trajectories["generated"], atol=1e-9)


def test_a_plugins_own_figures_follow_report_figures(cfg, tmp_path: Path) -> None:
    """The GAN's loss figure and the robot's figure are drawn through the report's hook: with
    ``report.figures=false`` the run writes no figure at all."""
    overrides = ("experiment=gan_fast", "learner.epochs=3", "learner.min_epochs=1")
    for figures in ("true", "false"):
        out = tmp_path / figures
        Pipeline.from_config(
            cfg(*overrides, "robot=kinematic", f"report.figures={figures}"), out
        ).run()
        drawn = sorted(p.name for p in (out / "figures").glob("*.png"))
        if figures == "true":
            assert {"gan_losses.png", "robot.png", "overview.png"} <= set(drawn)
        else:
            assert drawn == [] and (out / "gan_training.csv").is_file()


def test_a_far_lasa_task_is_placed_where_the_arm_reaches_it(cfg, tmp_path: Path) -> None:
    """LASA's units put a far task beyond the UR5e's reach at the default scale: by default
    (``robot.placement=auto``) the drawing is centred on ``robot.origin`` and shrunk until it
    fits, before anything trains; ``fixed`` refuses it as before."""
    far = ("dataset=lasa", "generaliser=affine", "task.start=[-200,150]", "task.goal=[100,-160]")
    result = Pipeline.from_config(cfg(*far, "robot=kinematic"), tmp_path / "auto").run()
    placement = result.metrics["robot"]["placement"]
    assert placement["moved"] and 0.0002 < placement["scale"] < 0.002
    assert result.metrics["robot"]["demo_dca"] > 0.9
    # the executed path, mapped back, is the generalised one: the placement is the robot's frame
    executed = result.trajectories["executed_in_units"]
    assert np.linalg.norm(executed[-1] - result.trajectories["generalised"][-1]) < 1.0
    fixed = Pipeline.from_config(cfg(*far, "robot=kinematic", "robot.placement=fixed"))
    with pytest.raises(DataError, match=r"out of reach.*or robot.placement=auto"):
        fixed.validate()
    near = Pipeline.from_config(cfg("dataset=lasa", "generaliser=affine", "robot=kinematic"))
    assert near.validate().placement == {}  # a drawing that fits is left as configured


def test_every_score_names_its_unit(cfg) -> None:
    """``metric_units`` beside the scores: jerk's 1e8 is a mean squared third derivative."""
    metrics = Pipeline.from_config(cfg()).run().metrics
    units = metrics["metric_units"]
    assert set(units) == set(metrics["reproduction"])
    assert units["mse"] == "mm^2" and units["dtw"] == "mm" and units["dca"] == ""
    assert units["jerk"].startswith("mm^2 per normalised time^6")
