"""Online re-planning: a goal that moves while the robot draws (lfdkit/generalisers/replan.py)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from lfdkit.datasets.handwriting import template
from lfdkit.errors import ConfigError, DataError
from lfdkit.generalisers.affine import fit_affine, similarity_about
from lfdkit.generalisers.replan import GoalMotion, SimilarityReplanner
from lfdkit.metrics.trajectory import procrustes
from lfdkit.pipeline import Pipeline
from lfdkit.registry import ROBOTS
from lfdkit.robots._drawing import distance_to_polyline
from lfdkit.types import Demonstration

JUMP = {"goal_motion": "jump", "goal_jump_s": 1.0, "goal_offset": [6.0, 4.0]}
DRIFT = {"goal_motion": "drift", "goal_velocity": [4.0, -2.0]}


def letter(label: str = "7", size_mm: float = 40.0) -> Demonstration:
    return Demonstration.from_positions(template(label, 1000, size_mm), units="mm")


def online(params: dict, demo: Demonstration | None = None):
    robot = ROBOTS.build("kinematic", {"replan": "affine", **params})
    return robot, robot.execute(demo if demo is not None else letter())


def test_similarity_is_the_affine_generalisers_scaled_map(rng: np.random.Generator) -> None:
    points = np.column_stack([rng.normal(size=(50, 2)).cumsum(axis=0), np.full(50, 0.9)])
    goal = points[-1] + [3.0, -2.0, 0.0]
    linear = similarity_about(points[0], points[-1], goal)
    mapped = points[0] + (points - points[0]) @ linear.T
    expected = fit_affine(points, points[0], goal, "scaled", np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(mapped, expected.apply(points), atol=1e-9)
    np.testing.assert_allclose(mapped[-1], goal, atol=1e-12)
    # out of the plane too: still a similarity (angles kept), the end on the goal
    lifted = points[-1] + [1.0, 2.0, 4.0]
    linear = similarity_about(points[0], points[-1], lifted)
    assert np.allclose(linear.T @ linear, np.eye(3) * (linear[:, 0] @ linear[:, 0]))
    np.testing.assert_allclose(points[0] + linear @ (points[-1] - points[0]), lifted)


def test_the_affine_replanner_remaps_the_rest_by_fit_affines_scaled_map() -> None:
    world = ROBOTS.build("kinematic", {}).plane.to_world(letter().positions)
    for moved in ([0.004, -0.003, 0.0], [0.004, -0.003, 0.01]):  # in the plane, then out of it
        goal = world[-1] + moved
        replanner = SimilarityReplanner(world, 50, 0.08, 0.5)
        replanner.remap(goal[None])  # the first tick's re-map, about the start
        normal = np.cross(world[-1] - world[0], goal - world[0])
        expected = fit_affine(world, world[0], goal, "scaled", normal).apply(world)
        np.testing.assert_allclose(replanner.points, expected, rtol=0, atol=1e-12)
        assert np.array_equal(replanner.points[-1], goal)


def test_goal_motions_start_on_the_trajectorys_end() -> None:
    circle = GoalMotion("circle", radius=5.0, period_s=2.0)
    np.testing.assert_allclose(circle.displacement(0.0), 0.0, atol=1e-12)
    np.testing.assert_allclose(circle.displacement(1.0), [0.0, 10.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(circle.displacement(2.0), 0.0, atol=1e-12)
    jump = GoalMotion("jump", jump_s=1.0, offset=(6.0, 4.0))
    assert not jump.displacement(0.99).any() and jump.displacement(1.0).tolist() == [6, 4, 0]
    drift = GoalMotion("drift", velocity=(1.0, 2.0, 3.0))
    np.testing.assert_allclose(drift.displacement(2.0), [2.0, 4.0, 6.0])


def test_a_static_goal_draws_the_static_plan() -> None:
    robot, execution = online({})
    times, _ = robot.plan(letter())
    info = execution.info["online"]
    world = robot.plane.to_world(letter().positions)
    assert distance_to_polyline(execution.commanded, world).max() < 1e-9
    assert abs(execution.times[-1] - times[-1]) <= 2.0 / robot.control_freq
    assert info["final_goal_error_mm"] == 0.0 and info["goal_moved_mm"] == 0.0
    assert info["max_step_mm"] <= info["step_limit_mm"] * (1 + 1e-9)
    assert info["shape_procrustes"] < 1e-3


def test_a_jumping_goal_is_reached_without_a_jump_in_the_command() -> None:
    robot, execution = online(JUMP)
    _, static = online({})
    info = execution.info["online"]
    before = int(robot.control_freq * 1.0)  # ticks before the jump
    np.testing.assert_allclose(execution.commanded[:before], static.commanded[:before])
    goal = robot.plane.to_world(letter().positions[-1:] + [6.0, 4.0])[0]
    assert np.linalg.norm(execution.commanded[-1] - goal) < 1e-9
    assert info["final_goal_error_mm"] < 1e-6 and info["goal_moved_mm"] == pytest.approx(
        2.0 * np.hypot(6.0, 4.0)
    )
    steps = np.linalg.norm(np.diff(execution.commanded, axis=0), axis=1)
    assert steps.max() <= robot.max_speed / robot.control_freq * (1 + 1e-9)
    static_steps = np.linalg.norm(np.diff(static.commanded, axis=0), axis=1)
    ratio = steps[before - 1 : before + 2] / static_steps[before - 1 : before + 2]
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio  # the pen neither stops nor leaps
    assert 0.0 < info["shape_procrustes"] < 0.15


def test_a_drifting_goal_keeps_the_shape_of_every_plan() -> None:
    robot, execution = online(DRIFT)
    info = execution.info["online"]
    world = robot.plane.to_world(letter().positions)
    assert info["final_goal_error_mm"] < 1e-6 and info["goal_moved_mm"] > 15.0
    assert info["max_step_mm"] <= info["step_limit_mm"] * (1 + 1e-9)
    plans = execution.online.plans
    assert len(plans) == 6
    for tick, plan in plans:
        rest = world[len(world) - len(plan) + 1 :]
        # the planned rest of the path is a similarity image of the path's own rest
        assert procrustes(plan[1:], rest) < 1e-6, tick
        np.testing.assert_allclose(plan[0], execution.commanded[tick], atol=1e-12)
        np.testing.assert_allclose(plan[-1], execution.online.goals[tick], atol=1e-12)
    assert info["shape_procrustes"] < 0.1


def test_a_predicted_drift_is_met_with_the_shape_kept() -> None:
    _, plain = online(DRIFT)
    robot, predicted = online({**DRIFT, "predict_goal": True})
    info = predicted.info["online"]
    assert info["predict_goal"] and info["max_step_mm"] <= info["step_limit_mm"] * (1 + 1e-9)
    assert info["final_goal_error_mm"] < 0.3  # the goal moves 0.18 mm per tick
    assert info["shape_procrustes"] < 0.003  # the static run's is 1e-4
    assert info["shape_procrustes"] < 0.05 * plain.info["online"]["shape_procrustes"]
    # a jump is not extrapolated: the median velocity ignores it
    _, jump = online(JUMP)
    _, jump_predicted = online({**JUMP, "predict_goal": True})
    np.testing.assert_allclose(jump_predicted.commanded, jump.commanded, atol=1e-12)


def test_moving_via_points_are_passed_on_the_way_to_the_goal() -> None:
    robot = ROBOTS.build("kinematic", {"replan": "affine"})
    world = robot.plane.to_world(letter().positions)
    via, end = world[500], world[-1]
    moved_via, moved_end = via + [0.0, 0.005, 0.0], end + [0.003, 0.0, 0.0]

    def anchors(time_s: float) -> np.ndarray:  # the via-point moves before the pen gets there
        return np.stack([via, end]) if time_s < 0.5 else np.stack([moved_via, moved_end])

    robot.set_goal_source(anchors)
    execution = robot.execute(letter())
    assert distance_to_polyline(moved_via[None], execution.commanded)[0] < 5e-5
    np.testing.assert_allclose(execution.commanded[-1], moved_end, atol=1e-12)
    np.testing.assert_allclose(execution.online.goals[-1], moved_end)
    info = execution.info["online"]
    assert info["max_step_mm"] <= info["step_limit_mm"] * (1 + 1e-9)
    robot.set_goal_source(lambda time_s: np.stack([via, end]) if time_s < 0.5 else end)
    with pytest.raises(DataError, match="keep their number"):
        robot.execute(letter())
    peer = ROBOTS.build("kinematic", {"replan": "dmp"})
    peer.set_goal_source(anchors)
    with pytest.raises(ConfigError, match="cannot pass through via-points"):
        peer.execute(letter())


def test_the_dmp_peer_follows_the_goal_tick_by_tick() -> None:
    _, static = online({"replan": "dmp"})
    assert static.info["online"]["final_goal_error_mm"] < 1.0
    robot, jumped = online({"replan": "dmp", **JUMP})
    goal = robot.plane.to_world(letter().positions[-1:] + [6.0, 4.0])[0]
    assert np.linalg.norm(jumped.commanded[-1] - goal) < 2e-3
    assert np.linalg.norm(jumped.commanded[-1] - static.commanded[-1]) > 0.01


def test_a_python_goal_source_is_followed() -> None:
    robot = ROBOTS.build("kinematic", {"replan": "affine"})
    end = robot.plane.to_world(letter().positions[-1:])[0]
    robot.set_goal_source(lambda time_s: end + [0.0, 0.01 * min(time_s, 1.0), 0.0])
    execution = robot.execute(letter())
    np.testing.assert_allclose(execution.commanded[-1], end + [0.0, 0.01, 0.0], atol=1e-12)
    robot.set_goal_source(lambda time_s: [0.0, 1.0])
    with pytest.raises(DataError, match="3 finite world coordinates"):
        robot.execute(letter())
    with pytest.raises(ConfigError, match="must be callable"):
        robot.set_goal_source([0.0, 0.0, 1.0])  # type: ignore[arg-type]
    plain = ROBOTS.build("kinematic")
    plain.set_goal_source(lambda time_s: end)
    with pytest.raises(ConfigError, match="robot.replan=affine"):
        plain.execute(letter())
    with pytest.raises(ConfigError, match="cannot follow a moving goal"):
        ROBOTS.build("none").set_goal_source(lambda time_s: end)
    auto = ROBOTS.build("auto", {"replan": "affine", "camera_frames": 0})  # ur5e or kinematic
    auto.set_goal_source(lambda time_s: end)
    assert auto.robot._goal_source is not None


def test_a_goal_out_of_reach_stops_before_the_command_is_sent() -> None:
    with pytest.raises(DataError, match="left the arm's reach"):
        online({"goal_motion": "jump", "goal_jump_s": 0.5, "goal_offset": [0.0, 300.0]})


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"replan": "sometimes"}, "replan = 'sometimes' should be"),
        ({"replan": "none", **DRIFT}, "needs robot.replan=affine"),
        ({"goal_motion": "spiral"}, "goal_motion = 'spiral'"),
        ({"goal_motion": "drift", "goal_velocity": [1.0]}, "goal_velocity"),
        ({"goal_motion": "circle", "goal_period_s": 0.0}, "goal_period_s"),
        ({"timing": "demonstration"}, "set robot.timing=max_speed"),
        ({"predict_goal": "yes"}, "'predict_goal' = 'yes' should be bool"),
    ],
)
def test_online_settings_are_checked(params: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        ROBOTS.build("kinematic", {"replan": "affine", **params})


def test_pipeline_reports_the_online_run(cfg, tmp_path: Path) -> None:
    config = cfg(
        "dataset=handwriting",
        "dataset.n_demos=3",
        "preprocess=planar",
        "learner=mean",
        "generaliser=none",
        "robot=kinematic",
        "robot.replan=affine",
        "robot.goal_motion=jump",
        "robot.goal_offset=[5,5]",
        "timing_repeats=1",
        "report.figures=true",
    )
    result = Pipeline.from_config(config, tmp_path).run()
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    online_metrics = metrics["robot"]["online"]
    assert online_metrics == result.metrics["robot"]["online"]
    for key in ("replan_ms_median", "replan_ms_p99", "final_goal_error_mm", "shape_procrustes"):
        assert np.isfinite(online_metrics[key]), key
    assert online_metrics["max_step_mm"] <= online_metrics["step_limit_mm"] * (1 + 1e-9)
    assert "replan.png" in metrics["figures"] and (tmp_path / "figures" / "replan.png").is_file()


@pytest.mark.slow
def test_ur5e_follows_a_jumping_goal() -> None:
    robot = ROBOTS.build(
        "ur5e",
        {
            "replan": "affine",
            **JUMP,
            "goal_offset": [3.0, 2.0],
            "camera_frames": 3,
            "frame_size": [64, 48],
        },
    )
    execution = robot.execute(letter("L", size_mm=20.0))
    info, online_info = execution.info, execution.info["online"]
    assert online_info["final_goal_error_mm"] < 1.0
    assert online_info["max_step_mm"] <= online_info["step_limit_mm"] * (1 + 1e-9)
    assert info["tracking_rms_mm"] < 1.5 and info["pen_tilt_max_deg"] < 1.5
    assert execution.frames is not None and len(execution.frames) >= 3


@pytest.mark.slow
def test_moving_goal_multirun_writes_its_summary(tmp_path: Path) -> None:
    sweep_dir = tmp_path / "moving_goal"
    done = run_cli(
        ["-m", "experiment=moving_goal", "variant=jump", f"hydra.sweep.dir={sweep_dir}"], tmp_path
    )
    assert done.returncode == 0, done.stderr[-2000:]
    text = (sweep_dir / "summary.md").read_text()
    assert "| affine (current goal) | jump |" in text and "| dmp (predicted goal) | jump |" in text
    assert "4 of 4 jobs finished." in text
    with (sweep_dir / "summary.csv").open() as stream:
        rows = {row["method"]: row for row in csv.DictReader(stream)}
    assert float(rows["affine (current goal)"]["Goal error (mm) (variant=jump) mean"]) < 1e-6
    assert float(rows["dmp (current goal)"]["Goal error (mm) (variant=jump) mean"]) > 0.01
