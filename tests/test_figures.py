"""The figures show what their study measures: checked on the artists they draw."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import run_cli

from lfdkit import plotting
from lfdkit.pipeline import Pipeline


@pytest.fixture
def kept(monkeypatch) -> list[Any]:
    """Every figure lfdkit closes, kept for the test to read."""
    figures: list[Any] = []
    monkeypatch.setattr(plotting.pyplot(), "close", figures.append)
    return figures


def _labels(ax) -> list[str]:
    return ax.get_legend_handles_labels()[1]


def test_overview_shows_skipped_stages_as_text_and_labels_the_3d_panel(
    cfg, tmp_path: Path, kept
) -> None:
    """A run without generaliser and robot gets two text panels (no axes, no fake mm scale);
    the 3D panel names its axes and draws only the clips that moved a point visibly (the
    default data's injected spikes), counting the rest."""
    result = Pipeline.from_config(
        cfg("dataset=handwriting_3d", "preprocess=robot3d"), tmp_path / "run"
    ).run()
    plotting.plot_overview(result, tmp_path / "overview.png")
    raw_ax, _, general_ax, robot_ax = kept[-1].axes
    assert not general_ax.axison and not robot_ax.axison
    assert "no generaliser" in general_ax.texts[0].get_text()
    assert "no robot" in robot_ax.texts[0].get_text()
    assert raw_ax.get_xlabel() == "x [mm]" and raw_ax.get_zlabel() == "z [mm]"
    moved = np.concatenate(result.preprocessing["clipped"])
    clipped = next(label for label in _labels(raw_ax) if label.startswith("clipped"))
    drawn = next(c for c in raw_ax.collections if c.get_label() == clipped)
    n_drawn = len(drawn.get_offsets())
    assert 0 < n_drawn < np.count_nonzero(moved)  # the spikes, not every nudged point
    assert f"clipped: {n_drawn} moved >" in clipped and "smaller clips not drawn" in clipped


def test_overview_of_an_online_run_draws_the_moving_goal(cfg, tmp_path: Path, kept) -> None:
    result = Pipeline.from_config(
        cfg(
            "robot=kinematic",
            "robot.replan=affine",
            "robot.goal_motion=drift",
            "robot.goal_velocity=[4.0,-2.0]",
        ),
        tmp_path / "run",
    ).run()
    goals = result.trajectories["goals_in_units"]
    assert np.linalg.norm(goals[-1] - goals[0]) > 1.0  # the goal moved, in mm
    plotting.plot_overview(result, tmp_path / "overview.png")
    robot_ax = kept[-1].axes[3]
    assert {"commanded", "executed", "moving goal", "final goal"} <= set(_labels(robot_ax))


def test_summary_grid_draws_each_task_in_its_own_colour(tmp_path: Path, kept) -> None:
    """Two tasks of one panel: two generalised paths in two colours, each task's start and
    goal marked (the grid once drew every task as one blue line); with ``report.figures=auto``
    each job of the multirun draws only its overview."""
    from lfdkit.experiments.summary import load_jobs, plot_grid, summary_spec

    done = run_cli(
        [
            "-m",
            "generaliser=affine",
            "task.start=[-20,10],[10,-25]",
            "task.goal=[30,30]",
            "+summary={title: tasks, rows: [generaliser.name], metrics: {DCA: generalisation.dca}}",
            "hydra.sweep.dir=sweep",
            "report.figures=auto",
        ],
        tmp_path,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    jobs = load_jobs(tmp_path / "sweep")
    for job in jobs:  # auto: a multirun's jobs draw the overview only, the summary the study
        assert sorted(p.name for p in (job.folder / "figures").iterdir()) == ["overview.png"]
    assert (tmp_path / "sweep" / "summary_grid.png").is_file()
    assert plot_grid(jobs, summary_spec(jobs), tmp_path / "grid.png")
    ax = kept[-1].axes[0]
    dashed = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert len({line.get_color() for line in dashed}) == 2
    starts = [line for line in ax.get_lines() if line.get_marker() == "o"]
    assert sorted(tuple(np.round(line.get_xydata()[0])) for line in starts) == [
        (-20.0, 10.0),
        (10.0, -25.0),
    ]


def test_report_figures_takes_four_values(cfg) -> None:
    from lfdkit.errors import ConfigError
    from lfdkit.report import figure_mode

    assert figure_mode({"report": {"figures": "auto"}}) == "all"
    assert figure_mode({"report": {"figures": "auto"}}, multirun=True) == "overview"
    assert figure_mode({"report": {"figures": True}}, multirun=True) == "all"
    assert figure_mode({"report": {"figures": False}}) == "none"
    assert figure_mode({}) == "all"
    with pytest.raises(ConfigError, match="report.figures = 'some' should be one of auto"):
        Pipeline.from_config(cfg("report.figures=some"))


def test_robot_png_draws_the_path_in_the_overviews_frame(cfg, tmp_path: Path, kept) -> None:
    """The same executed path, the same frame and units in robot.png and overview.png (3-D
    data: the demonstrations' plane, in mm)."""
    result = Pipeline.from_config(
        cfg("dataset=handwriting_3d", "preprocess=robot3d", "robot=kinematic"), tmp_path / "run"
    ).run()
    plotting.draw_all(result, tmp_path / "figures")
    by_name = {fig.axes[0].get_title(): fig for fig in kept}
    robot_fig = next(f for title, f in by_name.items() if title.startswith("robot 'kinematic'"))
    overview = next(f for f in kept if f.texts and "lfdkit run" in f.texts[0].get_text())
    robot_ax, overview_ax = robot_fig.axes[0], overview.axes[3]
    assert robot_ax.get_xlabel() == overview_ax.get_xlabel() == "plane u [mm]"

    def executed(ax) -> np.ndarray:
        return next(line for line in ax.get_lines() if line.get_label() == "executed").get_xydata()

    np.testing.assert_allclose(executed(robot_ax), executed(overview_ax), atol=1e-9)


def test_summary_grid_draws_a_robot_runs_executed_path_and_moving_goal(tmp_path: Path) -> None:
    """moving_goal's grid once showed the same learned '7' in every panel: a job of a robot
    run adds its executed path and the goal it followed, ending at the final goal."""
    from lfdkit.experiments.summary import Job, _draw_job

    plt = plotting.pyplot()
    fig, ax = plt.subplots()
    goals = np.column_stack([np.linspace(0.0, 4.0, 20), np.linspace(0.0, -2.0, 20)])
    saved = {"executed_in_units": np.ones((30, 2)), "goals_in_units": goals}
    job = Job(tmp_path, {}, {"robot": {"name": "kinematic"}}, None)
    _draw_job(ax, saved, job, 0, several=False)
    labels = _labels(ax)
    assert "executed" in labels and "moving goal" in labels
    final = [line for line in ax.get_lines() if line.get_marker() == "X"]
    np.testing.assert_allclose(final[0].get_xydata()[0], [4.0, -2.0])
    plt.close(fig)
