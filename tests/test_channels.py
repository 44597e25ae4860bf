"""Demonstrations with orientations, gripper and joints through every stage: the robomimic
reader, quaternion continuity and checks, the filters, the Bézier fit, every learner (unit
quaternions), the generaliser's orientation turn and the channel metrics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lfdkit import Pipeline
from lfdkit.discovery import load_plugins
from lfdkit.errors import ConfigError, DataError
from lfdkit.manipulation.episode import Episode
from lfdkit.manipulation.robomimic_io import read_demonstrations, write_hdf5
from lfdkit.metrics.channels import switch_times
from lfdkit.registry import FILTERS, GENERALISERS, LEARNERS, METRICS, REPRESENTATIONS
from lfdkit.task import Task, resolve_task
from lfdkit.types import Demonstration, DemoSet

load_plugins()

ENV_ARGS = {"env_name": "Lift", "type": 1, "env_version": "1.5.2", "env_kwargs": {}}
#: Small settings per learner, so that every one fits in seconds.
LEARNER_PARAMS = {
    "gan": {
        "n_points": 16,
        "width": 32,
        "epochs": 3,
        "min_epochs": 3,
        "steps_per_epoch": 2,
        "batch_size": 4,
        "progress": False,
    },
}


def _lift_episode(seed: int, n_steps: int = 60) -> Episode:
    """A Lift-like episode: down to the cube, close, lift; the gripper pointing down with a
    yaw that turns on the way (made-up numbers, no simulator)."""
    rng = np.random.default_rng(seed)
    phase = np.linspace(0.0, 1.0, n_steps)
    cube = np.array([0.02 * seed, -0.01 * seed, 0.82])
    above = cube + [0.0, 0.0, 0.15]
    down = np.clip(phase / 0.5, 0.0, 1.0)[:, None]
    lift = np.clip((phase - 0.6) / 0.4, 0.0, 1.0)[:, None]
    eef_pos = above + down * (cube - above) + lift * [0.0, 0.0, 0.2]
    eef_pos += 1e-4 * rng.normal(size=eef_pos.shape)
    yaw = 0.6 * phase + 0.05 * seed
    eef_rot = Rotation.from_euler("z", yaw[:, None]) * Rotation.from_euler("x", np.pi)
    quats = eef_rot.as_quat()
    gripper = (phase > 0.5 + 0.01 * seed).astype(float)
    actions = np.column_stack([eef_pos, eef_rot.as_rotvec(), 2 * gripper - 1])
    joints = np.column_stack([np.sin(phase + k) for k in range(6)])
    return Episode(
        task="Lift",
        seed=seed,
        times=np.arange(n_steps) / 20.0,
        eef_pos=eef_pos,
        eef_quat=quats,
        gripper=gripper,
        gripper_qpos=np.zeros((n_steps, 6)),
        joint_pos=joints,
        actions=actions,
        object_poses={"cube": np.tile(np.r_[cube, 0.0, 0.0, 0.0, 1.0], (n_steps, 1))},
        success=True,
        rewards=np.zeros(n_steps),
    )


@pytest.fixture(scope="module")
def lift_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A robomimic file of four Lift-like episodes, written by lfdkit's own writer."""
    path = tmp_path_factory.mktemp("lift") / "lift.hdf5"
    write_hdf5(path, [_lift_episode(seed) for seed in range(4)], "Lift", env_arguments=ENV_ARGS)
    return path


@pytest.fixture(scope="module")
def lift(lift_file: Path) -> DemoSet:
    return DemoSet(tuple(read_demonstrations(lift_file)), "lift")


def _unit_and_continuous(quats: np.ndarray) -> None:
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, atol=1e-12)
    assert np.all(np.einsum("ij,ij->i", quats[1:], quats[:-1]) > 0)


# -- reading and checking ------------------------------------------------------------------


def test_robomimic_file_fills_every_channel(lift_file: Path) -> None:
    demos = read_demonstrations(lift_file)
    episode = _lift_episode(1)
    demo = demos[1]
    np.testing.assert_array_equal(demo.positions, episode.eef_pos)
    np.testing.assert_allclose(demo.orientations, episode.eef_quat, atol=1e-15)
    np.testing.assert_array_equal(demo.gripper, episode.gripper)
    np.testing.assert_array_equal(demo.joints, episode.joint_pos)
    assert DemoSet(tuple(demos)).channels == ["orientations", "gripper", "joints"]


def test_a_sign_flipped_copy_comes_out_continuous(lift: DemoSet) -> None:
    demo = lift[0]
    flipped = demo.orientations.copy()
    flipped[1::3] *= -1.0
    flipped[::7] *= 2.5  # not unit: normalised on load
    copy = demo.replace(orientations=flipped)
    _unit_and_continuous(copy.orientations)
    np.testing.assert_allclose(copy.orientations, demo.orientations, atol=1e-12)


@pytest.mark.parametrize(
    "channel,value,match",
    [
        ("orientations", "zero", r"orientation of norm 0 at sample 3, not a rotation"),
        ("orientations", "nan", r"NaN or inf in orientations at sample 3"),
        ("orientations", "short", r"orientations of shape \(59, 4\); expected \(60, 4\)"),
        ("gripper", "high", r"gripper 1.5 at sample 3; the gripper channel runs from 0"),
        ("joints", "names", r"names 2 joints for 6 joint columns"),
    ],
)
def test_bad_channel_is_one_line_naming_the_demo(
    lift: DemoSet, channel: str, value: str, match: str
) -> None:
    demo = lift[0]
    changes: dict[str, object] = {}
    if channel == "orientations":
        quats = demo.orientations.copy()
        if value == "short":
            quats = quats[1:]
        else:
            quats[3] = 0.0 if value == "zero" else np.nan
        changes["orientations"] = quats
    elif channel == "gripper":
        gripper = demo.gripper.copy()
        gripper[3] = 1.5
        changes["gripper"] = gripper
    else:
        changes["joint_names"] = ("shoulder", "elbow")
    with pytest.raises(DataError, match=match) as caught:
        demo.replace(**changes)
    assert demo.source in str(caught.value) and "\n" not in str(caught.value)


def test_a_set_mixing_channels_is_refused(lift: DemoSet) -> None:
    with pytest.raises(DataError, match=r"mixes demonstrations with and without gripper"):
        DemoSet((lift[0], lift[1].replace(gripper=None)))


# -- filters and representation --------------------------------------------------------------


def test_mad_clips_positions_and_carries_the_channels(lift: DemoSet) -> None:
    spiked = lift[0].positions.copy()
    spiked[20] += [0.0, 0.0, 5.0]
    demos = DemoSet((lift[0].replace(positions=spiked),))
    out = FILTERS.build("mad", {"window": 9}).fit_transform(demos)[0]
    assert out.positions[20, 2] < 1.2  # the spike is clipped
    np.testing.assert_array_equal(out.orientations, lift[0].orientations)
    np.testing.assert_array_equal(out.gripper, lift[0].gripper)
    np.testing.assert_array_equal(out.joints, lift[0].joints)


@pytest.mark.parametrize("by", ["time", "arc_length"])
def test_resample_interpolates_the_channels(lift: DemoSet, by: str) -> None:
    demo = lift[0]
    out = FILTERS.build("resample", {"n_points": 119, "by": by}).fit_transform(lift)[0]
    _unit_and_continuous(out.orientations)
    # the episode's yaw turns at a constant rate: slerp between samples keeps it exact
    yaw = 0.6 * out.times / demo.times[-1]
    expected = Rotation.from_euler("z", yaw[:, None]) * Rotation.from_euler("x", np.pi)
    error = METRICS.build("orientation_error")(out.orientations, expected.as_quat())
    assert error < 1e-6
    assert out.gripper.min() == 0.0 and out.gripper.max() == 1.0
    np.testing.assert_allclose(out.joints[0], demo.joints[0])
    np.testing.assert_allclose(out.joints[-1], demo.joints[-1])


def test_quat_outliers_replaces_a_spike_by_slerp(lift: DemoSet) -> None:
    demo = lift[0]
    spiked = demo.orientations.copy()
    spiked[30] = (
        Rotation.from_euler("y", 90, degrees=True) * Rotation.from_quat(spiked[30])
    ).as_quat()
    spiked[31] *= -1.0  # and a sign flip right after it
    demos = DemoSet((demo.replace(orientations=spiked),))
    step = FILTERS.build("quat_outliers")
    out = step.fit_transform(demos)[0]
    assert step.report()["n_replaced"] == 1
    _unit_and_continuous(out.orientations)
    angle = METRICS.build("orientation_error")(out.orientations, demo.orientations)
    assert angle < 0.01  # the slerp between the neighbours of a smooth turn
    np.testing.assert_array_equal(out.positions, demo.positions)
    assert FILTERS.build("quat_outliers").fit_transform(demos.replace([lift[1]]))[0] is lift[1]


def test_bezier_fits_the_channels_and_augments_them(lift: DemoSet) -> None:
    representation = REPRESENTATIONS.build("bezier", {"n_segments": 6, "n_augment": 3, "mix": True})
    representation.fit(lift)
    for made, demo in zip(representation.reconstruct(), lift, strict=True):
        _unit_and_continuous(made.orientations)
        assert METRICS.build("orientation_error")(made.orientations, demo.orientations) < 0.5
        assert np.all((made.gripper >= 0) & (made.gripper <= 1))
        assert np.max(np.abs(made.joints - demo.joints)) < 1e-3
    training = representation.training_set(np.random.default_rng(0))
    assert len(training) == 4 * len(lift)
    for made in training:
        _unit_and_continuous(made.orientations)


# -- learners -------------------------------------------------------------------------------


@pytest.mark.parametrize("name", LEARNERS.names())
def test_every_learner_generates_unit_continuous_quaternions(
    lift: DemoSet, name: str, tmp_path: Path
) -> None:
    learner = LEARNERS.build(name, LEARNER_PARAMS.get(name, {})).fit(lift)
    made = learner.generate()
    assert made.n_dims == 3 and made.joints is not None and made.joints.shape[1] == 6
    _unit_and_continuous(made.orientations)
    assert np.all((made.gripper >= 0.0) & (made.gripper <= 1.0))
    assert learner.sample(n=2).shape[-1] == 3  # positions
    learner.save(tmp_path)
    again = type(learner).load(tmp_path).generate()
    np.testing.assert_allclose(again.orientations, made.orientations, atol=1e-9)
    if name == "gan":  # its other outputs are positions too
        assert learner.generate_batch(n=2).shape[-1] == 3
        assert learner.estimate(kind="mean").shape[-1] == 3
    else:  # a few GAN epochs learn the channels only roughly
        mean = _mean_orientations(lift)
        assert METRICS.build("orientation_error")(made.orientations, mean) < 1.0


def _mean_orientations(demos: DemoSet) -> np.ndarray:
    """``(n_points, 4)`` the demonstrations' mean orientation at each sample."""
    stacked = np.stack([d.orientations for d in demos], axis=1)
    return np.array([Rotation.from_quat(row).mean().as_quat() for row in stacked])


def test_the_dmp_learns_poses_with_a_cartesian_dmp(lift: DemoSet) -> None:
    learner = LEARNERS.build("dmp").fit(lift)
    assert learner._states["Lift"]["pose_weights"].shape == (6 * 30,)
    made = learner.generate()
    goal = _mean_orientations(lift)[-1:]
    assert METRICS.build("orientation_error")(made.orientations[-1:], goal) < 0.5
    planar = DemoSet(tuple(d.replace(positions=d.positions[:, :2]) for d in lift))
    in_2d = LEARNERS.build("dmp").fit(planar)  # not poses: the log-map columns
    assert "pose_weights" not in in_2d._states["Lift"]
    _unit_and_continuous(in_2d.generate().orientations)


def test_the_mean_learner_learns_the_mean_orientation_and_timing(lift: DemoSet) -> None:
    made = LEARNERS.build("mean").fit(lift).generate()
    yaws = [Rotation.from_quat(d.orientations).as_euler("zyx")[:, 0] for d in lift]
    mean_yaw = np.mean(yaws, axis=0)
    made_yaw = Rotation.from_quat(made.orientations).as_euler("zyx")[:, 0]
    np.testing.assert_allclose(made_yaw, mean_yaw, atol=1e-9)
    np.testing.assert_allclose(made.joints, np.mean([d.joints for d in lift], axis=0), atol=1e-12)


# -- generaliser ------------------------------------------------------------------------------


def _planar_demo() -> Demonstration:
    """A planar 3D curve (a tilted plane) with turning orientations and a gripper."""
    t = np.linspace(0.0, 2.0, 80)
    plane = Rotation.from_euler("xy", [0.3, -0.2]).as_matrix()[:, :2]
    positions = np.column_stack([t, 0.4 * np.sin(2.0 * t)]) @ plane.T + [0.5, -0.2, 1.0]
    quats = Rotation.from_rotvec(np.column_stack([0.2 * t, 0.1 * t**2, 0.3 - 0.1 * t])).as_quat()
    gripper = (t > 1.0).astype(float)
    return Demonstration(positions, t, "a", "m", "curve", orientations=quats, gripper=gripper)


def _rotated_copy(demo: Demonstration, rotation: Rotation, scale: float = 1.0) -> Demonstration:
    pivot = demo.positions[0]
    positions = scale * rotation.apply(demo.positions - pivot) + pivot + [0.1, 0.2, -0.3]
    quats = (rotation * Rotation.from_quat(demo.orientations)).as_quat()
    return demo.replace(positions=positions, orientations=quats)


def test_the_orientation_turn_is_exact_on_a_rotated_copy_given_its_poses() -> None:
    demo = _planar_demo()
    copy = _rotated_copy(demo, Rotation.from_rotvec([0.4, -0.9, 1.3]))
    task = Task(
        copy.positions[0],
        copy.positions[-1],
        start_orientation=copy.orientations[0],
        goal_orientation=copy.orientations[-1],
    )
    for name in ("affine", "dmp", "promp"):
        out = GENERALISERS.build(name).generalise(demo, task, DemoSet((demo,)))
        np.testing.assert_allclose(out.orientations, copy.orientations, atol=1e-12)
        np.testing.assert_array_equal(out.gripper, demo.gripper)


def test_without_task_orientations_they_turn_with_the_affine_map() -> None:
    demo = _planar_demo()
    normal = np.cross(*(demo.positions[[10, 60]] - demo.positions[0]))
    in_plane = Rotation.from_rotvec(0.7 * normal / np.linalg.norm(normal))
    copy = _rotated_copy(demo, in_plane, scale=1.6)
    out = GENERALISERS.build("affine").generalise(demo, Task(copy.positions[0], copy.positions[-1]))
    np.testing.assert_allclose(out.positions, copy.positions, atol=1e-12)  # affine stays exact
    np.testing.assert_allclose(out.orientations, copy.orientations, atol=1e-12)


def test_task_orientations_are_read_from_the_config_and_checked() -> None:
    node = {"start": [0, 0, 0], "goal": [1, 0, 0], "start_orientation": [0, 0, 0, 2]}
    with pytest.raises(ConfigError, match="give both task.start_orientation"):
        resolve_task(node, 3, None)
    task = resolve_task({**node, "goal_orientation": [0, 0, 1, 1]}, 3, None)
    np.testing.assert_allclose(task.start_orientation, [0, 0, 0, 1])
    np.testing.assert_allclose(task.goal_orientation, [0, 0, 2**-0.5, 2**-0.5])
    with pytest.raises(ConfigError, match=r"task.goal_orientation = \[0, 0, 0\] should be a unit"):
        resolve_task({**node, "goal_orientation": [0, 0, 0]}, 3, None)
    plain = Demonstration.from_positions(np.eye(3))
    with pytest.raises(ConfigError, match="the task gives orientations but the trajectory"):
        GENERALISERS.build("affine").generalise(plain, task)


# -- metrics ------------------------------------------------------------------------------------


def test_orientation_error_in_degrees() -> None:
    quats = Rotation.from_euler("z", np.linspace(0, 90, 11)[:, None], degrees=True).as_quat()
    turned = (Rotation.from_euler("x", 10, degrees=True) * Rotation.from_quat(quats)).as_quat()
    metric = METRICS.build("orientation_error")
    assert metric(turned, quats) == pytest.approx(10.0)
    assert metric(-quats, quats) == pytest.approx(0.0, abs=1e-6)  # q and -q: one rotation
    longer = Rotation.from_euler("z", np.linspace(0, 90, 21)[:, None], degrees=True).as_quat()
    assert metric(longer, quats) == pytest.approx(0.0, abs=1e-6)  # time-aligned by slerp


def test_gripper_timing_in_seconds() -> None:
    t = np.linspace(0.0, 4.0, 401)
    shown = np.c_[t, ((t > 1.0) & (t < 3.0)).astype(float)]
    made = np.c_[t, ((t > 1.2) & (t < 2.9)).astype(float)]
    # each crossing of 0.5 half-way between the samples either side of it
    assert switch_times(t, shown[:, 1]) == pytest.approx([1.005, 2.995])
    metric = METRICS.build("gripper_timing")
    assert metric(made, shown) == pytest.approx((0.2 + 0.1) / 2, abs=0.006)
    never = np.c_[t, np.zeros_like(t)]
    assert metric(never, shown) == pytest.approx(4.0)  # both switches missed: the duration
    assert metric(never, never) == 0.0


# -- the whole run ------------------------------------------------------------------------------


def test_a_run_on_a_robomimic_file_learns_and_reports_the_channels(
    cfg, lift_file: Path, tmp_path: Path
) -> None:
    result = Pipeline.from_config(
        cfg(
            "dataset=files",
            f"dataset.path={lift_file.parent}",
            "dataset.units=m",
            "preprocess=none",
            "learner=mean",
            "generaliser=affine",
            "robot=none",
            "report.figures=false",
            "task.start=[0.1, 0.0, 1.0]",
            "task.goal=[0.2, 0.1, 1.1]",
            "task.start_orientation=[1, 0, 0, 0]",
            "task.goal_orientation=[0, 1, 0, 0]",
        ),
        tmp_path,
    ).run()
    reproduction = result.metrics["reproduction"]
    assert reproduction["orientation_error"] < 3.0
    assert reproduction["gripper_timing"] < 0.1
    assert result.metrics["metric_units"]["orientation_error"] == "deg"
    saved = np.load(tmp_path / "trajectories.npz")
    _unit_and_continuous(saved["generated_orientations"])
    generalised = saved["generalised_orientations"]
    np.testing.assert_allclose(np.abs(generalised[0] @ [1, 0, 0, 0]), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.abs(generalised[-1] @ [0, 1, 0, 0]), 1.0, atol=1e-12)
    assert saved["generated_joints"].shape == (60, 6)
    rebuilt = Pipeline.from_run_dir(tmp_path)
    again = rebuilt.generate()
    np.testing.assert_allclose(again.orientations, saved["generated_orientations"], atol=1e-12)
    goal_orientation = Rotation.from_euler("y", 30, degrees=True).as_quat()
    moved = rebuilt.generalise(
        [0.1, 0.0, 1.0], [0.3, 0.0, 1.0], orientations=(again.orientations[0], goal_orientation)
    )
    np.testing.assert_allclose(moved.orientations[0], again.orientations[0], atol=1e-12)
    assert (
        METRICS.build("orientation_error")(moved.orientations[-1:], goal_orientation[None]) < 1e-9
    )
