"""Drawing robots: plane mapping, reach check, timing, scores, figures, and the simulated UR5e."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lfdkit import schema
from lfdkit.datasets.handwriting import template
from lfdkit.errors import ConfigError, DataError
from lfdkit.registry import ROBOTS
from lfdkit.robots._drawing import UR5E_CELL, DrawingPlane, compare_paths, distance_to_polyline
from lfdkit.robots.base import Execution
from lfdkit.timing import speed_profile, time_path
from lfdkit.types import Demonstration

ROOT = Path(__file__).resolve().parents[1]


def letter(label: str, n_points: int = 300, size_mm: float = 40.0) -> Demonstration:
    return Demonstration.from_positions(template(label, n_points, size_mm), label=label, units="mm")


def test_plane_maps_dataset_axes_onto_the_table() -> None:
    plane = DrawingPlane.from_config([0.0, 0.0, 0.805], [0.0, 0.0, 90.0], 0.002)
    world = plane.to_world(np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]]))
    # dataset x -> world +y, dataset y -> world -x, 2 mm per unit, origin on the plane
    np.testing.assert_allclose(
        world, [[0, 0, 0.805], [0, 0.02, 0.805], [-0.02, 0, 0.805]], atol=1e-12
    )
    lifted = plane.to_world(np.array([[0.0, 0.0, 5.0], [1.0, 2.0, 3.0]]))
    np.testing.assert_allclose(lifted[0], [0.0, 0.0, 0.815], atol=1e-12)
    np.testing.assert_allclose(plane.to_plane(lifted), [[0, 0, 5], [1, 2, 3]], atol=1e-9)
    with pytest.raises(DataError, match="2D or 3D"):
        plane.to_world(np.zeros((5, 4)))


def test_straight_line_gets_a_trapezoidal_profile() -> None:
    line = np.array([[0.0, 0.0, 0.9], [0.2, 0.0, 0.9]])
    times, waypoints = time_path(line, np.array([0.0, 1.0]), 50, 0.1, 0.5)
    # 0.2 m at 0.1 m/s plus the two 0.2 s ramps (each costs half its duration): 2.2 s
    assert times[-1] == pytest.approx(2.2, abs=0.02)
    speeds = np.linalg.norm(np.diff(waypoints, axis=0), axis=1) * 50
    assert speeds.max() == pytest.approx(0.1, rel=1e-3)
    accelerations = np.abs(np.diff(speeds)) * 50
    assert accelerations.max() < 0.5 * 1.05
    np.testing.assert_allclose(waypoints[[0, -1]], line, atol=1e-12)


def test_bends_slow_the_pen_to_the_centripetal_limit() -> None:
    angle = np.linspace(0.0, 4.0 * np.pi, 2000)
    radius = 0.005
    circle = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), np.full(2000, 0.9)])
    _, speed, _ = speed_profile(circle, 0.08, 0.5)
    # v^2 / r = a  ->  v = sqrt(0.5 * 0.005) = 0.05 m/s, below max_speed
    assert np.median(speed) == pytest.approx(np.sqrt(0.5 * radius), rel=0.02)
    assert speed.max() <= np.sqrt(0.5 * radius) * 1.02


def test_demonstration_timing_is_only_slowed_down() -> None:
    slow = letter("L")
    slow = Demonstration(slow.positions, np.linspace(0.0, 20.0, slow.n_points), units="mm")
    robot = ROBOTS.build("kinematic", {"timing": "demonstration"})
    times, _ = robot.plan(slow)
    assert times[-1] == pytest.approx(20.0, abs=0.02)
    fast = Demonstration(slow.positions, np.linspace(0.0, 0.5, slow.n_points), units="mm")
    times, waypoints = robot.plan(fast)
    speeds = np.linalg.norm(np.diff(waypoints, axis=0), axis=1) * robot.control_freq
    assert speeds.max() <= robot.max_speed * (1 + 1e-9)
    assert speeds.max() > 0.9 * robot.max_speed


def test_letter_plan_respects_speed_limit_and_ends_on_the_path() -> None:
    robot = ROBOTS.build("kinematic")
    demo = letter("G")
    times, commanded = robot.plan(demo)
    world = robot.plane.to_world(demo.positions)
    speeds = np.linalg.norm(np.diff(commanded, axis=0), axis=1) * robot.control_freq
    assert speeds.max() <= robot.max_speed * (1 + 1e-9)
    assert speeds[0] < 0.2 * robot.max_speed  # starts from rest
    np.testing.assert_allclose(commanded[[0, -1]], world[[0, -1]], atol=1e-9)
    np.testing.assert_allclose(np.diff(times), 1.0 / robot.control_freq)
    assert distance_to_polyline(commanded, world).max() < 1e-4


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"origin": [1.2, 0.0, 0.9]}, "from the shoulder"),
        ({"origin": [-0.58, 0.0, 0.9]}, "from the base axis"),
        ({"origin": [0.0, 0.0, 0.7]}, "below the lowest pen height"),
    ],
)
def test_unreachable_points_fail_before_moving(params: dict, message: str) -> None:
    robot = ROBOTS.build("kinematic", params)
    with pytest.raises(DataError, match=message) as caught:
        robot.execute(letter("L"))
    assert "robot.origin" in str(caught.value) and "robot.scale" in str(caught.value)


def test_reach_check_counts_every_bad_point() -> None:
    robot = ROBOTS.build("kinematic", {"scale": 0.02})  # an 0.8 m letter
    demo = letter("L")
    flanges = robot.plane.to_world(demo.positions) + [0.0, 0.0, UR5E_CELL.pen_length]
    shoulder = np.asarray(UR5E_CELL.shoulder)
    too_far = np.linalg.norm(flanges - shoulder, axis=1) > UR5E_CELL.max_reach
    over_base = np.linalg.norm(flanges[:, :2] - shoulder[:2], axis=1) < 0.15
    expected = int(np.sum(too_far | over_base))
    assert 0 < expected < 300
    with pytest.raises(DataError, match=f"{expected} of 300 points are out of reach"):
        robot.execute(demo)


def test_config_values_are_checked() -> None:
    with pytest.raises(ConfigError, match="control_freq must divide"):
        ROBOTS.build("kinematic", {"control_freq": 30})
    with pytest.raises(ConfigError, match="max_speed must be > 0"):
        ROBOTS.build("kinematic", {"max_speed": 0.0})
    with pytest.raises(ConfigError, match="origin needs"):
        ROBOTS.build("kinematic", {"origin": [0.0, 0.0]})
    with pytest.raises(ConfigError, match="timing"):
        ROBOTS.build("kinematic", {"timing": "fast"})
    with pytest.raises(ConfigError, match="kp must be"):
        ROBOTS.build("ur5e", {"kp": -1.0})


def test_kinematic_robot_tracks_perfectly() -> None:
    execution = ROBOTS.build("kinematic").execute(letter("A"))
    assert execution.commanded.shape == execution.executed.shape
    assert execution.commanded.shape[1] == 3 and len(execution.times) == len(execution.executed)
    assert execution.info["tracking_rms_mm"] == 0.0
    assert execution.info["path_deviation_max_mm"] == 0.0
    assert execution.info["dca"] == pytest.approx(1.0)


def test_scores_separate_lag_from_path_deviation() -> None:
    along = np.linspace(0.0, 0.1, 101)
    commanded = np.column_stack([along, np.zeros(101), np.full(101, 0.9)])
    lifted = compare_paths(commanded, commanded + [0.0, 0.0, 0.001])
    assert lifted["tracking_rms_mm"] == pytest.approx(1.0)
    assert lifted["path_deviation_mm"] == pytest.approx(1.0)
    lagging = np.vstack([commanded[:1].repeat(5, 0), commanded[:-5]])  # 5 mm behind, on the line
    lag = compare_paths(commanded, lagging)
    assert lag["tracking_rms_mm"] > 4.5
    assert lag["path_deviation_max_mm"] == pytest.approx(0.0, abs=1e-9)


def test_distance_to_polyline_matches_brute_force(rng: np.random.Generator) -> None:
    polyline = rng.normal(size=(10, 3))
    points = rng.normal(size=(100, 3))
    dense = np.concatenate(
        [
            a + np.linspace(0, 1, 2001)[:, None] * (b - a)
            for a, b in zip(polyline[:-1], polyline[1:], strict=True)
        ]
    )
    brute = np.min(np.linalg.norm(points[:, None] - dense[None], axis=2), axis=1)
    np.testing.assert_allclose(distance_to_polyline(points, polyline), brute, atol=1e-3)


def test_plot_writes_the_figure_the_frame_strip_and_a_gif(tmp_path: Path) -> None:
    robot = ROBOTS.build("kinematic")
    execution = robot.execute(letter("7"))
    frames = np.random.default_rng(0).integers(0, 255, (10, 24, 32, 3), dtype=np.uint8)
    with_frames = Execution(execution.commanded, execution.executed, execution.times, frames)
    written = robot.plot(with_frames, tmp_path / "figures" / "robot.png")
    assert [p.name for p in written] == ["robot.png", "robot_frames.png", "robot.gif"]
    assert Image.open(written[1]).size == (8 * 32, 24)
    assert Image.open(written[2]).n_frames == 10
    assert robot.plot(execution, tmp_path / "plain.png") == [tmp_path / "plain.png"]


@pytest.mark.parametrize("name", ["ur5e", "kinematic"])
def test_config_file_holds_the_defaults(name: str) -> None:
    from lfdkit.config import compose, to_plain

    node = to_plain(compose([f"robot={name}"]).robot)
    assert node.pop("name") == name
    defaults = schema.defaults(ROBOTS.get(name).Config)
    assert set(node) == set(defaults)
    for key, value in node.items():
        assert value == defaults[key], key


def test_robot_modules_do_not_import_the_simulator() -> None:
    code = (
        "import sys, lfdkit.robots.ur5e, lfdkit.robots.kinematic, lfdkit.robots.record; "
        "bad = [m for m in ('robosuite', 'mujoco', 'torch') if m in sys.modules]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


@pytest.fixture(scope="module")
def ur5e():
    """One simulated UR5e for the module (building the scene takes about a second)."""
    return ROBOTS.build("ur5e", {"camera_frames": 3, "frame_size": [64, 48]})


@pytest.mark.slow
def test_ur5e_tracks_a_short_letter(ur5e) -> None:
    demo = letter("L", size_mm=20.0)  # 40 mm tall on the table
    execution = ur5e.execute(demo)
    info = execution.info
    assert 40 <= len(execution.times) <= 100  # a few dozen waypoints
    assert info["tracking_rms_mm"] < 1.0
    assert info["path_deviation_max_mm"] < 1.5
    assert info["dca"] > 0.99
    assert info["pen_tilt_max_deg"] < 1.0
    assert np.linalg.norm(execution.executed[0] - execution.commanded[0]) < 1e-3
    assert info["sim_steps_per_s"] > 500
    assert execution.frames is not None and execution.frames.shape == (3, 48, 64, 3)
    assert execution.frames.std() > 10  # an image, not a blank buffer
    np.testing.assert_allclose(ur5e.sim.shoulder, UR5E_CELL.shoulder, atol=1e-6)


@pytest.mark.slow
def test_ur5e_feedforward_removes_the_lag(ur5e) -> None:
    demo = letter("L", size_mm=20.0)
    with_feedforward = ur5e.execute(demo).info["tracking_rms_mm"]
    without = ur5e.replace(feedforward=False).execute(demo).info
    assert without["tracking_rms_mm"] > 3.0 * with_feedforward
    assert without["path_deviation_mm"] < 1.0  # it lags along the path but stays on it


@pytest.mark.slow
def test_ur5e_draws_a_3d_path_on_a_tilted_plane() -> None:
    robot = ROBOTS.build(
        "ur5e",
        {"camera_frames": 0, "origin": [0.0, 0.0, 0.9], "orientation_deg": [20.0, -15.0, 90.0]},
    )
    flat = template("G", 300, 40.0)
    raised = np.column_stack([flat, np.linspace(0.0, 10.0, 300)])  # rises 10 mm off the plane
    execution = robot.execute(Demonstration.from_positions(raised, units="mm"))
    off_plane = (execution.executed - execution.commanded) @ robot.plane.normal  # metres
    assert np.abs(off_plane).max() < 1e-3
    lift = (execution.commanded - robot.plane.origin) @ robot.plane.normal
    assert lift[-1] == pytest.approx(0.02)  # 10 mm at 2 mm per dataset unit
    assert execution.info["tracking_rms_mm"] < 1.5
    assert execution.info["pen_tilt_max_deg"] < 1.5


def test_executed_path_is_scored_sample_by_sample_against_demonstrations() -> None:
    robot = ROBOTS.build("kinematic")
    demo = letter("G")
    execution = robot.execute(demo)
    paired = robot.on_trajectory(demo, execution)
    assert paired.shape == demo.positions.shape
    assert np.abs(paired - demo.positions).max() < 0.2  # dataset units (mm): chords of 1.6 mm
    same = robot.score_against(demo, execution, demo.positions[None])
    assert same["demo_dca"] > 0.9999 and same["demo_procrustes"] < 0.005
    different = robot.score_against(demo, execution, letter("X").positions[None])
    assert different["demo_dca"] < 0.9 and different["demo_procrustes"] > 0.2
