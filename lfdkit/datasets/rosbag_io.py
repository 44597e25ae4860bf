"""Demonstrations from ROS 1 and ROS 2 bags, read with rosbags (pure Python, no ROS install).

A bag is a ROS 1 ``.bag`` file or a ROS 2 bag folder (``metadata.yaml`` next to its ``.db3``
or ``.mcap`` files). One topic of the bag is one demonstration, one sample per message:

* ``geometry_msgs/msg/PoseStamped``: ``pose.position`` ``(x, y, z)``, metres, and
  ``pose.orientation`` as the demonstration's orientations (xyzw, ROS's order; none where
  every message leaves it unset, all zeros);
* ``tf2_msgs/msg/TFMessage`` (``/tf``): the ``transform.translation`` of the transforms whose
  ``child_frame_id`` is ``frame``, metres;
* ``sensor_msgs/msg/JointState``: ``position`` (one coordinate per joint, in the message's
  order), radians.

Times are the messages' header stamps (the bag's record times where the stamps are unset),
in seconds from the first sample.

Without ``topic`` the bag's one PoseStamped topic is read. A bag that cannot be opened, or
that has no such topic (or several), raises one :class:`~lfdkit.errors.DataError` naming the
file and listing its topics and their types.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from lfdkit.errors import DataError, one_line

POSE = "geometry_msgs/msg/PoseStamped"
TF = "tf2_msgs/msg/TFMessage"
JOINTS = "sensor_msgs/msg/JointState"
#: The unit of each readable message type's positions.
UNITS = {POSE: "m", TF: "m", JOINTS: "rad"}
EXTRA_HINT = "pip install lfdkit[robotdata]"


def is_ros2_bag(folder: Path) -> bool:
    """Whether ``folder`` is a ROS 2 bag (it holds a ``metadata.yaml``)."""
    return (folder / "metadata.yaml").is_file()


def _pose(message: Any, frame: str | None) -> Iterator[tuple[Any, list[float]]]:
    position, orientation = message.pose.position, message.pose.orientation
    quat = [orientation.x, orientation.y, orientation.z, orientation.w]
    yield message.header.stamp, [position.x, position.y, position.z, *quat]


def _tf(message: Any, frame: str | None) -> Iterator[tuple[Any, list[float]]]:
    for transform in message.transforms:
        if transform.child_frame_id == frame:
            translation = transform.transform.translation
            yield transform.header.stamp, [translation.x, translation.y, translation.z]


def _joints(message: Any, frame: str | None) -> Iterator[tuple[Any, list[float]]]:
    yield message.header.stamp, [float(value) for value in message.position]


#: The samples of one message of each readable type: ``(header stamp, coordinates)`` (a pose's
#: position, then its orientation).
SAMPLES: dict[str, Callable[[Any, str | None], Iterator[tuple[Any, list[float]]]]] = {
    POSE: _pose,
    TF: _tf,
    JOINTS: _joints,
}


@contextmanager
def _opened(path: Path) -> Iterator[Any]:
    """An open rosbags ``AnyReader`` of ``path``; what rosbags raises while the block reads
    becomes one DataError naming it."""
    try:
        from apsw import Error as SqliteError
        from rosbags.highlevel import AnyReader, AnyReaderError
        from rosbags.rosbag1 import ReaderError as Ros1Error
        from rosbags.rosbag2 import ReaderError as Ros2Error
        from rosbags.serde import SerdeError
        from rosbags.typesys import Stores, get_typestore
    except ImportError as err:
        raise DataError(f"reading the ROS bag {path} needs rosbags: {EXTRA_HINT}") from err
    # What rosbags (and sqlite under it) raises for a damaged bag: its own errors, and a
    # garbled name or length read as text (ValueError), a key (KeyError) or an offset.
    errors = (AnyReaderError, Ros1Error, Ros2Error, SerdeError, SqliteError, OSError)
    damaged = (ValueError, KeyError, IndexError, struct.error, AssertionError)
    try:
        # ROS 2 bags written without type definitions are read with Humble's message types.
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            yield reader
    except DataError:
        raise
    except (*errors, *damaged) as err:
        raise DataError(
            f"{path} cannot be read as a ROS bag ({one_line(err) or type(err).__name__}): it is "
            "truncated, corrupt or not a bag; record it again"
        ) from err


def _topics(reader: Any) -> dict[str, str]:
    return {name: str(info.msgtype) for name, info in sorted(reader.topics.items())}


def _listed(topics: dict[str, str]) -> str:
    return ", ".join(f"{name} ({kind})" for name, kind in topics.items()) or "none"


def _topic(path: Path, topics: dict[str, str], topic: str | None) -> str:
    """The topic to read: ``topic``, else the bag's one PoseStamped topic."""
    readable = ", ".join(SAMPLES)
    if topic is not None:
        if topic not in topics:
            raise DataError(
                f"{path} has no topic {topic!r}; its topics: {_listed(topics)}; set "
                "dataset.topic to one of them"
            )
        if topics[topic] not in SAMPLES:
            raise DataError(
                f"{path}: topic {topic} holds {topics[topic]}, which lfdkit cannot read; "
                f"readable types: {readable}; its topics: {_listed(topics)}"
            )
        return topic
    poses = [name for name, kind in topics.items() if kind == POSE]
    if len(poses) != 1:
        what = "no PoseStamped topic" if not poses else f"{len(poses)} PoseStamped topics"
        raise DataError(
            f"{path} has {what}; set dataset.topic to the topic to read ({readable}); its "
            f"topics: {_listed(topics)}"
        )
    return poses[0]


def _nanoseconds(stamp: Any) -> int:
    """A header stamp in nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def read_bag(
    path: Path, topic: str | None = None, frame: str | None = None
) -> tuple[np.ndarray, np.ndarray, str, np.ndarray | None]:
    """The positions ``(n_points, n_dims)``, times ``(n_points,)`` in seconds from the first
    sample, unit (``"m"`` or ``"rad"``) and orientations ``(n_points, 4)`` xyzw (PoseStamped;
    else ``None``) of ``topic`` in the bag at ``path`` (module docstring); ``frame`` is the TF
    child frame to follow."""
    if not (path.is_file() or path.is_dir()):  # a FIFO or device would block the reader
        raise DataError(f"{path} is not a regular file; put the bag itself there")
    with _opened(path) as reader:
        topics = _topics(reader)
        name = _topic(path, topics, topic)
        kind = topics[name]
        if kind == TF and frame is None:
            raise DataError(
                f"{path}: topic {name} holds transforms; set dataset.frame to the child frame "
                "to follow"
            )
        connections = [c for c in reader.connections if c.topic == name]
        stamps: list[int] = []
        bag_times: list[int] = []
        positions: list[list[float]] = []
        for connection, bag_time, raw in reader.messages(connections=connections):
            message = reader.deserialize(raw, connection.msgtype)
            for stamp, position in SAMPLES[kind](message, frame):
                stamps.append(_nanoseconds(stamp))
                bag_times.append(bag_time)
                positions.append(position)
    if kind == TF and not positions:
        raise DataError(
            f"{path}: topic {name} has no transform to the child frame {frame!r}; check "
            "dataset.frame"
        )
    if not positions:
        raise DataError(f"{path}: topic {name} has no messages; a demonstration needs 2 or more")
    widths = {len(position) for position in positions}
    if len(widths) > 1:
        raise DataError(
            f"{path}: topic {name} has messages with {sorted(widths)} joint positions; every "
            "message needs the same joints"
        )
    nanoseconds = np.array(stamps if any(stamps) else bag_times, dtype=np.int64)
    coordinates = np.array(positions, dtype=float)
    orientations = None
    if kind == POSE:
        coordinates, orientations = coordinates[:, :3], coordinates[:, 3:]
        if not np.any(orientations):  # never set (all zeros): the bag records positions only
            orientations = None
    return coordinates, (nanoseconds - nanoseconds[0]) / 1e9, UNITS[kind], orientations
