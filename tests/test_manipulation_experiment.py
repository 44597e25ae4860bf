"""Task frames, gripper segments, the skill's plan at a moved placement, the manipulation
experiment's settings and summary, and one short Lift run end to end (slow)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli
from scipy.spatial.transform import Rotation

from lfdkit.errors import ConfigError, DataError
from lfdkit.experiments.manipulation import (
    Settings,
    summarise,
    table_markdown,
    wilson_interval,
)
from lfdkit.manipulation.episode import Episode
from lfdkit.manipulation.motion import top_down_quat
from lfdkit.manipulation.skill import (
    DEFAULT_FRAMES,
    Skill,
    TaskFrames,
    fit_skill,
    from_frame,
    join_fade,
    segment_bounds,
    segment_demos,
    to_frame,
)
from lfdkit.registry import LEARNERS


def test_segments_start_where_the_gripper_command_crosses_one_half() -> None:
    gripper = np.array([0, 0, 0.2, 1, 1, 0.9, 0.3, 0, 0.6])
    bounds = segment_bounds(gripper)
    assert [(b.start, b.stop) for b in bounds] == [(0, 3), (3, 6), (6, 8), (8, 9)]
    assert [(b.start, b.stop) for b in segment_bounds(np.zeros(5))] == [(0, 5)]


def test_frame_mapping_round_trip_is_exact() -> None:
    rng = np.random.default_rng(0)
    positions = rng.normal(size=(20, 3))
    rotations = Rotation.random(20, random_state=1)
    origin, yaw, orient_yaw = np.array([0.3, -0.2, 0.9]), 0.7, -2.1
    local, local_rot = to_frame(positions, rotations, origin, yaw, orient_yaw)
    # a point 1 m along the frame's x axis lies at the origin plus 1 m at heading `yaw`
    ahead, _ = from_frame(np.array([[1.0, 0.0, 0.0]]), rotations[:1], origin, yaw, orient_yaw)
    np.testing.assert_allclose(ahead[0], origin + [np.cos(yaw), np.sin(yaw), 0.0], atol=1e-12)
    back, back_rot = from_frame(local, local_rot, origin, yaw, orient_yaw)
    np.testing.assert_allclose(back, positions, atol=1e-12)
    np.testing.assert_allclose((back_rot * rotations.inv()).magnitude(), 0.0, atol=1e-9)


#: A synthetic Lift skill, all in the cube's frame: 4 gripper segments of these lengths.
LENGTHS = (5, 6, 12, 8)


def _motion_in_cube_frame() -> tuple[np.ndarray, Rotation, np.ndarray]:
    """Positions m, rotations and the gripper of a motion expressed in the cube's frame."""
    n_steps = sum(LENGTHS)
    phase = np.linspace(0.0, 1.0, n_steps)
    positions = np.column_stack(
        [0.2 * (1 - phase), 0.05 * np.sin(3 * phase), 0.3 * (1 - phase) + 0.1 * phase**2]
    )
    yaws = np.pi / 4 + 0.3 * phase  # the gripper turning across the cube's diagonal
    rotations = Rotation.from_quat([top_down_quat(yaw) for yaw in yaws])
    gripper = np.concatenate([np.full(n, k % 2, dtype=float) for k, n in enumerate(LENGTHS)])
    return positions, rotations, gripper


def _episode(seed: int, origin: np.ndarray, yaw: float, cube_yaw: float) -> Episode:
    """A Lift episode of :func:`_motion_in_cube_frame` with the cube at ``origin``, its motion
    laid out at heading ``yaw``, the cube's own quaternion at ``cube_yaw`` (a 90-deg multiple
    off ``yaw``, which the cube's symmetry makes the same placement)."""
    local, local_rot, gripper = _motion_in_cube_frame()
    positions, rotations = from_frame(local, local_rot, origin, yaw, yaw)
    n_steps = len(positions)
    cube = np.concatenate([origin, Rotation.from_rotvec([0, 0, cube_yaw]).as_quat()])
    return Episode(
        task="Lift",
        seed=seed,
        times=np.arange(n_steps) / 20.0,
        eef_pos=positions,
        eef_quat=rotations.as_quat(),
        gripper=gripper,
        gripper_qpos=np.zeros((n_steps, 6)),
        joint_pos=np.zeros((n_steps, 6)),
        actions=np.zeros((n_steps, 7)),
        object_poses={"cube": np.tile(cube, (n_steps, 1))},
        success=True,
        rewards=np.zeros(n_steps),
    )


def test_plan_maps_the_learnt_motion_exactly_to_a_moved_and_turned_placement() -> None:
    frames = TaskFrames.from_config(
        {"segments": ["cube"] * len(LENGTHS), "symmetry_deg": {"cube": 90}}, "Lift"
    )
    episodes = [
        _episode(0, np.array([0.0, 0.0, 0.82]), 0.2, 0.2),
        _episode(1, np.array([0.05, -0.04, 0.82]), -0.5, -0.5 + np.pi / 2),  # symmetric yaw
        _episode(2, np.array([-0.03, 0.06, 0.82]), 1.1, 1.1 - np.pi),
    ]
    skill = fit_skill("Lift", episodes, LEARNERS.build("mean", {"progress": False}), frames)
    assert skill.info["used"] == [0, 1, 2]
    origin, yaw = np.array([0.12, 0.08, 0.85]), 2.4
    expected = _episode(9, origin, yaw, yaw + np.pi / 2)
    cube = expected.object_poses["cube"][0]
    times, positions, quats, gripper = skill.plan(
        {"cube": cube}, expected.eef_pos[0], expected.eef_quat[0]
    )
    np.testing.assert_allclose(positions, expected.eef_pos, atol=1e-9)
    angles = (Rotation.from_quat(quats) * Rotation.from_quat(expected.eef_quat).inv()).magnitude()
    np.testing.assert_allclose(angles, 0.0, atol=1e-7)
    np.testing.assert_array_equal(gripper, expected.gripper)
    assert len(times) == len(expected.times) and np.all(np.diff(times) > 0)


def test_a_segment_starts_where_the_robot_is_and_ends_in_its_frame() -> None:
    frames = TaskFrames.from_config({"segments": ["cube"] * len(LENGTHS)}, "Lift")
    episodes = [_episode(0, np.array([0.0, 0.0, 0.82]), 0.2, 0.2)]
    skill = fit_skill("Lift", episodes, LEARNERS.build("mean", {"progress": False}), frames)
    expected = _episode(9, np.array([0.1, 0.0, 0.82]), -0.4, -0.4)
    start = expected.eef_pos[0] + [0.03, -0.02, 0.01]
    _, positions, _, _ = skill.plan(
        {"cube": expected.object_poses["cube"][0]}, start, expected.eef_quat[0]
    )
    np.testing.assert_allclose(positions[0], start, atol=1e-12)
    end = sum(LENGTHS[:1]) - 1  # the end of the first segment: the difference faded out
    np.testing.assert_allclose(positions[end], expected.eef_pos[end], atol=1e-12)
    np.testing.assert_allclose(positions[-1], expected.eef_pos[-1], atol=1e-12)


@pytest.mark.parametrize("join", ["path", "time"])
def test_a_join_fades_from_all_at_the_start_to_none_at_the_end(join: str) -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        path = np.cumsum(rng.normal(scale=0.02, size=(rng.integers(2, 60), 3)), axis=0)
        fade = join_fade(path, join)
        assert fade[0] == 1.0 and fade[-1] == pytest.approx(0.0, abs=1e-12)
        assert np.all(np.diff(fade) <= 1e-12)


def test_a_path_join_is_done_before_the_descent_and_holds_while_the_path_rises() -> None:
    # over 20 cm in 40 steps, then slowly down 5 cm onto a grasp in 40 more: the difference
    # is nearly gone as the descent starts and gone during most of it; a fade in time is at
    # half way there
    over = np.column_stack([np.linspace(-0.2, 0.0, 40), np.zeros(40), np.full(40, 0.05)])
    down = np.column_stack([np.zeros(40), np.zeros(40), np.linspace(0.05, 0.0, 41)[1:]])
    fade, timed = (
        join_fade(np.concatenate([over, down]), "path"),
        join_fade(np.concatenate([over, down]), "time"),
    )
    assert fade[40] < 0.1 < 0.4 < timed[40] and fade[50] < 0.05 < 0.2 < timed[50]
    # straight up 5 cm over the end, then over to it: the rise keeps all of the difference
    rise = np.column_stack([np.zeros(20), np.zeros(20), np.linspace(0.0, 0.05, 20)])
    carry = np.concatenate([rise, over[::-1] * [-1, 1, 1]])
    carry[:, 0] += 0.2
    assert np.all(join_fade(carry, "path")[:20] > 0.99) and join_fade(carry, "time")[19] < 0.99
    # a segment that hardly moves (the arm waiting) fades in time
    still = np.zeros((30, 3)) + np.linspace(0, 0.004, 30)[:, None]
    np.testing.assert_array_equal(join_fade(still, "path"), join_fade(still, "time"))


def test_a_segment_ends_at_the_demonstrations_mean_end_whatever_the_learner_made() -> None:
    frames = TaskFrames.from_config({"segments": ["cube"] * len(LENGTHS)}, "Lift")
    learnt = TaskFrames.from_config({"segments": ["cube"] * len(LENGTHS), "goal": "learnt"}, "Lift")
    episodes = [_episode(0, np.array([0.0, 0.0, 0.82]), 0.2, 0.2)]
    skill = fit_skill("Lift", episodes, LEARNERS.build("mean", {"progress": False}), frames)
    expected = _episode(9, np.array([0.1, 0.0, 0.82]), -0.4, -0.4)
    start = expected.eef_pos[0]
    cube = {"cube": expected.object_poses["cube"][0]}
    skill.goals = skill.goals.copy()
    skill.goals[2, :3] += [0.01, -0.02, 0.005]  # the third segment's goal, 2 cm off the learnt end
    skill.goals[2, 5] += 0.1  # and turned 0.1 rad about the vertical
    _, positions, quats, _ = skill.plan(cube, start, expected.eef_quat[0])
    skill.frames = learnt
    _, as_learnt, as_learnt_quats, _ = skill.plan(cube, start, expected.eef_quat[0])
    end = sum(LENGTHS[:3]) - 1  # the third segment's last step
    np.testing.assert_allclose(as_learnt[end], expected.eef_pos[end], atol=1e-9)
    # in the world the offset is turned by the cube's yaw (-0.4 rad)
    turned = Rotation.from_rotvec([0, 0, -0.4]).apply([0.01, -0.02, 0.005])
    np.testing.assert_allclose(positions[end] - as_learnt[end], turned, atol=1e-9)
    np.testing.assert_allclose(positions[:6], as_learnt[:6], atol=1e-12)  # earlier: unchanged
    angle = Rotation.from_quat(quats[end]) * Rotation.from_quat(as_learnt_quats[end]).inv()
    assert angle.magnitude() == pytest.approx(0.1, abs=1e-6)


def test_a_cubes_symmetric_yaw_keeps_the_open_fingers_off_the_other_cube() -> None:
    frames = TaskFrames.from_config(
        {"segments": ["cubeA"], "symmetry_deg": {"cubeA": 90, "cubeB": 90}}, "Stack"
    )
    skill = Skill("Stack", frames, np.zeros((1, 4)), None, np.zeros((1, 7)), np.ones((1, 7)))
    grasp = Rotation.from_quat([top_down_quat(np.pi / 4)])  # across the diagonal, in the frame
    current = Rotation.from_quat(top_down_quat(np.pi / 4))
    cube_a = (np.zeros(3), 0.0)

    def chosen(others: dict) -> float:
        found = {"world": (np.zeros(3), 0.0), "cubeA": cube_a, **others}
        yaw = skill._choose_yaw(frames.segments[0], found, {}, np.zeros((1, 3)), grasp, current)
        return float(np.mod(yaw, np.pi))

    assert chosen({}) == pytest.approx(0.0)  # alone: no turn
    # cubeB 7 cm along the diagonal the fingers would close across: the other diagonal
    beside = 0.07 * np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0])
    assert chosen({"cubeB": (beside, 0.0)}) == pytest.approx(np.pi / 2)
    # cubeB 20 cm away: no turn
    assert chosen({"cubeB": (3 * beside, 0.0)}) == pytest.approx(0.0)


def test_episodes_with_other_segment_counts_are_left_out_and_none_usable_is_one_error() -> None:
    frames = TaskFrames.from_config({"segments": ["cube"] * len(LENGTHS)}, "Lift")
    good = _episode(0, np.array([0.0, 0.0, 0.82]), 0.0, 0.0)
    retried = _episode(1, np.array([0.0, 0.0, 0.82]), 0.0, 0.0)
    retried.gripper[2] = 1.0  # a flicker: two more segments
    _, _, info = segment_demos([good, retried], frames)
    assert info["used"] == [0] and "6 gripper segments" in info["left_out"][1]
    with pytest.raises(DataError, match="none of the 1 episodes"):
        segment_demos([retried], frames)


def test_frames_config_names_the_bad_entry() -> None:
    with pytest.raises(ConfigError, match="unknown frame 'cubeC'"):
        TaskFrames.from_config({"segments": ["world", "cubeC"]}, "Stack")
    with pytest.raises(ConfigError, match="segments"):
        TaskFrames.from_config({"segment": []}, "Lift")
    with pytest.raises(ConfigError, match=r"join = 'straight' should be one of \['path', 'time'\]"):
        TaskFrames.from_config({"segments": ["cube"], "join": "straight"}, "Lift")
    with pytest.raises(ConfigError, match="goal = 'mean' should be one of"):
        TaskFrames.from_config({"segments": ["cube"], "goal": "mean"}, "Lift")
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['jion'\]"):
        TaskFrames.from_config({"segments": ["cube"], "jion": "time"}, "Lift")


def test_wilson_interval_on_hand_made_counts() -> None:
    # Wilson's 95 % interval: 5 of 10 is 0.2366-0.7634, 0 of 10 is 0-0.2775, 10 of 10 the mirror
    np.testing.assert_allclose(wilson_interval(5, 10), (0.2366, 0.7634), atol=1e-4)
    np.testing.assert_allclose(wilson_interval(0, 10), (0.0, 0.2775), atol=1e-4)
    np.testing.assert_allclose(wilson_interval(10, 10), (0.7225, 1.0), atol=1e-4)
    np.testing.assert_allclose(wilson_interval(48, 50), (0.8654, 0.9890), atol=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_summary_counts_each_task_and_learner() -> None:
    rows = [
        {"task": "Lift", "learner": "mean", "seed": s, "success": s != 3, "error": ""}
        for s in range(10)
    ] + [
        {"task": "Lift", "learner": "dmp", "seed": 0, "success": False, "error": "pose 4 ..."},
        {"task": "Lift", "learner": "dmp", "seed": 1, "success": True, "error": ""},
    ]
    fit = {"fit_s": 0.5, "generation_ms": 12.0, "n_demos": 10}
    table = summarise(rows, {("Lift", "mean"): fit, ("Lift", "dmp"): fit})
    mean, dmp = table
    assert (mean["successes"], mean["n"], mean["rate"]) == (9, 10, 0.9)
    assert (dmp["successes"], dmp["n"], dmp["unreachable"]) == (1, 2, 1)
    np.testing.assert_allclose((mean["ci_low"], mean["ci_high"]), wilson_interval(9, 10))
    markdown = table_markdown(table)
    assert "| Lift | mean | 9/10 | 90 % | 60-98 % | 0 | 0.50 | 12.0 | 10 |" in markdown


def test_settings_refuse_seen_placements_and_unknown_keys() -> None:
    with pytest.raises(ConfigError, match="share 5"):
        Settings.from_config({"demo_seed": 0, "n_demos": 10, "placement_seed": 5})
    with pytest.raises(ConfigError, match="no key 'placement'"):
        Settings.from_config({"placement": 3})
    with pytest.raises(ConfigError, match="unknown 'lfit'"):
        Settings.from_config({"tasks": ["lfit"]})
    assert Settings.from_config({"tasks": "door"}).tasks == ("door",)


def test_experiment_config_composes_with_its_options() -> None:
    from lfdkit.config import compose, to_plain

    node = to_plain(
        compose(
            ["experiment=manipulation", "manipulation.tasks=[lift]", "manipulation.placements=3"]
        )
    )
    settings = Settings.from_config(node["manipulation"])
    assert settings.tasks == ("lift",) and settings.placements == 3
    assert settings.learners == ("gan", "mean", "dmp", "promp")
    for task in ("lift", "stack", "door"):  # the preset shows the defaults of the Python API
        frames = TaskFrames.from_config(node["manipulation"]["frames"][task], task.capitalize())
        assert frames == DEFAULT_FRAMES[task.capitalize()]


def test_a_bad_frames_option_is_one_line_before_anything_is_recorded(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["experiment=manipulation", "manipulation.frames.stack.join=straight"]
    done = run_cli([*args, f"hydra.run.dir={out}"], tmp_path, base=())
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1] == (
        "lfdkit: error: manipulation.frames.stack.join = 'straight' should be one of "
        "['path', 'time']"
    )
    assert not (out / "demos").exists()


@pytest.mark.slow
def test_lift_recorded_learnt_and_run_end_to_end(tmp_path: Path) -> None:
    pytest.importorskip("robosuite")
    demos = tmp_path / "lift.hdf5"
    recorded = run_cli(["record", "task=lift", "n_demos=2", f"out={demos}"], tmp_path, base=())
    assert recorded.returncode == 0, recorded.stderr[-2000:]
    out = tmp_path / "run"
    args = [
        "experiment=manipulation",
        f"manipulation.demos={demos}",
        "manipulation.learners=[mean]",
        "manipulation.placements=2",
        f"hydra.run.dir={out}",
    ]
    done = run_cli(args, tmp_path, base=())
    assert done.returncode == 0, done.stderr[-3000:]
    metrics = json.loads((out / "metrics.json").read_text())["manipulation"]
    (row,) = metrics["table"]
    assert (row["task"], row["learner"], row["n"], row["n_demos"]) == ("Lift", "mean", 2, 2)
    assert row["successes"] >= 1, (out / "episodes.csv").read_text()
    assert "| Lift | mean |" in (out / "summary.md").read_text()
    with np.load(out / "trajectories.npz") as arrays:
        joints = arrays["Lift/mean/1000/joint_pos"]
        assert joints.shape[1] == 6 and len(joints) == len(arrays["Lift/mean/1000/times"])
    assert (out / "videos" / "lift.gif").stat().st_size > 0
    from lfdkit.run_commands import describe

    shown = describe(out)
    assert f"success   Lift: mean {row['successes']}/2 (" in "\n".join(shown), shown
    assert any(line.startswith("time      ") for line in shown)


#: Lift placements (env seeds) whose cube faces lie within 5 deg of the world's axes, so that
#: the grasp needs the gripper turned about 45 deg from its start: with the start difference
#: faded out over the approach's duration (``join: time``), the mean learner's fingers swept
#: into the cube on the descent and pushed it away at 6-7 of these 7 (2026-12-25).
TURNED_LIFT_PLACEMENTS = (1012, 1013, 1032, 1039, 1040, 1042, 1049)


@pytest.mark.slow
def test_lift_skill_grasps_the_cubes_that_need_the_gripper_turned_45_deg(tmp_path: Path) -> None:
    pytest.importorskip("robosuite")
    from lfdkit.experiments.manipulation import placements, run_episodes
    from lfdkit.manipulation.record import main as record
    from lfdkit.manipulation.robomimic_io import read_hdf5

    path = tmp_path / "lift.hdf5"
    assert record(["--task", "lift", "--n-demos", "10", "--seed", "0", "--out", str(path)]) == 0
    episodes = [e for e in read_hdf5(path) if e.success]
    skill = fit_skill("Lift", episodes, LEARNERS.build("mean", {"progress": False}))
    found = placements("Lift", list(TURNED_LIFT_PLACEMENTS))
    jobs = [
        ("mean", seed, skill.plan(p["objects"], p["eef_pos"], p["eef_quat"]))
        for seed, p in found.items()
    ]
    rows = run_episodes("Lift", jobs)
    assert [row["seed"] for row in rows if not row["success"]] == []
