"""ROS 1 and ROS 2 bags written by rosbags' own writers, and a LeRobot dataset folder written
in its documented layout with pyarrow, read by ``dataset=files`` and learned."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import compose

from lfdkit.errors import DataError
from lfdkit.pipeline import Pipeline
from lfdkit.registry import DATASETS

rosbags = pytest.importorskip("rosbags", reason="rosbags comes with lfdkit[robotdata]")
pa = pytest.importorskip("pyarrow", reason="pyarrow comes with lfdkit[robotdata]")
pq = pytest.importorskip("pyarrow.parquet")

from rosbags.rosbag1 import Writer as Writer1  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from rosbags.rosbag2 import Writer as Writer2  # noqa: E402
from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: E402

#: 50 samples 0.02 s apart, from 100 s on the header clock.
TIMES = 100.0 + 0.02 * np.arange(50)
JOINT_NAMES = ["shoulder", "elbow", "wrist"]


def _path(shift: float) -> np.ndarray:
    """An arc in metres, ``(50, 3)``."""
    s = np.linspace(0.0, 1.0, len(TIMES))
    return np.c_[0.4 * s, 0.1 * np.sin(np.pi * s) + shift, 0.3 + 0.05 * s]


def _header(store, t: float, frame: str):
    types = store.types
    stamp = types["builtin_interfaces/msg/Time"](sec=int(t), nanosec=round(t % 1 * 1e9))
    header = types["std_msgs/msg/Header"]
    extra = {"seq": 0} if "seq" in header.__dataclass_fields__ else {}
    return header(stamp=stamp, frame_id=frame, **extra)


def _pose(store, t: float, position: np.ndarray):
    types = store.types
    pose = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](*map(float, position)),
        orientation=types["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0),
    )
    return types["geometry_msgs/msg/PoseStamped"](_header(store, t, "world"), pose)


def _joints(store, t: float, angles: np.ndarray):
    return store.types["sensor_msgs/msg/JointState"](
        _header(store, t, ""),
        JOINT_NAMES,
        np.asarray(angles, dtype=float),
        np.zeros(3),
        np.zeros(3),
    )


def _tf(store, t: float, position: np.ndarray):
    types = store.types
    transform = types["geometry_msgs/msg/TransformStamped"](
        _header(store, t, "world"),
        "tool0",
        types["geometry_msgs/msg/Transform"](
            types["geometry_msgs/msg/Vector3"](*map(float, position)),
            types["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0),
        ),
    )
    return types["tf2_msgs/msg/TFMessage"]([transform])


def write_bag(
    path: Path, positions: np.ndarray, ros: int = 2, mcap: bool = False, **topics: bool
) -> Path:
    """A bag at ``path`` (ROS 1 ``.bag`` file, or ROS 2 folder of a ``.db3`` or with ``mcap``
    an ``.mcap`` file) with ``/pose`` PoseStamped
    and, unless turned off, ``/joint_states`` JointState (angles ``positions / 2``) and
    ``/tf`` (``tool0`` at ``positions``) topics."""
    store = get_typestore(Stores.ROS1_NOETIC if ros == 1 else Stores.ROS2_HUMBLE)
    if ros == 1:  # rosbags' Noetic store has no tf2_msgs; a ROS 1 bag carries its definition
        tf = "geometry_msgs/TransformStamped[] transforms"
        store.register(get_types_from_msg(tf, "tf2_msgs/msg/TFMessage"))
    serialize = store.serialize_ros1 if ros == 1 else store.serialize_cdr
    storage = StoragePlugin.MCAP if mcap else StoragePlugin.SQLITE3
    writer = Writer1(path) if ros == 1 else Writer2(path, version=9, storage_plugin=storage)
    makers = {"pose": ("/pose", _pose), "joints": ("/joint_states", _joints), "tf": ("/tf", _tf)}
    with writer:
        connections = {}
        for key, (topic, make) in makers.items():
            if topics.get(key, True):
                kind = make(store, TIMES[0], np.zeros(3)).__msgtype__
                connections[key] = (writer.add_connection(topic, kind, typestore=store), make)
        for t, position in zip(TIMES[: len(positions)], positions, strict=True):
            for key, (connection, make) in connections.items():
                values = position / 2 if key == "joints" else position
                message = make(store, t, values)
                record = int(2 * t * 1e9)  # the bag clock runs apart from the header stamps
                writer.write(connection, record, serialize(message, message.__msgtype__))
    return path


def write_lerobot(folder: Path, episodes: list[np.ndarray], fps: int = 50) -> Path:
    """A LeRobot v2.1 dataset: meta/info.json and one parquet file per episode, whose
    ``observation.state`` is the episode's ``(n, d)`` array."""
    (folder / "meta").mkdir(parents=True)
    dims = episodes[0].shape[1]
    info = {
        "codebase_version": "v2.1",
        "robot_type": "ur5e",
        "fps": fps,
        "total_episodes": len(episodes),
        "chunks_size": 1000,
        "data_path": "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet",
        "features": {
            "observation.state": {"dtype": "float32", "shape": [dims], "names": None},
            "action": {"dtype": "float32", "shape": [dims], "names": None},
            "timestamp": {"dtype": "float32", "shape": [1], "names": None},
            "frame_index": {"dtype": "int64", "shape": [1], "names": None},
            "episode_index": {"dtype": "int64", "shape": [1], "names": None},
            "index": {"dtype": "int64", "shape": [1], "names": None},
            "task_index": {"dtype": "int64", "shape": [1], "names": None},
        },
    }
    (folder / "meta" / "info.json").write_text(json.dumps(info))
    (folder / "data" / "chunk-000").mkdir(parents=True)
    start = 0
    for index, state in enumerate(episodes):
        n = len(state)
        vectors = pa.list_(pa.float32(), dims)
        table = pa.table(
            {
                "observation.state": pa.array(state.astype(np.float32).tolist(), vectors),
                "action": pa.array(state.astype(np.float32).tolist(), vectors),
                "timestamp": pa.array(np.arange(n, dtype=np.float32) / fps),
                "frame_index": pa.array(np.arange(n)),
                "episode_index": pa.array(np.full(n, index)),
                "index": pa.array(start + np.arange(n)),
                "task_index": pa.array(np.zeros(n, dtype=np.int64)),
            }
        )
        pq.write_table(table, folder / "data" / "chunk-000" / f"episode_{index:06d}.parquet")
        start += n
    return folder


def _load(path: Path, **params):
    dataset = DATASETS.build("files", {"path": str(path), **params})
    return dataset.load(), dataset


@pytest.mark.parametrize("ros,mcap", [(1, False), (2, False), (2, True)])
def test_bag_pose_topic_is_read_in_metres_from_its_header_stamps(tmp_path: Path, ros, mcap) -> None:
    name = "demo_0.bag" if ros == 1 else "demo_0"
    bag = write_bag(tmp_path / name, _path(0.0), ros=ros, mcap=mcap)
    assert ros == 1 or [file.suffix for file in bag.glob("*.*")] == [
        ".mcap" if mcap else ".db3",
        ".yaml",
    ]
    demos, _ = _load(tmp_path)
    (demo,) = demos.demos
    np.testing.assert_allclose(demo.positions, _path(0.0))
    np.testing.assert_allclose(demo.times, TIMES - TIMES[0], atol=1e-9)
    assert (demo.units, demo.label, demo.source) == ("m", "demo", str(tmp_path / name))


@pytest.mark.parametrize("ros", [1, 2])
def test_bag_joint_state_and_tf_topics(tmp_path: Path, ros) -> None:
    bag = write_bag(tmp_path / ("b.bag" if ros == 1 else "b"), _path(0.0), ros=ros)
    (joints,), _ = _load(tmp_path, topic="/joint_states")
    np.testing.assert_allclose(joints.positions, _path(0.0) / 2)
    assert joints.units == "rad"
    (tf,), _ = _load(tmp_path, topic="/tf", frame="tool0", units="mm")
    np.testing.assert_allclose(tf.positions, _path(0.0))
    assert tf.units == "mm"
    with pytest.raises(DataError, match="set dataset.frame"):
        _load(tmp_path, topic="/tf")
    with pytest.raises(DataError, match="no transform to the child frame 'base'"):
        _load(tmp_path, topic="/tf", frame="base")
    assert bag.exists()


def test_bags_and_a_lerobot_dataset_are_learned_by_the_quick_pipeline(tmp_path: Path) -> None:
    folder = tmp_path / "demos"
    folder.mkdir()
    write_bag(folder / "arc_0.bag", _path(0.0), ros=1, joints=False, tf=False)
    write_bag(folder / "arc_1", _path(0.01), ros=2, joints=False, tf=False)
    write_lerobot(folder / "arc_lerobot", [_path(0.02), _path(0.03)])
    cfg = compose(["dataset=files", f"dataset.path={folder}"])
    result = Pipeline.from_config(cfg, tmp_path / "run").run()
    dataset = result.metrics["dataset"]
    assert (dataset["files"], dataset["skipped"], dataset["n_dims"]) == (4, 0, 3)
    generated = result.trajectories["generated"]
    assert generated.shape[1] == 3
    mean = np.mean([_path(shift) for shift in (0.0, 0.01, 0.02, 0.03)], axis=0)
    assert np.abs(generated[[0, -1]] - mean[[0, -1]]).max() < 0.01


def test_lerobot_episodes_and_columns(tmp_path: Path) -> None:
    root = write_lerobot(tmp_path / "pick", [_path(0.0), _path(0.05)[:30]])
    demos, _ = _load(root, columns=[0, 2])
    first, second = demos.demos
    np.testing.assert_allclose(first.positions, _path(0.0)[:, [0, 2]], atol=1e-6)
    np.testing.assert_allclose(first.times, np.arange(50) / 50, atol=1e-6)
    assert second.positions.shape == (30, 2)
    assert second.source == f"{root}/data/chunk-000/episode_000001.parquet:episode_1"
    with pytest.raises(DataError, match=r"dataset.columns \[7\] are beyond"):
        _load(root, columns=[0, 7])


def test_a_bag_without_the_topic_names_the_file_and_its_topics(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "joints.bag", _path(0.0), ros=1, pose=False)
    with pytest.raises(DataError) as caught:
        _load(tmp_path)
    message = str(caught.value)
    assert "\n" not in message and str(bag) in message and "no PoseStamped topic" in message
    assert "/joint_states (sensor_msgs/msg/JointState)" in message
    assert "/tf (tf2_msgs/msg/TFMessage)" in message
    with pytest.raises(DataError, match=r"has no topic '/odom'; its topics: /joint_states"):
        _load(tmp_path, topic="/odom")
    empty = write_bag(tmp_path / "empty", _path(0.0)[:0], ros=2, joints=False, tf=False)
    with pytest.raises(DataError, match=f"{empty}: topic /pose has no messages"):
        _load(empty)


def test_damaged_bags_get_one_line_naming_them_and_can_be_skipped(tmp_path: Path) -> None:
    good = write_bag(tmp_path / "good_0.bag", _path(0.0), ros=1, joints=False, tf=False)
    data = good.read_bytes()
    (tmp_path / "cut_0.bag").write_bytes(data[: len(data) // 2])
    broken = write_bag(tmp_path / "broken_0", _path(0.0), ros=2, joints=False, tf=False)
    (database,) = broken.glob("*.db3")
    database.write_bytes(database.read_bytes()[:600])
    with pytest.raises(DataError) as caught:
        _load(tmp_path)
    message = str(caught.value)
    assert "\n" not in message and f"{tmp_path / 'broken_0'} cannot be read as a ROS bag" in message
    os.mkfifo(tmp_path / "pipe_0.bag")
    demos, dataset = _load(tmp_path, on_error="skip")
    assert [demo.source for demo in demos.demos] == [str(good)]
    skipped = dataset.report()["skipped_files"]
    assert [entry["file"] for entry in skipped] == ["broken_0", "cut_0.bag", "pipe_0.bag"]
    reasons = [entry["reason"] for entry in skipped]
    assert all("cannot be read as a ROS bag" in reason for reason in reasons[:2])
    assert (
        reasons[2] == f"{tmp_path / 'pipe_0.bag'} is not a regular file; put the bag itself there"
    )


def test_a_damaged_lerobot_file_is_named(tmp_path: Path) -> None:
    root = write_lerobot(tmp_path / "lr", [_path(0.0)])
    (episode,) = (root / "data" / "chunk-000").glob("*.parquet")
    episode.write_bytes(b"PAR1 not really")
    with pytest.raises(DataError, match=f"{episode} cannot be read as parquet"):
        _load(root)
    (root / "meta" / "info.json").write_text(json.dumps({"features": {"action": {}}}))
    with pytest.raises(DataError, match="has no feature 'observation.state'"):
        _load(root)


def test_a_missing_package_names_the_extra(tmp_path: Path, monkeypatch) -> None:
    write_bag(tmp_path / "a.bag", _path(0.0), ros=1, joints=False, tf=False)
    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)
    with pytest.raises(DataError, match=r"needs rosbags: pip install lfdkit\[robotdata\]"):
        _load(tmp_path)
    root = write_lerobot(tmp_path / "lr", [_path(0.0)])
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    with pytest.raises(DataError, match=r"needs pyarrow: pip install lfdkit\[robotdata\]"):
        _load(root)


def test_several_pose_topics_need_dataset_topic(tmp_path: Path) -> None:
    from lfdkit.datasets.rosbag_io import POSE, _topic

    topics = {"/left": POSE, "/right": POSE}
    with pytest.raises(DataError, match="has 2 PoseStamped topics; set dataset.topic"):
        _topic(tmp_path / "two.bag", topics, None)
    assert _topic(tmp_path / "two.bag", topics, "/right") == "/right"
