"""Scripted robosuite manipulation demonstrations: ``lfdkit record --task``, the robomimic-layout
HDF5 file, its readers (episodes, and demonstrations for the ``files`` dataset) and the
executor that plays a recorded episode back with robosuite's own success check."""

from __future__ import annotations

import contextlib
import io
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lfdkit.cli import main as lfdkit_main
from lfdkit.datasets.files import FilesDataset
from lfdkit.errors import ConfigError, DataError
from lfdkit.manipulation.episode import Episode
from lfdkit.manipulation.record import main as record_main
from lfdkit.manipulation.robomimic_io import read_demonstrations, read_hdf5, write_hdf5

#: ``env_args`` for files written without robosuite (env_args() would import it).
ENV_ARGS = {"env_name": "Lift", "type": 1, "env_version": "1.5.2", "env_kwargs": {}}


def _episode(n_steps: int = 12, seed: int = 3, success: bool = True) -> Episode:
    """A small Lift episode of made-up numbers (no simulator)."""
    rng = np.random.default_rng(seed)
    quats = rng.normal(size=(n_steps, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    cube = np.column_stack([rng.normal(size=(n_steps, 3)), quats])
    return Episode(
        task="Lift",
        seed=seed,
        times=np.arange(n_steps) / 20.0,
        eef_pos=rng.normal(size=(n_steps, 3)),
        eef_quat=quats,
        gripper=rng.uniform(size=n_steps),
        gripper_qpos=rng.normal(size=(n_steps, 6)),
        joint_pos=rng.normal(size=(n_steps, 6)),
        actions=rng.normal(size=(n_steps, 7)),
        object_poses={"cube": cube},
        success=success,
        rewards=rng.uniform(size=n_steps),
        states=rng.normal(size=(n_steps, 20)),
        observations={"robot0_eef_quat": quats, "cube_pos": cube[:, :3]},
        phases=np.array(["start"] * (n_steps // 2) + ["lift"] * (n_steps - n_steps // 2)),
        info={"style": {"speed": 1.1}, "attempts": 1},
        model_xml="<mujoco/>",
    )


def _contents(path: Path) -> dict[str, Any]:
    """Every dataset and attribute of an HDF5 file: ``name -> array`` and
    ``name@attr -> value``."""
    import h5py

    found: dict[str, Any] = {}

    def visit(name: str, item: Any) -> None:
        for key, value in item.attrs.items():
            found[f"{name}@{key}"] = value
        if isinstance(item, h5py.Dataset):
            found[name] = np.array(item)

    with h5py.File(path, "r") as file:
        visit("/", file)
        file.visititems(visit)
    return found


def _assert_same_contents(first: Path, second: Path) -> None:
    a, b = _contents(first), _contents(second)
    assert sorted(a) == sorted(b)
    for key, value in a.items():
        assert np.array_equal(np.asarray(value), np.asarray(b[key])), key


def _rewritten(path: Path, out: Path) -> Path:
    """``path`` read back as episodes and written again with its own file attributes."""
    import h5py

    with h5py.File(path, "r") as file:
        attrs = dict(file["data"].attrs)
    extra = {}
    if "lfdkit_recording" in attrs:
        extra["recording"] = json.loads(attrs["lfdkit_recording"])
    write_hdf5(
        out,
        read_hdf5(path),
        str(attrs["lfdkit_task"]),
        include_failed=bool(attrs["lfdkit_include_failed"]),
        env_arguments=json.loads(attrs["env_args"]),
        attributes=extra,
    )
    return out


def test_episodes_round_trip_through_hdf5(tmp_path: Path) -> None:
    episodes = [_episode(12, 3), _episode(9, 4, success=False), _episode(7, 5)]
    path = tmp_path / "lift.hdf5"
    summary = write_hdf5(path, episodes, "Lift", env_arguments=ENV_ARGS)
    assert summary == {
        "n_attempted": 3,
        "n_succeeded": 2,
        "n_written": 2,
        "success_rate": pytest.approx(2 / 3),
    }
    back = read_hdf5(path)
    assert len(back) == 2  # the failed one is left out
    for wrote, read in zip([episodes[0], episodes[2]], back, strict=True):
        for name in ("times", "eef_pos", "eef_quat", "gripper", "gripper_qpos", "joint_pos"):
            np.testing.assert_array_equal(getattr(read, name), getattr(wrote, name), name)
        for name in ("actions", "rewards", "states"):
            np.testing.assert_array_equal(getattr(read, name), getattr(wrote, name), name)
        np.testing.assert_array_equal(read.object_poses["cube"], wrote.object_poses["cube"])
        np.testing.assert_array_equal(read.phases, wrote.phases)
        assert (read.seed, read.success, read.info) == (wrote.seed, True, wrote.info)
        assert read.model_xml == wrote.model_xml
        np.testing.assert_array_equal(read.observations["cube_pos"], wrote.observations["cube_pos"])
    # Read back and written again, a file of successful episodes is the same, key for key
    # (the success counts of the first file include the failed episode it left out).
    kept = tmp_path / "kept.hdf5"
    write_hdf5(kept, [episodes[0], episodes[2]], "Lift", env_arguments=ENV_ARGS)
    _assert_same_contents(kept, _rewritten(kept, tmp_path / "again.hdf5"))
    assert len(_contents(kept)) > 40
    demos = read_demonstrations(path)
    assert [d.label for d in demos] == ["Lift", "Lift"] and demos[0].units == "m"
    np.testing.assert_array_equal(demos[1].positions, episodes[2].eef_pos)
    np.testing.assert_allclose(demos[1].times, np.arange(7) / 20.0)
    assert demos[1].source == f"{path}:data/demo_1"


def test_files_dataset_reads_an_hdf5_file_as_many_demonstrations(tmp_path: Path) -> None:
    write_hdf5(tmp_path / "lift.hdf5", [_episode(12, 3), _episode(8, 4)], "Lift", False, ENV_ARGS)
    demos = FilesDataset(str(tmp_path), units="m").load()
    assert len(demos) == 2 and demos.n_dims == 3 and demos.labels == ["Lift"]
    assert [len(d.positions) for d in demos] == [12, 8]


def _malformed(path: Path, kind: str) -> None:
    import h5py

    if kind == "text":
        path.write_text("x,y\n1,2\n")
        return
    if kind == "truncated":
        write_hdf5(path, [_episode()], "Lift", env_arguments=ENV_ARGS)
        path.write_bytes(path.read_bytes()[:2000])
        return
    if kind == "folder":
        path.mkdir()
        return
    with h5py.File(path, "w") as file:
        if kind == "no data":
            file.create_group("other")
            return
        data = file.create_group("data")
        data.attrs["env_args"] = json.dumps(ENV_ARGS)
        if kind == "no demos":
            return
        if kind == "odd name":
            data.create_group("trajectory_0")
            return
        demo = data.create_group("demo_0")
        demo.attrs["num_samples"] = 5
        if kind == "no positions":
            demo.create_dataset("obs/robot0_joint_pos", data=np.zeros((5, 6)))
        elif kind == "flat positions":
            demo.create_dataset("obs/robot0_eef_pos", data=np.zeros(5))
        elif kind == "text positions":
            demo.create_dataset("obs/robot0_eef_pos", data=np.array([b"a"] * 5))
        elif kind == "wrong num_samples":
            demo.create_dataset("obs/robot0_eef_pos", data=np.zeros((4, 3)))
        elif kind == "nan":
            demo.create_dataset("obs/robot0_eef_pos", data=np.full((5, 3), np.nan))
        elif kind == "bad env_args":
            data.attrs["env_args"] = "{not json"
            demo.create_dataset("obs/robot0_eef_pos", data=np.zeros((5, 3)))


MALFORMED = {
    "text": "is not an HDF5 file",
    "truncated": "is not an HDF5 file|cannot be read",
    "folder": "is a folder, not a regular file",
    "no data": "has no 'data' group",
    "no demos": "holds no demonstrations",
    "odd name": r"holds \['trajectory_0'\] under data/",
    "no positions": "data/demo_0 has no obs/robot0_eef_pos",
    "flat positions": r"has shape \(5,\); expected \(T, 3\)",
    "text positions": "not numbers",
    "wrong num_samples": "claims num_samples=5 but its arrays have 4 rows",
    "nan": "NaN or inf",
    "bad env_args": "is not JSON",
}


@pytest.mark.parametrize("kind", sorted(MALFORMED))
def test_a_malformed_hdf5_file_is_one_line_naming_it(tmp_path: Path, kind: str) -> None:
    path = tmp_path / "demos.hdf5"
    _malformed(path, kind)
    with pytest.raises(DataError, match=MALFORMED[kind]) as caught:
        read_demonstrations(path)
    message = str(caught.value)
    assert str(path) in message and "\n" not in message
    if kind != "folder":  # the files dataset searches a folder of any name
        with pytest.raises(DataError, match=str(path)):
            FilesDataset(str(tmp_path), units="m").load()
    if kind not in ("nan", "wrong num_samples", "flat positions", "text positions"):
        with pytest.raises(DataError, match=str(path)):
            read_hdf5(path)


def test_read_hdf5_names_a_missing_episode_array(tmp_path: Path) -> None:
    import h5py

    path = tmp_path / "lift.hdf5"
    write_hdf5(path, [_episode()], "Lift", env_arguments=ENV_ARGS)
    with h5py.File(path, "a") as file:
        del file["data/demo_0/obs/robot0_joint_pos"]
    with pytest.raises(DataError, match=r"data/demo_0 lacks obs/robot0_joint_pos"):
        read_hdf5(path)
    assert len(read_demonstrations(path)) == 1  # the positions are still there


def _one_line_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert lfdkit_main(["record", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lfdkit: error: record: ") and err.count("\n") == 1, err
    return err


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--task", "pick", "--out", "x.hdf5"], "task = 'pick' should be one of"),
        (["--task", "lift", "--n-demos", "0", "--out", "x.hdf5"], "n_demos must be in"),
        (["--task", "lift", "--n-demos", "many", "--out", "x.hdf5"], "invalid int value"),
        (["--task", "lift", "--seed", "-1", "--out", "x.hdf5"], "seed = -1 should be"),
        (["--task", "lift", "--seed", "4294967295", "--n-demos", "2", "x.hdf5"], "past the"),
        (["--task", "lift", "--variation", "nan", "x.hdf5"], "not a finite number"),
        (["--task", "lift", "--out", "{tmp}"], "is a folder, not a file"),
        (["--task", "lift", "--out", "{tmp}/x.npz"], "does not end in .hdf5 or .h5"),
        (["--task", "lift", "--out", "{tmp}/old.hdf5"], "exists; pass overwrite=true"),
        (["--task", "lift", "--out", "{tmp}/old.hdf5/x.hdf5"], "not a folder"),
        (["--task", "lift"], "give the output file"),
        (["--task", "lift", "a.hdf5", "--out", "b.hdf5"], "two output files"),
        (["--task", "lift", "--labels", "A", "x.hdf5"], "labels is a handwriting option"),
        (["--task=door", "--robot", "kinematic", "x.hdf5"], "robot is a handwriting option"),
        (["--task", "lift", "--colour", "x.hdf5"], "unrecognised argument 'colour'"),
    ],
)
def test_record_task_refuses_bad_options_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], expected: str
) -> None:
    (tmp_path / "old.hdf5").write_bytes(b"")
    argv = [arg.replace("{tmp}", str(tmp_path)) for arg in argv]
    assert expected in _one_line_error(argv, capsys)
    assert sorted(os.listdir(tmp_path)) == ["old.hdf5"]  # nothing written
    with pytest.raises(ConfigError):
        record_main(argv)


def test_record_without_task_is_still_handwriting(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        lfdkit_main(["record", "--help"])
    assert "task=lift|stack|door" in capsys.readouterr().out


@pytest.fixture(scope="module")
def lift_file(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """One Lift demonstration recorded by ``lfdkit record --task lift`` and its output."""
    path = tmp_path_factory.mktemp("lift") / "lift.hdf5"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        code = lfdkit_main(["record", "--task", "lift", "--n-demos", "1", "--out", str(path)])
    assert code == 0, printed.getvalue()
    return path, printed.getvalue()


@pytest.mark.slow
def test_a_recorded_lift_demo_is_a_robomimic_file_read_back_key_for_key(
    lift_file: tuple[Path, str], tmp_path: Path
) -> None:
    path, printed = lift_file
    lines = printed.splitlines()
    assert lines[0].startswith("Lift demo 0 (seed 0): success, ")
    assert lines[-1].startswith("1 of 1 Lift demonstrations succeeded; 1 written to ")
    contents = _contents(path)
    for key in (
        "actions",
        "rewards",
        "dones",
        "states",
        "obs/robot0_eef_pos",
        "obs/robot0_eef_quat",
        "obs/robot0_gripper_qpos",
        "obs/robot0_joint_pos",
        "obs/cube_pos",
        "obs/cube_quat",
        "lfdkit/object_poses/cube",
    ):
        assert f"data/demo_0/{key}" in contents, key
    n_steps = len(contents["data/demo_0/actions"])
    assert contents["data/demo_0@num_samples"] == n_steps == contents["data@total"]
    assert contents["data/demo_0/obs/robot0_joint_pos"].shape == (n_steps, 6)
    env_args = json.loads(contents["data@env_args"])
    assert env_args["env_name"] == "Lift" and env_args["env_kwargs"]["robots"] == ["UR5e"]
    assert json.loads(contents["data@lfdkit_recording"])["n_demos"] == 1
    (episode,) = read_hdf5(path)
    assert episode.success and episode.seed == 0 and episode.n_steps == n_steps
    # The cube ends lifted: robosuite's check, and the pose recorded with it.
    assert episode.object_poses["cube"][-1, 2] > episode.object_poses["cube"][0, 2] + 0.04
    _assert_same_contents(path, _rewritten(path, tmp_path / "again.hdf5"))
    demos = FilesDataset(str(path.parent), units="m").load()
    assert len(demos) == 1 and demos.labels == ["Lift"]
    np.testing.assert_array_equal(demos.demos[0].positions, episode.eef_pos)


@pytest.mark.slow
def test_a_recorded_lift_demo_executed_back_lifts_the_cube(lift_file: tuple[Path, str]) -> None:
    from lfdkit.manipulation.executor import execute

    (episode,) = read_hdf5(lift_file[0])
    result = execute(
        "Lift", episode.seed, episode.times, episode.eef_pos, episode.eef_quat, episode.gripper
    )
    assert result.success  # robosuite's own env._check_success()
    assert result.info["tracking_rms_mm"] < 30.0, result.info
    assert result.executed_pos.shape == episode.eef_pos.shape


#: The object observations robosuite gives each task (under obs/) and lfdkit's object poses.
TASK_KEYS = {
    "stack": (["cubeA_pos", "cubeA_quat", "cubeB_pos", "cubeB_quat"], ["cubeA", "cubeB"]),
    "door": (["door_pos", "handle_pos", "hinge_qpos", "handle_qpos"], ["door", "handle"]),
}


@pytest.mark.slow
@pytest.mark.parametrize("task", sorted(TASK_KEYS))
def test_a_recorded_stack_or_door_demo_succeeds_with_its_objects(task: str, tmp_path: Path) -> None:
    path = tmp_path / f"{task}.hdf5"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert record_main(["--task", task, "--n-demos", "1", "--seed", "1", str(path)]) == 0
    assert "demo 0 (seed 1): success" in printed.getvalue()
    (episode,) = read_hdf5(path)
    observed, posed = TASK_KEYS[task]
    assert set(observed) <= set(episode.observations) and sorted(episode.object_poses) == posed
    if task == "door":  # robosuite's success: the hinge past 0.3 rad
        assert episode.observations["hinge_qpos"][-1] > 0.3
        from lfdkit.manipulation.executor import execute

        result = execute(
            "Door", episode.seed, episode.times, episode.eef_pos, episode.eef_quat, episode.gripper
        )
        assert result.success, result.info
